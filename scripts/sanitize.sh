#!/usr/bin/env bash
# The whole test suite under AddressSanitizer (LeakSanitizer included) and
# UndefinedBehaviorSanitizer: builds build-asan (clang, TRAYTWIN_SANITIZE=ON, -O2 with line
# tables: the tool, the tests and the fuzz targets, no benchmarks) and runs ctest there. The one
# build serves scripts/fuzz.sh too (TRAYTWIN_BUILD_FUZZ=ON: every library also carries
# libFuzzer's coverage instrumentation). Every sanitizer report is fatal, in a test or in a
# process it starts (the traytwin tool, campaign workers): reports are written to
# build-asan/sanitizer/ and any one of them fails the run, whatever the test concluded.
# Leaks inside the OpenGL libraries are suppressed (tests/sanitizers/lsan.supp), none of ours.
# TRAYTWIN_CMAKE_ARGS adds options to the first configuration (a compiler launcher, say).
#
#   scripts/sanitize.sh               build, then the whole suite
#   scripts/sanitize.sh -L unit       extra arguments go to ctest
#   scripts/sanitize.sh --build-only  build only
#   scripts/sanitize.sh --configure-only  configure build-asan only (scripts/fuzz.sh uses it)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
build=${TRAYTWIN_ASAN_BUILD_DIR:-build-asan}

if [[ ! -f "$build/CMakeCache.txt" ]]; then
  # RelWithDebInfo at -O2 with line tables: stacks that name the line, asserts kept (no NDEBUG);
  # at -O1 Eigen's code is barely inlined and the suite takes far longer (README)
  cmake -S . -B "$build" -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -gline-tables-only" \
    -DTRAYTWIN_SANITIZE=ON -DTRAYTWIN_BUILD_FUZZ=ON -DTRAYTWIN_BUILD_BENCH=OFF \
    -DTRAYTWIN_WERROR="${TRAYTWIN_WERROR:-OFF}" \
    ${TRAYTWIN_CMAKE_ARGS:-} >/dev/null
fi
[[ "${1:-}" == "--configure-only" ]] && exit 0
cmake --build "$build" -j2
[[ "${1:-}" == "--build-only" ]] && exit 0

reports="$root/$build/sanitizer"
rm -rf "$reports" "$root/$build/tmp"
mkdir -p "$reports" "$root/$build/tmp"
# the environment reaches every process the tests start; each process's report goes to
# report.<pid>, and a distinct exit status makes a report fail a test that expects a failure.
# intercept_tls_get_addr=0: clang 14's runtime takes a dynamic TLS block that starts 16 bytes
# past a page boundary for glibc 2.19's layout and reads the two words before it as the
# block's range; since glibc 2.25 no such header is there, so where a block lands on that
# offset by chance the range is garbage and LeakSanitizer's tracer dies scanning it at exit
# ("Tracer caught signal 11", google/sanitizers#1322). The layout repeats from run to run on
# one machine, so a run once more fails the same way. Without the interception the dynamic
# TLS blocks are not scanned for pointers; no leak report came of that in the whole suite.
common="halt_on_error=1:print_stacktrace=1:exitcode=86:log_path=$reports/report"
common+=":intercept_tls_get_addr=0"
export ASAN_OPTIONS="$common:detect_leaks=1:strict_string_checks=1"
export LSAN_OPTIONS="$common:suppressions=$root/tests/sanitizers/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="$common"
# scratch files of their own: another suite running at the same time uses the same names
export TMPDIR="$root/$build/tmp"
# llvmpipe (Mesa's software OpenGL) renders on the calling thread: its rasteriser threads,
# still alive when a process that rendered exits, crash LeakSanitizer's tracer there in most
# runs of `traytwin replay` (google/sanitizers#1353; 4 of 6 runs with them, 0 of 3 without)
export LP_NUM_THREADS=0

# LeakSanitizer's own tracer can still crash as a process exits for other reasons ("Tracer
# caught signal 11", google/sanitizers#1353): no finding, but it fails the test. Such reports
# are set apart, and when they are all there is, the failed tests run once more.
set_tracer_crashes_apart() {
  mkdir -p "$reports/tracer"
  local f
  for f in "$reports"/report*; do
    [[ -e "$f" ]] || continue
    if grep -q "LeakSanitizer has encountered a fatal error" "$f" &&
       ! grep -qE "ERROR: (AddressSanitizer|LeakSanitizer)|runtime error" "$f"; then
      mv "$f" "$reports/tracer/"
    fi
  done
  ls "$reports/tracer" | wc -l
}

status=0
ctest --test-dir "$build" --output-on-failure -j2 "$@" || status=$?
crashes=$(set_tracer_crashes_apart)
if ((status != 0 && crashes > 0)) && ! compgen -G "$reports/report*" >/dev/null; then
  echo "sanitize: LeakSanitizer's tracer crashed at exit in $crashes process(es); the failed tests once more"
  status=0
  ctest --test-dir "$build" --output-on-failure --rerun-failed || status=$?
  set_tracer_crashes_apart >/dev/null
fi
if compgen -G "$reports/report*" >/dev/null; then
  for f in "$reports"/report*; do
    echo "=== sanitizer report $f"
    cat "$f"
  done
  echo "sanitize: $(ls "$reports"/report* | wc -l) sanitizer report(s) above" >&2
  exit 1
fi
exit "$status"

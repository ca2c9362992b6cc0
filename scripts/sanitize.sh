#!/usr/bin/env bash
# The whole test suite under AddressSanitizer (LeakSanitizer included) and
# UndefinedBehaviorSanitizer: builds build-asan (TRAYTWIN_SANITIZE=ON, -O1, the tool and the
# tests, no benchmarks) and runs ctest there. Every sanitizer report is fatal, in a test or in a
# process it starts (the traytwin tool, campaign workers): reports are written to
# build-asan/sanitizer/ and any one of them fails the run, whatever the test concluded.
# Leaks inside the OpenGL libraries are suppressed (tests/sanitizers/lsan.supp), none of ours.
#
#   scripts/sanitize.sh               build, then the whole suite
#   scripts/sanitize.sh -L unit       extra arguments go to ctest
#   scripts/sanitize.sh --build-only  build only
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
build=${TRAYTWIN_ASAN_BUILD_DIR:-build-asan}

if [[ ! -f "$build/CMakeCache.txt" ]]; then
  # RelWithDebInfo at -O1 with line tables: stacks that name the line, asserts kept (no NDEBUG)
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
    -DTRAYTWIN_SANITIZE=ON -DTRAYTWIN_BUILD_BENCH=OFF >/dev/null
fi
cmake --build "$build" -j2
[[ "${1:-}" == "--build-only" ]] && exit 0

reports="$root/$build/sanitizer"
rm -rf "$reports" "$root/$build/tmp"
mkdir -p "$reports" "$root/$build/tmp"
# the environment reaches every process the tests start; each process's report goes to
# report.<pid>, and a distinct exit status makes a report fail a test that expects a failure
common="halt_on_error=1:print_stacktrace=1:exitcode=86:log_path=$reports/report"
export ASAN_OPTIONS="$common:detect_leaks=1:strict_string_checks=1"
export LSAN_OPTIONS="$common:suppressions=$root/tests/sanitizers/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="$common"
# scratch files of their own: another suite running at the same time uses the same names
export TMPDIR="$root/$build/tmp"

status=0
ctest --test-dir "$build" --output-on-failure -j2 "$@" || status=$?
if compgen -G "$reports/report*" >/dev/null; then
  for f in "$reports"/report*; do
    echo "=== sanitizer report $f"
    cat "$f"
  done
  echo "sanitize: $(ls "$reports" | wc -l) sanitizer report(s) above" >&2
  exit 1
fi
exit "$status"

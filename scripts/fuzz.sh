#!/usr/bin/env bash
# Fuzzes traytwin's readers of user files with libFuzzer: builds fuzz/'s targets in the
# sanitizer build, build-asan (clang, AddressSanitizer and UndefinedBehaviorSanitizer, see
# scripts/sanitize.sh), and runs each target for a while, two at a time.
#
#   scripts/fuzz.sh                  every target for 60 s
#   scripts/fuzz.sh -t 3600 mesh     one target (or a few) for an hour
#   scripts/fuzz.sh -j 1             one target at a time
#   scripts/fuzz.sh --list           the targets
#   scripts/fuzz.sh --build-only     build only
#
# A target starts from its seed corpus, fuzz/corpus/<target>/, and keeps what it finds in
# build-asan/corpus/<target>/ for the next run. A finding (a crash, a sanitizer report, an
# exception other than traytwin::InputError, an input taking over 5 s, over 2 GB of memory)
# fails the run, and its input is copied into fuzz/corpus/<target>/: committed there once
# fixed, it is a regression test (ctest -L fuzz replays every corpus in the normal and the
# sanitizer builds).
set -euo pipefail
cd "$(dirname "$0")/.."

seconds=60 jobs=2 build_only=0 list=0 targets=()
while (($#)); do
  case "$1" in
    -t) seconds=$2; shift 2 ;;
    -j) jobs=$2; shift 2 ;;
    --build-only) build_only=1; shift ;;
    --list) list=1; shift ;;
    -h|--help) sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "fuzz: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) targets+=("$1"); shift ;;
  esac
done
all=()
for f in fuzz/*_fuzz.cc; do
  f=${f#fuzz/}
  all+=("${f%_fuzz.cc}")
done
if ((list)); then
  printf '%s\n' "${all[@]}"
  exit 0
fi
((${#targets[@]})) || targets=("${all[@]}")
for t in "${targets[@]}"; do
  [[ -f "fuzz/${t}_fuzz.cc" ]] || { echo "fuzz: no target '$t' (targets: ${all[*]})" >&2; exit 2; }
done

build=${TRAYTWIN_ASAN_BUILD_DIR:-build-asan}
[[ -f "$build/CMakeCache.txt" ]] || scripts/sanitize.sh --configure-only
cmake --build "$build" -j2 --target fuzz_targets
((build_only)) && exit 0

mkdir -p "$build/logs" "$build/tmp"
export TMPDIR="$PWD/$build/tmp"
export UBSAN_OPTIONS=print_stacktrace=1
# stacks with function names and lines (llvm-symbolizer, from Debian's llvm-14)
symbolizer=/usr/lib/llvm-14/bin/llvm-symbolizer
[[ -x "$symbolizer" ]] && export ASAN_SYMBOLIZER_PATH="$symbolizer"

run() {
  local t=$1
  mkdir -p "$build/corpus/$t" "$build/artifacts/$t"
  rm -f "$build/artifacts/$t"/*
  local rc=0
  "$build/fuzz/fuzz_$t" -max_total_time="$seconds" -timeout=5 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$build/artifacts/$t/" \
    "$build/corpus/$t" "fuzz/corpus/$t" >"$build/logs/$t.log" 2>&1 || rc=$?
  echo "$rc" >"$build/logs/$t.rc"
}

echo "fuzz: ${#targets[@]} target(s), ${seconds} s each, $jobs at a time"
running=0
for t in "${targets[@]}"; do
  if ((running >= jobs)); then
    wait -n
    ((running--))
  fi
  run "$t" &
  ((++running))
done
wait

failed=0
printf '%-12s %12s %8s %8s  %s\n' target executions "exec/s" corpus result
for t in "${targets[@]}"; do
  log="$build/logs/$t.log"
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  units=$(find "$build/corpus/$t" "fuzz/corpus/$t" -type f | wc -l)
  artifact=$(find "$build/artifacts/$t" -type f | head -1)
  if [[ $(cat "$build/logs/$t.rc") == 0 && -z "$artifact" ]]; then
    printf '%-12s %12s %8s %8s  %s\n' "$t" "${execs:-?}" "${rate:-?}" "$units" "no finding"
    continue
  fi
  failed=1
  printf '%-12s %12s %8s %8s  %s\n' "$t" "${execs:-?}" "${rate:-?}" "$units" "FINDING (log: $log)"
  # the report: from what went wrong (an exception, a failed assertion, a sanitizer) on
  report=$(awk '/terminate called|Assertion|runtime error|==ERROR|ERROR: libFuzzer/ {p = 1} p' "$log" | head -60)
  if [[ -n "$artifact" ]]; then
    kept="fuzz/corpus/$t/$(basename "$artifact")"
    cp "$artifact" "$kept"
    {
      echo "--- $t: what its log says"
      echo "${report:-$(tail -40 "$log")}"
      echo "--- $t: the input is now $kept"
      echo "  replay it:  $build/fuzz/fuzz_$t $kept"
      echo "  fix the bug, then commit $kept: test fuzz.$t (ctest -L fuzz) replays it from then on"
    } >&2
  else
    echo "${report:-$(tail -40 "$log")}" >&2
  fi
done
exit "$failed"

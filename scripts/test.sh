#!/usr/bin/env bash
# Sets traytwin up and runs the tests in timed phases:
#   the Debian packages (scripts/setup.sh);
#   the Release build (build/: the tool, tests, benchmarks) and the suite there (ctest, the
#   fuzz targets' corpora included);
#   the sanitizer suite: the same tests under ASan + UBSan (scripts/sanitize.sh, build-asan/);
#   fuzzing: each libFuzzer target for 60 s (scripts/fuzz.sh, in build-asan/).
# Each phase prints its time; the first that fails stops the run. CI (.ci/run) runs the default,
# every phase.
#
#   scripts/test.sh                    every phase
#   scripts/test.sh --all              the same
#   scripts/test.sh --quick            the packages, the Release build and suite only
#   scripts/test.sh --sanitize         the packages and the sanitizer build and suite only
#   scripts/test.sh --fuzz             the packages and the fuzzing only (building what it needs)
#   scripts/test.sh --quick -L render  other arguments go to ctest (in either suite)
set -euo pipefail
cd "$(dirname "$0")/.."

phases=(build release sanitize_build sanitize fuzz)
ctest_args=()
for a in "$@"; do
  case "$a" in
    --quick) phases=(build release) ;;
    --all) phases=(build release sanitize_build sanitize fuzz) ;;
    --sanitize) phases=(sanitize_build sanitize) ;;
    --fuzz) phases=(fuzz_build fuzz) ;;
    *) ctest_args+=("$a") ;;
  esac
done

times=()
phase() {
  local name=$1 start=$SECONDS
  shift
  echo "=== test.sh: $name"
  "$@"
  local took=$((SECONDS - start))
  times+=("$(printf '%-22s %3d min %02d s' "$name" $((took / 60)) $((took % 60)))")
  echo "=== test.sh: $name took $((took / 60)) min $((took % 60)) s"
}

release_suite() {
  mkdir -p "${TRAYTWIN_BUILD_DIR:-build}/tmp"
  # scratch files of its own, apart from another suite running at the same time
  TMPDIR="$PWD/${TRAYTWIN_BUILD_DIR:-build}/tmp" \
    ctest --test-dir "${TRAYTWIN_BUILD_DIR:-build}" --output-on-failure -j2 ${ctest_args[@]+"${ctest_args[@]}"}
}

phase "packages" scripts/setup.sh --packages-only
for p in "${phases[@]}"; do
  case "$p" in
    build) phase "Release build" env TRAYTWIN_WERROR=ON scripts/setup.sh ;;
    release) phase "Release suite" release_suite ;;
    sanitize_build) phase "sanitizer build" env TRAYTWIN_WERROR=ON scripts/sanitize.sh --build-only ;;
    sanitize) phase "sanitizer suite" scripts/sanitize.sh ${ctest_args[@]+"${ctest_args[@]}"} ;;
    fuzz_build) phase "fuzz build" env TRAYTWIN_WERROR=ON scripts/fuzz.sh --build-only ;;
    fuzz) phase "fuzzing" scripts/fuzz.sh ;;
  esac
done
echo "=== test.sh: every phase passed"
printf '  %s\n' "${times[@]}"

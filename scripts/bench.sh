#!/usr/bin/env bash
# Builds and runs the benchmarks: model build, settling, one 1280x720 RGB-D + mask frame, one
# physics pick and the whole tray end to end (traytwin run),
# once per OpenGL backend, with the peak resident memory of each run; then perception on
# rendered frames, one core, against a PCL baseline of the same stages.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh traytwin_bench traytwin_perception_bench
bench="${TRAYTWIN_BUILD_DIR:-build}/bench/traytwin_bench"
for gl in egl osmesa; do
  echo "== TRAYTWIN_GL=$gl"
  if [[ $gl == egl ]]; then
    TRAYTWIN_GL=$gl "$bench" "$@"
  else
    TRAYTWIN_GL=$gl "$bench" --benchmark_filter='Render|GroundTruth' "$@"
  fi
done
echo "== perception, one core, against PCL"
"${TRAYTWIN_BUILD_DIR:-build}/bench/traytwin_perception_bench"

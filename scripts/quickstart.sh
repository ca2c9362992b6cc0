#!/usr/bin/env bash
# Sets traytwin up (Debian packages, build) and runs the main job on the default scene: a
# settled, tilted 8x8 tray rendered as one RGB-D frame with ground truth in out/default/, the
# perception pipeline on that frame (out/default/poses.json), and its score against the ground
# truth (out/default/eval.json). Extra arguments go to `traytwin render` (--seed 7, --gl osmesa).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh traytwin
traytwin="${TRAYTWIN_BUILD_DIR:-build}/apps/traytwin"
"$traytwin" render --scene scenes/default.yaml --out out/default "$@"
"$traytwin" perceive --frame out/default --scene scenes/default.yaml
"$traytwin" eval --frame out/default --poses out/default/poses.json

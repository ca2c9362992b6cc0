#!/usr/bin/env bash
# Sets traytwin up (Debian packages, build) and runs the main job on the default scene: the
# tilted 8x8 tray settled, rendered as one RGB-D frame with ground truth, perceived, and every
# part picked by the simulated SCARA, each grasp judged by the physics (out/default/results.json,
# with the frame, poses.json and a video of each failed pick); then the perception's pose
# scores against the ground truth (out/default/eval.json). Extra arguments go to `traytwin run`
# (--seed 7, --scorer geometric, --gl osmesa).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh traytwin
traytwin="${TRAYTWIN_BUILD_DIR:-build}/apps/traytwin"
"$traytwin" run --scene scenes/default.yaml --out out/default "$@"
"$traytwin" eval --frame out/default --poses out/default/poses.json

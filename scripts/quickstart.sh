#!/usr/bin/env bash
# Sets traytwin up (Debian packages, build) and runs the main job on the default scene:
# a settled, tilted 8x8 tray rendered as one RGB-D frame with ground truth in out/default/.
# Extra arguments go to `traytwin render` (for example --seed 7 or --gl osmesa).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh traytwin
exec "${TRAYTWIN_BUILD_DIR:-build}/apps/traytwin" render --scene scenes/default.yaml --out out/default "$@"

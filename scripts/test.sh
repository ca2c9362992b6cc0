#!/usr/bin/env bash
# Sets traytwin up (Debian packages, build) and runs the whole test suite with ctest.
# Extra arguments go to ctest (for example -L render, or -R Scene).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
exec ctest --test-dir "${TRAYTWIN_BUILD_DIR:-build}" --output-on-failure -j2 "$@"

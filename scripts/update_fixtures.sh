#!/usr/bin/env bash
# Renders the frames committed as test fixtures (tests/fixtures/) with the build tree's tool:
# after a change to the simulator that changes what it renders, run this, look at the frames,
# and commit them. tests/fixture_check.sh (ctest -R Fixtures) fails while they differ.
#
#   scripts/update_fixtures.sh [BUILD_DIR]     (default build/)
set -euo pipefail
cd "$(dirname "$0")/.."
tool=${1:-build}/apps/traytwin
source tests/fixtures/fixtures.sh
for name in "${!FIXTURES[@]}"; do
  tmp=$(mktemp -d)
  "$tool" render ${FIXTURES[$name]} --out "$tmp/frame" > /dev/null
  mkdir -p "tests/fixtures/$name"
  for f in $FIXTURE_FILES; do cp "$tmp/frame/$f" "tests/fixtures/$name/$f"; done
  rm -rf "$tmp"
  echo "tests/fixtures/$name: traytwin render ${FIXTURES[$name]}"
done

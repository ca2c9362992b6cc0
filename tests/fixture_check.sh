#!/usr/bin/env bash
# The committed fixture frames are what the simulator renders today, byte for byte:
#   fixture_check.sh TRAYTWIN SOURCE_DIR SCRATCH
# The frames are deterministic (the same scene and seed give the same bytes, with EGL and OSMesa
# alike), so any difference is a change to what the simulator makes: look at it, and when it
# is meant, run scripts/update_fixtures.sh and commit the frames.
set -euo pipefail
tool=$1 src=$2 work=$3
cd "$src"
source tests/fixtures/fixtures.sh
status=0
for name in "${!FIXTURES[@]}"; do
  rm -rf "$work/$name"
  mkdir -p "$work"
  "$tool" render ${FIXTURES[$name]} --out "$work/$name" > /dev/null
  for f in $FIXTURE_FILES; do
    if ! cmp -s "$work/$name/$f" "tests/fixtures/$name/$f"; then
      echo "tests/fixtures/$name/$f differs from what traytwin render ${FIXTURES[$name]} writes" \
           "($work/$name/$f); scripts/update_fixtures.sh renders it again"
      status=1
    fi
  done
done
[ $status = 0 ] && echo "fixture_check: every fixture is what traytwin render writes"
exit $status

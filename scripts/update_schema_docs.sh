#!/usr/bin/env bash
# Rewrites the key table at the end of scenes/README.md from `traytwin scene --schema`, after
# a change to a configuration struct's field list (a test checks that the two agree).
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${TRAYTWIN_BUILD_DIR:-build}/apps/traytwin"
[[ -x $bin ]] || scripts/setup.sh traytwin
doc=scenes/README.md
head -n "$(grep -n '^## Every key$' "$doc" | cut -d: -f1)" "$doc" > "$doc.tmp"
"$bin" scene --schema >> "$doc.tmp"
mv "$doc.tmp" "$doc"
echo "updated $doc"

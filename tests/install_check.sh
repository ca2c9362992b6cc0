#!/bin/sh
# The installed package, as a user of it sees it: install_check.sh BUILD_DIR SOURCE_DIR SCRATCH
#  1. cmake --install BUILD_DIR into SCRATCH/prefix;
#  2. the installed tool names its assets and scripts under that prefix, not the source tree,
#     and renders the mesh part's scene, whose mesh it finds among the installed assets;
#  3. a program of another project (tests/install/) finds the package with find_package, links
#     traytwin::perception and traytwin::io, and perceives the committed fixture frame: every
#     part the frame's gt.json shows standing in its hole upright must be found.
set -eu
build=$1 src=$2 work=$3
rm -rf "$work"
mkdir -p "$work"
mkdir -p "$work/prefix"
prefix=$(realpath "$work/prefix")
fail() { echo "install_check: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$prefix" > "$work/install.log" || fail "cmake --install failed"
for f in bin/traytwin lib/cmake/traytwin/traytwinConfig.cmake include/traytwin/perception/pipeline.h \
         share/traytwin/assets/pin_10x30_chamfered.obj share/traytwin/scripts/plot_report.py \
         share/traytwin/scenes/default.yaml; do
  [ -e "$prefix/$f" ] || fail "$f was not installed"
done

cd "$work"
"$prefix/bin/traytwin" --version > version.txt || fail "traytwin --version failed"
grep -qx "assets: $prefix/share/traytwin/assets" version.txt ||
  { cat version.txt; fail "the installed tool does not look for its assets under its prefix"; }
grep -qx "scripts: $prefix/share/traytwin/scripts" version.txt ||
  { cat version.txt; fail "the installed tool does not look for its scripts under its prefix"; }
"$prefix/bin/traytwin" render --scene "$prefix/share/traytwin/scenes/mesh_part.yaml" \
  --out "$work/mesh_frame" > render.log 2>&1 || { cat render.log; fail "the installed tool cannot render"; }

cmake -S "$src/tests/install" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_BUILD_TYPE=Release > consumer_configure.log 2>&1 ||
  { cat consumer_configure.log; fail "find_package(traytwin) failed"; }
cmake --build "$work/consumer" > consumer_build.log 2>&1 ||
  { cat consumer_build.log; fail "the consumer does not build against the package"; }
fixture="$src/tests/fixtures/default_seed1"
"$work/consumer/perceive_frame" "$fixture" 10 30 > perceived.txt || fail "perceive_frame failed"
cat perceived.txt | tail -5
found=$(sed -n 's/^ok \([0-9]*\)$/\1/p' perceived.txt)
upright=$(python3 -c "
import json; g = json.load(open('$fixture/gt.json'))
print(sum(1 for p in g['parts'] if p['in_hole'] and p['tilt_deg'] < 1))")
[ -n "$found" ] && [ "$found" -ge "$upright" ] ||
  fail "the consumer found ${found:-no} parts; the frame has $upright upright in their holes"
echo "install_check: installed, the tool finds its files under $prefix, the consumer found $found parts ($upright upright)"

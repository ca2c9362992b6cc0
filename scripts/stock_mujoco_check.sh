#!/usr/bin/env bash
# The exported MJCF files in stock MuJoCo 2.2.2: for each scene and seed, `traytwin export-mjcf`
# writes the file, and stock_mujoco_step (a program that links MuJoCo alone, so no run-time
# collision patch of traytwin's can be in it) steps it 10 s with plain mj_step from its
# `settled` keyframe and counts the parts more than 0.5 mm or 0.5 degrees from there.
#
#   scripts/stock_mujoco_check.sh [--build DIR] [--seeds "1 2 3 4 5"] [SCENE.yaml...]
#
# Defaults: build/, seeds 1 to 5, every scenes/*.yaml. Prints one line a file and the parts out
# of their holes per scene and seed; exit status 1 when any part left its hole.
set -euo pipefail
cd "$(dirname "$0")/.."
build=build
seeds="1 2 3 4 5"
scenes=()
while (($#)); do
  case $1 in
    --build) build=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    *) scenes+=("$1"); shift ;;
  esac
done
((${#scenes[@]})) || scenes=(scenes/*.yaml)
tool=$build/apps/traytwin
stepper=$build/tests/stock_mujoco_step
for f in "$tool" "$stepper"; do
  [[ -x $f ]] || { echo "stock_mujoco_check: $f is not built" >&2; exit 2; }
done
# the stepper must carry no traytwin code and load MuJoCo's own library
if nm -C "$stepper" | grep -q 'traytwin::'; then
  echo "stock_mujoco_check: $stepper holds traytwin code; it must link MuJoCo alone" >&2
  exit 2
fi
if ! readelf -d "$stepper" | grep -q 'NEEDED.*libmujoco'; then
  echo "stock_mujoco_check: $stepper does not load libmujoco" >&2
  exit 2
fi

work=${TMPDIR:-/tmp}/stock_mujoco_check.$$
mkdir -p "$work"
trap 'rm -rf "$work"' EXIT
status=0
summary=""
for scene in "${scenes[@]}"; do
  name=$(basename "$scene" .yaml)
  for seed in $seeds; do
    xml=$work/${name}_seed$seed.xml
    "$tool" export-mjcf --scene "$scene" --seed "$seed" --out "$xml" > /dev/null
    line=$("$stepper" "$xml") || status=1
    echo "${line#"$work/"}"
    summary+=$(printf '%-14s seed %s: %s' "$name" "$seed" "$(sed -n 's/.*: \([0-9]* of [0-9]*\) parts.*/\1/p' <<< "$line")")$'\n'
  done
done
echo "== parts out of their holes after 10 s of stock mj_step"
printf '%s' "$summary"
exit $status

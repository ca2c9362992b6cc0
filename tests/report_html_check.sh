#!/bin/sh
# report.html as a browser shows it: report_html_check.sh TRAYTWIN SOURCE_DIR SCRATCH
#  1. a stress run of 3 trays of 3 x 3 parts whose tray calibration is 8 mm off, physics
#     scorer: the grasps are 5 mm off the parts, so pads land on them and the picks are filmed;
#  2. `traytwin report --gallery 2` runs the two worst configurations again for their media;
#  3. headless Chromium loads report.html: no console error, no failed load, every image
#     decoded and every video's metadata read, at least one of each (the gallery's);
#  4. the check fails when a crop is removed, and when a video is one no browser plays.
set -eu
traytwin=$1 src=$2 work=$3
check="/usr/bin/python3 $src/scripts/check_report_html.py"
rm -rf "$work"
mkdir -p "$work"
fail() { echo "report_html_check: $*" >&2; exit 1; }

printf 'seed: 1\ntray:\n  rows: 3\n  cols: 3\ncalibration:\n  tray_position_error_mm: 5\n' \
  > "$work/scene.yaml"
"$traytwin" stress --scene "$work/scene.yaml" --configs 3 --scorer physics --jobs 2 \
  --out "$work/campaign" > "$work/stress.log" 2>&1 || { cat "$work/stress.log"; fail "stress failed"; }
"$traytwin" report "$work/campaign" --gallery 2 --no-plots > "$work/report.log" 2>&1 ||
  { cat "$work/report.log"; fail "report failed"; }
page="$work/campaign/report.html"
for what in 'class="heat"' 'Wilson interval' 'class="card"' 'traytwin run --scene'; do
  grep -q "$what" "$page" || fail "report.html has no $what"
done

$check "$page" --min-images 1 --min-videos 1 || fail "report.html does not pass in Chromium"

# a crop that is gone is found
crop=$(find "$work/campaign/report_media" -name 'hole_*.png' | head -n 1)
[ -n "$crop" ] || fail "no crop was written"
mv "$crop" "$crop.away"
if $check "$page" > "$work/no_crop.log"; then fail "a missing crop passed"; fi
grep -q "image .*hole_" "$work/no_crop.log" || { cat "$work/no_crop.log"; fail "the missing crop was not named"; }
mv "$crop.away" "$crop"

# a video that is not one a browser plays is found
video=$(find "$work/campaign/report_media" -name 'pick_*.webm' | head -n 1)
[ -n "$video" ] || fail "no video was written"
cp "$video" "$video.good"
head -c 300 "$video.good" > "$video"
if $check "$page" > "$work/bad_video.log"; then fail "a truncated video passed"; fi
grep -q "video .*pick_" "$work/bad_video.log" || { cat "$work/bad_video.log"; fail "the bad video was not named"; }
mv "$video.good" "$video"
$check "$page" --min-images 1 --min-videos 1 > /dev/null || fail "report.html fails once restored"
echo "report_html_check: passed"

#!/usr/bin/env bash
# How long a campaign's report.html takes to open in headless Chromium: a stress run of N
# configurations (200 by default) of a 3 x 3 tray whose tray calibration is 4 mm off (some
# picks fail; physics scorer, so the failures are filmed), `traytwin report` with its gallery
# (the 3 worst configurations run again), then the page loaded 10 times: navigation start to
# the end of the load event, median, min and max.
#
#   scripts/bench_report_html.sh [N]     the campaign is kept in out/bench_report_html
#                                        (run again, it resumes: only the report is redone)
set -euo pipefail
cd "$(dirname "$0")/.."
configs=${1:-200}
[[ -x ${TRAYTWIN_BUILD_DIR:-build}/apps/traytwin ]] || scripts/setup.sh traytwin
bin=$(realpath "${TRAYTWIN_BUILD_DIR:-build}/apps/traytwin")
out=${TRAYTWIN_BENCH_OUT:-out/bench_report_html}
mkdir -p "$out"
printf 'seed: 1\ntray:\n  rows: 3\n  cols: 3\ncalibration:\n  tray_position_error_mm: 4\n' \
  > "$out/scene.yaml"
start=$(date +%s)
"$bin" stress --scene "$out/scene.yaml" --configs "$configs" --scorer physics --jobs 2 \
  --out "$out/campaign" > "$out/stress.log" 2>&1
echo "stress: $configs configurations in $(( $(date +%s) - start )) s (--jobs 2)"
start=$(date +%s)
"$bin" report "$out/campaign" > "$out/report.log" 2>&1
echo "report with its gallery: $(( $(date +%s) - start )) s; report.html $(stat -c %s "$out/campaign/report.html") bytes," \
  "$(grep -o '<img ' "$out/campaign/report.html" | wc -l) images," \
  "$(grep -o 'data-video=' "$out/campaign/report.html" | wc -l) videos," \
  "$(grep -o 'class="card"' "$out/campaign/report.html" | wc -l) failure cards"
/usr/bin/python3 scripts/check_report_html.py "$out/campaign/report.html" --loads 10

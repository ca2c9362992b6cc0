#!/usr/bin/env bash
# Campaign throughput and memory on this machine: trays a minute with the geometric and the
# physics scorer, one job and two, where the time goes, each worker's peak memory, and its
# resident memory over a long run (a leak shows as growth).
#
#   scripts/bench_campaign.sh            40 geometric and 12 physics trays per job count,
#                                        then a 1,000-configuration leak check (about 5 min)
#   scripts/bench_campaign.sh --quick    without the leak check
set -euo pipefail
cd "$(dirname "$0")/.."
[[ -x ${TRAYTWIN_BUILD_DIR:-build}/apps/traytwin ]] || scripts/setup.sh traytwin
bin=$(realpath "${TRAYTWIN_BUILD_DIR:-build}/apps/traytwin")
out=${TRAYTWIN_BENCH_OUT:-out/bench_campaign}
rm -rf "$out"
mkdir -p "$out"
py=/usr/bin/python3

run() {  # scorer configs jobs
  local dir="$out/$1_$3"
  local start end
  start=$(date +%s.%N)
  "$bin" stress --scene scenes/default.yaml --configs "$2" --jobs "$3" --scorer "$1" --out "$dir" > /dev/null 2>&1
  end=$(date +%s.%N)
  $py - "$dir" "$start" "$end" "$1" "$3" <<'PY'
import json, sys, statistics
d, start, end, scorer, jobs = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4], sys.argv[5]
recs = [json.loads(l) for l in open(d + "/results.jsonl")]
wall = end - start
stages = {k: statistics.mean(r["timing"]["wall_time_s"][k] for r in recs) for k in ("build", "settle", "capture", "perception", "picks")}
rss = max(r["timing"]["rss_mb"] for r in recs)
ok = sum(r["summary"]["succeeded"] for r in recs) / sum(r["summary"]["parts"] for r in recs)
print(f"{scorer:9s} jobs {jobs}: {len(recs)} trays in {wall:.1f} s = {60 * len(recs) / wall:.1f} trays/min; "
      f"per tray " + ", ".join(f"{k} {v:.3f} s" for k, v in stages.items()) +
      f"; worker peak {rss:.0f} MB; {100 * ok:.2f} % picked")
json.dump({"rate": len(recs) / wall}, open(d + "/rate.json", "w"))
PY
}
run geometric 40 1
run geometric 40 2
run physics 12 1
run physics 12 2
$py - "$out" <<'PY'
import json, sys
d = sys.argv[1]
for s in ("geometric", "physics"):
    r1 = json.load(open(f"{d}/{s}_1/rate.json"))["rate"]
    r2 = json.load(open(f"{d}/{s}_2/rate.json"))["rate"]
    print(f"{s}: two jobs {r2 / r1:.2f}x one job")
PY
if [[ ${1:-} != --quick ]]; then
  "$bin" stress --scene scenes/default.yaml --configs 1000 --jobs 2 --scorer geometric --out "$out/leak" > /dev/null 2>&1
  $py - "$out/leak" <<'PY'
import json, sys
recs = sorted((json.loads(l) for l in open(sys.argv[1] + "/results.jsonl")), key=lambda r: r["config"])
by_pid = {}
for r in recs:
    by_pid.setdefault(r["timing"]["pid"], []).append(r["timing"]["rss_mb"])
for pid, rss in by_pid.items():
    n = len(rss)
    early = sum(rss[10:30]) / len(rss[10:30])
    late = sum(rss[-20:]) / 20
    print(f"leak check: worker {pid}: {n} configurations, resident {early:.1f} MB after 10-30, "
          f"{late:.1f} MB over the last 20 ({late - early:+.1f} MB)")
PY
fi

#!/usr/bin/env bash
# Soak test of the campaign machinery: many configurations over every scene in scenes/, the run
# killed at random points and resumed, then every campaign checked for crashes, lost and doubled
# records and worker memory growth.
#
#   scripts/soak.sh [--geometric N] [--physics M] [--kills K] [--jobs J] [--out DIR] [--seed S]
#
#   --geometric N  configurations with the geometric scorer, shared out over the scenes (10000)
#   --physics M    configurations with the physics scorer, shared out over the scenes (1000)
#   --kills K      interruptions per campaign, each at a random point of its first 70 % (4)
#   --jobs J       worker processes (2)
#   --out DIR      where the campaigns go (out/soak; resuming the same command goes on)
#   --seed S       seed of the kill points (1)
#
# An interruption is one of: SIGKILL of the whole run (as a lost machine), SIGTERM of the run
# (as a cancelled Slurm job), SIGKILL of one worker (as the OOM killer). After the last one the
# campaign runs to its end, then once more: that resume must retry every configuration a killed
# worker left and find nothing else to do. The checks, per campaign:
#   crashes  final records that are errors, runs that ended other than by our signals, and
#            worker deaths on record that our kills do not explain (even when the retry passed)
#   lost     configurations without a record;  doubled  configurations with two final records
#   rss      per worker that ran 20 configurations or more, how much its resident memory between
#            configurations (rss_mb: after each one, the heap's free pages handed back) grew over
#            the last half of its life: the slope of the least-squares line times its length
# Exit status 0 when every campaign has 0 crashes, 0 lost, 0 doubled and rss growth under 5 MB.
set -euo pipefail
cd "$(dirname "$0")/.."

GEOMETRIC=10000 PHYSICS=1000 KILLS=4 JOBS=2 OUT=out/soak SEED=1
while (($#)); do
  case "$1" in
    --geometric) GEOMETRIC=$2; shift 2 ;;
    --physics) PHYSICS=$2; shift 2 ;;
    --kills) KILLS=$2; shift 2 ;;
    --jobs) JOBS=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    --seed) SEED=$2; shift 2 ;;
    -h|--help) sed -n "2,/^set -euo/{/^#/s/^# \{0,1\}//p}" "$0"; exit 0 ;;
    *) echo "soak: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
for v in GEOMETRIC PHYSICS KILLS JOBS SEED; do
  [[ "${!v}" =~ ^[0-9]+$ ]] || { echo "soak: --${v,,} must be a whole number, got '${!v}'" >&2; exit 2; }
done

TRAYTWIN=${TRAYTWIN:-${TRAYTWIN_BUILD_DIR:-build}/apps/traytwin}
[[ -x "$TRAYTWIN" ]] || { echo "soak: $TRAYTWIN not built (scripts/setup.sh traytwin)" >&2; exit 2; }
PYTHON=${PYTHON:-python3}
mapfile -t SCENES < <(ls scenes/*.yaml)
mkdir -p "$OUT"
RANDOM=$SEED

# lines of a results file that are whole records
records() {
  if [[ -f "$1" ]]; then grep -c '^{.*}$' "$1" || true; else echo 0; fi
}

# runs one campaign with KILLS interruptions; appends a line to $OUT/runs.tsv
soak_campaign() {
  local scene=$1 scorer=$2 configs=$3
  local name dir log
  name=$(basename "$scene" .yaml)-$scorer
  dir=$OUT/$name
  log=$OUT/$name.log
  local cmd=("$TRAYTWIN" stress --scene "$scene" --configs "$configs" --scorer "$scorer" --jobs "$JOBS" --out "$dir")
  local start=$SECONDS kills_run=0 kills_term=0 kills_worker=0 unexpected=0 runs=0
  # the kill points: record counts in the first 70 %, increasing
  local points=()
  for ((k = 0; k < KILLS; ++k)); do points+=($((RANDOM * RANDOM % (configs * 7 / 10 + 1)))); done
  mapfile -t points < <(printf '%s\n' "${points[@]}" | sort -n)
  local next=0
  while :; do
    runs=$((runs + 1))
    setsid "${cmd[@]}" >>"$log" 2>&1 &
    local pid=$! status=0 killed= worker_killed=0
    while kill -0 "$pid" 2>/dev/null; do
      if ((next < ${#points[@]})) && (($(records "$dir/results.jsonl") >= points[next])); then
        next=$((next + 1))
        case $((RANDOM % 3)) in
          0) killed=run; kill -KILL -- "-$pid" 2>/dev/null || true; kills_run=$((kills_run + 1)) ;;
          1) killed=run; kill -TERM -- "-$pid" 2>/dev/null || true; kills_term=$((kills_term + 1)) ;;
          2) local worker
             worker=$(pgrep -P "$pid" | head -n 1 || true)
             if [[ -n "$worker" ]]; then
               kill -KILL "$worker" 2>/dev/null || true
               kills_worker=$((kills_worker + 1))
               worker_killed=1
             fi ;;
        esac
        [[ "$killed" == run ]] && break
      fi
      sleep 0.2
    done
    { wait "$pid"; } 2>/dev/null || status=$?
    if [[ "$killed" == run ]]; then
      pkill -KILL -s "$pid" 2>/dev/null || true  # what is left of the session
      continue
    fi
    # a run that lost a worker ends with status 1 (its configuration is retried on resume)
    if ((status != 0 && !(status == 1 && worker_killed))); then
      unexpected=$((unexpected + 1))
      echo "soak: $name: run $runs exited $status" >&2
      break
    fi
    ((next < ${#points[@]})) || break
  done
  # the resume after the end: it must retry what killed workers left, then find nothing to do
  local status=0
  "${cmd[@]}" >>"$log" 2>&1 || status=$?
  ((status == 0)) || { unexpected=$((unexpected + 1)); echo "soak: $name: final resume exited $status" >&2; }
  printf '%s\t%s\t%s\t%d\t%d\t%d\t%d\t%d\t%d\t%d\n' "$name" "$scorer" "$dir" "$configs" "$runs" "$kills_run" \
    "$kills_term" "$kills_worker" "$unexpected" $((SECONDS - start)) >>"$OUT/runs.tsv"
}

rm -f "$OUT/runs.tsv"
for scorer in geometric physics; do
  total=$GEOMETRIC
  [[ $scorer == physics ]] && total=$PHYSICS
  ((total > 0)) || continue
  for ((s = 0; s < ${#SCENES[@]}; ++s)); do
    # an even share, the remainder to the first scenes
    n=$((total / ${#SCENES[@]} + (s < total % ${#SCENES[@]} ? 1 : 0)))
    ((n > 0)) || continue
    echo "soak: ${SCENES[s]} $scorer: $n configurations, $KILLS interruptions" >&2
    soak_campaign "${SCENES[s]}" "$scorer" "$n"
  done
done

exec "$PYTHON" - "$OUT/runs.tsv" <<'EOF'
import json, sys

RETRYABLE = ("worker", "environment")

def kind(r):
    if "error" not in r:
        return None
    if "error_kind" in r:
        return r["error_kind"]
    return "worker" if r["error"].startswith("worker ") else "configuration"

def check(directory, configs):
    final, doubled, torn, pids = {}, 0, 0, {}
    deaths = {"killed": 0, "other": 0}  # worker deaths on record, retried or not
    with open(directory + "/results.jsonl", "rb") as f:
        for line in f:
            try:
                r = json.loads(line)
                c = int(r["config"])
            except (ValueError, KeyError, TypeError):
                torn += 1
                continue
            if kind(r) == "worker":
                deaths["killed" if "signal 9 " in r["error"] else "other"] += 1
            if c in final and kind(final[c]) not in RETRYABLE:
                doubled += 1
                continue
            final[c] = r
            t = r.get("timing", {})
            if "pid" in t and "rss_mb" in t:
                pids.setdefault(t["pid"], []).append(t["rss_mb"])
    lost = sum(1 for c in range(configs) if c not in final)
    errors = [r for r in final.values() if "error" in r]
    growth = 0.0
    for rss in pids.values():
        if len(rss) < 20:
            continue
        # the least-squares line through the last half, over the last half's length
        half = rss[len(rss) // 2:]
        n = len(half)
        mx, my = (n - 1) / 2, sum(half) / n
        slope = sum((x - mx) * (y - my) for x, y in enumerate(half)) / sum((x - mx) ** 2 for x in range(n))
        growth = max(growth, slope * (n - 1))
    long_lived = sum(1 for rss in pids.values() if len(rss) >= 20)
    return lost, doubled, errors, torn, growth, long_lived, deaths

ok = True
rows = [l.rstrip("\n").split("\t") for l in open(sys.argv[1]) if l.strip()]
print("| campaign | configs | runs | killed (run / term / worker) | crashes | lost | doubled | worker RSS growth, last half | wall |")
print("|---|---:|---:|---|---:|---:|---:|---:|---:|")
totals = [0, 0, 0, 0]
for name, scorer, directory, configs, runs, k_run, k_term, k_worker, unexpected, wall in rows:
    configs = int(configs)
    lost, doubled, errors, torn, growth, long_lived, deaths = check(directory, configs)
    # a worker death that none of our SIGKILLs explains is a crash, even if its retry succeeded
    crashes = len(errors) + int(unexpected) + deaths["other"] + max(0, deaths["killed"] - int(k_worker))
    bad = crashes or lost or doubled or growth >= 5.0
    ok = ok and not bad
    totals = [totals[0] + configs, totals[1] + crashes, totals[2] + lost, totals[3] + doubled]
    rss = "%.2f MB (%d workers)" % (growth, long_lived) if long_lived else "n/a (no worker ran 20)"
    print("| %s | %d | %s | %s / %s / %s | %d | %d | %d | %s | %s s |" %
          (name, configs, runs, k_run, k_term, k_worker, crashes, lost, doubled, rss, wall))
    for r in errors[:3]:
        print("  %s: configuration %s: %s" % (name, r["config"], r["error"]), file=sys.stderr)
print("\nsoak: %d configurations, %d crashes, %d lost, %d doubled: %s" %
      (totals[0], totals[1], totals[2], totals[3], "pass" if ok else "FAIL"))
sys.exit(0 if ok else 1)
EOF

#!/usr/bin/env bash
# Runs scripts/stress.sbatch for real on a one-node Slurm started here: installs Debian's
# slurm-wlm and munge, writes a minimal slurm.conf for this host, starts munged, slurmctld and
# slurmd, submits the 4-task job array (40 configurations of a 3 x 3 tray) and a dependent
# merge, waits, and checks that the merged campaign holds every configuration once and equals
# an unsharded run. Run as root; it leaves the daemons running until it ends.
set -euo pipefail
cd "$(dirname "$0")/.."
[[ -x ${TRAYTWIN_BUILD_DIR:-build}/apps/traytwin ]] || scripts/setup.sh traytwin
bin=$(realpath "${TRAYTWIN_BUILD_DIR:-build}/apps/traytwin")
export DEBIAN_FRONTEND=noninteractive
for p in slurm-wlm munge; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" ||
    { apt-get update -qq && apt-get install -y -qq --no-install-recommends slurm-wlm munge > /dev/null; break; }
done

host=$(hostname -s)
cpus=$(nproc)
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm /run/munge /etc/munge
[[ -s /etc/munge/munge.key ]] || { dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null; }
chown -R munge:munge /etc/munge /run/munge 2>/dev/null || true
chmod 400 /etc/munge/munge.key
cat > /etc/slurm/slurm.conf <<CONF
ClusterName=traytwin
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
pkill -x slurmctld 2>/dev/null || true
pkill -x slurmd 2>/dev/null || true
# munged is up when its socket answers (a munged of another root file system does not count)
[[ -S /run/munge/munge.socket.2 ]] || runuser -u munge -- /usr/sbin/munged 2>/dev/null || /usr/sbin/munged --force
slurmctld -c
slurmd
trap 'pkill -x slurmctld || true; pkill -x slurmd || true' EXIT
for i in $(seq 60); do sinfo -h -o %T 2>/dev/null | grep -qE "idle|mixed" && break; sleep 1; done
sinfo
sinfo -h -o %T | grep -qE "idle|mixed" || { echo "slurm_test: the node did not come up:"; tail -5 /var/log/slurm/slurmd.log; exit 1; }

work=$(mktemp -d /tmp/traytwin_slurm.XXXX)
printf 'seed: 4\ntray:\n  rows: 3\n  cols: 3\n' > "$work/small.yaml"
mkdir -p out/slurm
jid=$(TRAYTWIN=$bin sbatch --parsable --export=ALL scripts/stress.sbatch "$work/small.yaml" 40 "$work/campaign")
mid=$(sbatch --parsable --dependency=afterok:$jid --output="$work/merge.log" \
  --wrap "$bin merge $work/campaign --out $work/merged")
echo "submitted array $jid and merge $mid"
for i in $(seq 300); do
  squeue -h -j "$jid,$mid" 2>/dev/null | grep -q . || break
  sleep 1
done
sacct -j "$jid" 2>/dev/null | head -20 || true
cat "$work/merge.log"
"$bin" stress --scene "$work/small.yaml" --configs 40 --out "$work/whole" > /dev/null 2>&1
/usr/bin/python3 - "$work" <<'PY'
import json, sys
w = sys.argv[1]
def load(p):
    recs = {}
    for line in open(p):
        r = json.loads(line)
        r.pop("timing")
        assert r["config"] not in recs, f"configuration {r['config']} twice"
        recs[r["config"]] = r
    return recs
merged, whole = load(w + "/merged/results.jsonl"), load(w + "/whole/results.jsonl")
assert sorted(merged) == list(range(40)), f"merged holds {len(merged)} configurations"
assert merged == whole, "the sharded run differs from the unsharded one"
print(f"slurm: 4 array tasks, merged {len(merged)} configurations, identical to the unsharded run")
PY

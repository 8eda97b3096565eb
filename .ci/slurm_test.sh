#!/usr/bin/env bash
# `make slurm-test`: the README's cluster sweep on a real one-node Slurm cluster.
#
# As root (CI): installs Debian's slurmctld, slurmd, munge and slurm-client if missing,
# writes a one-node slurm.conf for this machine (its node line from `slurmd -C`; state,
# spool, logs and pid files in a temporary folder, passed by SLURM_CONF, /etc/slurm is
# left alone), starts munged (as the munge user), slurmctld and slurmd, and runs the sweep
# of docs/replication.md through hydra-submitit-launcher (hydra/launcher=
# submitit_slurm_nlgpc, a partition, mem_gb, a lambda x seed grid). Checks summary.csv,
# then runs the same sweep again: it must submit no job (the controller's job count and
# submitit's job folders unchanged, every row reused). Stops the daemons it started, by
# pid, and removes its folder, also on failure.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
PY=${PY:-$ROOT/.venv/bin/python}
PARTITION=nlgpcci
step() { printf '\n== %s (%s, %s s)\n' "$1" "$(date -u +%T)" "$((SECONDS - t0))"; }
fail() { echo "slurm-test: FAILED: $*" >&2; exit 1; }
t0=$SECONDS

[ "$(id -u)" = 0 ] || fail "needs root (it installs and starts slurmctld, slurmd and munged)"
if pgrep -x slurmctld > /dev/null || pgrep -x slurmd > /dev/null; then
    fail "a slurmctld or slurmd already runs on this machine; stop it first"
fi

step "install slurmctld, slurmd, munge, slurm-client (skipped if present)"
need=
for cmd in slurmctld slurmd munged sbatch; do command -v "$cmd" > /dev/null || need=1; done
if [ -n "$need" ]; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurmctld slurmd munge slurm-client
fi
echo "install done in $((SECONDS - t0)) s"

TMP=$(mktemp -d "${TMPDIR:-/tmp}/nlgpc-slurm.XXXXXX")
chmod 755 "$TMP"
STARTED=()  # pid files of the daemons this script started
cleanup() {
    status=$?
    set +e
    if [ "$status" != 0 ]; then
        for log in "$TMP"/log/*.log; do echo "--- $log"; tail -n 20 "$log"; done
    fi
    for pidfile in "${STARTED[@]}"; do
        [ -s "$pidfile" ] && kill "$(cat "$pidfile")" 2> /dev/null
    done
    for pidfile in "${STARTED[@]}"; do
        for _ in $(seq 50); do
            [ -s "$pidfile" ] && kill -0 "$(cat "$pidfile")" 2> /dev/null || break
            sleep 0.1
        done
    done
    rm -rf "$TMP"
    exit "$status"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

step "one-node slurm.conf in $TMP"
mkdir -p "$TMP"/{ctld,spool,log,run}
HOST=$(hostname -s)
NODE=$(slurmd -C | head -n 1)  # NodeName=… CPUs=… RealMemory=… for this machine
export SLURM_CONF=$TMP/slurm.conf
cat > "$SLURM_CONF" << CONF
ClusterName=nlgpcci
SlurmctldHost=$HOST
AuthType=auth/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$TMP/ctld
SlurmdSpoolDir=$TMP/spool
SlurmctldPidFile=$TMP/run/slurmctld.pid
SlurmdPidFile=$TMP/run/slurmd.pid
SlurmctldLogFile=$TMP/log/slurmctld.log
SlurmdLogFile=$TMP/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
ReturnToService=2
SchedulerType=sched/backfill
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
MinJobAge=3600
$NODE State=UNKNOWN
PartitionName=$PARTITION Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
CONF
echo "$NODE"

step "start munged (as munge), slurmctld, slurmd"
if [ ! -S /run/munge/munge.socket.2 ] || ! munge -n > /dev/null 2>&1; then
    mkdir -p /run/munge /var/log/munge /var/lib/munge
    chown munge:munge /run/munge /var/log/munge /var/lib/munge
    [ -s /etc/munge/munge.key ] || { mungekey --create && chown munge:munge /etc/munge/munge.key; }
    STARTED+=(/run/munge/munged.pid)
    su -s /bin/sh munge -c 'munged --pid-file=/run/munge/munged.pid'
fi
munge -n | unmunge > /dev/null || fail "munge does not work"
STARTED+=("$TMP/run/slurmctld.pid")
slurmctld -f "$SLURM_CONF"
STARTED+=("$TMP/run/slurmd.pid")
slurmd -f "$SLURM_CONF"
for _ in $(seq 60); do
    sinfo -h -o %T 2> /dev/null | grep -q idle && break
    sleep 0.5
done
sinfo
sinfo -h -o %T | grep -q idle || fail "the node did not come up idle"

# the README's cluster sweep (docs/replication.md, step 5): a lambda x seed grid
SWEEP=$TMP/sweep
sweep() {
    (cd "$ROOT" && "$PY" -m experiments.run -m hydra/launcher=submitit_slurm_nlgpc \
        hydra.launcher.partition=$PARTITION hydra.launcher.mem_gb=1 \
        hydra.sweep.dir="$SWEEP" controller=gpc controller.lam=1e-4,1 seed=0,1,2)
}
jobs_known() { squeue -h -t all -o %i | wc -l; }  # the controller's jobs (MinJobAge: 1 h)

step "the sweep: 2 lambdas x 3 seeds, 6 Slurm array tasks"
s0=$SECONDS
sweep
first=$((SECONDS - s0))
"$PY" - "$SWEEP" << 'EOF'
import sys
import pandas as pd
s = pd.read_csv(f"{sys.argv[1]}/summary.csv")
grid = sorted(zip(s["controller.lam"], s["seed"]))
assert grid == sorted((lam, seed) for lam in (1e-4, 1.0) for seed in (0, 1, 2)), grid
# every job ran to its end (the offset status of lambda = 1 is a result, not a failure)
assert not s["status"].isin(["incomplete", "failed", "error"]).any(), s[["seed", "status"]]
assert not s["reused"].any(), s[["controller.lam", "seed", "reused"]]
assert s["iae"].notna().all() and (s["iae"] > 0).all(), s["iae"]
print(f"summary.csv: {len(s)} rows, the lambda x seed grid, every job complete, IAE "
      f"{s['iae'].min():.4g}..{s['iae'].max():.4g}")
EOF
n_jobs=$(jobs_known)
n_folders=$(find "$SWEEP/.submitit" -mindepth 1 -maxdepth 1 | wc -l)
echo "first sweep: $first s; the controller knows $n_jobs jobs, submitit made $n_folders job folders"
[ "$n_jobs" -ge 6 ] || fail "expected 6 jobs known to slurmctld, found $n_jobs"

step "the same sweep again: complete, so no job is submitted"
s0=$SECONDS
sweep | tee "$TMP/again.log"
second=$((SECONDS - s0))
grep -q "resume: 6 of 6 jobs complete, not launched; launching 0" "$TMP/again.log" \
    || fail "the complete sweep was launched again"
[ "$(jobs_known)" = "$n_jobs" ] || fail "jobs were submitted: $(jobs_known) known, was $n_jobs"
[ "$(find "$SWEEP/.submitit" -mindepth 1 -maxdepth 1 | wc -l)" = "$n_folders" ] \
    || fail "submitit made new job folders"
"$PY" -c "import pandas as pd, sys; s = pd.read_csv('$SWEEP/summary.csv'); \
sys.exit(None if len(s) == 6 and s['reused'].all() else 'not every row reused')"
echo "second sweep: $second s, no job submitted (still $n_jobs jobs known), 6 of 6 reused"

step "jobs 1 and 4 made incomplete: only those two are submitted, into their own folders"
rm "$SWEEP/1/.complete.json" "$SWEEP/4/.complete.json"
s0=$SECONDS
sweep | tee "$TMP/partial.log"
third=$((SECONDS - s0))
grep -q "resume: 4 of 6 jobs complete, not launched; launching 2" "$TMP/partial.log" \
    || fail "not exactly the two incomplete jobs were launched"
[ "$(jobs_known)" = "$((n_jobs + 2))" ] || fail "expected 2 new jobs, $(jobs_known) known"
[ -s "$SWEEP/1/.complete.json" ] && [ -s "$SWEEP/4/.complete.json" ] \
    || fail "jobs 1 and 4 did not complete into their own folders"
"$PY" -c "import pandas as pd, sys; s = pd.read_csv('$SWEEP/summary.csv'); \
sys.exit(None if list(s['reused']) == [True, False, True, True, False, True] else s)"
echo "third sweep: $third s, 2 jobs submitted (jobs 1 and 4), the other 4 reused"
echo "slurm-test: OK in $((SECONDS - t0)) s (sweeps: first $first s, complete $second s, \
two of six $third s)"

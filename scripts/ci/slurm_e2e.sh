#!/usr/bin/env bash
# End-to-end test of scripts/slurm/ on a real single-node Slurm cluster on
# this machine (issue 14): installs slurm-wlm and munge if missing, starts
# munged, slurmctld and slurmd on localhost, submits a 4-task array of a small
# sweep plus the merge job that depends on it, and checks that the merged
# tables equal a local unsharded run byte for byte. Stops every daemon it
# started (by pid) on exit. Needs root (CI runs as root).
#
#   bash scripts/ci/slurm_e2e.sh [path/to/vdbench]
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD
VDBENCH=$(realpath "${1:-target/debug/vdbench}")
[ -x "$VDBENCH" ] || { echo "slurm_e2e: no vdbench binary at $VDBENCH (cargo build -p vdbench)" >&2; exit 1; }
start=$(date +%s)

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  echo "slurm_e2e: installing slurm-wlm and munge"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq >/dev/null
  apt-get install -y -qq slurm-wlm munge >/dev/null
fi

WORK=$(mktemp -d /tmp/vdbench-slurm.XXXXXX)
PIDS=()
cleanup() {
  local rc=$?
  for pid in "${PIDS[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${PIDS[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
  done
  if [ "$rc" -ne 0 ]; then
    echo "slurm_e2e: FAILED (rc $rc); logs:" >&2
    tail -n 20 "$WORK"/*.log "$WORK"/job/*.out 2>/dev/null >&2 || true
  fi
  rm -rf "$WORK"
  exit "$rc"
}
trap cleanup EXIT

# munge: a key, and a daemon of our own unless one is running.
if ! pgrep -x munged >/dev/null; then
  if [ ! -s /etc/munge/munge.key ]; then
    mkdir -p /etc/munge
    dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
  fi
  chown munge:munge /etc/munge/munge.key && chmod 400 /etc/munge/munge.key
  mkdir -p /run/munge /var/log/munge /var/lib/munge
  chown munge:munge /run/munge /var/log/munge /var/lib/munge
  runuser -u munge -- /usr/sbin/munged
  for _ in $(seq 50); do [ -s /run/munge/munged.pid ] && break; sleep 0.1; done
  PIDS+=("$(cat /run/munge/munged.pid)")
fi

HOST=$(hostname -s)
CPUS=$(nproc)
mkdir -p "$WORK/state" "$WORK/spool" "$WORK/job"
cat > "$WORK/slurm.conf" <<CONF
ClusterName=vdbench-ci
SlurmctldHost=$HOST
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
SlurmctldPort=16817
SlurmdPort=16818
StateSaveLocation=$WORK/state
SlurmdSpoolDir=$WORK/spool
SlurmctldPidFile=$WORK/slurmctld.pid
SlurmdPidFile=$WORK/slurmd.pid
SlurmctldLogFile=$WORK/slurmctld.log
SlurmdLogFile=$WORK/slurmd.log
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
NodeName=$HOST CPUs=$CPUS State=UNKNOWN
PartitionName=ci Nodes=$HOST Default=YES MaxTime=30 State=UP
CONF
export SLURM_CONF=$WORK/slurm.conf
/usr/sbin/slurmctld -f "$SLURM_CONF"
for _ in $(seq 100); do [ -s "$WORK/slurmctld.pid" ] && break; sleep 0.1; done
PIDS+=("$(cat "$WORK/slurmctld.pid")")
/usr/sbin/slurmd -f "$SLURM_CONF"
for _ in $(seq 100); do [ -s "$WORK/slurmd.pid" ] && break; sleep 0.1; done
PIDS+=("$(cat "$WORK/slurmd.pid")")
for _ in $(seq 300); do
  sinfo -h -o '%T' 2>/dev/null | grep -qx idle && break
  sleep 0.2
done
sinfo -h -o '%T' | grep -qx idle || { echo "slurm_e2e: node never became idle: $(sinfo 2>&1)" >&2; exit 1; }

# A small sweep: 2 × 2 cells × 5 runs of a 10 s straight run.
cat > "$WORK/job/ci_slurm.toml" <<TOML
name = "ci_slurm"
base = "$ROOT/scenarios/straight.toml"
estimators = ["cascade", "ins-ekf"]
metrics = ["pos_rmse_m", "vel_rmse_mps"]
runs = 5
seed = 3
reference = "ins-ekf"
set = { "sim.duration_s" = 10.0, "metrics.steady_state_window_s" = [5.0, 10.0] }

[[axis]]
path = "gnss.sigma_m"
values = [1.0, 2.5]

[[axis]]
path = "gnss.rate_hz"
values = [1, 4]
TOML
cd "$WORK/job"
"$VDBENCH" sweep ci_slurm.toml --out local --no-plots --jobs 1 >/dev/null 2>local.err
export VDBENCH
jid=$(sbatch --parsable --array=0-3 "$ROOT/scripts/slurm/sweep.sbatch" ci_slurm.toml shards)
mid=$(sbatch --parsable --dependency=afterok:"$jid" "$ROOT/scripts/slurm/merge.sbatch" shards merged)
echo "slurm_e2e: array job $jid (4 tasks), merge job $mid"
for _ in $(seq 600); do
  [ -z "$(squeue -h -j "$jid,$mid" 2>/dev/null)" ] && break
  sleep 0.2
done
[ -z "$(squeue -h -j "$jid,$mid" 2>/dev/null)" ] || { echo "slurm_e2e: jobs still queued: $(squeue)" >&2; exit 1; }
n=$(ls shards/shard-*-of-0004.json 2>/dev/null | wc -l)
[ "$n" -eq 4 ] || { echo "slurm_e2e: $n of 4 shard files" >&2; exit 1; }
for f in table.csv table.md paired.csv axis_paired.csv; do
  cmp -s "local/$f" "merged/$f" || { echo "slurm_e2e: merged/$f differs from the local run" >&2; exit 1; }
done
echo "slurm_e2e: ok in $(( $(date +%s) - start )) s: a 4-task Slurm array and its merge job gave tables byte-identical to the local run"

#!/usr/bin/env bash
# One shard of a vdbench sweep per Slurm array task.
#
#   jid=$(sbatch --parsable --array=0-15 scripts/slurm/sweep.sbatch SWEEP.toml SHARD_DIR)
#   sbatch --dependency=afterok:$jid scripts/slurm/merge.sbatch SHARD_DIR OUT_DIR
#
# Each task runs `vdbench sweep SWEEP --shard-from slurm`: the shard index is
# SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN of SLURM_ARRAY_TASK_COUNT, so any
# consecutive --array range works (0-15 or 1-16). A failed or preempted task
# rerun with the same index writes the same shard (same seeds, same bits); the
# merge refuses missing, doubled or partial shards. SHARD_DIR must be on a file
# system every node sees. VDBENCH (default: vdbench on PATH) names the binary;
# every node must run the same build (the merge checks the code revision).
#SBATCH --job-name=vdbench-sweep
#SBATCH --cpus-per-task=1
#SBATCH --output=vdbench-sweep-%A_%a.out
set -euo pipefail
if [ "$#" -ne 2 ]; then
  echo "usage: sbatch --array=0-(N-1) $0 SWEEP.toml SHARD_DIR" >&2
  exit 2
fi
VDBENCH=${VDBENCH:-vdbench}
exec "$VDBENCH" sweep "$1" --shard-from slurm --shard-dir "$2" \
  --jobs "${SLURM_CPUS_PER_TASK:-1}"

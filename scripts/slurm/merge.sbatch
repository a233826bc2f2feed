#!/usr/bin/env bash
# Merges the shards of a vdbench sweep array job into its tables and plots
# (byte-identical to an unsharded run). Submit it after the array job:
#
#   sbatch --dependency=afterok:$jid scripts/slurm/merge.sbatch SHARD_DIR OUT_DIR
#
# The shards record the sweep file's path (relative to the directory the array
# was submitted from, which is where Slurm starts this job too).
#SBATCH --job-name=vdbench-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=vdbench-merge-%j.out
set -euo pipefail
if [ "$#" -ne 2 ]; then
  echo "usage: sbatch --dependency=afterok:JOBID $0 SHARD_DIR OUT_DIR" >&2
  exit 2
fi
VDBENCH=${VDBENCH:-vdbench}
exec "$VDBENCH" sweep merge "$1" --out "$2"

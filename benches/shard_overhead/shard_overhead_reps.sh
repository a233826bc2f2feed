#!/usr/bin/env bash
# Issue 14's sharding overhead, three repetitions at 400 and at 1000 runs per
# cell: benches/shard_overhead/shard_overhead.sh on scenarios/sweeps/gnss_rate.toml
# in 4 shards (release build, --jobs 1, no plots). BENCHMARKS.md ("Sweep
# shards") quotes it through scripts/docs/bench_tables.py shards.
#
#   cargo build --release -p vdbench && bash benches/shard_overhead/shard_overhead_reps.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
for runs in 400 1000; do
  for _ in 1 2 3; do
    bash benches/shard_overhead/shard_overhead.sh scenarios/sweeps/gnss_rate.toml 4 "$runs" 2>&1
  done
done

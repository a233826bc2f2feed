#!/usr/bin/env bash
# The sweep engine's memory per run: crates/sweep/examples/mem_probe.rs at
# 1,000 and 10,000 runs (1 and 2 jobs, and with cascade). BENCHMARKS.md and
# crates/sweep/README.md quote it through scripts/docs/bench_derived.py.
#
#   cargo build --release -p vdbench-sweep --example mem_probe && bash benches/sweep_memory.sh
set -euo pipefail
cd "$(dirname "$0")/.."
for args in "1000 1" "10000 1" "10000 2" "1000 1 cascade" "10000 1 cascade"; do
  echo "\$ mem_probe $args"
  # shellcheck disable=SC2086 # the arguments are words
  target/release/examples/mem_probe $args
done

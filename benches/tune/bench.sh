#!/usr/bin/env bash
# The timed `vdbench tune` of BENCHMARKS.md (issue 17): one parameter on a
# 20-value grid, the three thesis scenarios, 50 seeds, one pass, a fresh
# store; prints /usr/bin/time's line and the evaluation count.
#
#   cargo build --release -p vdbench && bash benches/tune/bench.sh [BIN]
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN=${1:-target/release/vdbench}
STORE=$(mktemp -d)
trap 'rm -rf "$STORE"' EXIT
/usr/bin/time -f 'wall %e s, user %U s, sys %S s, maxrss %M kB' "$BIN" tune \
  scenarios/straight.toml scenarios/forward_backward_forward.toml scenarios/circle.toml \
  --estimator cascade --set 'estimators.cascade.body_q.jerk_psd=[0.003,0.003,1e-6]' \
  --param 'body_q.jerk_psd[2]=log:1e-8..1e2:20' --objective heading_rmse_deg \
  --runs 50 --passes 1 --jobs 2 --store "$STORE/store" 2>&1 | grep -E 'wall|Evaluations'

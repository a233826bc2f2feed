#!/usr/bin/env bash
# The CPU cost of sharding (issue 14). Runs a sweep once unsharded and once as
# N shards plus the merge, and prints the total CPU time (user + sys, from
# /usr/bin/time) of each and their ratio. Plots are off in both (they are the
# same work either way).
#
#   bash benches/shard_overhead/shard_overhead.sh [SWEEP] [N] [RUNS]
set -euo pipefail
cd "$(dirname "$0")/../.."
SWEEP=${1:-scenarios/sweeps/gnss_rate.toml}
N=${2:-4}
RUNS=${3:-200}
B=target/release/vdbench
[ -x "$B" ] || cargo build --release -p vdbench
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
cpu() { # prints user+sys seconds of the command
  /usr/bin/time -f "%U %S" -o "$T/t" "$@" >/dev/null 2>"$T/err" || { cat "$T/err" >&2; exit 1; }
  awk '{print $1 + $2}' "$T/t"
}
whole=$(cpu "$B" sweep "$SWEEP" --runs "$RUNS" --jobs 1 --no-plots --out "$T/whole")
sharded=0
for k in $(seq 0 $((N - 1))); do
  c=$(cpu "$B" sweep "$SWEEP" --runs "$RUNS" --jobs 1 --shard "$k/$N" --shard-dir "$T/shards")
  sharded=$(awk -v a="$sharded" -v b="$c" 'BEGIN{print a + b}')
done
m=$(cpu "$B" sweep merge "$T/shards" --no-plots --out "$T/merged")
total=$(awk -v a="$sharded" -v b="$m" 'BEGIN{print a + b}')
cmp -s "$T/whole/table.csv" "$T/merged/table.csv" || { echo "merged table differs" >&2; exit 1; }
echo "sweep $SWEEP, $RUNS runs per cell, $N shards (release build, --jobs 1, no plots)"
echo "unsharded CPU: ${whole} s"
echo "sharded CPU:   ${sharded} s in $N shards + ${m} s merge = ${total} s"
awk -v a="$total" -v b="$whole" 'BEGIN{printf "overhead: %+.1f %%\n", 100 * (a / b - 1)}'

#!/usr/bin/env bash
# Long runs: peak memory of long `vdbench run`s (the "Maximum resident set
# size" of /usr/bin/time -v) with wall time and output size (issue 11).
# BENCHMARKS.md ("Memory and long runs") quotes its lines. The cost of many
# forcing segments is the criterion bench
#   cargo bench -p vdbench-sim --bench simulate -- forcing
#
#   cargo build --release --bin vdbench && benches/long_runs/run.sh [BIN]
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN=${1:-target/release/vdbench}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
online='--estimators cascade,naive-ca,ins-ekf'

measure() { # label, then the vdbench arguments
  local label=$1; shift
  /usr/bin/time -v "$BIN" "$@" >"$OUT/stdout" 2>"$OUT/time" || { cat "$OUT/time" >&2; exit 1; }
  local rss wall
  rss=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$OUT/time")
  wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {print $2}' "$OUT/time")
  printf '%-46s peak RSS %8d KiB (%6.1f MiB), wall %s, files %s\n' "$label" "$rss" \
    "$(echo "$rss / 1024" | bc -l)" "$wall" "$(du -sh "$OUT/run" | cut -f1)"
  rm -rf "$OUT/run"
}

measure "60 s circle, 3 online estimators" run scenarios/circle.toml $online --out "$OUT/run"
# Unthinned, the 24 h run writes about 2 GB (`--write-every 1`); add it back where the disk allows.
measure "24 h circle, --write-every 20" run scenarios/circle.toml $online \
  --set sim.duration_s=86400 --write-every 20 --out "$OUT/run"
measure "25,000 s circle, all four (the ins-rts limit)" run scenarios/circle.toml \
  --set sim.duration_s=25000 --write-every 100 --out "$OUT/run"
[ "${LONGEST:-0}" = 1 ] && measure "500,000 s circle (longest accepted), online" \
  run scenarios/circle.toml $online --set sim.duration_s=500000 --write-every 1000 --out "$OUT/run"
true

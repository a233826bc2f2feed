#!/usr/bin/env bash
# Wall and CPU time of a sweep whose estimator is an external Python process
# (examples/external/cv_kf_sweep.toml: 2 cells x 20 runs, one python3 process
# per run) with --jobs 1 and --jobs 2, and whether the two tables are
# byte-identical. BENCHMARKS.md ("External estimators") quotes its output.
#
#   cargo build --release --bin vdbench && bash benches/external/sweep_jobs.sh [BIN]
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN=${1:-target/release/vdbench}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
for jobs in 1 2; do
  /usr/bin/time -f "--jobs $jobs: wall %e s, user %U s, sys %S s" \
    "$BIN" sweep examples/external/cv_kf_sweep.toml --no-plots --jobs "$jobs" --out "$OUT/j$jobs" \
    >/dev/null 2>"$OUT/time$jobs" || { cat "$OUT/time$jobs" >&2; exit 1; }
  tail -n 1 "$OUT/time$jobs"
done
t1=$(find "$OUT/j1" -name table.csv | head -n 1)
t2=$(find "$OUT/j2" -name table.csv | head -n 1)
if cmp -s "$t1" "$t2"; then echo "table.csv: byte-identical for --jobs 1 and 2"; else echo "table.csv: DIFFERS between --jobs 1 and 2"; exit 1; fi

#!/usr/bin/env bash
# The FilterPy peer comparison (BENCHMARKS.md, "Against FilterPy").
#
# 1. installs FilterPy and NumPy into benches/peer/.venv (git-ignored),
# 2. exports a seeded simulator stream and the Rust cascade's estimates to CSV
#    and times the Rust cascade on it (the `peer_export` bench),
# 3. runs the same cascade written with FilterPy on the same CSV, checks it
#    reproduces the Rust estimates to 1e-6 and times it,
# 4. prints the per-iteration medians and two ratios: FilterPy against the
#    default (Structured) Rust path, what a user would pick instead, and
#    against the Rust Dense path, the same algorithm on the same dense
#    matrices. Both sides get the same number of timed replays (REPS).
#
# Usage: benches/peer/run.sh [straight|circle] [seed]
# Environment: REPS (timed replays of the whole stream on each side, default 100).
# Environment: CARGO_TARGET_DIR is honoured; PYTHON picks the interpreter
# that creates the venv (default python3).
set -euo pipefail
cd "$(dirname "$0")/../.."
scenario="${1:-straight}"
seed="${2:-1}"
reps="${REPS:-100}"
venv=benches/peer/.venv
out="$(mktemp -d "${TMPDIR:-/tmp}/vdbench-peer.XXXXXX")"
trap 'rm -rf "$out"' EXIT

if [ ! -x "$venv/bin/python" ]; then
    "${PYTHON:-python3}" -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check "filterpy==2.0.0" "numpy>=1.24"

rust_out="$(cargo bench --quiet -p vdbench-estimator --bench peer_export -- \
    --out "$out" --scenario "$scenario" --seed "$seed" --reps "$reps")"
rust_line="$(grep '^rust cascade:' <<<"$rust_out")"
dense_line="$(grep '^rust cascade-dense:' <<<"$rust_out")"
echo "$rust_line"
echo "$dense_line"
peer_out="$("$venv/bin/python" benches/peer/cascade_filterpy.py "$out" --reps "$reps")" || {
    echo "$peer_out"
    exit 1
}
echo "$peer_out"
peer_line="$(grep '^filterpy cascade:' <<<"$peer_out")"

median() { sed -n 's/.*median_ns_per_iteration=\([0-9.]*\).*/\1/p' <<<"$1"; }
minimum() { sed -n 's/.* min=\([0-9.]*\).*/\1/p' <<<"$1"; }
rust_ns="$(median "$rust_line")"
dense_ns="$(median "$dense_line")"
peer_ns="$(median "$peer_line")"
rust_min="$(minimum "$rust_line")"
dense_min="$(minimum "$dense_line")"
peer_min="$(minimum "$peer_line")"
awk -v r="$rust_ns" -v d="$dense_ns" -v p="$peer_ns" -v n="$reps" \
    -v rm="$rust_min" -v dm="$dense_min" -v pm="$peer_min" 'BEGIN {
    printf "per iteration (median of %d replays each): rust structured %.1f ns, rust dense %.1f ns, filterpy %.1f ns\n", n, r, d, p
    printf "ratio filterpy / rust structured (what a user would pick instead): %.1fx (target >= 40x)\n", p / r
    printf "ratio filterpy / rust dense (the same algorithm): %.1fx\n", p / d
    printf "the same ratios of the minima (least disturbed replays): %.1fx structured, %.1fx dense\n", pm / rm, pm / dm
}'

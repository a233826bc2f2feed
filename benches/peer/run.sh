#!/usr/bin/env bash
# The FilterPy peer comparison (BENCHMARKS.md, "Against FilterPy").
#
# 1. installs FilterPy and NumPy into benches/peer/.venv (git-ignored),
# 2. exports a seeded simulator stream and the Rust cascade's estimates to CSV
#    and times the Rust cascade on it (the `peer_export` bench),
# 3. runs the same cascade written with FilterPy on the same CSV, checks it
#    reproduces the Rust estimates to 1e-6 and times it,
# 4. prints both per-iteration medians and their ratio.
#
# Usage: benches/peer/run.sh [straight|circle] [seed]
# Environment: CARGO_TARGET_DIR is honoured; PYTHON picks the interpreter
# that creates the venv (default python3).
set -euo pipefail
cd "$(dirname "$0")/../.."
scenario="${1:-straight}"
seed="${2:-1}"
venv=benches/peer/.venv
out="$(mktemp -d "${TMPDIR:-/tmp}/vdbench-peer.XXXXXX")"
trap 'rm -rf "$out"' EXIT

if [ ! -x "$venv/bin/python" ]; then
    "${PYTHON:-python3}" -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check "filterpy==2.0.0" "numpy>=1.24"

rust_line="$(cargo bench --quiet -p vdbench-estimator --bench peer_export -- \
    --out "$out" --scenario "$scenario" --seed "$seed" --reps 300 | grep '^rust cascade:')"
echo "$rust_line"
peer_out="$("$venv/bin/python" benches/peer/cascade_filterpy.py "$out" --reps 5)" || {
    echo "$peer_out"
    exit 1
}
echo "$peer_out"
peer_line="$(grep '^filterpy cascade:' <<<"$peer_out")"

median() { sed -n 's/.*median_ns_per_iteration=\([0-9.]*\).*/\1/p' <<<"$1"; }
rust_ns="$(median "$rust_line")"
peer_ns="$(median "$peer_line")"
awk -v r="$rust_ns" -v p="$peer_ns" 'BEGIN {
    printf "per iteration: rust %.1f ns, filterpy %.1f ns, ratio %.0fx (target >= 40x)\n", r, p, p / r
}'

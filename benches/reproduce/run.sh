#!/usr/bin/env bash
# Wall and CPU time of `vdbench reproduce` (every figure, every sweep of
# scenarios/sweeps/, the calibration and CLAIMS.md) with the release binary,
# and whether what it writes is byte-identical to the committed results/
# (meta.json files differ by their provenance and are left out; so is the
# sweeps' resume store). results/README.md ("Time") quotes its output.
#
#   cargo build --release --bin vdbench && bash benches/reproduce/run.sh [BIN] [JOBS]
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN=${1:-target/release/vdbench}
JOBS=${2:-2}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
/usr/bin/time -f "vdbench reproduce --jobs $JOBS: wall %e s, user %U s, sys %S s, max RSS %M kB" \
  "$BIN" reproduce --out "$OUT" --jobs "$JOBS" >/dev/null 2>"$OUT/stderr" || { tail -n 20 "$OUT/stderr" >&2; exit 1; }
tail -n 1 "$OUT/stderr"
for part in tables figures CLAIMS.md; do
  if diff -rq -x meta.json -x store "results/$part" "$OUT/$part" >"$OUT/diff" 2>&1; then
    echo "$part: byte-identical to results/$part"
  else
    echo "$part: DIFFERS from results/$part:"; head -n 20 "$OUT/diff"
  fi
done

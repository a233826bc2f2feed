#!/usr/bin/env bash
# Compares `vdbench score` with evo's `evo_ape` (PyPI) on a run's TUM files:
# the position RMSE must agree (evo scores 3D translation; vdbench's TUM has
# z = 0, so both are the 2D position error; both associate nearest
# timestamps within 0.01 s, no alignment). Not part of CI (it needs PyPI).
#
#   benches/evo/check.sh [scenario] [seed] [estimator]     (default straight 1 ins-ekf)
#   VDBENCH=target/debug/vdbench benches/evo/check.sh      (an already built binary)
set -euo pipefail
cd "$(dirname "$0")/../.."
scenario=${1:-straight}
seed=${2:-1}
est=${3:-ins-ekf}
venv=${EVO_VENV:-benches/evo/.venv}
VDBENCH=${VDBENCH:-cargo run -q --release -p vdbench --}
if [ ! -x "$venv/bin/evo_ape" ]; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install -q evo
fi
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
$VDBENCH run "scenarios/$scenario.toml" --seed "$seed" --out "$out" >/dev/null
$VDBENCH score "$out/estimates/$est.tum" --truth "$out" \
    --scenario "scenarios/$scenario.toml" --json "$out/score.json" >/dev/null
ours=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['estimators']['$est']['pos_rmse_m'])" "$out/score.json")
run=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['estimators']['$est']['pos_rmse_m'])" "$out/metrics.json")
"$venv/bin/evo_ape" tum "$out/truth.tum" "$out/estimates/$est.tum" --t_max_diff 0.01 \
    --save_results "$out/ape.zip" --no_warnings >/dev/null
evo=$("$venv/bin/python" -c "
import sys, zipfile, json
z = zipfile.ZipFile(sys.argv[1])
print(json.loads(z.read('stats.json'))['rmse'])" "$out/ape.zip")
echo "$scenario seed $seed $est: pos_rmse_m  run $run  score(tum) $ours  evo_ape $evo"
python3 -c "
import sys
a, b = float(sys.argv[1]), float(sys.argv[2])
d = abs(a - b)
print('difference vdbench score - evo_ape: %.3e m' % d)
sys.exit(0 if d <= 1e-9 * max(1.0, b) else 1)" "$ours" "$evo"

#!/usr/bin/env python3
"""Prints results/README.md's table "Numbers quoted above": for each row,
`vdbench run SCENARIO --seed N --estimators cascade,ins-ekf --set …` for
N = 1…20, and the mean ± standard deviation over the seeds of metrics.json's
`vel_ss_ratio`, `vel_u_rmse_mps` and `vel_v_rmse_mps`.

Usage: python3 scripts/docs/seeds_table.py [SEEDS]   (default 20)
Environment: VDBENCH, the binary (default target/release/vdbench; regen.py
builds it). Python standard library only (scripts/docs/commands.tsv;
docs/GENERATED.md).
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
BETA = "estimators.cascade.beta=1.35"
# (label, scenario file, --set overrides, whether ins-ekf differs from the row above)
ROWS = [
    ("straight, β = 1", "straight", [], True),
    ("straight, β = 1.35", "straight", [BETA], False),
    ("straight, GNSS 8 Hz", "straight", ["gnss.rate_hz=8"], True),
    ("forward-backward-forward, β = 1", "forward_backward_forward", [], True),
    ("forward-backward-forward, β = 1.35", "forward_backward_forward", [BETA], False),
    ("circle, β = 1", "circle", [], True),
    ("circle, β = 1.35", "circle", [BETA], False),
    ('circle, β = 1.35, `body_frame = "rotating"`', "circle", [BETA, "estimators.cascade.body_frame=rotating"], None),
]
METRICS = ["vel_ss_ratio", "vel_u_rmse_mps", "vel_v_rmse_mps"]


def runs(binary, scenario, sets, seeds, estimators, tmp):
    """{estimator: {metric: [value per seed]}}."""
    out = {e: {m: [] for m in METRICS} for e in estimators}
    for seed in range(1, seeds + 1):
        d = os.path.join(tmp, f"{scenario}-{len(sets)}-{seed}")
        cmd = [binary, "run", f"scenarios/{scenario}.toml", "--seed", str(seed), "--estimators", ",".join(estimators), "--out", d]
        for s in sets:
            cmd += ["--set", s]
        subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
        with open(os.path.join(d, "metrics.json"), encoding="utf-8") as f:
            metrics = json.load(f)["estimators"]
        for e in estimators:
            for m in METRICS:
                out[e][m].append(float(metrics[e][m]))
    return out


def main():
    seeds = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    binary = os.environ.get("VDBENCH", "target/release/vdbench")
    print(f"| scenario, setting | cascade `vel_ss_ratio` | ins-ekf `vel_ss_ratio` | cascade surge / sway RMSE (m/s) | ins-ekf surge / sway RMSE (m/s) |")
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory(prefix="vdbench-seeds.") as tmp:
        for label, scenario, sets, ekf in ROWS:
            estimators = ["cascade", "ins-ekf"] if ekf is not None else ["cascade"]
            r = runs(binary, scenario, sets, seeds, estimators, tmp)
            ratio = lambda e: f"{statistics.mean(r[e]['vel_ss_ratio']):.3f} ± {statistics.stdev(r[e]['vel_ss_ratio']):.3f}"
            rmse = lambda e: f"{statistics.mean(r[e]['vel_u_rmse_mps']):.2f} / {statistics.mean(r[e]['vel_v_rmse_mps']):.2f}"
            if ekf is None:
                print(f"| {label} | {ratio('cascade')} | — | {rmse('cascade')} | — |")
            elif ekf:
                print(f"| {label} | {ratio('cascade')} | {ratio('ins-ekf')} | {rmse('cascade')} | {rmse('ins-ekf')} |")
            else:
                print(f"| {label} | {ratio('cascade')} | (same) | {rmse('cascade')} | (same) |")
    print()
    print(f"(± is the standard deviation over the {seeds} seeds, 1–{seeds}; RMSE columns are means over the seeds.)")


if __name__ == "__main__":
    main()

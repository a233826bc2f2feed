#!/usr/bin/env python3
"""Prints the "Held out against ins-ekf" table of crates/estimator/README.md
from results/tables/q_held_out_{slalom,figure_eight}/table.csv and the sweep
files' cells (scenarios/sweeps/q_held_out_*.toml), with the issue-17 targets:
velocity RMSE ≤ 1.5 × ins-ekf's and heading RMSE ≤ 2°.

Usage: python3 scripts/docs/held_out_table.py (scripts/docs/commands.tsv;
docs/GENERATED.md). Python standard library only (3.11+: tomllib).
"""
import csv
import os
import sys
import tomllib

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
VEL_RATIO_MAX = 1.5
HEADING_MAX_DEG = 2.0


def cells(scenario):
    path = os.path.join(ROOT, "scenarios", "sweeps", f"q_held_out_{scenario}.toml")
    with open(path, "rb") as f:
        sweep = tomllib.load(f)
    return sweep["axis"][0]["cells"]


def table(scenario):
    path = os.path.join(ROOT, "results", "tables", f"q_held_out_{scenario}", "table.csv")
    out = {}
    with open(path, newline="", encoding="utf-8") as f:
        for r in csv.DictReader(f):
            if int(r["n_nan"]) != 0:
                sys.exit(f"{path}: {r['condition']} {r['estimator']} {r['metric']}: NaN runs")
            out[(r["condition"], r["estimator"], r["metric"])] = (float(r["mean"]), int(r["n"]))
    return out


def mark(ok):
    return "✓" if ok else "✗"


def main():
    print("| scenario | cell (sweep file label) | Q (x, y, ψ) and variants | cascade vel RMSE [m/s] | ins-ekf | ratio | cascade heading [°] |")
    print("|---|---|---|---|---|---|---|")
    runs = set()
    for scenario in ("slalom", "figure_eight"):
        t = table(scenario)
        for cell in cells(scenario):
            label = cell["label"]
            sets = cell["set"]
            q = sets["estimators.cascade.body_q.jerk_psd"]
            extra = [f"{k.split('.')[-1]} = {v}" for k, v in sets.items() if not k.endswith("jerk_psd")]
            what = "(" + ", ".join(f"{x:g}" for x in q) + ")" + ("; " + ", ".join(extra) if extra else "")
            vel, n = t[(label, "cascade", "vel_rmse_mps")]
            ekf, _ = t[(label, "ins-ekf", "vel_rmse_mps")]
            head, _ = t[(label, "cascade", "heading_rmse_deg")]
            runs.add(n)
            ratio = vel / ekf
            print(
                f"| {scenario} | {label} | {what} | {vel:.4f} | {ekf:.4f} | {ratio:.3f} {mark(ratio <= VEL_RATIO_MAX)}"
                f" | {head:.3f} {mark(head <= HEADING_MAX_DEG)} |"
            )
    print()
    print(f"({'/'.join(str(n) for n in sorted(runs))} runs per cell, means; ✓/✗: velocity ratio ≤ {VEL_RATIO_MAX},"
          f" heading ≤ {HEADING_MAX_DEG}°.)")


if __name__ == "__main__":
    main()

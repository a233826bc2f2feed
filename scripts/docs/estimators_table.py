#!/usr/bin/env python3
"""Prints the estimator comparison of results/ESTIMATORS.md (default) or the
"Which estimator to trust" paragraph of README.md (--readme), from committed
generated files only:

* results/tables/estimators_{straight,fbf,circle}/table.csv and bound.csv
  (`vdbench reproduce`, 200 runs per scenario);
* results/generated/variants.md (`cargo run --release -p vdbench-sweep
  --example variants 30`) for the circle's sway bias and the improvement
  preset.

Usage: python3 scripts/docs/estimators_table.py [--readme]
(scripts/docs/commands.tsv; docs/GENERATED.md). Python standard library only.
"""
import csv
import os
import re
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
SCENARIOS = [("straight", "straight"), ("fbf", "forward-backward-forward"), ("circle", "circle")]
ESTIMATORS = ["cascade", "naive-ca", "ins-ekf", "ins-rts"]


def table(sweep):
    """{(estimator, metric): row} of a sweep's table.csv (one cell)."""
    path = os.path.join(ROOT, "results", "tables", sweep, "table.csv")
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    axes = list(rows[0])[: list(rows[0]).index("estimator")]
    cells = {tuple(r[k] for k in axes) for r in rows}
    if len(cells) != 1:
        sys.exit(f"{path}: expected one cell, found {len(cells)}")
    out = {}
    for r in rows:
        out[(r["estimator"], r["metric"])] = r
    return out


def bound(sweep):
    path = os.path.join(ROOT, "results", "tables", sweep, "bound.csv")
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    if len(rows) != 1:
        sys.exit(f"{path}: expected one row")
    return {k: float(v) for k, v in rows[0].items() if k in ("pos_rmse_m", "vel_rmse_mps")}


def variants():
    """{scenario: {label: [mean of each column]}} from results/generated/variants.md."""
    path = os.path.join(ROOT, "results", "generated", "variants.md")
    out, scenario = {}, None
    with open(path, encoding="utf-8") as f:
        for line in f:
            m = re.match(r"### (\S+)", line)
            if m:
                scenario = m.group(1)
                out[scenario] = {}
            elif scenario and line.startswith("| ") and "±" in line:
                cells = [c.strip() for c in line.strip().strip("|").split("|")]
                out[scenario][cells[0]] = [float(c.split("±")[0]) for c in cells[1:]]
    head = open(path, encoding="utf-8").readline()
    seeds = re.search(r"seeds (\d+)–(\d+)", head)
    if not seeds or not {"straight", "circle"} <= set(out):
        sys.exit(f"{path}: not the output of the variants example")
    return out, int(seeds.group(2)) - int(seeds.group(1)) + 1


def mean(t, est, metric):
    r = t[(est, metric)]
    if int(r["n_nan"]) != 0:
        sys.exit(f"{est} {metric}: {r['n_nan']} NaN runs of {r['n']}")
    return float(r["mean"])


def ci(t, est, metric, digits):
    r = t[(est, metric)]
    f = f"{{:.{digits}f}}"
    return f"{f.format(float(r['mean']))} [{f.format(float(r['ci_low']))}, {f.format(float(r['ci_high']))}]"


def estimators_md():
    runs = set()
    lines = [
        "| scenario | estimator | pos RMSE (m) | vel RMSE (m/s) | NEES pos (ideal 2) | NEES vel (ideal 2) |",
        "|---|---|---|---|---|---|",
    ]
    tables = {}
    for sweep, label in SCENARIOS:
        t = table(f"estimators_{sweep}")
        tables[sweep] = t
        for i, est in enumerate(ESTIMATORS):
            runs.add(t[(est, "pos_rmse_m")]["n"])
            lines.append(
                f"| {label if i == 0 else ''} | {est} | {ci(t, est, 'pos_rmse_m', 3)} | {ci(t, est, 'vel_rmse_mps', 3)}"
                f" | {mean(t, est, 'nees_pos'):.2f} | {mean(t, est, 'nees_vel'):.2f} |"
            )
        b = bound(f"estimators_{sweep}")
        lines.append(f"| | ins-ekf model steady state | {b['pos_rmse_m']:.3f} | {b['vel_rmse_mps']:.3f} | | |")
    # Derived figures the commentary quotes.
    ekf_nees = [mean(t, "ins-ekf", m) for t in tables.values() for m in ("nees_pos", "nees_vel")]
    ekf_over = [
        100 * (mean(tables[s], "ins-ekf", m) / bound(f"estimators_{s}")[m] - 1)
        for s, _ in SCENARIOS
        for m in ("pos_rmse_m", "vel_rmse_mps")
    ]
    gnss = [mean(t, "ins-ekf", "gnss_rmse_m") for t in tables.values()]
    straight_cascade = [mean(tables["straight"], "cascade", m) / 2 for m in ("nees_pos", "nees_vel")]
    circle_vel = mean(tables["circle"], "cascade", "nees_vel") / 2
    span = lambda lo, hi, d: f"{lo:.{d}f}" if f"{lo:.{d}f}" == f"{hi:.{d}f}" else f"{lo:.{d}f}–{hi:.{d}f}"
    lines += [
        "",
        f"({'/'.join(sorted(runs))} runs per scenario, mean [95 % CI]; NEES is the mean over runs.) Derived:",
        f"`ins-ekf`'s NEES is within {100 * max(abs(x / 2 - 1) for x in ekf_nees):.0f} % of 2 everywhere and its"
        f" RMSE {span(min(ekf_over), max(ekf_over), 1)} % above its model steady state; raw GNSS has a position"
        f" RMSE of {span(min(gnss), max(gnss), 2)} m; the cascade's NEES is"
        f" {span(min(straight_cascade), max(straight_cascade), 1)}× the ideal on the straight line and {circle_vel:.0f}× in velocity on the circle.",
    ]
    return "\n".join(lines) + "\n"


def readme_md():
    t = table("estimators_straight")
    b = bound("estimators_straight")
    v, seeds = variants()
    ekf_pos, ekf_vel = mean(t, "ins-ekf", "pos_rmse_m"), mean(t, "ins-ekf", "vel_rmse_mps")
    over = max(ekf_pos / b["pos_rmse_m"], ekf_vel / b["vel_rmse_mps"]) - 1
    d_pos = mean(t, "cascade", "pos_rmse_m") - ekf_pos
    d_vel = mean(t, "cascade", "vel_rmse_mps") - ekf_vel
    sway = v["circle"]["faithful default"][5]
    pre = {s: (v[s]["improved preset"][1], v[s]["ins-ekf"][1]) for s in ("straight", "circle")}
    return (
        f"**Which estimator to trust** (straight line, 1 Hz GNSS σ 2.5 m, {t[('ins-ekf', 'pos_rmse_m')]['n']} seeds;"
        f" results/ESTIMATORS.md): `ins-ekf` comes within {100 * over:.0f} % of its own model's steady state"
        f" ({ekf_pos:.2f} m vs {b['pos_rmse_m']:.2f} m, {ekf_vel:.2f} vs {b['vel_rmse_mps']:.2f} m/s — close to a"
        " tautology for a filter tuned to that model; the floor of the simulated motion is in each sweep's"
        f" `crb.csv`) and is consistent (NEES {mean(t, 'ins-ekf', 'nees_pos'):.2f} and"
        f" {mean(t, 'ins-ekf', 'nees_vel'):.2f} for 2 dof); the thesis-faithful cascade is {d_pos:.2f} m and"
        f" {d_vel:.2f} m/s worse and overconfident (NEES {mean(t, 'cascade', 'nees_pos'):.1f} and"
        f" {mean(t, 'cascade', 'nees_vel'):.1f}), and on the circle its sway is biased by {sway:+.2f} m/s"
        f" ({seeds} seeds, `variants` example) because eq. 12 integrates the centripetal acceleration. The named"
        " improvement preset (`scenarios/variants/`: rotating body frame, each fix used once) brings the"
        f" cascade's velocity RMSE to `ins-ekf`'s ({pre['straight'][0]:.3f} vs {pre['straight'][1]:.3f} m/s on"
        f" straight, {pre['circle'][0]:.3f} vs {pre['circle'][1]:.3f} m/s on the circle, {seeds} seeds;"
        " `crates/estimator/README.md`, \"Variants\").\n"
    )


if __name__ == "__main__":
    sys.stdout.write(readme_md() if sys.argv[1:] == ["--readme"] else estimators_md())

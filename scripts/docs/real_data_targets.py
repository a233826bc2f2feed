#!/usr/bin/env python3
"""Prints the issue-10 targets table of results/real_data/README.md from the
generated replay reports (results/REAL_DATA.md, results/real_data/
experiment_*.md) and the es-ins simulation sweeps (results/tables/
es_ins_{straight,fbf,circle}/table.csv), so every ratio and verdict is
computed, not copied.

Usage: python3 scripts/docs/real_data_targets.py (scripts/docs/commands.tsv;
docs/GENERATED.md). Python standard library only.
"""
import csv
import os
import re
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


def report(rel):
    """(results {estimator: {column: (mean, lo, hi)}}, raw GNSS RMSE, 3σ rows)."""
    text = open(os.path.join(ROOT, rel), encoding="utf-8").read()
    sec = text.split("## Results", 1)[1].split("\n## ", 1)[0]
    lines = [l for l in sec.splitlines() if l.startswith("|")]
    header = [c.strip().strip("`") for c in lines[0].strip("|").split("|")]
    results = {}
    for l in lines[2:]:
        cells = [c.strip() for c in l.strip().strip("|").split("|")]
        if len(cells) != len(header) or not re.match(r"-?\d", cells[1]):
            break
        row = {}
        for name, cell in zip(header[1:], cells[1:]):
            m = re.match(r"(-?[\d.]+) \[(-?[\d.]+), (-?[\d.]+)\]", cell)
            if m:
                row[name] = tuple(m.groups())
        results[cells[0]] = row
    raw = re.search(r"Raw GNSS RMSE \(the degraded fixes against the reference\): ([\d.]+)", text)
    sigma = {}
    if "## GNSS outage: error inside the filter's own 3σ" in text:
        part = text.split("## GNSS outage: error inside the filter's own 3σ", 1)[1]
        for m in re.finditer(r"^\| `([^`]+)` \| (\d+) \| ([\d.]+) % \| ([\d.]+) \|", part, re.M):
            sigma[m.group(1)] = (int(m.group(2)), m.group(3), m.group(4))
    if "es-ins" not in results or not raw:
        sys.exit(f"{rel}: no es-ins results row or raw GNSS line")
    return results, raw.group(1), sigma


def sweep(name):
    path = os.path.join(ROOT, "results", "tables", name, "table.csv")
    with open(path, newline="", encoding="utf-8") as f:
        return {(r["estimator"], r["metric"]): float(r["mean"]) for r in csv.DictReader(f)}


def ci(t):
    return f"{t[0]} [{t[1]}, {t[2]}]"


def verdict(ok):
    return "met" if ok else "**missed**"


def main():
    drive, drive_raw, _ = report("results/REAL_DATA.md")
    a, a_raw, _ = report("results/real_data/experiment_a.md")
    b, _, b_sigma = report("results/real_data/experiment_b.md")
    clean, _, _ = report("results/real_data/experiment_b_clean.md")
    es = drive["es-ins"]
    dr = float(es["dr_rmse_m"][0]) / float(drive_raw)
    vel = float(es["vel_rmse_mps"][0])
    nees = float(es["nees_pos"][0])
    a_dr = float(a["es-ins"]["dr_rmse_m"][0]) / float(a_raw)
    a_pos = float(a["es-ins"]["pos_rmse_m"][0]) / float(a_raw)
    n, inside, worst = b_sigma["es-ins"]
    rise = 100 * (float(b["es-ins"]["pos_rmse_m"][0]) / float(clean["es-ins"]["pos_rmse_m"][0]) - 1)
    sims, within, sim_nees = [], True, []
    for name, label in (("straight", "straight"), ("fbf", "fbf"), ("circle", "circle")):
        t = sweep(f"es_ins_{name}")
        dp = 100 * (t[("es-ins", "pos_rmse_m")] / t[("ins-ekf", "pos_rmse_m")] - 1)
        dv = 100 * (t[("es-ins", "vel_rmse_mps")] / t[("ins-ekf", "vel_rmse_mps")] - 1)
        within &= dp <= 10 and dv <= 10
        sims.append(f"{label} {dp:+.1f} % / {dv:+.1f} %")
        sim_nees.append(t[("es-ins", "nees_pos")])
    rows = [
        ("shared drive, `--estimators es-ins --vehicle wheeled`: DR RMSE ≤ 0.60 × raw GNSS",
         f"{ci(es['dr_rmse_m'])} m vs {drive_raw} m raw = **{dr:.3f} ×**", verdict(dr <= 0.60)),
        ("shared drive: velocity RMSE ≤ 0.40 m/s", f"**{ci(es['vel_rmse_mps'])}** m/s", verdict(vel <= 0.40)),
        ("shared drive: position NEES in [1, 4]", f"**{ci(es['nees_pos'])}**", verdict(1 <= nees <= 4)),
        ("(a) cut in motion at 120 s, IMU 10 Hz: ≤ 0.70 × raw GNSS",
         f"DR {ci(a['es-ins']['dr_rmse_m'])} m vs {a_raw} m = **{a_dr:.3f} ×** (position"
         f" {a['es-ins']['pos_rmse_m'][0]} m = {a_pos:.3f} ×)", verdict(a_dr <= 0.70)),
        ("(b) 30 s outage [300, 330) s: error inside own 3σ on ≥ 95 %",
         f"**{inside} %** of the {n} outage estimates (seed 1), max error {worst} m",
         verdict(float(inside) >= 95) + " (one seed)"),
        ("(b) outliers (5 % at 30 m) raise position RMSE ≤ 15 %",
         f"{ci(b['es-ins']['pos_rmse_m'])} m vs {ci(clean['es-ins']['pos_rmse_m'])} m clean = **{rise:+.1f} %**",
         verdict(rise <= 15)),
        ("simulation: within 10 % of ins-ekf, position / velocity", ", ".join(sims), verdict(within)),
        ("simulation: NEES in [1.5, 2.5]", ", ".join(f"{x:.3f}" for x in sim_nees),
         verdict(all(1.5 <= x <= 2.5 for x in sim_nees))),
    ]
    print('| target (issue 10, "Must show") | measured | verdict |')
    print("|---|---|---|")
    for r in rows:
        print("| " + " | ".join(r) + " |")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Prints the targets tables of results/real_data/README.md from the
generated replay reports (results/REAL_DATA.md, results/real_data/*.md),
so every ratio, coverage and verdict is computed, not copied:

  --targets       the issue-22 targets (honest rules: no reference in the
                  estimators' inputs, the GNSS they fuse, causal, coverage)
  --before-after  the same runs before issue 22 (the reports as committed at
                  BEFORE_REV, whose front end fitted the mount to the
                  reference and seeded the heading from the RTK velocity)
                  beside today's
  --walk          the walk both ways (issue 23): its .pos alone, degraded
                  into a low-cost receiver, and its raw files with the
                  receiver's own NAV-PVT as the GNSS, the .pos the reference

Usage: python3 scripts/docs/real_data_targets.py --targets|--before-after|--walk
(scripts/docs/commands.tsv; docs/GENERATED.md). Python standard library and
git only.
"""
import os
import re
import subprocess
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
# The last revision whose real-data reports were made with the leaky front end.
BEFORE_REV = "971a39b"


def parse(text, rel):
    """(results {estimator: {column: (mean, lo, hi)}}, raw GNSS RMSE, coverage %, 3σ rows)."""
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
            one = re.fullmatch(r"(-?[\d.]+)", cell)
            if m:
                row[name] = tuple(m.groups())
            elif one:  # a report of one seed: the value alone
                row[name] = (one.group(1),)
        results[cells[0]] = row
    raw = re.search(r"Raw GNSS RMSE \(the (?:degraded|fused) fixes against the reference[^)]*\): ([\d.]+)", text)
    cov = re.search(r"Coverage: estimates from ([\d.]+) s, ([\d.]+) % of the reference span", text)
    sigma = {}
    if "## GNSS outage: error inside the filter's own 3σ" in text:
        part = text.split("## GNSS outage: error inside the filter's own 3σ", 1)[1]
        for m in re.finditer(r"^\| `([^`]+)` \| (\d+) \| ([\d.]+) % \| ([\d.]+) \|", part, re.M):
            sigma[m.group(1)] = (int(m.group(2)), m.group(3), m.group(4))
    if "es-ins" not in results or not raw:
        sys.exit(f"{rel}: no es-ins results row or raw GNSS line")
    return results, raw.group(1), (cov.groups() if cov else ("0.00", "100.0")), sigma


def report(rel):
    return parse(open(os.path.join(ROOT, rel), encoding="utf-8").read(), rel)


def report_before(rel):
    text = subprocess.run(
        ["git", "-C", ROOT, "show", f"{BEFORE_REV}:{rel}"],
        check=True, capture_output=True, text=True,
    ).stdout
    return parse(text, f"{BEFORE_REV}:{rel}")


def ci(t):
    return t[0] if len(t) == 1 else f"{t[0]} [{t[1]}, {t[2]}]"


def verdict(ok):
    return "met" if ok else "**missed**"


def targets():
    t, t_raw, t_cov, _ = report("results/real_data/target.md")
    a, a_raw, a_cov, _ = report("results/real_data/experiment_a.md")
    b, _, _, b_sigma = report("results/real_data/experiment_b.md")
    clean, _, _, _ = report("results/real_data/experiment_b_clean.md")
    w, w_raw, w_cov, _ = report("results/real_data/walk.md")
    es = t["es-ins"]
    dr = float(es["dr_rmse_m"][0]) / float(t_raw)
    vel = float(es["vel_rmse_mps"][0])
    nees = float(es["nees_pos"][0])
    cov = float(t_cov[1])
    a_dr = float(a["es-ins"]["dr_rmse_m"][0]) / float(a_raw)
    w_dr = float(w["es-ins"]["dr_rmse_m"][0]) / float(w_raw)
    n, inside, worst = b_sigma["es-ins"]
    rise = 100 * (float(b["es-ins"]["pos_rmse_m"][0]) / float(clean["es-ins"]["pos_rmse_m"][0]) - 1)
    rows = [
        ("drive, `--estimators es-ins --vehicle wheeled --seeds 100`: DR RMSE ≤ 0.60 × raw GNSS",
         f"{ci(es['dr_rmse_m'])} m vs {t_raw} m raw = **{dr:.3f} ×**", verdict(dr <= 0.60)),
        ("drive: velocity RMSE ≤ 0.40 m/s", f"**{ci(es['vel_rmse_mps'])}** m/s", verdict(vel <= 0.40)),
        ("drive: position NEES in [1, 4]", f"**{ci(es['nees_pos'])}**", verdict(1 <= nees <= 4)),
        ("drive: coverage ≥ 95 %", f"estimates from {t_cov[0]} s: **{t_cov[1]} %**", verdict(cov >= 95)),
        ("(a) cut in motion at 120 s, IMU 10 Hz: DR ≤ 0.70 × raw GNSS",
         f"{ci(a['es-ins']['dr_rmse_m'])} m vs {a_raw} m = **{a_dr:.3f} ×** (coverage {a_cov[1]} %)",
         verdict(a_dr <= 0.70)),
        ("(b) 30 s outage [300, 330) s: error inside own 3σ on ≥ 95 %",
         f"**{inside} %** of the {n} outage estimates (seed 1), max error {worst} m",
         verdict(float(inside) >= 95) + " (one seed)"),
        ("(b) outliers (5 % at 30 m) raise position RMSE ≤ 15 %",
         f"{ci(b['es-ins']['pos_rmse_m'])} m vs {ci(clean['es-ins']['pos_rmse_m'])} m clean = **{rise:+.1f} %**",
         verdict(rise <= 15)),
        ("walk, `--vehicle free`: es-ins beats the raw GNSS",
         f"{ci(w['es-ins']['dr_rmse_m'])} m vs {w_raw} m = **{w_dr:.3f} ×** (coverage {w_cov[1]} %)",
         verdict(w_dr < 1.0)),
    ]
    print('| target (issue 22, "Must show") | measured | verdict |')
    print("|---|---|---|")
    for r in rows:
        print("| " + " | ".join(r) + " |")


def before_after():
    runs = [
        ("drive", "results/REAL_DATA.md"),
        ("(a) cut in motion, 10 Hz", "results/real_data/experiment_a.md"),
        ("(b) outage + outliers", "results/real_data/experiment_b.md"),
        ("(b) outage", "results/real_data/experiment_b_clean.md"),
    ]
    print(f"| run | estimator | DR RMSE before (m) | after (m) | × raw GNSS before | after "
          f"| velocity before (m/s) | after | coverage after |")
    print("|---|---|---|---|---|---|---|---|---|")
    for label, rel in runs:
        old, old_raw, _, _ = report_before(rel)
        new, new_raw, new_cov, _ = report(rel)
        for est in ("es-ins", "ins-ekf"):
            if est not in old or est not in new:
                continue
            o, n = old[est], new[est]
            print(
                f"| {label} | {est} | {o['dr_rmse_m'][0]} | {n['dr_rmse_m'][0]} "
                f"| {float(o['dr_rmse_m'][0]) / float(old_raw):.3f} "
                f"| {float(n['dr_rmse_m'][0]) / float(new_raw):.3f} "
                f"| {o['vel_rmse_mps'][0]} | {n['vel_rmse_mps'][0]} | {new_cov[1]} % |"
            )


def walk():
    runs = [
        ("`.pos` alone, degraded (1 Hz, 2.5 m)", "results/real_data/walk.md"),
        ("raw files, NAV-PVT as recorded (`--gnss-file gnss_1730.ubx`)",
         "results/real_data/walk_navpvt.md"),
    ]
    print("| the walk's GNSS | raw GNSS RMSE (m) | estimator | position RMSE (m) "
          "| DR RMSE (m) | DR × raw GNSS | velocity RMSE (m/s) | coverage |")
    print("|---|---|---|---|---|---|---|---|")
    for label, rel in runs:
        res, raw, cov, _ = report(rel)
        for est, row in res.items():
            if "dr_rmse_m" not in row:
                continue
            # Fixes within centimetres of the reference are its own
            # solution (the walk's NAV-PVT is the RTK fix the .pos was
            # written from): a ratio to them says nothing.
            ratio = (f"{float(row['dr_rmse_m'][0]) / float(raw):.3f}" if float(raw) >= 0.05
                     else "— (the fixes are the reference's own solution)")
            print(
                f"| {label} | {raw} | {est} | {ci(row['pos_rmse_m'])} | {ci(row['dr_rmse_m'])} "
                f"| {ratio} | {ci(row['vel_rmse_mps'])} | {cov[1]} % |"
            )


if __name__ == "__main__":
    if sys.argv[1:] == ["--targets"]:
        targets()
    elif sys.argv[1:] == ["--before-after"]:
        before_after()
    elif sys.argv[1:] == ["--walk"]:
        walk()
    else:
        sys.exit("usage: real_data_targets.py --targets|--before-after|--walk")

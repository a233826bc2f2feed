#!/usr/bin/env python3
"""Prints the ratios BENCHMARKS.md derives from raw criterion output in
benches/raw/ (so no ratio is computed by hand): the forcing-segment cost and
the es-ins step against the 2 µs target.

Usage: python3 scripts/docs/bench_derived.py (scripts/docs/commands.tsv;
docs/GENERATED.md). Python standard library only.
"""
import os
import re
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
UNIT = {"ps": 1e-3, "ns": 1.0, "µs": 1e3, "us": 1e3, "ms": 1e6, "s": 1e9}


def medians(rel):
    """{bench id: median ns} of a criterion log."""
    text = open(os.path.join(ROOT, rel), encoding="utf-8").read()
    out = {}
    for m in re.finditer(r"^(\S+)\s*\n?\s*time:\s+\[\S+ \S+ (\S+) (\S+) \S+ \S+\]", text, re.M):
        out[m.group(1)] = float(m.group(2)) * UNIT[m.group(3)]
    return out


def need(table, key, rel):
    if key not in table:
        sys.exit(f"{rel}: no criterion result for {key}")
    return table[key]


def main():
    rel = "benches/raw/2026-12-16_simulate_forcing.txt"
    f = medians(rel)
    one = need(f, "forcing/straight_1000s_segments/1", rel)
    many = need(f, "forcing/straight_1000s_segments/100000", rel)
    rel2 = "benches/raw/2026-12-16_estimators_step.txt"
    s = medians(rel2)
    es = need(s, "step/es-ins/steady", rel2)
    es3 = need(s, "step/es-ins-3d-wheeled/steady", rel2)
    print(f"* forcing: 100,000 segments / one segment = {many / one:.2f}× (target ≤ 2×; `{rel}`)")
    print(f"* es-ins step: {es / 1e3:.4f} µs planar, {es3 / 1e3:.4f} µs 3D wheeled (target < 2 µs; `{rel2}`)")


if __name__ == "__main__":
    main()

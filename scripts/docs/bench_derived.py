#!/usr/bin/env python3
"""Prints the ratios BENCHMARKS.md and crates/sweep/README.md derive from raw
bench output in benches/raw/ (so none is computed by hand): the
forcing-segment cost, the es-ins step against the 2 µs target, and the
sweep engine's memory per run.

Usage: python3 scripts/docs/bench_derived.py (scripts/docs/commands.tsv;
docs/GENERATED.md). Python standard library only.
"""
import os
import re
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
UNIT = {"ps": 1e-3, "ns": 1.0, "µs": 1e3, "us": 1e3, "ms": 1e6, "s": 1e9}


def criterion(rel):
    """{bench id: (median ns, low ns, high ns, elements per iteration or None,
    (median throughput, its unit) or None)} of a criterion log.

    The elements come from an element throughput (throughput × median
    time); a byte throughput (e.g. MiB/s) is returned as printed.
    """
    text = open(os.path.join(ROOT, rel), encoding="utf-8").read()
    out = {}
    pat = re.compile(
        r"^(\S+)\s*\n?\s*time:\s+\[(\S+) (\S+) (\S+) (\S+) (\S+) (\S+)\]"
        r"(?:\s*\n\s*thrpt:\s+\[\S+\s+\S+\s+(\S+)\s+(\S+)/s)?",
        re.M,
    )
    elem_scale = {"elem": 1.0, "Kelem": 1e3, "Melem": 1e6, "Gelem": 1e9}
    for m in pat.finditer(text):
        lo, med, hi = (float(m.group(i)) * UNIT[m.group(i + 1)] for i in (2, 4, 6))
        elems, thrpt = None, None
        if m.group(8):
            thrpt = (float(m.group(8)), m.group(9))
            if m.group(9) in elem_scale:
                elems = round(thrpt[0] * elem_scale[m.group(9)] * med * 1e-9)
        out[m.group(1)] = (med, lo, hi, elems, thrpt)
    return out


def medians(rel):
    """{bench id: median ns} of a criterion log."""
    return {k: v[0] for k, v in criterion(rel).items()}


def need(table, key, rel):
    if key not in table:
        sys.exit(f"{rel}: no criterion result for {key}")
    return table[key]


def main():
    rel = "benches/raw/simulate_forcing.txt"
    f = medians(rel)
    one = need(f, "forcing/straight_1000s_segments/1", rel)
    many = need(f, "forcing/straight_1000s_segments/100000", rel)
    rel2 = "benches/raw/estimators.txt"
    s = medians(rel2)
    es = need(s, "step/es-ins/steady", rel2)
    es3 = need(s, "step/es-ins-3d-wheeled/steady", rel2)
    print(f"* forcing: 100,000 segments / one segment = {many / one:.2f}× (target ≤ 2×; `{rel}`), "
          f"{(many - one) / 99_999 / 1e3:.2f} µs per extra segment boundary")
    print(f"* es-ins step: {es / 1e3:.4f} µs planar, {es3 / 1e3:.4f} µs 3D wheeled (target < 2 µs; `{rel2}`)")
    rel3 = "benches/raw/mem_probe.txt"
    probes = re.findall(r"^runs=(\d+) jobs=(\d+) wall=\S+ VmHWM before=\d+ KiB after=(\d+) KiB", open(os.path.join(ROOT, rel3), encoding="utf-8").read(), re.M)
    hwm = {}
    for r, j, k in probes:  # the first probes run ins-ekf and naive-ca only
        hwm.setdefault((int(r), int(j)), int(k))
    if (1000, 1) not in hwm or (10000, 1) not in hwm:
        sys.exit(f"{rel3}: needs the 1000- and 10000-run probes with 1 job")
    per_run = (hwm[(10000, 1)] - hwm[(1000, 1)]) / 9000
    kept = re.search(r"^\$ mem_probe 10000 1\n.*\n\s+heap above the start: kept by the result ([\d.]+) B/run", open(os.path.join(ROOT, rel3), encoding="utf-8").read(), re.M)
    kept_text = f"; the result keeps {kept.group(1)} B of heap per run" if kept else ""
    print(f"* sweep memory: VmHWM grows by {per_run:.2f} KiB per run from 1,000 to 10,000 runs{kept_text} (ins-ekf, naive-ca; `{rel3}`)")


if __name__ == "__main__":
    main()

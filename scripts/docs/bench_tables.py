#!/usr/bin/env python3
"""Prints the tables of BENCHMARKS.md that are made from the raw bench output
in benches/raw/ (so no figure there is copied or computed by hand).

Usage: python3 scripts/docs/bench_tables.py PART, PART one of
  iteration  per-iteration times of every estimator (replay_median + criterion)
  scenario   one 60 s scenario end to end, and the cascade's share of it
  profile    callgrind's instruction profile of one cascade iteration
  targets    every speed and memory target, its measured figure and the verdict
  shards     the CPU overhead of sharding, every repetition
  limit      the arithmetic limit of one cascade iteration at this machine's clock

Each verdict is computed here from the numbers, against the target stated in
the row. Python standard library only (scripts/docs/commands.tsv,
docs/GENERATED.md).
"""
import os
import re
import sys

from bench_derived import ROOT, need
from bench_derived import criterion as parse_criterion

RAW = "benches/raw"


def read(name):
    path = os.path.join(ROOT, RAW, name)
    try:
        return open(path, encoding="utf-8").read()
    except OSError as e:
        sys.exit(f"{RAW}/{name}: {e}")


def stamp(name):
    """'2026-12-16 20:21 UTC, load average 0.52 → 1.00' from a benches/stamp.sh header."""
    text = read(name)
    when = re.search(r"^measured (.+)$", text, re.M)
    # The last pass's loads: stamp.sh reruns a pass that ended loaded.
    before = ([m for m in re.finditer(r"^load average before: (\S+)", text, re.M)] or [None])[-1]
    after = ([m for m in re.finditer(r"^load average after: (\S+)", text, re.M)] or [None])[-1]
    if not (when and before and after):
        sys.exit(f"{RAW}/{name}: no benches/stamp.sh header (measured …, load average before/after)")
    return f"{when.group(1)}, 1-minute load average {before.group(1)} → {after.group(1)}"


def criterion(name):
    """[`bench_derived.criterion`] of `benches/raw/NAME`."""
    return parse_criterion(f"{RAW}/{name}")


def replay_medians():
    """{id: (median, min)} of replay_median.txt: ns per iteration, or ms for the scenario rows."""
    out = {}
    for m in re.finditer(r"^\| (\S+) \| ([\d.]+) (ns/iteration|ms)[^|]*\| ([\d.]+) (?:ns/iteration|ms) \|$", read("replay_median.txt"), re.M):
        out[m.group(1)] = (float(m.group(2)), float(m.group(4)))
    return out


def filterpy():
    text = read("filterpy_straight.txt")
    med = re.search(r"ratio filterpy / rust structured[^:]*: ([\d.]+)x", text)
    dense = re.search(r"ratio filterpy / rust dense[^:]*: ([\d.]+)x", text)
    mins = re.search(r"ratios of the minima[^:]*: ([\d.]+)x structured, ([\d.]+)x dense", text)
    if not (med and dense and mins):
        sys.exit(f"{RAW}/filterpy_straight.txt: no ratio lines")
    return float(med.group(1)), float(dense.group(1)), float(mins.group(1)), float(mins.group(2))


def monte_carlo():
    text = read("monte_carlo.txt")
    m = re.search(
        r"jobs=1 wall ([\d.]+) s \(cpu ([\d.]+) s, ([\d.]+) cores\), jobs=2 wall ([\d.]+) s "
        r"\(cpu ([\d.]+) s, ([\d.]+) cores\), wall speed-up ([\d.]+)x, cpu\(1\)/cpu\(2\) ([\d.]+), "
        r"identical results: (\w+)",
        text,
    )
    if not m:
        sys.exit(f"{RAW}/monte_carlo.txt: no 1-vs-2-jobs line")
    hwm = {int(r): int(k) for r, k in re.findall(r"= (\d+) runs, jobs=2: .*VmHWM (\d+) KiB", text)}
    if len(hwm) < 2:
        sys.exit(f"{RAW}/monte_carlo.txt: needs at least two VmHWM lines")
    return m, hwm


def long_runs_rss():
    """{label: peak RSS KiB} of long_runs.txt (benches/long_runs/run.sh)."""
    return {label.strip(): int(kib) for label, kib in re.findall(r"^(\S.*?)\s+peak RSS\s+(\d+) KiB", read("long_runs.txt"), re.M)}


def fmt_ns(ns):
    return f"{ns / 1e3:.3f} µs" if ns >= 1e3 else f"{ns:.0f} ns"


def part_iteration():
    rm = replay_medians()
    cr = criterion("estimators.txt")
    print(f"Measured {stamp('replay_median.txt')} (`replay_median`) and {stamp('estimators.txt')} (criterion).")
    print()
    print("| estimator | scenario | per-replay median | per-replay min | criterion median [95 % CI] |")
    print("|---|---|---|---|---|")
    for bench_id, (med, low) in rm.items():
        if not bench_id.startswith("iteration/"):
            continue
        _, est, scenario = bench_id.split("/")
        c = cr.get(bench_id)
        crit = "—"
        if c and c[3]:
            n = c[3]
            crit = f"{c[0] / n:.0f} ns [{c[1] / n:.0f}, {c[2] / n:.0f}]"
        print(f"| {est} | {scenario} | {med:.0f} ns | {low:.0f} ns | {crit} |")
    extra = [k for k in cr if k.startswith("iteration/") and k not in rm]
    for bench_id in extra:  # criterion-only rows (estimators replay_median does not time)
        _, est, scenario = bench_id.split("/")
        c = cr[bench_id]
        if c[3]:
            n = c[3]
            print(f"| {est} | {scenario} | — | — | {c[0] / n:.0f} ns [{c[1] / n:.0f}, {c[2] / n:.0f}] |")
    print()
    print("One warm `on_imu` without a fresh fix (criterion `step/<estimator>/steady`):")
    print()
    print("| estimator | median [95 % CI] |")
    print("|---|---|")
    for bench_id, (med, lo, hi, _, _) in cr.items():
        if bench_id.startswith("step/"):
            print(f"| {bench_id.split('/')[1]} | {fmt_ns(med)} [{fmt_ns(lo)}, {fmt_ns(hi)}] |")


def scenario_numbers():
    rm = replay_medians()
    cr = criterion("estimators.txt")
    sim = need(rm, "simulate/straight_60s/dt_1ms", "replay_median.txt")
    whole = need(rm, "scenario/cascade/straight_60s", "replay_median.txt")
    alone = need(rm, "iteration/cascade/straight_60s", "replay_median.txt")
    iters = need(cr, "iteration/cascade/straight_60s", "estimators.txt")[3]
    return rm, cr, sim, whole, alone, iters


def part_scenario():
    rm, cr, sim, whole, alone, iters = scenario_numbers()
    c_sim = need(cr, "simulate/straight_60s/dt_1ms", "estimators.txt")[0] / 1e6
    c_whole = need(cr, "scenario/cascade/straight_60s", "estimators.txt")[0] / 1e6
    c_alone = need(cr, "iteration/cascade/straight_60s", "estimators.txt")[0] / 1e6
    print("| | per-replay median | per-replay min | criterion median |")
    print("|---|---|---|---|")
    print(f"| simulate, 60 s at dt = 1 ms ({iters} IMU samples) | {sim[0]:.3f} ms | {sim[1]:.3f} ms | {c_sim:.3f} ms |")
    print(f"| simulate + cascade | {whole[0]:.3f} ms | {whole[1]:.3f} ms | {c_whole:.3f} ms |")
    print(f"| cascade alone (`iteration/cascade/straight_60s`) | {alone[0] * iters / 1e6:.3f} ms | {alone[1] * iters / 1e6:.3f} ms | {c_alone:.3f} ms |")
    print()
    print(
        f"The cascade's share of a scenario (simulate + cascade − simulate): "
        f"{whole[1] - sim[1]:.3f} ms (minima), {whole[0] - sim[0]:.3f} ms (medians); "
        f"the simulator is {100 * sim[0] / whole[0]:.0f} % of the scenario (medians)."
    )


def part_profile():
    text = read("profile_cascade.txt")
    head = re.search(r"^iterations: ([\d,]+); instructions per iteration: ([\d,]+)$", text, re.M)
    if not head:
        sys.exit(f"{RAW}/profile_cascade.txt: no iteration line")
    print(f"{head.group(1)} iterations, **{head.group(2)} instructions per iteration** (`Cascade::on_imu` inclusive):")
    print()
    tables, prev_table = [], False
    for line in text.splitlines():
        is_table = line.startswith("|")
        if is_table and not prev_table and tables:
            tables.append("")  # the blank line between the raw file's two tables
        if is_table:
            tables.append(line)
        prev_table = is_table
    print("\n".join(tables))


def part_targets():
    rm, cr, sim, whole, alone, iters = scenario_numbers()
    med, dense, min_s, min_d = filterpy()
    m, hwm = monte_carlo()
    rows = []
    it_med, it_min = alone
    c_it = cr["iteration/cascade/straight_60s"][0] / iters
    rows.append((
        "one cascade iteration ≤ 0.5 µs (median)",
        f"{it_med:.0f} ns per-replay median ({it_min:.0f} ns min), {c_it:.0f} ns criterion median",
        max(it_med, c_it) <= 500,
    ))
    rows.append((
        "≥ 40× faster than FilterPy",
        f"FilterPy / Rust structured {med}× (medians), {min_s}× (minima); the same algorithm, "
        f"FilterPy / Rust dense {dense}× (medians), {min_d}× (minima)",
        min(med, dense, min_s, min_d) >= 40,
    ))
    share_med, share_min = whole[0] - sim[0], whole[1] - sim[1]
    rows.append((
        "60 s scenario end to end: cascade part ≤ 2 ms",
        f"{whole[1]:.3f} − {sim[1]:.3f} = {share_min:.3f} ms (minima); {whole[0]:.3f} − {sim[0]:.3f} = {share_med:.3f} ms (medians)",
        share_med <= 2.0,
    ))
    wall2 = float(m.group(4))
    rows.append((
        "3 thesis scenarios × 1000 runs, cascade + ins-ekf, < 10 s with 2 jobs",
        f"{wall2} s with 2 jobs, {m.group(1)} s with 1",
        wall2 < 10,
    ))
    speed = float(m.group(7))
    rows.append((
        "speed-up 1 → 2 jobs ≥ 1.8×",
        f"{speed}× wall ({m.group(6)} cores used with 2 jobs); cpu(1)/cpu(2) {m.group(8)}; identical results: {m.group(9)}",
        speed >= 1.8 and m.group(9) == "true",
    ))
    runs = sorted(hwm)
    per_run = (hwm[runs[-1]] - hwm[runs[0]]) * 1024 / (runs[-1] - runs[0])
    rows.append((
        "peak memory flat in the run count: it grows by at most 512 B per run (a run of 2 estimators keeps 311 B of metrics, names and record; `crates/sweep/tests/retained_memory.rs`)",
        ", ".join(f"VmHWM {hwm[r]:,} KiB ({r:,} runs)" for r in runs) + f": {per_run:,.0f} B per run",
        per_run <= 512,
    ))
    es = cr.get("step/es-ins/steady")
    es3 = cr.get("step/es-ins-3d-wheeled/steady")
    if es and es3:
        rows.append((
            "one es-ins iteration < 2 µs (issue 10)",
            f"{fmt_ns(es[0])} planar, {fmt_ns(es3[0])} 3D wheeled (criterion `step/`)",
            max(es[0], es3[0]) < 2000,
        ))
    pipe = criterion("pipe.txt").get("pipe/sensor_lines_to_discarding_process")
    if pipe:
        rate = pipe[3] / (pipe[0] * 1e-9)
        rows.append((
            "external estimators: ≥ 1,000,000 sensor lines/s into a discarding process",
            f"{rate / 1e6:.2f} M lines/s (criterion median; 95 % CI {pipe[3] / (pipe[2] * 1e-9) / 1e6:.2f}–{pipe[3] / (pipe[1] * 1e-9) / 1e6:.2f})",
            rate >= 1e6,
        ))
    long_runs = long_runs_rss()
    if long_runs:
        day = long_runs.get("24 h circle, --write-every 20")
        longest = [v for k, v in long_runs.items() if k.startswith("500,000 s")]
        rts = [v for k, v in long_runs.items() if "ins-rts limit" in k]
        if day:
            rows.append(("issue 11: a 24 h run at the default rates ≤ 200 MiB peak", f"{day / 1024:.1f} MiB peak RSS", day / 1024 <= 200))
        if longest and rts:
            rows.append((
                "issue 11: the longest accepted duration in ≤ 1 GiB",
                f"online estimators, 500,000 s: {longest[0] / 1024:.1f} MiB; with ins-rts, 25,000 s (its limit): {rts[0] / 1024:.1f} MiB",
                max(longest[0], rts[0]) / 1024 <= 1024,
            ))
    forcing = criterion("simulate_forcing.txt")
    one = forcing.get("forcing/straight_1000s_segments/1")
    many = forcing.get("forcing/straight_1000s_segments/100000")
    if one and many:
        rows.append((
            "issue 11: 100,000 forcing segments cost ≤ 2× one segment",
            f"{many[0] / 1e6:.3f} ms / {one[0] / 1e6:.3f} ms = {many[0] / one[0]:.2f}×",
            many[0] / one[0] <= 2,
        ))
    merge = criterion("2026-12-16_shard_merge.txt")
    if merge:
        (bench_id, (med, _, _, _, _)), = list(merge.items())[:1]
        rows.append(("issue 14: merging 100 shards of a 10,000-run sweep ≤ 2 s", f"{med / 1e6:.3f} ms (`{bench_id}`)", med <= 2e9))
    overheads = [float(x) for x in re.findall(r"^overhead: ([+-][\d.]+) %$", read("2026-12-16_shard_overhead.txt"), re.M)]
    if overheads:
        overheads.sort()
        mid = overheads[len(overheads) // 2] if len(overheads) % 2 else sum(overheads[len(overheads) // 2 - 1:len(overheads) // 2 + 1]) / 2
        rows.append((
            "issue 14: CPU overhead of 4 shards + merge ≤ 3 %",
            f"{len(overheads)} repetitions: {overheads[0]:+.1f} % to {overheads[-1]:+.1f} %, median {mid:+.2f} %",
            mid <= 3,
        ))
    bag = criterion("read_bag.txt").get("read_bag/open_and_read_drive/uncompressed")
    if bag and bag[4]:
        rate, unit = bag[4]
        rows.append((
            "issue 16: reading a ~100 MB ROS 2 bag ≥ 100 MB/s",
            f"uncompressed, file read included: {rate} {unit}/s (criterion median)",
            rate * {"MiB": 1.048576, "GiB": 1073.741824, "KiB": 0.001024}[unit] >= 100,
        ))
    tune = re.search(r"^wall ([\d.]+) s", read("2026-12-16_tune_bench.txt"), re.M)
    if tune:
        rows.append(("issue 17: `vdbench tune`, 20 candidates × 3 scenarios × 50 seeds, under a minute", f"{tune.group(1)} s wall", float(tune.group(1)) < 60))
    print("| target | measured | verdict |")
    print("|---|---|---|")
    for target, measured, ok in rows:
        print(f"| {target} | {measured} | **{'met' if ok else 'missed'}** |")


def part_shards():
    text = read("2026-12-16_shard_overhead.txt")
    when = re.search(r"^measured (.+)$", text, re.M)
    rows = re.findall(
        r"^sweep \S+, (\d+) runs per cell.*\nunsharded CPU: ([\d.]+) s\nsharded CPU:\s+([\d.]+) s in 4 shards \+ ([\d.]+) s merge = ([\d.]+) s\noverhead: ([+-][\d.]+ %)$",
        text, re.M)
    if not rows:
        sys.exit(f"{RAW}/2026-12-16_shard_overhead.txt: no repetitions")
    print(f"Measured {when.group(1) if when else '(no date line)'}:")
    print()
    print("| runs per cell | unsharded CPU | 4 shards + merge | overhead |")
    print("|---|---|---|---|")
    for runs, unsharded, shards, merge, total, overhead in rows:
        print(f"| {runs} | {unsharded} s | {shards} s + {merge} s = {total} s | {overhead} |")


# The hand count of BENCHMARKS.md's "Arithmetic limit" table: flops per
# cascade iteration (≈ 465 multiply-adds), the sustained rate that 3-, 4- and
# 6-long vectors behind 13-cycle divisions allow, and the dependency chain
# (≈ 7 dependent rows × ~35 cycles).
FLOPS_PER_ITERATION = 930
SUSTAINED_FLOP_PER_CYCLE = (2, 4)
CHAIN_CYCLES = 250


def part_limit():
    m = re.search(r"^cpu MHz\s*:\s*([\d.]+)$", read("cpu.txt"), re.M)
    if not m:
        sys.exit(f"{RAW}/cpu.txt: no 'cpu MHz' line")
    mhz = float(m.group(1))
    lo_cyc = FLOPS_PER_ITERATION / SUSTAINED_FLOP_PER_CYCLE[1]
    hi_cyc = FLOPS_PER_ITERATION / SUSTAINED_FLOP_PER_CYCLE[0]
    lo_us, hi_us = lo_cyc / mhz, hi_cyc / mhz
    med = need(replay_medians(), "iteration/cascade/straight_60s", "replay_median.txt")[0]
    instr = re.search(r"instructions per iteration: ([\d,]+)", read("profile_cascade.txt"))
    print(f"* {FLOPS_PER_ITERATION} flops at {SUSTAINED_FLOP_PER_CYCLE[0]}–{SUSTAINED_FLOP_PER_CYCLE[1]} flop/cycle: "
          f"{lo_cyc:.0f}–{hi_cyc:.0f} cycles; the dependency chain ≈ {CHAIN_CYCLES} cycles")
    print(f"* at {mhz:.0f} MHz (`{RAW}/cpu.txt`): {lo_us:.3f}–{hi_us:.3f} µs per iteration; "
          f"the chain {CHAIN_CYCLES / mhz:.3f} µs")
    print(f"* measured: {med:.0f} ns (`replay_median` median), {med / 1e3 / hi_us:.1f}–{med / 1e3 / lo_us:.1f}× the limit")
    if instr:
        n = int(instr.group(1).replace(",", ""))
        print(f"* callgrind: {n:,} instructions per iteration for those {FLOPS_PER_ITERATION} flops, "
              f"{n / FLOPS_PER_ITERATION:.1f} instructions per flop")


PARTS = {"shards": part_shards, "limit": part_limit, "iteration": part_iteration, "scenario": part_scenario, "profile": part_profile, "targets": part_targets}

if __name__ == "__main__":
    if len(sys.argv) != 2 or sys.argv[1] not in PARTS:
        sys.exit(f"usage: bench_tables.py {{{'|'.join(PARTS)}}}")
    PARTS[sys.argv[1]]()

#!/usr/bin/env python3
"""Instruction profile of one cascade iteration (BENCHMARKS.md, "What the
profile shows").

Runs `valgrind --tool=callgrind` on the `profile_cascade` example (one seeded
60 s straight stream, the default cascade replayed REPS times), then prints,
for every function under `Cascade::on_imu` that callgrind still sees as a
function of its own (the rest is inlined), its inclusive instruction count
per iteration and its share of `on_imu`. The iteration count is the number
the example prints (it counts the estimates), not an assumption.

    cargo build --release -q -p vdbench-estimator --example profile_cascade
    python3 benches/profile/callgrind.py [REPS]        # default 50

Instruction counts do not depend on the machine's load (callgrind simulates
the CPU), only on the code, the compiler and its target. Python standard
library only; needs valgrind.
"""
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
BIN = os.path.join(ROOT, "target", "release", "examples", "profile_cascade")

# The iteration's parts: functions `on_imu` calls that are disjoint (none
# calls another), so their shares add up; the rest of `on_imu` is its own code
# and what was inlined into it (pseudo-measurements, gains, the estimate).
ITERATION = "<vdbench_estimator::cascade::Cascade as vdbench_estimator::Estimator>::on_imu"
PARTS = [
    ("vdbench_estimator::cascade::body::BodyFilter::update", "body update (8 unit rows on three 3-state axes)"),
    ("vdbench_estimator::cascade::hybrid::HybridFilter::update", "hybrid update (6 unit rows)"),
    ("vdbench_estimator::cascade::body::BodyFilter::predict_in_frame", "body predict (three axes, Q(dt))"),
    ("vdbench_estimator::cascade::hybrid::HybridFilter::predict", "hybrid predict (structured)"),
]
# Functions inside those parts, reported on their own (they overlap the parts).
INSIDE = [
    ("vdbench_estimator::kalman::update_unit_rows", "kalman::update_unit_rows (both updates)"),
    ("vdbench_estimator::kalman::predict", "kalman::predict (body predict)"),
    ("vdbench_estimator::kalman::symmetrise", "kalman::symmetrise"),
    ("fmod", "fmod (heading wraps, `rem_euclid`)"),
    ("libm::math::sincos::sincos", "libm sincos (hybrid predict)"),
]


def inclusive_costs(out_file):
    """({function name: inclusive Ir}, program total) read from a callgrind.out file.

    Parsed directly (callgrind_annotate splits a function's count by the
    source files its inlined code came from, differently depending on whether
    it finds those files): a function's inclusive cost is the cost of its own
    lines (inlined code included) plus the inclusive cost callgrind recorded
    for each call it makes, recursive calls left out.
    """
    names = {}

    def name(field):
        field = field.strip()
        m = re.match(r"^\((\d+)\)(?:\s+(.*))?$", field)
        if not m:
            return field
        if m.group(2) is not None:
            names[m.group(1)] = m.group(2)
        return names.get(m.group(1), field)

    inclusive, total = {}, None
    current = callee = None
    call_line_next = False
    with open(out_file, encoding="utf-8", errors="replace") as f:
        for line in f:
            if line.startswith("fn="):
                current = name(line[3:])
            elif line.startswith("cfn="):
                callee = name(line[4:])
            elif line.startswith("calls="):
                call_line_next = True
            elif line.startswith(("summary:", "totals:")):
                total = int(line.split()[1])
            elif line[:1] in "0123456789+-*" and current is not None:
                fields = line.split()
                cost = int(fields[1]) if len(fields) > 1 else 0
                if call_line_next:
                    call_line_next = False
                    if callee == current:
                        continue
                inclusive[current] = inclusive.get(current, 0) + cost
    return inclusive, total


def main():
    reps = int(sys.argv[1]) if len(sys.argv) > 1 else 50
    if not os.path.exists(BIN):
        sys.exit(f"{BIN} missing: cargo build --release -p vdbench-estimator --example profile_cascade")
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "callgrind.out")
        run = subprocess.run(
            ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", BIN, "--reps", str(reps)],
            capture_output=True, text=True,
        )
        if run.returncode != 0:
            sys.exit(f"valgrind failed ({run.returncode}):\n{run.stderr}")
        m = re.search(r"iterations=(\d+)", run.stdout)
        if not m:
            sys.exit(f"no iteration count in the example's output: {run.stdout!r}")
        iterations = int(m.group(1))
        rows, program = inclusive_costs(out)
    if ITERATION not in rows:
        sys.exit("callgrind saw no Cascade::on_imu (inlined into the driver?)")
    total = rows[ITERATION]
    per = lambda ir: f"{ir / iterations:,.0f}"
    print(f"$ valgrind --tool=callgrind target/release/examples/profile_cascade --reps {reps}")
    print(run.stdout.strip())
    print(f"program total: {program:,} instructions; Cascade::on_imu inclusive: {total:,}")
    print(f"iterations: {iterations:,}; instructions per iteration: {per(total)}")
    print()
    print("| part of `Cascade::on_imu` | instructions per iteration | share |")
    print("|---|---|---|")
    rest = total
    for key, label in PARTS:
        ir = rows.get(key, 0)
        rest -= ir
        print(f"| {label} (`{key.rsplit('::', 2)[-2]}::{key.rsplit('::', 1)[-1]}`) | {per(ir)} | {100 * ir / total:.1f} % |")
    print(f"| the rest of `on_imu` (pseudo-measurements, gains, the estimate, inlined) | {per(rest)} | {100 * rest / total:.1f} % |")
    print(f"| **total** | **{per(total)}** | |")
    print()
    print("| functions inside the parts (every caller in the program counted) | instructions per iteration | against `on_imu` |")
    print("|---|---|---|")
    for key, label in INSIDE:
        if key not in rows:
            print(f"| {label} | inlined: not a function of its own | |")
            continue
        print(f"| {label} | {per(rows[key])} | {100 * rows[key] / total:.1f} % |")

if __name__ == "__main__":
    main()

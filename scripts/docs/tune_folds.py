#!/usr/bin/env python3
"""Prints the per-fold table and the pooled held-out line of a `vdbench tune`
report (results/tune/*.md) verbatim, so a doc can splice them as a block.

Usage: python3 scripts/docs/tune_folds.py REPORT (scripts/docs/commands.tsv;
docs/GENERATED.md). Python standard library only.
"""
import sys

if len(sys.argv) != 2:
    sys.exit("usage: tune_folds.py REPORT")
lines = open(sys.argv[1], encoding="utf-8").read().split("\n")
start = next((i for i, l in enumerate(lines) if l.startswith("| held out |")), None)
pooled = next((l for l in lines if l.startswith("**Held out, pooled over folds**")), None)
if start is None or pooled is None:
    sys.exit(f"{sys.argv[1]}: no per-fold table or pooled line")
end = start
while end < len(lines) and lines[end].startswith("|"):
    end += 1
print("\n".join(lines[start:end]))
print()
print(pooled)

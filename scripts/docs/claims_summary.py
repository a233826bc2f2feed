#!/usr/bin/env python3
"""Prints the README's table of the thesis claims from results/CLAIMS.md (the
claim as CLAIMS.md quotes it, and its verdict), so the README repeats no
number by hand.

Usage: python3 scripts/docs/claims_summary.py (scripts/docs/commands.tsv;
docs/GENERATED.md). Python standard library only.
"""
import os
import re
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


def main():
    path = os.path.join(ROOT, "results", "CLAIMS.md")
    claim, quotes, verdicts = None, {}, {}
    with open(path, encoding="utf-8") as f:
        for line in f:
            m = re.match(r"## Claim (\d+)", line)
            if m:
                claim = m.group(1)
            elif claim and line.startswith("> ") and claim not in quotes:
                quotes[claim] = line[2:].strip()
            m = re.match(r"\*\*Verdict: (.*)\.\*\*", line.strip())
            if claim and m and claim not in verdicts:
                verdicts[claim] = m.group(1)
    if not quotes or set(quotes) != set(verdicts):
        sys.exit(f"{path}: every '## Claim N' needs a '> ' quote and a '**Verdict: …**' line")
    print("| # | claim (SPEC §8, as results/CLAIMS.md states it) | verdict |")
    print("|---|---|---|")
    for n in sorted(quotes, key=int):
        print(f"| {n} | {quotes[n]} | {verdicts[n]} |")


if __name__ == "__main__":
    main()

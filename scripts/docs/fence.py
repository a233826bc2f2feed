#!/usr/bin/env python3
"""Prints FILE (raw bench output under benches/raw/) inside a ```text fence,
so a doc can splice the committed raw output byte for byte as a generated
block (scripts/docs/commands.tsv; docs/GENERATED.md).

Usage: python3 scripts/docs/fence.py FILE
"""
import sys

if len(sys.argv) != 2:
    sys.exit("usage: fence.py FILE")
with open(sys.argv[1], encoding="utf-8") as f:
    text = f.read()
if "```" in text:
    sys.exit(f"{sys.argv[1]}: contains a code fence")
sys.stdout.write("```text\n" + text + ("" if text.endswith("\n") else "\n") + "```\n")

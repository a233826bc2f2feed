#!/usr/bin/env python3
"""Adds the bindings the published-numbers test proposes to the docs.

  PUBLISHED_NUMBERS_SUGGEST=/tmp/bind.tsv cargo test -p vdbench --test e2e -- published_numbers::every_published
  python3 scripts/docs/bind.py /tmp/bind.tsv [--min-int-score 11] [--rest-as-inputs]

The test writes one row per prose number that its line leaves unbound:
DOC, LINE, INDEX, NUMBER, BINDING (the best source place holding the same
digits, or empty), SCORE (10 if the tokens after the number match, 5 if the
tokens before match, plus the words the two lines share) and PLACES (how
many source places hold those digits). For each line with no bindings yet,
this script appends `<!-- input: … -->` for the numbers the doc's old
doc-wide `<!-- inputs: … -->` list named and `<!-- = … -->` with the
proposed binding of every other number (an integer only when SCORE reaches
--min-int-score; a line it cannot bind whole is left alone and listed).
With --rest-as-inputs the numbers left over are declared inputs instead.
Every binding it writes is a proposal: read it (the source line is one
`grep` away) before committing; docs/GENERATED.md has the rules.
Python standard library only.
"""
import argparse
import collections
import os
import re
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


def norm(s):
    return s.replace(",", "").replace("\u202f", "").replace("\u2009", "").replace("\u00a0", "").replace("−", "-")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("tsv")
    ap.add_argument("--min-int-score", type=int, default=11)
    ap.add_argument("--rest-as-inputs", action="store_true")
    args = ap.parse_args()
    rows = collections.defaultdict(list)
    for line in open(args.tsv, encoding="utf-8"):
        doc, ln, k, num, binding, score, places = line.rstrip("\n").split("\t")
        rows[(doc, int(ln))].append((int(k), num, binding, int(score)))
    by_doc = collections.defaultdict(dict)
    for (doc, ln), items in rows.items():
        by_doc[doc][ln] = sorted(items)
    for doc, lines in sorted(by_doc.items()):
        path = os.path.join(ROOT, doc)
        text = open(path, encoding="utf-8").read().split("\n")
        old = []
        for t in text:
            m = re.search(r"<!-- inputs:(.*?)-->", t)
            if m:
                old += [norm(x) for x in m.group(1).split() if re.match(r"^[\d.,]", x)]
        changed = 0
        for ln, items in sorted(lines.items()):
            inputs, decided, left = [], [], []
            for k, num, binding, score in items:
                is_int = not re.search(r"[.eE,]", num)
                decided.append(None)
                if norm(num) in old:
                    inputs.append(num)
                elif binding and (not is_int or score >= args.min_int_score):
                    decided[-1] = binding
                elif args.rest_as_inputs:
                    inputs.append(num)
                else:
                    left.append(num)
            if left:
                print(f"{doc}:{ln}: not bound: {' '.join(left)}", file=sys.stderr)
                continue
            # The test gives each input the first number of the line with its
            # digits and the bindings to the rest in order: numbers with the
            # same digits are interchangeable, so hand them out in that order.
            queue = collections.defaultdict(list)
            for (k, num, binding, score), b in zip(items, decided):
                if b is not None:
                    queue[norm(num)].append(b)
            taken = collections.Counter(norm(x) for x in inputs)
            binds = []
            for k, num, binding, score in items:
                if taken[norm(num)]:
                    taken[norm(num)] -= 1
                else:
                    binds.append(queue[norm(num)].pop(0))
            line = text[ln - 1]
            if line.count("`") % 2:
                print(f"{doc}:{ln}: odd number of backticks; check the comments render", file=sys.stderr)
            add = ""
            if inputs:
                add += f" <!-- input: {' '.join(inputs)} -->"
            if binds:
                add += f" <!-- = {'; '.join(binds)} -->"
            text[ln - 1] = line.rstrip(" ") + add
            changed += 1
        with open(path, "w", encoding="utf-8") as f:
            f.write("\n".join(text))
        print(f"{doc}: {changed} lines bound", file=sys.stderr)


if __name__ == "__main__":
    main()

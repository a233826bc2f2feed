#!/usr/bin/env python3
"""Independent reference values for vdbench_types::PortableNormal (issue 14).

Re-implements the ziggurat of crates/types/src/normal.rs from its module docs
with Python's own math (the platform libm, not the libm crate), feeds it
fixed 64-bit words and prints the draws. crates/types/src/normal_tests.rs
compares the Rust sampler on the same words with these values (to 1e-14
relative: the two tables may differ in the last bits). Usage:

    python3 scripts/ziggurat_reference.py            # crafted words
    python3 scripts/ziggurat_reference.py W1 W2 ...  # words given in hex
"""
import math
import sys

R = 3.6541528853610088
V = 0.00492867323399


def f(x):
    return math.exp(-0.5 * x * x)


X = [0.0] * 257
X[0] = V / f(R)
X[1] = R
for i in range(2, 256):
    X[i] = math.sqrt(-2.0 * math.log(V / X[i - 1] + f(X[i - 1])))
F = [f(x) for x in X]


def u53(w):
    return (w >> 11) * 2.0**-53


def uopen(w):
    return ((w >> 11) + 0.5) * 2.0**-53


def draw(words):
    """One normal from the iterator `words`; returns (value, branch)."""
    while True:
        w = next(words)
        i = w & 0xFF
        u = (w >> 12) * 2.0**-51 - 1.0  # [2, 4) - 3 exactly
        x = u * X[i]
        if abs(x) < X[i + 1]:
            return x, "fast"
        if i == 0:
            while True:
                a = math.log(uopen(next(words))) / R
                b = math.log(uopen(next(words)))
                if -2.0 * b >= a * a:
                    return (a - R if u < 0 else R - a), "tail"
        if F[i + 1] + (F[i] - F[i + 1]) * u53(next(words)) < f(x):
            return x, "wedge"


def word(i, u):
    """The word whose layer is i and whose u is u (rounded down to 2^-51)."""
    m = int((u + 1.0) * 2.0**51)
    return (m << 12) | i


def uniform_word(p):
    return int(p * 2.0**53) << 11


def crafted():
    edge = lambda i, t: (X[i + 1] + t * (X[i] - X[i + 1])) / X[i]  # noqa: E731
    return [
        word(100, 0.5),  # fast
        word(200, -edge(200, 0.1)), uniform_word(0.9),  # wedge, accepted
        word(200, edge(200, 0.1)), uniform_word(0.01),  # wedge, rejected ...
        word(37, -0.25),  # ... then fast
        word(0, 0.5),  # base strip, fast
        word(0, 0.9999), uniform_word(0.3), uniform_word(0.9),  # tail +
        word(0, -0.99995), uniform_word(0.01), uniform_word(0.5),  # tail rejected
        uniform_word(0.5), uniform_word(0.5),  # ... then tail −
    ]


if __name__ == "__main__":
    ws = [int(a, 16) for a in sys.argv[1:]] or crafted()
    print("words:", ", ".join(f"0x{w:016x}" for w in ws))
    it = iter(ws)
    try:
        while True:
            v, branch = draw(it)
            print(f"{v!r}  # {branch}")
    except StopIteration:
        pass

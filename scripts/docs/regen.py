#!/usr/bin/env python3
"""Regenerates the generated files of the docs and splices them into the docs.

Usage (from anywhere; paths are relative to the repository root):

  python3 scripts/docs/regen.py --run              # rerun every cheap command, then splice
  python3 scripts/docs/regen.py --run --heavy      # also the heavy ones (sweeps, replay, tune)
  python3 scripts/docs/regen.py --run PATH [PATH…] # rerun just these entries, then splice
  python3 scripts/docs/regen.py --splice           # splice only
  python3 scripts/docs/regen.py --check            # verify every block; exit 1 with a diff
  python3 scripts/docs/regen.py --list             # the entries and their cost
  python3 scripts/docs/regen.py --ci [--vdbench PATH] [--cargo-profile NAME]
      # CI: rerun every cheap command except raw timings (benches/raw/) in place,
      # splice, and exit 1 if any committed file changed (git diff)

scripts/docs/commands.tsv lists PATH<TAB>COMMAND[<TAB>COST]. A COMMAND that
names PATH writes it itself; otherwise its stdout becomes PATH (written
atomically, only when the command succeeds). A COMMAND that is only a shell
comment is not run (another entry writes PATH, or the comment says how a
transcribed file was made). COST is cheap (default), heavy or
bench (never rerun unless named). A doc block

  <!-- BEGIN generated: PATH -->
  …the bytes of PATH…
  <!-- END generated -->

is replaced by the current bytes of PATH. The mechanism and the rules the
e2e test (tests/e2e/published_numbers.rs) checks are in docs/GENERATED.md.
Python standard library only.
"""
import argparse
import difflib
import time
import glob
import os
import subprocess
import sys
import tempfile

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
TSV = os.path.join(ROOT, "scripts", "docs", "commands.tsv")
BEGIN = "<!-- BEGIN generated: "
END = "<!-- END generated -->"


def entries():
    """The (path, command, cost) rows of commands.tsv, in order."""
    out = []
    with open(TSV, encoding="utf-8") as f:
        for number, line in enumerate(f, 1):
            line = line.rstrip("\n")
            if not line.strip() or line.startswith("#"):
                continue
            cols = line.split("\t")
            if len(cols) not in (2, 3) or not cols[0] or not cols[1].strip():
                sys.exit(f"{TSV}:{number}: expected PATH<TAB>COMMAND[<TAB>COST], got {line!r}")
            cost = cols[2] if len(cols) == 3 else "cheap"
            if cost not in ("cheap", "heavy", "bench"):
                sys.exit(f"{TSV}:{number}: COST {cost!r}: allowed cheap, heavy, bench")
            out.append((cols[0], cols[1], cost))
    return out


def docs():
    """The docs that may hold blocks (the same set the e2e test checks)."""
    found = ["README.md", "BENCHMARKS.md"]
    found += sorted(glob.glob("results/*.md", root_dir=ROOT))
    found += sorted(glob.glob("results/*/README.md", root_dir=ROOT))
    found += sorted(glob.glob("crates/*/README.md", root_dir=ROOT))
    return found


def write_atomically(path, data):
    directory = os.path.dirname(path) or "."
    os.makedirs(directory, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=".regen.")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def run(selected, vdbench=None, cargo_profile=None):
    """Runs the commands of `selected`. With `vdbench`, that binary stands for
    target/release/vdbench (no release build); with `cargo_profile`,
    `cargo run --release` becomes `cargo run --profile NAME`."""
    if vdbench is None and any("target/release/vdbench" in cmd for _, cmd, _ in selected):
        print("regen: cargo build --release -p vdbench", file=sys.stderr)
        subprocess.run(["cargo", "build", "--release", "-q", "-p", "vdbench"], cwd=ROOT, check=True)
    for path, command, cost in selected:
        if command.lstrip().startswith("#"):
            continue
        if vdbench is not None:
            command = command.replace("target/release/vdbench", vdbench)
        if cargo_profile is not None:
            command = command.replace("cargo run --release", f"cargo run --profile {cargo_profile}")
        print(f"regen: {path} ({cost}): {command}", file=sys.stderr)
        started = time.monotonic()
        # The command writes PATH itself when PATH is a directory (the
        # commands.tsv header: "a PATH ending in / is a directory the command
        # writes whole") or appears in the command; otherwise its stdout is PATH.
        if path.endswith("/") or path.rstrip("/") in command:
            done = subprocess.run(["sh", "-c", command], cwd=ROOT)
            if done.returncode != 0:
                sys.exit(f"regen: {path}: command failed with exit {done.returncode}")
        else:
            done = subprocess.run(["sh", "-c", command], cwd=ROOT, stdout=subprocess.PIPE)
            if done.returncode != 0:
                sys.exit(f"regen: {path}: command failed with exit {done.returncode}; {path} kept")
            write_atomically(os.path.join(ROOT, path), done.stdout)
        print(f"regen: {path}: {time.monotonic() - started:.1f} s", file=sys.stderr)


def ci_rows(table):
    """The rows CI reruns: every cheap one but raw bench output (benches/raw/
    holds timings of one machine at one time, which no rerun reproduces)."""
    return [e for e in table if e[2] == "cheap" and not e[0].startswith("benches/raw/")]


def changed(paths):
    """The files under `paths` that differ from HEAD, and new ones (not ignored)."""
    out = subprocess.run(
        ["git", "status", "--porcelain", "--untracked-files=all", "--", *paths],
        cwd=ROOT, check=True, stdout=subprocess.PIPE, text=True,
    ).stdout
    return [line for line in out.splitlines() if line.strip()]


def spliced(doc, text):
    """The doc with every block replaced by its file; errors as a list."""
    out, errors, rest, line = [], [], text, 1
    while True:
        start = rest.find(BEGIN)
        if start < 0:
            out.append(rest)
            return "".join(out), errors
        head = rest[:start]
        line += head.count("\n")
        close = rest.find(" -->\n", start)
        if close < 0:
            errors.append(f"{doc}:{line}: unterminated BEGIN marker")
            out.append(rest)
            return "".join(out), errors
        path = rest[start + len(BEGIN):close].strip()
        body_start = close + len(" -->\n")
        end = rest.find(END, body_start)
        if end < 0:
            errors.append(f"{doc}:{line}: BEGIN generated: {path} has no END")
            out.append(rest)
            return "".join(out), errors
        try:
            with open(os.path.join(ROOT, path), encoding="utf-8") as f:
                content = f.read()
        except OSError as e:
            errors.append(f"{doc}:{line}: {path}: {e}")
            content = rest[body_start:end]
        if content and not content.endswith("\n"):
            content += "\n"  # the END marker starts a line
        out.append(head + rest[start:body_start] + content)
        line += 1 + rest[body_start:end].count("\n")
        rest = rest[end:]


def splice(check):
    failed = False
    for doc in docs():
        full = os.path.join(ROOT, doc)
        with open(full, encoding="utf-8") as f:
            text = f.read()
        new, errors = spliced(doc, text)
        for e in errors:
            print(e, file=sys.stderr)
            failed = True
        if new == text:
            continue
        if check:
            failed = True
            sys.stdout.writelines(
                difflib.unified_diff(
                    text.splitlines(True), new.splitlines(True), f"{doc} (committed)", f"{doc} (spliced)"
                )
            )
        else:
            write_atomically(full, new.encode("utf-8"))
            print(f"regen: spliced {doc}", file=sys.stderr)
    return failed


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--run", action="store_true", help="rerun commands (all cheap ones, or PATHs), then splice")
    mode.add_argument("--splice", action="store_true", help="splice the current files into the docs")
    mode.add_argument("--check", action="store_true", help="verify the blocks; exit 1 with a diff")
    mode.add_argument("--list", action="store_true", help="print the entries")
    mode.add_argument("--ci", action="store_true", help="rerun the cheap commands (not benches/raw/), splice, fail on any change")
    parser.add_argument("--heavy", action="store_true", help="with --run and no PATH: include heavy entries")
    parser.add_argument("--vdbench", metavar="PATH", help="run this binary for target/release/vdbench (no release build)")
    parser.add_argument("--cargo-profile", metavar="NAME", help="cargo run --profile NAME for cargo run --release")
    parser.add_argument("paths", nargs="*", metavar="PATH")
    args = parser.parse_args()
    table = entries()
    if args.list:
        for path, command, cost in table:
            print(f"{cost}\t{path}\t{command}")
        return
    if args.ci:
        os.environ["PYTHONDONTWRITEBYTECODE"] = "1"  # no __pycache__ in the tree
        rows = ci_rows(table)
        paths = ["."]  # a command may write beside its PATH (reproduce redraws the figures)
        before = changed(paths)
        if before:
            sys.exit("regen --ci: uncommitted changes to generated files or docs; commit or stash first:\n" + "\n".join(before))
        started = time.monotonic()
        run(rows, args.vdbench, args.cargo_profile)
        splice(check=False)
        after = changed(paths)
        print(f"regen --ci: {len(rows)} commands in {time.monotonic() - started:.1f} s", file=sys.stderr)
        if after:
            subprocess.run(["git", "--no-pager", "diff", "--stat", "--", *paths], cwd=ROOT)
            sys.exit("regen --ci: a rerun changed committed files (regenerate them and commit):\n" + "\n".join(after))
        return
    if args.run:
        if args.paths:
            known = {p for p, _, _ in table}
            unknown = [p for p in args.paths if p not in known]
            if unknown:
                sys.exit(f"regen: not in {TSV}: {' '.join(unknown)}")
            run([e for e in table if e[0] in args.paths])
        else:
            allowed = ("cheap", "heavy") if args.heavy else ("cheap",)
            run([e for e in table if e[2] in allowed])
    if splice(check=args.check):
        sys.exit(1)


if __name__ == "__main__":
    main()

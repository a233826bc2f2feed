#!/usr/bin/env bash
# Regenerates every committed generated file, in dependency order (issue 14:
# portable math changed every number once). Run from the repository root:
#
#   scripts/regenerate_all.sh           # everything: the sweeps (vdbench reproduce,
#                                       # about 4.5 min on 2 cores), CLAIMS.md, the
#                                       # real drive, the fault study, the tune
#                                       # reports, then every table spliced into the docs
#   scripts/regenerate_all.sh --quick   # only check the inputs and that every
#                                       # vdbench subcommand used parses (seconds)
#
# The list of files and the command of each is scripts/docs/commands.tsv (one
# source: this script runs `python3 scripts/docs/regen.py --run --heavy`, which
# runs its cheap and heavy rows in order and splices the docs; docs/GENERATED.md).
# Bench rows (timings of one machine) are rerun only by name:
# `python3 scripts/docs/regen.py --run PATH`. Results do not depend on the
# thread count, so the rows' `--jobs 2` only sets the speed.
set -euo pipefail

QUICK=0
for a in "$@"; do
  case "$a" in
    --quick) QUICK=1 ;;
    -h|--help) sed -n '2,17p' "$0"; exit 0 ;;
    *) echo "regenerate_all.sh: unknown argument '$a' (allowed: --quick, --help)" >&2; exit 2 ;;
  esac
done

[ -f Cargo.toml ] && [ -d results ] || { echo "run from the repository root" >&2; exit 2; }
LOG=../shared/data/rtklibexplorer_drive_0708

# Inputs exist and parse (cheap, also in the full run).
cargo build -q -p vdbench
V=target/debug/vdbench
"$V" check scenarios/*.toml > /dev/null
for f in scenarios/sweeps/*.toml; do [ -f "$f" ] || { echo "no sweep files" >&2; exit 1; }; done
[ -d "$LOG" ] || { echo "missing $LOG (the shared drive)" >&2; exit 1; }
bash -n results/real_data/regenerate.sh

if [ "$QUICK" = 1 ]; then
  # Every subcommand that commands.tsv's vdbench rows use parses its --help.
  for sub in $(grep -v '^#' scripts/docs/commands.tsv | grep -oP '(?<!=)target/release/vdbench [a-z-]+' | awk '{print $2}' | sort -u); do
    "$V" "$sub" --help > /dev/null || { echo "FAIL: vdbench $sub --help" >&2; exit 1; }
    echo "ok   vdbench $sub"
  done
  python3 scripts/docs/regen.py --list > /dev/null
  echo "regenerate_all.sh --quick: every command parses"
else
  python3 scripts/docs/regen.py --run --heavy
  echo "regenerate_all.sh: done" >&2
fi

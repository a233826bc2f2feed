#!/usr/bin/env bash
# Regenerates every committed generated file, in dependency order (issue 14:
# portable math changed every number once). Run from the repository root:
#
#   scripts/regenerate_all.sh           # everything (not timed as a whole; reproduce
#                                       # alone took about 4 min on 2 cores)
#   scripts/regenerate_all.sh --quick   # only check that every command parses
#                                       # and its inputs exist (seconds)
#   JOBS=4 scripts/regenerate_all.sh    # worker threads of the sweeps
#
# Steps (each output is named by the doc that cites it):
#   1. vdbench reproduce  -> results/figures/*, results/tables/* (every sweep in
#      scenarios/sweeps/, both calibrate-bias searches), results/CLAIMS.md
#      (results/README.md; ESTIMATORS.md links the estimators_* tables)
#   2. vdbench robustness -> results/ROBUSTNESS.md
#   3. results/real_data/regenerate.sh -> results/REAL_DATA.md,
#      results/real_data/experiment_{a,b,b_clean}.md (results/real_data/README.md)
#   4. vdbench tune       -> results/tune/*.md (commands of results/tune/README.md;
#      each file is the command's stdout)
#
# Then `python3 scripts/docs/regen.py --run` refreshes the tables spliced into
# the docs from these outputs (docs/GENERATED.md); `cargo test --test e2e
# published_numbers` checks every quoted number.
set -euo pipefail

QUICK=0
for a in "$@"; do
  case "$a" in
    --quick) QUICK=1 ;;
    -h|--help) sed -n '2,25p' "$0"; exit 0 ;;
    *) echo "regenerate_all.sh: unknown argument '$a' (allowed: --quick, --help)" >&2; exit 2 ;;
  esac
done

[ -f Cargo.toml ] && [ -d results ] || { echo "run from the repository root" >&2; exit 2; }
JOBS=${JOBS:-$(nproc)}
LOG=../shared/data/rtklibexplorer_drive_0708

if [ "$QUICK" = 1 ]; then
  cargo build -q -p vdbench
  V=${VDBENCH:-target/debug/vdbench}
else
  cargo build -q --release -p vdbench
  V=${VDBENCH:-target/release/vdbench}
fi

# step NAME CMD... : runs CMD, or with --quick checks that `vdbench SUB --help`
# parses (SUB = the word after the binary) and prints the command.
step() {
  local name=$1; shift
  if [ "$QUICK" = 1 ]; then
    "$1" "$2" --help > /dev/null || { echo "FAIL $name: $1 $2 --help" >&2; exit 1; }
    echo "ok   $name: $*"
  else
    echo "== $name: $*" >&2
    local t0=$SECONDS
    "$@"
    echo "   $name done in $((SECONDS - t0)) s" >&2
  fi
}

# Inputs exist and parse (cheap, also in the full run).
"$V" check scenarios/*.toml > /dev/null
for f in scenarios/sweeps/*.toml; do [ -f "$f" ] || { echo "no sweep files" >&2; exit 1; }; done
[ -d "$LOG" ] || { echo "missing $LOG (the shared drive)" >&2; exit 1; }
bash -n results/real_data/regenerate.sh

# 1. Figures, every sweep table, calibrate-bias, CLAIMS.md.
step reproduce "$V" reproduce --out results --jobs "$JOBS"

# 2. The fault study.
step robustness "$V" robustness --out results/ROBUSTNESS.md --jobs "$JOBS"

# 3. The real drive and its experiments.
if [ "$QUICK" = 1 ]; then
  "$V" replay --help > /dev/null && echo "ok   real_data: VDBENCH=$V results/real_data/regenerate.sh"
else
  echo "== real_data: results/real_data/regenerate.sh" >&2
  VDBENCH="$V" results/real_data/regenerate.sh
fi

# 4. vdbench tune reports (stdout of each command, as results/tune/README.md).
FAM="scenarios/straight.toml scenarios/forward_backward_forward.toml scenarios/circle.toml
     scenarios/slalom.toml scenarios/figure_eight.toml scenarios/stop_and_go.toml scenarios/random_forcing.toml"
Q0='estimators.cascade.body_q.jerk_psd=[0.003,0.003,1e-6]'
tune() {
  local out=$1; shift
  if [ "$QUICK" = 1 ]; then
    step "tune $out" "$V" tune "$@"
  else
    echo "== tune -> results/tune/$out" >&2
    # header.py: the report's first line names its command (docs/GENERATED.md).
    python3 scripts/docs/header.py -- "$V" tune "$@" --jobs "$JOBS" > "results/tune/$out.tmp"
    mv "results/tune/$out.tmp" "results/tune/$out"
  fi
}
# shellcheck disable=SC2086 # FAM is a list of paths
tune cascade_heading.md $FAM --estimator cascade --set "$Q0" \
  --param 'body_q.jerk_psd[2]=log:1e-8..1e2:21' --objective heading_rmse_deg --runs 20 --seed 1000
# shellcheck disable=SC2086
tune cascade_linear.md $FAM --estimator cascade --set "$Q0" \
  --param 'body_q.jerk_psd[0],body_q.jerk_psd[1]=log:1e-5..10:13' --objective vel_rmse_mps --runs 20 --seed 1000
# shellcheck disable=SC2086
tune cascade_joint.md $FAM --estimator cascade --set "$Q0" \
  --param 'body_q.jerk_psd[0],body_q.jerk_psd[1]=log:1e-5..10:13' --param 'body_q.jerk_psd[2]=log:1e-8..1e2:21' \
  --objective 'vel_rmse_mps + 0.1*heading_rmse_deg' --runs 20 --seed 1000
# shellcheck disable=SC2086
tune naive_ca.md $FAM --estimator naive-ca --set 'estimators.naive-ca.process_noise.jerk_psd=[0.003,0.003,1e-6]' \
  --param 'process_noise.jerk_psd[0],process_noise.jerk_psd[1]=log:1e-5..10:13' \
  --param 'process_noise.jerk_psd[2]=log:1e-8..1e2:21' \
  --objective 'vel_rmse_mps + 0.1*heading_rmse_deg' --runs 20 --seed 1000
tune replay_drive_0708_heading.md --replay "$LOG" --blocks 4 --runs 2 --estimator cascade \
  --set "$Q0" --param 'body_q.jerk_psd[2]=log:1e-8..1e2:11' --objective heading_rmse_deg

if [ "$QUICK" = 1 ]; then
  echo "regenerate_all.sh --quick: every command parses"
else
  echo "== docs: python3 scripts/docs/regen.py --run" >&2
  python3 scripts/docs/regen.py --run
  echo "regenerate_all.sh: done" >&2
fi

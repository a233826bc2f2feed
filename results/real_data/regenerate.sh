#!/usr/bin/env bash
# Regenerates results/REAL_DATA.md and results/real_data/*.md (issue 10,
# parts 2 and 3: es-ins and its ablation on the shared drive and on the two
# experiments made from it). Run from the repository root after
# `cargo build --release -p vdbench`; every number in those files comes
# from these commands.
set -euo pipefail
V=${VDBENCH:-target/release/vdbench}
LOG=../shared/data/rtklibexplorer_drive_0708
ABL=es-ins,es-ins-no3d,es-ins-nobias,es-ins-nonhc,es-ins-nozupt,es-ins-nogate
# The shared drive with the default flags (gyro heading, no --grade reference).
$V replay $LOG --seeds 100 --vehicle wheeled \
  --estimators cascade,naive-ca,ins-ekf,ins-ekf-bias,ins-rts,$ABL \
  --out results/runs/real_data/drive --report results/REAL_DATA.md
# Experiment (a): the drive cut to start in motion at 120 s, IMU 100 → 10 Hz.
$V replay $LOG --seeds 100 --vehicle wheeled --cut-start 120 --imu-every 10 \
  --estimators ins-ekf,$ABL \
  --out results/runs/real_data/experiment_a --report results/real_data/experiment_a.md
# Experiment (b): a 30 s GNSS outage, with and without 5 % of fixes replaced by 30 m outliers.
$V replay $LOG --seeds 100 --vehicle wheeled --outage 300,330 --outliers 0.05,30 \
  --estimators ins-ekf,$ABL \
  --out results/runs/real_data/experiment_b --report results/real_data/experiment_b.md
$V replay $LOG --seeds 100 --vehicle wheeled --outage 300,330 \
  --estimators ins-ekf,$ABL \
  --out results/runs/real_data/experiment_b_clean --report results/real_data/experiment_b_clean.md

#!/usr/bin/env bash
# Regenerates results/REAL_DATA.md and results/real_data/*.md under the
# rules of issue 22: nothing an estimator or the front end uses comes from
# the reference or from the log's future (the mount is aligned in motion
# from the fused GNSS, the levelling and the stops from the IMU), the GNSS
# is the one the estimators fuse (the drive's and the walk's only position
# source is an RTK track, so it is degraded into a 1 Hz, 2.5 m receiver
# before the front end), and every metric is over the estimates' span
# (coverage). Run from the
# repository root after `cargo build --release -p vdbench`; every number in
# those files comes from these commands.
set -euo pipefail
V=${VDBENCH:-target/release/vdbench}
LOG=../shared/data/rtklibexplorer_drive_0708
WALK=../shared/data/rtklibexplorer_walk_0827
ABL=es-ins,es-ins-no3d,es-ins-nobias,es-ins-nonhc,es-ins-nozupt,es-ins-nogate
# The shared drive with the default flags.
$V replay $LOG --seeds 100 --vehicle wheeled \
  --estimators cascade,naive-ca,ins-ekf,ins-ekf-bias,ins-rts,$ABL \
  --out results/runs/real_data/drive --report results/REAL_DATA.md
# The target command of issue 22, exactly: es-ins and nothing else.
$V replay $LOG --estimators es-ins --vehicle wheeled --seeds 100 \
  --out results/runs/real_data/target --report results/real_data/target.md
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
# The walk, from its folder as published (a person, handheld: --vehicle free).
$V replay $WALK --seeds 100 --vehicle free \
  --estimators es-ins,ins-ekf,naive-ca,cascade,ins-rts \
  --out results/runs/real_data/walk --report results/real_data/walk.md
# The walk from its raw files with the receiver's own NAV-PVT as the GNSS
# (as recorded, issue 23); the .pos is then the reference. One seed: nothing
# in this run is random (no GNSS noise is added).
$V replay $WALK --gnss-file $WALK/gnss_1730.ubx --vehicle free \
  --estimators es-ins,ins-ekf,naive-ca,cascade,ins-rts \
  --out results/runs/real_data/walk_navpvt --report results/real_data/walk_navpvt.md
# Both walks side by side, appended to REAL_DATA.md as a generated block.
cat >> results/REAL_DATA.md <<'MD'

## The walk, both ways (issue 23)

The walk (`../shared/data/rtklibexplorer_walk_0827`) replayed from its
`.pos` alone (its one position source, an RTK track, degraded into a
low-cost receiver, 100 noise seeds) and from its raw files with the
receiver's own NAV-PVT fused as recorded (the `.pos` then the reference;
one run, nothing random); reports `results/real_data/walk.md` and
`results/real_data/walk_navpvt.md`. The receiver's NAV-PVT is its RTK
solution, the one the `.pos` was written from, so its fixes sit within a
millimetre of the reference and no estimator can beat them there: that run
shows the replay path works on a receiver's own log, not how good a
low-cost receiver is.

<!-- BEGIN generated: results/generated/real_data_walk.md -->
<!-- END generated -->
MD
python3 scripts/docs/regen.py --run results/generated/real_data_walk.md

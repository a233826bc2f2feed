//! What `vdbench score` scores a trajectory against: a run's or replay's
//! output folder (`--truth`), or a raw log's reference placed as the replay
//! places it (`--log`, [`crate::replay::score_log`]). Both give the truth,
//! the fixes for `gnss_rmse_m` and the derived `fresh_gnss`, and the IMU
//! times that `coverage` counts against.

use std::path::Path;

use anyhow::Result;
use vdbench_external::trajectory::{imu_times, read_gnss_positions, read_truth, TrajectoryError};
use vdbench_replay::RawDrive;
use vdbench_types::{GnssFix, Trace, TruthSample};

use crate::replay::{score_log, ReplayParams};
use crate::UsageError;

/// The truth side of one `vdbench score`.
#[derive(Debug, Clone)]
pub struct ScoreTarget {
    /// The truth (at the IMU times for a log or a replay folder).
    pub truth: Vec<TruthSample>,
    /// The fixes, for `gnss_rmse_m` and the derived `fresh_gnss`.
    pub gnss: Vec<GnssFix>,
    /// Where the fixes came from (the JSON's `gnss`).
    pub gnss_label: Option<String>,
    /// The coverage grid: every IMU time that asked for an estimate.
    pub grid: Option<Vec<f64>>,
    /// The log's start on its own clock, when the trajectory is stamped on
    /// it (`--trajectory-clock log`).
    pub log_clock_t0_s: Option<f64>,
    /// What the truth came from (the JSON's `truth`).
    pub label: String,
}

/// A malformed file is the user's input (exit status 2); an unreadable one
/// is not.
pub fn trajectory_error(e: TrajectoryError) -> anyhow::Error {
    match e {
        TrajectoryError::Malformed { .. } => UsageError(e.to_string()).into(),
        TrajectoryError::Io { .. } => e.into(),
    }
}

/// The truth of a run or replay folder (truth.csv, with gnss.csv and
/// imu.csv when present) or of a truth CSV / TUM file; `gnss` replaces the
/// fixes beside it.
pub fn of_output(truth_path: &Path, gnss: Option<&Path>) -> Result<ScoreTarget> {
    let (truth, gnss_beside) = read_truth(truth_path).map_err(trajectory_error)?;
    let gnss_path = gnss.map(Path::to_path_buf).or(gnss_beside);
    let fixes = match &gnss_path {
        Some(p) => read_gnss_positions(p).map_err(trajectory_error)?,
        None => Vec::new(),
    };
    // Without imu.csv the estimates' own times are the grid.
    let grid = imu_times(truth_path).map_err(trajectory_error)?;
    Ok(ScoreTarget {
        truth,
        gnss: fixes,
        gnss_label: gnss_path.map(|p| p.display().to_string()),
        grid,
        log_clock_t0_s: None,
        label: truth_path.display().to_string(),
    })
}

/// The truth of the raw log `raw` (read from `log`) as the replay with
/// `params` and `seed` places it, and the notes of how; `gnss` replaces
/// the fixes the replay would fuse; `on_log_clock` when the trajectory is
/// stamped on the log's own clock.
pub fn of_log(
    log: &Path,
    raw: &RawDrive,
    params: &ReplayParams,
    seed: u64,
    gnss: Option<&Path>,
    on_log_clock: bool,
) -> Result<(ScoreTarget, Vec<String>)> {
    let placed = score_log::log_truth(params, raw, seed)?;
    let (fixes, gnss_label) = match gnss {
        Some(p) => (
            read_gnss_positions(p).map_err(trajectory_error)?,
            p.display().to_string(),
        ),
        None => (
            placed.gnss,
            format!("{} (the fixes replay fuses)", log.display()),
        ),
    };
    let target = ScoreTarget {
        truth: placed.truth,
        gnss: fixes,
        gnss_label: Some(gnss_label),
        grid: Some(placed.imu_times_s),
        log_clock_t0_s: on_log_clock.then_some(placed.t0_s),
        label: log.display().to_string(),
    };
    Ok((target, placed.notes))
}

impl ScoreTarget {
    /// Moves a trajectory stamped on the log's clock onto the replay's
    /// ([`score_log::onto_replay_clock`]); nothing otherwise.
    pub fn restamp(&self, trajectory: &mut Trace) {
        if let (Some(t0_s), Some(grid)) = (self.log_clock_t0_s, &self.grid) {
            for e in &mut trajectory.estimates {
                e.t_s = score_log::onto_replay_clock(e.t_s, t0_s, grid);
            }
        }
    }
}

//! `vdbench score TRAJECTORY --log LOG`: what a trajectory made outside
//! vdbench is scored against, taken from the raw log itself — the reference
//! at the IMU times, the fixes the estimators would fuse and the IMU times
//! (the coverage grid) — placed exactly as `vdbench replay LOG --out DIR`
//! writes them to truth.csv, gnss.csv and imu.csv. So `score --log LOG` and
//! `score --truth DIR` give the same numbers, and a log needs no replay
//! first. The reference only scores: nothing here feeds an estimator.

use anyhow::Result;
use vdbench_replay::{reference_at_imu_times, RawDrive};
use vdbench_types::{GnssFix, TruthSample};

use super::{placed_reference, ReplayParams};

/// The scoring side of a raw log, on the replay's map frame and clock
/// (seconds since the log's common start `t0_s`).
#[derive(Debug, Clone)]
pub struct LogTruth {
    /// The reference at every IMU time (truth.csv of `vdbench replay`).
    pub truth: Vec<TruthSample>,
    /// The fixes the estimators would fuse (gnss.csv).
    pub gnss: Vec<GnssFix>,
    /// The IMU times \[s\] (imu.csv's): every sample asks for an estimate.
    pub imu_times_s: Vec<f64>,
    /// The log's common start on its own clock \[s\]: a trajectory stamped
    /// on that clock is shifted by it.
    pub t0_s: f64,
    /// How the front end and the scorer placed the log (for the output).
    pub notes: Vec<String>,
}

/// The reference, GNSS and IMU times of `raw` as the replay with `params`
/// and `seed` places them (the seed matters only where the GNSS is
/// degraded: an RTK-only log).
pub fn log_truth(params: &ReplayParams, raw: &RawDrive, seed: u64) -> Result<LogTruth> {
    let (_, data, truth) = placed_reference(params, raw, seed)?;
    Ok(LogTruth {
        truth: reference_at_imu_times(&truth, &data.imu),
        imu_times_s: data.imu.iter().map(|s| s.t_s).collect(),
        gnss: data.gnss,
        t0_s: data.t0_s,
        notes: data.notes,
    })
}

/// A time stamped on the log's own clock, moved onto the replay's (minus
/// `t0_s`) and snapped to the IMU time it was stamped at when it lies
/// within the log clock's resolution of one: a stamp of 1.75e9 s carries
/// about 2e-7 s of rounding, and the coverage grid matches to 1 ns.
/// `imu_times_s` is sorted (the front end's order).
pub fn onto_replay_clock(t_log_s: f64, t0_s: f64, imu_times_s: &[f64]) -> f64 {
    let t = t_log_s - t0_s;
    // Four units in the last place of the larger operand bound the rounding
    // of the stamp and of the subtraction.
    let resolution_s = 4.0 * f64::EPSILON * t_log_s.abs().max(t0_s.abs());
    let i = imu_times_s.partition_point(|&g| g < t);
    let nearest = [i.checked_sub(1), Some(i)]
        .into_iter()
        .flatten()
        .filter_map(|k| imu_times_s.get(k).copied())
        .min_by(|a, b| (a - t).abs().total_cmp(&(b - t).abs()));
    match nearest {
        Some(g) if (g - t).abs() <= resolution_s => g,
        _ => t,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_log_stamp_lands_on_its_imu_time() {
        // 1752003261.854 + 59.15 is not representable: the stamp is off by
        // ~1e-7 s after the subtraction, and snaps back to 59.15.
        let t0 = 1_752_003_261.854;
        let grid = [59.1, 59.15, 59.2];
        let stamp = t0 + 59.15;
        assert_ne!(stamp - t0, 59.15);
        assert_eq!(onto_replay_clock(stamp, t0, &grid), 59.15);
        assert_eq!(onto_replay_clock(t0 + 59.1, t0, &grid), 59.1);
        assert_eq!(onto_replay_clock(t0 + 59.2, t0, &grid), 59.2);
    }

    #[test]
    fn a_stamp_between_samples_keeps_its_time() {
        // 10 ms from the nearest sample is far beyond the clock's 2e-7 s.
        let t0 = 1_752_003_261.854;
        let grid = [59.1, 59.15];
        let t = onto_replay_clock(t0 + 59.11, t0, &grid);
        assert!((t - 59.11).abs() < 1e-6, "{t}");
        assert_ne!(t, 59.1);
        // Near zero the resolution is tiny: 1e-7 s off stays off.
        assert_eq!(onto_replay_clock(1.0 + 1e-7, 0.0, &[1.0]), 1.0 + 1e-7);
        assert_eq!(onto_replay_clock(5.0, 0.0, &[]), 5.0);
    }
}

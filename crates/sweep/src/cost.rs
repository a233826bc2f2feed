//! A rough cost of `vdbench run` of a scenario, for `vdbench check`
//! (issue 25): peak memory and wall time from per-unit costs measured in
//! release builds on the 2-core machine of BENCHMARKS.md ("The floor's
//! cost", `benches/raw/floor_scaling.txt`). A guide to tell a minute from a
//! day, not a promise: another machine, `--plot` (which keeps every
//! sample) or an external estimator changes it.

use vdbench_sim::SimScenario;

use crate::floor::floor_applies;

/// Memory of a short run with nothing kept \[MiB\] (the 1-segment, 60 s run).
const BASE_MIB: f64 = 9.0;
/// Memory per forcing segment \[KiB\]: the parsed scenario file's document
/// (270.8 MiB at 100,000 segments).
const KIB_PER_SEGMENT: f64 = 2.7;
/// Memory per IMU sample of an offline estimator (`ins-rts` keeps the whole
/// run) \[KiB\] (579.9 MiB at 500,001 samples).
const KIB_PER_KEPT_SAMPLE: f64 = 1.17;
/// Time per simulator step with the default estimators \[µs\] (12.28 s for
/// 25,000 s at dt = 1 ms).
const US_PER_STEP: f64 = 0.49;
/// The floor's time per simulator step \[µs\] (22.04 − 12.28 s over the same).
const FLOOR_US_PER_STEP: f64 = 0.39;
/// Time per forcing segment: parsing, checking, simulating \[µs\].
const US_PER_SEGMENT: f64 = 6.8;
/// The floor's time per forcing piece \[µs\].
const FLOOR_US_PER_SEGMENT: f64 = 4.9;

/// The largest run `vdbench check` accepts without `--allow-large`: peak memory \[MiB\].
pub const LIMIT_MIB: f64 = 2048.0;
/// The largest run `vdbench check` accepts without `--allow-large`: wall time \[s\].
pub const LIMIT_S: f64 = 600.0;

/// The estimated cost of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunCost {
    /// IMU samples of the run.
    pub imu_samples: f64,
    /// Whether the floor is computed ([`floor_applies`]).
    pub floor: bool,
    /// Estimated peak memory \[MiB\].
    pub peak_mib: f64,
    /// Estimated wall time \[s\].
    pub wall_s: f64,
}

impl RunCost {
    /// The cost of running `scenario`; `keeps_whole_run`: an offline
    /// estimator (`ins-rts`) is among those run.
    pub fn estimate(scenario: &SimScenario, keeps_whole_run: bool) -> Self {
        let imu_samples = (scenario.sim.duration_s * scenario.imu.rate_hz).floor() + 1.0;
        let steps = scenario.sim.duration_s / scenario.sim.dt_s;
        let segments = scenario.forcing.len() as f64;
        let floor = floor_applies(scenario);
        let kept = if keeps_whole_run { imu_samples } else { 0.0 };
        let peak_mib =
            BASE_MIB + (segments * KIB_PER_SEGMENT + kept * KIB_PER_KEPT_SAMPLE) / 1024.0;
        let floor_us = if floor {
            steps * FLOOR_US_PER_STEP + segments * FLOOR_US_PER_SEGMENT
        } else {
            0.0
        };
        let wall_s = (steps * US_PER_STEP + segments * US_PER_SEGMENT + floor_us) / 1e6;
        Self {
            imu_samples,
            floor,
            peak_mib,
            wall_s,
        }
    }

    /// Whether the run is above [`LIMIT_MIB`] or [`LIMIT_S`].
    pub fn is_large(&self) -> bool {
        self.peak_mib > LIMIT_MIB || self.wall_s > LIMIT_S
    }

    /// The estimate in words: `cost ≈ 9 MiB, ≈ 0.05 s (the floor included)`.
    pub fn describe(&self) -> String {
        let time = if self.wall_s < 1.0 {
            format!("{:.2} s", self.wall_s)
        } else if self.wall_s < 120.0 {
            format!("{:.0} s", self.wall_s)
        } else {
            format!("{:.0} min", self.wall_s / 60.0)
        };
        format!(
            "cost ≈ {:.0} MiB, ≈ {time} on 2 cores ({}; estimated from BENCHMARKS.md)",
            self.peak_mib,
            if self.floor {
                "the floor included"
            } else {
                "no floor: over 1e6 IMU samples"
            }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn straight(duration_s: f64, segments: usize) -> SimScenario {
        let mut s = SimScenario::default();
        s.sim.duration_s = duration_s;
        s.forcing = (0..segments)
            .map(|k| vdbench_sim::ForcingSegment {
                t_start_s: duration_s * k as f64 / segments as f64,
                t_end_s: duration_s * (k + 1) as f64 / segments as f64,
                fx_n: 20.0,
                fy_n: 0.0,
                mz_nm: 0.0,
            })
            .collect();
        s
    }

    #[test]
    fn the_estimate_reproduces_the_measurements_it_is_made_of() {
        // 25,000 s at dt = 1 ms, IMU 20 Hz, with ins-rts: 25e6 steps ×
        // (0.49 + 0.39) µs = 22.0 s; 9 + 500,001 × 1.17 / 1024 = 580.3 MiB
        // (measured 22.04 s and 579.9 MiB).
        let c = RunCost::estimate(&straight(25_000.0, 1), true);
        assert_eq!(c.imu_samples, 500_001.0);
        assert!(c.floor);
        assert!((c.wall_s - 22.0).abs() < 0.01, "{c:?}");
        assert!((c.peak_mib - 580.3).abs() < 0.1, "{c:?}");
        // 100,000 segments over 60 s: 0.06 × 0.88 + 0.1 × 11.7 = 1.22 s
        // (measured 1.20 s); 9 + (100,000 × 2.7 + 1,201 × 1.17) / 1024 =
        // 274.0 MiB (measured 270.8).
        let c = RunCost::estimate(&straight(60.0, 100_000), true);
        assert!((c.wall_s - 1.2228).abs() < 1e-3, "{c:?}");
        assert!((c.peak_mib - 274.0).abs() < 0.1, "{c:?}");
        assert!(!c.is_large());
    }

    #[test]
    fn a_billion_steps_with_the_floor_are_large() {
        // 50,000 s at dt = 50 µs: 1e9 steps × 0.88 µs = 880 s > 600 s.
        let mut s = straight(50_000.0, 1);
        s.sim.dt_s = 5e-5;
        let c = RunCost::estimate(&s, false);
        assert!(c.floor && (c.wall_s - 880.0).abs() < 1.0, "{c:?}");
        assert!(c.is_large());
        assert!(c.describe().contains("15 min"), "{}", c.describe());
    }

    #[test]
    fn a_week_long_run_is_large_and_skips_the_floor() {
        let c = RunCost::estimate(&straight(7.0 * 86_400.0, 1), true);
        assert!(!c.floor, "{c:?}");
        assert!(c.is_large(), "{c:?}");
        assert!(c.describe().contains("no floor"), "{}", c.describe());
    }
}

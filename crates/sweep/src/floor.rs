//! The true floor beside the measured errors: each estimator's efficiency
//! floor² / MSE against the causal Cramér–Rao bound of the simulated run
//! ([`vdbench_sim::floor`]).
//!
//! The floor depends on the scenario only (it is taken along the noise-free
//! truth), so one value serves every seed of a sweep cell. For a single run
//! the MSE is that run's mean squared error; for a sweep cell it is the mean
//! over runs of each run's MSE (RMSE²), the quantity whose expectation the
//! bound limits.
//!
//! An efficiency above 1 (an error below the floor) is flagged: an unbiased
//! estimator cannot get there in expectation. One that does is helped by its
//! prior (e.g. an initialisation at rest when the truth starts at rest) or a
//! bias that happens to point at the truth; in a single run, noise alone can
//! also do it.

use vdbench_sim::floor::{floor_summaries, FloorInputs, FloorSummary};
use vdbench_sim::SimError;
use vdbench_types::portable;

use crate::metrics::Metrics;

/// The metrics that have a floor: (metric name, floor accessor).
pub const FLOOR_METRICS: [&str; 5] = [
    "pos_rmse_m",
    "dr_rmse_m",
    "vel_rmse_mps",
    "heading_rmse_deg",
    "yaw_rate_rmse_dps",
];

/// Runs longer than this many IMU samples (50,000 s at 20 Hz) skip the
/// floor (`vdbench run`, and `run` of the Python package). Its memory no
/// longer grows with the run (summaries accumulate as the bounds come, the
/// smoothed pass walks fixed blocks), but its time does, at about the run's
/// own cost per sample: past this length it would double a run that is
/// already long (BENCHMARKS.md, "The floor's cost").
pub const FLOOR_MAX_IMU_SAMPLES: f64 = 1e6;

/// Whether `vdbench run` computes the floor of `scenario`: its IMU samples
/// (duration × rate) are at most [`FLOOR_MAX_IMU_SAMPLES`].
pub fn floor_applies(scenario: &vdbench_sim::SimScenario) -> bool {
    scenario.sim.duration_s * scenario.imu.rate_hz <= FLOOR_MAX_IMU_SAMPLES
}

/// Why a run over [`FLOOR_MAX_IMU_SAMPLES`] has no floor (metrics.json's
/// `crb.skipped`).
pub fn floor_skipped() -> String {
    format!(
        "not computed for runs over {FLOOR_MAX_IMU_SAMPLES:.0} IMU samples (its time grows \
         with the run's length at about the run's own cost per sample)"
    )
}

/// The floor of one scenario: the RMS bound per metric and what it leaves out.
#[derive(Debug, Clone, PartialEq)]
pub struct Floor {
    /// The causal floor (data up to each time, as an online filter has)
    /// over the scored samples.
    pub summary: FloorSummary,
    /// The floor from all the run's data, which binds an offline smoother
    /// (`ins-rts`).
    pub smoothed: FloorSummary,
    /// Error processes of the scenario the floor does not model (it is
    /// optimistic when this is not empty).
    pub ignored: Vec<&'static str>,
}

impl Floor {
    /// The floor value of a metric in [`FLOOR_METRICS`], `None` otherwise.
    pub fn get(&self, metric: &str) -> Option<f64> {
        Self::value(&self.summary, metric)
    }

    /// The floor that binds estimator `name`: the smoothed one for an
    /// offline smoother (`ins-rts`, also `ins-rts#2`), else the causal one.
    pub fn for_estimator(&self, name: &str) -> &FloorSummary {
        if is_smoother(name) {
            &self.smoothed
        } else {
            &self.summary
        }
    }

    /// A metric of [`FLOOR_METRICS`] (or `vel_u`/`vel_v`) from a summary.
    pub fn value(s: &FloorSummary, metric: &str) -> Option<f64> {
        Some(match metric {
            "pos_rmse_m" => s.pos_rmse_m,
            "dr_rmse_m" => s.dr_rmse_m,
            "vel_rmse_mps" => s.vel_rmse_mps,
            "vel_u_rmse_mps" => s.vel_u_rmse_mps,
            "vel_v_rmse_mps" => s.vel_v_rmse_mps,
            "heading_rmse_deg" => s.heading_rmse_deg,
            "yaw_rate_rmse_dps" => s.yaw_rate_rmse_dps,
            _ => return None,
        })
    }
}

/// `run` on this thread with the floor of `scenario` (when `compute`)
/// computed beside it on a thread of its own: the floor is a function of
/// the scenario alone and a run streams on one thread, so the floor adds
/// CPU time but little wall time where a second core is free (issue 25;
/// BENCHMARKS.md, "The floor's cost"). A panic of the floor's thread is
/// resumed here, as if the floor had been computed in line.
pub fn with_floor_beside<R>(
    scenario: &vdbench_sim::SimScenario,
    warmup_s: f64,
    compute: bool,
    run: impl FnOnce() -> R,
) -> (R, Option<Result<Floor, SimError>>) {
    std::thread::scope(|scope| {
        let job = compute.then(|| scope.spawn(|| floor_of(scenario, warmup_s)));
        let out = run();
        let floor = job.map(|j| j.join().unwrap_or_else(|p| std::panic::resume_unwind(p)));
        (out, floor)
    })
}

/// The floor of a simulated scenario scored after `warmup_s` (SPEC §5 warm-up).
///
/// Summarised as the bounds come ([`floor_summaries`], bit for bit the
/// summaries of the tracks): no track is kept, so the memory does not grow
/// with the run's length.
pub fn floor_of(scenario: &vdbench_sim::SimScenario, warmup_s: f64) -> Result<Floor, SimError> {
    let inputs = FloorInputs::of(scenario);
    let (summary, smoothed) = floor_summaries(scenario, &inputs, warmup_s)?;
    Ok(Floor {
        summary,
        smoothed,
        ignored: inputs.ignored,
    })
}

/// Whether output name `name` (`ins-rts`, also `ins-rts#2`) is an offline
/// smoother (looks ahead in time): an offline entry of the registry.
pub fn is_smoother(name: &str) -> bool {
    name.split('#')
        .next()
        .is_some_and(|base| vdbench_estimator::registry::Registry::builtin().is_offline(base))
}

/// floor² / MSE; NaN when either is missing, and +∞ for a zero MSE.
pub fn efficiency(floor: f64, mse: f64) -> f64 {
    if !(floor.is_finite() && mse.is_finite() && mse >= 0.0) {
        f64::NAN
    } else if mse == 0.0 {
        f64::INFINITY
    } else {
        floor * floor / mse
    }
}

/// One estimator's efficiency per metric of [`FLOOR_METRICS`] over `runs`
/// (the mean of RMSE² over the runs is the MSE), with the metrics below the
/// floor (efficiency > 1).
#[derive(Debug, Clone, PartialEq)]
pub struct Efficiencies {
    /// `(metric, floor² / MSE)` in [`FLOOR_METRICS`] order.
    pub values: Vec<(&'static str, f64)>,
    /// The metrics whose MSE is below the floor.
    pub below_floor: Vec<&'static str>,
}

/// The efficiencies of estimator `name` whose per-run metrics are `runs`,
/// against the floor that binds it ([`Floor::for_estimator`]).
pub fn efficiencies<'m>(
    floor: &Floor,
    name: &str,
    runs: impl IntoIterator<Item = &'m Metrics>,
) -> Efficiencies {
    let summary = floor.for_estimator(name);
    let runs: Vec<&Metrics> = runs.into_iter().collect();
    let mut values = Vec::new();
    let mut below_floor = Vec::new();
    for metric in FLOOR_METRICS {
        let sq: Vec<f64> = runs
            .iter()
            .map(|m| portable::sq(m.get(metric).unwrap_or(f64::NAN)))
            .collect();
        let mse = if sq.is_empty() {
            f64::NAN
        } else {
            sq.iter().sum::<f64>() / sq.len() as f64
        };
        let e = efficiency(Floor::value(summary, metric).unwrap_or(f64::NAN), mse);
        if e > 1.0 {
            below_floor.push(metric);
        }
        values.push((metric, e));
    }
    Efficiencies {
        values,
        below_floor,
    }
}

/// The sentence printed under a table with a row below the floor.
pub const BELOW_FLOOR_NOTE: &str =
    "below the floor (efficiency > 1): an unbiased estimator cannot \
reach this in expectation; this one is helped by its prior (initialisation) or a bias that \
favours the truth, or — in a single run — by the noise draw";

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::Metrics;

    #[test]
    fn efficiency_by_hand() {
        assert_eq!(efficiency(0.5, 1.0), 0.25);
        assert_eq!(efficiency(2.0, 2.0), 2.0);
        assert!(efficiency(f64::NAN, 1.0).is_nan());
        assert_eq!(efficiency(1.0, 0.0), f64::INFINITY);
    }

    #[test]
    fn mse_is_the_mean_of_squared_rmse_and_below_floor_is_flagged() {
        let summary = FloorSummary {
            pos_rmse_m: 1.0,
            dr_rmse_m: 1.0,
            vel_rmse_mps: 0.1,
            vel_u_rmse_mps: 0.1,
            vel_v_rmse_mps: 0.0,
            heading_rmse_deg: 1.0,
            yaw_rate_rmse_dps: f64::NAN,
            n_samples: 10,
            n_unidentified: 0,
        };
        let mut smoothed = summary;
        smoothed.pos_rmse_m = 0.5;
        let floor = Floor {
            summary,
            smoothed,
            ignored: vec![],
        };
        let mut a = Metrics::nan();
        a.pos_rmse_m = 1.0;
        a.vel_rmse_mps = 0.05;
        let mut b = a;
        b.pos_rmse_m = 3.0;
        b.vel_rmse_mps = 0.05;
        let e = efficiencies(&floor, "cascade", [&a, &b]);
        // pos: MSE = (1 + 9)/2 = 5 → 1/5; vel: MSE = 0.0025 → 0.01/0.0025 = 4.
        assert_eq!(e.values[0], ("pos_rmse_m", 0.2));
        assert!((e.values[2].1 - 4.0).abs() < 1e-12);
        assert!(e.values[1].1.is_nan() && e.values[4].1.is_nan());
        assert_eq!(e.below_floor, vec!["vel_rmse_mps"]);
        // A smoother is held to the all-data floor: 0.25 / 5.
        let e = efficiencies(&floor, "ins-rts#2", [&a, &b]);
        assert_eq!(e.values[0], ("pos_rmse_m", 0.05));
        assert!(is_smoother("ins-rts") && !is_smoother("ins-ekf"));
        // The smoother with bias states is held to the smoothed floor too.
        assert!(is_smoother("ins-rts-bias") && is_smoother("ins-rts-bias#2"));
        assert!(!is_smoother("ins-ekf-bias"));
    }

    #[test]
    fn the_straight_floor_is_finite_and_below_the_gnss_noise() {
        let f = floor_of(&vdbench_sim::presets::straight(), 0.0).unwrap();
        let s = f.summary;
        for v in [
            s.pos_rmse_m,
            s.dr_rmse_m,
            s.vel_rmse_mps,
            s.heading_rmse_deg,
        ] {
            assert!(v.is_finite() && v > 0.0, "{s:?}");
        }
        // 2.5 m per axis GNSS noise: the floor must beat a single fix.
        assert!(s.pos_rmse_m < 2.5 * 2f64.sqrt());
        // Velocity needs two fixes: the first second is unidentified.
        assert!(s.n_unidentified >= 20);
        assert!(f.ignored.is_empty());
    }
}

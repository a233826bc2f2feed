//! One Monte Carlo run: simulate, run every estimator through the driver,
//! pair each estimate with the truth at its time and accumulate the metrics.
//!
//! [`score_streams`] is the reusable core: it needs only a truth track and
//! the two sensor streams, so real-log replay scores against its RTK
//! reference with the very same code ([`run_once`] calls it with the
//! simulator's output).

use vdbench_estimator::driver::run_streams_diagnosed;
use vdbench_estimator::{Estimator, EstimatorConfig, RunInfo, SensorNoise};
use vdbench_sim::simulate;
use vdbench_types::{CascadeDiagnostics, Estimate, GnssFix, ImuSample, Trace, TruthSample};

use crate::metrics::{Metrics, MetricsAccumulator, MetricsConfig, RunResult};
pub use crate::spec::{
    check_truth, noise_of, EstimateTraces, PipelineError, RunSpec, RunTraces, TruthCursor,
};
use crate::spec::{seeded, unique_names};

#[allow(clippy::too_many_arguments)] // the internal core of the public entry points
fn score_impl(
    truth: &[TruthSample],
    gnss: &[GnssFix],
    imu: &[ImuSample],
    estimators: &mut [&mut dyn Estimator],
    base_names: &[&str],
    metrics_cfg: &MetricsConfig,
    keep_traces: bool,
) -> Result<(RunResult, EstimateTraces), PipelineError> {
    metrics_cfg.validate()?;
    check_truth(truth)?;
    // The origin of warm-up and window times: the earliest sample of any stream.
    let t0_s = [
        truth.first().map(|s| s.t_s),
        gnss.first().map(|f| f.t_s),
        imu.first().map(|s| s.t_s),
    ]
    .into_iter()
    .flatten()
    .fold(f64::INFINITY, f64::min);

    // Truth at every fix, once, for the GNSS reference and every estimator.
    let mut cursor = TruthCursor::new(truth);
    let gnss_pairs: Vec<(GnssFix, TruthSample)> = gnss
        .iter()
        .filter_map(|f| cursor.at(f.t_s).map(|t| (*f, t)))
        .collect();
    let mut gnss_acc = MetricsAccumulator::new(*metrics_cfg, t0_s);
    for (f, t) in &gnss_pairs {
        gnss_acc.push_gnss(f, t);
    }
    let gnss_rmse_m = gnss_acc.finish().gnss_rmse_m;

    let names = unique_names(base_names.iter().copied());
    let mut per_estimator = Vec::with_capacity(estimators.len());
    let mut traces = Vec::new();
    let mut failures = Vec::new();
    for (est, name) in estimators.iter_mut().zip(names) {
        let mut acc = MetricsAccumulator::new(*metrics_cfg, t0_s);
        for (f, t) in &gnss_pairs {
            acc.push_gnss(f, t);
        }
        let mut cursor = TruthCursor::new(truth);
        let mut trace = Trace::default();
        let mut times = Vec::new();
        let mut sink = |e: &Estimate, d: Option<&CascadeDiagnostics>| {
            if let Some(t) = cursor.at(e.t_s) {
                acc.push_diagnosed(e, d, &t);
            }
            times.push(e.t_s);
            if keep_traces {
                trace.push(e, d);
            }
        };
        run_streams_diagnosed(&mut **est, gnss, imu, &mut sink).map_err(|source| {
            PipelineError::Stream {
                estimator: name.clone(),
                source,
            }
        })?;
        if let Some(message) = est.take_failure() {
            // Kept for the caller: the wrappers turn it into an error, the
            // `keep_going` ones keep the others' results (issue 26).
            failures.push(crate::metrics::RunFailure {
                estimator: name.clone(),
                message,
            });
            per_estimator.push((name.clone(), Metrics::nan()));
            if keep_traces {
                traces.push((name, Trace::default()));
            }
            continue;
        }
        // Coverage on the IMU times (issue 26).
        times.sort_by(f64::total_cmp);
        crate::coverage::mark(imu.iter().map(|s| s.t_s), &times, |t, hit| {
            acc.sample(t, hit);
        });
        if let Some(last) = truth.last() {
            acc.end_span(last.t_s);
        }
        per_estimator.push((name.clone(), acc.finish()));
        if keep_traces {
            traces.push((name, trace));
        }
    }
    Ok((
        RunResult {
            gnss_rmse_m,
            per_estimator,
            failures,
        },
        traces,
    ))
}

/// The first failure of `r` as an error (the callers that do not keep going).
fn first_failure_is_error<T>(r: (RunResult, T)) -> Result<(RunResult, T), PipelineError> {
    match r.0.failures.first() {
        Some(f) => Err(PipelineError::EstimatorFailed {
            estimator: f.estimator.clone(),
            message: f.message.clone(),
        }),
        None => Ok(r),
    }
}

/// The names the configs give (the names used on the command line and in files).
fn config_names(estimators: &[EstimatorConfig]) -> Vec<&str> {
    estimators.iter().map(EstimatorConfig::name).collect()
}

/// Builds every configured estimator for `noise` and the run `run`; an
/// invalid parameter is an error naming the estimator (never a silently
/// inert estimator).
fn build_all(
    estimators: &[EstimatorConfig],
    noise: &SensorNoise,
    run: &RunInfo,
) -> Result<Vec<Box<dyn Estimator>>, PipelineError> {
    estimators
        .iter()
        .map(|c| {
            c.try_build_for_run(noise, run)
                .map_err(|source| PipelineError::Params {
                    estimator: c.name().to_string(),
                    source,
                })
        })
        .collect()
}

/// Scores already-built estimators (any [`Estimator`], e.g. one under
/// development) exactly as [`score_streams`] does; output names are
/// [`Estimator::name`], made unique with `#2`, `#3`… for repeats.
pub fn score_estimators(
    truth: &[TruthSample],
    gnss: &[GnssFix],
    imu: &[ImuSample],
    estimators: &mut [&mut dyn Estimator],
    metrics_cfg: &MetricsConfig,
) -> Result<RunResult, PipelineError> {
    let names: Vec<String> = estimators.iter().map(|e| e.name().to_string()).collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    score_impl(truth, gnss, imu, estimators, &names, metrics_cfg, false)
        .and_then(first_failure_is_error)
        .map(|(r, _)| r)
}

/// [`score_estimators`] that also returns every estimate of every estimator.
pub fn score_estimators_with_traces(
    truth: &[TruthSample],
    gnss: &[GnssFix],
    imu: &[ImuSample],
    estimators: &mut [&mut dyn Estimator],
    metrics_cfg: &MetricsConfig,
) -> Result<(RunResult, EstimateTraces), PipelineError> {
    let names: Vec<String> = estimators.iter().map(|e| e.name().to_string()).collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    score_impl(truth, gnss, imu, estimators, &names, metrics_cfg, true)
        .and_then(first_failure_is_error)
}

/// Builds every estimator of `estimators` for `noise`, runs it on the given
/// streams and scores it against `truth`; output names are
/// [`EstimatorConfig::name`], made unique with `#2`, `#3`… for repeats.
///
/// `truth` must be time-sorted; estimates are paired with the truth at their
/// time (exact at sample times, linearly interpolated in between, ψ wrapped);
/// estimates and fixes outside the truth track are not scored. Warm-up and
/// window times count from the earliest sample of any stream.
pub fn score_streams(
    truth: &[TruthSample],
    gnss: &[GnssFix],
    imu: &[ImuSample],
    estimators: &[EstimatorConfig],
    noise: &SensorNoise,
    metrics_cfg: &MetricsConfig,
) -> Result<RunResult, PipelineError> {
    let run = RunInfo::default();
    score_streams_for_run(
        truth,
        gnss,
        imu,
        estimators,
        noise,
        metrics_cfg,
        &run,
        false,
    )
    .map(|(r, _)| r)
}

/// [`score_streams`] that also returns every estimate of every estimator.
pub fn score_streams_with_traces(
    truth: &[TruthSample],
    gnss: &[GnssFix],
    imu: &[ImuSample],
    estimators: &[EstimatorConfig],
    noise: &SensorNoise,
    metrics_cfg: &MetricsConfig,
) -> Result<(RunResult, EstimateTraces), PipelineError> {
    let run = RunInfo::default();
    score_streams_for_run(truth, gnss, imu, estimators, noise, metrics_cfg, &run, true)
}

/// [`score_streams`] (`keep_traces` false) or [`score_streams_with_traces`]
/// for one identified run: `run` reaches every estimator's
/// [`EstimatorConfig::build_for_run`] (an external process gets the seed in
/// its header). Without traces the second value is empty.
#[allow(clippy::too_many_arguments)] // the inputs of score_streams plus two
pub fn score_streams_for_run(
    truth: &[TruthSample],
    gnss: &[GnssFix],
    imu: &[ImuSample],
    estimators: &[EstimatorConfig],
    noise: &SensorNoise,
    metrics_cfg: &MetricsConfig,
    run: &RunInfo,
    keep_traces: bool,
) -> Result<(RunResult, EstimateTraces), PipelineError> {
    score_streams_for_run_keep_going(
        truth,
        gnss,
        imu,
        estimators,
        noise,
        metrics_cfg,
        run,
        keep_traces,
    )
    .and_then(first_failure_is_error)
}

/// [`score_streams_for_run`] that goes on past an estimator that fails its
/// run (an external process): it gets all-NaN metrics, an empty trace and
/// a [`crate::metrics::RunFailure`] in [`RunResult::failures`]; the others
/// are scored as without it (`vdbench replay` writes them, issue 26).
#[allow(clippy::too_many_arguments)] // the inputs of score_streams plus two
pub fn score_streams_for_run_keep_going(
    truth: &[TruthSample],
    gnss: &[GnssFix],
    imu: &[ImuSample],
    estimators: &[EstimatorConfig],
    noise: &SensorNoise,
    metrics_cfg: &MetricsConfig,
    run: &RunInfo,
    keep_traces: bool,
) -> Result<(RunResult, EstimateTraces), PipelineError> {
    let mut built = build_all(estimators, noise, run)?;
    let mut refs: Vec<&mut dyn Estimator> = built
        .iter_mut()
        .map(|b| &mut **b as &mut dyn Estimator)
        .collect();
    score_impl(
        truth,
        gnss,
        imu,
        &mut refs,
        &config_names(estimators),
        metrics_cfg,
        keep_traces,
    )
}

/// Every estimator on (GNSS, IMU) without scoring: a replay of a log that
/// has no reference ("not scored"; `vdbench score` scores the estimates
/// later). Output names made unique as [`score_streams`] does.
pub fn estimate_streams_for_run(
    gnss: &[GnssFix],
    imu: &[ImuSample],
    estimators: &[EstimatorConfig],
    noise: &SensorNoise,
    run: &RunInfo,
) -> Result<EstimateTraces, PipelineError> {
    let mut built = build_all(estimators, noise, run)?;
    let names = unique_names(config_names(estimators).iter().copied());
    let mut traces = Vec::with_capacity(built.len());
    for (est, name) in built.iter_mut().zip(names) {
        let mut trace = Trace::default();
        run_streams_diagnosed(&mut **est, gnss, imu, &mut |e, d| trace.push(e, d)).map_err(
            |source| PipelineError::Stream {
                estimator: name.clone(),
                source,
            },
        )?;
        if let Some(message) = est.take_failure() {
            return Err(PipelineError::EstimatorFailed {
                estimator: name,
                message,
            });
        }
        traces.push((name, trace));
    }
    Ok(traces)
}

/// One Monte Carlo run: simulate `spec.scenario` with `seed`, run and score
/// every estimator. Keeps metrics only, in constant memory
/// ([`crate::stream::run_streamed`]; bit-identical to scoring the whole
/// streams): an estimator whose state goes non-finite is stopped and gets
/// all-NaN metrics ([`crate::diverged`] counts them).
pub fn run_once(spec: &RunSpec, seed: u64) -> Result<RunResult, PipelineError> {
    crate::stream::run_streamed(spec, seed, &mut crate::stream::NoSink).map(|r| r.result)
}

/// [`run_once`] for a `--keep-going` sweep: an estimator that fails its run
/// is recorded in [`RunResult::failures`] (all-NaN metrics) instead of
/// failing the run ([`crate::stream::run_streamed_keep_going`]).
pub fn run_once_keep_going(spec: &RunSpec, seed: u64) -> Result<RunResult, PipelineError> {
    crate::stream::run_streamed_keep_going(spec, seed, &mut crate::stream::NoSink).map(|r| r.result)
}

/// [`run_once`] that also returns the simulator output and every estimate.
pub fn run_once_with_traces(spec: &RunSpec, seed: u64) -> Result<RunTraces, PipelineError> {
    let sim = simulate(&spec.scenario, seed)?;
    let (result, estimates) = score_streams_for_run(
        &sim.truth,
        &sim.gnss,
        &sim.imu,
        &spec.estimators,
        &spec.noise,
        &spec.metrics,
        &seeded(seed),
        true,
    )?;
    Ok(RunTraces {
        result,
        sim,
        estimates,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::interpolate;
    use approx::assert_relative_eq;
    use vdbench_types::wrap_angle;

    fn ts(t_s: f64, x_m: f64, psi_rad: f64) -> TruthSample {
        TruthSample {
            t_s,
            x_m,
            psi_rad,
            ..TruthSample::default()
        }
    }

    #[test]
    fn cursor_exact_interpolated_and_outside() {
        let track = [ts(0.0, 0.0, 0.0), ts(1.0, 10.0, 0.2), ts(2.0, 20.0, 0.4)];
        let mut c = TruthCursor::new(&track);
        assert_eq!(c.at(-0.5), None);
        assert_eq!(c.at(0.0).map(|t| t.x_m), Some(0.0));
        let mid = c.at(0.25).expect("inside");
        assert_relative_eq!(mid.x_m, 2.5, epsilon = 1e-12);
        assert_relative_eq!(mid.psi_rad, 0.05, epsilon = 1e-12);
        assert_eq!(
            c.at(1.0 + 1e-12).map(|t| t.x_m),
            Some(10.0),
            "within tolerance = exact"
        );
        assert_relative_eq!(c.at(1.5).map_or(f64::NAN, |t| t.x_m), 15.0, epsilon = 1e-12);
        // Going back in time falls back to a binary search.
        assert_relative_eq!(c.at(0.5).map_or(f64::NAN, |t| t.x_m), 5.0, epsilon = 1e-12);
        assert_eq!(c.at(2.0).map(|t| t.x_m), Some(20.0));
        assert_eq!(c.at(2.1), None);
    }

    #[test]
    fn interpolation_wraps_heading() {
        // 179° → −179°: halfway is 180° (±π), not 0°.
        let a = ts(0.0, 0.0, 179f64.to_radians());
        let b = ts(1.0, 0.0, (-179f64).to_radians());
        let m = interpolate(&a, &b, 0.5);
        assert_relative_eq!(
            wrap_angle(m.psi_rad - std::f64::consts::PI),
            0.0,
            epsilon = 1e-12
        );
        let q = interpolate(&a, &b, 0.25);
        assert_relative_eq!(q.psi_rad, 179.5f64.to_radians(), epsilon = 1e-12);
    }

    #[test]
    fn repeated_names_get_suffixes() {
        assert_eq!(
            unique_names(["cascade", "ins-ekf", "cascade", "cascade"]),
            ["cascade", "ins-ekf", "cascade#2", "cascade#3"]
        );
    }

    #[test]
    fn truth_must_be_sorted_and_non_empty() {
        assert_eq!(check_truth(&[]), Err(PipelineError::EmptyTruth));
        let bad = [ts(0.0, 0.0, 0.0), ts(1.0, 0.0, 0.0), ts(1.0, 0.0, 0.0)];
        assert_eq!(
            check_truth(&bad),
            Err(PipelineError::TruthNotSorted {
                index: 2,
                t_s: 1.0,
                previous_t_s: 1.0
            })
        );
    }
}

//! One Monte Carlo run: simulate, run every estimator through the driver,
//! pair each estimate with the truth at its time and accumulate the metrics.
//!
//! [`score_streams`] is the reusable core: it needs only a truth track and
//! the two sensor streams, so real-log replay scores against its RTK
//! reference with the very same code ([`run_once`] calls it with the
//! simulator's output).

use vdbench_estimator::driver::{run_streams, StreamError};
use vdbench_estimator::{Estimator, EstimatorConfig, ParamError, RunInfo, SensorNoise};
use vdbench_sim::{simulate, SimError, SimOutput, SimScenario};
use vdbench_types::{wrap_angle, Estimate, GnssFix, ImuSample, TruthSample};

use crate::metrics::{Metrics, MetricsAccumulator, MetricsConfig, MetricsError, RunResult};

/// Everything one run needs besides its seed.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// What the simulator does (vehicle, forcing, sensors, duration).
    pub scenario: SimScenario,
    /// The estimators to run on the same streams, in output order.
    pub estimators: Vec<EstimatorConfig>,
    /// What the estimators assume about the sensors (may differ from the
    /// scenario's true noise, to study mis-tuning).
    pub noise: SensorNoise,
    /// Warm-up and steady-state window of the metrics.
    pub metrics: MetricsConfig,
}

impl RunSpec {
    /// A spec whose estimators assume the scenario's true sensor noise and
    /// rates ([`noise_of`]).
    pub fn matched(
        scenario: SimScenario,
        estimators: Vec<EstimatorConfig>,
        metrics: MetricsConfig,
    ) -> Self {
        let noise = noise_of(&scenario);
        Self {
            scenario,
            estimators,
            noise,
            metrics,
        }
    }
}

/// The sensor noise and rates a scenario really has, as an estimator's
/// [`SensorNoise`] (white-noise σ only; Gauss–Markov, outliers and biases
/// have no counterpart there).
pub fn noise_of(scenario: &SimScenario) -> SensorNoise {
    SensorNoise {
        gnss_sigma_m: scenario.gnss.sigma_m,
        gnss_rate_hz: scenario.gnss.rate_hz,
        heading_sigma_rad: scenario.imu.heading_sigma_rad,
        gyro_sigma_radps: scenario.imu.gyro_sigma_radps,
        accel_sigma_mps2: scenario.imu.accel_sigma_mps2,
        imu_rate_hz: scenario.imu.rate_hz,
    }
}

/// Why a run could not be scored.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PipelineError {
    /// The scenario was refused by the simulator.
    #[error("scenario: {0}")]
    Sim(#[from] SimError),
    /// The metrics configuration is invalid.
    #[error("metrics: {0}")]
    Metrics(#[from] MetricsError),
    /// The driver refused the streams for this estimator.
    #[error("estimator {estimator}: {source}")]
    Stream {
        /// Estimator name.
        estimator: String,
        /// The driver's error.
        source: StreamError,
    },
    /// The simulated truth went non-finite (the scenario's dynamics overflowed).
    #[error(
        "the simulated truth went non-finite at t = {} s: x = {} m, y = {} m, ψ = {} rad, \
         u = {} m/s, v = {} m/s, r = {} rad/s",
        truth.t_s, truth.x_m, truth.y_m, truth.psi_rad, truth.u_mps, truth.v_mps, truth.r_radps
    )]
    TruthNotFinite {
        /// The first non-finite truth sample.
        truth: TruthSample,
    },
    /// An estimator's parameters (or the sensor description) are invalid.
    #[error("estimator {estimator}: {source}")]
    Params {
        /// Estimator name.
        estimator: String,
        /// The first invalid parameter.
        source: ParamError,
    },
    /// An estimator reported that its run failed ([`Estimator::take_failure`]:
    /// an external process crashed, hung or answered malformed lines).
    #[error("estimator {estimator}: {message}")]
    EstimatorFailed {
        /// Estimator name.
        estimator: String,
        /// What went wrong, with the estimator's own details.
        message: String,
    },
    /// There is no truth to score against.
    #[error("the truth track is empty")]
    EmptyTruth,
    /// Truth times must be finite and strictly increasing.
    #[error("truth sample {index} at t = {t_s} s does not follow t = {previous_t_s} s")]
    TruthNotSorted {
        /// Index of the offending sample.
        index: usize,
        /// Its time \[s\].
        t_s: f64,
        /// The previous sample's time \[s\].
        previous_t_s: f64,
    },
}

/// `(estimator name, every estimate in output order)` per estimator.
pub type EstimateTraces = Vec<(String, Vec<Estimate>)>;

/// Everything a single run produced, for the CLI's `run` command and plots.
#[derive(Debug, Clone)]
pub struct RunTraces {
    /// The metrics.
    pub result: RunResult,
    /// The simulator's truth and sensor streams.
    pub sim: SimOutput,
    /// `(estimator name, every estimate)` in the order of the spec.
    pub estimates: EstimateTraces,
}

/// Times closer than this are the same sample time \[s\] (as `SimOutput::truth_at`).
const TIME_TOLERANCE_S: f64 = 1e-9;

/// Walks a time-sorted truth track alongside time-ordered queries: O(1) per
/// query in order, a binary search when a query goes back in time. This is
/// how every estimate is paired with the truth at its time (`vdbench score`
/// uses it for its interpolating association).
#[derive(Debug, Clone)]
pub struct TruthCursor<'a> {
    truth: &'a [TruthSample],
    i: usize,
}

impl<'a> TruthCursor<'a> {
    /// A cursor at the start of `truth` (time-sorted).
    pub fn new(truth: &'a [TruthSample]) -> Self {
        Self { truth, i: 0 }
    }

    /// The truth at `t_s`: the sample itself at a sample time, else the
    /// linear interpolation of its neighbours (ψ along the shorter arc);
    /// `None` outside the track.
    pub fn at(&mut self, t_s: f64) -> Option<TruthSample> {
        let tr = self.truth;
        let (first, last) = (tr.first()?, tr.last()?);
        if !(t_s >= first.t_s - TIME_TOLERANCE_S && t_s <= last.t_s + TIME_TOLERANCE_S) {
            return None;
        }
        if tr[self.i].t_s > t_s + TIME_TOLERANCE_S {
            self.i = tr
                .partition_point(|s| s.t_s <= t_s + TIME_TOLERANCE_S)
                .saturating_sub(1);
        }
        while self.i + 1 < tr.len() && tr[self.i + 1].t_s <= t_s + TIME_TOLERANCE_S {
            self.i += 1;
        }
        let a = &tr[self.i];
        if (a.t_s - t_s).abs() <= TIME_TOLERANCE_S {
            return Some(*a);
        }
        let b = tr.get(self.i + 1)?;
        Some(interpolate(a, b, t_s))
    }
}

/// Linear interpolation between two truth samples at `t_s`, wrapping ψ.
pub(crate) fn interpolate(a: &TruthSample, b: &TruthSample, t_s: f64) -> TruthSample {
    let s = (t_s - a.t_s) / (b.t_s - a.t_s);
    let lerp = |x: f64, y: f64| x + s * (y - x);
    TruthSample {
        t_s,
        x_m: lerp(a.x_m, b.x_m),
        y_m: lerp(a.y_m, b.y_m),
        // SPEC §1: heading differences are wrapped, so interpolate along the
        // shorter arc (179° → −179° passes through 180°, not 0°).
        psi_rad: wrap_angle(a.psi_rad + s * wrap_angle(b.psi_rad - a.psi_rad)),
        u_mps: lerp(a.u_mps, b.u_mps),
        v_mps: lerp(a.v_mps, b.v_mps),
        r_radps: lerp(a.r_radps, b.r_radps),
        ax_mps2: lerp(a.ax_mps2, b.ax_mps2),
        ay_mps2: lerp(a.ay_mps2, b.ay_mps2),
    }
}

/// Checks that `truth` is non-empty with finite, strictly increasing times.
pub fn check_truth(truth: &[TruthSample]) -> Result<(), PipelineError> {
    let first = truth.first().ok_or(PipelineError::EmptyTruth)?;
    if !first.t_s.is_finite() {
        return Err(PipelineError::TruthNotSorted {
            index: 0,
            t_s: first.t_s,
            previous_t_s: f64::NEG_INFINITY,
        });
    }
    for (index, w) in truth.windows(2).enumerate() {
        if !(w[1].t_s > w[0].t_s && w[1].t_s.is_finite()) {
            return Err(PipelineError::TruthNotSorted {
                index: index + 1,
                t_s: w[1].t_s,
                previous_t_s: w[0].t_s,
            });
        }
    }
    Ok(())
}

/// Unique output names: the second `cascade` of a spec is `cascade#2`.
pub(crate) fn unique_names<'n>(names: impl IntoIterator<Item = &'n str>) -> Vec<String> {
    let names: Vec<&str> = names.into_iter().collect();
    names
        .iter()
        .enumerate()
        .map(
            |(i, &name)| match names[..=i].iter().filter(|&&o| o == name).count() {
                1 => name.to_string(),
                k => format!("{name}#{k}"),
            },
        )
        .collect()
}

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
        let mut trace = Vec::new();
        let mut times = Vec::new();
        let mut sink = |e: &Estimate| {
            if let Some(t) = cursor.at(e.t_s) {
                acc.push(e, &t);
            }
            times.push(e.t_s);
            if keep_traces {
                trace.push(*e);
            }
        };
        run_streams(&mut **est, gnss, imu, &mut sink).map_err(|source| PipelineError::Stream {
            estimator: name.clone(),
            source,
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
                traces.push((name, Vec::new()));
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
        let mut trace = Vec::new();
        run_streams(&mut **est, gnss, imu, &mut |e: &Estimate| trace.push(*e)).map_err(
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

/// The run info of simulated run `seed` (the scenario name is the
/// estimator factory's to know).
pub(crate) fn seeded(seed: u64) -> RunInfo {
    RunInfo {
        scenario: String::new(),
        seed: Some(seed),
    }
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
    use approx::assert_relative_eq;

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

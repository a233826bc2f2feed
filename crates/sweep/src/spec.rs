//! What one run is and how it fails, shared by the whole-run pipeline
//! ([`crate::pipeline`]) and the streamed run ([`crate::stream`]):
//! [`RunSpec`], [`PipelineError`], and the pairing of an estimate with the
//! truth at its time ([`TruthCursor`]). Re-exported by [`crate::pipeline`].

use vdbench_estimator::driver::StreamError;
use vdbench_estimator::{EstimatorConfig, ParamError, RunInfo, SensorNoise};
use vdbench_sim::{SimError, SimOutput, SimScenario};
use vdbench_types::{wrap_angle, Trace, TruthSample};

use crate::metrics::{MetricsConfig, MetricsError, RunResult};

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

/// `(estimator name, every estimate in output order with its diagnostics)`
/// per estimator.
pub type EstimateTraces = Vec<(String, Trace)>;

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

/// The run info of simulated run `seed` (the scenario name is the
/// estimator factory's to know).
pub(crate) fn seeded(seed: u64) -> RunInfo {
    RunInfo {
        scenario: String::new(),
        seed: Some(seed),
    }
}

//! Estimators for velocity-denied planar robots (SPEC §3–§4).
//!
//! * [`kalman`] — the shared Kalman core (predict, row-selective Joseph update).
//! * [`gate`] — the shared χ² innovation gate with reset after sustained rejection.
//! * [`cascade`] — the thesis's cascading, dual-frame, motion-tracking estimator.
//! * [`naive_ca`], [`ins_ekf`] (with its RTS smoother) — the baselines a
//!   user would pick instead — and [`bound`], the `ins-ekf` model steady
//!   state (the best any estimator could do *if* the motion were the
//!   white-acceleration process `ins-ekf` assumes; a reference, not a limit).
//! * [`es_ins`] — an error-state INS/GNSS filter for real robots (3D
//!   attitude, biases, gated GNSS, NHC and ZUPT).
//! * [`driver`] — feeds time-ordered GNSS/IMU streams to any [`Estimator`].
//! * [`resolved`] — the built-in estimator names and every estimator's
//!   parameters at once ([`resolved::ResolvedEstimators`]).
//! * [`registry`] — which estimators exist: name, online/offline, parameter
//!   table, named variants; the built-in entries are [`BUILTINS`] below.
//!
//! Architecture invariant: estimators consume sensor streams only. They never
//! see ground truth, never read files, and know nothing of TOML.
#![warn(missing_docs)]

pub mod bound;
pub mod ca_model;
pub mod cascade;
pub mod driver;
pub mod es_ins;
pub mod gain;
pub mod gate;
pub mod ins_ekf;
pub mod kalman;
pub mod naive_ca;
mod param_error;
mod pending;
pub mod registry;
pub mod resolved;
mod variants;

pub use variants::ES_INS_ABLATIONS;

pub use registry::EstimatorEntry;
use registry::Timing;

/// The built-in estimators, in listing order (`ESTIMATOR_NAMES`, the
/// "allowed" lists of errors). A new built-in estimator is its module (a
/// `mod` line above) plus one row here: ARCHITECTURE.md, "Adding an
/// estimator".
pub const BUILTINS: &[EstimatorEntry] = &[
    EstimatorEntry {
        name: "cascade",
        timing: Timing::Online,
        default_run: true,
        table: Some("cascade"),
        config: |r| EstimatorConfig::Cascade(r.cascade.clone()),
        variants: Some(variants::cascade_beta),
        variants_doc: "cascade-b<β>",
    },
    EstimatorEntry {
        name: "naive-ca",
        timing: Timing::Online,
        default_run: true,
        table: Some("naive-ca"),
        config: |r| EstimatorConfig::NaiveCa(r.naive_ca.clone()),
        variants: None,
        variants_doc: "",
    },
    EstimatorEntry {
        name: "ins-ekf",
        timing: Timing::Online,
        default_run: true,
        table: Some("ins-ekf"),
        config: |r| EstimatorConfig::InsEkf(r.ins_ekf.clone()),
        // Claims every `…-bias` name, `ins-rts-bias` included.
        variants: Some(variants::ins_bias),
        variants_doc: "ins-ekf-bias",
    },
    EstimatorEntry {
        name: "ins-rts",
        timing: Timing::Offline,
        default_run: true,
        table: Some("ins-ekf"),
        config: |r| EstimatorConfig::InsRts(r.ins_ekf.clone()),
        // `ins-rts-bias` is resolved by ins-ekf's rule (one `-bias` rule).
        variants: None,
        variants_doc: "ins-rts-bias",
    },
    EstimatorEntry {
        name: "es-ins",
        timing: Timing::Online,
        default_run: false,
        table: Some("es-ins"),
        config: |r| EstimatorConfig::EsIns(r.es_ins.clone()),
        variants: Some(variants::es_ins_ablation),
        variants_doc: "es-ins{-no3d,-nobias,-nonhc,-nozupt,-nogate}",
    },
];

pub use param_error::ParamError;

pub use vdbench_types::{CascadeDiagnostics, Estimate, GnssFix, ImuSample, Trace};

/// The estimator names `estimators.run` and `--estimators` accept
/// (re-exported by [`resolved`]). Derived from the registry's built-in entries ([`crate::BUILTINS`]).
pub const ESTIMATOR_NAMES: [&str; crate::BUILTINS.len()] = names_of(crate::BUILTINS);

/// The names `estimators.run` lists when a scenario leaves it out
/// (the entries with `default_run`).
pub const DEFAULT_RUN: [&str; default_run_len(crate::BUILTINS)] = default_run_of(crate::BUILTINS);

// Computed here, next to the table, so that neither `registry` (which
// reads `ResolvedEstimators`) nor `resolved` imports the other both ways.
const fn names_of<const N: usize>(entries: &[EstimatorEntry]) -> [&'static str; N] {
    let mut out = [""; N];
    let mut i = 0;
    while i < N {
        out[i] = entries[i].name;
        i += 1;
    }
    out
}

const fn default_run_len(entries: &[EstimatorEntry]) -> usize {
    let mut n = 0;
    let mut i = 0;
    while i < entries.len() {
        if entries[i].default_run {
            n += 1;
        }
        i += 1;
    }
    n
}

const fn default_run_of<const N: usize>(entries: &[EstimatorEntry]) -> [&'static str; N] {
    let mut out = [""; N];
    let (mut i, mut k) = (0, 0);
    while i < entries.len() {
        if entries[i].default_run {
            out[k] = entries[i].name;
            k += 1;
        }
        i += 1;
    }
    out
}

/// What the estimator believes about its sensors: noise standard deviations
/// and nominal rates. By default these are the simulator's true values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorNoise {
    /// GNSS position σ per axis \[m\].
    pub gnss_sigma_m: f64,
    /// Nominal GNSS rate \[Hz\] (its period T sets the covariance-gain profile).
    pub gnss_rate_hz: f64,
    /// AHRS heading σ \[rad\].
    pub heading_sigma_rad: f64,
    /// Gyro yaw-rate σ \[rad/s\].
    pub gyro_sigma_radps: f64,
    /// Accelerometer σ per axis \[m/s²\].
    pub accel_sigma_mps2: f64,
    /// Nominal IMU rate \[Hz\].
    pub imu_rate_hz: f64,
}

impl Default for SensorNoise {
    /// SPEC §2 Table 3 ([`vdbench_types::spec_gnss`], [`vdbench_types::spec_imu`]).
    fn default() -> Self {
        use vdbench_types::spec_imu;
        Self {
            gnss_sigma_m: vdbench_types::spec_gnss::SIGMA_M,
            gnss_rate_hz: vdbench_types::spec_gnss::RATE_HZ,
            heading_sigma_rad: spec_imu::HEADING_SIGMA_DEG.to_radians(),
            gyro_sigma_radps: spec_imu::GYRO_SIGMA_DPS.to_radians(),
            accel_sigma_mps2: spec_imu::ACCEL_SIGMA_MPS2,
            imu_rate_hz: spec_imu::RATE_HZ,
        }
    }
}

impl SensorNoise {
    /// Checks the sensor description an estimator is built for: every σ and
    /// rate finite and > 0 (the filters weight by 1/σ² and divide by the
    /// rates; field names prefixed `noise.`).
    pub fn validate(&self) -> Result<(), ParamError> {
        use param_error::check_positive;
        check_positive("noise.gnss_sigma_m", self.gnss_sigma_m)?;
        check_positive("noise.gnss_rate_hz", self.gnss_rate_hz)?;
        check_positive("noise.heading_sigma_rad", self.heading_sigma_rad)?;
        check_positive("noise.gyro_sigma_radps", self.gyro_sigma_radps)?;
        check_positive("noise.accel_sigma_mps2", self.accel_sigma_mps2)?;
        check_positive("noise.imu_rate_hz", self.imu_rate_hz)?;
        Ok(())
    }
}

/// An estimator: consumes GNSS fixes and IMU samples in time order and emits
/// one [`Estimate`] per iteration.
///
/// The [`driver`] delivers every fix with `t ≤` an IMU sample's time before
/// that sample. Online estimators return their estimate from
/// [`Estimator::on_imu`]; offline ones (the RTS smoother) return `None` there
/// and everything from [`Estimator::finish`].
pub trait Estimator: Send {
    /// The estimator's short name (`cascade`, `ins-ekf`, …), used in files.
    fn name(&self) -> &str;
    /// A fresh GNSS fix arrived (held until the next IMU iteration uses it).
    fn on_gnss(&mut self, fix: &GnssFix);
    /// An IMU sample arrived: run one iteration; `None` before initialisation.
    fn on_imu(&mut self, imu: &ImuSample) -> Option<Estimate>;
    /// The diagnostics of the estimate that [`Estimator::on_imu`] returned
    /// last (a side channel, so that estimates stay small): `None` for an
    /// estimator without them (the default; only the cascade has them).
    fn diagnostics(&self) -> Option<&CascadeDiagnostics> {
        None
    }
    /// End of the streams: offline estimators emit their whole history here.
    fn finish(&mut self) -> Vec<Estimate> {
        Vec::new()
    }
    /// After [`Estimator::finish`]: the diagnostics of the estimates it
    /// returned, one each in order, or none (the default). An external
    /// estimator reports the `z_v_*` columns of its rows here.
    fn take_finish_diagnostics(&mut self) -> Vec<CascadeDiagnostics> {
        Vec::new()
    }
    /// After [`Estimator::finish`]: why this run's estimates cannot be
    /// trusted, if they cannot. Built-in filters never fail (`None`); an
    /// estimator in another process reports a crash, a hang or a malformed
    /// reply here, and the pipeline turns it into an error for the run.
    fn take_failure(&mut self) -> Option<String> {
        None
    }
}

/// What a run tells the estimators built for it. In-process filters ignore
/// it; an external estimator passes it to its process in the protocol header
/// (docs/PROTOCOL.md) and names the seed in its errors.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RunInfo {
    /// Scenario (or replayed log) name; empty when unknown.
    pub scenario: String,
    /// The run's seed; `None` when the streams did not come from a seed.
    pub seed: Option<u64>,
}

/// Builds estimators that are not compiled into this crate: a Rust type of
/// the user's own crate, or a process speaking the line protocol
/// (`vdbench-external`). Held by [`EstimatorConfig::Custom`], so sweeps,
/// replay and `run` treat it like a built-in estimator.
pub trait EstimatorFactory: Send + Sync + std::fmt::Debug {
    /// A fresh estimator for one run.
    fn build(&self, noise: &SensorNoise, run: &RunInfo) -> Box<dyn Estimator>;
    /// Everything that determines the estimator's output, as text: two
    /// factories with the same text are equal, and a sweep's resume hash
    /// covers it.
    fn describe(&self) -> String;
}

/// A named [`EstimatorFactory`] (see [`EstimatorConfig::Custom`]).
#[derive(Clone)]
pub struct CustomEstimator {
    /// Output name (files, tables).
    pub name: String,
    /// What builds it.
    pub factory: std::sync::Arc<dyn EstimatorFactory>,
}

impl CustomEstimator {
    /// A custom estimator called `name`.
    pub fn new(name: impl Into<String>, factory: impl EstimatorFactory + 'static) -> Self {
        Self {
            name: name.into(),
            factory: std::sync::Arc::new(factory),
        }
    }
}

impl std::fmt::Debug for CustomEstimator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Custom {{ name: {:?}, {} }}",
            self.name,
            self.factory.describe()
        )
    }
}

impl PartialEq for CustomEstimator {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name && self.factory.describe() == other.factory.describe()
    }
}

/// Which estimator to build, with its parameters: the one enum that sweeps,
/// replay and the CLI use to treat every estimator alike.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum EstimatorConfig {
    /// The thesis cascade (SPEC §3).
    Cascade(cascade::CascadeParams),
    /// One 9-state constant-acceleration KF in the map frame (SPEC §4).
    NaiveCa(naive_ca::NaiveCaParams),
    /// Loosely coupled 2D INS/GNSS EKF (SPEC §4).
    InsEkf(ins_ekf::InsEkfParams),
    /// `ins-ekf` followed by a Rauch–Tung–Striebel smoother (offline).
    InsRts(ins_ekf::InsEkfParams),
    /// Error-state INS/GNSS with 3D attitude, biases, gating, NHC and ZUPT.
    EsIns(es_ins::EsInsParams),
    /// An estimator from outside this crate (a user's Rust type, an external process).
    Custom(CustomEstimator),
}

impl EstimatorConfig {
    /// The estimator's name as used on the command line and in files.
    pub fn name(&self) -> &str {
        match self {
            Self::Cascade(_) => "cascade",
            Self::NaiveCa(_) => "naive-ca",
            Self::InsEkf(_) => "ins-ekf",
            Self::InsRts(_) => "ins-rts",
            Self::EsIns(_) => "es-ins",
            Self::Custom(c) => &c.name,
        }
    }

    /// Whether it is a built-in offline estimator (its [`BUILTINS`] entry
    /// says [`Timing::Offline`]): it emits at `finish` and keeps the whole
    /// run. By name, so a built-in held as [`Self::Custom`] counts too
    /// (external estimators cannot take a built-in name).
    pub fn is_offline(&self) -> bool {
        BUILTINS
            .iter()
            .any(|e| e.name == self.name() && e.timing == Timing::Offline)
    }

    /// Checks the parameters and the sensor description once, into a
    /// configuration that always builds a working estimator.
    pub fn check(&self, noise: &SensorNoise) -> Result<CheckedEstimatorConfig, ParamError> {
        noise.validate()?;
        match self {
            Self::Cascade(p) => p.validate()?,
            Self::NaiveCa(p) => p.validate()?,
            Self::InsEkf(p) | Self::InsRts(p) => p.validate()?,
            Self::EsIns(p) => p.validate()?,
            // A custom estimator's factory checks its own parameters.
            Self::Custom(_) => {}
        }
        Ok(CheckedEstimatorConfig {
            config: self.clone(),
            noise: *noise,
        })
    }

    /// Builds the estimator for sensors described by `noise`, or returns
    /// the first invalid parameter ([`EstimatorConfig::check`]).
    pub fn try_build(&self, noise: &SensorNoise) -> Result<Box<dyn Estimator>, ParamError> {
        self.try_build_for_run(noise, &RunInfo::default())
    }

    /// [`EstimatorConfig::try_build`] for one identified run (external
    /// estimators put `run` into their protocol header and errors).
    pub fn try_build_for_run(
        &self,
        noise: &SensorNoise,
        run: &RunInfo,
    ) -> Result<Box<dyn Estimator>, ParamError> {
        Ok(self.check(noise)?.build_for_run(run))
    }
}

/// An [`EstimatorConfig`] with its [`SensorNoise`], both validated
/// ([`EstimatorConfig::check`]): building it cannot fail.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedEstimatorConfig {
    config: EstimatorConfig,
    noise: SensorNoise,
}

impl CheckedEstimatorConfig {
    /// The configuration.
    pub fn config(&self) -> &EstimatorConfig {
        &self.config
    }

    /// The sensor description.
    pub fn noise(&self) -> &SensorNoise {
        &self.noise
    }

    /// Builds the estimator.
    pub fn build(&self) -> Box<dyn Estimator> {
        self.build_for_run(&RunInfo::default())
    }

    /// Builds the estimator for one identified run.
    pub fn build_for_run(&self, run: &RunInfo) -> Box<dyn Estimator> {
        // Checked in `EstimatorConfig::check`: no constructor validates again.
        let noise = self.noise;
        match &self.config {
            EstimatorConfig::Cascade(p) => {
                Box::new(cascade::Cascade::from_checked(p.clone(), noise))
            }
            EstimatorConfig::NaiveCa(p) => {
                Box::new(naive_ca::NaiveCa::from_checked(p.clone(), noise))
            }
            EstimatorConfig::InsEkf(p) => Box::new(ins_ekf::InsEkf::from_checked(p.clone(), noise)),
            EstimatorConfig::InsRts(p) => Box::new(ins_ekf::InsRts::from_checked(p.clone(), noise)),
            EstimatorConfig::EsIns(p) => Box::new(es_ins::EsIns::from_checked(p.clone(), noise)),
            EstimatorConfig::Custom(c) => c.factory.build(&noise, run),
        }
    }
}

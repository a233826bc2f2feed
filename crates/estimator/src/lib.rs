//! Estimators for velocity-denied planar robots (SPEC §3–§4).
//!
//! * [`kalman`] — the shared Kalman core (predict, row-selective Joseph update).
//! * [`cascade`] — the thesis's cascading, dual-frame, motion-tracking estimator.
//! * [`naive_ca`], [`ins_ekf`] (with its RTS smoother) and [`bound`] — the
//!   baselines a user would pick instead.
//! * [`es_ins`] — an error-state INS/GNSS filter for real robots (3D
//!   attitude, biases, gated GNSS, NHC and ZUPT).
//! * [`driver`] — feeds time-ordered GNSS/IMU streams to any [`Estimator`].
//!
//! Architecture invariant: estimators consume sensor streams only. They never
//! see ground truth, never read files, and know nothing of TOML.
#![warn(missing_docs)]

pub mod bound;
pub mod cascade;
pub mod driver;
pub mod es_ins;
pub mod gain;
pub mod ins_ekf;
pub mod kalman;
pub mod naive_ca;

pub use vdbench_types::{Estimate, GnssFix, ImuSample};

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
    /// SPEC §2 Table 3: 2.5 m at 1 Hz, 5°, 5 °/s, 0.6 m/s² at 20 Hz.
    fn default() -> Self {
        Self {
            gnss_sigma_m: 2.5,
            gnss_rate_hz: 1.0,
            heading_sigma_rad: 5f64.to_radians(),
            gyro_sigma_radps: 5f64.to_radians(),
            accel_sigma_mps2: 0.6,
            imu_rate_hz: 20.0,
        }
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
    /// End of the streams: offline estimators emit their whole history here.
    fn finish(&mut self) -> Vec<Estimate> {
        Vec::new()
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
}

impl EstimatorConfig {
    /// The estimator's name as used on the command line and in files.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Cascade(_) => "cascade",
            Self::NaiveCa(_) => "naive-ca",
            Self::InsEkf(_) => "ins-ekf",
            Self::InsRts(_) => "ins-rts",
            Self::EsIns(_) => "es-ins",
        }
    }

    /// Builds the estimator for sensors described by `noise`.
    pub fn build(&self, noise: &SensorNoise) -> Box<dyn Estimator> {
        match self {
            Self::Cascade(p) => Box::new(cascade::Cascade::new(p.clone(), *noise)),
            Self::NaiveCa(p) => Box::new(naive_ca::NaiveCa::new(p.clone(), *noise)),
            Self::InsEkf(p) => Box::new(ins_ekf::InsEkf::new(p.clone(), *noise)),
            Self::InsRts(p) => Box::new(ins_ekf::InsRts::new(p.clone(), *noise)),
            Self::EsIns(p) => Box::new(es_ins::EsIns::new(p.clone(), *noise)),
        }
    }
}

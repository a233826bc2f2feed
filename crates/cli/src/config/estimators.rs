//! `[estimators]`: which estimators run, and their parameters (SPEC §3–§4).
//!
//! Every parameter key is optional; a left-out key takes the estimator
//! crate's own default (`CascadeParams::default()` and friends, documented
//! there and in the commented block at the end of `scenarios/straight.toml`),
//! so the defaults are not repeated here. Variants are lowercase strings
//! (`combination = "inverse_variance"`); angles are in degrees like the rest
//! of the file; process-noise densities are in the estimator's state units
//! (radians for ψ), as its documentation gives them.
//!
//! `ins-rts` smooths the `ins-ekf` filter, so both use `[estimators.ins-ekf]`.

use super::defaults as d;
use super::error::ConfigError;
use super::gate::{resolve_gate, GateTable};
use super::source::SourceDoc;
use super::validate::{unit_of_key, with_unit};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use vdbench_estimator::cascade::{
    self, BodyFrame, BodyModel, BodyProcessNoise, CascadeParams, Combination, HybridModel,
    HybridProcessNoise, HybridTwistVariance, InitialSigma, IterationRate, ParamError, PsiRef,
    TrapezoidFrame, UpdatePath, VelocityGain,
};
use vdbench_estimator::es_ins::{Attitude, EsInsParams, HeadingUpdates, ImuNoise};
use vdbench_estimator::gain::{GainProfile, ProfileKind};
use vdbench_estimator::ins_ekf::{BiasStates, InsEkfParams};
use vdbench_estimator::naive_ca::NaiveCaParams;
use vdbench_estimator::{EstimatorConfig, SensorNoise};

pub use vdbench_study::estimators::{ResolvedEstimators, ESTIMATOR_NAMES};

/// `[estimators]`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct EstimatorsTable {
    /// Names of the estimators to run, in output order. Default: all four.
    pub run: Vec<String>,
    /// `[estimators.cascade]`.
    pub cascade: CascadeTable,
    /// `[estimators.naive-ca]`.
    #[serde(rename = "naive-ca")]
    pub naive_ca: NaiveCaTable,
    /// `[estimators.ins-ekf]` (also used by `ins-rts`).
    #[serde(rename = "ins-ekf")]
    pub ins_ekf: InsEkfTable,
    /// `[estimators.external.<name>]`: estimators in other processes.
    #[serde(skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub external: std::collections::BTreeMap<String, super::external::ExternalTable>,
    /// `[estimators.es-ins]`.
    #[serde(rename = "es-ins")]
    pub es_ins: EsInsTable,
}

impl Default for EstimatorsTable {
    fn default() -> Self {
        Self {
            run: default_run(),
            cascade: CascadeTable::default(),
            naive_ca: NaiveCaTable::default(),
            ins_ekf: InsEkfTable::default(),
            external: Default::default(),
            es_ins: EsInsTable::default(),
        }
    }
}

fn default_run() -> Vec<String> {
    d::ESTIMATORS_RUN.iter().map(|s| s.to_string()).collect()
}

/// `[estimators.cascade]` (SPEC §3). Every key optional.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct CascadeTable {
    /// Covariance-gain profile of the GNSS rows (default: thesis sliding).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gnss_gain: Option<GainTable>,
    /// Covariance-gain profile of the IMU rows (default: thesis binary).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub imu_gain: Option<GainTable>,
    /// Reference heading of the GNSS body-frame transform (SPEC §3.2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub psi_ref: Option<PsiRefName>,
    /// Moving-mean length n of the forward difference (SPEC §3.3).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub n: Option<u32>,
    /// Open-loop velocity bias factor β (SPEC §3.3).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beta: Option<f64>,
    /// Frame of the trapezoidal integration (SPEC §3.4).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub trapezoid_frame: Option<TrapezoidFrameName>,
    /// Combination of the two velocity pseudo-measurements (SPEC §3.5).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub combination: Option<CombinationName>,
    /// Body filter transition model (SPEC §3.6).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub body_model: Option<ModelName>,
    /// Rotating-frame terms in the body filter (improvement variant; crate
    /// README of vdbench-estimator, "Variants").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub body_frame: Option<BodyFrameName>,
    /// Weighting of the held v_fd between fixes (improvement variant).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub velocity_gain: Option<VelocityGainName>,
    /// Variance of the hybrid filter's twist rows (improvement variant).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hybrid_twist_variance: Option<HybridTwistVarianceName>,
    /// Hybrid filter covariance propagation (SPEC §3.7).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hybrid_model: Option<HybridModelName>,
    /// Iterate per IMU sample or per GNSS fix (SPEC §3.1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate: Option<RateName>,
    /// Body filter process noise (SPEC §3.6).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub body_q: Option<ProcessNoiseTable>,
    /// Hybrid filter process noise (SPEC §3.7).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hybrid_q: Option<HybridQTable>,
    /// Initial covariance (SPEC §3.8).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p0: Option<P0Table>,
    /// Kalman-core path (identical output, different cost).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub update_path: Option<UpdatePathName>,
    /// χ² innovation gate on fixes and pseudo-measurements (default: none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gate: Option<GateTable>,
}

/// A covariance-gain profile (SPEC §3.1): left-out constants take the
/// defaults of the chosen `kind` (sliding: G_max 10, c_smooth 0.15,
/// c_scale 0.1, c_half 0.1; binary: G_max 10, windows 0; none: G = 1).
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct GainTable {
    /// `"sliding"`, `"binary"` or `"none"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kind: Option<ProfileKindName>,
    /// G_max ≥ 1, or `"inf"` (rows in the rejected region are dropped).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub g_max: Option<GMax>,
    /// Smoothing region length / sensor period.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub c_smooth: Option<f64>,
    /// Scaling region length / sensor period.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub c_scale: Option<f64>,
    /// Ramp half life / region length.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub c_half: Option<f64>,
}

/// Process noise of a 9-state constant-acceleration filter: exactly one of
/// `jerk_psd` (white jerk per axis x, y, ψ) or `density` (per-state
/// diagonal, state order x, y, ψ, u, v, r, a_x, a_y, α), in state units²/s.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct ProcessNoiseTable {
    /// Jerk spectral densities of the x, y, ψ axes \[m²/s⁵, m²/s⁵, rad²/s⁵\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub jerk_psd: Option<Vec<f64>>,
    /// Per-state spectral densities (nine values).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub density: Option<Vec<f64>>,
}

/// Process noise of the 6-state hybrid filter.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct HybridQTable {
    /// Per-state spectral densities, state order x_m, y_m, ψ, u, v, r (six values).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub density: Option<Vec<f64>>,
}

/// Initial standard deviations of the cascade's filters (SPEC §3.8).
/// `"sensor"` means the matching sensor's σ.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct P0Table {
    /// Position σ \[m\] or `"sensor"` (σ_g).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub position_sigma_m: Option<SigmaOrSensor>,
    /// Heading σ \[°\] or `"sensor"` (σ_ψ).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub heading_sigma_deg: Option<SigmaOrSensor>,
    /// Velocity σ \[m/s\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub velocity_sigma_mps: Option<f64>,
    /// Yaw-rate σ \[°/s\] or `"sensor"` (σ_r).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub yaw_rate_sigma_dps: Option<SigmaOrSensor>,
    /// Acceleration σ \[m/s²\] or `"sensor"` (σ_a).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accel_sigma_mps2: Option<SigmaOrSensor>,
    /// Yaw-acceleration σ \[°/s²\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub yaw_accel_sigma_dps2: Option<f64>,
}

/// `[estimators.naive-ca]` (SPEC §4). Every key optional.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct NaiveCaTable {
    /// Transition model.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model: Option<ModelName>,
    /// Process noise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub process_noise: Option<ProcessNoiseTable>,
    /// Gain profile of the GNSS rows.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gnss_gain: Option<GainTable>,
    /// Gain profile of the IMU rows.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub imu_gain: Option<GainTable>,
    /// Initial velocity σ per axis \[m/s\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub init_vel_sigma_mps: Option<f64>,
    /// Initial yaw-acceleration σ \[°/s²\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub init_yaw_accel_sigma_dps2: Option<f64>,
    /// Initial heading σ when the first AHRS heading is missing \[°\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unknown_heading_sigma_deg: Option<f64>,
    /// χ² innovation gate on GNSS fixes (default: none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gate: Option<GateTable>,
}

/// `[estimators.ins-ekf]` (SPEC §4), also used by `ins-rts`. Every key optional.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct InsEkfTable {
    /// `"none"` or `"accel_and_gyro"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bias_states: Option<BiasStatesName>,
    /// Initial velocity σ per axis \[m/s\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub init_vel_sigma_mps: Option<f64>,
    /// Initial heading σ when the first AHRS heading is missing \[°\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unknown_heading_sigma_deg: Option<f64>,
    /// Initial accelerometer-bias σ per axis \[m/s²\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accel_bias_init_sigma_mps2: Option<f64>,
    /// Initial gyro-bias σ \[°/s\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyro_bias_init_sigma_dps: Option<f64>,
    /// Accelerometer-bias random walk \[m/s²/√s\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accel_bias_rw_mps2_per_sqrt_s: Option<f64>,
    /// Gyro-bias random walk \[°/s/√s\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyro_bias_rw_dps_per_sqrt_s: Option<f64>,
    /// χ² innovation gate on GNSS fixes (default: none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gate: Option<GateTable>,
}

/// `[estimators.es-ins]`: the error-state INS (vdbench-estimator `es_ins`
/// module docs). Every key optional; angles in degrees.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct EsInsTable {
    /// `"3d"` (default) or `"level"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub attitude: Option<AttitudeName>,
    /// `"auto"` (default: the densities below on 3D streams, the sensor σ on
    /// planar ones), `"sensor"` or `"density"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub imu_noise: Option<ImuNoiseName>,
    /// Accelerometer white-noise density \[m/s²/√Hz\] (default 0.05).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accel_noise_density_mps2_per_sqrt_hz: Option<f64>,
    /// Gyro white-noise density \[°/s/√Hz\] (default 0.1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyro_noise_density_dps_per_sqrt_hz: Option<f64>,
    /// Estimate accelerometer and gyro biases (default true).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bias_states: Option<bool>,
    /// Initial accelerometer-bias σ per axis \[m/s²\] (default 0.05).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accel_bias_init_sigma_mps2: Option<f64>,
    /// Initial gyro-bias σ per axis \[°/s\] (default 0.2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyro_bias_init_sigma_dps: Option<f64>,
    /// Accelerometer-bias random walk \[m/s²/√s\] (default 1e-4).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accel_bias_rw_mps2_per_sqrt_s: Option<f64>,
    /// Gyro-bias random walk \[°/s/√s\] (default 1e-5 rad/s/√s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyro_bias_rw_dps_per_sqrt_s: Option<f64>,
    /// Initial velocity σ per axis without a receiver velocity \[m/s\] (default 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub init_vel_sigma_mps: Option<f64>,
    /// Initial roll/pitch σ \[°\] (default 2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub init_tilt_sigma_deg: Option<f64>,
    /// Initial heading σ when no heading is known \[°\] (default 180).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unknown_heading_sigma_deg: Option<f64>,
    /// Receiver-velocity σ per axis \[m/s\] (default 0.2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gnss_vel_sigma_mps: Option<f64>,
    /// χ² gate of the GNSS update, 2 degrees of freedom (default 13.8; inf = off).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gnss_gate_chi2: Option<f64>,
    /// Reset after this long without an accepted fix \[s\] (default 5).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gnss_reset_timeout_s: Option<f64>,
    /// … and this many rejections in a row (default 3).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gnss_reset_min_rejections: Option<u32>,
    /// Non-holonomic constraint (default false).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nhc: Option<bool>,
    /// NHC σ of the lateral and vertical body velocity \[m/s\] (default 0.3).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nhc_sigma_mps: Option<f64>,
    /// Interval of the NHC and ZUPT updates \[s\] (default 0.1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub constraint_interval_s: Option<f64>,
    /// Zero-velocity updates (default false).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zupt: Option<bool>,
    /// ZUPT σ per axis \[m/s\] (default 0.05).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zupt_sigma_mps: Option<f64>,
    /// Stillness detector time constant \[s\] (default 0.5).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zupt_window_s: Option<f64>,
    /// Largest specific-force std while still \[m/s²\] (default 0.3).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zupt_max_accel_std_mps2: Option<f64>,
    /// Largest mean angular rate while still \[°/s\] (default 2.86 = 0.05 rad/s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zupt_max_gyro_dps: Option<f64>,
    /// Largest speed while still \[m/s\] (default 0.5).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zupt_max_speed_mps: Option<f64>,
    /// σ of v_up ≈ 0 at each fix when the NHC is off \[m/s\] (default 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vertical_vel_sigma_mps: Option<f64>,
    /// `"auto"` (default), `"always"` or `"never"`: when ψ is fused.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub heading_updates: Option<HeadingUpdatesName>,
    /// Gravity magnitude \[m/s²\] (default 9.80665).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gravity_mps2: Option<f64>,
}

macro_rules! names {
    ($(#[$doc:meta])* $name:ident => $target:ty { $($(#[$vdoc:meta])* $variant:ident = $value:expr),+ $(,)? }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
        #[serde(rename_all = "snake_case")]
        pub enum $name {
            $($(#[$vdoc])* $variant),+
        }
        impl From<$name> for $target {
            fn from(n: $name) -> Self {
                match n {
                    $($name::$variant => $value),+
                }
            }
        }
    };
}

names!(
    /// `kind` of a gain profile.
    ProfileKindName => ProfileKind {
        /// Eq 25: smoothing, scaling, rejected regions.
        Sliding = ProfileKind::Sliding,
        /// G = 1 on a fresh sample, G_max otherwise.
        Binary = ProfileKind::Binary,
        /// G = 1 always.
        None = ProfileKind::None,
    }
);
names!(
    /// `psi_ref` values.
    PsiRefName => PsiRef {
        /// The IMU heading at the previous fix (SPEC decision, default).
        ImuAtPreviousFix = PsiRef::ImuAtPreviousFix,
        /// The body filter's heading estimate at the previous fix.
        BodyFilterEstimate = PsiRef::BodyFilterEstimate,
        /// The midpoint heading of the interval.
        Midpoint = PsiRef::Midpoint,
    }
);
names!(
    /// `trapezoid_frame` values.
    TrapezoidFrameName => TrapezoidFrame {
        /// Thesis eq 39 (default).
        Body = TrapezoidFrame::Body,
        /// With the rotating-frame terms.
        Rotating = TrapezoidFrame::Rotating,
    }
);
names!(
    /// `combination` values.
    CombinationName => Combination {
        /// Thesis eqs 43–44 (default).
        Mean = Combination::Mean,
        /// Eqs 41–42.
        InverseVariance = Combination::InverseVariance,
    }
);
names!(
    /// `body_model` / `model` values.
    ModelName => BodyModel {
        /// Eq 12 as printed (default).
        Thesis = BodyModel::Thesis,
        /// With the ½dt² terms.
        SecondOrder = BodyModel::SecondOrder,
    }
);
names!(
    /// `body_frame` values.
    BodyFrameName => BodyFrame {
        /// Eq 12: u̇ = a_x, v̇ = a_y (default).
        Thesis = BodyFrame::Thesis,
        /// u̇ = a_x + r v, v̇ = a_y − r u (EKF Jacobian).
        Rotating = BodyFrame::Rotating,
    }
);
names!(
    /// `velocity_gain` values.
    VelocityGainName => VelocityGain {
        /// var_fd follows the GNSS rows' gain (thesis, default).
        SameAsGnss = VelocityGain::SameAsGnss,
        /// v_fd once per fix at G = 1, no velocity rows in between.
        FreshOnly = VelocityGain::FreshOnly,
        /// v_fd once per fix, v_tr alone in between.
        FreshThenTrapezoid = VelocityGain::FreshThenTrapezoid,
        /// No velocity pseudo-measurement.
        Never = VelocityGain::Never,
    }
);
names!(
    /// `hybrid_twist_variance` values.
    HybridTwistVarianceName => HybridTwistVariance {
        /// var_v of the pseudo-measurement (eq 51, default).
        PseudoMeasurement = HybridTwistVariance::PseudoMeasurement,
        /// The body filter's posterior P_uu, P_vv.
        BodyPosterior = HybridTwistVariance::BodyPosterior,
        /// That posterior times max(T_gnss/dt, 1).
        BodyPosteriorPerFix = HybridTwistVariance::BodyPosteriorPerFix,
        /// That posterior times max(max(T_gnss, time since the fix)/dt, 1).
        BodyPosteriorSinceFix = HybridTwistVariance::BodyPosteriorSinceFix,
    }
);
names!(
    /// `hybrid_model` values.
    HybridModelName => HybridModel {
        /// F at the current ψ̂ (default).
        Thesis = HybridModel::Thesis,
        /// With the EKF Jacobian terms.
        EkfJacobian = HybridModel::EkfJacobian,
    }
);
names!(
    /// `rate` values.
    RateName => IterationRate {
        /// Once per IMU sample (default).
        Imu = IterationRate::Imu,
        /// Only when a GNSS fix arrives (thesis Fig. 8).
        Gnss = IterationRate::Gnss,
    }
);
names!(
    /// `update_path` values.
    UpdatePathName => UpdatePath {
        /// Structure-exploiting (default, fastest).
        Structured = UpdatePath::Structured,
        /// Full matrices, batch update.
        Dense = UpdatePath::Dense,
        /// Full matrices, sequential scalar updates.
        Sequential = UpdatePath::Sequential,
    }
);
names!(
    /// `attitude` values of `[estimators.es-ins]`.
    AttitudeName => Attitude {
        /// 3D attitude from the 3D IMU reading when the stream has one (default).
        #[serde(rename = "3d")]
        ThreeD = Attitude::ThreeD,
        /// Always level (the planar channels).
        Level = Attitude::Level,
    }
);
names!(
    /// `imu_noise` values of `[estimators.es-ins]`.
    ImuNoiseName => ImuNoise {
        /// Densities on 3D streams, sensor σ on planar ones (default).
        Auto = ImuNoise::Auto,
        /// Always the sensor σ.
        Sensor = ImuNoise::Sensor,
        /// Always the densities.
        Density = ImuNoise::Density,
    }
);
names!(
    /// `heading_updates` values of `[estimators.es-ins]`.
    HeadingUpdatesName => HeadingUpdates {
        /// Fused on planar streams only (default).
        Auto = HeadingUpdates::Auto,
        /// Always fused.
        Always = HeadingUpdates::Always,
        /// Only the initial heading.
        Never = HeadingUpdates::Never,
    }
);
names!(
    /// `bias_states` values.
    BiasStatesName => BiasStates {
        /// No bias states (default).
        None = BiasStates::None,
        /// Accelerometer and gyro biases.
        AccelAndGyro = BiasStates::AccelAndGyro,
    }
);

/// G_max: a number, or the string `"inf"` (TOML's `inf` float works too).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GMax(pub f64);

impl<'de> Deserialize<'de> for GMax {
    fn deserialize<D: Deserializer<'de>>(de: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = GMax;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number >= 1 or \"inf\"")
            }
            fn visit_f64<E>(self, v: f64) -> Result<GMax, E> {
                Ok(GMax(v))
            }
            fn visit_i64<E>(self, v: i64) -> Result<GMax, E> {
                Ok(GMax(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<GMax, E> {
                Ok(GMax(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<GMax, E> {
                if v == "inf" {
                    Ok(GMax(f64::INFINITY))
                } else {
                    Err(E::invalid_value(serde::de::Unexpected::Str(v), &self))
                }
            }
        }
        de.deserialize_any(V)
    }
}

impl Serialize for GMax {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        if self.0 == f64::INFINITY {
            s.serialize_str("inf")
        } else {
            s.serialize_f64(self.0)
        }
    }
}

/// An initial σ: a number, or the string `"sensor"` (the sensor's σ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SigmaOrSensor {
    /// The matching sensor's σ.
    Sensor,
    /// An explicit σ in the key's unit.
    Value(f64),
}

impl<'de> Deserialize<'de> for SigmaOrSensor {
    fn deserialize<D: Deserializer<'de>>(de: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = SigmaOrSensor;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number > 0 or \"sensor\"")
            }
            fn visit_f64<E>(self, v: f64) -> Result<SigmaOrSensor, E> {
                Ok(SigmaOrSensor::Value(v))
            }
            fn visit_i64<E>(self, v: i64) -> Result<SigmaOrSensor, E> {
                Ok(SigmaOrSensor::Value(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<SigmaOrSensor, E> {
                Ok(SigmaOrSensor::Value(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<SigmaOrSensor, E> {
                if v == "sensor" {
                    Ok(SigmaOrSensor::Sensor)
                } else {
                    Err(E::invalid_value(serde::de::Unexpected::Str(v), &self))
                }
            }
        }
        de.deserialize_any(V)
    }
}

impl Serialize for SigmaOrSensor {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Sensor => s.serialize_str("sensor"),
            Self::Value(v) => s.serialize_f64(*v),
        }
    }
}

impl EstimatorsTable {
    /// Every optional sub-table and key present (for [`super::scenario_paths`]).
    pub fn full_example() -> Self {
        let gain = || GainTable {
            kind: Some(ProfileKindName::Sliding),
            g_max: Some(GMax(10.0)),
            c_smooth: Some(0.15),
            c_scale: Some(0.1),
            c_half: Some(0.1),
        };
        let gate = || {
            Some(GateTable {
                chi2: Some(13.8),
                reset_after_s: Some(5.0),
            })
        };
        let q = || ProcessNoiseTable {
            jerk_psd: Some(vec![1.0; 3]),
            density: Some(vec![1.0; 9]),
        };
        Self {
            run: default_run(),
            cascade: CascadeTable {
                gnss_gain: Some(gain()),
                imu_gain: Some(gain()),
                psi_ref: Some(PsiRefName::ImuAtPreviousFix),
                n: Some(2),
                beta: Some(1.0),
                trapezoid_frame: Some(TrapezoidFrameName::Body),
                combination: Some(CombinationName::Mean),
                body_model: Some(ModelName::Thesis),
                body_frame: Some(BodyFrameName::Thesis),
                velocity_gain: Some(VelocityGainName::SameAsGnss),
                hybrid_twist_variance: Some(HybridTwistVarianceName::PseudoMeasurement),
                hybrid_model: Some(HybridModelName::Thesis),
                rate: Some(RateName::Imu),
                body_q: Some(q()),
                hybrid_q: Some(HybridQTable {
                    density: Some(vec![1.0; 6]),
                }),
                p0: Some(P0Table {
                    position_sigma_m: Some(SigmaOrSensor::Sensor),
                    heading_sigma_deg: Some(SigmaOrSensor::Sensor),
                    velocity_sigma_mps: Some(1.0),
                    yaw_rate_sigma_dps: Some(SigmaOrSensor::Sensor),
                    accel_sigma_mps2: Some(SigmaOrSensor::Sensor),
                    yaw_accel_sigma_dps2: Some(1.0),
                }),
                update_path: Some(UpdatePathName::Structured),
                gate: gate(),
            },
            naive_ca: NaiveCaTable {
                model: Some(ModelName::Thesis),
                process_noise: Some(q()),
                gnss_gain: Some(gain()),
                imu_gain: Some(gain()),
                init_vel_sigma_mps: Some(1.0),
                init_yaw_accel_sigma_dps2: Some(1.0),
                unknown_heading_sigma_deg: Some(180.0),
                gate: gate(),
            },
            ins_ekf: InsEkfTable {
                bias_states: Some(BiasStatesName::None),
                init_vel_sigma_mps: Some(1.0),
                unknown_heading_sigma_deg: Some(180.0),
                accel_bias_init_sigma_mps2: Some(0.1),
                gyro_bias_init_sigma_dps: Some(1.0),
                accel_bias_rw_mps2_per_sqrt_s: Some(1e-3),
                gyro_bias_rw_dps_per_sqrt_s: Some(1e-4),
                gate: gate(),
            },
            external: Default::default(),
            es_ins: EsInsTable {
                attitude: Some(AttitudeName::ThreeD),
                imu_noise: Some(ImuNoiseName::Auto),
                accel_noise_density_mps2_per_sqrt_hz: Some(0.05),
                gyro_noise_density_dps_per_sqrt_hz: Some(0.1),
                bias_states: Some(true),
                accel_bias_init_sigma_mps2: Some(0.05),
                gyro_bias_init_sigma_dps: Some(0.2),
                accel_bias_rw_mps2_per_sqrt_s: Some(1e-4),
                gyro_bias_rw_dps_per_sqrt_s: Some(1e-4),
                init_vel_sigma_mps: Some(1.0),
                init_tilt_sigma_deg: Some(2.0),
                unknown_heading_sigma_deg: Some(180.0),
                gnss_vel_sigma_mps: Some(0.2),
                gnss_gate_chi2: Some(13.8),
                gnss_reset_timeout_s: Some(5.0),
                gnss_reset_min_rejections: Some(3),
                nhc: Some(false),
                nhc_sigma_mps: Some(0.3),
                constraint_interval_s: Some(0.1),
                zupt: Some(false),
                zupt_sigma_mps: Some(0.05),
                zupt_window_s: Some(0.5),
                zupt_max_accel_std_mps2: Some(0.3),
                zupt_max_gyro_dps: Some(2.0),
                zupt_max_speed_mps: Some(0.5),
                vertical_vel_sigma_mps: Some(1.0),
                heading_updates: Some(HeadingUpdatesName::Auto),
                gravity_mps2: Some(9.80665),
            },
        }
    }
}

fn gain(t: &Option<GainTable>, default: GainProfile) -> GainProfile {
    let Some(t) = t else {
        return default;
    };
    let mut g = match t.kind {
        None => default,
        Some(ProfileKindName::Sliding) => GainProfile::sliding_default(),
        Some(ProfileKindName::Binary) => GainProfile::binary_default(),
        Some(ProfileKindName::None) => GainProfile::none(),
    };
    if let Some(v) = t.g_max {
        g.g_max = v.0;
    }
    if let Some(v) = t.c_smooth {
        g.c_smooth = v;
    }
    if let Some(v) = t.c_scale {
        g.c_scale = v;
    }
    if let Some(v) = t.c_half {
        g.c_half = v;
    }
    g
}

/// The process-noise table as the estimator's enum; `prefix` is its dotted key.
fn process_noise(
    src: &SourceDoc,
    prefix: &str,
    t: &Option<ProcessNoiseTable>,
    default: BodyProcessNoise,
) -> Result<BodyProcessNoise, ConfigError> {
    let Some(t) = t else {
        return Ok(default);
    };
    match (&t.jerk_psd, &t.density) {
        (Some(j), None) => Ok(BodyProcessNoise::WhiteJerk {
            jerk_psd: fixed::<3>(src, &format!("{prefix}.jerk_psd"), j)?,
        }),
        (None, Some(dn)) => Ok(BodyProcessNoise::Diagonal {
            density: fixed::<9>(src, &format!("{prefix}.density"), dn)?,
        }),
        (None, None) => Ok(default),
        (Some(_), Some(_)) => Err(src.invalid_value(
            &format!("{prefix}.density"),
            "[…]",
            format!("absent when {prefix}.jerk_psd is given (give exactly one of them)"),
        )),
    }
}

/// A fixed-length array from a TOML array, or an error naming the length.
fn fixed<const N: usize>(src: &SourceDoc, key: &str, v: &[f64]) -> Result<[f64; N], ConfigError> {
    <[f64; N]>::try_from(v).map_err(|_| {
        src.invalid_value(
            key,
            format!("{v:?}"),
            format!("an array of exactly {N} numbers"),
        )
    })
}

fn sigma(v: &Option<SigmaOrSensor>, factor: f64, default: InitialSigma) -> InitialSigma {
    match v {
        None => default,
        Some(SigmaOrSensor::Sensor) => InitialSigma::FromSensor,
        Some(SigmaOrSensor::Value(x)) => InitialSigma::Value(x * factor),
    }
}

fn resolve_cascade(src: &SourceDoc, t: &CascadeTable) -> Result<CascadeParams, ConfigError> {
    let dflt = CascadeParams::default();
    let rad = std::f64::consts::PI / 180.0;
    let p0d = dflt.p0;
    let p0 = match &t.p0 {
        None => p0d,
        Some(p) => cascade::InitialCovariance {
            position_sigma_m: sigma(&p.position_sigma_m, 1.0, p0d.position_sigma_m),
            heading_sigma_rad: sigma(&p.heading_sigma_deg, rad, p0d.heading_sigma_rad),
            velocity_sigma_mps: p.velocity_sigma_mps.unwrap_or(p0d.velocity_sigma_mps),
            yaw_rate_sigma_radps: sigma(&p.yaw_rate_sigma_dps, rad, p0d.yaw_rate_sigma_radps),
            accel_sigma_mps2: sigma(&p.accel_sigma_mps2, 1.0, p0d.accel_sigma_mps2),
            yaw_accel_sigma_radps2: p
                .yaw_accel_sigma_dps2
                .map_or(p0d.yaw_accel_sigma_radps2, |v| v * rad),
        },
    };
    let hybrid_q = match t.hybrid_q.as_ref().and_then(|h| h.density.as_ref()) {
        None => dflt.hybrid_q,
        Some(dn) => HybridProcessNoise {
            density: fixed::<6>(src, "estimators.cascade.hybrid_q.density", dn)?,
        },
    };
    Ok(CascadeParams {
        gnss_gain: gain(&t.gnss_gain, dflt.gnss_gain),
        imu_gain: gain(&t.imu_gain, dflt.imu_gain),
        psi_ref: t.psi_ref.map_or(dflt.psi_ref, Into::into),
        // u32 → usize cannot truncate on the 32/64-bit targets Rust supports
        // for this crate; an absurd n is refused by validate (1..=64).
        n: t.n
            .map_or(dflt.n, |n| usize::try_from(n).unwrap_or(usize::MAX)),
        beta: t.beta.unwrap_or(dflt.beta),
        trapezoid_frame: t.trapezoid_frame.map_or(dflt.trapezoid_frame, Into::into),
        combination: t.combination.map_or(dflt.combination, Into::into),
        body_model: t.body_model.map_or(dflt.body_model, Into::into),
        body_frame: t.body_frame.map_or(dflt.body_frame, Into::into),
        velocity_gain: t.velocity_gain.map_or(dflt.velocity_gain, Into::into),
        hybrid_twist_variance: t
            .hybrid_twist_variance
            .map_or(dflt.hybrid_twist_variance, Into::into),
        hybrid_model: t.hybrid_model.map_or(dflt.hybrid_model, Into::into),
        rate: t.rate.map_or(dflt.rate, Into::into),
        body_q: process_noise(src, "estimators.cascade.body_q", &t.body_q, dflt.body_q)?,
        hybrid_q,
        p0,
        update_path: t.update_path.map_or(dflt.update_path, Into::into),
        gate: resolve_gate(&t.gate),
    })
}

fn resolve_naive_ca(src: &SourceDoc, t: &NaiveCaTable) -> Result<NaiveCaParams, ConfigError> {
    let dflt = NaiveCaParams::default();
    let rad = std::f64::consts::PI / 180.0;
    Ok(NaiveCaParams {
        model: t.model.map_or(dflt.model, Into::into),
        process_noise: process_noise(
            src,
            "estimators.naive-ca.process_noise",
            &t.process_noise,
            dflt.process_noise,
        )?,
        gnss_gain: gain(&t.gnss_gain, dflt.gnss_gain),
        imu_gain: gain(&t.imu_gain, dflt.imu_gain),
        init_vel_sigma_mps: t.init_vel_sigma_mps.unwrap_or(dflt.init_vel_sigma_mps),
        init_yaw_accel_sigma_radps2: t
            .init_yaw_accel_sigma_dps2
            .map_or(dflt.init_yaw_accel_sigma_radps2, |v| v * rad),
        unknown_heading_sigma_rad: t
            .unknown_heading_sigma_deg
            .map_or(dflt.unknown_heading_sigma_rad, |v| v * rad),
        gate: resolve_gate(&t.gate),
    })
}

fn resolve_ins_ekf(t: &InsEkfTable) -> InsEkfParams {
    let dflt = InsEkfParams::default();
    let rad = std::f64::consts::PI / 180.0;
    InsEkfParams {
        bias_states: t.bias_states.map_or(dflt.bias_states, Into::into),
        init_vel_sigma_mps: t.init_vel_sigma_mps.unwrap_or(dflt.init_vel_sigma_mps),
        unknown_heading_sigma_rad: t
            .unknown_heading_sigma_deg
            .map_or(dflt.unknown_heading_sigma_rad, |v| v * rad),
        accel_bias_init_sigma_mps2: t
            .accel_bias_init_sigma_mps2
            .unwrap_or(dflt.accel_bias_init_sigma_mps2),
        gyro_bias_init_sigma_radps: t
            .gyro_bias_init_sigma_dps
            .map_or(dflt.gyro_bias_init_sigma_radps, |v| v * rad),
        accel_bias_rw_mps2_per_sqrt_s: t
            .accel_bias_rw_mps2_per_sqrt_s
            .unwrap_or(dflt.accel_bias_rw_mps2_per_sqrt_s),
        gyro_bias_rw_radps_per_sqrt_s: t
            .gyro_bias_rw_dps_per_sqrt_s
            .map_or(dflt.gyro_bias_rw_radps_per_sqrt_s, |v| v * rad),
        gate: resolve_gate(&t.gate),
    }
}

fn resolve_es_ins(t: &EsInsTable) -> EsInsParams {
    let d = EsInsParams::default();
    let rad = std::f64::consts::PI / 180.0;
    let deg = |v: Option<f64>, dflt: f64| v.map_or(dflt, |v| v * rad);
    EsInsParams {
        attitude: t.attitude.map_or(d.attitude, Into::into),
        imu_noise: t.imu_noise.map_or(d.imu_noise, Into::into),
        accel_noise_density_mps2_per_sqrt_hz: t
            .accel_noise_density_mps2_per_sqrt_hz
            .unwrap_or(d.accel_noise_density_mps2_per_sqrt_hz),
        gyro_noise_density_radps_per_sqrt_hz: deg(
            t.gyro_noise_density_dps_per_sqrt_hz,
            d.gyro_noise_density_radps_per_sqrt_hz,
        ),
        bias_states: t.bias_states.unwrap_or(d.bias_states),
        accel_bias_init_sigma_mps2: t
            .accel_bias_init_sigma_mps2
            .unwrap_or(d.accel_bias_init_sigma_mps2),
        gyro_bias_init_sigma_radps: deg(t.gyro_bias_init_sigma_dps, d.gyro_bias_init_sigma_radps),
        accel_bias_rw_mps2_per_sqrt_s: t
            .accel_bias_rw_mps2_per_sqrt_s
            .unwrap_or(d.accel_bias_rw_mps2_per_sqrt_s),
        gyro_bias_rw_radps_per_sqrt_s: deg(
            t.gyro_bias_rw_dps_per_sqrt_s,
            d.gyro_bias_rw_radps_per_sqrt_s,
        ),
        init_vel_sigma_mps: t.init_vel_sigma_mps.unwrap_or(d.init_vel_sigma_mps),
        init_tilt_sigma_rad: deg(t.init_tilt_sigma_deg, d.init_tilt_sigma_rad),
        unknown_heading_sigma_rad: deg(t.unknown_heading_sigma_deg, d.unknown_heading_sigma_rad),
        gnss_vel_sigma_mps: t.gnss_vel_sigma_mps.unwrap_or(d.gnss_vel_sigma_mps),
        gnss_gate_chi2: t.gnss_gate_chi2.unwrap_or(d.gnss_gate_chi2),
        gnss_reset_timeout_s: t.gnss_reset_timeout_s.unwrap_or(d.gnss_reset_timeout_s),
        gnss_reset_min_rejections: t
            .gnss_reset_min_rejections
            .unwrap_or(d.gnss_reset_min_rejections),
        nhc: t.nhc.unwrap_or(d.nhc),
        nhc_sigma_mps: t.nhc_sigma_mps.unwrap_or(d.nhc_sigma_mps),
        constraint_interval_s: t.constraint_interval_s.unwrap_or(d.constraint_interval_s),
        zupt: t.zupt.unwrap_or(d.zupt),
        zupt_sigma_mps: t.zupt_sigma_mps.unwrap_or(d.zupt_sigma_mps),
        zupt_window_s: t.zupt_window_s.unwrap_or(d.zupt_window_s),
        zupt_max_accel_std_mps2: t
            .zupt_max_accel_std_mps2
            .unwrap_or(d.zupt_max_accel_std_mps2),
        zupt_max_gyro_radps: deg(t.zupt_max_gyro_dps, d.zupt_max_gyro_radps),
        zupt_max_speed_mps: t.zupt_max_speed_mps.unwrap_or(d.zupt_max_speed_mps),
        vertical_vel_sigma_mps: t.vertical_vel_sigma_mps.unwrap_or(d.vertical_vel_sigma_mps),
        heading_updates: t.heading_updates.map_or(d.heading_updates, Into::into),
        gravity_mps2: t.gravity_mps2.unwrap_or(d.gravity_mps2),
    }
}

/// The file key of an estimator's own field name (`p0.heading_sigma_rad` →
/// `p0.heading_sigma_deg`) and the factor from its unit to the file's.
/// Densities keep their names (they stay in radians in the file).
pub fn file_key_of_estimator_field(prefix: &str, field: &str) -> (String, f64) {
    let deg = 180.0 / std::f64::consts::PI;
    for (from, to) in [
        ("_radps_per_sqrt_s", "_dps_per_sqrt_s"),
        ("_radps_per_sqrt_hz", "_dps_per_sqrt_hz"),
        ("_radps2", "_dps2"),
        ("_radps", "_dps"),
        ("_rad", "_deg"),
    ] {
        if let Some(stem) = field.strip_suffix(from) {
            return (format!("{prefix}.{stem}{to}"), deg);
        }
    }
    (format!("{prefix}.{field}"), 1.0)
}

fn from_param_error(src: &SourceDoc, prefix: &str, e: &ParamError) -> ConfigError {
    match e {
        ParamError::OutOfRange {
            field,
            value,
            allowed,
        } => {
            let (key, factor) = file_key_of_estimator_field(prefix, field);
            src.invalid_value(&key, value * factor, with_unit(&key, allowed))
        }
        other => src.invalid_value(prefix, "", other.to_string()),
    }
}

/// The sensor σ the estimators weight by must be > 0 (they divide by σ²);
/// the simulator accepts σ = 0 (noise-free sensors), so the rule lives here,
/// and is reported on the scenario key that sets the σ.
fn check_noise(src: &SourceDoc, noise: &SensorNoise) -> Result<(), ConfigError> {
    match noise.validate() {
        Ok(()) => Ok(()),
        Err(ParamError::OutOfRange { field, value, .. }) => {
            let deg = 180.0 / std::f64::consts::PI;
            let (key, factor) = match field.as_str() {
                "noise.gnss_sigma_m" => ("gnss.sigma_m", 1.0),
                "noise.gnss_rate_hz" => ("gnss.rate_hz", 1.0),
                "noise.heading_sigma_rad" => ("imu.heading_sigma_deg", deg),
                "noise.gyro_sigma_radps" => ("imu.gyro_sigma_dps", deg),
                "noise.accel_sigma_mps2" => ("imu.accel_sigma_mps2", 1.0),
                "noise.imu_rate_hz" => ("imu.rate_hz", 1.0),
                _ => ("estimators", 1.0),
            };
            Err(src.invalid_value(
                key,
                value * factor,
                format!(
                    "> 0{}: the estimators weight measurements by 1/σ²",
                    unit_of_key(key).map_or(String::new(), |u| format!(" ({u})"))
                ),
            ))
        }
        Err(other) => Err(src.invalid_value("estimators", "", other.to_string())),
    }
}

/// Resolves and validates every estimator table (used or not, so that
/// `check` finds a typo in a table that `--estimators` might select later),
/// checks `estimators.run` (known names, no repeats, not empty) and returns
/// the configurations in run order.
pub fn resolve(
    src: &SourceDoc,
    t: &EstimatorsTable,
    noise: &SensorNoise,
    scenario_name: &str,
) -> Result<(ResolvedEstimators, Vec<EstimatorConfig>), ConfigError> {
    let cascade = resolve_cascade(src, &t.cascade)?;
    cascade
        .validate()
        .map_err(|e| from_param_error(src, "estimators.cascade", &e))?;
    let naive_ca = resolve_naive_ca(src, &t.naive_ca)?;
    naive_ca
        .validate()
        .map_err(|e| from_param_error(src, "estimators.naive-ca", &e))?;
    let ins_ekf = resolve_ins_ekf(&t.ins_ekf);
    ins_ekf
        .validate()
        .map_err(|e| from_param_error(src, "estimators.ins-ekf", &e))?;
    let external = super::external::resolve(src, &t.external, scenario_name)?;
    let es_ins = resolve_es_ins(&t.es_ins);
    es_ins
        .validate()
        .map_err(|e| from_param_error(src, "estimators.es-ins", &e))?;
    let resolved = ResolvedEstimators {
        cascade,
        naive_ca,
        ins_ekf,
        external,
        es_ins,
    };

    if t.run.is_empty() {
        return Err(src.invalid_value(
            "estimators.run",
            "[]",
            format!(
                "a non-empty array of estimator names from {}",
                ESTIMATOR_NAMES.join(", ")
            ),
        ));
    }
    let mut out = Vec::with_capacity(t.run.len());
    for (i, name) in t.run.iter().enumerate() {
        let key = format!("estimators.run[{i}]");
        if t.run[..i].contains(name) {
            return Err(src.invalid_value(
                &key,
                format!("{name:?}"),
                "a name not already listed (each estimator runs once)",
            ));
        }
        out.push(resolved.config(name).ok_or_else(|| {
            let mut allowed: Vec<&str> = ESTIMATOR_NAMES.to_vec();
            allowed.extend(resolved.external.iter().map(|e| e.name.as_str()));
            src.invalid_value(
                &key,
                format!("{name:?}"),
                format!("one of {}", allowed.join(", ")),
            )
        })?);
    }
    check_noise(src, noise)?;
    Ok((resolved, out))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimator_fields_in_radians_map_to_degree_keys() {
        let deg = 180.0 / std::f64::consts::PI;
        assert_eq!(
            file_key_of_estimator_field("estimators.cascade", "p0.heading_sigma_rad"),
            ("estimators.cascade.p0.heading_sigma_deg".to_string(), deg)
        );
        assert_eq!(
            file_key_of_estimator_field("estimators.cascade", "p0.yaw_accel_sigma_radps2"),
            (
                "estimators.cascade.p0.yaw_accel_sigma_dps2".to_string(),
                deg
            )
        );
        assert_eq!(
            file_key_of_estimator_field("estimators.ins-ekf", "gyro_bias_rw_radps_per_sqrt_s"),
            (
                "estimators.ins-ekf.gyro_bias_rw_dps_per_sqrt_s".to_string(),
                deg
            )
        );
        assert_eq!(
            file_key_of_estimator_field("estimators.cascade", "body_q.density[3]"),
            ("estimators.cascade.body_q.density[3]".to_string(), 1.0)
        );
    }

    /// The improvement variants' TOML strings (crate README of
    /// vdbench-estimator, "Variants"): each maps to its enum value, left out
    /// they are the thesis defaults, and a wrong string names the allowed ones.
    #[test]
    fn cascade_variant_strings_map_to_the_enums() {
        let load = |body: &str| {
            super::super::load_scenario_str(
                &format!("name = \"x\"\n[estimators.cascade]\n{body}"),
                "f.toml",
            )
        };
        let p = load(
            "body_frame = \"rotating\"\nvelocity_gain = \"fresh_only\"\n\
             hybrid_twist_variance = \"body_posterior_per_fix\"\n",
        )
        .unwrap()
        .estimator_params
        .cascade;
        assert_eq!(p.body_frame, BodyFrame::Rotating);
        assert_eq!(p.velocity_gain, VelocityGain::FreshOnly);
        assert_eq!(
            p.hybrid_twist_variance,
            HybridTwistVariance::BodyPosteriorPerFix
        );
        for (text, want) in [
            ("same_as_gnss", VelocityGain::SameAsGnss),
            ("fresh_then_trapezoid", VelocityGain::FreshThenTrapezoid),
            ("never", VelocityGain::Never),
        ] {
            let p = load(&format!("velocity_gain = \"{text}\"\n")).unwrap();
            assert_eq!(p.estimator_params.cascade.velocity_gain, want, "{text}");
        }
        for (text, want) in [
            ("pseudo_measurement", HybridTwistVariance::PseudoMeasurement),
            ("body_posterior", HybridTwistVariance::BodyPosterior),
        ] {
            let p = load(&format!("hybrid_twist_variance = \"{text}\"\n")).unwrap();
            assert_eq!(
                p.estimator_params.cascade.hybrid_twist_variance, want,
                "{text}"
            );
        }
        let p = load("body_frame = \"thesis\"\n").unwrap();
        assert_eq!(p.estimator_params.cascade, CascadeParams::default());
        let e = load("body_frame = \"rotating_frame\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("must be one of thesis, rotating"), "{e}");
        let e = load("velocity_gain = \"fresh\"\n").unwrap_err().to_string();
        assert!(
            e.contains("same_as_gnss, fresh_only, fresh_then_trapezoid, never"),
            "{e}"
        );
    }

    /// scenarios/variants/cascade_improved_*.toml spell out
    /// `CascadeParams::improved()`.
    #[test]
    fn improved_scenario_files_are_the_preset() {
        for (name, text) in [
            (
                "straight",
                include_str!("../../../../scenarios/variants/cascade_improved_straight.toml"),
            ),
            (
                "circle",
                include_str!("../../../../scenarios/variants/cascade_improved_circle.toml"),
            ),
            (
                "forward_backward_forward",
                include_str!(
                    "../../../../scenarios/variants/cascade_improved_forward_backward_forward.toml"
                ),
            ),
        ] {
            let s = super::super::load_scenario_str(text, "f.toml").unwrap();
            assert_eq!(
                s.estimator_params.cascade,
                CascadeParams::improved(),
                "{name}"
            );
            assert_eq!(s.name, format!("cascade_improved_{name}"));
        }
    }

    #[test]
    fn gain_tables_start_from_their_kind() {
        let t = GainTable {
            kind: Some(ProfileKindName::Binary),
            g_max: Some(GMax(f64::INFINITY)),
            ..Default::default()
        };
        let g = gain(&Some(t), GainProfile::sliding_default());
        assert_eq!(
            g,
            GainProfile {
                g_max: f64::INFINITY,
                ..GainProfile::binary_default()
            }
        );
        let t = GainTable {
            c_half: Some(0.2),
            ..Default::default()
        };
        let g = gain(&Some(t), GainProfile::sliding_default());
        assert_eq!(
            g,
            GainProfile {
                c_half: 0.2,
                ..GainProfile::sliding_default()
            }
        );
        assert_eq!(gain(&None, GainProfile::none()), GainProfile::none());
    }
}

//! The `[estimators]` table as written: serde structs with the documented
//! defaults (`deny_unknown_fields`, so a typo is an error). The variant
//! keys hold the estimator's own enums (their serde derives, feature
//! `serde` of vdbench-estimator, spell them as the file does). A key left
//! out is `None`, and toml_edit leaves `None` out when it writes a table
//! (`scenario_paths` writes one), so no field needs `skip_serializing_if`.

use super::*;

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
    pub external: std::collections::BTreeMap<String, crate::external::ExternalTable>,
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

pub(super) fn default_run() -> Vec<String> {
    d::ESTIMATORS_RUN.iter().map(|s| s.to_string()).collect()
}

/// `[estimators.cascade]` (SPEC §3). Every key optional.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct CascadeTable {
    /// Covariance-gain profile of the GNSS rows (default: thesis sliding).
    pub gnss_gain: Option<GainTable>,
    /// Covariance-gain profile of the IMU rows (default: thesis binary).
    pub imu_gain: Option<GainTable>,
    /// Reference heading of the GNSS body-frame transform (SPEC §3.2).
    pub psi_ref: Option<PsiRef>,
    /// Moving-mean length n of the forward difference (SPEC §3.3).
    pub n: Option<u32>,
    /// Open-loop velocity bias factor β (SPEC §3.3).
    pub beta: Option<f64>,
    /// Frame of the trapezoidal integration (SPEC §3.4).
    pub trapezoid_frame: Option<TrapezoidFrame>,
    /// Combination of the two velocity pseudo-measurements (SPEC §3.5).
    pub combination: Option<Combination>,
    /// Body filter transition model (SPEC §3.6).
    pub body_model: Option<BodyModel>,
    /// Rotating-frame terms in the body filter (improvement variant; crate
    /// README of vdbench-estimator, "Variants").
    pub body_frame: Option<BodyFrame>,
    /// Weighting of the held v_fd between fixes (improvement variant).
    pub velocity_gain: Option<VelocityGain>,
    /// Variance of the hybrid filter's twist rows (improvement variant).
    pub hybrid_twist_variance: Option<HybridTwistVariance>,
    /// Hybrid filter covariance propagation (SPEC §3.7).
    pub hybrid_model: Option<HybridModel>,
    /// Iterate per IMU sample or per GNSS fix (SPEC §3.1).
    pub rate: Option<IterationRate>,
    /// Body filter process noise (SPEC §3.6).
    pub body_q: Option<ProcessNoiseTable>,
    /// Hybrid filter process noise (SPEC §3.7).
    pub hybrid_q: Option<HybridQTable>,
    /// Initial covariance (SPEC §3.8).
    pub p0: Option<P0Table>,
    /// Kalman-core path (identical output, different cost).
    pub update_path: Option<UpdatePath>,
    /// χ² innovation gate on fixes and pseudo-measurements (default: none).
    pub gate: Option<GateTable>,
}

/// A covariance-gain profile (SPEC §3.1): left-out constants take the
/// defaults of the chosen `kind` (sliding: G_max 10, c_smooth 0.15,
/// c_scale 0.1, c_half 0.1; binary: G_max 10, windows 0; none: G = 1).
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct GainTable {
    /// `"sliding"`, `"binary"` or `"none"`.
    pub kind: Option<ProfileKind>,
    /// G_max ≥ 1, or `"inf"` (rows in the rejected region are dropped).
    pub g_max: Option<GMax>,
    /// Smoothing region length / sensor period.
    pub c_smooth: Option<f64>,
    /// Scaling region length / sensor period.
    pub c_scale: Option<f64>,
    /// Ramp half life / region length.
    pub c_half: Option<f64>,
}

/// Process noise of a 9-state constant-acceleration filter: exactly one of
/// `jerk_psd` (white jerk per axis x, y, ψ) or `density` (per-state
/// diagonal, state order x, y, ψ, u, v, r, a_x, a_y, α), in state units²/s.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct ProcessNoiseTable {
    /// Jerk spectral densities of the x, y, ψ axes \[m²/s⁵, m²/s⁵, rad²/s⁵\].
    pub jerk_psd: Option<Vec<f64>>,
    /// Per-state spectral densities (nine values).
    pub density: Option<Vec<f64>>,
}

/// Process noise of the 6-state hybrid filter.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct HybridQTable {
    /// Per-state spectral densities, state order x_m, y_m, ψ, u, v, r (six values).
    pub density: Option<Vec<f64>>,
}

/// Initial standard deviations of the cascade's filters (SPEC §3.8).
/// `"sensor"` means the matching sensor's σ.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct P0Table {
    /// Position σ \[m\] or `"sensor"` (σ_g).
    pub position_sigma_m: Option<SigmaOrSensor>,
    /// Heading σ \[°\] or `"sensor"` (σ_ψ).
    pub heading_sigma_deg: Option<SigmaOrSensor>,
    /// Velocity σ \[m/s\].
    pub velocity_sigma_mps: Option<f64>,
    /// Yaw-rate σ \[°/s\] or `"sensor"` (σ_r).
    pub yaw_rate_sigma_dps: Option<SigmaOrSensor>,
    /// Acceleration σ \[m/s²\] or `"sensor"` (σ_a).
    pub accel_sigma_mps2: Option<SigmaOrSensor>,
    /// Yaw-acceleration σ \[°/s²\].
    pub yaw_accel_sigma_dps2: Option<f64>,
}

/// `[estimators.naive-ca]` (SPEC §4). Every key optional.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct NaiveCaTable {
    /// Transition model.
    pub model: Option<BodyModel>,
    /// Process noise.
    pub process_noise: Option<ProcessNoiseTable>,
    /// Gain profile of the GNSS rows.
    pub gnss_gain: Option<GainTable>,
    /// Gain profile of the IMU rows.
    pub imu_gain: Option<GainTable>,
    /// Initial velocity σ per axis \[m/s\].
    pub init_vel_sigma_mps: Option<f64>,
    /// Initial yaw-acceleration σ \[°/s²\].
    pub init_yaw_accel_sigma_dps2: Option<f64>,
    /// Initial heading σ when the first AHRS heading is missing \[°\].
    pub unknown_heading_sigma_deg: Option<f64>,
    /// χ² innovation gate on GNSS fixes (default: none).
    pub gate: Option<GateTable>,
}

/// `[estimators.ins-ekf]` (SPEC §4), also used by `ins-rts`. Every key optional.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct InsEkfTable {
    /// `"none"` or `"accel_and_gyro"`.
    pub bias_states: Option<BiasStates>,
    /// Initial velocity σ per axis \[m/s\].
    pub init_vel_sigma_mps: Option<f64>,
    /// Initial heading σ when the first AHRS heading is missing \[°\].
    pub unknown_heading_sigma_deg: Option<f64>,
    /// Initial accelerometer-bias σ per axis \[m/s²\].
    pub accel_bias_init_sigma_mps2: Option<f64>,
    /// Initial gyro-bias σ \[°/s\].
    pub gyro_bias_init_sigma_dps: Option<f64>,
    /// Accelerometer-bias random walk \[m/s²/√s\].
    pub accel_bias_rw_mps2_per_sqrt_s: Option<f64>,
    /// Gyro-bias random walk \[°/s/√s\].
    pub gyro_bias_rw_dps_per_sqrt_s: Option<f64>,
    /// χ² innovation gate on GNSS fixes (default: none).
    pub gate: Option<GateTable>,
}

/// `[estimators.es-ins]`: the error-state INS (vdbench-estimator `es_ins`
/// module docs). Every key optional; angles in degrees.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct EsInsTable {
    /// `"3d"` (default) or `"level"`.
    pub attitude: Option<Attitude>,
    /// `"auto"` (default: the densities below on 3D streams, the sensor σ on
    /// planar ones), `"sensor"` or `"density"`.
    pub imu_noise: Option<ImuNoise>,
    /// Accelerometer white-noise density \[m/s²/√Hz\] (default 0.05).
    pub accel_noise_density_mps2_per_sqrt_hz: Option<f64>,
    /// Gyro white-noise density \[°/s/√Hz\] (default 0.1).
    pub gyro_noise_density_dps_per_sqrt_hz: Option<f64>,
    /// Estimate accelerometer and gyro biases (default true).
    pub bias_states: Option<bool>,
    /// Initial accelerometer-bias σ per axis \[m/s²\] (default 0.05).
    pub accel_bias_init_sigma_mps2: Option<f64>,
    /// Initial gyro-bias σ per axis \[°/s\] (default 0.2).
    pub gyro_bias_init_sigma_dps: Option<f64>,
    /// Accelerometer-bias random walk \[m/s²/√s\] (default 1e-4).
    pub accel_bias_rw_mps2_per_sqrt_s: Option<f64>,
    /// Gyro-bias random walk \[°/s/√s\] (default 1e-5 rad/s/√s).
    pub gyro_bias_rw_dps_per_sqrt_s: Option<f64>,
    /// Initial velocity σ per axis without a receiver velocity \[m/s\] (default 1).
    pub init_vel_sigma_mps: Option<f64>,
    /// Initial roll/pitch σ \[°\] (default 2).
    pub init_tilt_sigma_deg: Option<f64>,
    /// Initial heading σ when no heading is known \[°\] (default 180).
    pub unknown_heading_sigma_deg: Option<f64>,
    /// Receiver-velocity σ per axis \[m/s\] (default 0.2).
    pub gnss_vel_sigma_mps: Option<f64>,
    /// χ² innovation gate of the GNSS update, the shared `gate = { chi2,
    /// reset_after_s, min_rejections }` (default: χ² 13.8, inf = off; reset
    /// after 5 s without an accepted fix and 3 rejections in a row).
    pub gate: Option<GateTable>,
    /// Old spelling of `gate.chi2` (still accepted; not both).
    pub gnss_gate_chi2: Option<f64>,
    /// Old spelling of `gate.reset_after_s` \[s\] (still accepted; not both).
    pub gnss_reset_timeout_s: Option<f64>,
    /// Old spelling of `gate.min_rejections` (still accepted; not both).
    pub gnss_reset_min_rejections: Option<u32>,
    /// Non-holonomic constraint (default false).
    pub nhc: Option<bool>,
    /// NHC σ of the lateral and vertical body velocity \[m/s\] (default 0.3).
    pub nhc_sigma_mps: Option<f64>,
    /// Interval of the NHC and ZUPT updates \[s\] (default 0.1).
    pub constraint_interval_s: Option<f64>,
    /// Zero-velocity updates (default false).
    pub zupt: Option<bool>,
    /// ZUPT σ per axis \[m/s\] (default 0.05).
    pub zupt_sigma_mps: Option<f64>,
    /// Stillness detector time constant \[s\] (default 0.5).
    pub zupt_window_s: Option<f64>,
    /// Largest specific-force std while still \[m/s²\] (default 0.3).
    pub zupt_max_accel_std_mps2: Option<f64>,
    /// Largest mean angular rate while still \[°/s\] (default 2.86 = 0.05 rad/s).
    pub zupt_max_gyro_dps: Option<f64>,
    /// Largest speed while still \[m/s\] (default 0.5).
    pub zupt_max_speed_mps: Option<f64>,
    /// σ of v_up ≈ 0 at each fix when the NHC is off \[m/s\] (default 1).
    pub vertical_vel_sigma_mps: Option<f64>,
    /// `"auto"` (default), `"always"` or `"never"`: when ψ is fused.
    pub heading_updates: Option<HeadingUpdates>,
    /// Gravity magnitude \[m/s²\] (default 9.80665).
    pub gravity_mps2: Option<f64>,
}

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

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
use super::error::{unit_of_key, with_unit, ConfigError};
use super::gate::{
    es_ins_gate_field, resolve_es_ins_gate, resolve_gate, EsInsGateAliases, GateTable,
};
use super::source::SourceDoc;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use vdbench_estimator::cascade::{
    self, Beta, BodyFrame, BodyModel, BodyProcessNoise, CascadeParams, Combination, HybridModel,
    HybridProcessNoise, HybridTwistVariance, InitialSigma, IterationRate, ParamError, PsiRef,
    TrapezoidFrame, UpdatePath, VelocityGain,
};
use vdbench_estimator::es_ins::{Attitude, EsInsParams, HeadingUpdates, ImuNoise};
use vdbench_estimator::gain::{GainProfile, ProfileKind};
use vdbench_estimator::ins_ekf::{BiasStates, InsEkfParams};
use vdbench_estimator::naive_ca::NaiveCaParams;
use vdbench_estimator::registry::Registry;
use vdbench_estimator::{EstimatorConfig, SensorNoise};

pub use vdbench_estimator::resolved::{ResolvedEstimators, ESTIMATOR_NAMES};

mod tables;
pub use tables::*;

impl EstimatorsTable {
    /// Every optional sub-table and key present (for [`super::scenario_paths`]).
    pub fn full_example() -> Self {
        let gain = || GainTable {
            kind: Some(ProfileKind::Sliding),
            g_max: Some(GMax(10.0)),
            c_smooth: Some(0.15),
            c_scale: Some(0.1),
            c_half: Some(0.1),
        };
        let gate = || {
            Some(GateTable {
                chi2: Some(13.8),
                reset_after_s: Some(5.0),
                min_rejections: Some(1),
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
                psi_ref: Some(PsiRef::ImuAtPreviousFix),
                n: Some(2),
                beta: Some(1.0),
                trapezoid_frame: Some(TrapezoidFrame::Body),
                combination: Some(Combination::Mean),
                body_model: Some(BodyModel::Thesis),
                body_frame: Some(BodyFrame::Thesis),
                velocity_gain: Some(VelocityGain::SameAsGnss),
                hybrid_twist_variance: Some(HybridTwistVariance::PseudoMeasurement),
                hybrid_model: Some(HybridModel::Thesis),
                rate: Some(IterationRate::Imu),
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
                update_path: Some(UpdatePath::Structured),
                gate: gate(),
            },
            naive_ca: NaiveCaTable {
                model: Some(BodyModel::Thesis),
                process_noise: Some(q()),
                gnss_gain: Some(gain()),
                imu_gain: Some(gain()),
                init_vel_sigma_mps: Some(1.0),
                init_yaw_accel_sigma_dps2: Some(1.0),
                unknown_heading_sigma_deg: Some(180.0),
                gate: gate(),
            },
            ins_ekf: InsEkfTable {
                bias_states: Some(BiasStates::None),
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
                attitude: Some(Attitude::ThreeD),
                imu_noise: Some(ImuNoise::Auto),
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
                gate: Some(GateTable {
                    chi2: Some(13.8),
                    reset_after_s: Some(5.0),
                    min_rejections: Some(3),
                }),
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
                heading_updates: Some(HeadingUpdates::Auto),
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
        Some(ProfileKind::Sliding) => GainProfile::sliding_default(),
        Some(ProfileKind::Binary) => GainProfile::binary_default(),
        Some(ProfileKind::None) => GainProfile::none(),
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

/// Degrees (the file) to radians (the estimators).
const RAD: f64 = std::f64::consts::PI / 180.0;

/// Writes each key the table `t` gives over the parameters `p` (which hold
/// the defaults): the first list keeps its name and unit, the second is
/// `file_key => field` with the key in degrees and the field in radians.
macro_rules! overlay {
    ($p:ident, $t:expr, [$($same:ident),* $(,)?], [$($deg:ident => $rad:ident),* $(,)?]) => {{
        $(if let Some(v) = $t.$same {
            $p.$same = v;
        })*
        $(if let Some(v) = $t.$deg {
            $p.$rad = v * RAD;
        })*
    }};
}

fn resolve_cascade(src: &SourceDoc, t: &CascadeTable) -> Result<CascadeParams, ConfigError> {
    let d = CascadeParams::default();
    let p0 = match &t.p0 {
        None => d.p0,
        Some(p) => {
            let mut p0 = cascade::InitialCovariance {
                position_sigma_m: sigma(&p.position_sigma_m, 1.0, d.p0.position_sigma_m),
                heading_sigma_rad: sigma(&p.heading_sigma_deg, RAD, d.p0.heading_sigma_rad),
                yaw_rate_sigma_radps: sigma(&p.yaw_rate_sigma_dps, RAD, d.p0.yaw_rate_sigma_radps),
                accel_sigma_mps2: sigma(&p.accel_sigma_mps2, 1.0, d.p0.accel_sigma_mps2),
                ..d.p0
            };
            overlay! { p0, p,
                [velocity_sigma_mps],
                [yaw_accel_sigma_dps2 => yaw_accel_sigma_radps2]
            }
            p0
        }
    };
    let hybrid_q = match t.hybrid_q.as_ref().and_then(|h| h.density.as_ref()) {
        None => d.hybrid_q,
        Some(dn) => HybridProcessNoise {
            density: fixed::<6>(src, "estimators.cascade.hybrid_q.density", dn)?,
        },
    };
    let mut p = CascadeParams {
        gnss_gain: gain(&t.gnss_gain, d.gnss_gain),
        imu_gain: gain(&t.imu_gain, d.imu_gain),
        // u32 → usize cannot truncate on the 32/64-bit targets Rust supports
        // for this crate; an absurd n is refused by validate (1..=64).
        n: t.n
            .map_or(d.n, |n| usize::try_from(n).unwrap_or(usize::MAX)),
        body_q: process_noise(src, "estimators.cascade.body_q", &t.body_q, d.body_q)?,
        hybrid_q,
        p0,
        gate: resolve_gate(&t.gate),
        ..d
    };
    overlay! { p, t,
        [
            psi_ref, trapezoid_frame, combination, body_model, body_frame, velocity_gain,
            hybrid_twist_variance, hybrid_model, rate, update_path
        ],
        []
    }
    if let Some(b) = t.beta {
        // Checked here, once: a `Beta` is valid by construction.
        p.beta = Beta::new(b).map_err(|e| from_param_error(src, "estimators.cascade", &e))?;
    }
    Ok(p)
}

fn resolve_naive_ca(src: &SourceDoc, t: &NaiveCaTable) -> Result<NaiveCaParams, ConfigError> {
    let d = NaiveCaParams::default();
    let mut p = NaiveCaParams {
        process_noise: process_noise(
            src,
            "estimators.naive-ca.process_noise",
            &t.process_noise,
            d.process_noise,
        )?,
        gnss_gain: gain(&t.gnss_gain, d.gnss_gain),
        imu_gain: gain(&t.imu_gain, d.imu_gain),
        gate: resolve_gate(&t.gate),
        ..d
    };
    overlay! { p, t,
        [model, init_vel_sigma_mps],
        [
            init_yaw_accel_sigma_dps2 => init_yaw_accel_sigma_radps2,
            unknown_heading_sigma_deg => unknown_heading_sigma_rad,
        ]
    }
    Ok(p)
}

fn resolve_ins_ekf(t: &InsEkfTable) -> InsEkfParams {
    let mut p = InsEkfParams {
        gate: resolve_gate(&t.gate),
        ..InsEkfParams::default()
    };
    overlay! { p, t,
        [
            bias_states, init_vel_sigma_mps, accel_bias_init_sigma_mps2,
            accel_bias_rw_mps2_per_sqrt_s
        ],
        [
            unknown_heading_sigma_deg => unknown_heading_sigma_rad,
            gyro_bias_init_sigma_dps => gyro_bias_init_sigma_radps,
            gyro_bias_rw_dps_per_sqrt_s => gyro_bias_rw_radps_per_sqrt_s,
        ]
    }
    p
}

/// The old `es-ins` gate keys of a table.
fn es_ins_aliases(t: &EsInsTable) -> EsInsGateAliases {
    EsInsGateAliases {
        gnss_gate_chi2: t.gnss_gate_chi2,
        gnss_reset_timeout_s: t.gnss_reset_timeout_s,
        gnss_reset_min_rejections: t.gnss_reset_min_rejections,
    }
}

fn resolve_es_ins(src: &SourceDoc, t: &EsInsTable) -> Result<EsInsParams, ConfigError> {
    let d = EsInsParams::default();
    let gate = resolve_es_ins_gate(
        src,
        "estimators.es-ins",
        &t.gate,
        &es_ins_aliases(t),
        d.gate,
    )?;
    let mut p = EsInsParams { gate, ..d };
    overlay! { p, t,
        [
            attitude, imu_noise, accel_noise_density_mps2_per_sqrt_hz, bias_states,
            accel_bias_init_sigma_mps2, accel_bias_rw_mps2_per_sqrt_s, init_vel_sigma_mps,
            gnss_vel_sigma_mps, nhc, nhc_sigma_mps, constraint_interval_s, zupt, zupt_sigma_mps,
            zupt_window_s, zupt_max_accel_std_mps2, zupt_max_speed_mps, vertical_vel_sigma_mps,
            heading_updates, gravity_mps2
        ],
        [
            gyro_noise_density_dps_per_sqrt_hz => gyro_noise_density_radps_per_sqrt_hz,
            gyro_bias_init_sigma_dps => gyro_bias_init_sigma_radps,
            gyro_bias_rw_dps_per_sqrt_s => gyro_bias_rw_radps_per_sqrt_s,
            init_tilt_sigma_deg => init_tilt_sigma_rad,
            unknown_heading_sigma_deg => unknown_heading_sigma_rad,
            zupt_max_gyro_dps => zupt_max_gyro_radps,
        ]
    }
    Ok(p)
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
/// the configurations in run order. The names are `registry`'s.
pub fn resolve(
    src: &SourceDoc,
    t: &EstimatorsTable,
    noise: &SensorNoise,
    scenario_name: &str,
    registry: &Registry,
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
    let es_ins = resolve_es_ins(src, &t.es_ins)?;
    es_ins.validate().map_err(|e| {
        let aliases = es_ins_aliases(&t.es_ins);
        let e = match e {
            ParamError::OutOfRange {
                field,
                value,
                allowed,
            } => ParamError::OutOfRange {
                field: es_ins_gate_field(&field, &aliases).to_string(),
                value,
                allowed,
            },
            other => other,
        };
        from_param_error(src, "estimators.es-ins", &e)
    })?;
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
                registry.names().join(", ")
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
        out.push(registry.config(name, &resolved).ok_or_else(|| {
            let mut allowed: Vec<&str> = registry.names();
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
mod tests;

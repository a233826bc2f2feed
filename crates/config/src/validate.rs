//! The config layer's own rules, and the translation of the libraries'
//! validation errors (simulator, metrics) back to file keys and positions.
//!
//! The simulator's rules live in `SimScenario::validate` and are not repeated
//! here; its field names are those of its Rust structs (radians), which
//! [`file_key_of_sim_field`] maps back to the file's keys (degrees).

use super::error::ConfigError;
use super::schema::ScenarioFile;
use super::source::SourceDoc;

pub use super::error::{unit_of_key, with_unit};

/// The file key (and the factor from the simulator's unit to the file's
/// unit) for a dotted field name in a `SimError`. Fields whose unit is the
/// same in both keep their name and factor 1.
pub fn file_key_of_sim_field(field: &str) -> (String, f64) {
    let deg = 180.0 / std::f64::consts::PI;
    let renamed: Option<(&str, f64)> = match field {
        "initial.psi_rad" => Some(("initial.psi_deg", deg)),
        "initial.r_radps" => Some(("initial.r_dps", deg)),
        "imu.heading_sigma_rad" => Some(("imu.heading_sigma_deg", deg)),
        "imu.gyro_sigma_radps" => Some(("imu.gyro_sigma_dps", deg)),
        "imu.bias.accel_bias_mps2[0]" => Some(("imu.bias.accel_x_mps2", 1.0)),
        "imu.bias.accel_bias_mps2[1]" => Some(("imu.bias.accel_y_mps2", 1.0)),
        "imu.bias.gyro_bias_radps" => Some(("imu.bias.gyro_dps", deg)),
        "imu.bias.accel_bias_rw_mps2_per_sqrt_s" => {
            Some(("imu.bias.accel_rw_mps2_per_sqrt_s", 1.0))
        }
        "imu.bias.gyro_bias_rw_radps_per_sqrt_s" => Some(("imu.bias.gyro_rw_dps_per_sqrt_s", deg)),
        _ => None,
    };
    match renamed {
        Some((k, f)) => (k.to_string(), f),
        None => (field.to_string(), 1.0),
    }
}

/// Turns a simulator validation error into a positioned config error.
pub fn from_sim_error(src: &SourceDoc, e: &vdbench_sim::SimError) -> ConfigError {
    match e {
        vdbench_sim::SimError::InvalidParameter {
            field,
            value,
            allowed,
        } => {
            let (key, factor) = file_key_of_sim_field(field);
            let allowed = scale_range(allowed, factor);
            src.invalid_value(&key, value * factor, with_unit(&key, &allowed))
        }
        other => src.invalid_value("(scenario)", "", other.to_string()),
    }
}

/// A simulator range `in [lo, hi]` in the file's unit (`factor` from
/// [`file_key_of_sim_field`]); any other wording is kept as it is.
fn scale_range(allowed: &str, factor: f64) -> String {
    let bounds = allowed
        .strip_prefix("in [")
        .and_then(|r| r.strip_suffix(']'))
        .and_then(|r| r.split_once(", "))
        .and_then(|(lo, hi)| Some((lo.parse::<f64>().ok()?, hi.parse::<f64>().ok()?)));
    match bounds {
        // Three decimals are plenty for a range shown to a person.
        Some((lo, hi)) if factor != 1.0 => {
            let r = |v: f64| (v * factor * 1e3).round() / 1e3;
            format!("in [{}, {}]", r(lo), r(hi))
        }
        _ => allowed.to_string(),
    }
}

/// Turns a metrics-configuration error into a positioned config error.
pub fn from_metrics_error(
    src: &SourceDoc,
    e: &vdbench_sweep::metrics::MetricsError,
) -> ConfigError {
    match e {
        vdbench_sweep::metrics::MetricsError::InvalidParameter {
            field,
            value,
            allowed,
        } => src.invalid_value(field, value, with_unit(field, allowed)),
        other => src.invalid_value("metrics", "", other.to_string()),
    }
}

/// The characters allowed in a scenario name (it names an output directory).
fn name_is_safe(name: &str) -> bool {
    !name.is_empty()
        && !name.starts_with('.')
        && name.len() <= 100
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.')
}

/// The name is a safe directory name (it names the output directory).
pub fn check_name(src: &SourceDoc, file: &ScenarioFile) -> Result<(), ConfigError> {
    if !name_is_safe(&file.name) {
        return Err(src.invalid_value(
            "name",
            format!("{:?}", file.name),
            "1–100 characters of A–Z, a–z, 0–9, '_', '-' or '.', not starting with '.' \
             (it names the output directory)",
        ));
    }
    Ok(())
}

/// `[metrics]` rules that no library owns, checked once the duration is
/// known to be valid: the warm-up ends before the run does; the
/// steady-state window has two ends and lies within the run.
pub fn check_metrics_window(src: &SourceDoc, file: &ScenarioFile) -> Result<(), ConfigError> {
    let duration = file.sim.duration_s;
    let warmup = file.metrics.warmup_s;
    if warmup.is_finite() && duration.is_finite() && warmup >= duration {
        return Err(src.invalid_value(
            "metrics.warmup_s",
            warmup,
            format!("< sim.duration_s (= {duration} s)"),
        ));
    }
    if let Some(w) = &file.metrics.steady_state_window_s {
        if w.len() != 2 {
            return Err(src.invalid_value(
                "metrics.steady_state_window_s",
                format!("{w:?}"),
                with_unit(
                    "metrics.steady_state_window_s",
                    "an array of two numbers [start, end]",
                ),
            ));
        }
        if w[0].is_finite() && w[0] < 0.0 {
            return Err(src.invalid_value(
                "metrics.steady_state_window_s[0]",
                w[0],
                with_unit("metrics.steady_state_window_s[0]", ">= 0"),
            ));
        }
        if w[1].is_finite() && duration.is_finite() && w[1] > duration {
            return Err(src.invalid_value(
                "metrics.steady_state_window_s[1]",
                w[1],
                with_unit(
                    "metrics.steady_state_window_s[1]",
                    &format!("<= sim.duration_s (= {duration} s)"),
                ),
            ));
        }
    }
    Ok(())
}

/// Most IMU samples a run with `ins-rts` may have. The smoother keeps every
/// filter step (state, covariances and transition, about 1 KB) and all its
/// estimates until the end of the run, so its memory grows with the run;
/// this keeps a run within 1 GiB (BENCHMARKS.md, "Memory"). The online
/// estimators have no such limit.
pub const MAX_SMOOTHER_IMU_SAMPLES: f64 = 5e5;

/// `ins-rts` only on runs whose smoother history fits in memory.
pub fn check_smoother_length(
    src: &SourceDoc,
    sim: &vdbench_sim::SimScenario,
    estimators: &[vdbench_estimator::EstimatorConfig],
) -> Result<(), ConfigError> {
    let smoothed = estimators.iter().any(|e| e.is_offline());
    let samples = sim.sim.duration_s * sim.imu.rate_hz;
    if smoothed && samples > MAX_SMOOTHER_IMU_SAMPLES {
        let limit = MAX_SMOOTHER_IMU_SAMPLES / sim.imu.rate_hz;
        return Err(src.invalid_value(
            "sim.duration_s",
            sim.sim.duration_s,
            format!(
                "<= {limit} s with ins-rts in estimators.run (at most {MAX_SMOOTHER_IMU_SAMPLES:e} \
                 IMU samples: the smoother keeps every step in memory; leave ins-rts out of \
                 estimators.run for longer runs)"
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sim_fields_in_radians_map_to_degree_keys() {
        let (k, f) = file_key_of_sim_field("imu.heading_sigma_rad");
        assert_eq!(k, "imu.heading_sigma_deg");
        assert!((f * std::f64::consts::PI - 180.0).abs() < 1e-12);
        assert_eq!(
            file_key_of_sim_field("imu.bias.accel_bias_mps2[1]"),
            ("imu.bias.accel_y_mps2".to_string(), 1.0)
        );
        assert_eq!(
            file_key_of_sim_field("forcing[2].t_end_s"),
            ("forcing[2].t_end_s".to_string(), 1.0)
        );
    }

    #[test]
    fn units_come_from_key_suffixes() {
        assert_eq!(unit_of_key("vehicle.mass_kg"), Some("kg"));
        assert_eq!(unit_of_key("vehicle.inertia_kgm2"), Some("kg·m²"));
        assert_eq!(
            unit_of_key("vehicle.damping_yaw_nmsprad"),
            Some("N·m·s/rad")
        );
        assert_eq!(unit_of_key("forcing[1].mz_nm"), Some("N·m"));
        assert_eq!(unit_of_key("forcing[1].fx_n"), Some("N"));
        assert_eq!(unit_of_key("imu.accel_sigma_mps2"), Some("m/s²"));
        assert_eq!(
            unit_of_key("imu.bias.gyro_rw_dps_per_sqrt_s"),
            Some("°/s/√s")
        );
        assert_eq!(unit_of_key("metrics.steady_state_window_s[1]"), Some("s"));
        assert_eq!(unit_of_key("gnss.outliers.probability"), None);
        assert_eq!(
            unit_of_key("estimators.cascade.p0.yaw_accel_sigma_dps2"),
            Some("°/s²")
        );
        assert_eq!(with_unit("vehicle.mass_kg", "> 0"), "> 0 (kg)");
        assert_eq!(with_unit("gnss.outliers.probability", "[0, 1]"), "[0, 1]");
    }

    #[test]
    fn ranges_in_radians_are_shown_in_degrees() {
        let deg = 180.0 / std::f64::consts::PI;
        assert_eq!(scale_range("in [-20, 20]", deg), "in [-1145.916, 1145.916]");
        assert_eq!(scale_range("in [0, 1000]", 1.0), "in [0, 1000]");
        assert_eq!(scale_range("> 0 and finite", deg), "> 0 and finite");
    }

    #[test]
    fn safe_names() {
        assert!(name_is_safe("straight"));
        assert!(name_is_safe("gnss_degraded-2.v1"));
        assert!(!name_is_safe(""));
        assert!(!name_is_safe(".."));
        assert!(!name_is_safe("a/b"));
        assert!(!name_is_safe("a b"));
    }
}

//! The Kalibr `imu.yaml` of an IMU's noise: written by `vdbench allan`
//! from an [`AllanReport`], read by `vdbench replay --imu-yaml` (re-exported
//! from [`crate::allan`]).

use std::path::Path;

use crate::allan::{AllanError, AllanReport, FitKind, SlopeFit};

/// The IMU noise of a Kalibr `imu.yaml` (continuous-time densities).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalibrNoise {
    /// `accelerometer_noise_density` [m/s²/√Hz] (white noise, VRW).
    pub accelerometer_noise_density_mps2_rthz: f64,
    /// `accelerometer_random_walk` [m/s³/√Hz] (bias random walk).
    pub accelerometer_random_walk_mps3_rthz: f64,
    /// `gyroscope_noise_density` [rad/s/√Hz] (white noise, ARW).
    pub gyroscope_noise_density_radps_rthz: f64,
    /// `gyroscope_random_walk` [rad/s²/√Hz] (bias random walk).
    pub gyroscope_random_walk_radps2_rthz: f64,
    /// `update_rate` \[Hz\].
    pub update_rate_hz: f64,
}

/// The keys of [`KalibrNoise`], in file order.
pub const KALIBR_KEYS: [&str; 5] = [
    "accelerometer_noise_density",
    "accelerometer_random_walk",
    "gyroscope_noise_density",
    "gyroscope_random_walk",
    "update_rate",
];

/// Mean of one fit over the axes `axes` that have it, and whether any of
/// them is only a bound.
fn mean_over(report: &AllanReport, axes: std::ops::Range<usize>, white: bool) -> (f64, bool) {
    let fits: Vec<SlopeFit> = report.axes[axes]
        .iter()
        .filter_map(|a| a.noise)
        .map(|n| if white { n.white } else { n.rate_random_walk })
        .collect();
    if fits.is_empty() {
        return (f64::NAN, false);
    }
    let mean = fits.iter().map(|f| f.value).sum::<f64>() / fits.len() as f64;
    (mean, fits.iter().any(|f| f.kind == FitKind::UpperBound))
}

impl AllanReport {
    /// The Kalibr noise: each value the **mean** over the sensor's axes
    /// present; `update_rate` = 1/τ₀. The flags say which values average at
    /// least one upper bound (same order as [`KALIBR_KEYS`], first four).
    pub fn kalibr(&self) -> (KalibrNoise, [bool; 4]) {
        let (an, an_b) = mean_over(self, 0..3, true);
        let (ak, ak_b) = mean_over(self, 0..3, false);
        let (gn, gn_b) = mean_over(self, 3..6, true);
        let (gk, gk_b) = mean_over(self, 3..6, false);
        (
            KalibrNoise {
                accelerometer_noise_density_mps2_rthz: an,
                accelerometer_random_walk_mps3_rthz: ak,
                gyroscope_noise_density_radps_rthz: gn,
                gyroscope_random_walk_radps2_rthz: gk,
                update_rate_hz: 1.0 / self.sampling.tau0_s,
            },
            [an_b, ak_b, gn_b, gk_b],
        )
    }
}

/// A Kalibr-style `imu.yaml`: `comments` first (each as a `# ` line), then
/// the five keys with their units as trailing comments. Values that average
/// an upper bound (`bounds`, as from [`AllanReport::kalibr`]) say so.
pub fn format_kalibr_yaml(noise: &KalibrNoise, bounds: [bool; 4], comments: &[String]) -> String {
    let mut text = String::new();
    for c in comments {
        for line in c.lines() {
            text.push_str("# ");
            text.push_str(line);
            text.push('\n');
        }
    }
    let rows = [
        (
            noise.accelerometer_noise_density_mps2_rthz,
            "m/s^2/sqrt(Hz)",
        ),
        (noise.accelerometer_random_walk_mps3_rthz, "m/s^3/sqrt(Hz)"),
        (noise.gyroscope_noise_density_radps_rthz, "rad/s/sqrt(Hz)"),
        (noise.gyroscope_random_walk_radps2_rthz, "rad/s^2/sqrt(Hz)"),
    ];
    for (i, (value, unit)) in rows.iter().enumerate() {
        let note = if bounds[i] {
            ", upper bound: slope not reached within the window"
        } else {
            ""
        };
        text.push_str(&format!(
            "{}: {}  # [{unit}]{note}\n",
            KALIBR_KEYS[i],
            yaml_number(*value)
        ));
    }
    text.push_str(&format!(
        "update_rate: {}  # [Hz] 1 / median sample interval\n",
        yaml_number(noise.update_rate_hz)
    ));
    text
}

/// A YAML float: `.nan` / `.inf` for non-finite values, else 6 significant digits.
fn yaml_number(v: f64) -> String {
    if v.is_nan() {
        ".nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { ".inf" } else { "-.inf" }.into()
    } else {
        format!("{v:.6e}")
    }
}

/// Reads the four Kalibr noise keys and `update_rate` from `path` (see
/// [`parse_kalibr_yaml`]).
pub fn read_kalibr_yaml(path: &Path) -> Result<KalibrNoise, AllanError> {
    let text = std::fs::read_to_string(path).map_err(|source| AllanError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    parse_kalibr_yaml(path, &text)
}

/// Parses the simple `key: value` lines of a Kalibr `imu.yaml` (`path`
/// names it in errors). `#` starts a comment; other keys (`rostopic`, …)
/// and lines are ignored. Each of [`KALIBR_KEYS`] must appear once, with a
/// finite number ≥ 0 (`update_rate` > 0); errors name the file, the
/// 1-based line and the key.
pub fn parse_kalibr_yaml(path: &Path, text: &str) -> Result<KalibrNoise, AllanError> {
    let mut values: [Option<f64>; 5] = [None; 5];
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        let Some((key, value)) = line.split_once(':') else {
            continue;
        };
        let key = key.trim().trim_matches(|c| c == '"' || c == '\'');
        let Some(slot) = KALIBR_KEYS.iter().position(|k| *k == key) else {
            continue;
        };
        let bad = |detail: String| AllanError::YamlValue {
            file: path.to_path_buf(),
            line: i + 1,
            key: key.to_string(),
            detail,
        };
        if values[slot].is_some() {
            return Err(bad("appears twice".into()));
        }
        let value = value.trim().trim_matches(|c| c == '"' || c == '\'');
        let v: f64 = value
            .parse()
            .map_err(|_| bad(format!("`{value}` is not a number")))?;
        let ok = v.is_finite() && if slot == 4 { v > 0.0 } else { v >= 0.0 };
        if !ok {
            let allowed = if slot == 4 { "> 0" } else { "≥ 0" };
            return Err(bad(format!("{v} must be finite and {allowed}")));
        }
        values[slot] = Some(v);
    }
    let get = |slot: usize| {
        values[slot].ok_or(AllanError::YamlMissingKey {
            file: path.to_path_buf(),
            key: KALIBR_KEYS[slot],
        })
    };
    Ok(KalibrNoise {
        accelerometer_noise_density_mps2_rthz: get(0)?,
        accelerometer_random_walk_mps3_rthz: get(1)?,
        gyroscope_noise_density_radps_rthz: get(2)?,
        gyroscope_random_walk_radps2_rthz: get(3)?,
        update_rate_hz: get(4)?,
    })
}

//! The files `vdbench run` writes (SPEC §6): CSV with a header row, SI units
//! and radians, TUM trajectories for `evo`, and `metrics.json`.
//!
//! Every function here builds the file's text in memory; the caller writes
//! it with [`crate::write_atomic`], so a file on disk is always
//! complete. Numbers use Rust's shortest round-trip `Display` of `f64`:
//! deterministic, platform-independent and bit-exact when read back.

use std::fmt::Write as _;
use vdbench_types::portable;
use vdbench_types::{CascadeDiagnostics, Estimate, GnssFix, ImuSample, Trace, TruthSample};

/// Header of `truth.csv`.
pub const TRUTH_HEADER: &str = "t_s,x_m,y_m,psi_rad,u_mps,v_mps,r_radps,ax_mps2,ay_mps2";
/// Header of `gnss.csv`.
pub const GNSS_HEADER: &str = "t_s,x_m,y_m";
/// Header of `imu.csv`.
pub const IMU_HEADER: &str = "t_s,psi_rad,r_radps,ax_mps2,ay_mps2";
/// Columns of `estimates/<name>.csv` every estimator has.
pub const ESTIMATE_HEADER: &str = "t_s,x_m,y_m,psi_rad,u_mps,v_mps,r_radps,ax_mps2,ay_mps2,\
var_x_m2,var_y_m2,var_psi_rad2,var_u_m2ps2,var_v_m2ps2,var_r_rad2ps2,fresh_gnss";
/// Extra columns of `estimates/cascade.csv` (SPEC §3.3–§3.6): the velocity
/// pseudo-measurements, their variance, the covariance gains, the held
/// body-frame GNSS position b and the body filter's position (x_r, y_r).
pub const CASCADE_HEADER: &str = "v_fd_u_mps,v_fd_v_mps,v_tr_u_mps,v_tr_v_mps,z_v_u_mps,z_v_v_mps,\
var_zv_m2ps2,gain_gnss,gain_imu,b_x_m,b_y_m,body_x_m,body_y_m";
/// Last columns of every `estimates/<name>.csv`: the covariance cross terms
/// P_xy and P_uv, so that `vdbench score` recomputes NEES exactly.
pub const COVARIANCE_CROSS_HEADER: &str = "cov_xy_m2,cov_uv_m2ps2";
/// The comment line that opens a TUM file (`evo` skips lines starting with `#`).
pub const TUM_HEADER: &str = "# t x y z qx qy qz qw";

/// `truth.csv`: one row per truth sample.
pub fn truth_csv(truth: &[TruthSample]) -> String {
    let mut s = String::with_capacity(64 * (truth.len() + 1));
    s.push_str(TRUTH_HEADER);
    s.push('\n');
    truth.iter().for_each(|t| truth_row(&mut s, t));
    s
}

/// One `truth.csv` row.
pub fn truth_row(s: &mut String, t: &TruthSample) {
    row(
        s,
        &[
            t.t_s, t.x_m, t.y_m, t.psi_rad, t.u_mps, t.v_mps, t.r_radps, t.ax_mps2, t.ay_mps2,
        ],
    );
}

/// `gnss.csv`: one row per fix (after outages).
pub fn gnss_csv(gnss: &[GnssFix]) -> String {
    let mut s = String::with_capacity(32 * (gnss.len() + 1));
    s.push_str(GNSS_HEADER);
    s.push('\n');
    gnss.iter().for_each(|g| gnss_row(&mut s, g));
    s
}

/// One `gnss.csv` row.
pub fn gnss_row(s: &mut String, g: &GnssFix) {
    row(s, &[g.t_s, g.x_m, g.y_m]);
}

/// `imu.csv`: one row per IMU sample.
pub fn imu_csv(imu: &[ImuSample]) -> String {
    let mut s = String::with_capacity(48 * (imu.len() + 1));
    s.push_str(IMU_HEADER);
    s.push('\n');
    imu.iter().for_each(|m| imu_row(&mut s, m));
    s
}

/// One `imu.csv` row.
pub fn imu_row(s: &mut String, m: &ImuSample) {
    row(s, &[m.t_s, m.psi_rad, m.r_radps, m.ax_mps2, m.ay_mps2]);
}

/// The header line (with newline) of `estimates/<name>.csv`.
pub fn estimates_header(cascade_columns: bool) -> String {
    let mut s = String::from(ESTIMATE_HEADER);
    if cascade_columns {
        s.push(',');
        s.push_str(CASCADE_HEADER);
    }
    s.push(',');
    s.push_str(COVARIANCE_CROSS_HEADER);
    s.push('\n');
    s
}

/// `estimates/<name>.csv`. With `cascade_columns` the [`CASCADE_HEADER`]
/// columns follow, from the trace's diagnostics (NaN where it has none).
/// `fresh_gnss` is written 1 or 0 so that the file is all numbers. The
/// [`COVARIANCE_CROSS_HEADER`] columns close every row.
pub fn estimates_csv(trace: &Trace, cascade_columns: bool) -> String {
    let mut s = String::with_capacity(256 * (trace.len() + 1));
    s.push_str(&estimates_header(cascade_columns));
    for (e, d) in trace.iter_diagnosed() {
        estimate_row(&mut s, e, d, cascade_columns);
    }
    s
}

/// The values of one row of `estimates/<name>.csv`, in
/// [`estimates_header`] order: 31 with the cascade's columns (from `diag`,
/// NaN without), else 18 (`fresh_gnss` is 1 or 0). The Python package's
/// DataFrames hold these.
pub fn estimate_values(
    e: &Estimate,
    diag: Option<&CascadeDiagnostics>,
    cascade_columns: bool,
) -> ([f64; 31], usize) {
    let mut values = [f64::NAN; 31];
    values[..16].copy_from_slice(&[
        e.t_s,
        e.x_m,
        e.y_m,
        e.psi_rad,
        e.u_mps,
        e.v_mps,
        e.r_radps,
        e.ax_mps2,
        e.ay_mps2,
        e.pos_cov[0][0],
        e.pos_cov[1][1],
        e.psi_var,
        e.vel_cov[0][0],
        e.vel_cov[1][1],
        e.r_var,
        if e.fresh_gnss { 1.0 } else { 0.0 },
    ]);
    let cross = [e.pos_cov[0][1], e.vel_cov[0][1]];
    if !cascade_columns {
        values[16..18].copy_from_slice(&cross);
        return (values, 18);
    }
    values[29..].copy_from_slice(&cross);
    if let Some(c) = diag {
        values[16..29].copy_from_slice(&[
            c.v_fd_mps[0],
            c.v_fd_mps[1],
            c.v_tr_mps[0],
            c.v_tr_mps[1],
            c.z_v_mps[0],
            c.z_v_mps[1],
            c.var_v,
            c.gain_gnss,
            c.gain_imu,
            c.body_pos_m[0],
            c.body_pos_m[1],
            c.body_state[0],
            c.body_state[1],
        ]);
    }
    (values, 31)
}

/// One `estimates/<name>.csv` row.
pub fn estimate_row(
    s: &mut String,
    e: &Estimate,
    diag: Option<&CascadeDiagnostics>,
    cascade_columns: bool,
) {
    let (values, n) = estimate_values(e, diag, cascade_columns);
    row(s, &values[..n]);
}

/// A TUM trajectory (`t x y z qx qy qz qw`, z = 0, yaw-only quaternion
/// qz = sin(ψ/2), qw = cos(ψ/2)) from `(t_s, x_m, y_m, psi_rad)` poses.
/// Poses with a non-finite value are left out: TUM readers cannot parse NaN.
pub fn tum(poses: impl IntoIterator<Item = (f64, f64, f64, f64)>) -> String {
    let mut s = String::new();
    s.push_str(TUM_HEADER);
    s.push('\n');
    for (t, x, y, psi) in poses {
        tum_row(&mut s, t, x, y, psi);
    }
    s
}

/// One TUM pose line; nothing for a pose with a non-finite value.
pub fn tum_row(s: &mut String, t: f64, x: f64, y: f64, psi: f64) {
    if !(t.is_finite() && x.is_finite() && y.is_finite() && psi.is_finite()) {
        return;
    }
    let (qz, qw) = portable::sin_cos(psi / 2.0);
    // `{}` of 0.0 is "0": still a valid number for every TUM reader.
    let _ = writeln!(s, "{t} {x} {y} 0 0 0 {qz} {qw}");
}

/// The truth trajectory as TUM poses.
pub fn truth_tum(truth: &[TruthSample]) -> String {
    tum(truth.iter().map(|t| (t.t_s, t.x_m, t.y_m, t.psi_rad)))
}

/// An estimator's trajectory as TUM poses.
pub fn estimates_tum(estimates: &[Estimate]) -> String {
    tum(estimates.iter().map(|e| (e.t_s, e.x_m, e.y_m, e.psi_rad)))
}

fn row(s: &mut String, values: &[f64]) {
    for (i, v) in values.iter().enumerate() {
        if i > 0 {
            s.push(',');
        }
        let _ = write!(s, "{v}");
    }
    s.push('\n');
}

/// `metrics.json` in the SPEC §6 shape:
/// `{"scenario": …, "seed": …, "gnss_rmse_m": …, "estimators": {name: {metric: value}}}`,
/// estimators in run order, metrics in `METRIC_NAMES` order, NaN → `null`.
pub fn metrics_json(
    scenario: &str,
    seed: u64,
    gnss_rmse_m: f64,
    per_estimator: &[(String, crate::Metrics)],
) -> String {
    metrics_json_annotated(scenario, seed, gnss_rmse_m, per_estimator, &[], &[])
}

/// A run's metrics.json ([`metrics_json_annotated`]) with
/// every estimator's coverage gaps (the share is the `coverage` metric
/// already) and, for a failed estimator, its message; the top-level
/// `failed` lists the failed names.
pub fn run_metrics_json(
    scenario: &str,
    seed: u64,
    result: &crate::RunResult,
    coverage: &[(String, Option<crate::coverage::Coverage>)],
) -> String {
    let extras: Vec<Option<serde_json::Value>> = result
        .per_estimator
        .iter()
        .map(|(name, _)| {
            let mut m = serde_json::Map::new();
            if let Some((_, Some(c))) = coverage.iter().find(|(n, _)| n == name) {
                if let Some(extra) = c.to_json().as_object() {
                    for (k, x) in extra {
                        if k != "coverage" {
                            m.insert(k.clone(), x.clone());
                        }
                    }
                }
            }
            if let Some(f) = result.failures.iter().find(|f| &f.estimator == name) {
                m.insert("failed".into(), serde_json::json!(f.message));
            }
            (!m.is_empty()).then_some(serde_json::Value::Object(m))
        })
        .collect();
    let failed: Vec<String> = result
        .failures
        .iter()
        .map(|f| f.estimator.clone())
        .collect();
    metrics_json_annotated(
        scenario,
        seed,
        result.gnss_rmse_m,
        &result.per_estimator,
        &extras,
        &failed,
    )
}

/// [`metrics_json`] with, per estimator (run order), the fields of
/// `extras[i]` (a JSON object: coverage gaps, a failure's message) after
/// its metrics, and the names of the estimators that failed as a top-level
/// `failed` list (left out when none failed). Key order is kept.
pub fn metrics_json_annotated(
    scenario: &str,
    seed: u64,
    gnss_rmse_m: f64,
    per_estimator: &[(String, crate::Metrics)],
    extras: &[Option<serde_json::Value>],
    failed: &[String],
) -> String {
    use serde::ser::{SerializeMap, Serializer};
    struct Entry<'a>(&'a crate::Metrics, Option<&'a serde_json::Value>);
    impl serde::Serialize for Entry<'_> {
        fn serialize<S: Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
            let extra = self.1.and_then(serde_json::Value::as_object);
            let mut m = ser.serialize_map(None)?;
            for (name, value) in self.0.iter() {
                m.serialize_entry(name, &value.is_finite().then_some(value))?;
            }
            for (k, v) in extra.into_iter().flatten() {
                m.serialize_entry(k, v)?;
            }
            m.end()
        }
    }
    struct Estimators<'a>(
        &'a [(String, crate::Metrics)],
        &'a [Option<serde_json::Value>],
    );
    impl serde::Serialize for Estimators<'_> {
        fn serialize<S: Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
            let mut m = ser.serialize_map(Some(self.0.len()))?;
            for (i, (name, metrics)) in self.0.iter().enumerate() {
                let extra = self.1.get(i).and_then(Option::as_ref);
                m.serialize_entry(name, &Entry(metrics, extra))?;
            }
            m.end()
        }
    }
    #[derive(serde::Serialize)]
    struct File<'a> {
        scenario: &'a str,
        seed: u64,
        gnss_rmse_m: Option<f64>,
        estimators: Estimators<'a>,
        #[serde(skip_serializing_if = "<[String]>::is_empty")]
        failed: &'a [String],
    }
    let file = File {
        scenario,
        seed,
        gnss_rmse_m: gnss_rmse_m.is_finite().then_some(gnss_rmse_m),
        estimators: Estimators(per_estimator, extras),
        failed,
    };
    // Serialising plain numbers and strings cannot fail.
    let mut text = serde_json::to_string_pretty(&file).unwrap_or_default();
    text.push('\n');
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn csv_rows_use_shortest_round_trip_numbers() {
        let g = [
            GnssFix {
                t_s: 0.0,
                x_m: 0.1,
                y_m: -2.5,
                vel_enu_mps: None,
                sigma_m: None,
            },
            GnssFix {
                t_s: 1.0,
                x_m: 1.0 / 3.0,
                y_m: f64::NAN,
                vel_enu_mps: None,
                sigma_m: None,
            },
        ];
        assert_eq!(
            gnss_csv(&g),
            "t_s,x_m,y_m\n0,0.1,-2.5\n1,0.3333333333333333,NaN\n"
        );
        // Read back bit-exactly.
        let back: f64 = "0.3333333333333333".parse().unwrap();
        assert_eq!(back.to_bits(), (1.0f64 / 3.0).to_bits());
    }

    #[test]
    fn tum_quaternion_is_yaw_only_and_skips_nan() {
        let text = tum([
            (0.0, 1.0, 2.0, PI / 2.0),
            (0.05, f64::NAN, 0.0, 0.0),
            (0.1, 0.0, 0.0, 0.0),
        ]);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], TUM_HEADER);
        assert_eq!(lines.len(), 3, "the NaN pose is left out");
        let f: Vec<f64> = lines[1].split(' ').map(|v| v.parse().unwrap()).collect();
        assert_eq!(f.len(), 8);
        // ψ = 90°: qz = qw = √½.
        assert!((f[6] - 0.5f64.sqrt()).abs() < 1e-15 && (f[7] - 0.5f64.sqrt()).abs() < 1e-15);
        assert_eq!(lines[2], "0.1 0 0 0 0 0 0 1");
    }

    #[test]
    fn estimate_rows_carry_cascade_columns_or_nan() {
        let mut e = Estimate::nan(0.5);
        e.fresh_gnss = true;
        let no_diagnostics = Trace::from(vec![e]);
        let text = estimates_csv(&no_diagnostics, true);
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let row: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header.len(), 31);
        assert_eq!(row.len(), 31);
        assert_eq!(header[29], "cov_xy_m2");
        assert_eq!(header[15], "fresh_gnss");
        assert_eq!(row[15], "1");
        assert_eq!(header[16], "v_fd_u_mps");
        assert_eq!(row[16], "NaN");
        assert_eq!(
            estimates_csv(&no_diagnostics, false)
                .lines()
                .nth(1)
                .unwrap()
                .split(',')
                .count(),
            18
        );
    }

    #[test]
    fn estimate_rows_take_the_cascade_columns_from_the_diagnostics() {
        let mut t = Trace::default();
        let d = CascadeDiagnostics {
            v_fd_mps: [1.5, -2.0],
            body_state: [0.25; 9],
            ..CascadeDiagnostics::nan()
        };
        t.push(&Estimate::nan(0.5), Some(&d));
        let text = estimates_csv(&t, true);
        let row: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
        // v_fd (16, 17) … body_state x_r, y_r (27, 28), then the cross terms.
        assert_eq!((row[16], row[17], row[18]), ("1.5", "-2", "NaN"));
        assert_eq!((row[27], row[28], row[29]), ("0.25", "0.25", "NaN"));
    }

    #[test]
    fn metrics_json_has_the_spec_shape() {
        let mut m = crate::Metrics::nan();
        m.pos_rmse_m = 1.5;
        let text = metrics_json(
            "straight",
            1,
            3.5,
            &[("cascade".into(), m), ("ins-ekf".into(), m)],
        );
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["scenario"], "straight");
        assert_eq!(v["seed"], 1);
        assert_eq!(v["gnss_rmse_m"], 3.5);
        assert_eq!(v["estimators"]["cascade"]["pos_rmse_m"], 1.5);
        assert!(v["estimators"]["cascade"]["vel_ss_ratio"].is_null());
        // Run order, not alphabetical.
        assert!(text.find("\"cascade\"").unwrap() < text.find("\"ins-ekf\"").unwrap());
    }
}

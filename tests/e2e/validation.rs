//! One case per validation rule: `vdbench check` on a small bad file must
//! exit 2 with exactly `FILE:LINE:COL: KEY = VALUE: must be ALLOWED`.
//!
//! Positions are computed here by searching the file text (independent of
//! the TOML parser the binary uses).

use crate::common::*;
use std::path::PathBuf;

/// Writes `name = "bad"` + `body` to a temporary `bad.toml`.
fn bad_file(body: &str) -> (tempfile::TempDir, PathBuf, String) {
    let dir = tempdir();
    let path = dir.path().join("bad.toml");
    let text = format!("name = \"bad\"\n{body}");
    std::fs::write(&path, &text).unwrap();
    (dir, path, text)
}

/// `check` output (first stderr line) for `body`.
fn check_error(body: &str) -> (String, PathBuf, String, tempfile::TempDir) {
    let (dir, path, text) = bad_file(body);
    let r = vdbench(["check".as_ref(), path.as_os_str()]);
    let stderr = assert_fails(&r, 2).to_string();
    let first = stderr
        .lines()
        .next()
        .unwrap_or_default()
        .trim_start_matches("error: ")
        .to_string();
    (first, path, text, dir)
}

/// Where `at` points in `text`: its first occurrence, or, if `at` contains
/// a `|`, the place of the `|` in the first occurrence of `at` without it.
fn locate(text: &str, at: &str) -> (usize, usize) {
    match at.split_once('|') {
        None => pos_of(text, at),
        Some((before, after)) => {
            let (line, col) = pos_of(text, &format!("{before}{after}"));
            let last_line = before.rsplit('\n').next().unwrap_or(before);
            if before.contains('\n') {
                (
                    line + before.matches('\n').count(),
                    last_line.chars().count() + 1,
                )
            } else {
                (line, col + before.chars().count())
            }
        }
    }
}

/// A value error: `at` locates the value (see [`locate`]).
fn value_case(body: &str, at: &str, key: &str, value: &str, allowed: &str) {
    let (msg, path, text, _dir) = check_error(body);
    let (line, col) = locate(&text, at);
    let expected = format!(
        "{}:{line}:{col}: {key} = {value}: must be {allowed}",
        path.display()
    );
    assert_eq!(msg, expected, "file:\n{text}");
}

/// A value error on a key left at its default; the position is that of
/// `at` (the nearest written ancestor), or 1:1 when `at` is empty.
fn default_case(body: &str, at: &str, key: &str, value: &str, allowed: &str) {
    let (msg, path, text, _dir) = check_error(body);
    let (line, col) = if at.is_empty() {
        (1, 1)
    } else {
        pos_of(&text, at)
    };
    let expected = format!(
        "{}:{line}:{col}: {key} = {value} (default): must be {allowed}",
        path.display()
    );
    assert_eq!(msg, expected, "file:\n{text}");
}

const POS: &str = "> 0 and finite";
const NN: &str = ">= 0 and finite";

#[test]
fn vehicle_rules() {
    value_case(
        "[vehicle]\nmass_kg = -3\n",
        "-3",
        "vehicle.mass_kg",
        "-3",
        &format!("{POS} (kg)"),
    );
    value_case(
        "[vehicle]\nmass_kg = 0\n",
        "0\n",
        "vehicle.mass_kg",
        "0",
        &format!("{POS} (kg)"),
    );
    value_case(
        "[vehicle]\nmass_kg = nan\n",
        "nan",
        "vehicle.mass_kg",
        "nan",
        &format!("{POS} (kg)"),
    );
    value_case(
        "[vehicle]\ninertia_kgm2 = 0.0\n",
        "0.0",
        "vehicle.inertia_kgm2",
        "0.0",
        &format!("{POS} (kg·m²)"),
    );
    value_case(
        "[vehicle]\ndamping_surge_nspm = -1\n",
        "-1",
        "vehicle.damping_surge_nspm",
        "-1",
        &format!("{NN} (N·s/m)"),
    );
    value_case(
        "[vehicle]\ndamping_sway_nspm = -0.5\n",
        "-0.5",
        "vehicle.damping_sway_nspm",
        "-0.5",
        &format!("{NN} (N·s/m)"),
    );
    value_case(
        "[vehicle]\ndamping_yaw_nmsprad = inf\n",
        "inf",
        "vehicle.damping_yaw_nmsprad",
        "inf",
        &format!("{NN} (N·m·s/rad)"),
    );
}

#[test]
fn forcing_rules() {
    value_case(
        "[[forcing]]\nt_start_s = -1\nt_end_s = 2\n",
        "-1",
        "forcing[0].t_start_s",
        "-1",
        &format!("{NN} (s)"),
    );
    // A segment must end after it starts; the second [[forcing]] is index 1.
    value_case(
        "[[forcing]]\nt_start_s = 0\nt_end_s = 1\n[[forcing]]\nt_start_s = 5\nt_end_s = 5\n",
        "t_start_s = 5\nt_end_s = |5",
        "forcing[1].t_end_s",
        "5",
        "> forcing[1].t_start_s (= 5) and finite (s)",
    );
    value_case(
        "[[forcing]]\nt_start_s = 4\nt_end_s = 3\n",
        "t_end_s = |3",
        "forcing[0].t_end_s",
        "3",
        "> forcing[0].t_start_s (= 4) and finite (s)",
    );
    value_case(
        "[[forcing]]\nt_start_s = 0\nt_end_s = 1\nfx_n = nan\n",
        "nan",
        "forcing[0].fx_n",
        "nan",
        "finite (N)",
    );
    value_case(
        "[[forcing]]\nt_start_s = 0\nt_end_s = 1\nfy_n = inf\n",
        "inf",
        "forcing[0].fy_n",
        "inf",
        "finite (N)",
    );
    value_case(
        "[[forcing]]\nt_start_s = 0\nt_end_s = 1\nmz_nm = -inf\n",
        "-inf",
        "forcing[0].mz_nm",
        "-inf",
        "finite (N·m)",
    );
}

#[test]
fn initial_state_rules() {
    for (key, unit) in [
        ("x_m", "m"),
        ("y_m", "m"),
        ("psi_deg", "°"),
        ("u_mps", "m/s"),
        ("v_mps", "m/s"),
        ("r_dps", "°/s"),
    ] {
        value_case(
            &format!("[initial]\n{key} = nan\n"),
            "nan",
            &format!("initial.{key}"),
            "nan",
            &format!("finite ({unit})"),
        );
    }
}

#[test]
fn gnss_rules() {
    value_case(
        "[gnss]\nrate_hz = 0\n",
        "0\n",
        "gnss.rate_hz",
        "0",
        &format!("{POS} (Hz)"),
    );
    value_case(
        "[gnss]\nrate_hz = -1.0\n",
        "-1.0",
        "gnss.rate_hz",
        "-1.0",
        &format!("{POS} (Hz)"),
    );
    value_case(
        "[gnss]\nsigma_m = -1\n",
        "-1",
        "gnss.sigma_m",
        "-1",
        &format!("{NN} (m)"),
    );
    value_case(
        "[gnss.gauss_markov]\nsigma_m = -1\ntau_s = 10\n",
        "-1",
        "gnss.gauss_markov.sigma_m",
        "-1",
        &format!("{NN} (m)"),
    );
    value_case(
        "[gnss.gauss_markov]\nsigma_m = 1\ntau_s = 0\n",
        "0\n",
        "gnss.gauss_markov.tau_s",
        "0",
        &format!("{POS} (s)"),
    );
    value_case(
        "[[gnss.outages]]\nt_start_s = nan\nt_end_s = 10\n",
        "nan",
        "gnss.outages[0].t_start_s",
        "nan",
        "finite (s)",
    );
    value_case(
        "[[gnss.outages]]\nt_start_s = 1\nt_end_s = 2\n[[gnss.outages]]\nt_start_s = 30\nt_end_s = 20\n",
        "t_end_s = |20",
        "gnss.outages[1].t_end_s",
        "20",
        "> gnss.outages[1].t_start_s (= 30) and finite (s)",
    );
    value_case(
        "[gnss.outliers]\nprobability = 1.5\nmagnitude_m = 5\n",
        "1.5",
        "gnss.outliers.probability",
        "1.5",
        "[0, 1]",
    );
    value_case(
        "[gnss.outliers]\nprobability = -0.1\nmagnitude_m = 5\n",
        "-0.1",
        "gnss.outliers.probability",
        "-0.1",
        "[0, 1]",
    );
    value_case(
        "[gnss.outliers]\nprobability = 0.1\nmagnitude_m = -2\n",
        "-2",
        "gnss.outliers.magnitude_m",
        "-2",
        &format!("{NN} (m)"),
    );
    // Inline-table form: the position is that of the member.
    value_case(
        "[gnss]\noutliers = { probability = 0.1, magnitude_m = -2 }\n",
        "-2 }",
        "gnss.outliers.magnitude_m",
        "-2",
        &format!("{NN} (m)"),
    );
}

#[test]
fn imu_rules() {
    value_case(
        "[imu]\nrate_hz = 0\n",
        "0\n",
        "imu.rate_hz",
        "0",
        &format!("{POS} (Hz)"),
    );
    value_case(
        "[imu]\nheading_sigma_deg = -1\n",
        "-1",
        "imu.heading_sigma_deg",
        "-1",
        &format!("{NN} (°)"),
    );
    value_case(
        "[imu]\ngyro_sigma_dps = -1\n",
        "-1",
        "imu.gyro_sigma_dps",
        "-1",
        &format!("{NN} (°/s)"),
    );
    value_case(
        "[imu]\naccel_sigma_mps2 = -1\n",
        "-1",
        "imu.accel_sigma_mps2",
        "-1",
        &format!("{NN} (m/s²)"),
    );
    value_case(
        "[imu.bias]\naccel_x_mps2 = nan\n",
        "nan",
        "imu.bias.accel_x_mps2",
        "nan",
        "finite (m/s²)",
    );
    value_case(
        "[imu.bias]\naccel_y_mps2 = inf\n",
        "inf",
        "imu.bias.accel_y_mps2",
        "inf",
        "finite (m/s²)",
    );
    value_case(
        "[imu.bias]\ngyro_dps = nan\n",
        "nan",
        "imu.bias.gyro_dps",
        "nan",
        "finite (°/s)",
    );
    value_case(
        "[imu.bias]\naccel_rw_mps2_per_sqrt_s = -1\n",
        "-1",
        "imu.bias.accel_rw_mps2_per_sqrt_s",
        "-1",
        &format!("{NN} (m/s²/√s)"),
    );
    value_case(
        "[imu.bias]\ngyro_rw_dps_per_sqrt_s = -1\n",
        "-1",
        "imu.bias.gyro_rw_dps_per_sqrt_s",
        "-1",
        &format!("{NN} (°/s/√s)"),
    );
}

#[test]
fn estimators_need_positive_sensor_sigmas() {
    let rule = |unit: &str| format!("> 0 ({unit}): the estimators weight measurements by 1/σ²");
    value_case(
        "[gnss]\nsigma_m = 0\n",
        "0\n",
        "gnss.sigma_m",
        "0",
        &rule("m"),
    );
    value_case(
        "[imu]\nheading_sigma_deg = 0\n",
        "0\n",
        "imu.heading_sigma_deg",
        "0",
        &rule("°"),
    );
    value_case(
        "[imu]\ngyro_sigma_dps = 0\n",
        "0\n",
        "imu.gyro_sigma_dps",
        "0",
        &rule("°/s"),
    );
    value_case(
        "[imu]\naccel_sigma_mps2 = 0\n",
        "0\n",
        "imu.accel_sigma_mps2",
        "0",
        &rule("m/s²"),
    );
}

#[test]
fn simulation_rules() {
    value_case(
        "[sim]\ndt_s = 0\n",
        "0\n",
        "sim.dt_s",
        "0",
        &format!("{POS} (s)"),
    );
    value_case(
        "[sim]\nduration_s = -1\n",
        "-1",
        "sim.duration_s",
        "-1",
        &format!("{POS} (s)"),
    );
    // The step may not exceed a sensor period (IMU here, GNSS below).
    value_case(
        "[sim]\ndt_s = 0.1\n",
        "0.1",
        "sim.dt_s",
        "0.1",
        "<= 1 / imu.rate_hz (= 0.05 s, one IMU period)",
    );
    value_case(
        "[gnss]\nrate_hz = 20\n[imu]\nrate_hz = 1\n[sim]\ndt_s = 0.1\n",
        "0.1",
        "sim.dt_s",
        "0.1",
        "<= 1 / gnss.rate_hz (= 0.05 s, one GNSS period)",
    );
    // A step left at its default can conflict with a fast sensor.
    default_case(
        "[imu]\nrate_hz = 2000\n",
        "",
        "sim.dt_s",
        "0.001",
        "<= 1 / imu.rate_hz (= 0.0005 s, one IMU period)",
    );
    // A run shorter than one GNSS period has at most one fix.
    value_case(
        "[sim]\nduration_s = 0.5\n",
        "0.5",
        "sim.duration_s",
        "0.5",
        ">= 1 / gnss.rate_hz (= 1 s, one GNSS period)",
    );
    value_case(
        "[sim]\nduration_s = 1e6\n",
        "1e6",
        "sim.duration_s",
        "1e6",
        "<= 1e7 / imu.rate_hz (= 500000 s, at most 1e7 IMU samples)",
    );
    value_case(
        "[sim]\ndt_s = 1e-5\nduration_s = 1e5\n",
        "1e-5",
        "sim.dt_s",
        "1e-5",
        ">= sim.duration_s / 1e9 (= 0.0001 s, at most 1e9 steps)",
    );
}

#[test]
fn scenario_name_rules() {
    let allowed = "1–100 characters of A–Z, a–z, 0–9, '_', '-' or '.', not starting with '.' (it names the output directory)";
    for bad in ["a/b", "", ".hidden", "two words", "../up"] {
        let dir = tempdir();
        let path = dir.path().join("bad.toml");
        let text = format!("name = {bad:?}\n");
        std::fs::write(&path, &text).unwrap();
        let r = vdbench(["check".as_ref(), path.as_os_str()]);
        let msg = assert_fails(&r, 2)
            .lines()
            .next()
            .unwrap()
            .trim_start_matches("error: ")
            .to_string();
        assert_eq!(
            msg,
            format!("{}:1:8: name = {bad:?}: must be {allowed}", path.display())
        );
    }
}

#[test]
fn metrics_rules() {
    value_case(
        "[metrics]\nwarmup_s = -1\n",
        "-1",
        "metrics.warmup_s",
        "-1",
        "a finite number ≥ 0 (s)",
    );
    value_case(
        "[metrics]\nwarmup_s = 60\n",
        "60",
        "metrics.warmup_s",
        "60",
        "< sim.duration_s (= 60 s)",
    );
    value_case(
        "[metrics]\nsteady_state_window_s = [1.0]\n",
        "[1.0]",
        "metrics.steady_state_window_s",
        "[1.0]",
        "an array of two numbers [start, end] (s)",
    );
    value_case(
        "[metrics]\nsteady_state_window_s = [-1.0, 5.0]\n",
        "-1.0",
        "metrics.steady_state_window_s[0]",
        "-1.0",
        ">= 0 (s)",
    );
    value_case(
        "[metrics]\nsteady_state_window_s = [nan, 5.0]\n",
        "nan",
        "metrics.steady_state_window_s[0]",
        "nan",
        "a finite number (s)",
    );
    value_case(
        "[metrics]\nsteady_state_window_s = [10.0, 70.0]\n",
        "70.0",
        "metrics.steady_state_window_s[1]",
        "70.0",
        "<= sim.duration_s (= 60 s)",
    );
    value_case(
        "[metrics]\nsteady_state_window_s = [30.0, 20.0]\n",
        "20.0",
        "metrics.steady_state_window_s[1]",
        "20.0",
        "a finite number > the window start 30 (s)",
    );
}

#[test]
fn estimators_run_rules() {
    let names = "cascade, naive-ca, ins-ekf, ins-rts, es-ins";
    value_case(
        "[estimators]\nrun = []\n",
        "[]",
        "estimators.run",
        "[]",
        &format!("a non-empty array of estimator names from {names}"),
    );
    value_case(
        "[estimators]\nrun = [\"cascade\", \"kalman\"]\n",
        "\"kalman\"",
        "estimators.run[1]",
        "\"kalman\"",
        &format!("one of {names}"),
    );
    value_case(
        "[estimators]\nrun = [\"ins-ekf\", \"ins-ekf\"]\n",
        "\"ins-ekf\"]",
        "estimators.run[1]",
        "\"ins-ekf\"",
        "a name not already listed (each estimator runs once)",
    );
}

#[test]
fn cascade_parameter_rules() {
    let c = "[estimators.cascade]\n";
    value_case(
        &format!("{c}n = 0\n"),
        "0\n",
        "estimators.cascade.n",
        "0",
        "an integer in 1..=64",
    );
    value_case(
        &format!("{c}n = 65\n"),
        "65",
        "estimators.cascade.n",
        "65",
        "an integer in 1..=64",
    );
    value_case(
        &format!("{c}beta = 0\n"),
        "0\n",
        "estimators.cascade.beta",
        "0",
        "finite and > 0",
    );
    value_case(
        &format!("{c}beta = nan\n"),
        "nan",
        "estimators.cascade.beta",
        "nan",
        "finite and > 0",
    );
    value_case(
        "[estimators.cascade.gnss_gain]\ng_max = 0.5\n",
        "0.5",
        "estimators.cascade.gnss_gain.g_max",
        "0.5",
        "g_max >= 1 (inf allowed: rejected rows are dropped)",
    );
    for k in ["c_smooth", "c_scale", "c_half"] {
        value_case(
            &format!("[estimators.cascade.imu_gain]\n{k} = -1\n"),
            "-1",
            &format!("estimators.cascade.imu_gain.{k}"),
            "-1",
            "finite and >= 0",
        );
    }
    value_case(
        &format!("{c}body_q = {{ jerk_psd = [1.0, -1.0, 1.0] }}\n"),
        "-1.0",
        "estimators.cascade.body_q.jerk_psd[1]",
        "-1.0",
        "finite and >= 0",
    );
    value_case(
        &format!("{c}body_q = {{ density = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0] }}\n"),
        "[1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]",
        "estimators.cascade.body_q.density",
        "[1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]",
        "an array of exactly 9 numbers",
    );
    value_case(
        &format!("{c}body_q = {{ jerk_psd = [1.0, 1.0, 1.0], density = [1.0] }}\n"),
        "[1.0] }",
        "estimators.cascade.body_q.density",
        "[1.0]",
        "absent when estimators.cascade.body_q.jerk_psd is given (give exactly one of them)",
    );
    value_case(
        &format!("{c}hybrid_q = {{ density = [0.01, 0.01, 1e6, 1e6, 1e6] }}\n"),
        "[0.01",
        "estimators.cascade.hybrid_q.density",
        "[0.01, 0.01, 1e6, 1e6, 1e6]",
        "an array of exactly 6 numbers",
    );
    value_case(
        &format!("{c}hybrid_q = {{ density = [0.01, 0.01, -1, 1e6, 1e6, 1e6] }}\n"),
        "-1",
        "estimators.cascade.hybrid_q.density[2]",
        "-1",
        "finite and >= 0",
    );
    let p0 = "[estimators.cascade.p0]\n";
    value_case(
        &format!("{p0}position_sigma_m = -1\n"),
        "-1",
        "estimators.cascade.p0.position_sigma_m",
        "-1",
        "finite and > 0 (m)",
    );
    value_case(
        &format!("{p0}heading_sigma_deg = 0\n"),
        "0\n",
        "estimators.cascade.p0.heading_sigma_deg",
        "0",
        "finite and > 0 (°)",
    );
    value_case(
        &format!("{p0}velocity_sigma_mps = 0\n"),
        "0\n",
        "estimators.cascade.p0.velocity_sigma_mps",
        "0",
        "finite and > 0 (m/s)",
    );
    value_case(
        &format!("{p0}yaw_rate_sigma_dps = -1\n"),
        "-1",
        "estimators.cascade.p0.yaw_rate_sigma_dps",
        "-1",
        "finite and > 0 (°/s)",
    );
    value_case(
        &format!("{p0}accel_sigma_mps2 = 0\n"),
        "0\n",
        "estimators.cascade.p0.accel_sigma_mps2",
        "0",
        "finite and > 0 (m/s²)",
    );
    value_case(
        &format!("{p0}yaw_accel_sigma_dps2 = 0\n"),
        "0\n",
        "estimators.cascade.p0.yaw_accel_sigma_dps2",
        "0",
        "finite and > 0 (°/s²)",
    );
}

#[test]
fn naive_ca_and_ins_ekf_parameter_rules() {
    let n = "[estimators.naive-ca]\n";
    value_case(
        &format!("{n}process_noise = {{ jerk_psd = [-1.0, 1.0, 1.0] }}\n"),
        "-1.0",
        "estimators.naive-ca.process_noise.jerk_psd[0]",
        "-1.0",
        "finite and >= 0",
    );
    value_case(
        "[estimators.naive-ca.gnss_gain]\ng_max = 0\n",
        "0\n",
        "estimators.naive-ca.gnss_gain.g_max",
        "0",
        "g_max >= 1 (inf allowed: rejected rows are dropped)",
    );
    value_case(
        &format!("{n}init_vel_sigma_mps = 0\n"),
        "0\n",
        "estimators.naive-ca.init_vel_sigma_mps",
        "0",
        "finite and > 0 (m/s)",
    );
    value_case(
        &format!("{n}init_yaw_accel_sigma_dps2 = -1\n"),
        "-1",
        "estimators.naive-ca.init_yaw_accel_sigma_dps2",
        "-1",
        "finite and > 0 (°/s²)",
    );
    value_case(
        &format!("{n}unknown_heading_sigma_deg = 0\n"),
        "0\n",
        "estimators.naive-ca.unknown_heading_sigma_deg",
        "0",
        "finite and > 0 (°)",
    );
    let e = "[estimators.ins-ekf]\n";
    for (key, value, allowed) in [
        ("init_vel_sigma_mps", "0", "finite and > 0 (m/s)"),
        ("unknown_heading_sigma_deg", "-1", "finite and > 0 (°)"),
        ("accel_bias_init_sigma_mps2", "0", "finite and > 0 (m/s²)"),
        ("gyro_bias_init_sigma_dps", "0", "finite and > 0 (°/s)"),
        (
            "accel_bias_rw_mps2_per_sqrt_s",
            "-1",
            "finite and >= 0 (m/s²/√s)",
        ),
        (
            "gyro_bias_rw_dps_per_sqrt_s",
            "-1",
            "finite and >= 0 (°/s/√s)",
        ),
    ] {
        value_case(
            &format!("{e}{key} = {value}\n"),
            &format!("{value}\n"),
            &format!("estimators.ins-ekf.{key}"),
            value,
            allowed,
        );
    }
}

/// The first stderr line for `body`, and the positions oracle.
fn serde_case(body: &str, at: &str, rest: &str) {
    let (msg, path, text, _dir) = check_error(body);
    let (line, col) = if at.is_empty() {
        (1, 1)
    } else {
        pos_of(&text, at)
    };
    assert_eq!(
        msg,
        format!("{}:{line}:{col}: {rest}", path.display()),
        "file:\n{text}"
    );
}

#[test]
fn unknown_keys_list_the_allowed_ones() {
    serde_case(
        "foo = 1\n",
        "foo",
        "unknown key `foo`; allowed keys here: name, description, vehicle, forcing, initial, sim, gnss, imu, metrics, estimators, replay",
    );
    serde_case(
        "[vehicle]\nmass = 3\n",
        "mass =",
        "unknown key `vehicle.mass`; did you mean `mass_kg`? allowed keys here: mass_kg, inertia_kgm2, damping_surge_nspm, damping_sway_nspm, damping_yaw_nmsprad, coriolis, force_noise",
    );
    serde_case(
        "[[forcing]]\nt_start_s = 0\nt_end_s = 1\nfz_n = 2\n",
        "fz_n",
        "unknown key `forcing[0].fz_n`; did you mean `fy_n`? allowed keys here: t_start_s, t_end_s, fx_n, fy_n, mz_nm",
    );
    serde_case(
        "[gps]\nrate_hz = 1\n",
        "gps",
        "unknown key `gps`; did you mean `gnss`? allowed keys here: name, description, vehicle, forcing, initial, sim, gnss, imu, metrics, estimators, replay",
    );
    serde_case(
        "[gnss.outliers]\nprobability = 0.1\nmagnitude_m = 1\nradius_m = 3\n",
        "radius_m",
        "unknown key `gnss.outliers.radius_m`; allowed keys here: probability, magnitude_m",
    );
    serde_case(
        "[estimators.ekf]\nq = 1\n",
        "ekf",
        "unknown key `estimators.ekf`; allowed keys here: run, cascade, naive-ca, ins-ekf, external, es-ins",
    );
    serde_case(
        "[estimators.cascade]\nbta = 1.35\n",
        "bta",
        "unknown key `estimators.cascade.bta`; did you mean `beta`? allowed keys here: gnss_gain, imu_gain, psi_ref, n, beta, trapezoid_frame, combination, body_model, body_frame, velocity_gain, hybrid_twist_variance, hybrid_model, rate, body_q, hybrid_q, p0, update_path, gate",
    );
}

#[test]
fn wrong_types_say_what_is_expected() {
    serde_case(
        "[vehicle]\nmass_kg = \"heavy\"\n",
        "\"heavy\"",
        "vehicle.mass_kg = \"heavy\": wrong type: expected a number",
    );
    serde_case(
        "[vehicle]\ncoriolis = 1\n",
        "1\n",
        "vehicle.coriolis = 1: wrong type: expected true or false",
    );
    serde_case(
        "[estimators.cascade]\nn = 2.5\n",
        "2.5",
        "estimators.cascade.n = 2.5: wrong type: expected a non-negative integer (at most 4294967295)",
    );
    serde_case(
        "[estimators]\nrun = \"cascade\"\n",
        "\"cascade\"",
        "estimators.run = \"cascade\": wrong type: expected an array",
    );
    serde_case(
        "vehicle = 3\n",
        "3\n",
        "vehicle = 3: wrong type: expected a table",
    );
    serde_case(
        "[estimators.cascade.p0]\nposition_sigma_m = \"gnss\"\n",
        "\"gnss\"",
        "estimators.cascade.p0.position_sigma_m = \"gnss\": wrong type: expected a number > 0 or \"sensor\"",
    );
    serde_case(
        "[estimators.cascade.gnss_gain]\ng_max = \"infinite\"\n",
        "\"infinite\"",
        "estimators.cascade.gnss_gain.g_max = \"infinite\": wrong type: expected a number >= 1 or \"inf\"",
    );
}

#[test]
fn unknown_variants_list_the_allowed_values() {
    serde_case(
        "[estimators.cascade]\ncombination = \"average\"\n",
        "\"average\"",
        "estimators.cascade.combination = \"average\": must be one of mean, inverse_variance",
    );
    serde_case(
        "[estimators.cascade]\npsi_ref = \"gnss\"\n",
        "\"gnss\"",
        "estimators.cascade.psi_ref = \"gnss\": must be one of imu_at_previous_fix, body_filter_estimate, midpoint",
    );
    serde_case(
        "[estimators.cascade.gnss_gain]\nkind = \"slide\"\n",
        "\"slide\"",
        "estimators.cascade.gnss_gain.kind = \"slide\": must be one of sliding, binary, none",
    );
    serde_case(
        "[estimators.ins-ekf]\nbias_states = \"gyro\"\n",
        "\"gyro\"",
        "estimators.ins-ekf.bias_states = \"gyro\": must be one of none, accel_and_gyro",
    );
}

#[test]
fn missing_required_keys_are_named() {
    // The whole document lacks `name`: position 1:1.
    let dir = tempdir();
    let path = dir.path().join("noname.toml");
    std::fs::write(&path, "description = \"x\"\n").unwrap();
    let r = vdbench(["check".as_ref(), path.as_os_str()]);
    assert_eq!(
        assert_fails(&r, 2).lines().next().unwrap(),
        format!(
            "error: {}:1:1: name: required key is missing",
            path.display()
        )
    );
    serde_case(
        "[[forcing]]\nt_start_s = 0\n",
        "[[forcing]]",
        "forcing[0].t_end_s: required key is missing",
    );
    serde_case(
        "[gnss.gauss_markov]\nsigma_m = 1\n",
        "[gnss.gauss_markov]",
        "gnss.gauss_markov.tau_s: required key is missing",
    );
    serde_case(
        "[gnss.outliers]\nprobability = 0.1\n",
        "[gnss.outliers]",
        "gnss.outliers.magnitude_m: required key is missing",
    );
    serde_case(
        "[[gnss.outages]]\nt_end_s = 1\n",
        "[[gnss.outages]]",
        "gnss.outages[0].t_start_s: required key is missing",
    );
}

#[test]
fn syntax_errors_are_positioned() {
    let (msg, path, _, _dir) = check_error("[vehicle\nmass_kg = 1\n");
    assert!(
        msg.starts_with(&format!("{}:2:9: TOML syntax error: ", path.display())),
        "{msg}"
    );
    let (msg, path, _, _dir) = check_error("[vehicle]\nmass_kg = 1\nmass_kg = 2\n");
    assert!(
        msg.starts_with(&format!("{}:4:1: TOML syntax error: ", path.display())),
        "{msg}"
    );
    assert!(msg.contains("duplicate key"), "{msg}");
}

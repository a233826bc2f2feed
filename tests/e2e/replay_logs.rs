//! `vdbench replay` on logs other than the shared drive: a simulated run
//! turned into the documented CSV format (Format 1) at 20 Hz (the rate
//! `vdbench run` writes) and decimated to 10 Hz, and a quiet but moving
//! window refused as static.

use std::fmt::Write as _;
use std::path::Path;

use crate::common::{assert_fails, assert_ok, read, straight_seed1, tempdir, vdbench, Run};

/// Rows of a CSV file as numbers, the header dropped.
fn rows(path: &Path) -> Vec<Vec<f64>> {
    read(path)
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect()
}

/// The converter: `vdbench run` output → a Format 1 log in `out`.
///
/// * imu.csv — the simulated IMU (`t_s,psi_rad,r_radps,ax_mps2,ay_mps2`),
///   every `imu_every`-th row, as `t_s,ax_mps2,ay_mps2,r_radps,psi_rad`;
/// * gnss.csv — the *true* track at 10 Hz with its velocity, as an RTK
///   receiver would log it (replay degrades it to the 1 Hz, 2.5 m receiver);
/// * reference.csv — the true track at every truth sample, with ψ.
pub fn format1_from_run(run: &Path, out: &Path, imu_every: usize) {
    let truth = rows(&run.join("truth.csv")); // t,x,y,psi,u,v,r,ax,ay
    let imu = rows(&run.join("imu.csv")); // t,psi,r,ax,ay
    let vel = |t: &[f64]| {
        let (s, c) = t[3].sin_cos();
        [c * t[4] - s * t[5], s * t[4] + c * t[5]]
    };
    let mut i = String::from("t_s,ax_mps2,ay_mps2,r_radps,psi_rad\n");
    for r in imu.iter().step_by(imu_every) {
        writeln!(i, "{},{},{},{},{}", r[0], r[3], r[4], r[2], r[1]).unwrap();
    }
    let mut g = String::from("t_s,x_m,y_m,ve_mps,vn_mps\n");
    let mut refe = String::from("t_s,x_m,y_m,psi_rad,ve_mps,vn_mps\n");
    for (k, t) in truth.iter().enumerate() {
        let v = vel(t);
        if k % 2 == 0 {
            writeln!(g, "{},{},{},{},{}", t[0], t[1], t[2], v[0], v[1]).unwrap();
        }
        writeln!(
            refe,
            "{},{},{},{},{},{}",
            t[0], t[1], t[2], t[3], v[0], v[1]
        )
        .unwrap();
    }
    std::fs::create_dir_all(out).unwrap();
    std::fs::write(out.join("imu.csv"), i).unwrap();
    std::fs::write(out.join("gnss.csv"), g).unwrap();
    std::fs::write(out.join("reference.csv"), refe).unwrap();
}

fn replay(log: &Path, extra: &[&str]) -> Run {
    let out = log.join("out");
    let mut args: Vec<std::ffi::OsString> = vec!["replay".into(), log.into()];
    args.extend(extra.iter().map(Into::into));
    args.extend(["--out".into(), out.into()]);
    vdbench(args)
}

fn metric(log: &Path, estimator: &str, key: &str) -> f64 {
    let v: serde_json::Value =
        serde_json::from_str(&read(&log.join("out").join("metrics.json"))).unwrap();
    let m = &v["estimators"][estimator][key];
    m.as_f64()
        .unwrap_or_else(|| panic!("metrics.json has no {estimator}.{key}: {v}"))
}

#[test]
fn simulated_logs_at_20_and_10_hz_replay_at_their_own_rate() {
    let dir = tempdir();
    for (hz, every) in [(20.0, 1), (10.0, 2)] {
        let log = dir.path().join(format!("straight-{hz}hz"));
        format1_from_run(straight_seed1(), &log, every);
        // A straight drive never turns: its mount yaw cannot be aligned in
        // motion, so the user states it (the simulator's IMU is in body axes).
        // Its GNSS is the truth itself: `--gnss degrade` makes the receiver.
        let r = replay(
            &log,
            &[
                "--estimators",
                "ins-ekf",
                "--seed",
                "1",
                "--mount-yaw",
                "fixed",
                "--gnss",
                "degrade",
            ],
        );
        let stdout = assert_ok(&r);
        println!("{stdout}");
        assert!(
            stdout.contains(&format!("IMU at its native rate {hz:.2} Hz")),
            "{stdout}"
        );
        // It starts accelerating: no static window, initialised in motion.
        assert!(stdout.contains("init auto: in motion"), "{stdout}");
        // One estimate per IMU sample from the time the front end says the
        // estimators start (causal: after the alignment they need).
        let start_s: f64 = stdout
            .split("estimators start at ")
            .nth(1)
            .and_then(|t| t.split(' ').next())
            .and_then(|t| t.parse().ok())
            .unwrap_or_else(|| panic!("no start time in {stdout}"));
        let n_imu = read(&log.join("imu.csv")).lines().count() - 1;
        let n_est = read(&log.join("out/estimates/ins-ekf.csv")).lines().count() - 1;
        let waited = (start_s * hz).round() as usize;
        assert!(
            n_est + waited + 2 * every >= n_imu && n_est + waited <= n_imu + 1,
            "{n_est} of {n_imu}, start {start_s} s"
        );
        // The filter fuses 2.5 m fixes with the IMU: it must beat them.
        let gnss = {
            let v: serde_json::Value =
                serde_json::from_str(&read(&log.join("out/metrics.json"))).unwrap();
            v["gnss_rmse_m"].as_f64().unwrap()
        };
        let pos = metric(&log, "ins-ekf", "pos_rmse_m");
        println!("{hz} Hz: ins-ekf position RMSE {pos:.3} m, raw GNSS {gnss:.3} m");
        assert!(pos.is_finite() && pos < gnss, "{pos} vs {gnss}");
    }
}

#[test]
fn a_moving_window_is_refused_as_static() {
    let dir = tempdir();
    let log = dir.path().join("straight");
    format1_from_run(straight_seed1(), &log, 1);
    // Thresholds loose enough that the noisy simulated IMU looks "quiet":
    // only the GNSS speed can refuse the window.
    let r = replay(
        &log,
        &[
            "--init",
            "static",
            "--static-max-accel-std",
            "5",
            "--static-max-gyro-std",
            "5",
            "--estimators",
            "ins-ekf",
        ],
    );
    let stderr = assert_fails(&r, 2);
    assert!(
        stderr.contains("static window 0.00–4.95 s is not static: the GNSS speed there is"),
        "{stderr}"
    );
    assert!(
        stderr.contains("--static-max-speed 0.5 m/s") && stderr.contains("--init moving"),
        "{stderr}"
    );
    // A bad flag value names the flag.
    let r = replay(&log, &["--imu-rate", "fast"]);
    let stderr = assert_fails(&r, 2);
    assert!(
        stderr.contains("--imu-rate") && stderr.contains("native"),
        "{stderr}"
    );
    // More than the log's rate names the option and the rate, no Rust type.
    let r = replay(&log, &["--imu-rate", "50", "--estimators", "ins-ekf"]);
    let stderr = assert_fails(&r, 2);
    assert!(
        stderr.contains("`imu_rate` = 50") && stderr.contains("20.00 Hz"),
        "{stderr}"
    );
    assert!(!stderr.contains("ImuRate"), "{stderr}");
}

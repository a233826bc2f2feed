//! Logs that start in motion, and logs at low IMU rates: the synthetic drive
//! of `synthetic_drive.rs` cut to start while it accelerates or turns, and
//! decimated to 10 Hz.

use std::fs;
use std::path::Path;

use approx::assert_abs_diff_eq;
use vdbench_replay::{
    load_drive, AlignParams, FrontEndOptions, HeadingSource, ImuRate, InitMode, InitUsed, MountYaw,
    ReplayData, ReplayError,
};

use crate::synthetic_drive::{load_oracle, write_drive, Drive, PITCH, ROLL, T_IMU0};

/// The mount as stated (the IMU's axes are the vehicle's): no yaw fitted.
fn fixed() -> MountYaw {
    MountYaw::Fixed(AlignParams::default())
}

/// Keeps, in every CSV of the drive, the data rows with `t_s ≥ t_from` and
/// (IMU only) every `imu_every`-th of them.
fn cut(d: &Drive, t_from: f64, imu_every: usize) {
    for name in ["gnss.csv", "imu.csv", "reference.csv"] {
        let p = d.dir.path().join(name);
        let text = fs::read_to_string(&p).unwrap();
        let mut out = String::new();
        let mut k = 0usize;
        for line in text.lines() {
            let t = line.split(',').next().and_then(|c| c.parse::<f64>().ok());
            match t {
                None => out.push_str(line),
                Some(t) if t < t_from - 1e-9 => continue,
                Some(_) => {
                    k += 1;
                    if name == "imu.csv" && (k - 1) % imu_every != 0 {
                        continue;
                    }
                    out.push_str(line);
                }
            }
            out.push('\n');
        }
        fs::write(&p, out).unwrap();
    }
}

fn opts(init: InitMode, mount_yaw: MountYaw) -> FrontEndOptions {
    FrontEndOptions {
        init,
        mount_yaw,
        heading: HeadingSource::None,
        ..FrontEndOptions::default()
    }
}

/// The front end only (these tests score nothing).
fn load(path: &Path, o: &FrontEndOptions) -> Result<ReplayData, ReplayError> {
    load_drive(path, o).map(|(data, _)| data)
}

#[test]
fn a_quiet_but_moving_window_is_refused_as_static() {
    // From 116 s the drive circles steadily at 5 m/s: the noise-free IMU is
    // perfectly quiet (constant centripetal force and yaw rate), so only the
    // GNSS can tell the window is not static.
    let d = write_drive(0.0);
    cut(&d, 116.0, 1);
    let err = load(d.dir.path(), &opts(InitMode::Static, fixed())).unwrap_err();
    let msg = err.to_string();
    println!("{msg}");
    match err {
        ReplayError::StaticWindowMoving {
            t_start_s,
            speed_mps,
            max_speed_mps,
            ..
        } => {
            assert_abs_diff_eq!(t_start_s, 0.0, epsilon = 1e-9);
            // Speed from a line fit of 4 Hz positions on a 0.1 rad/s circle:
            // the chord of the 5 s arc, 5 m/s · sinc-shortened by < 0.2 %.
            assert!((speed_mps - 5.0).abs() < 0.05, "{speed_mps}");
            assert_eq!(max_speed_mps, 0.5);
        }
        other => panic!("{other:?}"),
    }
    assert!(
        msg.contains("--static-max-speed") && msg.contains("--init moving"),
        "{msg}"
    );
    // Raising the threshold is the override the message names.
    let mut o = opts(InitMode::Static, fixed());
    o.static_detect.max_gnss_speed_mps = 6.0;
    assert_eq!(load(d.dir.path(), &o).unwrap().init.used, InitUsed::Static);
    // Auto falls back to the in-motion initialisation, and says why.
    let auto = load(d.dir.path(), &opts(InitMode::Auto, fixed())).unwrap();
    assert_eq!(auto.init.used, InitUsed::MovingGnss);
    assert!(auto
        .notes
        .iter()
        .any(|n| n.contains("init auto: in motion")));
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Yaw {
    /// Stated (0), [`MountYaw::Fixed`].
    Fixed,
    /// ORACLE: fitted to the reference over the whole log.
    Oracle,
}

#[test]
fn in_motion_initialisation_recovers_roll_and_pitch() {
    // Cut while accelerating at 1 m/s² (112 s) and while circling (116 s,
    // 0.5 m/s² centripetal): f̄ alone would be off by 5.8° and 2.9°. With
    // the mount yaw fitted, levelling and yaw are found together, which
    // needs the body acceleration to change direction over the log (the
    // 112 s cut: straight, then the circle). From 116 s the log is one
    // steady circle, whose constant body force a tilt error and a yaw can
    // trade off exactly: no front end can separate them, so that case is
    // only run with the yaw known. The fitted yaw here is the ORACLE's
    // (fitted to the reference over the whole log, the behaviour before
    // issue 22); the default alignment is tested below.
    //
    // Measured with the 10 s window of line-fit GNSS velocities
    // (`gnss_kinematics_lsq`, its acceleration the mean between the outer
    // thirds' mean fix times and the force averaged over that same span):
    // roll/pitch 0.18°/0.02° off at 112 s, 0.10°/0.00° at 116 s, and with
    // the oracle's yaw 0.15°/0.11° off, α 0.30° off. Every case is printed
    // before any is asserted.
    let mut cases = Vec::new();
    for (t_from, yaw) in [
        (112.0, Yaw::Fixed),
        (116.0, Yaw::Fixed),
        (112.0, Yaw::Oracle),
    ] {
        let alpha = if yaw == Yaw::Fixed { 0.0 } else { 2.5 };
        let d = write_drive(alpha);
        cut(&d, t_from, 1);
        let data = match yaw {
            Yaw::Fixed => load(d.dir.path(), &opts(InitMode::Moving, fixed())).unwrap(),
            Yaw::Oracle => load_oracle(
                d.dir.path(),
                &opts(
                    InitMode::Moving,
                    MountYaw::OracleFitToReference { min_speed_mps: 2.0 },
                ),
            ),
        };
        let i = data.init;
        println!(
            "cut at {t_from} s, mount yaw {yaw:?}: roll {:.4}°, pitch {:.4}° (true {:.4}°, {:.4}°), α {:.3}° (true {:.3}°), start {:.2} s",
            i.roll_rad.to_degrees(),
            i.pitch_rad.to_degrees(),
            ROLL.to_degrees(),
            PITCH.to_degrees(),
            data.report.mount_yaw_rad.to_degrees(),
            alpha.to_degrees(),
            data.estimates_start_s,
        );
        cases.push((t_from, yaw, alpha, data));
    }
    for (t_from, yaw, alpha, data) in cases {
        let i = data.init;
        assert_eq!(i.used, InitUsed::MovingGnss);
        assert!(
            (i.roll_rad - ROLL).abs().to_degrees() < 0.5,
            "cut at {t_from} s, {yaw:?}: roll"
        );
        assert!(
            (i.pitch_rad - PITCH).abs().to_degrees() < 0.5,
            "cut at {t_from} s, {yaw:?}: pitch"
        );
        if yaw == Yaw::Oracle {
            let e = vdbench_types::wrap_angle(data.report.mount_yaw_rad - alpha).to_degrees();
            // Measured 142.10° against 143.24° (levelled in motion,
            // fitted over the straight and the circle).
            assert!(e.abs() < 1.5, "α off by {e}°");
        }
        // In motion: no gyro bias removed, the course as heading.
        assert_eq!(data.report.gyro_bias_radps, [0.0; 3]);
        assert!(i.psi_rad.is_finite());
        assert!(data.report.static_window_s.is_none());
        assert_abs_diff_eq!(data.t0_s, t_from, epsilon = 1e-9);
    }
}

#[test]
fn in_motion_initialisation_with_the_mount_aligned_from_the_gnss() {
    // The default mount (no reference): levelling in motion and the
    // alignment iterated together. The alignment reads epochs from 6 s
    // after the initialisation window (10 s by default) on, so it needs the
    // acceleration to change direction there; and a steady circle has no
    // excitation about its mean (under 0.1 m/s² RMS the yaw is not even
    // fitted, so the best σ is infinite). Cut at 112 s its first epoch is
    // at 128 s (windows back to 122 s): only the steady circle, and it
    // refuses, as it must (a tilt and a yaw trade off on a circle). Measured
    // 105 epochs (137 with the 2 s window before, best σ then 20.9°).
    let alpha = 2.5;
    let d = write_drive(alpha);
    cut(&d, 112.0, 1);
    let aligned = opts(InitMode::Moving, MountYaw::Auto(AlignParams::default()));
    match load(d.dir.path(), &aligned) {
        Err(ReplayError::AlignmentFailed {
            epochs,
            best_sigma_deg,
            ..
        }) => {
            println!("cut at 112 s: refused, {epochs} epochs, best σ {best_sigma_deg}°");
            assert_eq!(epochs, 105);
            assert!(best_sigma_deg.is_infinite(), "{best_sigma_deg}");
        }
        other => panic!("{:?}", other.map(|d| d.report.alignment)),
    }
    // Cut at 108 s, 2 s before the start: with the 2 s window it used to
    // align (its epochs saw the end of the straight acceleration; α 0.88°
    // off, σ 8.59°, by 16.25 s). With the 10 s window the first epoch is
    // at 124 s (windows back to 118 s), on the steady circle again, so it
    // refuses the same way (measured 121 epochs). No cut of this drive
    // leaves a speed change after a 10 s window: the in-motion levelling
    // with the aligned mount is tested on the real drive
    // (real_drive::the_drive_cut_in_motion_at_10_hz).
    let d = write_drive(alpha);
    cut(&d, 108.0, 1);
    match load(d.dir.path(), &aligned) {
        Err(ReplayError::AlignmentFailed {
            epochs,
            best_sigma_deg,
            ..
        }) => {
            println!("cut at 108 s: refused, {epochs} epochs, best σ {best_sigma_deg}°");
            assert_eq!(epochs, 121);
            assert!(best_sigma_deg.is_infinite(), "{best_sigma_deg}");
        }
        other => panic!("{:?}", other.map(|d| d.report.alignment)),
    }
}

#[test]
fn an_ahrs_attitude_levels_a_moving_log() {
    // roll_rad / pitch_rad columns take precedence over f̄ − ā in motion.
    let d = write_drive(0.0);
    cut(&d, 112.0, 1);
    let p = d.dir.path().join("imu.csv");
    let text = fs::read_to_string(&p).unwrap();
    let mut out = String::new();
    for (k, line) in text.lines().enumerate() {
        if k == 0 {
            out.push_str(&format!("{line},roll_rad,pitch_rad\n"));
        } else {
            out.push_str(&format!("{line},0.01,-0.02\n"));
        }
    }
    fs::write(&p, out).unwrap();
    let data = load(d.dir.path(), &opts(InitMode::Moving, fixed())).unwrap();
    assert_eq!(data.init.used, InitUsed::MovingAhrs);
    assert_abs_diff_eq!(data.init.roll_rad, 0.01, epsilon = 1e-12);
    assert_abs_diff_eq!(data.init.pitch_rad, -0.02, epsilon = 1e-12);
}

#[test]
fn a_10_hz_log_runs_at_its_own_rate() {
    let d = write_drive(0.0);
    cut(&d, T_IMU0, 10);
    let data = load(d.dir.path(), &FrontEndOptions::default()).unwrap();
    assert_abs_diff_eq!(data.report.imu_native_rate_hz, 10.0, epsilon = 1e-6);
    assert_eq!(data.report.imu_rate_hz, data.report.imu_native_rate_hz);
    // The whole front-end stream is on the 10 Hz grid from t0; the
    // estimators get it from the end of the alignment on.
    let all: Vec<_> = data.imu_before_start.iter().chain(&data.imu).collect();
    for (k, s) in all.iter().enumerate() {
        assert_abs_diff_eq!(s.t_s, k as f64 / 10.0, epsilon = 1e-9);
    }
    assert!(data.report.alignment.is_some());
    assert!(data.imu[0].t_s >= data.estimates_start_s);
    // The standing start is found at 10 Hz too.
    assert_eq!(data.init.used, InitUsed::Static);
    assert_abs_diff_eq!(data.init.roll_rad, ROLL, epsilon = 1e-9);
    // Asking for more than the log has names the option, not a type.
    let o = FrontEndOptions {
        imu_rate: ImuRate::BlockAverage { rate_hz: 20.0 },
        ..FrontEndOptions::default()
    };
    let msg = load(d.dir.path(), &o).unwrap_err().to_string();
    assert!(
        msg.contains("`imu_rate` = 20") && msg.contains("`native`"),
        "{msg}"
    );
    assert!(!msg.contains("ImuRate"), "{msg}");
    // The native rate asked for by number runs natively.
    let o = FrontEndOptions {
        imu_rate: ImuRate::BlockAverage { rate_hz: 10.0 },
        ..FrontEndOptions::default()
    };
    let by_number = load(d.dir.path(), &o).unwrap();
    assert_eq!(by_number.imu.len(), data.imu.len());
    assert_eq!(
        by_number.imu_before_start.len(),
        data.imu_before_start.len()
    );
}

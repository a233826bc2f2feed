//! `vdbench replay --gnss-file` (the robot's own receiver log as the GNSS,
//! as recorded) and `--imu-yaml` (the IMU's measured noise for es-ins), on
//! the shared walk and drive.

use crate::common::*;
use std::path::{Path, PathBuf};

fn walk_dir() -> PathBuf {
    let p = root().join("../shared/data/rtklibexplorer_walk_0827");
    assert!(
        p.join("gnss_1730.ubx").is_file(),
        "walk missing at {}",
        p.display()
    );
    p
}

/// `vdbench replay DRIVE FLAG FILE` with es-ins on a wheeled vehicle, out
/// to `out`.
fn replay_es_ins_wheeled(drive: &Path, flag: &str, file: &Path, out: &Path) -> Run {
    vdbench([
        "replay".as_ref(),
        drive.as_os_str(),
        flag.as_ref(),
        file.as_os_str(),
        "--estimators".as_ref(),
        "es-ins".as_ref(),
        "--vehicle".as_ref(),
        "wheeled".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ])
}

#[test]
fn the_walk_replays_with_its_receivers_nav_pvt_as_the_gnss() {
    let tmp = tempdir();
    let out = tmp.path().join("walk");
    let ubx = walk_dir().join("gnss_1730.ubx");
    let r = vdbench([
        "replay".as_ref(),
        walk_dir().as_os_str(),
        "--gnss-file".as_ref(),
        ubx.as_os_str(),
        "--estimators".as_ref(),
        "es-ins,ins-ekf".as_ref(),
        "--vehicle".as_ref(),
        "free".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    let stdout = assert_ok(&r);
    // The receiver's own solution, nothing added; the .pos is the reference.
    assert!(stdout.contains("GNSS: as recorded"), "{stdout}");
    assert!(
        stdout.contains("GNSS replaced by the receiver's own fixes"),
        "{stdout}"
    );
    assert!(stdout.contains("536 fixes, as recorded"), "{stdout}");
    let m: serde_json::Value = serde_json::from_str(&read(&out.join("metrics.json"))).unwrap();
    // NAV-PVT is the receiver's RTK solution, the .pos the same solution
    // written out (the readers' tests): the raw GNSS error is millimetres.
    let gnss = m["gnss_rmse_m"].as_f64().unwrap();
    assert!(gnss < 0.01, "raw GNSS RMSE {gnss} m");
    // Every estimator ran on those fixes (es-ins's error here, 1.34 m on
    // 1 mm fixes, is a finding of issue 22's note: its χ² gate rejects the
    // cm-level fixes of a handheld unit and resets after 5 s).
    for name in ["es-ins", "ins-ekf"] {
        let p = m["estimators"][name]["pos_rmse_m"].as_f64().unwrap();
        assert!(p.is_finite() && p > gnss, "{name}: {p} m");
    }
}

#[test]
fn a_bad_receiver_file_is_a_clear_error() {
    let tmp = tempdir();
    let bad = tmp.path().join("rx.nmea");
    std::fs::write(&bad, "$GPGGA,not,a,sentence*00\n").unwrap();
    let r = vdbench([
        "replay".as_ref(),
        walk_dir().as_os_str(),
        "--gnss-file".as_ref(),
        bad.as_os_str(),
        "--out".as_ref(),
        tmp.path().join("o").as_os_str(),
    ]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(r.stderr.contains("--gnss-file"), "{}", r.stderr);
    assert!(r.stderr.contains("rx.nmea"), "{}", r.stderr);
}

#[test]
fn an_allan_imu_yaml_sets_es_ins_noise() {
    let tmp = tempdir();
    let drive = root().join("../shared/data/rtklibexplorer_drive_0708");
    let allan_out = tmp.path().join("allan");
    assert_ok(&vdbench([
        "allan".as_ref(),
        drive.as_os_str(),
        "--start".as_ref(),
        "0".as_ref(),
        "--end".as_ref(),
        "30".as_ref(),
        "--out".as_ref(),
        allan_out.as_os_str(),
    ]));
    let yaml = allan_out.join("imu.yaml");
    let r = replay_es_ins_wheeled(&drive, "--imu-yaml", &yaml, &tmp.path().join("r"));
    let stdout = assert_ok(&r);
    assert!(stdout.contains("es-ins IMU noise from"), "{stdout}");
    assert!(stdout.contains("imu.yaml"), "{stdout}");
}

#[test]
fn a_calibration_file_states_the_mount() {
    let tmp = tempdir();
    let drive = root().join("../shared/data/rtklibexplorer_drive_0708");
    let cal = tmp.path().join("calibration.toml");
    // The drive's IMU faces backwards (the in-motion alignment finds it).
    std::fs::write(&cal, "imu_mount_rpy_deg = [0.0, 0.0, 180.0]\n").unwrap();
    let r = replay_es_ins_wheeled(&drive, "--calibration", &cal, &tmp.path().join("r"));
    let stdout = assert_ok(&r);
    assert!(stdout.contains("calibration: "), "{stdout}");
    assert!(
        stdout.contains("mount yaw fixed by the user's axes/mount"),
        "{stdout}"
    );
    let m: serde_json::Value =
        serde_json::from_str(&read(&tmp.path().join("r/metrics.json"))).unwrap();
    let (dr, gnss) = (
        m["estimators"]["es-ins"]["dr_rmse_m"].as_f64().unwrap(),
        m["gnss_rmse_m"].as_f64().unwrap(),
    );
    // Stated backwards, es-ins beats the fixes it fuses.
    assert!(dr < gnss, "{dr} vs {gnss}");
    // A key no estimator uses is refused, naming the file and the key.
    std::fs::write(&cal, "lever_arm_m = [0.3, 0.0, 0.0]\n").unwrap();
    let r = vdbench([
        "replay".as_ref(),
        drive.as_os_str(),
        "--calibration".as_ref(),
        cal.as_os_str(),
        "--out".as_ref(),
        tmp.path().join("r2").as_os_str(),
    ]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(
        r.stderr.contains("calibration.toml") && r.stderr.contains("lever_arm_m"),
        "{}",
        r.stderr
    );
}

//! `es-ins` through the real binary (issue 10): the shared drive's first
//! 200 s, wheeled, one seed — short, with margins around the issue's
//! targets (the 100-seed figures are in results/REAL_DATA.md).

use crate::common::*;
use std::path::PathBuf;

fn drive_dir() -> PathBuf {
    let p = root().join("../shared/data/rtklibexplorer_drive_0708");
    assert!(
        p.join("gnss_1934_sf.pos").is_file(),
        "real-drive data set missing: {}",
        p.display()
    );
    p
}

fn metric(m: &serde_json::Value, est: &str, key: &str) -> f64 {
    m["estimators"][est][key]
        .as_f64()
        .unwrap_or_else(|| panic!("{est}.{key} is not a number"))
}

#[test]
fn es_ins_wheeled_beats_the_gnss_it_fuses_and_knows_its_error() {
    let dir = tempdir();
    let out = dir.path().join("r");
    let r = vdbench([
        "replay".into(),
        drive_dir().into_os_string(),
        "--max-duration".into(),
        "200".into(),
        "--estimators".into(),
        "es-ins,es-ins-no3d".into(),
        "--vehicle".into(),
        "wheeled".into(),
        "--out".into(),
        out.clone().into_os_string(),
    ]);
    let stdout = assert_ok(&r);
    println!("{stdout}");
    let m: serde_json::Value =
        serde_json::from_str(&read(&out.join("metrics.json"))).expect("metrics.json");
    let gnss = m["gnss_rmse_m"].as_f64().expect("gnss_rmse_m");
    let dr = metric(&m, "es-ins", "dr_rmse_m");
    let nees = metric(&m, "es-ins", "nees_pos");
    let vel = metric(&m, "es-ins", "vel_rmse_mps");
    // Measured on this run (seed 1, 200 s; 2026-12-22): DR 2.141 m on
    // 3.754 m of raw GNSS (0.570 ×), NEES 1.886, velocity 0.602 m/s. A 10 %
    // regression of any of them fails (issue 25); the 100-seed targets on
    // the whole drive are in results/REAL_DATA.md.
    assert!(dr < 0.627 * gnss, "es-ins DR {dr} m vs raw GNSS {gnss} m");
    assert!((1.70..2.07).contains(&nees), "es-ins position NEES {nees}");
    assert!(vel < 0.662, "es-ins velocity RMSE {vel} m/s");
    // The level ablation (the planar model on the levelled channels) is
    // what 3D attitude is for: it loses on this hilly start.
    let dr_level = metric(&m, "es-ins-no3d", "dr_rmse_m");
    assert!(dr_level > dr, "no3d {dr_level} m vs 3D {dr} m");
}

#[test]
fn bad_outliers_and_vehicle_values_exit_2_naming_the_flag() {
    let r = vdbench([
        "replay".into(),
        drive_dir().into_os_string(),
        "--outliers".into(),
        "1.5,30".into(),
    ]);
    assert!(assert_fails(&r, 2).contains("--outliers FRACTION"));
    let r = vdbench([
        "replay".into(),
        drive_dir().into_os_string(),
        "--vehicle".into(),
        "boat".into(),
    ]);
    assert!(assert_fails(&r, 2).contains("wheeled"));
    let r = vdbench(["replay", "--help"]);
    let help = assert_ok(&r);
    for needle in [
        "--vehicle",
        "--outliers",
        "--cut-start",
        "--imu-every",
        "-nogate",
    ] {
        assert!(help.contains(needle), "--help lacks {needle}");
    }
}

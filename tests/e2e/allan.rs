//! `vdbench allan`: IMU noise from the real drive's standstill (the shared
//! rtklibexplorer drive_0708: the car idles for its first ≈35 s), its files,
//! and bad windows.

use crate::common::*;
use std::path::PathBuf;

/// The shared real-drive directory: `<repo>/../shared/data/rtklibexplorer_drive_0708`.
fn drive_dir() -> PathBuf {
    let p = root().join("../shared/data/rtklibexplorer_drive_0708");
    assert!(
        p.join("imu_1934.csv.tag").is_file(),
        "real-drive data set missing: expected {} with imu_1934.csv and imu_1934.csv.tag",
        p.display()
    );
    p
}

/// The number after `key` on the line of `axis` … (`ax  white noise N      8.2e-3 …`).
fn white_noise(stdout: &str, axis: &str) -> f64 {
    let line = stdout
        .lines()
        .find(|l| l.starts_with(&format!("{axis:<3} white noise N")))
        .unwrap_or_else(|| panic!("no white-noise line for {axis}:\n{stdout}"));
    let value = line
        .split_whitespace()
        .find_map(|w| w.parse::<f64>().ok())
        .unwrap_or_else(|| panic!("no number in {line:?}"));
    assert!(value.is_finite() && value > 0.0, "{line}");
    value
}

#[test]
fn the_drives_standstill_gives_white_noise_densities_and_a_kalibr_yaml() {
    let out = tempdir();
    let r = vdbench([
        "allan".as_ref(),
        drive_dir().as_os_str(),
        "--start".as_ref(),
        "0".as_ref(),
        "--end".as_ref(),
        "30".as_ref(),
        "--out".as_ref(),
        out.path().as_os_str(),
    ]);
    let stdout = assert_ok(&r);
    assert!(
        stdout.contains("τ0 = 0.01000 s, the median sample interval"),
        "{stdout}"
    );
    assert!(
        stdout.contains("samples taken as uniform, not resampled"),
        "{stdout}"
    );
    // The raw capture's stale re-reads are dropped, as the replay front end does.
    assert!(
        stdout.contains("identical to the previous row (a raw capture"),
        "{stdout}"
    );
    // Idle vibration of a ~100 Hz consumer IMU: 1e-4–1e-1 m/s²/√Hz, 1e-6–1e-2 rad/s/√Hz.
    for axis in ["ax", "ay", "az"] {
        let n = white_noise(stdout, axis);
        assert!((1e-4..1e-1).contains(&n), "{axis}: {n}");
    }
    for axis in ["gx", "gy", "gz"] {
        let n = white_noise(stdout, axis);
        assert!((1e-6..1e-2).contains(&n), "{axis}: {n}");
    }
    assert!(stdout.contains("°/√h"), "{stdout}");
    // 30 s of data cannot show a rate random walk: said, not invented.
    assert!(
        stdout.contains("slope not reached within the window"),
        "{stdout}"
    );

    let csv = read(&out.path().join("allan.csv"));
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("tau_s,m,ax_mps2,ay_mps2,az_mps2,gx_radps,gy_radps,gz_radps")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() >= 20, "{csv}");
    assert!(
        (rows[0][0] - 0.01).abs() < 1e-4 && rows[0][1] == 1.0,
        "{csv}"
    );
    assert!(rows.windows(2).all(|w| w[1][0] > w[0][0]), "τ increases");
    assert!(rows.iter().flatten().all(|v| v.is_finite() && *v > 0.0));
    for f in ["allan.png", "allan.svg"] {
        let len = std::fs::metadata(out.path().join(f)).map_or(0, |m| m.len());
        assert!(len > 1000, "{f}: {len} bytes");
    }

    let yaml_path = out.path().join("imu.yaml");
    let yaml = read(&yaml_path);
    assert!(yaml.contains("# vdbench allan "), "{yaml}");
    assert!(yaml.contains("--start 0 s --end 30 s"), "{yaml}");
    assert!(yaml.contains("MEAN over the sensor's axes"), "{yaml}");
    let noise = vdbench_replay::allan::read_kalibr_yaml(&yaml_path).expect("imu.yaml reads back");
    let mean = |axes: [&str; 3]| axes.iter().map(|a| white_noise(stdout, a)).sum::<f64>() / 3.0;
    let (accel, gyro) = (mean(["ax", "ay", "az"]), mean(["gx", "gy", "gz"]));
    assert!((noise.accelerometer_noise_density_mps2_rthz / accel - 1.0).abs() < 1e-3);
    assert!((noise.gyroscope_noise_density_radps_rthz / gyro - 1.0).abs() < 1e-3);
    assert!((noise.update_rate_hz - 100.0).abs() < 0.1, "{yaml}");
}

#[test]
fn static_finds_the_standstill_at_the_start() {
    let out = tempdir();
    let r = vdbench([
        "allan".as_ref(),
        drive_dir().as_os_str(),
        "--static".as_ref(),
        "--out".as_ref(),
        out.path().as_os_str(),
    ]);
    let stdout = assert_ok(&r);
    let line = stdout
        .lines()
        .find(|l| l.starts_with("window (--static: the longest static stretch, 0.000–"))
        .unwrap_or_else(|| panic!("{stdout}"));
    // The car drives off ≈35 s after the IMU starts.
    let end: f64 = line
        .split(['–', ' '])
        .find_map(|w| w.parse().ok().filter(|v: &f64| *v > 10.0))
        .unwrap_or_else(|| panic!("{line}"));
    assert!((25.0..40.0).contains(&end), "{line}");
    assert!(out.path().join("imu.yaml").is_file());
}

#[test]
fn bad_windows_exit_2_naming_the_option() {
    let out = tempdir();
    let run = |extra: &[&str]| {
        let mut args: Vec<std::ffi::OsString> = vec!["allan".into(), drive_dir().into()];
        args.extend(extra.iter().map(Into::into));
        args.push("--out".into());
        args.push(out.path().into());
        vdbench(args)
    };
    let r = run(&["--start", "1000", "--end", "1100"]);
    let e = assert_fails(&r, 2);
    assert!(
        e.contains("--start 1000 s / --end 1100 s: no IMU samples in the window"),
        "{e}"
    );
    assert!(e.contains("imu_1934.csv spans 0–"), "{e}");
    let e = assert_fails(&run(&["--start", "20", "--end", "10"]), 2).to_string();
    assert!(e.contains("--start 20 s must be before --end 10 s"), "{e}");
    // 0.1 s is 10 samples: too few, and the message says what to widen.
    let e = assert_fails(&run(&["--start", "0", "--end", "0.1"]), 2).to_string();
    assert!(e.contains("the Allan deviation needs at least 27"), "{e}");
    assert!(e.contains("--start/--end"), "{e}");
    let e = assert_fails(&run(&["--static", "--start", "0"]), 2).to_string();
    assert!(e.contains("--static") && e.contains("--start"), "{e}");
    assert!(
        !out.path().join("imu.yaml").exists(),
        "nothing written on failure"
    );
}

#[test]
fn a_plain_imu_csv_with_a_gap_is_refused_naming_the_file_and_the_gap() {
    let dir = tempdir();
    let path = dir.path().join("imu.csv");
    let mut text = String::from("t_s,ax_mps2,ay_mps2,az_mps2,gx_radps,gy_radps,gz_radps\n");
    for i in 0..200 {
        // 0.1 s missing after t = 1.0 s: 11× the 0.01 s median.
        let t = i as f64 * 0.01 + if i > 100 { 0.1 } else { 0.0 };
        let wobble = if i % 2 == 0 { 0.01 } else { -0.01 };
        text.push_str(&format!("{t:.3},{wobble},0,9.81,0,{wobble},0\n"));
    }
    std::fs::write(&path, &text).unwrap();
    let out = dir.path().join("out");
    let r = vdbench([
        "allan".as_ref(),
        path.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    let e = assert_fails(&r, 2);
    assert!(
        e.contains(&format!(
            "{}: gap of 0.1100 s after t = 1.000 s",
            path.display()
        )),
        "{e}"
    );
    // Without the gap the same file is analysed (a plain imu.csv, no GNSS).
    let r = vdbench([
        "allan".as_ref(),
        path.as_os_str(),
        "--end".as_ref(),
        "0.995".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    let stdout = assert_ok(&r);
    assert!(stdout.contains("format: plain imu.csv"), "{stdout}");
    assert!(out.join("imu.yaml").is_file());
}

/// A bag is read by the replay's `open_log` with the replay's log flags:
/// the MCAP slice gives the Allan table of its documented-CSV twin, byte
/// for byte; a flag with no meaning for the IMU alone is refused by name.
#[test]
fn a_bag_reads_with_the_replays_flags_like_its_csv_twin() {
    let fixtures = root().join("tests/fixtures/rosbag");
    let out = tempdir();
    let allan = |log: &str, extra: &[&str], dir: &str| {
        let mut a: Vec<String> = vec!["allan".into(), fixtures.join(log).display().to_string()];
        a.extend(["--start", "0", "--end", "5", "--out"].map(String::from));
        a.push(out.path().join(dir).display().to_string());
        a.extend(extra.iter().map(|s| s.to_string()));
        vdbench(a)
    };
    // Two NavSatFix topics: the bag opens once one is chosen, as for replay.
    let r = allan("drive_0708_slice_mcap", &[], "none");
    assert!(assert_fails(&r, 2).contains("choose one with --gnss-topic"));
    assert_ok(&allan(
        "drive_0708_slice_mcap",
        &["--gnss-topic", "/gnss/fix", "--imu-topic", "/imu/data"],
        "bag",
    ));
    assert_ok(&allan("drive_0708_slice_csv", &[], "csv"));
    let csv = read(&out.path().join("csv/allan.csv"));
    assert!(csv.lines().count() > 10, "{csv}");
    assert_eq!(read(&out.path().join("bag/allan.csv")), csv);
    // Thinning applies (a 50 Hz IMU from the 100 Hz one: τ0 doubles).
    let r = allan("drive_0708_slice_csv", &["--imu-every", "2"], "thin");
    assert!(assert_ok(&r).contains("τ0 = 0.02000 s"), "{}", r.stdout);
    for (flag, value) in [
        ("--gnss-file", "x.ubx"),
        ("--imu-mount-rpy-deg", "0,0,180"),
        ("--imu-rate", "native"),
    ] {
        let r = allan("drive_0708_slice_csv", &[flag, value], "refused");
        let err = assert_fails(&r, 2);
        assert!(
            err.contains(flag) && err.contains("reads the IMU alone"),
            "{err}"
        );
    }
}

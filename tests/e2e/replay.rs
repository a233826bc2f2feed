//! `vdbench replay`: the real drive (rtklibexplorer GNSS_IMU drive_0708, read
//! from the shared data directory — missing data fails) and malformed logs.

use crate::common::*;
use std::path::{Path, PathBuf};

/// The shared real-drive directory: `<repo>/../shared/data/rtklibexplorer_drive_0708`.
fn drive_dir() -> PathBuf {
    let p = root().join("../shared/data/rtklibexplorer_drive_0708");
    assert!(
        p.join("gnss_1934_sf.pos").is_file() && p.join("imu_1934.csv.tag").is_file(),
        "real-drive data set missing: expected {} with gnss_1934_sf.pos, imu_1934.csv and \
         imu_1934.csv.tag (the shared data set; see its PROVENANCE.md)",
        p.display()
    );
    p
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&read(path)).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn num(v: &serde_json::Value, what: &str) -> f64 {
    v.as_f64()
        .unwrap_or_else(|| panic!("{what} is not a number: {v}"))
}

fn replay(extra: &[&str], out: &Path) -> Run {
    let mut args: Vec<std::ffi::OsString> = vec!["replay".into(), drive_dir().into()];
    args.extend(extra.iter().map(Into::into));
    args.push("--out".into());
    args.push(out.into());
    vdbench(args)
}

/// The acceptance run of issue 10: the first 60 s with road-grade
/// compensation. An ORACLE experiment (issue 22): the grade and the mount
/// yaw come from the reference (`--oracle --mount-yaw oracle`), since the
/// first minute holds too little motion for the in-motion alignment.
///
/// Why `--grade reference`: the drive leaves its parking spot down a ≈13 %
/// hill (40–47 s), and the planar model has no pitch, so without it the
/// levelled a_x carries g·sin θ ≈ 1.3 m/s² for seconds and `ins-ekf`
/// integrates it (measured: 1.96 m/s velocity and 5.6 m position error
/// against a 4.25 m GNSS error, seed 1). [`grade_is_what_breaks_the_first_minute`]
/// keeps that finding honest.
const FIRST_MINUTE: [&str; 9] = [
    "--max-duration",
    "60",
    "--seed",
    "1",
    "--oracle",
    "--mount-yaw",
    "oracle",
    "--grade",
    "reference",
];

#[test]
fn first_minute_of_the_drive_oracle_front_end() {
    let dir = tempdir();
    let out = dir.path().join("drive");
    let r = replay(&FIRST_MINUTE, &out);
    let stdout = assert_ok(&r);
    println!("{stdout}");

    // The front end's notes and the noise provenance are printed.
    for needle in [
        "levelled: roll",
        "repeated rows dropped",
        "heading: gyro z integrated, seeded from the GNSS course",
        "ORACLE: mount yaw fitted",
        "estimators assume:",
        "ORACLE: grade compensated from the reference",
        "estimators start at 4.99 s",
        "accelerometer σ 0.6 m/s², gyro σ 5.0 °/s: SPEC Table 3 defaults",
        "static σ: accel",
        "GNSS σ 2.5 m: the injected white noise",
        "ins-ekf",
    ] {
        assert!(stdout.contains(needle), "stdout lacks `{needle}`");
    }

    // The files of `run`.
    for f in [
        "truth.csv",
        "truth.tum",
        "gnss.csv",
        "imu.csv",
        "metrics.json",
        "meta.json",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    // Issue 12: provenance of the replay, with the log's files hashed.
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("meta.json")).unwrap()).unwrap();
    assert!(meta["provenance"]["git_revision"].is_string(), "{meta}");
    assert!(
        meta["provenance"]["inputs"].as_array().unwrap().len() > 2,
        "{meta}"
    );
    assert_eq!(meta["provenance"]["command_line"][1], "replay", "{meta}");
    for name in ["cascade", "naive-ca", "ins-ekf", "ins-rts"] {
        for ext in ["csv", "tum"] {
            let p = out.join("estimates").join(format!("{name}.{ext}"));
            assert!(p.is_file(), "{} missing", p.display());
        }
    }
    // 60 s at 20 Hz less the static window the estimators wait for
    // (0–4.99 s, causal); the reference interpolated at every IMU time.
    let imu_rows = read(&out.join("imu.csv")).lines().count() - 1;
    let truth_rows = read(&out.join("truth.csv")).lines().count() - 1;
    assert!((1095..=1102).contains(&imu_rows), "{imu_rows}");
    assert!(
        truth_rows + 10 >= imu_rows && truth_rows <= imu_rows,
        "{truth_rows}"
    );
    // 1 Hz degraded GNSS over the 55 s with estimates.
    let gnss_rows = read(&out.join("gnss.csv")).lines().count() - 1;
    assert!((54..=56).contains(&gnss_rows), "{gnss_rows}");

    // Issue 22: the heading is now seeded from the degraded fixes the
    // estimators fuse (it was the RTK receiver's velocity, a leak), and
    // ins-ekf, which fuses that heading, no longer beats the raw GNSS in the
    // first minute: measured 8.00 m and 1.59 m/s against a 4.19 m GNSS error
    // (seed 1). The old acceptance (< 1 m/s, < GNSS) came from the leak.
    let m = json(&out.join("metrics.json"));
    let gnss_rmse = num(&m["gnss_rmse_m"], "gnss_rmse_m");
    let ekf = &m["estimators"]["ins-ekf"];
    let vel = num(&ekf["vel_rmse_mps"], "ins-ekf vel_rmse_mps");
    let pos = num(&ekf["pos_rmse_m"], "ins-ekf pos_rmse_m");
    println!("raw GNSS RMSE {gnss_rmse:.3} m; ins-ekf pos {pos:.3} m, vel {vel:.3} m/s");
    // The injected noise is 2.5 m per axis: a 2D RMSE near 2.5·√2.
    assert!((2.5..4.5).contains(&gnss_rmse), "{gnss_rmse}");
    assert!(
        (1.4..1.8).contains(&vel),
        "ins-ekf velocity error {vel} m/s"
    );
    assert!((7.0..9.0).contains(&pos), "ins-ekf position error {pos} m");
    // Every estimator produced numbers.
    for name in ["cascade", "naive-ca", "ins-ekf", "ins-rts"] {
        let p = num(&m["estimators"][name]["pos_rmse_m"], name);
        assert!(p.is_finite() && p > 0.0, "{name}: {p}");
    }
}

#[test]
fn grade_is_what_breaks_the_first_minute() {
    // The same run without grade compensation: ins-ekf's velocity and
    // position errors are larger (same seed, so the same GNSS noise).
    let dir = tempdir();
    let with = dir.path().join("with");
    let without = dir.path().join("without");
    assert_ok(&replay(&FIRST_MINUTE, &with));
    assert_ok(&replay(&FIRST_MINUTE[..7], &without));
    let get = |d: &Path, metric: &str| {
        num(
            &json(&d.join("metrics.json"))["estimators"]["ins-ekf"][metric],
            metric,
        )
    };
    for metric in ["vel_rmse_mps", "pos_rmse_m"] {
        let (w, wo) = (get(&with, metric), get(&without, metric));
        println!("ins-ekf {metric}: {w:.3} with grade compensation, {wo:.3} without");
        assert!(wo > w, "{metric}: {wo} without vs {w} with");
    }
}

#[test]
fn monte_carlo_summary_is_the_mean_of_the_single_seed_runs() {
    // Seeds 1..=3 in one parallel run must equal three single-seed runs
    // (determinism per seed, independent of the thread schedule).
    let dir = tempdir();
    let mc_out = dir.path().join("mc");
    // 150 s: the in-motion alignment of the mount completes inside it.
    let args = [
        "--max-duration",
        "150",
        "--estimators",
        "ins-ekf,cascade-b1.35",
    ];
    let r = replay(
        &[&args[..], &["--seeds", "3", "--jobs", "3"]].concat(),
        &mc_out,
    );
    let stdout = assert_ok(&r);
    assert!(stdout.contains("Monte Carlo over seeds 1..=3"), "{stdout}");
    let summary = json(&mc_out.join("summary.json"));
    assert_eq!(summary["seeds"], serde_json::json!([1, 2, 3]));
    let mut singles = Vec::new();
    for seed in 1..=3 {
        let out = dir.path().join(format!("s{seed}"));
        let s = seed.to_string();
        assert_ok(&replay(&[&args[..], &["--seed", &s]].concat(), &out));
        singles.push(json(&out.join("metrics.json")));
    }
    // The first seed's files are written by the Monte Carlo run too.
    assert_eq!(
        read(&mc_out.join("metrics.json")),
        read(&dir.path().join("s1/metrics.json"))
    );
    assert_eq!(
        read(&mc_out.join("estimates/cascade-b1.35.csv")),
        read(&dir.path().join("s1/estimates/cascade-b1.35.csv"))
    );
    for name in ["ins-ekf", "cascade-b1.35"] {
        for metric in ["pos_rmse_m", "dr_rmse_m", "vel_rmse_mps"] {
            let vals: Vec<f64> = singles
                .iter()
                .map(|m| num(&m["estimators"][name][metric], metric))
                .collect();
            let mean = vals.iter().sum::<f64>() / 3.0;
            let s = &summary["estimators"][name][metric];
            let got = num(&s["mean"], "mean");
            assert!(
                (got - mean).abs() <= 1e-12 * mean.abs(),
                "{name} {metric}: {got} vs {mean}"
            );
            assert_eq!(s["n"], 3);
            assert!(num(&s["ci_low"], "ci_low") <= got && got <= num(&s["ci_high"], "ci_high"));
        }
        // Different seeds draw different GNSS noise.
        assert_ne!(
            singles[0]["estimators"][name]["pos_rmse_m"],
            singles[1]["estimators"][name]["pos_rmse_m"]
        );
    }
}

#[test]
fn help_shows_an_example_with_the_shared_drive() {
    let r = vdbench(["replay", "--help"]);
    let out = assert_ok(&r);
    assert!(
        out.contains("vdbench replay ../shared/data/rtklibexplorer_drive_0708"),
        "{out}"
    );
    for flag in [
        "--seeds",
        "--seed",
        "--estimators",
        "--max-duration",
        "--gnss-sigma",
        "--gauss-markov",
        "--outage",
        "--heading",
        "--plot",
        "--report",
    ] {
        assert!(out.contains(flag), "--help lacks {flag}");
    }
}

const GNSS_OK: &str = "t_s,x_m,y_m\n0,0,0\n1,1,0\n2,2,0\n3,3,0\n";
const IMU_OK: &str = "t_s,ax_mps2,ay_mps2,r_radps\n0,0,0,0\n0.5,0,0,0\n1,0,0,0\n";

/// Replays a documented-CSV log whose gnss.csv is `gnss`; returns the run.
fn replay_broken(gnss: &str) -> Run {
    let dir = tempdir();
    std::fs::write(dir.path().join("gnss.csv"), gnss).unwrap();
    std::fs::write(dir.path().join("imu.csv"), IMU_OK).unwrap();
    std::fs::write(dir.path().join("reference.csv"), GNSS_OK).unwrap();
    let out = dir.path().join("out");
    vdbench([
        "replay".as_ref(),
        dir.path().as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ])
}

#[test]
fn malformed_gnss_files_name_file_and_line_without_panicking() {
    let cases: [(&str, String, &str); 5] = [
        (
            "missing column",
            "t_s,x_m\n0,0\n1,1\n".into(),
            "gnss.csv:1: missing column `lat_deg,lon_deg | x_m,y_m` (header has: t_s,x_m)",
        ),
        (
            "non-numeric cell",
            GNSS_OK.replace("2,2,0", "2,two,0"),
            "gnss.csv:4: column `x_m`: `two` is not a number",
        ),
        (
            "time backwards",
            GNSS_OK.replace("3,3,0", "1.5,3,0"),
            "gnss.csv:5: time goes backwards: 1.5 s after 2 s",
        ),
        (
            "wrong field count",
            GNSS_OK.replace("1,1,0", "1,1"),
            "gnss.csv:3: malformed row: 2 fields, the header has 3",
        ),
        (
            "empty file",
            String::new(),
            "gnss.csv: empty file (no header line)",
        ),
    ];
    for (what, text, expected) in cases {
        let r = replay_broken(&text);
        let stderr = assert_fails(&r, 2);
        assert!(
            stderr.contains(expected),
            "{what}: expected `{expected}` in:\n{stderr}"
        );
        // The message names the file by its path, not just its name.
        assert!(
            stderr.contains("/gnss.csv:") || stderr.contains("/gnss.csv: "),
            "{what}: {stderr}"
        );
    }
}

#[test]
fn bad_arguments_are_usage_errors() {
    let dir = tempdir();
    let out = dir.path().join("x");
    for (args, expected) in [
        (
            vec!["--gnss-sigma", "0"],
            "--gnss-sigma 0: allowed a finite σ > 0 m",
        ),
        (vec!["--gauss-markov", "1"], "expected two numbers"),
        (vec!["--outage", "20,10"], "--outage 20,10: allowed T0 < T1"),
        (vec!["--estimators", "kalman"], "unknown estimator `kalman`"),
        (vec!["--seeds", "0"], "--seeds"),
        (vec!["--seed", "1", "--seeds", "2"], "cannot be used with"),
        (
            vec!["--max-duration=-5"],
            "--max-duration -5: allowed a finite time > 0 s",
        ),
    ] {
        let r = replay(&args, &out);
        let stderr = assert_fails(&r, 2);
        assert!(
            stderr.contains(expected),
            "{args:?}: expected `{expected}` in:\n{stderr}"
        );
    }
    // A directory without a log.
    let r = vdbench(["replay".as_ref(), dir.path().as_os_str()]);
    let stderr = assert_fails(&r, 2);
    assert!(stderr.contains("no log found"), "{stderr}");
}

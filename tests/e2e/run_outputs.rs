//! `vdbench run`: the files of SPEC §6 and their properties.

use crate::common::*;
use std::collections::BTreeMap;
use std::path::Path;

const TRUTH: &str = "t_s,x_m,y_m,psi_rad,u_mps,v_mps,r_radps,ax_mps2,ay_mps2";
const GNSS: &str = "t_s,x_m,y_m";
const IMU: &str = "t_s,psi_rad,r_radps,ax_mps2,ay_mps2";
const ESTIMATE: &str = "t_s,x_m,y_m,psi_rad,u_mps,v_mps,r_radps,ax_mps2,ay_mps2,var_x_m2,var_y_m2,var_psi_rad2,var_u_m2ps2,var_v_m2ps2,var_r_rad2ps2,fresh_gnss";
const COV_EXTRA: &str = "cov_xy_m2,cov_uv_m2ps2";
const CASCADE_EXTRA: &str = "v_fd_u_mps,v_fd_v_mps,v_tr_u_mps,v_tr_v_mps,z_v_u_mps,z_v_v_mps,var_zv_m2ps2,gain_gnss,gain_imu";
const ESTIMATORS: [&str; 4] = ["cascade", "naive-ca", "ins-ekf", "ins-rts"];

/// Every file of a run directory, relative path → bytes.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    for sub in ["", "estimates"] {
        for e in std::fs::read_dir(dir.join(sub)).expect("run dir") {
            let e = e.expect("entry");
            if e.file_type().expect("type").is_file() {
                let rel = Path::new(sub).join(e.file_name());
                out.insert(
                    rel.to_string_lossy().into_owned(),
                    std::fs::read(e.path()).expect("read"),
                );
            }
        }
    }
    out
}

fn run_into(dir: &Path, scenario_path: &Path, extra: &[&str]) -> String {
    let mut args: Vec<std::ffi::OsString> = vec![
        "run".into(),
        scenario_path.into(),
        "--out".into(),
        dir.into(),
    ];
    args.extend(extra.iter().map(|s| s.into()));
    assert_ok(&vdbench(args)).to_string()
}

fn numbers(line: &str, sep: char) -> Vec<f64> {
    line.split(sep)
        .map(|v| {
            v.parse::<f64>()
                .unwrap_or_else(|_| panic!("not a number: {v:?} in {line:?}"))
        })
        .collect()
}

#[test]
fn straight_writes_every_file_with_its_header() {
    let dir = straight_seed1();
    let f = files(dir);
    let mut expected: Vec<String> = [
        "gnss.csv",
        "imu.csv",
        "meta.json",
        "metrics.json",
        "truth.csv",
        "truth.tum",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for e in ESTIMATORS {
        expected.push(format!("estimates/{e}.csv"));
        expected.push(format!("estimates/{e}.tum"));
    }
    expected.sort();
    let got: Vec<String> = f.keys().cloned().collect();
    assert_eq!(got, expected, "no stray (e.g. temporary) files");

    let truth = read(&dir.join("truth.csv"));
    let gnss = read(&dir.join("gnss.csv"));
    let imu = read(&dir.join("imu.csv"));
    assert_eq!(truth.lines().next(), Some(TRUTH));
    assert_eq!(gnss.lines().next(), Some(GNSS));
    assert_eq!(imu.lines().next(), Some(IMU));
    // 60 s: fixes at 0, 1, …, 60 (61), IMU at 0, 0.05, …, 60 (1201); every
    // fix time is an IMU time, so the truth has 1201 rows too.
    assert_eq!(gnss.lines().count(), 1 + 61);
    assert_eq!(imu.lines().count(), 1 + 1201);
    assert_eq!(truth.lines().count(), 1 + 1201);
    for (name, text, cols) in [("truth", &truth, 9), ("gnss", &gnss, 3), ("imu", &imu, 5)] {
        for line in text.lines().skip(1) {
            assert_eq!(numbers(line, ',').len(), cols, "{name}: {line}");
        }
    }
    // The truth ends at the 2 m/s steady surge (SPEC §2: Fx / bx) after 30
    // time constants.
    let last = numbers(truth.lines().last().unwrap(), ',');
    assert_eq!(last[0], 60.0);
    assert!((last[4] - 2.0).abs() < 1e-9, "u(60) = {}", last[4]);

    for e in ESTIMATORS {
        let text = read(&dir.join(format!("estimates/{e}.csv")));
        let header = text.lines().next().unwrap();
        if e == "cascade" {
            assert!(
                header.starts_with(&format!("{ESTIMATE},{CASCADE_EXTRA}")),
                "{header}"
            );
        } else {
            assert_eq!(header, format!("{ESTIMATE},{COV_EXTRA}"), "{e}");
        }
        let n_cols = header.split(',').count();
        let rows: Vec<Vec<f64>> = text.lines().skip(1).map(|l| numbers(l, ',')).collect();
        assert!(rows.len() > 1000, "{e}: {} rows", rows.len());
        for r in &rows {
            assert_eq!(r.len(), n_cols);
            assert!(r[15] == 0.0 || r[15] == 1.0, "fresh_gnss is 0 or 1");
        }
        // About one iteration in 20 has a fresh fix (1 Hz GNSS, 20 Hz IMU).
        let fresh = rows.iter().filter(|r| r[15] == 1.0).count();
        assert!((55..=61).contains(&fresh), "{e}: {fresh} fresh iterations");
    }
}

#[test]
fn tum_files_have_eight_columns_and_the_heading_quaternion() {
    let dir = straight_seed1();
    let truth_csv = read(&dir.join("truth.csv"));
    let truth_tum = read(&dir.join("truth.tum"));
    let csv_rows: Vec<Vec<f64>> = truth_csv.lines().skip(1).map(|l| numbers(l, ',')).collect();
    let tum_rows: Vec<Vec<f64>> = truth_tum
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| numbers(l, ' '))
        .collect();
    assert_eq!(csv_rows.len(), tum_rows.len());
    for (c, t) in csv_rows.iter().zip(&tum_rows) {
        assert_eq!(t.len(), 8);
        assert_eq!(t[0], c[0]);
        assert_eq!((t[1], t[2], t[3], t[4], t[5]), (c[1], c[2], 0.0, 0.0, 0.0));
        assert!((t[6] - (c[3] / 2.0).sin()).abs() < 1e-15);
        assert!((t[7] - (c[3] / 2.0).cos()).abs() < 1e-15);
    }
    for e in ESTIMATORS {
        let text = read(&dir.join(format!("estimates/{e}.tum")));
        let mut n = 0;
        for line in text.lines().filter(|l| !l.starts_with('#')) {
            let v = numbers(line, ' ');
            assert_eq!(v.len(), 8, "{e}: {line}");
            assert!(v.iter().all(|x| x.is_finite()));
            let norm = v[4] * v[4] + v[5] * v[5] + v[6] * v[6] + v[7] * v[7];
            assert!((norm - 1.0).abs() < 1e-12, "{e}: |q|² = {norm}");
            n += 1;
        }
        assert!(n > 1000, "{e}: {n} poses");
    }
}

#[test]
fn metrics_json_has_the_spec_shape() {
    let dir = straight_seed1();
    let text = read(&dir.join("metrics.json"));
    let v: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
    let top: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    let mut top_sorted = top.clone();
    top_sorted.sort();
    assert_eq!(
        top_sorted,
        ["crb", "estimators", "gnss_rmse_m", "scenario", "seed"]
    );
    assert_eq!(v["scenario"], "straight");
    assert_eq!(v["seed"], 1);
    // 2D RMSE of σ = 2.5 m per axis white noise over 61 fixes: near 2.5·√2.
    let g = v["gnss_rmse_m"].as_f64().unwrap();
    assert!((2.5..5.0).contains(&g), "gnss_rmse_m = {g}");
    // Estimators in run order (the text, not the parsed map, keeps order).
    let positions: Vec<usize> = ESTIMATORS
        .iter()
        .map(|e| {
            text.find(&format!("\"{e}\": {{"))
                .unwrap_or_else(|| panic!("{e} missing"))
        })
        .collect();
    assert!(positions.windows(2).all(|w| w[0] < w[1]), "{positions:?}");
    for e in ESTIMATORS {
        let m = v["estimators"][e]
            .as_object()
            .unwrap_or_else(|| panic!("{e}"));
        // Every metric of SPEC §5 but the last two (gnss_rmse_m, coverage).
        for &key in &vdbench_sweep::METRIC_NAMES[..11] {
            let x = &m[key];
            assert!(x.is_number() || x.is_null(), "{e}.{key} = {x}");
        }
        for key in ["pos_rmse_m", "vel_rmse_mps", "vel_ss_ratio"] {
            assert!(
                m[key].as_f64().is_some_and(|x| x.is_finite() && x > 0.0),
                "{e}.{key}"
            );
        }
        // NaN becomes null: only the cascade has a pseudo-measurement.
        assert_eq!(m["pseudo_vel_rmse_mps"].is_null(), e != "cascade", "{e}");
    }
}

#[test]
fn the_same_seed_gives_byte_identical_files() {
    let a = straight_seed1();
    let b = tempdir();
    run_into(b.path(), &scenario("straight.toml"), &["--seed", "1"]);
    let (fa, fb) = (files(a), files(b.path()));
    assert_eq!(fa.keys().collect::<Vec<_>>(), fb.keys().collect::<Vec<_>>());
    for (name, bytes) in &fa {
        if name == "meta.json" {
            // It records the command line, whose --out differs; the rest agrees.
            let parse = |b: &[u8]| {
                let mut v: serde_json::Value = serde_json::from_slice(b).unwrap();
                v["provenance"]["command_line"] = serde_json::Value::Null;
                v
            };
            assert_eq!(parse(bytes), parse(&fb[name]));
            continue;
        }
        assert!(
            bytes == &fb[name],
            "{name} differs between two runs with seed 1"
        );
    }
    // And another seed changes the noise.
    let c = tempdir();
    run_into(c.path(), &scenario("straight.toml"), &["--seed", "2"]);
    let fc = files(c.path());
    assert_eq!(fa["truth.csv"], fc["truth.csv"], "truth has no noise");
    assert_ne!(fa["gnss.csv"], fc["gnss.csv"]);
    assert_ne!(fa["imu.csv"], fc["imu.csv"]);
}

#[test]
fn changing_the_gnss_rate_leaves_the_imu_stream_identical() {
    // A scenario copy with 2 Hz GNSS (SPEC §2: one noise stream per source).
    let tmp = tempdir();
    let text = read(&scenario("straight.toml"));
    let needle =
        "[gnss]                     # map-frame position fixes (thesis Table 3)\nrate_hz = 1.0";
    assert!(text.contains(needle), "straight.toml layout changed");
    let copy = tmp.path().join("straight_2hz.toml");
    std::fs::write(&copy, text.replace(needle, &needle.replace("1.0", "2.0"))).unwrap();
    let out = tmp.path().join("out");
    run_into(&out, &copy, &["--seed", "1"]);
    let base = straight_seed1();
    assert_eq!(read(&out.join("imu.csv")), read(&base.join("imu.csv")));
    // GNSS times on the 20 Hz grid: the trajectory is unchanged as well.
    assert_eq!(read(&out.join("truth.csv")), read(&base.join("truth.csv")));
    let gnss = read(&out.join("gnss.csv"));
    assert_eq!(gnss.lines().count(), 1 + 121);
    // The same through --set, without a copy.
    let out2 = tmp.path().join("out2");
    run_into(
        &out2,
        &scenario("straight.toml"),
        &["--set", "gnss.rate_hz=2"],
    );
    assert_eq!(read(&out2.join("gnss.csv")), gnss);
    assert_eq!(read(&out2.join("imu.csv")), read(&base.join("imu.csv")));
}

#[test]
fn an_existing_output_dir_is_reused_and_describes_one_run() {
    let tmp = tempdir();
    let out = tmp.path().join("run");
    run_into(&out, &scenario("circle.toml"), &[]);
    assert!(out.join("estimates/naive-ca.csv").exists());
    let stdout = run_into(
        &out,
        &scenario("circle.toml"),
        &["--estimators", "cascade,ins-ekf"],
    );
    assert!(stdout.contains("removed 4 stale"), "{stdout}");
    let names: Vec<String> = files(&out).into_keys().collect();
    assert_eq!(
        names,
        [
            "estimates/cascade.csv",
            "estimates/cascade.tum",
            "estimates/ins-ekf.csv",
            "estimates/ins-ekf.tum",
            "gnss.csv",
            "imu.csv",
            "meta.json",
            "metrics.json",
            "truth.csv",
            "truth.tum"
        ]
    );
    let v: serde_json::Value = serde_json::from_str(&read(&out.join("metrics.json"))).unwrap();
    let est: Vec<&String> = v["estimators"].as_object().unwrap().keys().collect();
    assert_eq!(est.len(), 2);
    assert_eq!(v["scenario"], "circle");
}

#[test]
fn run_prints_a_summary_and_a_metrics_table_with_the_bound() {
    let tmp = tempdir();
    let stdout = run_into(
        tmp.path(),
        &scenario("forward_backward_forward.toml"),
        &["--estimators", "cascade,naive-ca", "--seed", "5"],
    );
    let first = stdout.lines().next().unwrap();
    assert!(
        first.starts_with("scenario forward_backward_forward (seed 5): 45 s, 901 truth samples, 46 GNSS fixes, 901 IMU samples; GNSS RMSE "),
        "{first}"
    );
    let rows: Vec<&str> = stdout.lines().collect();
    assert!(rows[1].starts_with("estimator"), "{stdout}");
    assert!(rows[2].starts_with("cascade "), "{stdout}");
    assert!(rows[3].starts_with("naive-ca "), "{stdout}");
    assert!(rows[4].starts_with("ekf model "), "{stdout}");
    assert!(rows[4].contains("ins-ekf model steady state"), "{stdout}");
    // The reference's position column is a number below the GNSS σ·√2.
    let b: f64 = rows[4].split_whitespace().nth(2).unwrap().parse().unwrap();
    assert!(
        b > 0.0 && b < 2.5 * 2f64.sqrt(),
        "ins-ekf model steady state {b}"
    );
}

/// Issue 12: `run` prints the true floor (causal CRB) and every estimator's
/// efficiency, and metrics.json carries them in a `crb` block.
#[test]
fn run_prints_the_floor_and_every_estimators_efficiency() {
    let tmp = tempdir();
    let stdout = run_into(tmp.path(), &scenario("straight.toml"), &["--seed", "3"]);
    let rows: Vec<&str> = stdout.lines().collect();
    let f = rows
        .iter()
        .position(|r| r.starts_with("floor CRB "))
        .expect(&stdout);
    let floor_pos: f64 = rows[f].split_whitespace().nth(2).unwrap().parse().unwrap();
    assert!(floor_pos > 0.0 && floor_pos < 2.5 * 2f64.sqrt(), "{stdout}");
    // The smoother's all-data floor, then the efficiency table.
    assert!(rows[f + 1].starts_with("floor all "), "{stdout}");
    assert!(rows[f + 2].starts_with("efficiency"), "{stdout}");
    for (i, name) in ["cascade", "naive-ca", "ins-ekf", "ins-rts"]
        .iter()
        .enumerate()
    {
        assert!(rows[f + 3 + i].starts_with(name), "{stdout}");
    }
    let v: serde_json::Value =
        serde_json::from_str(&read(&tmp.path().join("metrics.json"))).unwrap();
    let crb = &v["crb"];
    // The printed floor is the file's, to the printed 3 decimals.
    assert!((crb["floor"]["pos_rmse_m"].as_f64().unwrap() - floor_pos).abs() <= 5e-4);
    for name in ["cascade", "naive-ca", "ins-ekf", "ins-rts"] {
        let e = crb["estimators"][name]["efficiency"]["pos_rmse_m"]
            .as_f64()
            .unwrap();
        let rmse = v["estimators"][name]["pos_rmse_m"].as_f64().unwrap();
        // The smoother is held to the floor from all the run's data.
        let which = if name == "ins-rts" {
            "floor_smoothed"
        } else {
            "floor"
        };
        let floor = crb[which]["pos_rmse_m"].as_f64().unwrap();
        assert!((e - floor * floor / (rmse * rmse)).abs() < 1e-12, "{name}");
    }
}

#[test]
fn every_bundled_scenario_runs() {
    for name in ["slalom.toml", "gnss_degraded.toml", "imu_bias.toml"] {
        let tmp = tempdir();
        let stdout = run_into(
            tmp.path(),
            &scenario(name),
            &["--estimators", "cascade,ins-ekf"],
        );
        assert!(stdout.contains("cascade"), "{name}: {stdout}");
        let v: serde_json::Value =
            serde_json::from_str(&read(&tmp.path().join("metrics.json"))).unwrap();
        assert!(
            v["estimators"]["ins-ekf"]["pos_rmse_m"].is_number(),
            "{name}"
        );
    }
    // The outage removes 10 fixes from gnss_degraded (25 ≤ t < 35).
    let tmp = tempdir();
    run_into(
        tmp.path(),
        &scenario("gnss_degraded.toml"),
        &["--estimators", "ins-ekf"],
    );
    let gnss = read(&tmp.path().join("gnss.csv"));
    assert_eq!(gnss.lines().count(), 1 + 61 - 10);
    assert!(!gnss.lines().any(|l| l.starts_with("30,")));
}

/// Issue 12: meta.json records the code revision, rustc, the command line
/// and a hash of the inputs, which changes with an override.
#[test]
fn run_meta_records_provenance() {
    let tmp = tempdir();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    run_into(&a, &scenario("straight.toml"), &["--estimators", "ins-ekf"]);
    run_into(
        &b,
        &scenario("straight.toml"),
        &["--estimators", "ins-ekf", "--set", "gnss.rate_hz=2"],
    );
    let ma: serde_json::Value = serde_json::from_str(&read(&a.join("meta.json"))).unwrap();
    let mb: serde_json::Value = serde_json::from_str(&read(&b.join("meta.json"))).unwrap();
    let p = &ma["provenance"];
    assert!(
        p["git_revision"].as_str().is_some_and(|r| !r.is_empty()),
        "{ma}"
    );
    assert!(p["rustc"].as_str().unwrap().starts_with("rustc"), "{ma}");
    assert_eq!(p["command_line"][1], "run", "{ma}");
    assert!(
        p["inputs"][0].as_str().unwrap().ends_with("straight.toml"),
        "{ma}"
    );
    assert_ne!(p["inputs_fnv1a64"], mb["provenance"]["inputs_fnv1a64"]);
}

#[test]
fn no_floor_skips_the_floor_and_says_so() {
    let tmp = tempdir();
    let stdout = run_into(tmp.path(), &scenario("straight.toml"), &["--no-floor"]);
    assert!(
        stdout.contains("floor (CRB): not computed (--no-floor)"),
        "{stdout}"
    );
    let m: serde_json::Value =
        serde_json::from_str(&read(&tmp.path().join("metrics.json"))).unwrap();
    assert_eq!(m["crb"]["skipped"], "not computed (--no-floor)");
    // The estimators' metrics are those of a run with the floor.
    let with = tempdir();
    run_into(with.path(), &scenario("straight.toml"), &[]);
    let w: serde_json::Value =
        serde_json::from_str(&read(&with.path().join("metrics.json"))).unwrap();
    assert_eq!(m["estimators"], w["estimators"]);
}

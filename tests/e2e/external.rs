//! External estimators through the binary: the Python constant-velocity KF
//! of examples/external/ in `run` and in `sweep --jobs 2` gives the same
//! numbers as the same filter in Rust (examples/custom-estimator); a process
//! that fails makes the run fail with its name, seed and stderr.

use crate::common::{assert_fails, assert_ok, read, root, run_seeded, tempdir, vdbench};
use serde_json::Value;
use vdbench_estimator::{CustomEstimator, EstimatorConfig};
use vdbench_example_custom::{CvKfFactory, DEFAULT_Q_ACCEL_M2PS3};
use vdbench_sweep::pipeline::RunSpec;

/// The example scenario with cv-kf replaced by the in-process Rust twin.
fn in_process_spec(set: &[(&str, f64)]) -> RunSpec {
    let path = root().join("examples/external/cv_kf.toml");
    let src = vdbench_config::SourceDoc::read(&path).expect("reads");
    let sets: Vec<String> = set.iter().map(|(k, v)| format!("{k}={v}")).collect();
    let sc = vdbench_config::load_scenario_with_overrides(&src, &sets).expect("loads");
    let mut spec = sc.run_spec();
    for e in &mut spec.estimators {
        if e.name() == "cv-kf" {
            *e = EstimatorConfig::Custom(CustomEstimator::new(
                "cv-kf",
                CvKfFactory {
                    q_accel_m2ps3: DEFAULT_Q_ACCEL_M2PS3,
                },
            ));
        }
    }
    spec
}

fn rel_close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

#[test]
fn python_cv_kf_in_run_equals_the_rust_filter() {
    let tmp = tempdir();
    let out = tmp.path();
    let stdout = assert_ok(&vdbench([
        "run",
        "examples/external/cv_kf.toml",
        "--seed",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]))
    .to_string();
    assert!(stdout.contains("cv-kf"), "{stdout}");
    let m: Value = serde_json::from_str(&read(&out.join("metrics.json"))).unwrap();
    let known = vdbench_sweep::run_once(&in_process_spec(&[]), 3).expect("runs");
    let (name, want) = &known.per_estimator[1];
    assert_eq!(name, "cv-kf");
    let mut compared = 0;
    for (metric, w) in want.iter() {
        let got = &m["estimators"]["cv-kf"][metric];
        if w.is_finite() {
            let g = got.as_f64().unwrap_or(f64::NAN);
            assert!(rel_close(g, w), "{metric}: python {g} vs rust {w}");
            compared += 1;
        } else {
            assert!(got.is_null(), "{metric}: {got}");
        }
    }
    assert!(compared >= 9, "{compared} metrics compared");
    // The estimates file of an external estimator is written like a built-in's.
    let csv = read(&out.join("estimates/cv-kf.csv"));
    assert!(csv.lines().count() > 1000);
}

#[test]
fn python_cv_kf_in_a_two_job_sweep_equals_the_rust_filter() {
    let tmp = tempdir();
    let out = tmp.path();
    assert_ok(&vdbench([
        "sweep",
        "examples/external/cv_kf_sweep.toml",
        "--runs",
        "3",
        "--jobs",
        "2",
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ]));
    let table = read(&out.join("table.csv"));
    for rate in [1.0, 2.0] {
        let spec = in_process_spec(&[("gnss.rate_hz", rate)]);
        let runs: Vec<f64> = (1..=3)
            .map(|seed| {
                vdbench_sweep::run_once(&spec, seed)
                    .expect("runs")
                    .per_estimator[1]
                    .1
                    .pos_rmse_m
            })
            .collect();
        let mean = runs.iter().sum::<f64>() / 3.0;
        let row = table
            .lines()
            .find(|l| {
                let f: Vec<&str> = l.split(',').collect();
                f.len() > 3
                    && f[0].parse::<f64>().ok() == Some(rate)
                    && f[1] == "cv-kf"
                    && f[2] == "pos_rmse_m"
            })
            .unwrap_or_else(|| panic!("no cv-kf row at {rate} Hz in\n{table}"));
        let got: f64 = row.split(',').nth(3).unwrap().parse().unwrap();
        assert!(
            rel_close(got, mean),
            "{rate} Hz: sweep {got} vs rust {mean}"
        );
    }
}

#[test]
fn a_crashing_estimator_fails_the_run_with_its_name_seed_and_stderr() {
    let tmp = tempdir();
    let base = read(&root().join("examples/external/cv_kf.toml"));
    let text = base.replace(
        "command = [\"python3\", \"examples/external/cv_kf.py\"]",
        "command = [\"sh\", \"-c\", \"echo 'my filter exploded' >&2; exit 7\"]",
    );
    assert_ne!(text, base);
    let f = tmp.path().join("bad.toml");
    std::fs::write(&f, text).unwrap();
    let r = run_seeded(&f, 9, &tmp.path().join("o"));
    let err = assert_fails(&r, 1);
    for part in ["cv-kf", "seed 9", "my filter exploded"] {
        assert!(err.contains(part), "`{part}` missing: {err}");
    }
    // An unknown name on the command line lists the declared external ones.
    let r = vdbench([
        "run",
        "examples/external/cv_kf.toml",
        "--estimators",
        "nope",
    ]);
    assert!(assert_fails(&r, 2).contains("cv-kf"));
}

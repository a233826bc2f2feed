//! `vdbench tune` (issue 17): the report, the TOML fragment, resume after an
//! interruption, and input errors. Short scenarios (10 s) and few runs keep
//! it quick; the method itself is tested in vdbench-sweep.

use crate::common::*;

/// Arguments of a small tuning run of naive-ca's linear jerk density over
/// two scenarios (leave one out), into `store`.
fn small(store: &std::path::Path, extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = [
        "tune",
        "scenarios/straight.toml",
        "scenarios/circle.toml",
        "--estimator",
        "naive-ca",
        "--set",
        "sim.duration_s=10",
        "--set",
        "estimators.naive-ca.process_noise.jerk_psd=[0.003,0.003,1e-6]",
        "--set",
        "metrics.steady_state_window_s=[2.0,10.0]",
        "--param",
        "process_noise.jerk_psd[0],process_noise.jerk_psd[1]=log:1e-3..10:3",
        "--runs",
        "2",
        "--jobs",
        "2",
        "--store",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    a.push(store.display().to_string());
    a.extend(extra.iter().map(|s| s.to_string()));
    a
}

#[test]
fn tune_reports_folds_and_writes_a_fragment_that_loads() {
    let dir = tempdir();
    let frag = dir.path().join("q.toml");
    let r = vdbench(small(
        &dir.path().join("store"),
        &["--write-to", frag.to_str().unwrap()],
    ));
    let out = assert_ok(&r);
    assert!(
        out.contains("| straight | `process_noise.jerk_psd[0],process_noise.jerk_psd[1]` = "),
        "{out}"
    );
    assert!(out.contains("| circle | "), "{out}");
    assert!(
        out.contains("**Held out, pooled over folds** (every run once, n = 4)"),
        "{out}"
    );
    assert!(out.contains("**Tuned on all data**"), "{out}");
    let text = read(&frag);
    assert!(
        text.contains("[estimators.naive-ca]\nprocess_noise.jerk_psd = ["),
        "{text}"
    );
    assert!(out.contains(&text), "the fragment is printed too");
    // The fragment pasted into a scenario is valid.
    let sc = dir.path().join("tuned.toml");
    std::fs::write(&sc, format!("name = \"tuned\"\n{text}")).unwrap();
    assert_ok(&vdbench(["check".as_ref(), sc.as_os_str()]));
}

#[test]
fn an_interrupted_tune_resumes_to_the_same_report() {
    let dir = tempdir();
    let store = dir.path().join("store");
    let full = vdbench(small(&dir.path().join("other"), &[]));
    let want = assert_ok(&full).to_string();
    let r = vdbench(small(&store, &["--stop-after-evals", "5"]));
    let err = assert_fails(&r, 1);
    assert!(
        err.contains("tune interrupted after") && err.contains("--resume"),
        "{err}"
    );
    let r = vdbench(small(&store, &["--resume"]));
    let got = assert_ok(&r);
    // Same numbers; only the evaluation counts differ.
    let strip = |s: &str| {
        s.lines()
            .filter(|l| !l.starts_with("Evaluations:"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(strip(got), strip(&want));
    assert!(!got.contains(", 0 loaded from the store"), "{got}");
}

#[test]
fn tune_input_errors_exit_2_and_say_why() {
    let dir = tempdir();
    let store = dir.path().join("s");
    let mut a = small(&store, &[]);
    let i = a
        .iter()
        .position(|x| x.starts_with("process_noise.jerk_psd[0],"))
        .unwrap();
    a[i] = "process_noise.jerk_psd[0]=log:-1..10:3".into();
    let err = assert_fails(&vdbench(&a), 2).to_string();
    assert!(err.contains("a log grid needs MIN > 0"), "{err}");
    // A path without a value to start from names the fix.
    let mut a = small(&store, &[]);
    a.remove(7);
    a.remove(7);
    let err = assert_fails(&vdbench(&a), 2).to_string();
    assert!(
        err.contains("has no value to start from")
            && err.contains("--set estimators.naive-ca.process_noise.jerk_psd=[…]"),
        "{err}"
    );
    // A negative grid value is refused before any run, by the estimator's own check.
    let mut a = small(&store, &[]);
    a[i] = "process_noise.jerk_psd[0]=lin:-1..1:3".into();
    let err = assert_fails(&vdbench(&a), 2).to_string();
    assert!(err.contains("value -1e0"), "{err}");
    let a = small(&store, &["--folds", "seeds:1"]);
    assert!(assert_fails(&vdbench(&a), 2).contains("--folds `seeds:1`"));
}

/// Tunes the cascade's heading jerk density over three values, the linear
/// axes' fixed: the tuning the real-log tests run.
const HEADING_JERK_TUNING: [&str; 6] = [
    "--estimator",
    "cascade",
    "--set",
    "estimators.cascade.body_q.jerk_psd=[0.003,0.003,1e-6]",
    "--param",
    "body_q.jerk_psd[2]=log:1e-6..1e-2:3",
];

#[test]
fn tune_folds_over_time_blocks_of_a_real_log() {
    let dir = tempdir();
    let mut a = vec![
        "tune",
        "--replay",
        "../shared/data/rtklibexplorer_drive_0708",
        "--blocks",
        "2",
        "--runs",
        "1",
    ];
    a.extend(HEADING_JERK_TUNING);
    a.extend([
        "--objective",
        "heading_rmse_deg",
        "--store",
        dir.path().to_str().unwrap(),
    ]);
    let r = vdbench(&a);
    let out = assert_ok(&r);
    assert!(
        out.contains("| rtklibexplorer_drive_0708 block 1/2 | "),
        "{out}"
    );
    assert!(
        out.contains("| rtklibexplorer_drive_0708 block 2/2 | "),
        "{out}"
    );
    assert!(out.contains("(every run once, n = 2)"), "{out}");
    // Scenarios and logs do not mix; blocks need exactly one log.
    let r = vdbench([
        "tune",
        "--replay",
        "a",
        "--replay",
        "b",
        "--blocks",
        "2",
        "--estimator",
        "cascade",
        "--param",
        "beta=lin:1..2:3",
    ]);
    assert!(assert_fails(&r, 2).contains("--blocks K (K >= 2) splits exactly one --replay log"));
}

/// `tune --replay` opens its logs as `vdbench replay` does
/// (`vdbench_study::replay::open_log`), with the same log flags: a ROS 2
/// `.db3` bag (its topics chosen by `--gnss-topic` / `--reference-topic`)
/// gives the report of the equivalent documented-CSV log, number for number.
#[test]
fn tune_replay_reads_a_ros2_db3_bag_like_its_csv() {
    let dir = tempdir();
    let fixtures = root().join("tests/fixtures/rosbag");
    let tune_on = |log: &std::path::Path, store: &str, extra: &[&str]| -> String {
        let mut a: Vec<String> = vec!["tune".into(), "--replay".into(), log.display().to_string()];
        a.extend(["--blocks", "2", "--runs", "2"].map(String::from));
        a.extend(HEADING_JERK_TUNING.map(String::from));
        a.extend(["--jobs", "2", "--store"].map(String::from));
        a.push(dir.path().join(store).display().to_string());
        a.extend(extra.iter().map(|s| s.to_string()));
        assert_ok(&vdbench(&a)).to_owned()
    };
    let csv = tune_on(&fixtures.join("drive_0708_slice_csv"), "csv", &[]);
    let bag = tune_on(
        &fixtures.join("drive_0708_slice_db3/drive_0708_slice_db3.db3"),
        "db3",
        &["--gnss-topic", "/gnss/fix", "--reference-topic", "/rtk/fix"],
    );
    assert!(csv.contains("| drive_0708_slice_csv block 1/2 | "), "{csv}");
    assert!(csv.contains("(every run once, n = 4)"), "{csv}");
    assert_eq!(
        bag.replace("drive_0708_slice_db3", "drive_0708_slice_csv"),
        csv
    );
    // A bag's topic flag on a log that is no bag is refused, as by replay.
    let r = vdbench([
        "tune",
        "--replay",
        fixtures.join("drive_0708_slice_csv").to_str().unwrap(),
        "--gnss-topic",
        "/gnss/fix",
        "--estimator",
        "cascade",
        "--param",
        "beta=lin:1..2:3",
    ]);
    assert!(assert_fails(&r, 2).contains("--gnss-topic applies to a bag"));
}

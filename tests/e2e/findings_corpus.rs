//! Issue 11's findings as a regression corpus: each test failed on the code
//! the issue was filed against and passes now. (Items owned elsewhere — log
//! cells of 1e308, gating, outage covariance — have their tests there.)

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use crate::common::{assert_fails, assert_ok, read, root, scenario, tempdir, vdbench};

fn check_set(set: &[&str]) -> crate::common::Run {
    let mut args = vec![
        "check".to_string(),
        scenario("straight.toml").display().to_string(),
    ];
    for s in set {
        args.push("--set".into());
        args.push((*s).into());
    }
    vdbench(args)
}

/// Exit 0 with NaN results: every extreme scenario of the issue is now
/// refused, naming the key and its range.
#[test]
fn extreme_scenarios_are_refused_with_their_range() {
    let cases: [(&[&str], &str); 7] = [
        (
            &["vehicle.mass_kg=1e-300"],
            "vehicle.mass_kg = 1e-300: must be in [0.01, 1000000] (kg)",
        ),
        (
            &["forcing[0].fx_n=1e300"],
            "forcing[0].fx_n = 1e300: must be in [-10000000, 10000000] (N)",
        ),
        (
            &["initial.r_dps=1e300"],
            "initial.r_dps = 1e300: must be in [-1145.916, 1145.916] (°/s)",
        ),
        (
            &["imu.bias.gyro_dps=1e6"],
            "imu.bias.gyro_dps = 1e6: must be in [-1145.916, 1145.916] (°/s)",
        ),
        (
            &["imu.accel_sigma_mps2=1e300"],
            "imu.accel_sigma_mps2 = 1e300: must be in [0, 1000] (m/s²)",
        ),
        (
            &["gnss.rate_hz=40"],
            "gnss.rate_hz = 40: must be <= imu.rate_hz / 2 (= 10 Hz",
        ),
        (
            &["vehicle.mass_kg=0.02"],
            "must be <= vehicle.mass_kg / vehicle.damping_sway_nspm (= 0.0005 s",
        ),
    ];
    for (set, want) in cases {
        let r = check_set(set);
        let err = assert_fails(&r, 2);
        assert!(err.contains(want), "{set:?}:\n{err}");
    }
}

/// An outage covering the whole run gave `0 GNSS fixes … GNSS RMSE NaN`.
#[test]
fn an_outage_over_the_whole_run_is_refused() {
    let dir = tempdir();
    let f = dir.path().join("dark.toml");
    let text =
        read(&scenario("straight.toml")) + "\n[[gnss.outages]]\nt_start_s = 0.0\nt_end_s = 60.0\n";
    std::fs::write(&f, text).unwrap();
    let r = vdbench(["check", f.to_str().unwrap()]);
    let err = assert_fails(&r, 2);
    assert!(
        err.contains(
            "gnss.outages[0].t_end_s = 60.0: must be outages that leave at least 2 GNSS fixes"
        ) && err.contains("these leave 1"),
        "{err}"
    );
}

/// `check` accepted 500,000 s, which then could not run (22 GB). The online
/// estimators now run in constant memory; ins-rts, which must keep its
/// history, has its own limit.
#[test]
fn the_longest_accepted_duration_is_one_that_runs() {
    let r = check_set(&["sim.duration_s=500000"]);
    let err = assert_fails(&r, 2);
    assert!(
        err.contains("sim.duration_s = 500000: must be <= 25000 s with ins-rts in estimators.run"),
        "{err}"
    );
    let ok = check_set(&[
        "sim.duration_s=500000",
        "estimators.run=[\"cascade\", \"naive-ca\", \"ins-ekf\"]",
    ]);
    assert_ok(&ok);
}

/// A 24 h run wrote 2.1 GB; `--write-every` thins the files while the
/// metrics still use every sample.
#[test]
fn write_every_thins_the_files_not_the_metrics() {
    let dir = tempdir();
    let (all, thin) = (dir.path().join("all"), dir.path().join("thin"));
    let s = scenario("straight.toml");
    let base = [
        "run",
        s.to_str().unwrap(),
        "--set",
        "sim.duration_s=20",
        "--set",
        "metrics.steady_state_window_s=[10, 20]",
    ];
    let mut a: Vec<&str> = base.to_vec();
    a.extend(["--out", all.to_str().unwrap()]);
    assert_ok(&vdbench(&a));
    let mut b: Vec<&str> = base.to_vec();
    b.extend(["--out", thin.to_str().unwrap(), "--write-every", "10"]);
    assert_ok(&vdbench(&b));
    assert_eq!(
        read(&all.join("metrics.json")),
        read(&thin.join("metrics.json"))
    );
    // 401 truth rows (20 s at 20 Hz) → rows 0, 10, …, 400: 41, plus the header.
    assert_eq!(read(&all.join("truth.csv")).lines().count(), 402);
    assert_eq!(read(&thin.join("truth.csv")).lines().count(), 42);
    let every_tenth: Vec<String> = read(&all.join("estimates/cascade.csv"))
        .lines()
        .skip(1)
        .step_by(10)
        .map(String::from)
        .collect();
    let thinned: Vec<String> = read(&thin.join("estimates/cascade.csv"))
        .lines()
        .skip(1)
        .map(String::from)
        .collect();
    assert_eq!(thinned, every_tenth);
    let zero = vdbench(["run", s.to_str().unwrap(), "--write-every", "0"]);
    assert_fails(&zero, 2);
}

fn tiny_sweep(dir: &Path) -> PathBuf {
    let text = format!(
        "name = \"tiny\"\nbase = {:?}\nestimators = [\"cascade\", \"ins-ekf\"]\n\
         metrics = [\"pos_rmse_m\"]\nruns = 2\nseed = 7\n\
         set = {{ \"sim.duration_s\" = 5.0, \"metrics.steady_state_window_s\" = [2.0, 5.0] }}\n\n[[axis]]\npath = \"gnss.rate_hz\"\nvalues = [1, 2]\n",
        scenario("straight.toml").display().to_string()
    );
    let f = dir.join("tiny.toml");
    std::fs::write(&f, text).unwrap();
    f
}

fn dev_full() -> Stdio {
    Stdio::from(
        File::options()
            .write(true)
            .open("/dev/full")
            .expect("/dev/full"),
    )
}

/// `sweep … 2>/dev/full` panicked (exit 101) before writing table.csv.
#[test]
fn sweep_with_a_full_stderr_writes_its_tables_and_exits_1() {
    if !Path::new("/dev/full").exists() {
        return;
    }
    let dir = tempdir();
    let f = tiny_sweep(dir.path());
    let out = dir.path().join("out");
    let status = Command::new(env!("CARGO_BIN_EXE_vdbench"))
        .args(["sweep", f.to_str().unwrap(), "--no-plots", "--jobs", "1"])
        .arg("--out")
        .arg(&out)
        .current_dir(root())
        .stdout(Stdio::null())
        .stderr(dev_full())
        .status()
        .unwrap();
    assert_eq!(status.code(), Some(1), "exit 1, not a panic (101)");
    let csv = read(&out.join("table.csv"));
    assert_eq!(csv.lines().count(), 1 + 2 * 2, "{csv}");
    assert!(out.join("table.md").exists());
}

/// `check bad.toml 2>/dev/full` exited 101.
#[test]
fn check_with_a_full_stderr_exits_2_without_a_panic() {
    if !Path::new("/dev/full").exists() {
        return;
    }
    let dir = tempdir();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "name = \"bad\"\n[vehicle]\nmass_kg = -1\n").unwrap();
    for files in [
        vec![bad.clone()],
        vec![bad.clone(), scenario("straight.toml")],
    ] {
        let status = Command::new(env!("CARGO_BIN_EXE_vdbench"))
            .arg("check")
            .args(&files)
            .stdout(Stdio::null())
            .stderr(dev_full())
            .status()
            .unwrap();
        assert_eq!(status.code(), Some(2), "{files:?}");
    }
}

/// SIGKILL in the write phase left `.table.csv.895.0.tmp` that later runs
/// never removed.
#[test]
fn stale_temp_files_of_dead_processes_are_removed_on_the_next_write() {
    let dir = tempdir();
    let out = dir.path().join("out");
    std::fs::create_dir_all(out.join("estimates")).unwrap();
    // No process has this id (above any pid_max).
    let stale = out.join(".truth.csv.4294967295.0.tmp");
    let stale_est = out.join("estimates/.cascade.csv.4294967295.3.tmp");
    let foreign = out.join("notes.tmp");
    for p in [&stale, &stale_est, &foreign] {
        std::fs::write(p, "x").unwrap();
    }
    let s = scenario("straight.toml");
    assert_ok(&vdbench([
        "run",
        s.to_str().unwrap(),
        "--set",
        "sim.duration_s=5",
        "--set",
        "metrics.steady_state_window_s=[2, 5]",
        "--estimators",
        "cascade",
        "--out",
        out.to_str().unwrap(),
    ]));
    if Path::new("/proc/self").exists() {
        assert!(
            !stale.exists() && !stale_est.exists(),
            "stale temp files stay"
        );
    }
    assert!(foreign.exists(), "a file that is not ours was removed");
    let hidden: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(hidden.is_empty(), "{hidden:?}");
}

/// The messages of the issue: a typo in `--set`, a number too large, a
/// sweep-file shape, a non-UTF-8 file, a typo in a key.
#[test]
fn messages_suggest_name_and_position() {
    let typo = check_set(&["gnss.rat_hz=2"]);
    let err = assert_fails(&typo, 2);
    assert!(err.contains("did you mean `gnss.rate_hz`?"), "{err}");
    assert!(err.len() < 400, "{} characters: {err}", err.len());

    let big = check_set(&["sim.duration_s=1e400"]);
    let err = assert_fails(&big, 2);
    assert!(err.contains("the number 1e400 is too large"), "{err}");
    assert!(!err.contains("wrong type"), "{err}");

    let dir = tempdir();
    let file_big = dir.path().join("big.toml");
    std::fs::write(&file_big, "name = \"x\"\n[vehicle]\nmass_kg = 1e400\n").unwrap();
    let err = assert_fails(&vdbench(["check", file_big.to_str().unwrap()]), 2).to_string();
    assert!(
        err.contains("big.toml:3:11:") && err.contains("the number 1e400 is too large"),
        "{err}"
    );

    let sweep = dir.path().join("ref.toml");
    std::fs::write(
        &sweep,
        format!(
            "name = \"t\"\nbase = {:?}\nruns = 2\nreference = 65\n[[axis]]\npath = \"gnss.rate_hz\"\nvalues = [1, 2]\n",
            scenario("straight.toml").display().to_string()
        ),
    )
    .unwrap();
    let err = assert_fails(&vdbench(["check", sweep.to_str().unwrap()]), 2).to_string();
    assert!(
        err.contains("reference = 65") && err.contains("a string or an array of strings"),
        "{err}"
    );
    assert!(!err.contains("untagged enum"), "{err}");

    let latin1 = dir.path().join("latin1.toml");
    std::fs::write(&latin1, b"name = \"x\"\ndescription = \"caf\xe9\"\n").unwrap();
    let err = assert_fails(&vdbench(["check", latin1.to_str().unwrap()]), 2).to_string();
    assert!(
        err.contains("latin1.toml:2:19:") && err.contains("not valid UTF-8 (byte offset 29"),
        "{err}"
    );

    let key = dir.path().join("key.toml");
    std::fs::write(&key, "name = \"x\"\n[vehicle]\nmas_kg = 3\n").unwrap();
    let err = assert_fails(&vdbench(["check", key.to_str().unwrap()]), 2).to_string();
    assert!(err.contains("did you mean `mass_kg`?"), "{err}");
}

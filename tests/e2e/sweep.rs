//! `vdbench sweep`, `calibrate-bias` and `claims` through the binary, on
//! tiny sweeps (10 s scenarios, a few runs) so that they stay fast.

use crate::common::{assert_fails, assert_ok, pos_of, read, root, scenario, tempdir, vdbench};
use std::path::{Path, PathBuf};

/// A tiny sweep over `cells` GNSS rates of a 10 s straight run.
fn tiny_sweep(dir: &Path, rates: &str) -> PathBuf {
    let base = scenario("straight.toml");
    let text = format!(
        "name = \"tiny\"\nbase = {:?}\nestimators = [\"cascade\", \"ins-ekf\"]\n\
         metrics = [\"pos_rmse_m\", \"vel_rmse_mps\", \"vel_ss_ratio\"]\nruns = 4\nseed = 7\n\
         reference = \"ins-ekf\"\n\
         set = {{ \"sim.duration_s\" = 10.0, \"metrics.steady_state_window_s\" = [5.0, 10.0] }}\n\n\
         [[axis]]\npath = \"gnss.rate_hz\"\nvalues = [{rates}]\n",
        base.display().to_string()
    );
    let f = dir.join("tiny.toml");
    std::fs::write(&f, text).expect("write sweep");
    f
}

fn sweep(file: &Path, out: &Path, extra: &[&str]) -> crate::common::Run {
    let mut args: Vec<String> = vec![
        "sweep".into(),
        file.display().to_string(),
        "--out".into(),
        out.display().to_string(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    vdbench(args)
}

#[test]
fn one_and_two_jobs_give_byte_identical_tables() {
    let dir = tempdir();
    let f = tiny_sweep(dir.path(), "1, 2, 4");
    let (a, b) = (dir.path().join("j1"), dir.path().join("j2"));
    let out = assert_ok(&sweep(&f, &a, &["--jobs", "1", "--no-plots"])).to_string();
    assert_ok(&sweep(&f, &b, &["--jobs", "2", "--no-plots"]));
    for name in [
        "table.csv",
        "paired.csv",
        "axis_paired.csv",
        "bound.csv",
        "crb.csv",
        "steps_paired.csv",
        "table.md",
    ] {
        let (x, y) = (read(&a.join(name)), read(&b.join(name)));
        assert!(!x.is_empty(), "{name} is empty");
        assert_eq!(x, y, "{name} differs between 1 and 2 jobs");
    }
    // The long table: 3 cells × 2 estimators × 3 metrics, plus the header.
    let csv = read(&a.join("table.csv"));
    assert_eq!(csv.lines().count(), 1 + 3 * 2 * 3, "{csv}");
    assert!(
        csv.starts_with(
            "gnss.rate_hz,estimator,metric,mean,std,median,ci_low,ci_high,n,n_nan,n_failed\n"
        ),
        "{csv}"
    );
    assert!(csv.contains("\n2,cascade,vel_rmse_mps,"), "{csv}");
    // table.md is printed on stdout too.
    assert!(out.starts_with("# Sweep `tiny`"), "{out}");
    assert!(out.contains("## Differences along `gnss.rate_hz`"), "{out}");
    // Consecutive steps 1 → 2 → 4: two steps × 2 estimators × 3 metrics.
    let steps = read(&a.join("steps_paired.csv"));
    assert_eq!(steps.lines().count(), 1 + 2 * 2 * 3, "{steps}");
    // Issue 12: the sweep's meta.json says which code made it.
    let meta: serde_json::Value = serde_json::from_str(&read(&a.join("meta.json"))).unwrap();
    assert!(meta["provenance"]["git_revision"].is_string(), "{meta}");
    assert!(meta["provenance"]["inputs_fnv1a64"].is_string(), "{meta}");
    // The floor: one row per cell and estimator, efficiency = floor² / mean(RMSE²).
    let crb = read(&a.join("crb.csv"));
    assert_eq!(crb.lines().count(), 1 + 3 * 2, "{crb}");
    assert!(
        crb.starts_with("gnss.rate_hz,estimator,floor_pos_rmse_m,efficiency_pos_rmse_m,"),
        "{crb}"
    );
    assert!(out.contains("## Floor (causal Cramér–Rao bound"), "{out}");
    let paired = read(&a.join("paired.csv"));
    assert!(
        paired.contains("\n1,cascade,ins-ekf,pos_rmse_m,"),
        "{paired}"
    );
}

#[test]
fn resume_after_an_interruption_gives_the_uninterrupted_table() {
    let dir = tempdir();
    let f = tiny_sweep(dir.path(), "1, 2, 4");
    let full = dir.path().join("full");
    let cut = dir.path().join("cut");
    assert_ok(&sweep(&f, &full, &["--jobs", "2"]));
    // Interrupted after the first complete cell (as Ctrl-C would).
    let r = sweep(
        &f,
        &cut,
        &["--jobs", "1", "--no-plots", "--stop-after-cells", "1"],
    );
    let err = assert_fails(&r, 1);
    assert!(err.contains("interrupted: 1 of 3 cells complete"), "{err}");
    assert!(err.contains("--resume"), "{err}");
    assert!(
        !cut.join("table.csv").exists(),
        "an interrupted sweep wrote a table"
    );
    let stored = std::fs::read_dir(cut.join("store").join("cells"))
        .expect("store")
        .count();
    assert_eq!(stored, 1, "one finished cell is kept");
    // Resume: the stored cell is loaded, the other two computed.
    let r = sweep(&f, &cut, &["--jobs", "2", "--resume"]);
    assert_ok(&r);
    assert!(
        r.stderr.contains("8 computed, 1 cells loaded"),
        "{}",
        r.stderr
    );
    for name in ["table.csv", "paired.csv", "axis_paired.csv"] {
        assert_eq!(read(&full.join(name)), read(&cut.join(name)), "{name}");
    }
    // Without --resume the store is cleared and everything recomputed.
    let r = sweep(&f, &cut, &["--jobs", "2", "--no-plots"]);
    assert_ok(&r);
    assert!(
        r.stderr.contains("12 computed, 0 cells loaded"),
        "{}",
        r.stderr
    );
    // One plot per metric, PNG and SVG.
    for m in ["pos_rmse_m", "vel_rmse_mps", "vel_ss_ratio"] {
        for ext in ["png", "svg"] {
            let p = full.join(format!("{m}.{ext}"));
            assert!(
                std::fs::metadata(&p)
                    .map(|m| m.len() > 1000)
                    .unwrap_or(false),
                "{}",
                p.display()
            );
        }
    }
}

/// Sweep-file errors name the file, line and column, through `check` and `sweep`.
#[test]
fn sweep_file_errors_are_positioned() {
    let dir = tempdir();
    let base = format!(
        "base = {:?}\nruns = 2\n",
        scenario("straight.toml").display().to_string()
    );
    let cases: [(&str, String, &str, &str); 4] = [
        (
            "unknown path",
            format!("{base}[[axis]]\npath = \"gnss.rate\"\nvalues = [1, 2]\n"),
            "\"gnss.rate\"",
            "axis[0].path = \"gnss.rate\": must be a scenario config path",
        ),
        (
            "bad range",
            format!("{base}[[axis]]\npath = \"estimators.cascade.beta\"\nrange = {{ start = 1.6, stop = 1.0, step = 0.05 }}\n"),
            "stop = 1.0",
            "axis[0].range.stop",
        ),
        (
            "unknown metric",
            format!("{base}metrics = [\"vel_rmse_mps\", \"speed_error\"]\n"),
            "\"speed_error\"",
            "metrics[1] = \"speed_error\": must be one of pos_rmse_m, dr_rmse_m,",
        ),
        (
            "invalid cell",
            format!("{base}[[axis]]\npath = \"gnss.rate_hz\"\nvalues = [1, 0]\n"),
            "0]",
            "axis[0].values[1] = 0: cell 1 (gnss.rate_hz = 0) is not a valid scenario",
        ),
    ];
    for (what, text, needle, message) in cases {
        let f = dir.path().join("bad.toml");
        std::fs::write(&f, &text).unwrap();
        let (line, col) = pos_of(&text, needle);
        let (line, col) = if what == "bad range" {
            (line, col + "stop = ".len())
        } else {
            (line, col)
        };
        let prefix = format!("{}:{line}:{col}: ", f.display());
        for cmd in ["check", "sweep"] {
            let r = vdbench([cmd.as_ref(), f.as_os_str()]);
            let err = assert_fails(&r, 2);
            assert!(
                err.contains(&format!("{prefix}{message}")),
                "{what} via {cmd}: want `{prefix}{message}` in:\n{err}"
            );
        }
    }
    // The unknown path suggests the nearest valid one and names its
    // neighbours, not every path of the schema (issue 11).
    let f = dir.path().join("bad.toml");
    std::fs::write(
        &f,
        format!("{base}[[axis]]\npath = \"gnss.rate\"\nvalues = [1]\n"),
    )
    .unwrap();
    let err = vdbench(["check".as_ref(), f.as_os_str()]).stderr;
    assert!(
        err.contains("did you mean `gnss.rate_hz`? valid paths under `gnss`: ")
            && !err.contains("vehicle.mass_kg"),
        "{err}"
    );
    // The scenario's own message follows the cell's position.
    std::fs::write(
        &f,
        format!("{base}[[axis]]\npath = \"gnss.rate_hz\"\nvalues = [1, 0]\n"),
    )
    .unwrap();
    let err = vdbench(["check".as_ref(), f.as_os_str()]).stderr;
    assert!(err.contains("gnss.rate_hz = 0: must be > 0"), "{err}");
}

#[test]
fn the_bundled_sweep_files_are_valid_and_have_enough_runs() {
    let dir = root().join("scenarios").join("sweeps");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("scenarios/sweeps")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    for want in [
        "gnss_rate",
        "moving_mean_n",
        "beta_fbf",
        "beta_straight",
        "gain_profile_circle",
    ] {
        assert!(
            files
                .iter()
                .any(|f| f.file_stem().is_some_and(|s| s == want)),
            "{want}.toml missing"
        );
    }
    for f in &files {
        let out = assert_ok(&vdbench(["check".as_ref(), f.as_os_str()])).to_string();
        let runs: usize = out
            .split(" runs;")
            .next()
            .and_then(|s| s.rsplit(' ').next())
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("no run count in {out}"));
        assert!(runs >= 200, "{}: {runs} runs", f.display());
    }
}

#[test]
fn calibrate_bias_prints_a_beta() {
    let dir = tempdir();
    let out = dir.path().join("cal");
    let r = vdbench([
        "calibrate-bias".as_ref(),
        scenario("straight.toml").as_os_str(),
        "--runs".as_ref(),
        "3".as_ref(),
        "--jobs".as_ref(),
        "2".as_ref(),
        "--set".as_ref(),
        "sim.duration_s=10".as_ref(),
        "--set".as_ref(),
        "metrics.steady_state_window_s=[5.0, 10.0]".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    let text = assert_ok(&r);
    let line = text
        .lines()
        .find(|l| l.starts_with("β* = "))
        .unwrap_or_else(|| panic!("{text}"));
    let beta: f64 = line["β* = ".len()..]
        .split_whitespace()
        .next()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    // The grid 0.80 … 2.00 is extended past an edge minimum, to 0.05 … 4.00 at most.
    assert!((0.05..=4.0).contains(&beta), "{beta}");
    assert!(text.contains("95 % CI of β*: ["), "{text}");
    assert!(text.contains("thesis β = 1.35"), "{text}");
    // At least the 25 grid rows, plus the golden-section steps.
    assert!(
        text.lines().filter(|l| l.starts_with("grid ")).count() >= 25,
        "{text}"
    );
    assert!(
        text.lines().filter(|l| l.starts_with("golden ")).count() >= 2,
        "{text}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&read(&out.join("calibration.json"))).expect("json");
    assert!(
        (json["beta_star"].as_f64().unwrap_or(f64::NAN) - beta).abs() < 1e-4,
        "{json}"
    );
}

#[test]
fn claims_without_tables_say_so() {
    let dir = tempdir();
    let out = dir.path().join("CLAIMS.md");
    let r = vdbench([
        "claims".as_ref(),
        "--tables".as_ref(),
        dir.path().join("none").as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert_ok(&r);
    let md = read(&out);
    for n in 1..=6 {
        assert!(md.contains(&format!("| {n} | not evaluated (")), "{md}");
    }
}

/// A real SIGINT (what Ctrl-C sends): finished cells are kept, the command
/// says how to resume and exits 1.
#[cfg(unix)]
#[test]
fn ctrl_c_keeps_finished_cells_and_says_how_to_resume() {
    use std::process::{Command, Stdio};
    use std::time::{Duration, Instant};
    let dir = tempdir();
    // Long enough (60 cells) that the signal arrives before the end.
    let rates: Vec<String> = (1..=60)
        .map(|k| format!("{}", 0.5 + 0.125 * k as f64))
        .collect();
    let f = tiny_sweep(dir.path(), &rates.join(", "));
    let out = dir.path().join("out");
    let child = Command::new(env!("CARGO_BIN_EXE_vdbench"))
        .args([
            "sweep".as_ref(),
            f.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ])
        .args(["--jobs", "1", "--no-plots", "--runs", "20"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn vdbench");
    let cells = out.join("store").join("cells");
    let start = Instant::now();
    while std::fs::read_dir(&cells).map_or(0, |d| d.count()) == 0 {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no cell finished"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let sent = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(sent.success());
    let r: crate::common::Run = child.wait_with_output().expect("wait").into();
    let err = assert_fails(&r, 1);
    assert!(err.contains("interrupted: "), "{err}");
    assert!(err.contains(" of 60 cells complete"), "{err}");
    assert!(err.contains("--resume"), "{err}");
    assert!(!out.join("table.csv").exists());
    assert!(std::fs::read_dir(&cells).map_or(0, |d| d.count()) >= 1);
}

/// Issue 12 (CI check): `vdbench claims` regenerates the committed
/// results/CLAIMS.md byte for byte from the committed tables, so a hand edit
/// of CLAIMS.md (or a table changed without regenerating it) fails here.
#[test]
fn committed_claims_md_is_regenerated_byte_for_byte() {
    let dir = tempdir();
    let out = dir.path().join("CLAIMS.md");
    let tables = root().join("results").join("tables");
    assert_ok(&vdbench([
        "claims".as_ref(),
        "--tables".as_ref(),
        tables.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]));
    let committed = read(&root().join("results").join("CLAIMS.md"));
    let regenerated = read(&out);
    assert!(
        committed == regenerated,
        "results/CLAIMS.md differs from `vdbench claims --tables results/tables` \
         (edited by hand, or a table changed without regenerating it); first differing line: {:?}",
        committed
            .lines()
            .zip(regenerated.lines())
            .find(|(a, b)| a != b)
    );
}

//! `vdbench sweep --keep-going` (issue 13): an external estimator that
//! crashes for odd seeds only, next to ins-ekf. With the flag the sweep goes
//! on: the failed (run, estimator) pairs are counted in `n_failed`, left out
//! of the means and pairs, named in failed.csv and in a warning, and
//! ins-ekf's numbers are those of a sweep without the bad estimator; the
//! failures survive the resume store, shards and `sweep merge`. Without the
//! flag the sweep fails with the estimator, the seed and its message.

use crate::common::{assert_fails, assert_ok, read, root, tempdir, vdbench};
use std::path::{Path, PathBuf};

/// Refuses odd seeds (exit 3 with a message on stderr); otherwise runs the
/// example constant-velocity KF on the same input.
const ODD_SEEDS_PY: &str = r#"import io, runpy, sys
head = []
for line in sys.stdin:
    head.append(line)
    if line.strip() == "end_header":
        break
seed = [l.split("=", 1)[1].strip() for l in head if l.startswith("seed=")][0]
if int(seed) % 2 == 1:
    sys.stderr.write("odd seed %s refused\n" % seed)
    sys.exit(3)
sys.stdin = io.StringIO("".join(head) + sys.stdin.read())
sys.argv = ["cv_kf.py"]
runpy.run_path(CV_KF_PY, run_name="__main__")
"#;

/// Writes the bad estimator, a scenario declaring it, and two sweeps: with
/// the bad estimator (`bad.toml`) and without it (`good.toml`).
fn setup(dir: &Path) -> (PathBuf, PathBuf) {
    let script = dir.join("odd_seeds.py");
    let cv_kf = root().join("examples/external/cv_kf.py");
    let text = ODD_SEEDS_PY.replace("CV_KF_PY", &format!("{:?}", cv_kf.display().to_string()));
    std::fs::write(&script, text).expect("write script");
    let base = read(&root().join("examples/external/cv_kf.toml"));
    let command = "command = [\"python3\", \"examples/external/cv_kf.py\"]";
    assert!(base.contains(command), "the example declares cv-kf");
    let scenario = base.replace(
        command,
        &format!(
            "command = [\"python3\", {:?}]",
            script.display().to_string()
        ),
    );
    std::fs::write(dir.join("odd.toml"), scenario).expect("write scenario");
    let sweep = |name: &str, estimators: &str| {
        let text = format!(
            "name = \"{name}\"\nbase = \"odd.toml\"\nestimators = [{estimators}]\n\
             metrics = [\"pos_rmse_m\", \"vel_rmse_mps\"]\nruns = 4\nseed = 1\n\
             reference = \"ins-ekf\"\nset = {{ \"sim.duration_s\" = 20.0, \"metrics.steady_state_window_s\" = [10.0, 20.0] }}\n\n\
             [[axis]]\npath = \"gnss.rate_hz\"\nvalues = [1, 2]\n"
        );
        let f = dir.join(format!("{name}.toml"));
        std::fs::write(&f, text).expect("write sweep");
        f
    };
    (
        sweep("bad", "\"ins-ekf\", \"cv-kf\""),
        sweep("good", "\"ins-ekf\""),
    )
}

fn sweep(file: &Path, out: &Path, extra: &[&str]) -> crate::common::Run {
    let mut args = vec![
        "sweep".to_string(),
        file.display().to_string(),
        "--out".into(),
        out.display().to_string(),
        "--no-plots".into(),
        "--jobs".into(),
        "2".into(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    vdbench(args)
}

/// The rows of a long CSV whose estimator column (index 1) is `est`.
fn rows_of(csv: &str, est: &str) -> Vec<String> {
    csv.lines()
        .filter(|l| l.split(',').nth(1) == Some(est))
        .map(String::from)
        .collect()
}

/// Field `k` of a CSV line (no quoted fields in these rows).
fn field(line: &str, k: usize) -> &str {
    line.split(',').nth(k).unwrap_or("")
}

#[test]
fn keep_going_counts_failed_runs_and_leaves_the_others_untouched() {
    let dir = tempdir();
    let (bad, good) = setup(dir.path());
    let out = dir.path().join("kept");
    let r = sweep(&bad, &out, &["--keep-going"]);
    assert_ok(&r);
    for part in [
        "warning: 4 of 16 (run, estimator) pairs failed (--keep-going)",
        "estimator cv-kf, seed 1 (gnss.rate_hz = 1)",
        "odd seed 1 refused",
        "failed.csv",
    ] {
        assert!(r.stderr.contains(part), "`{part}` missing: {}", r.stderr);
    }
    let table = read(&out.join("table.csv"));
    assert!(
        table.starts_with(
            "gnss.rate_hz,estimator,metric,mean,std,median,ci_low,ci_high,n,n_nan,n_failed\n"
        ),
        "{table}"
    );
    // Seeds 1–4: 1 and 3 fail in each cell; the even ones are scored.
    let cv = rows_of(&table, "cv-kf");
    assert_eq!(cv.len(), 4, "{table}");
    for row in &cv {
        assert_eq!(
            (field(row, 8), field(row, 9), field(row, 10)),
            ("2", "2", "2"),
            "{row}"
        );
        assert!(
            field(row, 3).parse::<f64>().is_ok_and(f64::is_finite),
            "{row}"
        );
    }
    // ins-ekf: the very rows of a sweep without the bad estimator.
    let plain = dir.path().join("plain");
    assert_ok(&sweep(&good, &plain, &[]));
    let ins = rows_of(&table, "ins-ekf");
    assert_eq!(ins.len(), 4);
    assert_eq!(ins, rows_of(&read(&plain.join("table.csv")), "ins-ekf"));
    assert!(ins.iter().all(|r| r.ends_with(",4,0,0")), "{ins:?}");
    assert!(!plain.join("failed.csv").exists());
    // Pairs exist only for the seeds where both ran.
    let paired = read(&out.join("paired.csv"));
    let pairs = rows_of(&paired, "cv-kf");
    assert_eq!(pairs.len(), 4, "{paired}");
    assert!(pairs.iter().all(|r| r.ends_with(",2,2,2")), "{pairs:?}");
    // failed.csv names every failure, in grid order.
    let failed = read(&out.join("failed.csv"));
    let lines: Vec<&str> = failed.lines().collect();
    assert_eq!(lines[0], "gnss.rate_hz,estimator,seed,message");
    // (The messages are quoted and span lines: the stderr tail.)
    let located: Vec<(&str, &str)> = lines[1..]
        .iter()
        .filter(|l| field(l, 1) == "cv-kf")
        .map(|l| (field(l, 0), field(l, 2)))
        .collect();
    assert!(failed.contains("odd seed 3 refused"), "{failed}");
    assert_eq!(located, [("1", "1"), ("1", "3"), ("2", "1"), ("2", "3")]);
    let md = read(&out.join("table.md"));
    assert!(
        md.contains("| gnss.rate_hz | estimator | n_failed |"),
        "{md}"
    );

    // Without --keep-going: the first failure stops the sweep, named.
    let r = sweep(&bad, &dir.path().join("fast"), &[]);
    let err = assert_fails(&r, 1);
    for part in ["estimator cv-kf", "odd seed", "refused"] {
        assert!(err.contains(part), "`{part}` missing: {err}");
    }
    assert!(err.contains("seed 1") || err.contains("seed 3"), "{err}");
    assert!(!dir.path().join("fast").join("table.csv").exists());
}

#[test]
fn failures_survive_resume_shards_and_merge() {
    let dir = tempdir();
    let (bad, _) = setup(dir.path());
    let whole = dir.path().join("whole");
    assert_ok(&sweep(&bad, &whole, &["--keep-going"]));
    let files = ["table.csv", "paired.csv", "failed.csv", "table.md"];
    // Stored failures without --keep-going fail as fresh ones would.
    let err = assert_fails(&sweep(&bad, &whole, &["--resume"]), 1).to_string();
    assert!(
        err.contains("a stored cell has a failed run: estimator cv-kf, seed 1"),
        "{err}"
    );

    // Resume: one cell computed, then the rest; the same tables.
    let cut = dir.path().join("cut");
    let r = sweep(&bad, &cut, &["--keep-going", "--stop-after-cells", "1"]);
    assert_fails(&r, 1);
    assert_ok(&sweep(&bad, &cut, &["--resume", "--keep-going"]));
    for name in files {
        assert_eq!(
            read(&whole.join(name)),
            read(&cut.join(name)),
            "{name} after resume"
        );
    }

    // Two shards with --keep-going, merged: byte-identical tables.
    let shards = dir.path().join("shards");
    for k in 0..2 {
        assert_ok(&vdbench([
            "sweep".to_string(),
            bad.display().to_string(),
            "--shard".into(),
            format!("{k}/2"),
            "--shard-dir".into(),
            shards.display().to_string(),
            "--jobs".into(),
            "1".into(),
            "--keep-going".into(),
        ]));
    }
    let merged = dir.path().join("merged");
    let r = vdbench([
        "sweep".to_string(),
        "merge".into(),
        shards.display().to_string(),
        "--out".into(),
        merged.display().to_string(),
        "--no-plots".into(),
    ]);
    assert_ok(&r);
    assert!(r.stderr.contains("warning: 4 of 16"), "{}", r.stderr);
    for name in files {
        assert_eq!(
            read(&whole.join(name)),
            read(&merged.join(name)),
            "{name} after merge"
        );
    }
}

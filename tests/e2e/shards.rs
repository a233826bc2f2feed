//! `vdbench sweep --shard K/N` and `vdbench sweep merge` through the binary:
//! the merged tables and plots are byte-identical to an unsharded run, and a
//! bad shard set is refused with the shard named (issue 14).

use crate::common::{assert_fails, assert_ok, read, scenario, tempdir, vdbench};
use std::path::{Path, PathBuf};

/// A tiny two-axis sweep (3 × 2 cells × 3 runs of a 10 s straight run).
fn tiny_sweep(dir: &Path) -> PathBuf {
    let text = format!(
        "name = \"tiny_shards\"\nbase = {:?}\nestimators = [\"cascade\", \"ins-ekf\"]\n\
         metrics = [\"pos_rmse_m\", \"vel_rmse_mps\"]\nruns = 3\nseed = 11\n\
         reference = \"ins-ekf\"\n\
         set = {{ \"sim.duration_s\" = 10.0, \"metrics.steady_state_window_s\" = [5.0, 10.0] }}\n\n\
         [[axis]]\npath = \"gnss.sigma_m\"\nvalues = [1.0, 2.5]\n\n\
         [[axis]]\npath = \"gnss.rate_hz\"\nvalues = [1, 2, 4]\n",
        scenario("straight.toml").display().to_string()
    );
    let f = dir.join("tiny_shards.toml");
    std::fs::write(&f, text).expect("write sweep");
    f
}

fn run_shards(file: &Path, shard_dir: &Path, count: usize) {
    for k in 0..count {
        let r = vdbench([
            "sweep".to_string(),
            file.display().to_string(),
            "--shard".into(),
            format!("{k}/{count}"),
            "--shard-dir".into(),
            shard_dir.display().to_string(),
            "--jobs".into(),
            "1".into(),
        ]);
        assert_ok(&r);
    }
}

fn merge(shard_dir: &Path, out: &Path, extra: &[&str]) -> crate::common::Run {
    let mut args = vec![
        "sweep".to_string(),
        "merge".into(),
        shard_dir.display().to_string(),
        "--out".into(),
        out.display().to_string(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    vdbench(args)
}

fn files_of(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("output dir")
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn merged_shards_are_byte_identical_to_one_run_for_1_2_3_7_shards() {
    let dir = tempdir();
    let f = tiny_sweep(dir.path());
    let whole = dir.path().join("whole");
    assert_ok(&vdbench([
        "sweep".to_string(),
        f.display().to_string(),
        "--out".into(),
        whole.display().to_string(),
        "--jobs".into(),
        "2".into(),
    ]));
    let names = files_of(&whole);
    for must in [
        "table.csv",
        "table.md",
        "paired.csv",
        "meta.json",
        "pos_rmse_m.png",
    ] {
        assert!(names.iter().any(|n| n == must), "{must} not in {names:?}");
    }
    for count in [1, 2, 3, 7] {
        let shards = dir.path().join(format!("shards{count}"));
        run_shards(&f, &shards, count);
        let out = dir.path().join(format!("merged{count}"));
        // Plots are compared for one shard count (rendering is the slow part).
        let extra: &[&str] = if count == 3 { &[] } else { &["--no-plots"] };
        let stdout = assert_ok(&merge(&shards, &out, extra)).to_string();
        assert!(stdout.contains("# Sweep `tiny_shards`"), "{stdout}");
        for name in files_of(&out) {
            let (a, b) = (
                std::fs::read(whole.join(&name)).expect("whole"),
                std::fs::read(out.join(&name)).expect("merged"),
            );
            assert!(a == b, "{name} differs after merging {count} shards");
        }
        if count == 3 {
            assert_eq!(files_of(&out), names, "merged with plots writes every file");
        }
    }
}

#[test]
fn a_bad_shard_set_is_refused_with_the_shard_named() {
    let dir = tempdir();
    let f = tiny_sweep(dir.path());
    let shards = dir.path().join("shards");
    run_shards(&f, &shards, 4);
    let out = dir.path().join("out");
    // Missing shard 2.
    let kept = shards.join("shard-0002-of-0004.json");
    let text = read(&kept);
    std::fs::remove_file(&kept).expect("rm");
    let err = assert_fails(&merge(&shards, &out, &["--no-plots"]), 2).to_string();
    assert!(err.contains("missing shard(s) 2 of 4"), "{err}");
    assert!(
        !out.join("table.csv").exists(),
        "nothing written on refusal"
    );
    // A truncated shard (a task killed while copying).
    std::fs::write(&kept, &text[..text.len() / 2]).expect("write");
    let err = assert_fails(&merge(&shards, &out, &["--no-plots"]), 2).to_string();
    assert!(err.contains("shard-0002-of-0004.json is unusable"), "{err}");
    // Restored: the merge works; then the sweep file changes under it.
    std::fs::write(&kept, &text).expect("write");
    assert_ok(&merge(&shards, &out, &["--no-plots"]));
    let changed = read(&f).replace("seed = 11", "seed = 12");
    std::fs::write(&f, changed).expect("write");
    let err = assert_fails(&merge(&shards, &out, &["--no-plots"]), 2).to_string();
    assert!(err.contains("changed since the shards were made"), "{err}");
    // Bad --shard text names the accepted form.
    let r = vdbench([
        "sweep".to_string(),
        f.display().to_string(),
        "--shard".into(),
        "4/4".into(),
    ]);
    let err = assert_fails(&r, 2).to_string();
    assert!(err.contains("expected K/N with 0 ≤ K < N"), "{err}");
}

#[test]
fn shard_index_from_slurm_and_kubernetes_environments() {
    let dir = tempdir();
    let f = tiny_sweep(dir.path());
    let run_env = |env: &[(&str, &str)], extra: &[&str], sub: &str| {
        let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_vdbench"));
        cmd.arg("sweep")
            .arg(&f)
            .arg("--shard-dir")
            .arg(dir.path().join(sub));
        cmd.args(extra).envs(env.iter().copied());
        crate::common::Run::from(cmd.output().expect("runs"))
    };
    for id in ["1", "2"] {
        let r = run_env(
            &[
                ("SLURM_ARRAY_TASK_ID", id),
                ("SLURM_ARRAY_TASK_MIN", "1"),
                ("SLURM_ARRAY_TASK_COUNT", "2"),
            ],
            &["--shard-from", "slurm"],
            "slurm",
        );
        assert_ok(&r);
    }
    assert!(dir.path().join("slurm/shard-0000-of-0002.json").exists());
    assert!(dir.path().join("slurm/shard-0001-of-0002.json").exists());
    let r = run_env(
        &[("JOB_COMPLETION_INDEX", "0")],
        &["--shard-from", "env:JOB_COMPLETION_INDEX", "--shards", "3"],
        "k8s",
    );
    assert_ok(&r);
    assert!(dir.path().join("k8s/shard-0000-of-0003.json").exists());
    let r = run_env(&[], &["--shard-from", "slurm"], "none");
    let err = assert_fails(&r, 2).to_string();
    assert!(err.contains("SLURM_ARRAY_TASK_ID"), "{err}");
}

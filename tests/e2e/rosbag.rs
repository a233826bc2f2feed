//! `vdbench replay BAG.mcap` (issue 16): the committed fixture bag, written
//! by an independent writer (PyPI rosbags,
//! tests/fixtures/rosbag/make_bags.py), replays to the same metrics as the
//! same slice of the drive in the documented CSV format; `--list`; topic
//! choice and bad-bag errors (exit 2, the listing, no panic); and the
//! `--mcap` export of `run` and `replay`, read back with the `mcap` crate
//! and, when python3 has it, the PyPI `mcap` reader
//! (tests/fixtures/rosbag/check_export.py).

use std::collections::BTreeMap;
use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::{assert_fails, assert_ok, read, root, scenario, tempdir, vdbench, Run};

fn bag() -> PathBuf {
    root().join("tests/fixtures/rosbag/drive_0708_slice_mcap/drive_0708_slice_mcap.mcap")
}

/// `vdbench replay` of the fixture bag with its GNSS and reference topics
/// named (its two NavSatFix topics could each be either), then `more`.
fn replay_bag(more: &[&OsStr]) -> Run {
    let b = bag();
    let mut args: Vec<&OsStr> = vec![
        "replay".as_ref(),
        b.as_os_str(),
        "--gnss-topic".as_ref(),
        "/gnss/fix".as_ref(),
        "--reference-topic".as_ref(),
        "/rtk/fix".as_ref(),
    ];
    args.extend(more);
    vdbench(args)
}

pub(crate) fn csv_dir() -> PathBuf {
    root().join("tests/fixtures/rosbag/drive_0708_slice_csv")
}

/// Every number of a metrics.json, by its path (`estimators.cascade.pos_rmse_m`).
pub(crate) fn numbers(v: &serde_json::Value, path: &str, out: &mut BTreeMap<String, Option<f64>>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                numbers(x, &format!("{path}.{k}"), out);
            }
        }
        serde_json::Value::Number(n) => {
            out.insert(path.into(), n.as_f64());
        }
        serde_json::Value::Null => {
            out.insert(path.into(), None);
        }
        _ => {}
    }
}

pub(crate) fn metrics(dir: &Path) -> BTreeMap<String, Option<f64>> {
    let v: serde_json::Value = serde_json::from_str(&read(&dir.join("metrics.json"))).unwrap();
    let mut out = BTreeMap::new();
    numbers(&v["estimators"], "estimators", &mut out);
    numbers(&v["gnss_rmse_m"], "gnss_rmse_m", &mut out);
    out
}

#[test]
fn the_bag_replays_to_the_metrics_of_the_same_data_as_csv() {
    let tmp = tempdir();
    let (from_bag, from_csv) = (tmp.path().join("bag"), tmp.path().join("csv"));
    let out = assert_ok(&replay_bag(&["--out".as_ref(), from_bag.as_os_str()])).to_owned();
    assert!(
        out.contains("format: ROS 2 bag (MCAP, CDR) drive_0708_slice_mcap.mcap"),
        "{out}"
    );
    assert_ok(&vdbench([
        "replay".as_ref(),
        csv_dir().as_os_str(),
        "--out".as_ref(),
        from_csv.as_os_str(),
    ]));
    let (a, c) = (metrics(&from_bag), metrics(&from_csv));
    assert_eq!(a.keys().collect::<Vec<_>>(), c.keys().collect::<Vec<_>>());
    assert!(a.len() > 40, "{} metrics", a.len());
    for (k, va) in &a {
        match (va, &c[k]) {
            (Some(x), Some(y)) => assert!((x - y).abs() <= 1e-9, "{k}: bag {x}, CSV {y}"),
            (x, y) => assert_eq!(x, y, "{k}"),
        }
    }
    // The estimators ran: the metrics are finite numbers, not all null.
    assert!(a["estimators.cascade.pos_rmse_m"].is_some_and(f64::is_finite));
}

#[test]
fn list_prints_topics_types_counts_and_rates() {
    let b = bag();
    let out = assert_ok(&vdbench([
        "replay".as_ref(),
        b.as_os_str(),
        "--list".as_ref(),
    ]))
    .to_owned();
    for want in [
        "/imu/data  sensor_msgs/msg/Imu",
        "/gnss/fix  sensor_msgs/msg/NavSatFix       201       4.00",
        "4999      99.97",
        "--reference-topic",
    ] {
        assert!(out.contains(want), "`{want}` not in:\n{out}");
    }
}

#[test]
fn an_ambiguous_missing_or_wrong_topic_prints_the_listing_and_exits_2() {
    let b = bag();
    let r = vdbench(["replay".as_ref(), b.as_os_str()]);
    let e = assert_fails(&r, 2);
    assert!(e.contains("several topics could be the GNSS input (/gnss/fix, /rtk/fix): choose one with --gnss-topic"), "{e}");
    assert!(
        e.contains("/imu/data  sensor_msgs/msg/Imu"),
        "the listing: {e}"
    );
    // (log, flag, value, what the error says; "" for only the exit status).
    let csv = csv_dir();
    for (log, flag, value, says) in [
        (&b, "--imu-topic", "/gnss/fix", "topic /gnss/fix has type sensor_msgs/msg/NavSatFix; --imu-topic needs sensor_msgs/msg/Imu"),
        (&csv, "--gnss-topic", "/fix", "--gnss-topic applies to a bag"),
        (&b, "--imu-mount-rpy-deg", "0,0", ""),
    ] {
        let r = vdbench([
            "replay".as_ref(),
            log.as_os_str(),
            flag.as_ref(),
            value.as_ref(),
        ]);
        let e = assert_fails(&r, 2);
        assert!(e.contains(says), "{flag} {value}: {e}");
    }
}

#[test]
fn a_truncated_or_corrupt_bag_is_a_clear_error() {
    let tmp = tempdir();
    let bytes = std::fs::read(bag()).unwrap();
    for (name, data) in [
        ("cut.mcap", bytes[..bytes.len() / 2].to_vec()),
        ("flipped.mcap", {
            let mut b = bytes.clone();
            b[2] ^= 0xFF; // the magic: its chunks are uncompressed, without CRCs
            b
        }),
        ("empty.mcap", Vec::new()),
    ] {
        let p = tmp.path().join(name);
        std::fs::write(&p, data).unwrap();
        for extra in [
            &["--list"][..],
            &["--gnss-topic", "/gnss/fix", "--reference-topic", "/rtk/fix"][..],
        ] {
            let mut args: Vec<&std::ffi::OsStr> = vec!["replay".as_ref(), p.as_os_str()];
            args.extend(extra.iter().map(std::ffi::OsStr::new));
            let r = vdbench(args);
            let e = assert_fails(&r, 2);
            assert!(
                e.contains(name) && e.contains("not a readable MCAP file"),
                "{name}: {e}"
            );
        }
    }
}

/// Reads an export with the `mcap` crate: messages per topic.
fn topic_counts(path: &Path) -> BTreeMap<String, usize> {
    let bytes = std::fs::read(path).unwrap();
    let mut counts = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        *counts.entry(m.unwrap().channel.topic.clone()).or_insert(0) += 1;
    }
    counts
}

fn csv_rows(path: &Path) -> usize {
    read(path).lines().count() - 1
}

/// The PyPI reader's check. In CI (`CI` set; `.ci/run` installs PyPI
/// `mcap`) a missing python3 or module fails the test; elsewhere it is
/// skipped with a printed reason.
fn python_check(mcap: &Path, run_dir: &Path) {
    let script = root().join("tests/fixtures/rosbag/check_export.py");
    let skip = |why: String| {
        assert!(
            std::env::var_os("CI").is_none(),
            "the PyPI mcap check cannot run in CI: {why}"
        );
        println!("skipping the PyPI mcap check: {why}");
    };
    match Command::new("python3")
        .arg(&script)
        .arg(mcap)
        .arg(run_dir)
        .output()
    {
        Err(e) => skip(format!("python3 not runnable ({e})")),
        Ok(o) if o.status.code() == Some(3) => {
            skip(String::from_utf8_lossy(&o.stdout).trim().to_string())
        }
        Ok(o) => {
            let text = format!(
                "{}{}",
                String::from_utf8_lossy(&o.stdout),
                String::from_utf8_lossy(&o.stderr)
            );
            assert!(o.status.success(), "check_export.py:\n{text}");
            assert!(text.starts_with("ok: "), "{text}");
            println!("{}", text.trim());
        }
    }
}

#[test]
fn run_mcap_reads_back_with_the_counts_of_the_csv_files() {
    let tmp = tempdir();
    let (dir, file) = (tmp.path().join("run"), tmp.path().join("straight.mcap"));
    let s = scenario("straight.toml");
    let out = assert_ok(&vdbench([
        "run".as_ref(),
        s.as_os_str(),
        "--estimators".as_ref(),
        "cascade,ins-ekf".as_ref(),
        "--out".as_ref(),
        dir.as_os_str(),
        "--mcap".as_ref(),
        file.as_os_str(),
    ]))
    .to_owned();
    assert!(
        out.contains("wrote 11 files"),
        "the 10 files and the MCAP: {out}"
    );
    let c = topic_counts(&file);
    let truth = csv_rows(&dir.join("truth.csv"));
    assert!(truth > 100);
    assert_eq!(c["/truth/pose"], truth);
    assert_eq!(c["/gnss/fix"], csv_rows(&dir.join("gnss.csv")));
    assert_eq!(c["/imu"], csv_rows(&dir.join("imu.csv")));
    for n in ["cascade", "ins-ekf"] {
        let est = csv_rows(&dir.join(format!("estimates/{n}.csv")));
        for s in ["pose", "state", "covariance", "error"] {
            assert_eq!(c[&format!("/estimators/{n}/{s}")], est, "{n} {s}");
        }
    }
    assert_eq!(
        c["/estimators/cascade/diagnostics"],
        c["/estimators/cascade/state"]
    );
    assert!(!c.contains_key("/estimators/ins-ekf/diagnostics"));
    python_check(&file, &dir);
}

#[test]
fn replay_mcap_reads_back_with_the_first_seeds_files() {
    let tmp = tempdir();
    let (dir, file) = (tmp.path().join("replay"), tmp.path().join("replay.mcap"));
    assert_ok(&replay_bag(&[
        "--estimators".as_ref(),
        "cascade,es-ins".as_ref(),
        "--out".as_ref(),
        dir.as_os_str(),
        "--mcap".as_ref(),
        file.as_os_str(),
    ]));
    let c = topic_counts(&file);
    assert_eq!(c["/truth/pose"], csv_rows(&dir.join("truth.csv")));
    assert_eq!(c["/gnss/fix"], csv_rows(&dir.join("gnss.csv")));
    assert_eq!(c["/imu"], csv_rows(&dir.join("imu.csv")));
    assert_eq!(
        c["/estimators/es-ins/pose"],
        csv_rows(&dir.join("estimates/es-ins.csv"))
    );
    python_check(&file, &dir);
}

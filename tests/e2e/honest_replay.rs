//! Issue 22, "Real robots, for real": three properties of `vdbench replay`
//! that cannot be gamed, on the shared drive and on the ROS 2 fixture's
//! data, through the real binary.
//!
//! (i) The reference reaches only the scorer: changed in any way (shifted,
//!     rotated, noised, cut after a time, removed), every estimate file
//!     stays byte-identical. For the shared drive, whose only position
//!     source is its RTK track, the equivalent: its replay gives the same
//!     estimates as a replay of its degraded fixes written out as the log's
//!     GNSS (`--export-log`) beside the track as the reference.
//! (ii) Causal: the log cut at T leaves every online estimate before T
//!     byte-identical (ins-rts, a smoother, is not online).
//! (iii) A log without a reference replays ("not scored"), and `vdbench
//!     score` of its estimates against the reference gives the metrics of
//!     the replay with it.

use crate::common::*;
use std::path::{Path, PathBuf};

fn drive_dir() -> PathBuf {
    let p = root().join("../shared/data/rtklibexplorer_drive_0708");
    assert!(
        p.join("gnss_1934_sf.pos").is_file(),
        "shared drive missing at {}",
        p.display()
    );
    p
}

/// The CSV twin of the ROS 2 fixture bag (the same data).
fn bag_csv_dir() -> PathBuf {
    root().join("tests/fixtures/rosbag/drive_0708_slice_csv")
}

const ONLINE: [&str; 4] = ["es-ins", "ins-ekf", "cascade", "naive-ca"];

/// `vdbench replay LOG` with the online estimators and `--out OUT`.
fn replay_args(log: &Path, out: &Path, extra: &[&str]) -> Vec<std::ffi::OsString> {
    let mut args: Vec<std::ffi::OsString> = vec!["replay".into(), log.into()];
    args.extend(
        [
            "--estimators",
            "es-ins,ins-ekf,cascade,naive-ca",
            "--vehicle",
            "wheeled",
        ]
        .map(Into::into),
    );
    args.extend(extra.iter().map(Into::into));
    args.extend(["--out".into(), out.into()]);
    args
}

fn replay(log: &Path, out: &Path, extra: &[&str]) -> String {
    assert_ok(&vdbench(replay_args(log, out, extra))).to_string()
}

fn estimates(out: &Path, name: &str) -> String {
    read(&out.join("estimates").join(format!("{name}.csv")))
}

fn assert_same_estimates(a: &Path, b: &Path, what: &str) {
    for name in ONLINE {
        let (x, y) = (estimates(a, name), estimates(b, name));
        assert!(
            x.lines().count() > 100,
            "{what}: {name} has too few estimates"
        );
        assert!(x == y, "{what}: {name}'s estimates differ");
    }
}

/// Rewrites a position CSV (t_s first, then x/y or lat/lon columns) row by
/// row: `f(t_s, row)` returns the new row, or None to drop it.
fn rewrite(src: &Path, dst: &Path, f: impl Fn(f64, &[String]) -> Option<Vec<String>>) {
    let text = read(src);
    let mut lines = text.lines();
    let mut out = String::from(lines.next().unwrap());
    out.push('\n');
    for l in lines {
        let cells: Vec<String> = l.split(',').map(str::to_string).collect();
        let t: f64 = cells[0].parse().unwrap();
        if let Some(c) = f(t, &cells) {
            out.push_str(&c.join(","));
            out.push('\n');
        }
    }
    std::fs::write(dst, out).unwrap();
}

fn copy_log(src: &Path, dst: &Path) {
    std::fs::create_dir_all(dst).unwrap();
    for f in ["gnss.csv", "imu.csv"] {
        std::fs::copy(src.join(f), dst.join(f)).unwrap();
    }
}

/// A row edit of [`rewrite`]: (t_s, cells) → the new cells, or None to drop the row.
type RowEdit = dyn Fn(f64, &[String]) -> Option<Vec<String>>;

/// The reference changes of (i), applied to a geodetic reference.csv:
/// shifted 10 m north after a time, rotated (heading + 0.3 rad about the
/// first fix), noised, cut after a time.
fn changed_references(log: &Path, tmp: &Path, t_mid: f64) -> Vec<(String, PathBuf)> {
    let src = log.join("reference.csv");
    let deg_per_m = 1.0 / 111_000.0;
    let first: Vec<f64> = read(&src)
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .take(3)
        .map(|c| c.parse().unwrap())
        .collect();
    let cases: Vec<(&str, Box<RowEdit>)> = vec![
        (
            "shifted 10 m north after t_mid",
            Box::new(move |t, c| {
                let mut c = c.to_vec();
                if t > t_mid {
                    let lat: f64 = c[1].parse().unwrap();
                    c[1] = format!("{}", lat + 10.0 * deg_per_m);
                }
                Some(c)
            }),
        ),
        (
            "rotated by 0.3 rad",
            Box::new(move |_, c| {
                let mut c = c.to_vec();
                let (lat, lon): (f64, f64) = (c[1].parse().unwrap(), c[2].parse().unwrap());
                let (dn, de) = (lat - first[1], lon - first[2]);
                let (s, co) = 0.3f64.sin_cos();
                c[1] = format!("{}", first[1] + co * dn + s * de);
                c[2] = format!("{}", first[2] - s * dn + co * de);
                Some(c)
            }),
        ),
        (
            "noised",
            Box::new(move |t, c| {
                let mut c = c.to_vec();
                let lat: f64 = c[1].parse().unwrap();
                c[1] = format!("{}", lat + 3.0 * deg_per_m * (t * 7.3).sin());
                Some(c)
            }),
        ),
        (
            "cut after t_mid",
            Box::new(move |t, c| (t <= t_mid).then(|| c.to_vec())),
        ),
    ];
    cases
        .into_iter()
        .enumerate()
        .map(|(k, (name, f))| {
            let dir = tmp.join(format!("ref{k}"));
            copy_log(log, &dir);
            rewrite(&src, &dir.join("reference.csv"), f);
            (name.to_string(), dir)
        })
        .collect()
}

/// The reference cut after t_mid covers less than 90 % of the span: the
/// replay refuses to score it; every other change replays.
fn check_reference_changes(log: &Path, base_out: &Path, tmp: &Path, t_mid_rel: f64) {
    let t0: f64 = read(&log.join("gnss.csv"))
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    for (name, dir) in changed_references(log, tmp, t0 + t_mid_rel) {
        let out = dir.join("out");
        let r = vdbench(replay_args(&dir, &out, &[]));
        if name.starts_with("cut") && r.code == Some(2) {
            assert!(r.stderr.contains("reference"), "{}", r.stderr);
            continue;
        }
        assert_ok(&r);
        assert_same_estimates(base_out, &out, &name);
    }
    // Removed: not scored, and the estimates are the same.
    let dir = tmp.join("noref");
    copy_log(log, &dir);
    let out = dir.join("out");
    let stdout = replay(&dir, &out, &[]);
    assert!(stdout.contains("not scored"), "{stdout}");
    assert_same_estimates(base_out, &out, "reference removed");
}

#[test]
fn the_shared_drive_replays_as_its_degraded_fixes_written_out() {
    let tmp = tempdir();
    let (out, exported) = (tmp.path().join("drive"), tmp.path().join("log"));
    let stdout = replay(
        &drive_dir(),
        &out,
        &["--export-log", exported.to_str().unwrap()],
    );
    assert!(
        stdout.contains("GNSS: degraded from the log's RTK-grade track"),
        "{stdout}"
    );
    let out2 = tmp.path().join("as_csv");
    // Default flags: a log with a separate reference replays its GNSS as
    // recorded (these are not RTK fixes: nothing may be added to them).
    let stdout2 = replay(&exported, &out2, &[]);
    assert!(stdout2.contains("GNSS: as recorded"), "{stdout2}");
    assert_same_estimates(&out, &out2, "degraded fixes written out");
    // The same metrics too: the reference is the RTK track either way.
    let metrics = |d: &Path| -> serde_json::Value {
        let v: serde_json::Value = serde_json::from_str(&read(&d.join("metrics.json"))).unwrap();
        serde_json::json!([v["gnss_rmse_m"], v["estimators"]])
    };
    assert_eq!(metrics(&out), metrics(&out2));
    // And that log's reference changed in any way changes no estimate.
    check_reference_changes(&exported, &out2, tmp.path(), 300.0);
}

#[test]
fn the_bag_fixtures_reference_reaches_no_estimate() {
    let tmp = tempdir();
    let out = tmp.path().join("base");
    // The fixture's GNSS is RTK-grade (1 cm): replayed as recorded beside
    // its separate reference.
    let stdout = replay(&bag_csv_dir(), &out, &["--mount-yaw", "fixed"]);
    assert!(stdout.contains("GNSS: as recorded"), "{stdout}");
    // Its mount is stated (fixed), so the changes run on the same front end.
    let tmp2 = tempdir();
    for (name, dir) in changed_references(&bag_csv_dir(), tmp2.path(), 0.0) {
        if name.starts_with("cut") {
            continue;
        }
        let o = dir.join("out");
        replay(&dir, &o, &["--mount-yaw", "fixed"]);
        assert_same_estimates(&out, &o, &name);
    }
}

/// The estimate lines of `a` whose time is before `t_s`.
fn before(text: &str, t_s: f64) -> Vec<&str> {
    text.lines()
        .skip(1)
        .filter(|l| {
            l.split(',')
                .next()
                .and_then(|t| t.parse::<f64>().ok())
                .is_some_and(|t| t < t_s)
        })
        .collect()
}

#[test]
fn a_log_cut_at_t_leaves_every_online_estimate_before_t_unchanged() {
    let tmp = tempdir();
    let full = tmp.path().join("full");
    replay(&drive_dir(), &full, &[]);
    for cut_s in [120.0, 330.0] {
        let out = tmp.path().join(format!("cut{cut_s}"));
        replay(&drive_dir(), &out, &["--max-duration", &cut_s.to_string()]);
        for name in ONLINE {
            let (a, b) = (estimates(&full, name), estimates(&out, name));
            // The last estimate of the cut run sits at T itself.
            let (pa, pb) = (before(&a, cut_s - 0.01), before(&b, cut_s - 0.01));
            assert!(
                pa.len() > 100,
                "{name}: {} estimates before {cut_s} s",
                pa.len()
            );
            assert_eq!(pa.len(), pb.len(), "{name} cut at {cut_s} s: counts differ");
            assert!(
                pa == pb,
                "{name} cut at {cut_s} s: an estimate before the cut changed"
            );
        }
    }
}

#[test]
fn a_log_without_reference_replays_and_scores_later_to_the_same_metrics() {
    let tmp = tempdir();
    let exported = tmp.path().join("log");
    replay(
        &drive_dir(),
        &tmp.path().join("first"),
        &["--export-log", exported.to_str().unwrap()],
    );
    let with_ref = tmp.path().join("with");
    replay(&exported, &with_ref, &["--gnss", "as-recorded"]);
    let noref = tmp.path().join("noref");
    copy_log(&exported, &noref);
    let out = noref.join("out");
    let stdout = replay(&noref, &out, &["--gnss", "as-recorded"]);
    assert!(stdout.contains("not scored"), "{stdout}");
    let m: serde_json::Value = serde_json::from_str(&read(&out.join("metrics.json"))).unwrap();
    assert_eq!(m["scored"], false, "{m}");
    let replayed: serde_json::Value =
        serde_json::from_str(&read(&with_ref.join("metrics.json"))).unwrap();
    for name in ["es-ins", "ins-ekf"] {
        let json = tmp.path().join(format!("{name}.score.json"));
        let est = out.join("estimates").join(format!("{name}.csv"));
        assert_ok(&vdbench([
            "score".as_ref(),
            est.as_os_str(),
            "--truth".as_ref(),
            with_ref.as_os_str(),
            "--associate".as_ref(),
            "interpolate".as_ref(),
            "--json".as_ref(),
            json.as_os_str(),
        ]));
        let scored: serde_json::Value = serde_json::from_str(&read(&json)).unwrap();
        for metric in [
            "pos_rmse_m",
            "dr_rmse_m",
            "vel_rmse_mps",
            "heading_rmse_deg",
            "nees_pos",
        ] {
            let a = replayed["estimators"][name][metric].as_f64().unwrap();
            let b = scored["estimators"]
                .as_object()
                .and_then(|m| m.values().next())
                .and_then(|v| v[metric].as_f64())
                .unwrap_or_else(|| panic!("{name} {metric}: {scored}"));
            assert!(
                (a - b).abs() <= 1e-9 * a.abs().max(1.0),
                "{name} {metric}: replay {a}, score {b}"
            );
        }
    }
}

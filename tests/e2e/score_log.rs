//! `vdbench score TRAJ --log LOG`: a raw log's reference, read by the
//! replay's `open_log` with the replay's log flags, gives exactly the
//! numbers of `score TRAJ --truth DIR` on `vdbench replay LOG --out DIR`
//! (ROS 2 .db3 with a NavSatFix reference, ROS 1 .bag with an Odometry
//! reference, an RTKLIB log with the robot's own u-blox receiver), also for
//! a trajectory stamped on the log's own clock.

use crate::common::{assert_fails, assert_ok, read, root, tempdir, vdbench};
use serde_json::Value;
use std::path::Path;

/// `vdbench replay LOG FLAGS --out DIR`.
fn replay(log: &Path, flags: &[&str], dir: &Path) {
    let mut a = vec!["replay".to_string(), log.display().to_string()];
    a.extend(flags.iter().map(|s| s.to_string()));
    a.extend(["--out".to_string(), dir.display().to_string()]);
    assert_ok(&vdbench(a));
}

/// `vdbench score TRAJ AGAINST…` and the metrics of the JSON it wrote
/// (the file names it quotes left out).
fn score(traj: &Path, against: &[String], json: &Path) -> Value {
    let mut a = vec!["score".to_string(), traj.display().to_string()];
    a.extend(against.iter().cloned());
    a.extend(["--json".to_string(), json.display().to_string()]);
    let out = assert_ok(&vdbench(a)).to_string();
    assert!(out.contains("pos_rmse_m"), "{out}");
    let mut v: Value = serde_json::from_str(&read(json)).expect("json");
    for k in ["truth", "gnss", "trajectory"] {
        v.as_object_mut().unwrap().remove(k);
    }
    v
}

fn args(s: &[&str]) -> Vec<String> {
    s.iter().map(|a| a.to_string()).collect()
}

/// Scores `estimates/<name>.csv` of a replay of `log` both ways.
fn both_ways(log: &Path, flags: &[&str], name: &str) {
    let dir = tempdir();
    let out = dir.path().join("replay");
    replay(log, flags, &out);
    let traj = out.join(format!("estimates/{name}.csv"));
    let by_dir = score(
        &traj,
        &args(&["--truth", out.to_str().unwrap()]),
        &dir.path().join("a.json"),
    );
    let mut against = args(&["--log", log.to_str().unwrap()]);
    against.extend(args(flags));
    let by_log = score(&traj, &against, &dir.path().join("b.json"));
    assert_eq!(by_log, by_dir, "{}", log.display());
    let m = &by_log["estimators"][name];
    assert!(m["pos_rmse_m"].as_f64().unwrap() > 0.0, "{m}");
    assert!(m["coverage"].as_f64().unwrap() > 0.9, "{m}");
}

#[test]
fn a_bag_scores_as_its_replay_directory() {
    let fixtures = root().join("tests/fixtures/rosbag");
    both_ways(
        &fixtures.join("drive_0708_slice_db3/drive_0708_slice_db3.db3"),
        &["--gnss-topic", "/gnss/fix", "--reference-topic", "/rtk/fix"],
        "cascade",
    );
    // A local-frame reference (Odometry): the frame fitted to the GNSS for
    // scoring, as the replay fits it.
    both_ways(
        &fixtures.join("drive_0708_slice_odom.bag"),
        &["--gnss-topic", "/gnss/fix", "--reference-topic", "/odom"],
        "ins-ekf",
    );
}

/// The walk's receiver log as recorded, es-ins on a free vehicle; its
/// estimates restamped on the log's GPST clock score the same with
/// `--trajectory-clock log`, and without it are refused with the hint.
#[test]
fn a_trajectory_on_the_log_clock_scores_as_on_the_replay_clock() {
    let walk = root().join("../shared/data/rtklibexplorer_walk_0827");
    let ubx = walk.join("gnss_1730.ubx");
    let flags = ["--vehicle", "free", "--gnss-file", ubx.to_str().unwrap()];
    let dir = tempdir();
    let out = dir.path().join("replay");
    replay(&walk, &flags, &out);
    let frontend = read(&out.join("frontend.txt"));
    let t0: f64 = frontend
        .split("t0 = ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no t0 in {frontend}"));
    assert!(t0 > 1.7e9, "GPST seconds: {t0}");
    let csv = read(&out.join("estimates/es-ins.csv"));
    let mut lines = csv.lines();
    let mut shifted = format!("{}\n", lines.next().unwrap());
    for line in lines {
        let (t, rest) = line.split_once(',').unwrap();
        let t: f64 = t.parse().unwrap();
        shifted.push_str(&format!("{},{rest}\n", t + t0));
    }
    let log_clock = dir.path().join("es-ins.csv");
    std::fs::write(&log_clock, shifted).unwrap();

    let by_dir = score(
        &out.join("estimates/es-ins.csv"),
        &args(&["--truth", out.to_str().unwrap()]),
        &dir.path().join("a.json"),
    );
    let mut against = args(&["--log", walk.to_str().unwrap(), "--trajectory-clock", "log"]);
    against.extend(args(&flags));
    assert_eq!(
        score(&log_clock, &against, &dir.path().join("b.json")),
        by_dir
    );

    let mut plain = vec![
        "score".to_string(),
        log_clock.display().to_string(),
        "--log".into(),
        walk.display().to_string(),
    ];
    plain.extend(args(&flags));
    let err = assert_fails(&vdbench(plain), 2).to_string();
    assert!(err.contains("pass --trajectory-clock log"), "{err}");
}

#[test]
fn log_flags_need_a_log() {
    let dir = tempdir();
    let traj = dir.path().join("t.csv");
    std::fs::write(&traj, "t_s,x_m,y_m\n0,0,0\n").unwrap();
    let r = vdbench([
        "score",
        traj.to_str().unwrap(),
        "--truth",
        traj.to_str().unwrap(),
        "--imu-topic",
        "/imu",
    ]);
    assert!(assert_fails(&r, 2).contains("apply to --log, not to --truth"));
    let r = vdbench(["score", traj.to_str().unwrap(), "--trajectory-clock", "log"]);
    assert_fails(&r, 2);
    let r = vdbench(["score", traj.to_str().unwrap()]);
    assert!(assert_fails(&r, 2).contains("--truth"));
}

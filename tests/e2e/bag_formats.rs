//! Every bag storage a robot writes (issue 23), replayed by the real
//! binary: the same slice of the drive as a ROS 2 bag directory (MCAP and
//! SQLite), a bare `.db3`, a ROS 1 `.bag` (lz4), all written by PyPI
//! `rosbags` (tests/fixtures/rosbag/make_bags.py), replays to the metrics
//! of the documented CSV to 1e-9; a `nav_msgs/Odometry` reference in a
//! stated local frame and a `geometry_msgs/PoseStamped` one in an unknown
//! frame (fitted to the GNSS, scoring only) score like the NavSatFix
//! reference; a simulation-time bag replays; a damaged file of each
//! storage exits 2 naming the file, never a panic.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};

use crate::common::{assert_fails, assert_ok, root, tempdir, vdbench};
use crate::rosbag::{csv_dir, metrics};

fn fixture(name: &str) -> PathBuf {
    root().join("tests/fixtures/rosbag").join(name)
}

/// Replays `log` with `extra` flags into `out`; returns stdout.
fn replay(log: &Path, extra: &[&str], out: &Path) -> String {
    let mut args: Vec<&OsStr> = vec!["replay".as_ref(), log.as_os_str()];
    args.extend(extra.iter().map(OsStr::new));
    args.extend(["--out".as_ref(), out.as_os_str()]);
    assert_ok(&vdbench(args)).to_owned()
}

const RTK_TOPICS: [&str; 4] = ["--gnss-topic", "/gnss/fix", "--reference-topic", "/rtk/fix"];

#[test]
fn every_storage_replays_to_the_metrics_of_the_csv() {
    let tmp = tempdir();
    let from_csv = tmp.path().join("csv");
    replay(&csv_dir(), &[], &from_csv);
    let want = metrics(&from_csv);
    assert!(want.len() > 40, "{} metrics", want.len());
    for (name, format) in [
        ("drive_0708_slice_db3", "ROS 2 bag (SQLite .db3, CDR)"),
        (
            "drive_0708_slice_db3/drive_0708_slice_db3.db3",
            "ROS 2 bag (SQLite .db3, CDR)",
        ),
        ("drive_0708_slice_mcap", "ROS 2 bag (MCAP, CDR)"),
        ("drive_0708_slice.bag", "ROS 1 bag (format 2.0)"),
    ] {
        let out = tmp.path().join(name.replace('/', "_"));
        let stdout = replay(&fixture(name), &RTK_TOPICS, &out);
        assert!(
            stdout.contains(&format!("format: {format}")),
            "{name}: {stdout}"
        );
        let got = metrics(&out);
        assert_eq!(
            got.keys().collect::<Vec<_>>(),
            want.keys().collect::<Vec<_>>(),
            "{name}"
        );
        for (k, g) in &got {
            match (g, &want[k]) {
                (Some(x), Some(y)) => {
                    assert!((x - y).abs() <= 1e-9, "{name}: {k}: bag {x}, CSV {y}")
                }
                (x, y) => assert_eq!(x, y, "{name}: {k}"),
            }
        }
    }
}

/// The metrics a local-frame reference can reproduce: horizontal
/// position (make_bags.py writes z = 0, so the reference has no vertical
/// motion and the velocity metrics differ by ~1 %).
const HORIZONTAL: [&str; 3] = [
    "estimators.es-ins.pos_rmse_m",
    "estimators.ins-ekf.pos_rmse_m",
    "estimators.cascade.pos_rmse_m",
];

#[test]
fn odometry_and_pose_references_score_like_the_navsatfix_reference() {
    let tmp = tempdir();
    let est = ["--estimators", "es-ins,ins-ekf,cascade"];
    let rtk = tmp.path().join("rtk");
    let mut flags: Vec<&str> = RTK_TOPICS.to_vec();
    flags.extend(est);
    replay(&fixture("drive_0708_slice.bag"), &flags, &rtk);
    let want = metrics(&rtk);

    // Odometry in ENU at a stated origin: placed exactly.
    let odom = tmp.path().join("odom");
    let mut flags = vec![
        "--reference-topic",
        "/odom",
        "--reference-origin",
        "40.0966,-105.1474,1600",
    ];
    flags.extend(est);
    let stdout = replay(&fixture("drive_0708_slice_odom.bag"), &flags, &odom);
    assert!(stdout.contains("reference"), "{stdout}");
    let got = metrics(&odom);
    for k in HORIZONTAL {
        let (g, w) = (got[k].unwrap(), want[k].unwrap());
        // Measured: ≤ 6e-8 relative (the stated origin is the one
        // make_bags.py used; what is left is the height the frame lacks).
        assert!((g - w).abs() <= 1e-6 * w, "odometry {k}: {g} vs {w}");
    }

    // PoseStamped in a frame turned 30° and shifted: a 2D rigid fit to
    // the GNSS places it (scoring only).
    let pose = tmp.path().join("pose");
    let mut flags = vec!["--reference-topic", "/pose"];
    flags.extend(est);
    let stdout = replay(&fixture("drive_0708_slice_pose.bag"), &flags, &pose);
    let fit = std::fs::read_to_string(pose.join("frontend.txt")).unwrap();
    assert!(fit.contains("yaw"), "the fit's note: {fit}\n{stdout}");
    let got = metrics(&pose);
    for k in HORIZONTAL {
        let (g, w) = (got[k].unwrap(), want[k].unwrap());
        // Measured: ≤ 6e-8 relative: this fixture's GNSS is the RTK track
        // itself, so the fit is exact to well under a millimetre; on a
        // receiver's own fixes it is good to their noise over the track.
        assert!((g - w).abs() <= 1e-6 * w, "pose {k}: {g} vs {w}");
    }
}

#[test]
fn a_simulation_time_bag_replays_like_the_wall_clock_one() {
    let tmp = tempdir();
    let (wall, sim) = (tmp.path().join("wall"), tmp.path().join("sim"));
    replay(&fixture("drive_0708_slice.bag"), &RTK_TOPICS, &wall);
    let stdout = replay(&fixture("drive_0708_slice_simtime.bag"), &RTK_TOPICS, &sim);
    let notes = std::fs::read_to_string(sim.join("frontend.txt")).unwrap();
    assert!(notes.contains("simulation time"), "{notes}\n{stdout}");
    let (a, b) = (metrics(&wall), metrics(&sim));
    for (k, x) in &a {
        match (x, &b[k]) {
            (Some(x), Some(y)) => assert!((x - y).abs() <= 1e-9, "{k}: {x} vs {y}"),
            (x, y) => assert_eq!(x, y, "{k}"),
        }
    }
}

#[test]
fn a_damaged_file_of_every_storage_exits_2_naming_it() {
    let tmp = tempdir();
    for (src, name) in [
        ("drive_0708_slice.bag", "cut.bag"),
        ("drive_0708_slice_db3/drive_0708_slice_db3.db3", "cut.db3"),
        (
            "drive_0708_slice_mcap/drive_0708_slice_mcap.mcap",
            "cut.mcap",
        ),
    ] {
        let bytes = std::fs::read(fixture(src)).unwrap();
        let p = tmp.path().join(name);
        std::fs::write(&p, &bytes[..bytes.len() / 3]).unwrap();
        let mut args: Vec<&OsStr> = vec!["replay".as_ref(), p.as_os_str()];
        args.extend(RTK_TOPICS.iter().map(OsStr::new));
        let e = assert_fails(&vdbench(args), 2).to_owned();
        assert!(e.contains(name), "{name}: {e}");
    }
    // A bag directory whose metadata.yaml names a compression.
    let dir = tmp.path().join("compressed");
    std::fs::create_dir(&dir).unwrap();
    let src = fixture("drive_0708_slice_db3");
    for f in std::fs::read_dir(&src).unwrap() {
        let f = f.unwrap().path();
        std::fs::copy(&f, dir.join(f.file_name().unwrap())).unwrap();
    }
    let meta = dir.join("metadata.yaml");
    let text = std::fs::read_to_string(&meta).unwrap();
    let text = text.replace("compression_format: \"\"", "compression_format: zstd");
    let text = text.replace("compression_format: ''", "compression_format: zstd");
    std::fs::write(&meta, text).unwrap();
    let mut args: Vec<&OsStr> = vec!["replay".as_ref(), dir.as_os_str()];
    args.extend(RTK_TOPICS.iter().map(OsStr::new));
    let e = assert_fails(&vdbench(args), 2).to_owned();
    assert!(
        e.contains("metadata.yaml") && e.contains("decompress"),
        "{e}"
    );
}

#[test]
fn a_receiver_log_beside_a_log_on_an_unknown_clock_needs_a_stated_offset() {
    let ubx = root().join("../shared/data/rtklibexplorer_walk_0827/gnss_1730.ubx");
    let tmp = tempdir();
    let out = tmp.path().join("o");
    // The CSV's t_s has no known relation to GPS time: the offset is asked for.
    let base = |extra: &[&str]| {
        let mut args: Vec<&OsStr> = vec![
            "replay".as_ref(),
            csv_dir().into_os_string().leak(),
            "--gnss-file".as_ref(),
            ubx.as_os_str(),
        ];
        args.extend(extra.iter().map(OsStr::new));
        args.extend(["--out".as_ref(), out.as_os_str()]);
        vdbench(args)
    };
    let e = assert_fails(&base(&[]), 2).to_owned();
    assert!(
        e.contains("gnss_1730.ubx") && e.contains("--gnss-time-offset SECONDS"),
        "{e}"
    );
    // A stated offset that puts the fixes outside the IMU's span is refused
    // with both spans.
    let e = assert_fails(&base(&["--gnss-time-offset", "-1e9"]), 2).to_owned();
    assert!(
        e.contains("do not overlap") && e.contains("the IMU 0.0"),
        "{e}"
    );
}

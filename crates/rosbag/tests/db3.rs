// The reader's errors are RosbagError, large as in the library (lib.rs).
#![allow(clippy::result_large_err)]
// std math is fine in tests: only production code must give the same bits
// on every machine (issue 14, clippy.toml).
#![allow(clippy::disallowed_methods)]
//! ROS 2 `.db3` bags (rosbag2's SQLite storage) and bag directories: bad
//! ones — truncated, corrupt, not a bag, a wrong type, stamps going
//! backwards, NaN — are errors naming the file, topic, message index and
//! field, never a panic; a split bag directory reads as one bag.

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use rusqlite::Connection;
use vdbench_rosbag::msgs::{type_name, Header, Imu, NavSatFix};
use vdbench_rosbag::{read_drive, Bag, BagSelection, RosbagError, Storage};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/rosbag")
}

fn fixture_db3() -> PathBuf {
    fixtures().join("drive_0708_slice_db3/drive_0708_slice_db3.db3")
}

fn fixture_selection() -> BagSelection {
    BagSelection {
        gnss_topic: Some("/gnss/fix".into()),
        reference_topic: Some("/rtk/fix".into()),
        ..BagSelection::default()
    }
}

fn header(k: u32, frame: &str, hz: u32) -> Header {
    let ns = 1_300_000_000_000_000_000u64 + u64::from(k) * (1_000_000_000 / u64::from(hz));
    Header {
        sec: i32::try_from(ns / 1_000_000_000).unwrap(),
        nanosec: u32::try_from(ns % 1_000_000_000).unwrap(),
        frame_id: frame.into(),
    }
}

fn stamp_ns(h: &Header) -> i64 {
    i64::from(h.sec) * 1_000_000_000 + i64::from(h.nanosec)
}

/// The messages of a 2 s bag (IMU 100 Hz, GNSS 5 Hz) as (topic, type,
/// receive time, CDR); `edit` may change each before it is stored.
fn messages(
    edit: &dyn Fn(&str, u32, &mut Imu, &mut NavSatFix),
) -> Vec<(&'static str, i64, Vec<u8>)> {
    let mut out = Vec::new();
    for k in 0..200u32 {
        let mut imu = Imu {
            header: header(k, "imu_link", 100),
            orientation_covariance: [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            linear_acceleration: [0.1, 0.0, 9.81],
            angular_velocity: [0.0, 0.0, 0.01],
            ..Imu::default()
        };
        let mut fix = NavSatFix {
            header: header(k / 20, "gps", 5),
            status: 0,
            service: 1,
            latitude_deg: 48.0 + f64::from(k) * 1e-7,
            longitude_deg: 11.0,
            altitude_m: 500.0,
            position_covariance: [4.0, 0.0, 0.0, 0.0, 4.0, 0.0, 0.0, 0.0, 9.0],
            position_covariance_type: 2,
        };
        // The recorder's receive times: the stamps before any edit.
        let (imu_received, fix_received) = (stamp_ns(&imu.header), stamp_ns(&fix.header));
        edit("/imu", k, &mut imu, &mut fix);
        out.push(("/imu", imu_received, imu.encode()));
        if k % 20 == 0 {
            edit("/fix", k / 20, &mut imu, &mut fix);
            out.push(("/fix", fix_received, fix.encode()));
        }
    }
    out
}

/// Writes `messages` as a rosbag2 SQLite file (the library's test writer).
fn write_db3(path: &Path, topics: &[(&str, &str)], messages: &[(&str, i64, Vec<u8>)]) {
    vdbench_rosbag::write::write_db3(path, topics, messages.iter().map(|(t, ns, d)| (t, *ns, d)))
        .unwrap();
}

const TOPICS: [(&str, &str); 2] = [("/imu", type_name::IMU), ("/fix", type_name::NAV_SAT_FIX)];

fn made_db3(dir: &Path, name: &str, edit: &dyn Fn(&str, u32, &mut Imu, &mut NavSatFix)) -> PathBuf {
    let p = dir.join(name);
    write_db3(&p, &TOPICS, &messages(edit));
    p
}

#[test]
fn a_made_db3_reads_with_relative_seconds() {
    let dir = tempfile::tempdir().unwrap();
    let p = made_db3(dir.path(), "ok.db3", &|_, _, _, _| {});
    let bag = Bag::open(&p).unwrap();
    assert_eq!(bag.storage(), Storage::Sqlite3);
    let raw = read_drive(&bag, &BagSelection::default()).unwrap();
    assert_eq!((raw.imu.len(), raw.gnss.len()), (200, 10));
    assert_eq!(raw.imu[0].t_s, 0.0);
    assert_eq!(raw.imu[1].t_s, 0.01);
    assert_eq!(raw.gnss[1].t_s, 0.2);
    assert!(
        raw.notes[0].starts_with("format: ROS 2 bag (SQLite .db3, CDR) ok.db3"),
        "{:?}",
        raw.notes
    );
}

fn error_of(dir: &Path, name: &str, edit: &dyn Fn(&str, u32, &mut Imu, &mut NavSatFix)) -> String {
    let p = made_db3(dir, name, edit);
    read_drive_file_default(&p).unwrap_err().to_string()
}

fn read_drive_file_default(p: &Path) -> Result<vdbench_replay::RawDrive, RosbagError> {
    vdbench_rosbag::read_drive_file(p, &BagSelection::default())
}

#[test]
fn backwards_stamps_nan_and_out_of_range_values_name_topic_index_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let e = error_of(dir.path(), "back.db3", &|t, k, imu, _| {
        if t == "/imu" && k == 7 {
            imu.header = header(3, "imu_link", 100);
        }
    });
    assert!(
        e.contains(
            "back.db3: topic /imu, message 7 (0-based): field header.stamp = 1300000000.030000000"
        ) && e.contains("must not go backwards"),
        "{e}"
    );
    let e = error_of(dir.path(), "nan.db3", &|t, k, imu, _| {
        if t == "/imu" && k == 12 {
            imu.linear_acceleration[2] = f64::NAN;
        }
    });
    assert!(
        e.contains("topic /imu, message 12 (0-based): field linear_acceleration.z = NaN"),
        "{e}"
    );
    let e = error_of(dir.path(), "lat.db3", &|t, k, _, fix| {
        if t == "/fix" && k == 4 {
            fix.latitude_deg = 91.0;
        }
    });
    assert!(
        e.contains("topic /fix, message 4 (0-based): field latitude = 91: allowed a latitude in [−90, 90]°"),
        "{e}"
    );
}

#[test]
fn a_wrong_type_a_truncated_file_and_a_non_bag_database_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let p = made_db3(dir.path(), "ok.db3", &|_, _, _, _| {});
    let e = vdbench_rosbag::read_drive_file(
        &p,
        &BagSelection {
            imu_topic: Some("/fix".into()),
            ..BagSelection::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains(
            "topic /fix has type sensor_msgs/msg/NavSatFix; --imu-topic needs sensor_msgs/msg/Imu"
        ),
        "{e}"
    );
    // A declared type that does not match the bytes (IMU messages on a
    // topic declared NavSatFix): the bytes decode, the values do not pass.
    let wrong = dir.path().join("wrong.db3");
    write_db3(
        &wrong,
        &[
            ("/imu", type_name::NAV_SAT_FIX),
            ("/fix", type_name::NAV_SAT_FIX),
        ],
        &messages(&|_, _, _, _| {}),
    );
    let e = vdbench_rosbag::read_drive_file(
        &wrong,
        &BagSelection {
            imu_topic: None,
            gnss_topic: Some("/imu".into()),
            ..BagSelection::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("wrong.db3: the bag has no sensor_msgs/msg/Imu topic"),
        "{e}"
    );
    let bytes = std::fs::read(&p).unwrap();
    for (name, data) in [
        ("cut.db3", bytes[..bytes.len() / 3].to_vec()),
        ("header_only.db3", bytes[..100].to_vec()),
        ("empty.db3", Vec::new()),
    ] {
        let q = dir.path().join(name);
        std::fs::write(&q, data).unwrap();
        let e = read_drive_file_default(&q).unwrap_err();
        assert!(matches!(e, RosbagError::Sqlite { .. }), "{name}: {e}");
        assert!(
            e.to_string().contains(name) && e.to_string().contains("not a readable ROS 2 .db3 bag"),
            "{e}"
        );
    }
    // A SQLite database that is no rosbag2 bag.
    let other = dir.path().join("other.db3");
    Connection::open(&other)
        .unwrap()
        .execute_batch("CREATE TABLE t(x INTEGER); INSERT INTO t VALUES (1);")
        .unwrap();
    let e = read_drive_file_default(&other).unwrap_err().to_string();
    assert!(
        e.contains("other.db3: not a readable ROS 2 .db3 bag (no such table: topics)"),
        "{e}"
    );
    // A message whose topic_id is in no topic row.
    let orphan = dir.path().join("orphan.db3");
    write_db3(&orphan, &TOPICS, &messages(&|_, _, _, _| {}));
    Connection::open(&orphan)
        .unwrap()
        .execute("UPDATE messages SET topic_id = 9 WHERE id = 5", [])
        .unwrap();
    let e = read_drive_file_default(&orphan).unwrap_err().to_string();
    assert!(e.contains("(topic_id 9)"), "{e}");
}

#[test]
fn a_split_bag_directory_reads_as_one_bag() {
    let dir = tempfile::tempdir().unwrap();
    let all = messages(&|_, _, _, _| {});
    let half = all.len() / 2;
    write_db3(&dir.path().join("split_0.db3"), &TOPICS, &all[..half]);
    // The second file lists its topics in the other order (other ids).
    let swapped = [TOPICS[1], TOPICS[0]];
    write_db3(&dir.path().join("split_1.db3"), &swapped, &all[half..]);
    std::fs::write(
        dir.path().join("metadata.yaml"),
        "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: sqlite3\n  relative_file_paths:\n    - split_0.db3\n    - split_1.db3\n  compression_format: \"\"\n  compression_mode: \"\"\n",
    )
    .unwrap();
    let bag = Bag::open(dir.path()).unwrap();
    assert_eq!(bag.file_count(), 2);
    let raw = read_drive(&bag, &BagSelection::default()).unwrap();
    assert_eq!((raw.imu.len(), raw.gnss.len()), (200, 10));
    assert!(raw.imu.windows(2).all(|w| w[1].t_s > w[0].t_s));
    assert!(raw.notes[0].contains(", 2 files:"), "{:?}", raw.notes);
    let topics = bag.topics().unwrap();
    assert_eq!(topics.iter().map(|t| t.count).sum::<usize>(), 210);
    let summary = bag.summary_topics().unwrap();
    assert_eq!(summary.iter().map(|t| t.count).sum::<usize>(), 210);
}

#[test]
fn the_fixture_db3_reads_at_the_csv_times() {
    let raw = vdbench_rosbag::read_drive_file(&fixture_db3(), &fixture_selection()).unwrap();
    assert_eq!(raw.imu.len(), 4999);
    assert!(
        raw.notes[1].contains("1300000000.000000000 s UNIX time"),
        "{:?}",
        raw.notes
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, rng_seed: proptest::test_runner::RngSeed::Fixed(23), ..ProptestConfig::default() })]

    /// Random byte mutations of the fixture .db3 (overwrites and a cut),
    /// written to a file: Ok or Err, never a panic.
    #[test]
    fn mutated_db3_never_panics(edits in prop::collection::vec((0.0f64..1.0, any::<u8>()), 1..8), cut in 0.3f64..1.0) {
        static BYTES: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
        let bytes = BYTES.get_or_init(|| std::fs::read(fixture_db3()).unwrap());
        let mut b = bytes.clone();
        for (at, v) in edits {
            let i = ((at * b.len() as f64) as usize).min(b.len() - 1);
            b[i] = v;
        }
        b.truncate((cut * b.len() as f64) as usize + 1);
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.db3");
        std::fs::write(&p, &b).unwrap();
        if let Ok(bag) = Bag::open(&p) {
            let _ = bag.topics();
            let _ = read_drive(&bag, &fixture_selection());
        }
    }
}

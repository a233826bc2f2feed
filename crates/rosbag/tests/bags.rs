// std math is fine in tests: only production code must give the same bits
// on every machine (issue 14, clippy.toml).
#![allow(clippy::disallowed_methods)]
//! The committed fixture bags (written by PyPI rosbags) against the same
//! data as documented CSV, and bad bags: each an error naming the
//! topic, message index and field, never a panic.

use std::io::Cursor;
use std::path::{Path, PathBuf};

use proptest::prelude::*;
use vdbench_replay::logcsv;
use vdbench_rosbag::msgs::{type_name, Header, Imu, NavSatFix, Odometry, Pose, PoseStamped};
use vdbench_rosbag::write::BagWriter;
use vdbench_rosbag::{read_drive, Bag, BagSelection, ImuMount, RosbagError};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/rosbag")
}

fn fixture_selection() -> BagSelection {
    BagSelection {
        gnss_topic: Some("/gnss/fix".into()),
        reference_topic: Some("/rtk/fix".into()),
        ..BagSelection::default()
    }
}

/// The fixture's bags, one per storage, all written by PyPI `rosbags`
/// from the same data (tests/fixtures/rosbag/make_bags.py).
const SAME_DATA_BAGS: [&str; 5] = [
    "drive_0708_slice_mcap",
    "drive_0708_slice_mcap/drive_0708_slice_mcap.mcap",
    "drive_0708_slice_db3",
    "drive_0708_slice_db3/drive_0708_slice_db3.db3",
    "drive_0708_slice.bag",
];

fn mcap_fixture() -> PathBuf {
    fixtures().join(SAME_DATA_BAGS[1])
}

#[test]
fn every_storage_holds_the_csv_numbers_bit_for_bit() {
    for name in SAME_DATA_BAGS {
        let bag = Bag::open(&fixtures().join(name)).unwrap();
        check_against_csv(name, &bag);
    }
}

fn check_against_csv(name: &str, bag: &Bag) {
    let topics = bag.topics().unwrap();
    let mut names: Vec<(String, String, usize)> = topics
        .iter()
        .map(|t| (t.topic.clone(), ros2(&t.type_name), t.count))
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            ("/gnss/fix".into(), type_name::NAV_SAT_FIX.into(), 201),
            ("/imu/data".into(), type_name::IMU.into(), 4999),
            ("/rtk/fix".into(), type_name::NAV_SAT_FIX.into(), 201),
        ],
        "{name}"
    );
    let imu_topic = topics.iter().find(|t| t.topic == "/imu/data").unwrap();
    assert!(
        (imu_topic.rate_hz() - 100.0).abs() < 1.0,
        "{name}: {}",
        imu_topic.rate_hz()
    );
    // The summary (MCAP summary section, SQLite aggregate, ROS 1 index)
    // lists the same topics and counts.
    let mut from_summary: Vec<(String, String, usize)> = bag
        .summary_topics()
        .unwrap()
        .into_iter()
        .map(|t| (t.topic, ros2(&t.type_name), t.count))
        .collect();
    from_summary.sort();
    assert_eq!(from_summary, names, "{name}");
    let raw = read_drive(bag, &fixture_selection()).unwrap();
    let dir = fixtures().join("drive_0708_slice_csv");
    let imu = logcsv::read_imu(&dir.join("imu.csv")).unwrap();
    let gnss = logcsv::read_positions(&dir.join("gnss.csv")).unwrap();
    let reference = logcsv::read_positions(&dir.join("reference.csv")).unwrap();
    // NaN fields (no AHRS, no velocity) compare unequal: compare bits.
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(raw.imu.len(), imu.len());
    for (a, b) in raw.imu.iter().zip(&imu) {
        assert_eq!(
            a.t_s.to_bits(),
            b.t_s.to_bits(),
            "{name}: {} {}",
            a.t_s,
            b.t_s
        );
        assert_eq!(bits(&a.accel_mps2), bits(&b.accel_mps2));
        assert_eq!(bits(&a.gyro_radps), bits(&b.gyro_radps));
        assert!(a.ahrs_psi_rad.is_nan() && b.ahrs_psi_rad.is_nan());
    }
    for (bag_track, csv_track) in [
        (&raw.gnss, &gnss),
        (raw.reference.as_ref().unwrap(), &reference),
    ] {
        assert_eq!(bag_track.len(), csv_track.len());
        for (a, b) in bag_track.iter().zip(csv_track) {
            assert_eq!(
                (a.t_s, a.position, a.sigma_m),
                (b.t_s, b.position, b.sigma_m),
                "{name}"
            );
        }
    }
    assert!(raw.notes[0].contains("/imu/data"), "{:?}", raw.notes);
    assert!(
        raw.notes[1].contains("1300000000.000000000 s UNIX time"),
        "{:?}",
        raw.notes
    );
}

/// A ROS 1 type name in its ROS 2 form.
fn ros2(ty: &str) -> String {
    match ty.split_once('/') {
        Some((pkg, rest)) if !rest.contains('/') => format!("{pkg}/msg/{rest}"),
        _ => ty.to_owned(),
    }
}

#[test]
fn a_cut_mcap_has_no_summary() {
    let cut = Bag::from_bytes(
        Path::new("c.mcap"),
        std::fs::read(mcap_fixture()).unwrap()[..1000].to_vec(),
    );
    assert!(cut.summary_topics().is_none(), "a cut bag has no summary");
}

#[test]
fn topic_choices_that_are_ambiguous_missing_or_wrong_print_the_listing() {
    let bag = Bag::open(&mcap_fixture()).unwrap();
    let e = read_drive(&bag, &BagSelection::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("several topics could be the GNSS input (/gnss/fix, /rtk/fix)"),
        "{e}"
    );
    assert!(
        e.contains("--gnss-topic") && e.contains("sensor_msgs/msg/Imu"),
        "listing: {e}"
    );
    let sel = BagSelection {
        imu_topic: Some("/imu".into()),
        ..fixture_selection()
    };
    let e = read_drive(&bag, &sel).unwrap_err().to_string();
    assert!(
        e.contains("--imu-topic /imu: no such topic") && e.contains("/imu/data"),
        "{e}"
    );
    let sel = BagSelection {
        imu_topic: Some("/gnss/fix".into()),
        ..fixture_selection()
    };
    let e = read_drive(&bag, &sel).unwrap_err();
    assert!(matches!(e, RosbagError::WrongType { .. }), "{e}");
    assert!(
        e.to_string()
            .contains("--imu-topic needs sensor_msgs/msg/Imu"),
        "{e}"
    );
    let sel = BagSelection {
        reference_topic: Some("/gnss/fix".into()),
        ..fixture_selection()
    };
    let e = read_drive(&bag, &sel).unwrap_err().to_string();
    assert!(e.contains("also the GNSS topic"), "{e}");
}

// ------------------------------------------------------------ made bags ----

const T0_S: i32 = 1_700_000_000;

fn header(k: u32, frame: &str, hz: u32) -> Header {
    let ns = u64::from(k) * 1_000_000_000 / u64::from(hz);
    Header {
        sec: T0_S + i32::try_from(ns / 1_000_000_000).unwrap(),
        nanosec: u32::try_from(ns % 1_000_000_000).unwrap(),
        frame_id: frame.into(),
    }
}

fn imu_msg(k: u32) -> Imu {
    Imu {
        header: header(k, "imu_link", 100),
        orientation_covariance: [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
        linear_acceleration: [0.1, 0.0, 9.81],
        angular_velocity: [0.0, 0.0, 0.01],
        ..Imu::default()
    }
}

fn fix_msg(k: u32) -> NavSatFix {
    NavSatFix {
        header: header(k, "gps", 5),
        status: 0,
        service: 1,
        latitude_deg: 48.0 + f64::from(k) * 1e-6,
        longitude_deg: 11.0,
        altitude_m: 500.0,
        position_covariance: [4.0, 0.0, 0.0, 0.0, 4.0, 0.0, 0.0, 0.0, 9.0],
        position_covariance_type: 2,
    }
}

fn ms(h: &Header) -> u64 {
    u64::try_from(h.sec).unwrap() * 1_000_000_000 + u64::from(h.nanosec)
}

/// A 2 s bag: IMU at 100 Hz, GNSS at 5 Hz, Odometry and PoseStamped at
/// 5 Hz; `edit` may change each message before it is written.
fn made_bag(edit: &dyn Fn(&str, u32, &mut Vec<u8>)) -> Bag {
    let mut w = BagWriter::new(Cursor::new(Vec::new())).unwrap();
    for k in 0..200u32 {
        let m = imu_msg(k);
        let mut b = m.encode();
        edit("/imu", k, &mut b);
        w.write("/imu", type_name::IMU, ms(&m.header), &b).unwrap();
        if k % 20 == 0 {
            let f = fix_msg(k / 20);
            let mut b = f.encode();
            edit("/fix", k / 20, &mut b);
            w.write("/fix", type_name::NAV_SAT_FIX, ms(&f.header), &b)
                .unwrap();
            let psi: f64 = 0.3;
            let pose = Pose {
                position: [f64::from(k) * 0.01, 2.0, 0.0],
                orientation_xyzw: [0.0, 0.0, (psi / 2.0).sin(), (psi / 2.0).cos()],
            };
            let o = Odometry {
                header: Header {
                    frame_id: "map".into(),
                    ..f.header.clone()
                },
                child_frame_id: "base_link".into(),
                pose,
                pose_covariance: [0.0; 36],
                twist_linear: [1.0, 0.0, 0.0],
                twist_angular: [0.0, 0.0, 0.0],
                twist_covariance: [0.0; 36],
            };
            let mut b = o.encode();
            edit("/odom", k / 20, &mut b);
            w.write("/odom", type_name::ODOMETRY, ms(&f.header), &b)
                .unwrap();
            let p = PoseStamped {
                header: f.header.clone(),
                pose,
            };
            w.write("/pose", type_name::POSE_STAMPED, ms(&f.header), &p.encode())
                .unwrap();
        }
    }
    Bag::from_bytes(Path::new("made.mcap"), w.finish().unwrap().into_inner())
}

fn sel(reference: &str) -> BagSelection {
    BagSelection {
        reference_topic: Some(reference.into()),
        ..BagSelection::default()
    }
}

#[test]
fn odometry_and_pose_references_convert_with_enu_velocity_and_yaw() {
    let bag = made_bag(&|_, _, _| {});
    let raw = read_drive(&bag, &sel("/odom")).unwrap();
    let r = raw.reference.unwrap();
    assert_eq!(r.len(), 10);
    // Body-forward 1 m/s at ψ = 0.3 rad → ENU (cos 0.3, sin 0.3).
    assert!((r[0].vel_enu_mps[0] - 0.3f64.cos()).abs() < 1e-12);
    assert!((r[0].vel_enu_mps[1] - 0.3f64.sin()).abs() < 1e-12);
    assert!((r[3].psi_rad - 0.3).abs() < 1e-12);
    assert_eq!(
        r[2].position,
        vdbench_replay::Position::Local { x_m: 0.4, y_m: 2.0 }
    );
    assert!(r[0].sigma_m.is_nan(), "zero covariance is unknown");
    // NavSatFix σ = sqrt((4 + 4)/2) = 2 m.
    assert_eq!(raw.gnss[0].sigma_m, 2.0);
    let raw = read_drive(&bag, &sel("/pose")).unwrap();
    assert!(raw.reference.unwrap()[0].vel_enu_mps[0].is_nan());
    // With two reference candidates and none named: the listing.
    let e = read_drive(&bag, &BagSelection::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("reference input (/odom, /pose)"), "{e}");
}

#[test]
fn the_mount_rotation_turns_the_imu_into_body_axes() {
    let bag = made_bag(&|_, _, _| {});
    let s = BagSelection {
        mount: ImuMount {
            roll_deg: 0.0,
            pitch_deg: 0.0,
            yaw_deg: 180.0,
        },
        ..sel("/odom")
    };
    let raw = read_drive(&bag, &s).unwrap();
    let a = raw.imu[0].accel_mps2;
    // x backwards: a_x = −0.1, z unchanged; gyro z unchanged by a yaw.
    assert!(
        (a[0] + 0.1).abs() < 1e-15 && a[1].abs() < 1e-15 && a[2] == 9.81,
        "{a:?}"
    );
    assert!(raw
        .notes
        .iter()
        .any(|n| n.contains("mount rotation rpy (0, 0, 180)")));
    // Rolled 90° (y up): gravity on the IMU's y reads on the body's z.
    let m = ImuMount {
        roll_deg: 90.0,
        ..ImuMount::default()
    }
    .matrix();
    let z = m[2][1];
    assert!((z - 1.0).abs() < 1e-15, "{m:?}");
    let bad = ImuMount {
        yaw_deg: f64::NAN,
        ..ImuMount::default()
    };
    let e = read_drive(
        &bag,
        &BagSelection {
            mount: bad,
            ..sel("/odom")
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("--imu-mount-rpy-deg"), "{e}");
}

#[test]
fn valid_imu_orientation_becomes_the_ahrs_heading() {
    let bag = made_bag(&|topic, _, b| {
        if topic == "/imu" {
            let mut m = Imu::decode(b).unwrap();
            m.orientation_covariance[0] = 0.01;
            let psi: f64 = 1.0;
            m.orientation_xyzw = [0.0, 0.0, (psi / 2.0).sin(), (psi / 2.0).cos()];
            *b = m.encode();
        }
    });
    let raw = read_drive(&bag, &sel("/odom")).unwrap();
    assert!((raw.imu[5].ahrs_psi_rad - 1.0).abs() < 1e-12);
    assert!(raw.imu[5].ahrs_roll_pitch_rad[0].abs() < 1e-12);
}

/// Changes the bytes of message `k` on `topic` before it is written.
type Edit = dyn Fn(&str, u32, &mut Vec<u8>);

fn edit_msg<T>(
    topic_want: &'static str,
    k_want: u32,
    decode: fn(&[u8]) -> Result<T, vdbench_rosbag::msgs::DecodeError>,
    change: fn(&mut T),
    encode: fn(&T) -> Vec<u8>,
) -> impl Fn(&str, u32, &mut Vec<u8>) {
    move |topic, k, b| {
        if topic == topic_want && k == k_want {
            let mut m = decode(b).unwrap();
            change(&mut m);
            *b = encode(&m);
        }
    }
}

#[test]
fn bad_messages_name_the_topic_the_index_and_the_field() {
    let cases: Vec<(Box<Edit>, &str)> = vec![
        (
            Box::new(edit_msg("/imu", 7, Imu::decode, |m| m.linear_acceleration[1] = f64::NAN, Imu::encode)),
            "topic /imu, message 7 (0-based): field linear_acceleration.y = NaN",
        ),
        (
            Box::new(edit_msg("/imu", 9, Imu::decode, |m| m.header = Header { sec: 0, nanosec: 0, frame_id: String::new() }, Imu::encode)),
            "topic /imu, message 9 (0-based): field header.stamp = 0.000000000",
        ),
        (
            Box::new(edit_msg("/imu", 12, Imu::decode, |m| m.header.sec -= 1, Imu::encode)),
            "topic /imu, message 12 (0-based): field header.stamp = 1699999999.120000000: allowed a stamp at or after the previous",
        ),
        (
            Box::new(edit_msg("/fix", 3, NavSatFix::decode, |m| m.latitude_deg = 91.0, NavSatFix::encode)),
            "topic /fix, message 3 (0-based): field latitude = 91",
        ),
        (
            Box::new(edit_msg("/fix", 4, NavSatFix::decode, |m| m.position_covariance[4] = f64::NAN, NavSatFix::encode)),
            "topic /fix, message 4 (0-based): field position_covariance[4] = NaN",
        ),
        (
            Box::new(edit_msg("/imu", 2, Imu::decode, |m| {
                m.orientation_covariance[0] = 0.0;
                m.orientation_xyzw = [0.0; 4];
            }, Imu::encode)),
            "topic /imu, message 2 (0-based): field orientation = (0, 0, 0, 0): allowed a finite unit quaternion",
        ),
        (
            Box::new(|topic: &str, k: u32, b: &mut Vec<u8>| {
                if topic == "/imu" && k == 5 {
                    b.truncate(100);
                }
            }),
            "topic /imu, message 5 (0-based): field orientation_covariance: at byte 100",
        ),
        (
            Box::new(|topic: &str, k: u32, b: &mut Vec<u8>| {
                if topic == "/odom" && k == 1 {
                    b[1] = 7;
                }
            }),
            "topic /odom, message 1 (0-based): field (encapsulation)",
        ),
    ];
    for (edit, want) in cases {
        let bag = made_bag(&*edit);
        let e = read_drive(&bag, &sel("/odom")).unwrap_err().to_string();
        assert!(
            e.starts_with("made.mcap: ") && e.contains(want),
            "want `{want}`\n got `{e}`"
        );
    }
}

#[test]
fn a_wrong_type_on_a_named_topic_and_a_no_fix_gnss() {
    let bag = made_bag(&|_, _, _| {});
    let e = read_drive(
        &bag,
        &BagSelection {
            gnss_topic: Some("/odom".into()),
            ..sel("/pose")
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("topic /odom has type nav_msgs/msg/Odometry; --gnss-topic needs sensor_msgs/msg/NavSatFix"), "{e}");
    let bag = made_bag(&edit_msg(
        "/fix",
        0,
        NavSatFix::decode,
        |m| {
            m.status = -1;
            m.latitude_deg = f64::NAN;
        },
        NavSatFix::encode,
    ));
    let raw = read_drive(&bag, &sel("/odom")).unwrap();
    assert_eq!(
        raw.gnss.len(),
        9,
        "the NO_FIX message is dropped, its NaN unread"
    );
    assert!(
        raw.notes.iter().any(|n| n.contains("1 NO_FIX")),
        "{:?}",
        raw.notes
    );
}

#[test]
fn truncated_and_corrupt_files_are_mcap_errors() {
    let bytes = std::fs::read(mcap_fixture()).unwrap();
    for cut in [0, 7, 100, bytes.len() / 2, bytes.len() - 10] {
        let bag = Bag::from_bytes(Path::new("cut.mcap"), bytes[..cut].to_vec());
        let e = read_drive(&bag, &fixture_selection()).unwrap_err();
        assert!(matches!(e, RosbagError::Mcap { .. }), "cut at {cut}: {e}");
        assert!(
            e.to_string()
                .starts_with("cut.mcap: not a readable MCAP file"),
            "{e}"
        );
    }
    // A corrupt magic (the fixture's chunks are uncompressed, without CRCs:
    // a flipped payload byte reaches the message decoder instead).
    let mut b = bytes.clone();
    b[2] ^= 0x5A;
    let e = read_drive(
        &Bag::from_bytes(Path::new("x.mcap"), b),
        &fixture_selection(),
    )
    .unwrap_err();
    assert!(matches!(e, RosbagError::Mcap { .. }), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, rng_seed: proptest::test_runner::RngSeed::Fixed(16), ..ProptestConfig::default() })]

    /// Random byte mutations of the fixture (flips, overwrites, cuts) give
    /// Ok or Err, never a panic.
    #[test]
    fn mutated_bags_never_panic(edits in prop::collection::vec((0.0f64..1.0, any::<u8>()), 1..8), cut in 0.5f64..1.0) {
        static BYTES: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
        let bytes = BYTES.get_or_init(|| std::fs::read(mcap_fixture()).unwrap());
        let mut b = bytes.clone();
        for (at, v) in edits {
            let i = ((at * b.len() as f64) as usize).min(b.len() - 1);
            b[i] = v;
        }
        b.truncate((cut * b.len() as f64) as usize + 1);
        let bag = Bag::from_bytes(Path::new("m.mcap"), b);
        let _ = bag.topics();
        let _ = read_drive(&bag, &fixture_selection());
    }

    /// Random mutations of single CDR payloads (uncompressed by the MCAP
    /// layer, so they reach the message decoder): Ok or Err, never a panic.
    #[test]
    fn mutated_messages_never_panic(topic in 0usize..3, k in 0u32..10, edits in prop::collection::vec((any::<usize>(), any::<u8>()), 1..6), cut in any::<usize>()) {
        let topic = ["/imu", "/fix", "/odom"][topic];
        let bag = made_bag(&|t, i, b| {
            if t == topic && i == k {
                for &(at, v) in &edits {
                    let n = b.len();
                    b[at % n] = v;
                }
                let n = b.len();
                b.truncate(cut % (n + 1));
            }
        });
        let _ = read_drive(&bag, &sel("/odom"));
    }
}

//! ROS 1 bags: the committed fixtures (written by PyPI rosbags, an
//! independent writer: uncompressed, bz2 and lz4 chunks) decode to every
//! value the script wrote, bit for bit; the index section lists what a walk
//! counts; bad bags are errors naming the file and what is wrong, never a
//! panic.
// The walk's callbacks return RosbagError, large as in the library (lib.rs).
#![allow(clippy::result_large_err)]

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use serde_json::Value;
use vdbench_rosbag::msgs::{Header, Imu};
use vdbench_rosbag::ros1::msgs::{
    decode_imu, decode_nav_sat_fix, decode_odometry, decode_pose_stamped, encode, type_name,
};
use vdbench_rosbag::ros1::write::Ros1Writer;
use vdbench_rosbag::ros1::{Ros1Bag, Ros1Connection};
use vdbench_rosbag::RosbagError;

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/rosbag/ros1")
}

const BAGS: [&str; 3] = [
    "imu_fix_odom_pose_none.bag",
    "imu_fix_odom_pose_bz2.bag",
    "imu_fix_odom_pose_lz4.bag",
];

fn expected() -> Vec<Value> {
    let text = std::fs::read_to_string(fixtures().join("expected.json")).unwrap();
    serde_json::from_str::<Value>(&text)
        .unwrap()
        .as_array()
        .unwrap()
        .clone()
}

/// A float64 the script stored as its IEEE-754 bits.
fn f(v: &Value) -> f64 {
    f64::from_bits(v.as_u64().unwrap())
}

fn fs<const N: usize>(v: &Value) -> [f64; N] {
    let a = v.as_array().unwrap();
    assert_eq!(a.len(), N);
    std::array::from_fn(|i| f(&a[i]))
}

fn header_matches(h: &Header, e: &Value) {
    assert_eq!(i64::from(h.sec), e["secs"].as_i64().unwrap());
    assert_eq!(i64::from(h.nanosec), e["nsecs"].as_i64().unwrap());
    assert_eq!(h.frame_id, e["frame_id"].as_str().unwrap());
}

/// Decodes one message by its connection's type and compares every field
/// with the script's values (`assert_eq!` on f64: bit-equal, NaN aside).
fn check_message(ty: &str, data: &[u8], e: &Value) {
    match ty {
        type_name::IMU => {
            let m = decode_imu(data).unwrap();
            header_matches(&m.header, &e["header"]);
            assert_eq!(m.orientation_xyzw, fs::<4>(&e["orientation"]));
            assert_eq!(
                m.orientation_covariance,
                fs::<9>(&e["orientation_covariance"])
            );
            assert_eq!(m.angular_velocity, fs::<3>(&e["angular_velocity"]));
            assert_eq!(
                m.angular_velocity_covariance,
                fs::<9>(&e["angular_velocity_covariance"])
            );
            assert_eq!(m.linear_acceleration, fs::<3>(&e["linear_acceleration"]));
            assert_eq!(
                m.linear_acceleration_covariance,
                fs::<9>(&e["linear_acceleration_covariance"])
            );
        }
        type_name::NAV_SAT_FIX => {
            let m = decode_nav_sat_fix(data).unwrap();
            header_matches(&m.header, &e["header"]);
            assert_eq!(i64::from(m.status), e["status"].as_i64().unwrap());
            assert_eq!(i64::from(m.service), e["service"].as_i64().unwrap());
            assert_eq!(m.latitude_deg, f(&e["latitude"]));
            assert_eq!(m.longitude_deg, f(&e["longitude"]));
            assert_eq!(m.altitude_m, f(&e["altitude"]));
            assert_eq!(m.position_covariance, fs::<9>(&e["position_covariance"]));
            assert_eq!(
                i64::from(m.position_covariance_type),
                e["position_covariance_type"].as_i64().unwrap()
            );
        }
        type_name::ODOMETRY => {
            let m = decode_odometry(data).unwrap();
            header_matches(&m.header, &e["header"]);
            assert_eq!(m.child_frame_id, e["child_frame_id"].as_str().unwrap());
            assert_eq!(m.pose.position, fs::<3>(&e["position"]));
            assert_eq!(m.pose.orientation_xyzw, fs::<4>(&e["orientation"]));
            assert_eq!(m.pose_covariance, fs::<36>(&e["pose_covariance"]));
            assert_eq!(m.twist_linear, fs::<3>(&e["twist_linear"]));
            assert_eq!(m.twist_angular, fs::<3>(&e["twist_angular"]));
            assert_eq!(m.twist_covariance, fs::<36>(&e["twist_covariance"]));
        }
        type_name::POSE_STAMPED => {
            let m = decode_pose_stamped(data).unwrap();
            header_matches(&m.header, &e["header"]);
            assert_eq!(m.pose.position, fs::<3>(&e["position"]));
            assert_eq!(m.pose.orientation_xyzw, fs::<4>(&e["orientation"]));
        }
        other => panic!("unexpected type {other}"),
    }
}

#[test]
fn every_fixture_decodes_to_the_values_the_script_wrote() {
    let expected = expected();
    assert_eq!(expected.len(), 33);
    for name in BAGS {
        let bag = Ros1Bag::open(&fixtures().join(name)).unwrap();
        let conns = std::cell::RefCell::new(std::collections::HashMap::new());
        let mut k = 0;
        bag.walk(
            |id, c| {
                bag.check_connection(c)?;
                assert!(conns.borrow_mut().insert(id, c.clone()).is_none());
                Ok(())
            },
            |id, t, data| {
                let c = conns.borrow()[&id].clone();
                let e = &expected[k];
                assert_eq!(c.topic, e["topic"].as_str().unwrap(), "{name} message {k}");
                assert_eq!(c.type_name, e["type"].as_str().unwrap());
                assert_eq!(c.md5sum, e["md5sum"].as_str().unwrap());
                assert_eq!(c.callerid, e["callerid"].as_str().unwrap());
                assert!(c
                    .message_definition
                    .contains("\nMSG: std_msgs/Header\nuint32 seq\ntime stamp\n"));
                assert_eq!(t, e["time_ns"].as_u64().unwrap());
                check_message(&c.type_name, data, &e["fields"]);
                k += 1;
                Ok(())
            },
        )
        .unwrap();
        assert_eq!(k, expected.len(), "{name}");
        // Two connections (publishers) on /imu/data, one on each other topic.
        assert_eq!(conns.borrow().len(), 5, "{name}");
    }
}

/// (topic, type, count, first and last record time [ns]) from the script.
fn expected_topics() -> Vec<(String, String, usize, u64, u64)> {
    let mut out: Vec<(String, String, usize, u64, u64)> = Vec::new();
    for e in expected() {
        let (topic, ty) = (e["topic"].as_str().unwrap(), e["type"].as_str().unwrap());
        let t = e["time_ns"].as_u64().unwrap();
        match out.iter_mut().find(|o| o.0 == topic) {
            Some(o) => {
                o.2 += 1;
                o.3 = o.3.min(t);
                o.4 = o.4.max(t);
            }
            None => out.push((topic.into(), ty.into(), 1, t, t)),
        }
    }
    out
}

#[test]
fn the_index_lists_what_a_walk_counts() {
    let want = expected_topics();
    assert_eq!(
        want.iter().map(|w| w.2).collect::<Vec<_>>(),
        [24, 3, 3, 3],
        "imu, fix, odom, pose"
    );
    for name in BAGS {
        let bag = Ros1Bag::open(&fixtures().join(name)).unwrap();
        for topics in [bag.topics().unwrap(), bag.summary_topics().unwrap()] {
            assert_eq!(topics.len(), want.len(), "{name}");
            for (t, w) in topics.iter().zip(&want) {
                assert_eq!((&t.topic, &t.type_name, t.count), (&w.0, &w.1, w.2));
                assert_eq!(t.encoding, "ros1");
                assert_eq!(t.log_span_s, [w.3 as f64 * 1e-9, w.4 as f64 * 1e-9]);
            }
        }
        // 24 IMU messages 5 ms apart.
        let imu = &bag.topics().unwrap()[0];
        assert!((imu.rate_hz() - 200.0).abs() < 1e-2, "{}", imu.rate_hz());
    }
}

fn err_text(r: Result<(), RosbagError>) -> String {
    match r {
        Err(e @ RosbagError::Ros1 { .. }) => e.to_string(),
        other => panic!("not a Ros1 error: {other:?}"),
    }
}

fn walk_all(bag: &Ros1Bag) -> Result<(), RosbagError> {
    bag.walk(|_, _| Ok(()), |_, _, _| Ok(()))
}

#[test]
fn truncated_bags_are_refused_naming_the_file() {
    let bytes = std::fs::read(fixtures().join(BAGS[0])).unwrap();
    let bag = Ros1Bag::from_bytes(Path::new("x.bag"), bytes.clone());
    assert!(walk_all(&bag).is_ok());
    // The header's index_pos: where the last chunk's index data ends.
    let at = find(&bytes, b"index_pos=") + 10;
    let index_pos =
        usize::try_from(u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap())).unwrap();
    assert!(index_pos > 4109 && index_pos < bytes.len());
    // Any cut before the index section (the header says where it starts,
    // so even a cut between records shows).
    for cut in (0..index_pos).step_by(97).chain([13, 4109, index_pos - 1]) {
        let bag = Ros1Bag::from_bytes(Path::new("cut.bag"), bytes[..cut].to_vec());
        let e = err_text(walk_all(&bag));
        assert!(e.starts_with("cut.bag: not a readable ROS 1 bag ("), "{e}");
        if cut >= 13 {
            assert!(e.contains("truncated"), "cut at {cut}: {e}");
            assert!(e.contains("rosbag reindex"), "cut at {cut}: {e}");
        }
        assert!(bag.summary_topics().is_none(), "cut at {cut}");
    }
    // A cut inside the index section: every message is there, but the
    // index is not usable.
    for cut in (index_pos..bytes.len()).step_by(89) {
        let bag = Ros1Bag::from_bytes(Path::new("cut.bag"), bytes[..cut].to_vec());
        if let Err(e) = walk_all(&bag) {
            assert!(e.to_string().contains("truncated"), "cut at {cut}: {e}");
        }
        assert!(bag.summary_topics().is_none(), "cut at {cut}");
    }
}

#[test]
fn wrong_magic_and_foreign_files() {
    let mut bytes = std::fs::read(fixtures().join(BAGS[0])).unwrap();
    bytes[9] = b'1';
    let e = err_text(walk_all(&Ros1Bag::from_bytes(Path::new("v1.bag"), bytes)));
    assert!(e.contains("not the ROS 1 bag magic"), "{e}");
    let mcap = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/fixtures/rosbag/drive_0708_slice_mcap/drive_0708_slice_mcap.mcap");
    let e = err_text(walk_all(&Ros1Bag::open(&mcap).unwrap()));
    assert!(e.contains("MCAP0"), "{e}");
}

/// The offset of the first `needle` in `b`.
fn find(b: &[u8], needle: &[u8]) -> usize {
    b.windows(needle.len()).position(|w| w == needle).unwrap()
}

#[test]
fn corrupt_compressed_chunks_and_unknown_compression() {
    // bz2 has a CRC: a flipped byte inside the first chunk's data is found.
    let bytes = std::fs::read(fixtures().join(BAGS[1])).unwrap();
    let at = find(&bytes, b"BZh9") + 100;
    let mut b = bytes.clone();
    b[at] ^= 0x55;
    let e = err_text(walk_all(&Ros1Bag::from_bytes(Path::new("c.bag"), b)));
    assert!(
        e.contains("bz2 chunk at byte 4109 does not decompress"),
        "{e}"
    );
    // lz4 as rosbags writes it has no content checksum: the frame header's
    // checksum and the block sizes are what can be checked.
    let bytes = std::fs::read(fixtures().join(BAGS[2])).unwrap();
    let frame = find(&bytes, &[0x04, 0x22, 0x4D, 0x18]);
    for at in [frame + 4, frame + 6, frame + 7] {
        let mut b = bytes.clone();
        b[at] ^= 0x40;
        let e = err_text(walk_all(&Ros1Bag::from_bytes(Path::new("c.bag"), b)));
        assert!(e.contains("lz4 chunk at byte 4109"), "byte {at}: {e}");
    }
    let mut b = bytes.clone();
    let at = find(&b, b"compression=lz4");
    b[at + 14] = b'x';
    let e = err_text(walk_all(&Ros1Bag::from_bytes(Path::new("u.bag"), b)));
    assert!(e.contains("unknown compression \"lzx\""), "{e}");
}

fn imu(sec: i32) -> Imu {
    Imu {
        header: Header {
            sec,
            nanosec: 0,
            frame_id: "imu".into(),
        },
        orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
        ..Imu::default()
    }
}

#[test]
fn a_wrong_md5sum_is_refused_with_both_sums() {
    let mut w = Ros1Writer::new();
    let id = w.add_connection_with(Ros1Connection {
        topic: "/imu".into(),
        type_name: type_name::IMU.into(),
        md5sum: "0123456789abcdef0123456789abcdef".into(),
        message_definition: String::new(),
        callerid: String::new(),
    });
    w.write(
        id,
        1_300_000_000_000_000_000,
        &encode::imu(0, &imu(1_300_000_000)),
    );
    let bag = Ros1Bag::from_bytes(Path::new("md5.bag"), w.finish());
    let e = bag.walk(|_, c| bag.check_connection(c), |_, _, _| Ok(()));
    let e = e.unwrap_err().to_string();
    assert_eq!(
        e,
        "md5.bag: topic /imu: type sensor_msgs/Imu with md5sum 0123456789abcdef0123456789abcdef, \
         but the standard sensor_msgs/Imu has md5sum 6a62c6daae103f4ff57a132d6f95cec2: it was \
         recorded from another definition of the type, which vdbench cannot decode"
    );
}

#[test]
fn a_message_without_its_connection_is_refused() {
    let mut w = Ros1Writer::new();
    let id = w.add_connection("/imu", type_name::IMU);
    w.write(id + 1, 5, &encode::imu(0, &imu(1)));
    let bag = Ros1Bag::from_bytes(Path::new("orphan.bag"), w.finish());
    let e = err_text(walk_all(&bag));
    assert!(
        e.contains("connection 1, which no connection record before it defines"),
        "{e}"
    );
}

#[test]
fn the_rust_writer_round_trips_and_an_unindexed_bag_is_walked() {
    let write = || {
        let mut w = Ros1Writer::with_chunk_threshold(2000);
        let a = w.add_connection("/imu", type_name::IMU);
        for k in 0..20u32 {
            let m = imu(1_300_000_000 + i32::try_from(k).unwrap());
            w.write(
                a,
                (1_300_000_000 + u64::from(k)) * 1_000_000_000,
                &encode::imu(k, &m),
            );
        }
        w
    };
    for (bytes, indexed) in [
        (write().finish(), true),
        (write().finish_unindexed(), false),
    ] {
        let bag = Ros1Bag::from_bytes(Path::new("w.bag"), bytes);
        let mut secs = Vec::new();
        bag.walk(
            |_, c| bag.check_connection(c),
            |_, t, data| {
                let m = decode_imu(data).unwrap();
                assert_eq!(u64::try_from(m.header.sec).unwrap() * 1_000_000_000, t);
                secs.push(m.header.sec);
                Ok(())
            },
        )
        .unwrap();
        assert_eq!(secs, (1_300_000_000..1_300_000_020).collect::<Vec<i32>>());
        let walked = bag.topics().unwrap();
        assert_eq!(walked[0].count, 20);
        let s0 = 1_300_000_000_000_000_000u64;
        let span = [s0 as f64 * 1e-9, (s0 + 19_000_000_000) as f64 * 1e-9];
        assert_eq!(walked[0].log_span_s, span);
        match bag.summary_topics() {
            Some(s) => {
                assert!(indexed);
                assert_eq!(s, walked);
            }
            None => assert!(!indexed, "the indexed bag has a usable index"),
        }
    }
}

/// Walks and decodes every message by its connection's type; any result.
fn walk_and_decode(bag: &Ros1Bag) {
    let types = std::cell::RefCell::new(std::collections::HashMap::new());
    let _ = bag.walk(
        |id, c| {
            bag.check_connection(c)?;
            types.borrow_mut().insert(id, c.type_name.clone());
            Ok(())
        },
        |id, _, data| {
            let _ = match types.borrow().get(&id).map(String::as_str) {
                Some(type_name::IMU) => decode_imu(data).map(|_| ()),
                Some(type_name::NAV_SAT_FIX) => decode_nav_sat_fix(data).map(|_| ()),
                Some(type_name::ODOMETRY) => decode_odometry(data).map(|_| ()),
                Some(type_name::POSE_STAMPED) => decode_pose_stamped(data).map(|_| ()),
                _ => Ok(()),
            };
            Ok(())
        },
    );
    let _ = bag.summary_topics();
    let _ = bag.topics();
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 256,
        rng_seed: proptest::test_runner::RngSeed::Fixed(23),
        ..ProptestConfig::default()
    })]

    /// Random byte mutations (overwrites, then a cut) of each fixture give
    /// Ok or Err, never a panic or an abort (a corrupt length must not ask
    /// for gigabytes).
    #[test]
    fn mutated_bags_never_panic(
        which in 0usize..3,
        edits in prop::collection::vec((0.0f64..1.0, any::<u8>()), 1..8),
        cut in 0.3f64..1.0,
    ) {
        static BYTES: std::sync::OnceLock<Vec<Vec<u8>>> = std::sync::OnceLock::new();
        let all = BYTES.get_or_init(|| {
            BAGS.iter().map(|n| std::fs::read(fixtures().join(n)).unwrap()).collect()
        });
        let mut b = all[which].clone();
        for (at, v) in edits {
            let i = ((at * b.len() as f64) as usize).min(b.len() - 1);
            b[i] = v;
        }
        b.truncate((cut * b.len() as f64) as usize + 1);
        walk_and_decode(&Ros1Bag::from_bytes(Path::new("m.bag"), b));
    }

    /// Mutations aimed at the record headers and lengths of the
    /// uncompressed fixture (the first 200 bytes of each chunk's data).
    #[test]
    fn mutated_record_headers_never_panic(
        edits in prop::collection::vec((0usize..200, any::<u8>()), 1..6),
        chunk in 0usize..4,
    ) {
        let bytes = std::fs::read(fixtures().join(BAGS[0])).unwrap();
        let starts: Vec<usize> = bytes
            .windows(16)
            .enumerate()
            .filter(|(_, w)| w == b"compression=none")
            .map(|(i, _)| i)
            .collect();
        let base = starts[chunk % starts.len()];
        let mut b = bytes;
        for (at, v) in edits {
            let i = (base + at).min(b.len() - 1);
            b[i] = v;
        }
        walk_and_decode(&Ros1Bag::from_bytes(Path::new("h.bag"), b));
    }
}

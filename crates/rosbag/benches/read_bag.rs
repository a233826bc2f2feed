//! Reading a ~100 MB ROS 2 bag (issue 16): `read_drive` (the topic
//! listing pass, then decoding and converting every Imu and NavSatFix
//! message into the replay crate's records) on a bag generated here with
//! the Rust MCAP writer: 200 Hz IMU and 10 Hz GNSS, with noise in every
//! value so compression does not shrink it away. Four bags of the same
//! messages: MCAP with uncompressed chunks (rosbag2's default storage
//! preset), MCAP with zstd chunks (its `zstd_fast` preset), the SQLite
//! `.db3` of ROS 2 Humble (rosbag2's sqlite3 schema, written here with
//! rusqlite), and a ROS 1 `.bag` (uncompressed chunks). Throughput is the file's size. Target ≥ 100 MB/s
//! (BENCHMARKS.md).
//!
//! `cargo bench -p vdbench-rosbag --bench read_bag -- --warm-up-time 1 --measurement-time 10`

// `criterion_group!` generates an undocumented public fn.
#![allow(missing_docs)]

use std::io::Cursor;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use vdbench_rosbag::msgs::{type_name, Header, Imu, NavSatFix};
use vdbench_rosbag::ros1::msgs::{encode, type_name as ros1_type};
use vdbench_rosbag::ros1::write::Ros1Writer;
use vdbench_rosbag::write::BagWriter;
use vdbench_rosbag::{read_drive, Bag, BagSelection};

/// IMU messages: 330 bytes each → ~100 MB at 300,000 (25 min at 200 Hz).
const IMU_MESSAGES: u32 = 300_000;

/// A reproducible uniform in [−1, 1) (xorshift64*), so every run writes
/// the same bytes.
struct Noise(u64);

impl Noise {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
        v as f64 / (1u64 << 52) as f64 - 1.0
    }
}

fn header(ns: u64, frame: &str) -> Header {
    Header {
        sec: 1_700_000_000 + i32::try_from(ns / 1_000_000_000).unwrap_or(0),
        nanosec: u32::try_from(ns % 1_000_000_000).unwrap_or(0),
        frame_id: frame.into(),
    }
}

/// One recorded message and its log time \[ns\].
enum Message {
    Imu(u64, Imu),
    Fix(u64, NavSatFix),
}

impl Message {
    fn topic_type_ns(&self) -> (&'static str, &'static str, u64) {
        match self {
            Self::Imu(ns, _) => ("/imu/data", type_name::IMU, *ns),
            Self::Fix(ns, _) => ("/gnss/fix", type_name::NAV_SAT_FIX, *ns),
        }
    }

    fn cdr(&self) -> Vec<u8> {
        match self {
            Self::Imu(_, m) => m.encode(),
            Self::Fix(_, m) => m.encode(),
        }
    }
}

fn messages() -> Vec<Message> {
    let mut n = Noise(0x9E37_79B9_7F4A_7C15);
    let t0_ns = 1_700_000_000u64 * 1_000_000_000;
    let mut out = Vec::new();
    for k in 0..IMU_MESSAGES {
        let ns = u64::from(k) * 5_000_000;
        let mut cov = [0.0; 9];
        cov[0] = -1.0;
        let m = Imu {
            header: header(ns, "imu_link"),
            orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
            orientation_covariance: cov,
            angular_velocity: [0.01 * n.next(), 0.01 * n.next(), 0.3 * n.next()],
            angular_velocity_covariance: [1e-4 * (1.0 + n.next()); 9],
            linear_acceleration: [n.next(), 0.5 * n.next(), 9.81 + 0.1 * n.next()],
            linear_acceleration_covariance: [1e-2 * (1.0 + n.next()); 9],
        };
        out.push(Message::Imu(t0_ns + ns, m));
        if k % 20 == 0 {
            let f = NavSatFix {
                header: header(ns, "gnss"),
                status: 0,
                service: 1,
                latitude_deg: 48.0 + 1e-4 * n.next(),
                longitude_deg: 11.0 + 1e-4 * n.next(),
                altitude_m: 500.0 + n.next(),
                position_covariance: [4.0, 0.0, 0.0, 0.0, 4.0, 0.0, 0.0, 0.0, 9.0],
                position_covariance_type: 2,
            };
            out.push(Message::Fix(t0_ns + ns, f));
        }
    }
    out
}

fn write_mcap(path: &Path, messages: &[Message], compression: Option<mcap::Compression>) {
    let mut w = BagWriter::with_compression(Cursor::new(Vec::new()), compression).unwrap();
    for m in messages {
        let (topic, ty, ns) = m.topic_type_ns();
        w.write(topic, ty, ns, &m.cdr()).unwrap();
    }
    std::fs::write(path, w.finish().unwrap().into_inner()).unwrap();
}

/// rosbag2's sqlite3 storage schema (Humble), one transaction.
fn write_db3(path: &Path, messages: &[Message]) {
    let topics = [
        ("/imu/data", type_name::IMU),
        ("/gnss/fix", type_name::NAV_SAT_FIX),
    ];
    let rows = messages.iter().map(|m| {
        let (topic, _, ns) = m.topic_type_ns();
        (topic, i64::try_from(ns).unwrap(), m.cdr())
    });
    vdbench_rosbag::write::write_db3(path, &topics, rows).unwrap();
}

/// A ROS 1 bag of the same messages in the ROS 1 serialisation
/// (uncompressed chunks, `rosbag record`'s default; the test writer writes
/// no compressed chunks).
fn write_ros1(path: &Path, messages: &[Message]) {
    let mut w = Ros1Writer::new();
    let imu = w.add_connection("/imu/data", ros1_type::IMU);
    let fix = w.add_connection("/gnss/fix", ros1_type::NAV_SAT_FIX);
    for (seq, m) in (0u32..).zip(messages) {
        match m {
            Message::Imu(ns, m) => w.write(imu, *ns, &encode::imu(seq, m)),
            Message::Fix(ns, m) => w.write(fix, *ns, &encode::nav_sat_fix(seq, m)),
        }
    }
    std::fs::write(path, w.finish()).unwrap();
}

fn bench(c: &mut Criterion) {
    // The bag is written to a temp file and read back from it, as a user's
    // bag is (the read itself then comes from the page cache).
    let dir = tempfile::tempdir().unwrap();
    let mut g = c.benchmark_group("read_bag");
    g.sample_size(10);
    let messages = messages();
    for name in ["uncompressed", "zstd", "db3", "ros1"] {
        let path = match name {
            "db3" => {
                let path = dir.path().join("bag.db3");
                write_db3(&path, &messages);
                path
            }
            "ros1" => {
                let path = dir.path().join("bag.bag");
                write_ros1(&path, &messages);
                path
            }
            _ => {
                let path = dir.path().join(format!("{name}.mcap"));
                let zstd = (name == "zstd").then_some(mcap::Compression::Zstd);
                write_mcap(&path, &messages, zstd);
                path
            }
        };
        let bag = Bag::open(&path).unwrap();
        let size = bag.len_bytes();
        eprintln!("{name}: {size} bytes ({:.1} MB)", size as f64 / 1e6);
        let raw = read_drive(&bag, &BagSelection::default()).unwrap();
        assert_eq!(raw.imu.len(), IMU_MESSAGES as usize);
        g.throughput(Throughput::Bytes(size as u64));
        g.bench_function(format!("read_drive/{name}"), |b| {
            b.iter(|| read_drive(&bag, &BagSelection::default()).unwrap())
        });
        g.bench_function(format!("open_and_read_drive/{name}"), |b| {
            b.iter(|| {
                let bag = Bag::open(Path::new(&path)).unwrap();
                read_drive(&bag, &BagSelection::default()).unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

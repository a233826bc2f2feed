//! Reading a ~100 MB ROS 1 bag (issue 23): [`Ros1Bag::walk`] with every
//! message decoded (200 Hz `sensor_msgs/Imu`, 1 Hz `sensor_msgs/NavSatFix`)
//! on a bag written here with the Rust test writer, uncompressed chunks of
//! 768 KiB (`rosbag record`'s default), noise in every value. Throughput is
//! the file's size. Target ≥ 100 MB/s, like the MCAP reader.
//!
//! `cargo bench -p vdbench-rosbag --bench read_ros1 -- --warm-up-time 1 --measurement-time 5`

// `criterion_group!` generates an undocumented public fn.
#![allow(missing_docs)]
// The walk's callbacks return RosbagError, large as in the library (lib.rs).
#![allow(clippy::result_large_err)]

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rand::Rng;
use vdbench_rosbag::msgs::{Header, Imu, NavSatFix};
use vdbench_rosbag::ros1::msgs::{decode_imu, decode_nav_sat_fix, encode, type_name};
use vdbench_rosbag::ros1::write::Ros1Writer;
use vdbench_rosbag::ros1::Ros1Bag;

/// IMU messages: 387 bytes each with their record → ~100 MB at 260,000
/// (21.7 min at 200 Hz).
const IMU_MESSAGES: u32 = 260_000;

/// A stamp `ns` after 1.3e9 s, in the shared header.
fn stamp(ns: u64, frame: &str) -> Header {
    let t = 1_300_000_000 * 1_000_000_000 + ns;
    Header {
        sec: i32::try_from(t / 1_000_000_000).unwrap_or(i32::MAX),
        nanosec: (t % 1_000_000_000) as u32,
        frame_id: frame.into(),
    }
}

fn make_bag() -> Vec<u8> {
    let mut w = Ros1Writer::new();
    let imu = w.add_connection("/imu/data", type_name::IMU);
    let fix = w.add_connection("/gnss/fix", type_name::NAV_SAT_FIX);
    // A reproducible uniform in [−1, 1), so every run writes the same bytes.
    let mut rng = vdbench_sim::rng::stream(23, "bench.read_ros1");
    let mut n = move || rng.gen::<f64>() * 2.0 - 1.0;
    let t0_ns = 1_300_000_000u64 * 1_000_000_000;
    for k in 0..IMU_MESSAGES {
        let ns = u64::from(k) * 5_000_000;
        let mut cov = [0.0; 9];
        cov[0] = -1.0;
        let m = Imu {
            header: stamp(ns, "imu_link"),
            orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
            orientation_covariance: cov,
            angular_velocity: [0.01 * n(), 0.01 * n(), 0.3 * n()],
            angular_velocity_covariance: [1e-4 * (1.0 + n()); 9],
            linear_acceleration: [n(), 0.5 * n(), 9.81 + 0.1 * n()],
            linear_acceleration_covariance: [1e-2 * (1.0 + n()); 9],
        };
        w.write(imu, t0_ns + ns + 100_000, &encode::imu(k, &m));
        if k % 200 == 0 {
            let f = NavSatFix {
                header: stamp(ns, "gnss"),
                status: 0,
                service: 1,
                latitude_deg: 48.0 + 1e-4 * n(),
                longitude_deg: 11.0 + 1e-4 * n(),
                altitude_m: 500.0 + n(),
                position_covariance: [4.0, 0.0, 0.0, 0.0, 4.0, 0.0, 0.0, 0.0, 9.0],
                position_covariance_type: 2,
            };
            w.write(fix, t0_ns + ns + 300_000, &encode::nav_sat_fix(k / 200, &f));
        }
    }
    w.finish()
}

/// Walks the bag, decodes every message, returns (IMU count, a checksum
/// of the values so nothing is optimised away).
fn read(bag: &Ros1Bag) -> (usize, f64) {
    let imu_id = std::cell::Cell::new(None);
    let mut n = 0;
    let mut sum = 0.0;
    bag.walk(
        |id, c| {
            if c.type_name == type_name::IMU {
                imu_id.set(Some(id));
            }
            bag.check_connection(c)
        },
        |id, _, data| {
            if Some(id) == imu_id.get() {
                let m = decode_imu(data).unwrap();
                sum += m.linear_acceleration[2] + m.angular_velocity[2];
                n += 1;
            } else {
                sum += decode_nav_sat_fix(data).unwrap().latitude_deg;
            }
            Ok(())
        },
    )
    .unwrap();
    (n, sum)
}

fn bench(c: &mut Criterion) {
    // Written to a temp file and read back from it, as a user's bag is
    // (the read itself then comes from the page cache).
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("uncompressed.bag");
    std::fs::write(&path, make_bag()).unwrap();
    let bag = Ros1Bag::open(&path).unwrap();
    let size = bag.len_bytes();
    eprintln!("uncompressed: {size} bytes ({:.1} MB)", size as f64 / 1e6);
    assert_eq!(read(&bag).0, IMU_MESSAGES as usize);
    let topics = bag.summary_topics().unwrap();
    assert_eq!(topics[0].count, IMU_MESSAGES as usize);
    let mut g = c.benchmark_group("read_ros1");
    g.sample_size(10);
    g.throughput(Throughput::Bytes(size as u64));
    g.bench_function("walk_decode/uncompressed", |b| b.iter(|| read(&bag)));
    g.bench_function("open_walk_decode/uncompressed", |b| {
        b.iter(|| read(&Ros1Bag::open(Path::new(&path)).unwrap()))
    });
    g.bench_function("summary_topics/uncompressed", |b| {
        b.iter(|| bag.summary_topics().unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! How fast the Rust side of the protocol moves sensor lines into a process
//! that discards them (`cat > /dev/null`), so that the pipe is never what
//! limits an external estimator. Throughput = sensor lines (GNSS + IMU).
//!
//! `cargo bench -p vdbench-external --bench pipe -- --warm-up-time 1 --measurement-time 5`
// std math is fine in benches: only production code must give the same bits
// on every machine (issue 14, clippy.toml).
#![allow(clippy::disallowed_methods)]
#![allow(missing_docs)] // criterion's macros generate undocumented functions

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use vdbench_estimator::driver::run_streams;
use vdbench_estimator::{Estimator, RunInfo, SensorNoise};
use vdbench_external::{ExternalEstimator, ExternalSpec};
use vdbench_types::{GnssFix, ImuSample};

/// 200 000 IMU samples at 100 Hz and a fix every second (2 000 fixes),
/// with values of realistic length.
fn streams() -> (Vec<GnssFix>, Vec<ImuSample>) {
    let imu: Vec<ImuSample> = (0..200_000)
        .map(|i| {
            let t_s = i as f64 * 0.01;
            ImuSample {
                t_s,
                psi_rad: (t_s * 0.1).sin(),
                r_radps: 0.1 * (t_s * 0.3).cos(),
                ax_mps2: 0.5 + 1e-3 * i as f64 % 1.0,
                ay_mps2: -0.25 * (t_s * 0.7).sin(),
                imu3d: None,
            }
        })
        .collect();
    let gnss = (0..2_000)
        .map(|i| GnssFix::position(i as f64, 2.0 * i as f64 + 0.123, (i as f64).sqrt()))
        .collect();
    (gnss, imu)
}

fn pipe(c: &mut Criterion) {
    let (gnss, imu) = streams();
    let spec = ExternalSpec::new(
        "discard",
        vec![
            "sh".into(),
            "-c".into(),
            // Read everything, then print only the header: every row is missing.
            "cat >/dev/null; echo t_s,x_m,y_m".into(),
        ],
    );
    let noise = SensorNoise::default();
    let mut g = c.benchmark_group("pipe");
    g.sample_size(10);
    g.throughput(Throughput::Elements((gnss.len() + imu.len()) as u64));
    g.bench_function("sensor_lines_to_discarding_process", |b| {
        b.iter(|| {
            let mut est = ExternalEstimator::start(&spec, &noise, &RunInfo::default());
            run_streams(&mut est, &gnss, &imu, &mut |_| {}).expect("ordered streams");
            // The process read every line (cat reached EOF) and answered no rows.
            let failure = est.take_failure().unwrap_or_default();
            assert!(failure.contains("too few estimate rows"), "{failure}");
        });
    });
    // The same lines formatted into memory only: the formatting's share.
    g.bench_function("format_only", |b| {
        let mut buf = Vec::with_capacity(16 << 20);
        b.iter(|| {
            buf.clear();
            let mut k = 0;
            for s in &imu {
                while k < gnss.len() && gnss[k].t_s <= s.t_s {
                    vdbench_external::protocol::write_gnss(&mut buf, &gnss[k]);
                    k += 1;
                }
                vdbench_external::protocol::write_imu(&mut buf, s);
            }
            buf.len()
        });
    });
    g.finish();
}

criterion_group!(benches, pipe);
criterion_main!(benches);

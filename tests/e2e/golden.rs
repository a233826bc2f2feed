//! The golden run (issue 14, portable bits): one small `vdbench run` with
//! every estimator and every noise source, its CSVs hashed and compared with
//! hashes committed here. The simulator, the noise (ChaCha20 +
//! `vdbench_types::PortableNormal`) and the estimators use only IEEE-754
//! arithmetic and the pure-Rust libm, so these hashes must be the same on
//! every machine, OS, C library and thread count; a difference is a
//! portability bug (or a behaviour change).
//!
//! Updating on purpose: when a change is meant to alter the numbers (a new
//! default, a fixed bug), run
//! `VDBENCH_GOLDEN_PRINT=1 cargo test -p vdbench --test e2e golden -- --nocapture`,
//! paste the printed table over [`EXPECTED`], and say in the commit message
//! why the numbers changed. Never update it to silence a difference between
//! two machines running the same code.

use crate::common::*;
use std::path::Path;

/// The scenario: a 30 s turn with time-varying forcing, process noise, GNSS
/// Gauss–Markov error and outliers, an outage and IMU bias random walks, so
/// that every random stream, the tail of the normal sampler and the
/// trigonometry of every estimator contribute to the files.
const SCENARIO: &str = r#"
name = "golden"
description = "issue 14 golden run: every noise source, every estimator"

[[forcing]]
t_start_s = 0.0
t_end_s = 12.0
fx_n = 20.0
mz_nm = 1.0

[[forcing]]
t_start_s = 12.0
t_end_s = 30.0
fx_n = 25.0
mz_nm = -0.8

[vehicle.force_noise]
fx_rw_n_per_sqrt_s = 2.0
fy_rw_n_per_sqrt_s = 1.0
mz_rw_nm_per_sqrt_s = 0.2

[sim]
duration_s = 30.0

[gnss]
rate_hz = 5.0
sigma_m = 2.5

[gnss.gauss_markov]
sigma_m = 1.0
tau_s = 20.0

[[gnss.outages]]
t_start_s = 14.0
t_end_s = 17.0

[gnss.outliers]
probability = 0.05
magnitude_m = 20.0

[imu]
rate_hz = 50.0
heading_sigma_deg = 5.0
gyro_sigma_dps = 5.0
accel_sigma_mps2 = 0.6

[imu.bias]
accel_x_mps2 = 0.05
gyro_dps = 0.2
accel_rw_mps2_per_sqrt_s = 0.01
gyro_rw_dps_per_sqrt_s = 0.05

[metrics]
steady_state_window_s = [10.0, 30.0]

[estimators]
run = ["cascade", "naive-ca", "ins-ekf", "ins-rts", "es-ins"]
"#;

const SEED: &str = "20260714";

/// FNV-1a-64 of each CSV of the golden run, in path order.
const EXPECTED: &[(&str, &str)] = &[
    ("estimates/cascade.csv", "5efac1b543a0576a"),
    ("estimates/es-ins.csv", "ef1745d25ce37c78"),
    ("estimates/ins-ekf.csv", "1fe5183edc468f15"),
    ("estimates/ins-rts.csv", "07e2e6ea27717ff2"),
    ("estimates/naive-ca.csv", "59cd15709bf4ad45"),
    ("gnss.csv", "49bbe83ae6c81e21"),
    ("imu.csv", "36dd176c73d7b0fa"),
    ("truth.csv", "123c2a346708aaff"),
];

/// FNV-1a, 64-bit, written out here (not imported) so the oracle does not
/// share code with the program under test.
fn fnv1a_64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// (relative path, hash) of every `*.csv` under `dir` (one level of
/// subdirectories), sorted by path.
fn csv_hashes(dir: &Path) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for sub in ["", "estimates"] {
        let Ok(entries) = std::fs::read_dir(dir.join(sub)) else {
            continue;
        };
        for e in entries {
            let path = e.expect("entry").path();
            if path.extension().is_some_and(|x| x == "csv") {
                let rel = Path::new(sub).join(path.file_name().expect("name"));
                let bytes = std::fs::read(&path).expect("read csv");
                out.push((
                    rel.to_string_lossy().replace('\\', "/"),
                    format!("{:016x}", fnv1a_64(&bytes)),
                ));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn fnv1a_reference_vectors() {
    assert_eq!(fnv1a_64(b""), 0xcbf2_9ce4_8422_2325);
    assert_eq!(fnv1a_64(b"foobar"), 0x8594_4171_f739_67e8);
}

#[test]
fn golden_run_csvs_have_the_committed_hashes() {
    let tmp = tempdir();
    let scenario = tmp.path().join("golden.toml");
    std::fs::write(&scenario, SCENARIO).expect("write scenario");
    let out = tmp.path().join("run");
    let args = [
        "run".as_ref(),
        scenario.as_os_str(),
        "--seed".as_ref(),
        SEED.as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ];
    assert_ok(&vdbench(args));
    let got = csv_hashes(&out);
    if std::env::var_os("VDBENCH_GOLDEN_PRINT").is_some() {
        println!("const EXPECTED: &[(&str, &str)] = &[");
        for (p, h) in &got {
            println!("    (\"{p}\", \"{h}\"),");
        }
        println!("];");
    }
    let expected: Vec<(String, String)> = EXPECTED
        .iter()
        .map(|(p, h)| (p.to_string(), h.to_string()))
        .collect();
    assert!(got.len() >= 8, "the run wrote too few CSVs: {got:?}");
    let diff: Vec<String> = got
        .iter()
        .filter(|g| !expected.contains(g))
        .map(|(p, h)| format!("{p}: got {h}"))
        .chain(
            expected
                .iter()
                .filter(|e| !got.contains(e))
                .map(|(p, h)| format!("{p}: expected {h}")),
        )
        .collect();
    assert!(
        diff.is_empty(),
        "golden CSV hashes differ (see this file's docs before updating):\n{}",
        diff.join("\n")
    );
}

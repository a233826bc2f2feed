//! Same seed → same bits; one independent stream per noise source (SPEC §2).

use rand::Rng;
use vdbench_sim::{
    rng::stream, simulate, GaussMarkovParams, ImuBiasParams, OutlierParams, SimScenario,
};
use vdbench_types::PortableNormal;

use crate::common::{circle, gnss_bits, imu_bits, truth_bits};

fn everything_on() -> SimScenario {
    let mut sc = circle();
    sc.gnss.gauss_markov = Some(GaussMarkovParams::default());
    sc.gnss.outliers = Some(OutlierParams {
        probability: 0.2,
        magnitude_m: 10.0,
    });
    sc.imu.bias = Some(ImuBiasParams {
        accel_bias_mps2: [0.1, 0.2],
        gyro_bias_radps: 0.01,
        accel_bias_rw_mps2_per_sqrt_s: 0.01,
        gyro_bias_rw_radps_per_sqrt_s: 0.001,
    });
    sc
}

#[test]
fn same_seed_same_bits_different_seed_different_noise() {
    let sc = everything_on();
    let (a, b, c) = (
        simulate(&sc, 42).unwrap(),
        simulate(&sc, 42).unwrap(),
        simulate(&sc, 43).unwrap(),
    );
    assert_eq!(truth_bits(&a), truth_bits(&b));
    assert_eq!(gnss_bits(&a), gnss_bits(&b));
    assert_eq!(imu_bits(&a), imu_bits(&b));
    // Truth does not depend on the seed; every measurement does.
    assert_eq!(truth_bits(&a), truth_bits(&c));
    assert!(a
        .gnss
        .iter()
        .zip(&c.gnss)
        .all(|(p, q)| p.x_m != q.x_m && p.y_m != q.y_m));
    assert!(a
        .imu
        .iter()
        .zip(&c.imu)
        .all(|(p, q)| p.psi_rad != q.psi_rad && p.r_radps != q.r_radps && p.ax_mps2 != q.ax_mps2));
}

#[test]
fn changing_the_gnss_rate_leaves_the_imu_stream_bit_identical() {
    let base = everything_on();
    let ref_imu = imu_bits(&simulate(&base, 5).unwrap());
    // 2 and 4 Hz fixes lie on the 1 ms grid: trajectory and IMU bit-identical.
    for rate in [2.0, 4.0, 8.0] {
        let mut sc = base.clone();
        sc.gnss.rate_hz = rate;
        assert_eq!(imu_bits(&simulate(&sc, 5).unwrap()), ref_imu, "{rate} Hz");
    }
    // GNSS options are other streams.
    let mut sc = base.clone();
    sc.gnss.gauss_markov = None;
    sc.gnss.outliers = None;
    sc.gnss.sigma_m = 10.0;
    assert_eq!(imu_bits(&simulate(&sc, 5).unwrap()), ref_imu);

    // 3 Hz is off the grid: its split steps change the trajectory by O(dt²)
    // per split, but the IMU noise draws are the same.
    let mut sc = base.clone();
    sc.gnss.rate_hz = 3.0;
    let (a, b) = (simulate(&base, 5).unwrap(), simulate(&sc, 5).unwrap());
    let max_diff = a
        .imu
        .iter()
        .zip(&b.imu)
        .flat_map(|(p, q)| {
            [
                p.r_radps - q.r_radps,
                p.ax_mps2 - q.ax_mps2,
                p.ay_mps2 - q.ay_mps2,
            ]
        })
        .fold(0.0f64, |m, d| m.max(d.abs()));
    eprintln!("GNSS 1 → 3 Hz: max IMU difference {max_diff:.2e}");
    assert!(max_diff < 1e-6);
    // With a vehicle at rest the truth is exactly zero, so IMU bits are equal.
    let mut rest = base.clone();
    rest.forcing.clear();
    let mut rest3 = rest.clone();
    rest3.gnss.rate_hz = 3.0;
    assert_eq!(
        imu_bits(&simulate(&rest, 5).unwrap()),
        imu_bits(&simulate(&rest3, 5).unwrap())
    );
}

#[test]
fn changing_the_imu_rate_leaves_the_gnss_stream_bit_identical() {
    let base = everything_on();
    let ref_gnss = gnss_bits(&simulate(&base, 6).unwrap());
    for rate in [10.0, 50.0, 100.0, 200.0] {
        let mut sc = base.clone();
        sc.imu.rate_hz = rate;
        assert_eq!(gnss_bits(&simulate(&sc, 6).unwrap()), ref_gnss, "{rate} Hz");
    }
    let mut sc = base.clone();
    sc.imu.bias = None;
    sc.imu.accel_sigma_mps2 = 2.0;
    assert_eq!(gnss_bits(&simulate(&sc, 6).unwrap()), ref_gnss);
    let mut rest = base.clone();
    rest.forcing.clear();
    let mut rest7 = rest.clone();
    rest7.imu.rate_hz = 7.0;
    assert_eq!(
        gnss_bits(&simulate(&rest, 6).unwrap()),
        gnss_bits(&simulate(&rest7, 6).unwrap())
    );
}

#[test]
fn streams_follow_the_documented_derivation() {
    // At rest at the origin, a fix is exactly σ·z from stream(seed, "gnss.noise"),
    // x then y per fix; the gyro is σ·z from stream(seed, "imu.gyro").
    let mut sc = SimScenario::default();
    sc.forcing.clear();
    let out = simulate(&sc, 77).unwrap();
    let mut g = stream(77, "gnss.noise");
    for f in &out.gnss {
        let (zx, zy): (f64, f64) = (g.sample(PortableNormal), g.sample(PortableNormal));
        assert_eq!(f.x_m.to_bits(), (0.0 + 2.5 * zx).to_bits());
        assert_eq!(f.y_m.to_bits(), (0.0 + 2.5 * zy).to_bits());
    }
    let mut r = stream(77, "imu.gyro");
    for s in &out.imu {
        let z: f64 = r.sample(PortableNormal);
        assert_eq!(
            s.r_radps.to_bits(),
            (0.0 + 5f64.to_radians() * z + 0.0).to_bits()
        );
    }
}

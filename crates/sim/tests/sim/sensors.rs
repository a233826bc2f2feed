//! Sensor statistics over ≥ 1e5 draws, outages and outliers (SPEC §2, Table 3).

use vdbench_sim::{simulate, GaussMarkovParams, ImuBiasParams, Outage, OutlierParams, SimScenario};
use vdbench_types::wrap_angle;

use crate::common::{assert_white, long_run, mean_std};

const N: f64 = 100_000.0;

#[test]
fn gnss_white_noise_statistics() {
    let sc = long_run(100.0, N);
    let out = simulate(&sc, 11).unwrap();
    let (mut ex, mut ey) = (Vec::new(), Vec::new());
    for f in &out.gnss {
        let t = out.truth_at(f.t_s).unwrap();
        ex.push(f.x_m - t.x_m);
        ey.push(f.y_m - t.y_m);
    }
    assert_white("gnss x", &ex, 2.5);
    assert_white("gnss y", &ey, 2.5);
    // x and y are independent draws.
    let rho = ex.iter().zip(&ey).map(|(a, b)| a * b).sum::<f64>() / (ex.len() as f64 * 6.25);
    assert!(rho.abs() < 4.0 / N.sqrt(), "corr(x, y) = {rho}");
}

#[test]
fn imu_noise_statistics() {
    let mut sc = long_run(100.0, N);
    sc.forcing[0].mz_nm = 1.0; // turning, so ψ wraps and r, v are non-zero
    let out = simulate(&sc, 12).unwrap();
    let (mut eh, mut eg, mut eax, mut eay) = (vec![], vec![], vec![], vec![]);
    for s in &out.imu {
        let t = out.truth_at(s.t_s).unwrap();
        eh.push(wrap_angle(s.psi_rad - t.psi_rad));
        eg.push(s.r_radps - t.r_radps);
        eax.push(s.ax_mps2 - t.ax_mps2);
        eay.push(s.ay_mps2 - t.ay_mps2);
        assert!(s.psi_rad > -std::f64::consts::PI && s.psi_rad <= std::f64::consts::PI);
    }
    assert_white("heading", &eh, 5f64.to_radians());
    assert_white("gyro", &eg, 5f64.to_radians());
    assert_white("accel x", &eax, 0.6);
    assert_white("accel y", &eay, 0.6);
}

fn autocorrelation(x: &[f64], lag: usize) -> f64 {
    let (mean, _) = mean_std(x);
    let c0: f64 = x.iter().map(|v| (v - mean).powi(2)).sum();
    let ck: f64 = x
        .windows(lag + 1)
        .map(|w| (w[0] - mean) * (w[lag] - mean))
        .sum();
    ck / c0
}

#[test]
fn gauss_markov_autocorrelation_at_lag_tau_is_e_inverse() {
    // 10 Hz, τ = 0.5 s → lag τ = 5 fixes. Bartlett: sd(ρ̂₅) ≈ √(3.03/N) = 0.0055,
    // so the 10 % band (0.037) is ~7 sd wide.
    let mut sc = long_run(10.0, N);
    sc.forcing.clear();
    sc.gnss.sigma_m = 0.0;
    sc.gnss.gauss_markov = Some(GaussMarkovParams {
        sigma_m: 3.0,
        tau_s: 0.5,
    });
    let out = simulate(&sc, 13).unwrap();
    for axis in 0..2 {
        let e: Vec<f64> = out
            .gnss
            .iter()
            .map(|f| {
                let t = out.truth_at(f.t_s).unwrap();
                if axis == 0 {
                    f.x_m - t.x_m
                } else {
                    f.y_m - t.y_m
                }
            })
            .collect();
        let rho = autocorrelation(&e, 5);
        let (_, std) = mean_std(&e);
        eprintln!("Gauss–Markov axis {axis}: ρ(τ) = {rho:.4} (e⁻¹ = 0.3679), σ̂ = {std:.4} (3)");
        assert!((rho / (-1f64).exp() - 1.0).abs() < 0.10, "ρ(τ) = {rho}");
        // Effective N ≈ N (1 − φ²)/(1 + φ²) ≈ 19700: sd(σ̂)/σ ≈ 0.5 %.
        assert!((std / 3.0 - 1.0).abs() < 0.02, "σ̂ = {std}");
    }
}

#[test]
fn gauss_markov_starts_stationary() {
    // First fix of 4000 runs: N(0, σ²) with σ = 3 (sd of σ̂/σ ≈ 0.8 %).
    let mut sc = SimScenario::default();
    sc.forcing.clear();
    sc.gnss.sigma_m = 0.0;
    sc.gnss.rate_hz = 10.0;
    sc.imu.rate_hz = 10.0;
    sc.sim.dt_s = 0.1;
    sc.sim.duration_s = 0.1;
    sc.gnss.gauss_markov = Some(GaussMarkovParams {
        sigma_m: 3.0,
        tau_s: 100.0,
    });
    let mut first = Vec::new();
    for seed in 0..4000 {
        let out = simulate(&sc, seed).unwrap();
        first.push(out.gnss[0].x_m);
        first.push(out.gnss[0].y_m);
    }
    let (mean, std) = mean_std(&first);
    eprintln!("Gauss–Markov first fix: mean {mean:.4}, σ̂ = {std:.4} (3)");
    assert!((std / 3.0 - 1.0).abs() < 0.04, "σ̂ = {std}");
    assert!(mean.abs() < 3.0 * 3.0 / (first.len() as f64).sqrt());
}

#[test]
fn imu_constant_bias_shifts_the_mean() {
    let mut sc = long_run(100.0, N);
    sc.imu.bias = Some(ImuBiasParams {
        accel_bias_mps2: [0.1, -0.05],
        gyro_bias_radps: 0.01,
        ..ImuBiasParams::default()
    });
    let out = simulate(&sc, 14).unwrap();
    let (mut eg, mut eax, mut eay) = (vec![], vec![], vec![]);
    for s in &out.imu {
        let t = out.truth_at(s.t_s).unwrap();
        eg.push(s.r_radps - t.r_radps - 0.01);
        eax.push(s.ax_mps2 - t.ax_mps2 - 0.1);
        eay.push(s.ay_mps2 - t.ay_mps2 + 0.05);
    }
    assert_white("gyro − bias", &eg, 5f64.to_radians());
    assert_white("accel x − bias", &eax, 0.6);
    assert_white("accel y − bias", &eay, 0.6);
}

#[test]
fn imu_bias_random_walk_increments_have_sigma_q_sqrt_t() {
    // Noise off: the error is the bias itself; its increments are q √T w,
    // T = 0.01 s, so σ = 0.01·0.1 = 1e-3 (gyro) and 0.05·0.1 = 5e-3 (accel).
    let mut sc = long_run(100.0, N);
    sc.imu.gyro_sigma_radps = 0.0;
    sc.imu.accel_sigma_mps2 = 0.0;
    sc.imu.bias = Some(ImuBiasParams {
        accel_bias_mps2: [0.2, 0.0],
        gyro_bias_radps: 0.0,
        accel_bias_rw_mps2_per_sqrt_s: 0.05,
        gyro_bias_rw_radps_per_sqrt_s: 0.01,
    });
    let out = simulate(&sc, 15).unwrap();
    let err = |i: usize| {
        let s = &out.imu[i];
        let t = out.truth_at(s.t_s).unwrap();
        [
            s.r_radps - t.r_radps,
            s.ax_mps2 - t.ax_mps2,
            s.ay_mps2 - t.ay_mps2,
        ]
    };
    assert!(
        (err(0)[1] - 0.2).abs() < 1e-15,
        "the walk starts at the constant bias"
    );
    let (mut dg, mut dax, mut day) = (vec![], vec![], vec![]);
    for i in 1..out.imu.len() {
        let (a, b) = (err(i - 1), err(i));
        dg.push(b[0] - a[0]);
        dax.push(b[1] - a[1]);
        day.push(b[2] - a[2]);
    }
    assert_white("gyro bias increments", &dg, 1e-3);
    assert_white("accel x bias increments", &dax, 5e-3);
    assert_white("accel y bias increments", &day, 5e-3);
}

#[test]
fn outages_drop_exactly_the_fixes_in_the_half_open_window() {
    let base = SimScenario::default();
    let mut sc = base.clone();
    sc.gnss.outages = vec![
        Outage {
            t_start_s: 10.0,
            t_end_s: 20.0,
        },
        Outage {
            t_start_s: 30.5,
            t_end_s: 32.5,
        },
        Outage {
            t_start_s: 31.0,
            t_end_s: 32.0,
        }, // overlapping
    ];
    let full = simulate(&base, 21).unwrap();
    let cut = simulate(&sc, 21).unwrap();
    let dropped = |t: f64| (10.0..20.0).contains(&t) || (30.5..32.5).contains(&t);
    let expected: Vec<_> = full
        .gnss
        .iter()
        .filter(|f| !dropped(f.t_s))
        .copied()
        .collect();
    // 61 fixes − {10, …, 19} − {31, 32} = 49; 20 is kept, 10 is not.
    assert_eq!(cut.gnss.len(), 49);
    assert_eq!(
        cut.gnss, expected,
        "kept fixes are bit-identical to the uncut run"
    );
    assert!(cut.gnss.iter().any(|f| f.t_s == 20.0));
    assert!(!cut.gnss.iter().any(|f| f.t_s == 10.0));
    // Truth and IMU do not see outages.
    assert_eq!(cut.truth, full.truth);
    assert_eq!(cut.imu, full.imu);
}

fn outlier_run(probability: f64) -> (usize, usize, Vec<[f64; 2]>) {
    let mut sc = long_run(100.0, N);
    sc.gnss.sigma_m = 0.0;
    sc.gnss.outliers = Some(OutlierParams {
        probability,
        magnitude_m: 50.0,
    });
    let out = simulate(&sc, 22).unwrap();
    let mut dirs = Vec::new();
    for f in &out.gnss {
        let t = out.truth_at(f.t_s).unwrap();
        let (dx, dy) = (f.x_m - t.x_m, f.y_m - t.y_m);
        let d = dx.hypot(dy);
        if d > 25.0 {
            assert!((d - 50.0).abs() < 1e-9, "jump of {d} m");
            dirs.push([dx / d, dy / d]);
        } else {
            assert!(d < 1e-9);
        }
    }
    (out.gnss.len(), dirs.len(), dirs)
}

#[test]
fn outliers_occur_at_the_configured_rate_in_uniform_directions() {
    let p = 0.1;
    let (n, k, dirs) = outlier_run(p);
    let n = n as f64;
    let sd = (n * p * (1.0 - p)).sqrt(); // binomial: 94.9
    eprintln!("outliers: {k} of {n} (expected {:.1} ± {sd:.1})", n * p);
    assert!((k as f64 - n * p).abs() < 4.0 * sd, "{k} outliers");
    // Uniform direction: E[cos] = E[sin] = 0 with sd √(1/2k).
    let m = k as f64;
    let (mc, ms) = dirs
        .iter()
        .fold((0.0, 0.0), |a, d| (a.0 + d[0] / m, a.1 + d[1] / m));
    assert!(mc.abs() < 4.0 * (0.5 / m).sqrt() && ms.abs() < 4.0 * (0.5 / m).sqrt());
    assert_eq!(outlier_run(0.0).1, 0);
    let (n1, k1, _) = outlier_run(1.0);
    assert_eq!(n1, k1);
}

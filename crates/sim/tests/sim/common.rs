//! Shared helpers: scenarios, statistics, bit patterns.

use vdbench_sim::{SimOutput, SimScenario};

pub use vdbench_sim::presets::segment as seg;

/// The thesis circle: Fx = 20 N and Mz = 1 N·m from t = 0, 60 s.
pub fn circle() -> SimScenario {
    SimScenario {
        forcing: vec![seg(0.0, 60.0, 20.0, 0.0, 1.0)],
        ..SimScenario::default()
    }
}

/// A long, fast-sampled run for sensor statistics: both sensors at `rate_hz`,
/// dt = one period, `n` intervals; the default straight forcing.
pub fn long_run(rate_hz: f64, n: f64) -> SimScenario {
    let mut s = SimScenario::default();
    s.gnss.rate_hz = rate_hz;
    s.imu.rate_hz = rate_hz;
    s.sim.dt_s = 1.0 / rate_hz;
    s.sim.duration_s = n / rate_hz;
    s
}

/// Sample mean and (n − 1) sample standard deviation.
pub fn mean_std(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

/// The SPEC-required statistics: σ̂ within 2 % of σ and |mean| < 3σ/√N.
pub fn assert_white(name: &str, errors: &[f64], sigma: f64) {
    assert!(
        errors.len() >= 100_000,
        "{name}: only {} draws",
        errors.len()
    );
    let (mean, std) = mean_std(errors);
    let n = errors.len() as f64;
    eprintln!(
        "{name}: N = {n}, mean = {mean:.3e} (3σ/√N = {:.3e}), σ̂/σ = {:.5}",
        3.0 * sigma / n.sqrt(),
        std / sigma
    );
    assert!(
        (std / sigma - 1.0).abs() < 0.02,
        "{name}: σ̂ = {std}, σ = {sigma}"
    );
    assert!(mean.abs() < 3.0 * sigma / n.sqrt(), "{name}: mean = {mean}");
}

/// Every f64 of a run as bit patterns, for bit-identity comparisons.
pub fn gnss_bits(out: &SimOutput) -> Vec<u64> {
    out.gnss
        .iter()
        .flat_map(|f| [f.t_s, f.x_m, f.y_m])
        .map(f64::to_bits)
        .collect()
}

/// IMU samples as bit patterns.
pub fn imu_bits(out: &SimOutput) -> Vec<u64> {
    out.imu
        .iter()
        .flat_map(|s| [s.t_s, s.psi_rad, s.r_radps, s.ax_mps2, s.ay_mps2])
        .map(f64::to_bits)
        .collect()
}

/// Truth samples as bit patterns.
pub fn truth_bits(out: &SimOutput) -> Vec<u64> {
    out.truth
        .iter()
        .flat_map(|s| {
            [
                s.t_s, s.x_m, s.y_m, s.psi_rad, s.u_mps, s.v_mps, s.r_radps, s.ax_mps2, s.ay_mps2,
            ]
        })
        .map(f64::to_bits)
        .collect()
}

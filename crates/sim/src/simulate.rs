//! The event loop: explicit Euler on the dt grid, stepping exactly onto every
//! sensor sample time and forcing boundary (SPEC §2).

use vdbench_types::{wrap_angle, GnssFix, ImuSample, TruthSample};

use rand::Rng;
use rand_chacha::ChaCha20Rng;
use rand_distr::StandardNormal;

use crate::dynamics::{euler_step, forcing_at, forcing_boundaries, specific_force, Force, State};
use crate::error::SimError;
use crate::params::ForceNoiseParams;
use crate::params::SimScenario;
use crate::rng::{stream, STREAM_FORCE_NOISE};
use crate::sensors::{GnssModel, ImuModel};

/// [`SimOutput::truth_at`] matches sample times closer than this (s).
pub const TRUTH_AT_TOLERANCE_S: f64 = 1e-9;

/// Everything one run produces.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SimOutput {
    /// Truth at every sensor sample time: the union of GNSS and IMU times,
    /// sorted and unique, starting at t = 0. Where a GNSS and an IMU time
    /// coincide the sample carries the GNSS time.
    pub truth: Vec<TruthSample>,
    /// GNSS fixes at t = k / gnss.rate_hz, outage fixes removed.
    pub gnss: Vec<GnssFix>,
    /// IMU samples at t = k / imu.rate_hz.
    pub imu: Vec<ImuSample>,
}

impl SimOutput {
    /// The truth sample at exactly `t_s` (|Δt| < [`TRUTH_AT_TOLERANCE_S`]),
    /// found by binary search; `None` if `t_s` is not a sample time.
    pub fn truth_at(&self, t_s: f64) -> Option<&TruthSample> {
        let i = self
            .truth
            .partition_point(|s| s.t_s < t_s - TRUTH_AT_TOLERANCE_S);
        self.truth
            .get(i)
            .filter(|s| (s.t_s - t_s).abs() < TRUTH_AT_TOLERANCE_S)
    }
}

/// Number of sample times k / rate (k = 0, 1, …) with k / rate <= duration,
/// each time computed from its integer k as the contract requires.
pub(crate) fn sample_count(rate_hz: f64, duration_s: f64) -> usize {
    // Validation bounds duration·rate by 1e7, so the casts cannot saturate.
    let mut n = (duration_s * rate_hz).floor() as usize;
    while ((n + 1) as f64) / rate_hz <= duration_s {
        n += 1;
    }
    while n > 0 && (n as f64) / rate_hz > duration_s {
        n -= 1;
    }
    n + 1
}

/// The time of sample `k` of a sensor with `n` samples, or +∞ past the last.
fn sample_time(k: usize, n: usize, rate_hz: f64) -> f64 {
    if k < n {
        k as f64 / rate_hz
    } else {
        f64::INFINITY
    }
}

/// Simulates `scenario` with noise seed `seed` (validates first).
///
/// Integration runs on the grid t = k·dt (k an integer). A sensor sample
/// time or forcing boundary that falls between two grid points splits that
/// step in two (a shorter step onto it, then the rest of the cell); one that
/// lies within 1e-6·dt (at most 1 ns) of a grid point is taken as on it. A
/// whole grid cell is always stepped with h = dt exactly, so changing one
/// sensor's rate among rates whose times lie on the grid leaves the
/// trajectory, and the other sensor's output, bit-identical.
pub fn simulate(scenario: &SimScenario, seed: u64) -> Result<SimOutput, SimError> {
    scenario.validate()?;
    let p = &scenario.vehicle;
    let dt = scenario.sim.dt_s;
    let duration = scenario.sim.duration_s;
    let tol = (1e-6 * dt).min(1e-9);
    let (rate_g, rate_i) = (scenario.gnss.rate_hz, scenario.imu.rate_hz);
    let n_g = sample_count(rate_g, duration);
    let n_i = sample_count(rate_i, duration);

    let boundaries = forcing_boundaries(&scenario.forcing, tol);
    // Boundaries at t = 0 are taken care of by the initial forcing.
    let mut bi = boundaries.partition_point(|&b| b <= tol);
    let mut force = forcing_at(&scenario.forcing, 0.0, tol);

    let mut gnss = GnssModel::new(&scenario.gnss, seed);
    let mut imu = ImuModel::new(&scenario.imu, seed);
    let mut out = SimOutput {
        truth: Vec::with_capacity(n_g + n_i),
        gnss: Vec::with_capacity(n_g),
        imu: Vec::with_capacity(n_i),
    };

    let mut disturbance = Disturbance::new(p.force_noise.as_ref(), dt, seed);

    let mut s = State::from(&scenario.initial);
    let mut k_grid: u64 = 0; // index of the last grid point at or before t_cur
    let mut t_cur = 0.0;
    let mut at_grid = true;
    let (mut gi, mut ii) = (0usize, 0usize);
    let mut t_g = sample_time(gi, n_g, rate_g);
    let mut t_i = sample_time(ii, n_i, rate_i);

    loop {
        let gnss_now = t_g <= t_cur + tol;
        let imu_now = t_i <= t_cur + tol;
        if gnss_now || imu_now {
            let [ax, ay] = specific_force(p, force.plus(disturbance.force), &s);
            let truth = TruthSample {
                t_s: if gnss_now { t_g } else { t_i },
                x_m: s.x,
                y_m: s.y,
                psi_rad: wrap_angle(s.psi),
                u_mps: s.u,
                v_mps: s.v,
                r_radps: s.r,
                ax_mps2: ax,
                ay_mps2: ay,
            };
            out.truth.push(truth);
            if gnss_now {
                if let Some(fix) = gnss.measure(t_g, &truth) {
                    out.gnss.push(fix);
                }
                gi += 1;
                t_g = sample_time(gi, n_g, rate_g);
            }
            if imu_now {
                out.imu.push(imu.measure(t_i, &truth));
                ii += 1;
                t_i = sample_time(ii, n_i, rate_i);
            }
        }
        if gi >= n_g && ii >= n_i {
            break;
        }

        let t_b = boundaries.get(bi).copied().unwrap_or(f64::INFINITY);
        let t_event = t_g.min(t_i).min(t_b);
        let t_grid = (k_grid + 1) as f64 * dt;
        let to_grid = t_grid <= t_event + tol;
        let t_to = if to_grid { t_grid } else { t_event };
        let h = if at_grid && to_grid { dt } else { t_to - t_cur };
        euler_step(p, force.plus(disturbance.force), &mut s, h);
        if to_grid {
            k_grid += 1;
            disturbance.step();
        }
        t_cur = t_to;
        at_grid = to_grid;

        let mut crossed = false;
        while bi < boundaries.len() && boundaries[bi] <= t_cur + tol {
            bi += 1;
            crossed = true;
        }
        if crossed {
            force = forcing_at(&scenario.forcing, t_cur, tol);
        }
    }
    Ok(out)
}

/// The process-noise disturbance force ([`ForceNoiseParams`]): a random
/// walk stepped at grid points only, so that sensor timing (which splits
/// cells) never changes the number of draws.
struct Disturbance {
    /// σ √dt per axis (Fx, Fy, Mz); `None` without process noise.
    step_sigma: Option<[f64; 3]>,
    rng: ChaCha20Rng,
    force: Force,
}

impl Disturbance {
    fn new(params: Option<&ForceNoiseParams>, dt_s: f64, seed: u64) -> Self {
        let sq = dt_s.sqrt();
        Self {
            step_sigma: params.map(|n| {
                [
                    n.fx_rw_n_per_sqrt_s * sq,
                    n.fy_rw_n_per_sqrt_s * sq,
                    n.mz_rw_nm_per_sqrt_s * sq,
                ]
            }),
            rng: stream(seed, STREAM_FORCE_NOISE),
            force: Force::default(),
        }
    }

    fn step(&mut self) {
        if let Some([sx, sy, sm]) = self.step_sigma {
            let mut w = || -> f64 { self.rng.sample(StandardNormal) };
            let (wx, wy, wm) = (w(), w(), w());
            self.force.fx += sx * wx;
            self.force.fy += sy * wy;
            self.force.mz += sm * wm;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_noise_is_a_random_walk_of_the_stated_intensity() {
        // Undamped, no forcing: u(t) = ∫ F_d/m, and F_d(T) ~ N(0, σ²T). Over
        // 400 seeds the sample variance of F_d(T)/m = a_x(T) must match
        // σ²T/m² = 4·10/400 = 0.1 (m/s²)² within sampling error
        // (σ of a variance estimate ≈ √(2/400) ≈ 7 %).
        let mut sc = crate::SimScenario::default();
        sc.forcing.clear();
        sc.vehicle.damping_surge_nspm = 0.0;
        sc.vehicle.damping_sway_nspm = 0.0;
        sc.vehicle.damping_yaw_nmsprad = 0.0;
        sc.vehicle.force_noise = Some(ForceNoiseParams {
            fx_rw_n_per_sqrt_s: 2.0,
            fy_rw_n_per_sqrt_s: 0.0,
            mz_rw_nm_per_sqrt_s: 0.0,
        });
        sc.sim.duration_s = 10.0;
        sc.sim.dt_s = 0.01;
        let finals: Vec<f64> = (0..400)
            .map(|seed| simulate(&sc, seed).unwrap().truth.last().unwrap().ax_mps2)
            .collect();
        let var = finals.iter().map(|a| a * a).sum::<f64>() / finals.len() as f64;
        assert!((var - 0.1).abs() < 0.025, "variance {var}");
        // Only the noisy axis moves; without the table nothing does.
        let one = simulate(&sc, 3).unwrap();
        assert!(one
            .truth
            .iter()
            .all(|t| t.ay_mps2 == 0.0 && t.r_radps == 0.0));
        sc.vehicle.force_noise = None;
        let quiet = simulate(&sc, 3).unwrap();
        assert!(quiet
            .truth
            .iter()
            .all(|t| t.ax_mps2 == 0.0 && t.u_mps == 0.0));
    }

    #[test]
    fn sample_counts_by_hand() {
        assert_eq!(sample_count(1.0, 60.0), 61); // 0, 1, …, 60
        assert_eq!(sample_count(20.0, 60.0), 1201);
        assert_eq!(sample_count(3.0, 1.0), 4); // 0, 1/3, 2/3, 1
        assert_eq!(sample_count(1.0, 1.5), 2);
        assert_eq!(sample_count(10.0, 0.7), 8); // 7/10 == 0.7 in f64
        assert_eq!(sample_count(1.0, 0.999), 1);
    }

    #[test]
    fn truth_at_finds_exact_times_only() {
        let out = SimOutput {
            truth: [0.0, 0.05, 0.1]
                .iter()
                .map(|&t| TruthSample {
                    t_s: t,
                    x_m: t * 10.0,
                    ..Default::default()
                })
                .collect(),
            ..Default::default()
        };
        assert_eq!(out.truth_at(0.05).map(|s| s.x_m), Some(0.5));
        assert_eq!(out.truth_at(0.1 + 5e-10).map(|s| s.x_m), Some(1.0));
        assert!(out.truth_at(0.07).is_none());
        assert!(out.truth_at(0.1 + 2e-9).is_none());
        assert!(out.truth_at(f64::NAN).is_none());
        assert!(out.truth_at(-1.0).is_none());
    }
}

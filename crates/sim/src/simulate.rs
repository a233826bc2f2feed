//! The event loop: explicit Euler on the dt grid, stepping exactly onto every
//! sensor sample time and forcing boundary (SPEC §2).

use vdbench_types::{wrap_angle, GnssFix, ImuSample, TruthSample};

use rand::Rng;
use rand_chacha::ChaCha20Rng;
use vdbench_types::PortableNormal;

use crate::dynamics::{
    euler_step, forcing_boundaries, specific_force, Force, ForcingCursor, State,
};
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

/// The event grid of a scenario: the integration step, the time tolerance
/// of its events, each sensor's rate and sample count, and the forcing
/// boundaries (`bi` is the first after t = 0; those at t = 0 are taken care
/// of by the initial forcing). The simulator and both floors walk this one
/// grid, so they split time at the same instants.
pub(crate) struct EventGrid {
    pub dt: f64,
    pub tol: f64,
    pub rate_g: f64,
    pub rate_i: f64,
    pub n_g: usize,
    pub n_i: usize,
    pub boundaries: Vec<f64>,
    pub bi: usize,
}

impl EventGrid {
    /// The grid of `scenario` (validated by the caller).
    pub fn of(scenario: &SimScenario) -> Self {
        let dt = scenario.sim.dt_s;
        let duration = scenario.sim.duration_s;
        let tol = (1e-6 * dt).min(1e-9);
        let (rate_g, rate_i) = (scenario.gnss.rate_hz, scenario.imu.rate_hz);
        let boundaries = forcing_boundaries(&scenario.forcing, tol);
        let bi = boundaries.partition_point(|&b| b <= tol);
        Self {
            dt,
            tol,
            rate_g,
            rate_i,
            n_g: sample_count(rate_g, duration),
            n_i: sample_count(rate_i, duration),
            boundaries,
            bi,
        }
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

/// One sample time of a run: the truth there and what the sensors produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimEvent {
    /// Truth at this sample time (the GNSS time where both sensors sample).
    pub truth: TruthSample,
    /// The fix taken now: `None` between fix times and during outages.
    pub gnss: Option<GnssFix>,
    /// The IMU sample taken now: `None` between IMU times.
    pub imu: Option<ImuSample>,
}

/// A run as a stream of [`SimEvent`]s in time order, in constant memory:
/// [`simulate`] collects exactly these events, so the two are bit-identical.
///
/// Integration runs on the grid t = k·dt (k an integer). A sensor sample
/// time or forcing boundary that falls between two grid points splits that
/// step in two (a shorter step onto it, then the rest of the cell); one that
/// lies within 1e-6·dt (at most 1 ns) of a grid point is taken as on it. A
/// whole grid cell is always stepped with h = dt exactly, so changing one
/// sensor's rate among rates whose times lie on the grid leaves the
/// trajectory, and the other sensor's output, bit-identical.
pub struct Simulation<'a> {
    scenario: &'a SimScenario,
    grid: EventGrid,
    /// The next forcing boundary (`grid.boundaries[bi]`) not yet passed.
    bi: usize,
    cursor: ForcingCursor,
    force: Force,
    /// The process-noise force added to `force` (`vehicle.force_noise`).
    disturbance: Disturbance,
    gnss: GnssModel<'a>,
    imu: ImuModel,
    s: State,
    /// Index of the last grid point at or before `t_cur`.
    k_grid: u64,
    t_cur: f64,
    at_grid: bool,
    gi: usize,
    ii: usize,
    t_g: f64,
    t_i: f64,
    done: bool,
}

impl<'a> Simulation<'a> {
    /// Validates `scenario` and sets up its run with noise seed `seed`.
    pub fn new(scenario: &'a SimScenario, seed: u64) -> Result<Self, SimError> {
        scenario.validate()?;
        let grid = EventGrid::of(scenario);
        let mut cursor = ForcingCursor::new(&scenario.forcing, grid.tol);
        let force = cursor.at(&scenario.forcing, 0.0);
        Ok(Self {
            scenario,
            bi: grid.bi,
            cursor,
            force,
            disturbance: Disturbance::new(scenario.vehicle.force_noise.as_ref(), grid.dt, seed),
            gnss: GnssModel::new(&scenario.gnss, seed),
            imu: ImuModel::new(&scenario.imu, seed),
            s: State::from(&scenario.initial),
            k_grid: 0,
            t_cur: 0.0,
            at_grid: true,
            gi: 0,
            ii: 0,
            t_g: sample_time(0, grid.n_g, grid.rate_g),
            t_i: sample_time(0, grid.n_i, grid.rate_i),
            grid,
            done: false,
        })
    }

    /// Nominal (GNSS fix times, IMU samples) of the run, outage fixes included.
    pub fn sample_counts(&self) -> (usize, usize) {
        (self.grid.n_g, self.grid.n_i)
    }

    /// The event at the current time, if a sensor samples now.
    fn sample_if_due(&mut self) -> Option<SimEvent> {
        let gnss_now = self.t_g <= self.t_cur + self.grid.tol;
        let imu_now = self.t_i <= self.t_cur + self.grid.tol;
        if !(gnss_now || imu_now) {
            return None;
        }
        let s = &self.s;
        let f = self.force.plus(self.disturbance.force);
        let [ax, ay] = specific_force(&self.scenario.vehicle, f, s);
        let truth = TruthSample {
            t_s: if gnss_now { self.t_g } else { self.t_i },
            x_m: s.x,
            y_m: s.y,
            psi_rad: wrap_angle(s.psi),
            u_mps: s.u,
            v_mps: s.v,
            r_radps: s.r,
            ax_mps2: ax,
            ay_mps2: ay,
        };
        let mut event = SimEvent {
            truth,
            gnss: None,
            imu: None,
        };
        if gnss_now {
            event.gnss = self.gnss.measure(self.t_g, &truth);
            self.gi += 1;
            self.t_g = sample_time(self.gi, self.grid.n_g, self.grid.rate_g);
        }
        if imu_now {
            event.imu = Some(self.imu.measure(self.t_i, &truth));
            self.ii += 1;
            self.t_i = sample_time(self.ii, self.grid.n_i, self.grid.rate_i);
        }
        Some(event)
    }

    /// One integration step onto the next grid point or event time.
    fn step(&mut self) {
        let t_b = self
            .grid
            .boundaries
            .get(self.bi)
            .copied()
            .unwrap_or(f64::INFINITY);
        let t_event = self.t_g.min(self.t_i).min(t_b);
        let t_grid = (self.k_grid + 1) as f64 * self.grid.dt;
        let to_grid = t_grid <= t_event + self.grid.tol;
        let t_to = if to_grid { t_grid } else { t_event };
        let h = if self.at_grid && to_grid {
            self.grid.dt
        } else {
            t_to - self.t_cur
        };
        let f = self.force.plus(self.disturbance.force);
        euler_step(&self.scenario.vehicle, f, &mut self.s, h);
        if to_grid {
            self.k_grid += 1;
            self.disturbance.step();
        }
        self.t_cur = t_to;
        self.at_grid = to_grid;

        let mut crossed = false;
        while self.bi < self.grid.boundaries.len()
            && self.grid.boundaries[self.bi] <= self.t_cur + self.grid.tol
        {
            self.bi += 1;
            crossed = true;
        }
        if crossed {
            self.force = self.cursor.at(&self.scenario.forcing, self.t_cur);
        }
    }
}

impl std::fmt::Debug for Simulation<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("t_s", &self.t_cur)
            .field("gnss_fixes_done", &self.gi)
            .field("imu_samples_done", &self.ii)
            .finish_non_exhaustive()
    }
}

impl Iterator for Simulation<'_> {
    type Item = SimEvent;

    fn next(&mut self) -> Option<SimEvent> {
        loop {
            if self.done {
                return None;
            }
            let event = self.sample_if_due();
            if self.gi >= self.grid.n_g && self.ii >= self.grid.n_i {
                self.done = true;
            } else {
                self.step();
            }
            if event.is_some() {
                return event;
            }
        }
    }
}

/// Simulates `scenario` with noise seed `seed` (validates first): every
/// event of [`Simulation`], collected.
pub fn simulate(scenario: &SimScenario, seed: u64) -> Result<SimOutput, SimError> {
    let run = Simulation::new(scenario, seed)?;
    let (n_g, n_i) = run.sample_counts();
    let mut out = SimOutput {
        truth: Vec::with_capacity(n_g + n_i),
        gnss: Vec::with_capacity(n_g),
        imu: Vec::with_capacity(n_i),
    };
    for event in run {
        out.truth.push(event.truth);
        out.gnss.extend(event.gnss);
        out.imu.extend(event.imu);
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
            let mut w = || -> f64 { self.rng.sample(PortableNormal) };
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

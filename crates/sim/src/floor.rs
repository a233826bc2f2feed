//! The true floor of a simulated run: the causal Cramér–Rao bound (CRB) of
//! its deterministic unknowns.
//!
//! The simulated truth has no process noise: it is fixed by the initial state
//! and the forcing. With the vehicle model, the forcing switch times and the
//! sensor noise known, the unknowns are
//!
//! * θ₀ = (x₀, y₀, ψ₀, u₀, v₀, r₀), the initial pose and twist, and
//! * (Fx, Fy, Mz) of every *forcing piece*: the intervals between consecutive
//!   switch times (every segment start and end). Overlapping segments add, so
//!   a piece's force is the sum of the segments over it; gaps between
//!   segments are pieces too — the floor does not assume the force there is
//!   known to be zero, since no estimator is told so.
//!
//! Every measurement is y = h(x(t; θ)) + white noise with the scenario's σ,
//! so the Fisher information of all data up to time t is
//! J(t) = Σ_{t_k ≤ t} H_kᵀ R⁻¹ H_k with H_k = ∂h/∂θ along the noise-free
//! truth, and any unbiased estimator of a state component g(θ) = x_i(t; θ)
//! from that data has variance ≥ ∇gᵀ J(t)⁺ ∇g (the causal form: an online
//! filter at t has seen exactly this data). The sensitivities ∂x/∂θ are
//! propagated exactly by the variational equations of the same explicit-Euler
//! steps the simulator takes (no finite differences), on the same step
//! schedule (a test checks the nominal trajectory is the simulator's truth
//! bit for bit).
//!
//! A component whose gradient is not in the range of J(t) is not yet
//! identifiable (e.g. body velocity before the second GNSS fix, heading
//! without an AHRS); its bound is +∞ and the summaries count such samples
//! instead of averaging them.
//!
//! **What the floor leaves out.** Only the white-noise σ of each sensor
//! enters; Gauss–Markov GNSS error, outliers and IMU biases are not modelled
//! ([`FloorInputs::ignored`] lists those a scenario has), so with them the
//! floor is optimistic. An estimator whose prior (its initialisation) or bias
//! happens to favour the truth can beat the floor; an unbiased one cannot.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use vdbench_types::portable;

use crate::dynamics::{euler_step, forcing_at, forcing_boundaries, Force, State};
use crate::error::SimError;
use crate::params::SimScenario;
use crate::simulate::sample_count;

/// Number of initial-state unknowns (x, y, ψ, u, v, r).
const N_STATE: usize = 6;
/// Indices of the integrated state in the sensitivity rows.
const X: usize = 0;
const Y: usize = 1;
const PSI: usize = 2;
const U: usize = 3;
const V: usize = 4;
const R: usize = 5;

/// Eigenvalues of the Jacobi-scaled information below this fraction of the
/// largest are taken as zero (the scaled matrix has unit diagonal, so its
/// eigenvalues lie in [0, p]; structural null directions sit at rounding level).
const EIGEN_REL_TOL: f64 = 1e-11;
/// A gradient whose relative part outside the retained eigenspace exceeds
/// this is "not identifiable" (bound +∞).
const RANGE_REL_TOL: f64 = 1e-6;

/// Which sensors the floor uses, and their white-noise σ.
#[derive(Debug, Clone, PartialEq)]
pub struct FloorInputs {
    /// GNSS position σ per map axis (m); `None` leaves GNSS out.
    pub gnss_sigma_m: Option<f64>,
    /// AHRS heading σ (rad); `None` leaves the AHRS out.
    pub heading_sigma_rad: Option<f64>,
    /// Gyro σ (rad/s); `None` leaves the gyro out.
    pub gyro_sigma_radps: Option<f64>,
    /// Accelerometer σ per body axis (m/s²); `None` leaves it out.
    pub accel_sigma_mps2: Option<f64>,
    /// The scenario's error processes the floor does not model (for reports).
    pub ignored: Vec<&'static str>,
}

impl FloorInputs {
    /// Every sensor of `scenario` with its white-noise σ, and the list of
    /// its error processes the floor leaves out.
    pub fn of(scenario: &SimScenario) -> Self {
        let mut ignored = Vec::new();
        if scenario.gnss.gauss_markov.is_some() {
            ignored.push("gnss.gauss_markov");
        }
        if scenario.gnss.outliers.is_some() {
            ignored.push("gnss.outliers");
        }
        if scenario.imu.bias.is_some() {
            ignored.push("imu.bias");
        }
        Self {
            gnss_sigma_m: Some(scenario.gnss.sigma_m),
            heading_sigma_rad: Some(scenario.imu.heading_sigma_rad),
            gyro_sigma_radps: Some(scenario.imu.gyro_sigma_radps),
            accel_sigma_mps2: Some(scenario.imu.accel_sigma_mps2),
            ignored,
        }
    }
}

/// The causal CRB at one sensor sample time. Variances are +∞ where the
/// quantity is not yet identifiable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloorSample {
    /// Sample time (s): a GNSS or IMU sample time, as in the truth track.
    pub t_s: f64,
    /// Whether a GNSS fix (outside outages) is taken at this time.
    pub fresh_gnss: bool,
    /// Bound on the variance of map x and y (m²).
    pub pos_var_m2: [f64; 2],
    /// Bound on the variance of body surge u and sway v (m²/s²).
    pub vel_var_m2ps2: [f64; 2],
    /// Bound on the variance of heading ψ (rad²).
    pub heading_var_rad2: f64,
    /// Bound on the variance of yaw rate r (rad²/s²).
    pub yaw_rate_var_rad2ps2: f64,
}

/// The floor along one run.
#[derive(Debug, Clone, PartialEq)]
pub struct FloorTrack {
    /// One entry per truth sample time, in time order.
    pub samples: Vec<FloorSample>,
    /// Number of unknowns (6 + 3 per forcing piece).
    pub n_unknowns: usize,
    /// The nominal (noise-free) truth trajectory (x, y, ψ unwrapped, u, v, r)
    /// at each sample, for the consistency test against the simulator.
    pub nominal: Vec<[f64; 6]>,
    /// The Fisher information of the whole run (p × p).
    pub info_final: DMatrix<f64>,
}

/// The RMS floor over a scored part of the run: sqrt of the mean bound
/// variance over the samples where the quantity is identifiable — the
/// smallest RMSE (as `vdbench_sweep::Metrics` computes it) an unbiased
/// estimator could reach on those samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloorSummary {
    /// 2D position floor (m).
    pub pos_rmse_m: f64,
    /// 2D position floor over samples without a fresh GNSS fix (m).
    pub dr_rmse_m: f64,
    /// Body velocity floor sqrt(mean(var u + var v)) (m/s).
    pub vel_rmse_mps: f64,
    /// Surge floor (m/s).
    pub vel_u_rmse_mps: f64,
    /// Sway floor (m/s).
    pub vel_v_rmse_mps: f64,
    /// Heading floor (°).
    pub heading_rmse_deg: f64,
    /// Yaw-rate floor (°/s).
    pub yaw_rate_rmse_dps: f64,
    /// Samples scored (t − t0 ≥ warm-up).
    pub n_samples: usize,
    /// Scored samples at which some quantity was not yet identifiable (left
    /// out of that quantity's mean).
    pub n_unidentified: usize,
}

/// Mean of the finite values, NaN if none.
fn mean_finite(sum: f64, n: usize) -> f64 {
    if n == 0 {
        f64::NAN
    } else {
        sum / n as f64
    }
}

impl FloorTrack {
    /// The RMS floor over samples with `t ≥ warmup_s` (the same warm-up as
    /// the metrics; the simulator starts at t = 0).
    pub fn summary(&self, warmup_s: f64) -> FloorSummary {
        // (sum, count) per quantity.
        let mut acc = [(0.0, 0usize); 7];
        let mut n_samples = 0;
        let mut n_unidentified = 0;
        for s in self.samples.iter().filter(|s| s.t_s >= warmup_s) {
            n_samples += 1;
            let pos = s.pos_var_m2[0] + s.pos_var_m2[1];
            let vel = s.vel_var_m2ps2[0] + s.vel_var_m2ps2[1];
            let vals = [
                pos,
                if s.fresh_gnss { f64::NAN } else { pos },
                vel,
                s.vel_var_m2ps2[0],
                s.vel_var_m2ps2[1],
                s.heading_var_rad2.to_degrees().to_degrees(),
                s.yaw_rate_var_rad2ps2.to_degrees().to_degrees(),
            ];
            let mut unidentified = false;
            for (a, v) in acc.iter_mut().zip(vals) {
                if v.is_finite() {
                    a.0 += v;
                    a.1 += 1;
                } else if v == f64::INFINITY {
                    unidentified = true;
                }
            }
            n_unidentified += usize::from(unidentified);
        }
        let rms = |i: usize| mean_finite(acc[i].0, acc[i].1).sqrt();
        FloorSummary {
            pos_rmse_m: rms(0),
            dr_rmse_m: rms(1),
            vel_rmse_mps: rms(2),
            vel_u_rmse_mps: rms(3),
            vel_v_rmse_mps: rms(4),
            heading_rmse_deg: rms(5),
            yaw_rate_rmse_dps: rms(6),
            n_samples,
            n_unidentified,
        }
    }
}

/// Sensitivities ∂(x, y, ψ, u, v, r)/∂θ and the Fisher information J.
struct Variational {
    /// 6 × p.
    sens: DMatrix<f64>,
    /// p × p.
    info: DMatrix<f64>,
    /// Row scratch (p).
    row: DVector<f64>,
}

impl Variational {
    /// Adds one scalar measurement with gradient `self.row` and σ.
    fn add_row(&mut self, sigma: f64) {
        let w = 1.0 / (sigma * sigma);
        self.info.ger(w, &self.row, &self.row, 1.0);
    }

    /// The variational equations of [`euler_step`] (same derivatives, old
    /// state): S ← A S + B E_piece, with A = ∂step/∂state and B = ∂step/∂F.
    fn step(&mut self, sc: &SimScenario, s: &State, piece: usize, h: f64) {
        let p = &sc.vehicle;
        let (sin, cos) = portable::sin_cos(s.psi);
        let (cx, cy) = (h / p.mass_kg, h / p.mass_kg);
        let cor = if p.coriolis { 1.0 } else { 0.0 };
        // Coefficients of the old state's rows, as in the Euler step:
        let psi_to_x = -sin * s.u - cos * s.v;
        let psi_to_y = cos * s.u - sin * s.v;
        let keep_u = 1.0 - h * p.damping_surge_nspm / p.mass_kg;
        let keep_v = 1.0 - h * p.damping_sway_nspm / p.mass_kg;
        let keep_r = 1.0 - h * p.damping_yaw_nmsprad / p.inertia_kgm2;
        let cor_h = cor * h;
        // Column by column (one unknown at a time), in place and without
        // temporaries: the same operations in the same order as the row
        // expressions in the comments, so the same bits.
        for j in 0..self.sens.ncols() {
            let mut c = self.sens.column_mut(j);
            let (x, y, psi, u, v, r) = (c[X], c[Y], c[PSI], c[U], c[V], c[R]);
            // x' = x + h (cos ψ u − sin ψ v)
            c[X] = x + (psi * psi_to_x + u * cos - v * sin) * h;
            // y' = y + h (sin ψ u + cos ψ v)
            c[Y] = y + (psi * psi_to_y + u * sin + v * cos) * h;
            // ψ' = ψ + h r
            c[PSI] = psi + r * h;
            // u' = u + h ((Fx − bx u)/m + r v)
            c[U] = u * keep_u + (r * s.v + v * s.r) * cor_h;
            // v' = v + h ((Fy − by v)/m − r u)
            c[V] = v * keep_v - (r * s.u + u * s.r) * cor_h;
            // r' = r + h (Mz − bψ r)/I
            c[R] = r * keep_r;
        }
        let col = N_STATE + 3 * piece;
        self.sens[(U, col)] += cx;
        self.sens[(V, col + 1)] += cy;
        self.sens[(R, col + 2)] += h / p.inertia_kgm2;
    }
}

/// ∇gᵀ J⁺ ∇g for each gradient row of `grads` (k × p), +∞ where a gradient
/// leaves the range of J. J is Jacobi-scaled first (unknowns in N, m, rad
/// differ by orders of magnitude).
fn bounds(info: &DMatrix<f64>, grads: &DMatrix<f64>) -> Vec<f64> {
    let p = info.nrows();
    let d: Vec<f64> = (0..p)
        .map(|i| {
            let v = info[(i, i)];
            if v > 0.0 {
                v.sqrt()
            } else {
                1.0
            }
        })
        .collect();
    let scaled = DMatrix::from_fn(p, p, |i, j| info[(i, j)] / (d[i] * d[j]));
    let eig = SymmetricEigen::new(scaled);
    let lambda_max = eig.eigenvalues.max().max(0.0);
    (0..grads.nrows())
        .map(|k| {
            let g = DVector::from_fn(p, |i, _| grads[(k, i)] / d[i]);
            let g_norm = g.norm();
            if g_norm == 0.0 {
                return 0.0;
            }
            let mut var = 0.0;
            let mut in_range = DVector::zeros(p);
            for (j, &l) in eig.eigenvalues.iter().enumerate() {
                if l > EIGEN_REL_TOL * lambda_max {
                    let v = eig.eigenvectors.column(j);
                    let c = v.dot(&g);
                    var += c * c / l;
                    in_range.axpy(c, &v, 1.0);
                }
            }
            if (g - in_range).norm() > RANGE_REL_TOL * g_norm {
                f64::INFINITY
            } else {
                var
            }
        })
        .collect()
}

/// The time of sample `k` of a sensor with `n` samples, or +∞ past the last
/// (as the simulator's event loop).
fn sample_time(k: usize, n: usize, rate_hz: f64) -> f64 {
    if k < n {
        k as f64 / rate_hz
    } else {
        f64::INFINITY
    }
}

/// The causal CRB of `scenario`'s deterministic unknowns at every truth
/// sample time, with the sensors and σ of `inputs` (validates first).
///
/// Steps exactly as [`crate::simulate`] does (same grid, same splits onto
/// sample times and forcing boundaries), carrying the sensitivities along.
pub fn crb_floor(scenario: &SimScenario, inputs: &FloorInputs) -> Result<FloorTrack, SimError> {
    walk(scenario, inputs, Bounds::Running)
}

/// The floor of an offline smoother: the CRB of the state at each sample
/// time from *all* the run's data (the causal floor does not bind an
/// estimator that looks ahead). Two passes: the first collects the whole
/// run's information (no bounds: the cheap part), the second evaluates it
/// along the sensitivities.
pub fn crb_floor_smoothed(
    scenario: &SimScenario,
    inputs: &FloorInputs,
) -> Result<FloorTrack, SimError> {
    let all_data = walk(scenario, inputs, Bounds::None)?.info_final;
    walk(scenario, inputs, Bounds::AllData(&all_data))
}

/// Both floors, [`crb_floor`] and [`crb_floor_smoothed`], bit for bit as
/// those give them, in about the time of one: the information-only pass
/// runs first, then the two bound-evaluating walks (one eigendecomposition
/// per sample each: the cost) on two threads.
pub fn crb_floors(
    scenario: &SimScenario,
    inputs: &FloorInputs,
) -> Result<(FloorTrack, FloorTrack), SimError> {
    let all_data = walk(scenario, inputs, Bounds::None)?.info_final;
    std::thread::scope(|scope| {
        let smoothed = scope.spawn(|| walk(scenario, inputs, Bounds::AllData(&all_data)));
        let causal = walk(scenario, inputs, Bounds::Running);
        let smoothed = smoothed
            .join()
            .unwrap_or_else(|e| std::panic::resume_unwind(e));
        Ok((causal?, smoothed?))
    })
}

/// Which information [`walk`] evaluates the bounds with at each sample.
#[derive(Clone, Copy)]
enum Bounds<'a> {
    /// None: the walk only accumulates the information (`info_final`).
    None,
    /// The information of the data up to the sample (the causal floor).
    Running,
    /// The information of the whole run (the smoother's floor).
    AllData(&'a DMatrix<f64>),
}

/// The event loop shared by both floors; `mode` says which information the
/// bounds at each sample use (none: only `info_final` is wanted).
fn walk(
    scenario: &SimScenario,
    inputs: &FloorInputs,
    mode: Bounds,
) -> Result<FloorTrack, SimError> {
    scenario.validate()?;
    for (field, v) in [
        ("floor.gnss_sigma_m", inputs.gnss_sigma_m),
        ("floor.heading_sigma_rad", inputs.heading_sigma_rad),
        ("floor.gyro_sigma_radps", inputs.gyro_sigma_radps),
        ("floor.accel_sigma_mps2", inputs.accel_sigma_mps2),
    ] {
        if let Some(s) = v {
            if !(s.is_finite() && s > 0.0) {
                return Err(SimError::invalid(field, s, "> 0 and finite"));
            }
        }
    }
    let p = &scenario.vehicle;
    let dt = scenario.sim.dt_s;
    let duration = scenario.sim.duration_s;
    let tol = (1e-6 * dt).min(1e-9);
    let (rate_g, rate_i) = (scenario.gnss.rate_hz, scenario.imu.rate_hz);
    let n_g = sample_count(rate_g, duration);
    let n_i = sample_count(rate_i, duration);
    let boundaries = forcing_boundaries(&scenario.forcing, tol);
    let mut bi = boundaries.partition_point(|&b| b <= tol);
    let n_pieces = 1 + boundaries.len() - bi;
    let n_theta = N_STATE + 3 * n_pieces;
    let mut force: Force = forcing_at(&scenario.forcing, 0.0, tol);
    let mut piece = 0usize;

    let mut var = Variational {
        sens: DMatrix::zeros(N_STATE, n_theta),
        info: DMatrix::zeros(n_theta, n_theta),
        row: DVector::zeros(n_theta),
    };
    for i in 0..N_STATE {
        var.sens[(i, i)] = 1.0;
    }
    let n_samples = if matches!(mode, Bounds::None) {
        0
    } else {
        n_g + n_i
    };
    let mut track = FloorTrack {
        samples: Vec::with_capacity(n_samples),
        n_unknowns: n_theta,
        nominal: Vec::with_capacity(n_samples),
        info_final: DMatrix::zeros(0, 0),
    };

    let mut s = State::from(&scenario.initial);
    let mut k_grid: u64 = 0;
    let mut t_cur = 0.0;
    let mut at_grid = true;
    let (mut gi, mut ii) = (0usize, 0usize);
    let mut t_g = sample_time(gi, n_g, rate_g);
    let mut t_i = sample_time(ii, n_i, rate_i);
    loop {
        let gnss_now = t_g <= t_cur + tol;
        let imu_now = t_i <= t_cur + tol;
        if gnss_now || imu_now {
            let t_s = if gnss_now { t_g } else { t_i };
            let fresh_gnss = gnss_now
                && !scenario
                    .gnss
                    .outages
                    .iter()
                    .any(|o| o.t_start_s <= t_g && t_g < o.t_end_s);
            measure(&mut var, scenario, inputs, piece, fresh_gnss, imu_now);
            let info = match mode {
                Bounds::None => None,
                Bounds::Running => Some(&var.info),
                Bounds::AllData(all) => Some(all),
            };
            if let Some(info) = info {
                track
                    .samples
                    .push(sample_bounds(&var.sens, info, t_s, fresh_gnss));
                track.nominal.push([s.x, s.y, s.psi, s.u, s.v, s.r]);
            }
            if gnss_now {
                gi += 1;
                t_g = sample_time(gi, n_g, rate_g);
            }
            if imu_now {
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
        var.step(scenario, &s, piece, h);
        euler_step(p, force, &mut s, h);
        if to_grid {
            k_grid += 1;
        }
        t_cur = t_to;
        at_grid = to_grid;
        let mut crossed = false;
        while bi < boundaries.len() && boundaries[bi] <= t_cur + tol {
            bi += 1;
            piece += 1;
            crossed = true;
        }
        if crossed {
            force = forcing_at(&scenario.forcing, t_cur, tol);
        }
    }
    track.info_final = var.info;
    Ok(track)
}

/// Adds the information of the measurements taken at this sample time.
fn measure(
    var: &mut Variational,
    sc: &SimScenario,
    inputs: &FloorInputs,
    piece: usize,
    gnss: bool,
    imu: bool,
) {
    if gnss {
        if let Some(sigma) = inputs.gnss_sigma_m {
            for i in [X, Y] {
                var.row.copy_from(&var.sens.row(i).transpose());
                var.add_row(sigma);
            }
        }
    }
    if !imu {
        return;
    }
    for (i, sigma) in [
        (PSI, inputs.heading_sigma_rad),
        (R, inputs.gyro_sigma_radps),
    ] {
        if let Some(sigma) = sigma {
            var.row.copy_from(&var.sens.row(i).transpose());
            var.add_row(sigma);
        }
    }
    if let Some(sigma) = inputs.accel_sigma_mps2 {
        // a = (F − D ν)/m: depends on the body velocity and this piece's force.
        let m = sc.vehicle.mass_kg;
        for (axis, (i, damping)) in [
            (U, sc.vehicle.damping_surge_nspm),
            (V, sc.vehicle.damping_sway_nspm),
        ]
        .into_iter()
        .enumerate()
        {
            var.row
                .copy_from(&(var.sens.row(i).transpose() * (-damping / m)));
            var.row[N_STATE + 3 * piece + axis] += 1.0 / m;
            var.add_row(sigma);
        }
    }
}

/// The bounds of the current information at one sample.
fn sample_bounds(
    sens: &DMatrix<f64>,
    info: &DMatrix<f64>,
    t_s: f64,
    fresh_gnss: bool,
) -> FloorSample {
    let rows = [X, Y, U, V, PSI, R];
    let grads = DMatrix::from_fn(rows.len(), sens.ncols(), |k, j| sens[(rows[k], j)]);
    let b = bounds(info, &grads);
    FloorSample {
        t_s,
        fresh_gnss,
        pos_var_m2: [b[0], b[1]],
        vel_var_m2ps2: [b[2], b[3]],
        heading_var_rad2: b[4],
        yaw_rate_var_rad2ps2: b[5],
    }
}

#[cfg(test)]
#[path = "floor_tests.rs"]
mod tests;

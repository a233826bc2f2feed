//! The floor's first algorithm, kept as the test reference (issue 25): the
//! same CRB with every forcing piece's force an unknown of one information
//! matrix J (p = 6 + 3 per piece, memory p², an eigendecomposition of J per
//! sample). [`super::filter`] gives the same bounds in constant memory; the
//! equivalence tests compare the two on every committed scenario.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use vdbench_types::portable;

use super::{FloorInputs, FloorSample, FloorTrack, EIGEN_REL_TOL, RANGE_REL_TOL};
use super::{N_STATE, PSI, R, U, V, X, Y};
use crate::dynamics::{euler_step, forcing_at, Force, State};
use crate::error::SimError;
use crate::params::SimScenario;
use crate::simulate::EventGrid;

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
///
/// Where J, less its all-zero rows, is nonsingular the bounds come from a
/// Cholesky solve: the first version's eigendecomposition alone was off by
/// up to a few 1e-6 relative at such samples (a brute-force inverse of the
/// same J agrees with the Cholesky solve to 1e-12), which is not precise
/// enough to be the 1e-9 reference. Singular J (something unidentified)
/// keeps the eigen route, which tells +∞ from finite.
fn bounds(info: &DMatrix<f64>, grads: &DMatrix<f64>) -> (Vec<f64>, f64) {
    let p = info.nrows();
    let live: Vec<usize> = (0..p).filter(|&i| info[(i, i)] > 0.0).collect();
    let n = live.len();
    let d = DVector::from_fn(n, |i, _| info[(live[i], live[i])].sqrt());
    let a = DMatrix::from_fn(n, n, |i, j| info[(live[i], live[j])] / (d[i] * d[j]));
    if let Some(ch) = a.cholesky() {
        let linv = ch
            .l()
            .solve_lower_triangular(&DMatrix::identity(n, n))
            .expect("a Cholesky factor is nonsingular");
        let cond = n as f64 * linv.norm_squared();
        if cond <= 1e10 {
            let b = (0..grads.nrows())
                .map(|k| {
                    let dead = (0..p).any(|i| info[(i, i)] <= 0.0 && grads[(k, i)] != 0.0);
                    if dead {
                        return f64::INFINITY;
                    }
                    let g = DVector::from_fn(n, |i, _| grads[(k, live[i])] / d[i]);
                    (&linv * g).norm_squared()
                })
                .collect();
            return (b, cond);
        }
    }
    eigen_bounds(info, grads)
}

/// The first version's bounds: eigendecomposition of the scaled J.
fn eigen_bounds(info: &DMatrix<f64>, grads: &DMatrix<f64>) -> (Vec<f64>, f64) {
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
    let lambda_min_kept = eig
        .eigenvalues
        .iter()
        .copied()
        .filter(|&l| l > EIGEN_REL_TOL * lambda_max)
        .fold(f64::INFINITY, f64::min);
    let b = (0..grads.nrows())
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
        .collect();
    (b, lambda_max / lambda_min_kept)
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

thread_local! {
    /// The condition number λmax / λmin (kept eigenvalues) of the scaled J
    /// at each sample of the last walk on this thread: the reference's own
    /// precision is about ε times it.
    static CONDS: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// The conditions of the samples walked since the last call.
pub fn take_conds() -> Vec<f64> {
    CONDS.with(|c| std::mem::take(&mut *c.borrow_mut()))
}

/// The whole run's information J (p × p).
pub fn final_info(scenario: &SimScenario, inputs: &FloorInputs) -> DMatrix<f64> {
    walk(scenario, inputs, Bounds::None).unwrap().1
}

/// The causal floor by the first algorithm.
pub fn crb_floor(scenario: &SimScenario, inputs: &FloorInputs) -> Result<FloorTrack, SimError> {
    Ok(walk(scenario, inputs, Bounds::Running)?.0)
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
    let all_data = walk(scenario, inputs, Bounds::None)?.1;
    Ok(walk(scenario, inputs, Bounds::AllData(&all_data))?.0)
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
) -> Result<(FloorTrack, DMatrix<f64>), SimError> {
    super::check(scenario, inputs)?;
    let p = &scenario.vehicle;
    let EventGrid {
        dt,
        tol,
        rate_g,
        rate_i,
        n_g,
        n_i,
        boundaries,
        mut bi,
    } = EventGrid::of(scenario);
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
    Ok((track, var.info))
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
    let (b, cond) = bounds(info, &grads);
    CONDS.with(|c| c.borrow_mut().push(cond));
    FloorSample {
        t_s,
        fresh_gnss,
        pos_var_m2: [b[0], b[1]],
        vel_var_m2ps2: [b[2], b[3]],
        heading_var_rad2: b[4],
        yaw_rate_var_rad2ps2: b[5],
    }
}

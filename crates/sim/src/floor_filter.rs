//! The floor as an information filter (issue 25): the same bound as one
//! Fisher matrix over θ₀ and every piece's force, in memory that does not
//! grow with the number of pieces.
//!
//! The forcing is local in time: a piece's force enters the data only
//! through the state while that piece lasts. So within piece k the unknowns
//! are v = (w, F) — w = x(b_k), the state at the piece start, and F the
//! piece's force (9 numbers) — with the information the earlier data carry
//! about w as a prior Q (6 × 6). At the piece end the force is marginalised
//! (the information about x(b_{k+1}) = S v, minimised over the v that give
//! it, a Schur complement) and that is the next piece's prior. The bound of
//! a state component is ∇gᵀ Y⁺ ∇g with Y = Q ⊕ 0 + the piece's data; the
//! minimum over the finished pieces' forces is what J⁺ over all of θ gives
//! (the marginal information is the Schur complement of J), so the bound is
//! the same number. The sensitivities ∂x(t)/∂v are propagated from the
//! piece start by the same variational equations, and stay bounded however
//! long the run (a filter on x(t) itself would carry information growing as
//! the damping shrinks the state's memory, and overflow).
//!
//! The smoothed floor adds the information of the later data: a backward
//! pass gives, at each piece end, the information B about x(b_{k+1}) from
//! everything after it (the later forces marginalised in turn), and piece k
//! then has Y = Q ⊕ 0 + its data + Sᵀ B S, one matrix for the whole piece.
//! The backward pass needs each piece's data matrix and end sensitivity
//! (171 numbers); [`BLOCK`] pieces are kept at a time and the walk is
//! resumed from a checkpoint every [`BLOCK`] pieces, so its memory is
//! [`BLOCK`] records plus one checkpoint per block (about 1 KB each) and
//! the forces of the pieces (24 B each), whatever the run.

use std::ops::AddAssign;

use nalgebra::{Matrix3, Matrix4, Matrix6, SMatrix, SVector, SymmetricEigen};
use vdbench_types::portable;

use super::{FloorInputs, FloorSample, EIGEN_REL_TOL, RANGE_REL_TOL};
use super::{N_STATE, PSI, R, U, V, X, Y};
use crate::dynamics::{euler_step_trig, Force, ForcingCursor, State};
use crate::params::SimScenario;
use crate::simulate::EventGrid;

/// 6 × 6.
pub(super) type M6 = Matrix6<f64>;
/// 9 × 9: the local unknowns (w, F).
pub(super) type M9 = SMatrix<f64, 9, 9>;
/// ∂x(t)/∂(w, F).
pub(super) type S69 = SMatrix<f64, 6, 9>;
/// A gradient over the local unknowns.
pub(super) type V9 = SVector<f64, 9>;

/// Pieces whose records the smoothed floor keeps at once (one block; a
/// record is 171 f64, so 5.6 MB).
pub(super) const BLOCK: usize = 4096;

/// A Jacobi-scaled matrix whose condition number is provably below this
/// (bounded from its Cholesky factor) has every eigenvalue above
/// [`EIGEN_REL_TOL`] of the largest, so the eigen route would keep them all:
/// its Cholesky solve is then the same bound, to rounding.
const CHOL_MAX_COND: f64 = 1e6;

/// The fixed part of a walk: scenario, sensors, sample grid, boundaries.
pub(super) struct Plan<'a> {
    sc: &'a SimScenario,
    inputs: &'a FloorInputs,
    boundaries: Vec<f64>,
    tol: f64,
    dt: f64,
    rate_g: f64,
    rate_i: f64,
    n_g: usize,
    n_i: usize,
    /// 6 + 3 per forcing piece (those after the run's end included), as
    /// the one-matrix form counts them.
    pub n_unknowns: usize,
}

impl<'a> Plan<'a> {
    /// The plan of a validated scenario.
    pub fn new(sc: &'a SimScenario, inputs: &'a FloorInputs) -> Self {
        let grid = EventGrid::of(sc);
        let n_pieces = 1 + grid.boundaries.len() - grid.bi;
        Self {
            sc,
            inputs,
            tol: grid.tol,
            dt: grid.dt,
            rate_g: grid.rate_g,
            rate_i: grid.rate_i,
            n_g: grid.n_g,
            n_i: grid.n_i,
            boundaries: grid.boundaries,
            n_unknowns: N_STATE + 3 * n_pieces,
        }
    }
}

/// Where the force of each new piece comes from: the first walk looks it up
/// (the simulator's cursor, so the same bits) and records it; later walks,
/// resumed from checkpoints, replay the record (24 B per piece instead of
/// a cursor per checkpoint).
pub(super) enum Forces {
    /// First walk: look up and record.
    Record(ForcingCursor, Vec<Force>),
    /// Later walks: the recorded force of piece k at index k − 1.
    Replay(Vec<Force>),
}

/// What the walk reached.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Event {
    /// A sample time: the bounds are due here, after its data.
    Sample {
        t_s: f64,
        fresh_gnss: bool,
        imu: bool,
    },
    /// A new forcing piece starts (the sensitivities still end the last).
    Boundary,
    /// The run's last sample is done.
    End,
}

/// The event loop of [`crate::simulate`] (same grid, same splits), with
/// the sensitivities ∂x/∂(w, F) of the current piece.
#[derive(Debug, Clone)]
pub(super) struct Walker {
    pub s: State,
    k_grid: u64,
    t_cur: f64,
    at_grid: bool,
    gi: usize,
    ii: usize,
    t_g: f64,
    t_i: f64,
    bi: usize,
    force: Force,
    measure_next: bool,
    /// Pieces started so far after the first (the current piece's index).
    pub piece: usize,
    /// ∂x(t)/∂(w, F): columns x and y stay e_x, e_y (nothing depends on
    /// the position) and are not stepped.
    pub sens: S69,
}

fn sample_time(k: usize, n: usize, rate_hz: f64) -> f64 {
    if k < n {
        k as f64 / rate_hz
    } else {
        f64::INFINITY
    }
}

impl Walker {
    /// The walk at t = 0 (the force at 0 looked up by `cursor`).
    pub fn start(plan: &Plan, cursor: &mut ForcingCursor) -> Self {
        let sc = plan.sc;
        Self {
            s: State::from(&sc.initial),
            k_grid: 0,
            t_cur: 0.0,
            at_grid: true,
            gi: 0,
            ii: 0,
            t_g: sample_time(0, plan.n_g, plan.rate_g),
            t_i: sample_time(0, plan.n_i, plan.rate_i),
            bi: plan.boundaries.partition_point(|&b| b <= plan.tol),
            force: cursor.at(&sc.forcing, 0.0),
            measure_next: true,
            piece: 0,
            sens: S69::identity(),
        }
    }

    /// The nominal state (x, y, ψ unwrapped, u, v, r).
    pub fn nominal(&self) -> [f64; 6] {
        let s = &self.s;
        [s.x, s.y, s.psi, s.u, s.v, s.r]
    }

    /// The next event; after [`Event::Boundary`] the caller reads the
    /// sensitivities at the piece end, then calls [`Walker::new_piece`].
    pub fn next(&mut self, plan: &Plan, forces: &mut Forces) -> Event {
        let tol = plan.tol;
        loop {
            if self.measure_next {
                self.measure_next = false;
                if let Some(e) = self.sample_due(plan) {
                    return e;
                }
            }
            if self.gi >= plan.n_g && self.ii >= plan.n_i {
                return Event::End;
            }
            let t_b = plan
                .boundaries
                .get(self.bi)
                .copied()
                .unwrap_or(f64::INFINITY);
            let t_event = self.t_g.min(self.t_i).min(t_b);
            let t_grid = (self.k_grid + 1) as f64 * plan.dt;
            let to_grid = t_grid <= t_event + tol;
            let t_to = if to_grid { t_grid } else { t_event };
            let h = if self.at_grid && to_grid {
                plan.dt
            } else {
                t_to - self.t_cur
            };
            let (sin, cos) = portable::sin_cos(self.s.psi);
            self.step_sens(plan.sc, h, sin, cos);
            euler_step_trig(&plan.sc.vehicle, self.force, &mut self.s, h, sin, cos);
            if to_grid {
                self.k_grid += 1;
            }
            self.t_cur = t_to;
            self.at_grid = to_grid;
            let mut crossed = false;
            while self.bi < plan.boundaries.len() && plan.boundaries[self.bi] <= self.t_cur + tol {
                self.bi += 1;
                crossed = true;
            }
            self.measure_next = true;
            if crossed {
                self.piece += 1;
                self.force = match forces {
                    Forces::Record(cursor, rec) => {
                        let f = cursor.at(&plan.sc.forcing, self.t_cur);
                        rec.push(f);
                        f
                    }
                    Forces::Replay(rec) => rec[self.piece - 1],
                };
                return Event::Boundary;
            }
        }
    }

    /// The sample event at the current time, if a sensor samples now.
    fn sample_due(&mut self, plan: &Plan) -> Option<Event> {
        let tol = plan.tol;
        let gnss = self.t_g <= self.t_cur + tol;
        let imu = self.t_i <= self.t_cur + tol;
        if !(gnss || imu) {
            return None;
        }
        let t_s = if gnss { self.t_g } else { self.t_i };
        let t_g = self.t_g;
        let fresh_gnss = gnss
            && !plan
                .sc
                .gnss
                .outages
                .iter()
                .any(|o| o.t_start_s <= t_g && t_g < o.t_end_s);
        if gnss {
            self.gi += 1;
            self.t_g = sample_time(self.gi, plan.n_g, plan.rate_g);
        }
        if imu {
            self.ii += 1;
            self.t_i = sample_time(self.ii, plan.n_i, plan.rate_i);
        }
        Some(Event::Sample {
            t_s,
            fresh_gnss,
            imu,
        })
    }

    /// The sensitivities restart at the new piece: x = w, no force yet.
    pub fn new_piece(&mut self) {
        self.sens = S69::identity();
    }

    /// The variational equations of [`euler_step`] (same derivatives, old
    /// state, whose sin ψ and cos ψ are given), column by column in the
    /// operation order of the one-matrix form, so a one-piece run gives the
    /// same bits.
    fn step_sens(&mut self, sc: &SimScenario, h: f64, sin: f64, cos: f64) {
        let p = &sc.vehicle;
        let s = &self.s;
        let cor = if p.coriolis { 1.0 } else { 0.0 };
        let psi_to_x = -sin * s.u - cos * s.v;
        let psi_to_y = cos * s.u - sin * s.v;
        let keep_u = 1.0 - h * p.damping_surge_nspm / p.mass_kg;
        let keep_v = 1.0 - h * p.damping_sway_nspm / p.mass_kg;
        let keep_r = 1.0 - h * p.damping_yaw_nmsprad / p.inertia_kgm2;
        let cor_h = cor * h;
        for j in PSI..9 {
            let mut c = self.sens.column_mut(j);
            let (x, y, psi, u, v, r) = (c[X], c[Y], c[PSI], c[U], c[V], c[R]);
            c[X] = x + (psi * psi_to_x + u * cos - v * sin) * h;
            c[Y] = y + (psi * psi_to_y + u * sin + v * cos) * h;
            c[PSI] = psi + r * h;
            c[U] = u * keep_u + (r * s.v + v * s.r) * cor_h;
            c[V] = v * keep_v - (r * s.u + u * s.r) * cor_h;
            c[R] = r * keep_r;
        }
        self.sens[(U, N_STATE)] += h / p.mass_kg;
        self.sens[(V, N_STATE + 1)] += h / p.mass_kg;
        self.sens[(R, N_STATE + 2)] += h / p.inertia_kgm2;
    }
}

/// Adds the information of the measurements of one sample time to `y`
/// (over the current piece's local unknowns); `gnss`: a fix is taken (not
/// in an outage).
pub(super) fn measure(plan: &Plan, sens: &S69, gnss: bool, imu: bool, y: &mut M9) {
    let mut add = |row: V9, sigma: f64| {
        let w = 1.0 / (sigma * sigma);
        y.ger(w, &row, &row, 1.0);
    };
    let inputs = plan.inputs;
    if gnss {
        if let Some(sigma) = inputs.gnss_sigma_m {
            for i in [X, Y] {
                add(sens.row(i).transpose(), sigma);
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
            add(sens.row(i).transpose(), sigma);
        }
    }
    if let Some(sigma) = inputs.accel_sigma_mps2 {
        // a = (F − D ν)/m: the body velocity and this piece's force.
        let v = &plan.sc.vehicle;
        let m = v.mass_kg;
        for (axis, (i, damping)) in [(U, v.damping_surge_nspm), (V, v.damping_sway_nspm)]
            .into_iter()
            .enumerate()
        {
            let mut row = sens.row(i).transpose() * (-damping / m);
            row[N_STATE + axis] += 1.0 / m;
            add(row, sigma);
        }
    }
}

/// ∇gᵀ Y⁺ ∇g for gradients over the local unknowns, as the one-matrix
/// form's `bounds` computes it: Jacobi scaling, eigenvalues below
/// [`EIGEN_REL_TOL`] of the largest dropped, +∞ outside the range. A
/// well-conditioned Y (most samples) takes a Cholesky solve instead, the
/// same value to rounding (see [`CHOL_MAX_COND`]).
pub(super) struct Bounder {
    d: V9,
    kind: Kind,
}

enum Kind {
    /// L⁻¹ of the scaled Y = L Lᵀ.
    Chol(M9),
    /// Eigenvectors and eigenvalues of the scaled Y, and the cut.
    Eig(M9, V9, f64),
}

impl Bounder {
    /// Factors `y` (symmetric, positive semi-definite).
    pub fn new(y: &M9) -> Self {
        let (d, scaled) = jacobi_scaled(y);
        if let Some(ch) = scaled.cholesky() {
            if let Some(linv) = ch.l().solve_lower_triangular(&M9::identity()) {
                // λmax ≤ trace = 9 and 1/λmin ≤ ‖L⁻¹‖_F².
                if 9.0 * linv.norm_squared() <= CHOL_MAX_COND {
                    return Self {
                        d,
                        kind: Kind::Chol(linv),
                    };
                }
            }
        }
        let eig = SymmetricEigen::new(scaled);
        let cut = EIGEN_REL_TOL * eig.eigenvalues.max().max(0.0);
        Self {
            d,
            kind: Kind::Eig(eig.eigenvectors, eig.eigenvalues, cut),
        }
    }

    /// The bound for gradient `g`.
    pub fn var(&self, g: &V9) -> f64 {
        let g = g.component_div(&self.d);
        let g_norm = g.norm();
        if g_norm == 0.0 {
            return 0.0;
        }
        match &self.kind {
            Kind::Chol(linv) => (linv * g).norm_squared(),
            Kind::Eig(vecs, vals, cut) => {
                let mut var = 0.0;
                let mut in_range = V9::zeros();
                for (j, &l) in vals.iter().enumerate() {
                    if l > *cut {
                        let v = vecs.column(j);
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
            }
        }
    }

    /// The floor sample at time `t_s` along sensitivities `sens`.
    pub fn sample(&self, sens: &S69, t_s: f64, fresh_gnss: bool) -> FloorSample {
        let b = [X, Y, U, V, PSI, R].map(|i| self.var(&sens.row(i).transpose()));
        FloorSample {
            t_s,
            fresh_gnss,
            pos_var_m2: [b[0], b[1]],
            vel_var_m2ps2: [b[2], b[3]],
            heading_var_rad2: b[4],
            yaw_rate_var_rad2ps2: b[5],
        }
    }
}

/// A symmetric positive semi-definite 3 × 3 pseudo-inverse (Jacobi-scaled,
/// eigenvalues below [`EIGEN_REL_TOL`] of the largest dropped); any
/// generalised inverse gives the same Schur complement of a PSD matrix.
fn pinv3(m: &Matrix3<f64>) -> Matrix3<f64> {
    let d = nalgebra::Vector3::from_fn(|i, _| {
        let v = m[(i, i)];
        if v > 0.0 {
            v.sqrt()
        } else {
            1.0
        }
    });
    let scaled = Matrix3::from_fn(|i, j| m[(i, j)] / (d[i] * d[j]));
    let inv_scaled = match scaled.cholesky() {
        Some(ch)
            if {
                let linv = ch.l().solve_lower_triangular(&Matrix3::identity());
                linv.is_some_and(|l| 3.0 * l.norm_squared() <= CHOL_MAX_COND)
            } =>
        {
            ch.inverse()
        }
        _ => {
            let eig = SymmetricEigen::new(scaled);
            let cut = EIGEN_REL_TOL * eig.eigenvalues.max().max(0.0);
            let mut inv = Matrix3::zeros();
            for (j, &l) in eig.eigenvalues.iter().enumerate() {
                if l > cut {
                    let v = eig.eigenvectors.column(j);
                    inv.ger(1.0 / l, &v, &v, 1.0);
                }
            }
            inv
        }
    };
    Matrix3::from_fn(|i, j| inv_scaled[(i, j)] / (d[i] * d[j]))
}

/// The Jacobi scaling of a symmetric positive semi-definite `y`: the
/// diagonal's square roots `d` (1 where a diagonal entry is not positive,
/// an empty direction) and `y` scaled to unit diagonal, `y_ij / (d_i d_j)`,
/// so the eigen and Cholesky thresholds are relative to each unknown's own
/// scale.
fn jacobi_scaled(y: &M9) -> (V9, M9) {
    let d = V9::from_fn(|i, _| {
        let v = y[(i, i)];
        if v > 0.0 {
            v.sqrt()
        } else {
            1.0
        }
    });
    let scaled = M9::from_fn(|i, j| y[(i, j)] / (d[i] * d[j]));
    (d, scaled)
}

/// The information about w left when the force (the last three unknowns)
/// is marginalised: Y_ww − Y_wF Y_FF⁺ Y_Fw, symmetrised.
///
/// Computed Jacobi-scaled (unit diagonal), where a direction the
/// marginalisation empties keeps only rounding (~1e-16 of the unit it
/// had): eigenvalues below [`EIGEN_REL_TOL`] are set to exactly zero, or a
/// later scaling would blow that rounding up into information (the
/// one-matrix form never forms this difference; its threshold drops the
/// same directions).
pub(super) fn schur_f(y: &M9) -> M6 {
    let (d, ys) = jacobi_scaled(y);
    let yff: Matrix3<f64> = ys.fixed_view::<3, 3>(6, 6).into_owned();
    let ywf: SMatrix<f64, 6, 3> = ys.fixed_view::<6, 3>(0, 6).into_owned();
    let q = ys.fixed_view::<6, 6>(0, 0).into_owned() - ywf * pinv3(&yff) * ywf.transpose();
    let q = (q + q.transpose()) * 0.5;
    let q = clean(q);
    M6::from_fn(|i, j| q[(i, j)] * d[i] * d[j])
}

/// `q` (scaled, symmetric) with its eigenvalues below [`EIGEN_REL_TOL`]
/// set to zero; unchanged when its Cholesky factor proves there are none.
fn clean(q: M6) -> M6 {
    if let Some(ch) = q.cholesky() {
        if let Some(linv) = ch.l().solve_lower_triangular(&M6::identity()) {
            // 1/λmin ≤ ‖L⁻¹‖_F².
            if linv.norm_squared() * EIGEN_REL_TOL < 1.0 {
                return q;
            }
        }
    }
    let eig = SymmetricEigen::new(q);
    let mut out = M6::zeros();
    for (j, &l) in eig.eigenvalues.iter().enumerate() {
        if l > EIGEN_REL_TOL {
            let v = eig.eigenvectors.column(j);
            out.ger(l, &v, &v, 1.0);
        }
    }
    (out + out.transpose()) * 0.5
}

/// The information about x(b_end) = S v from information `y` about v =
/// (w, F): min over the v with S v = x of vᵀ Y v. Coordinates (x(b_end),
/// z) with v = M (x, z) turn it into a Schur complement. With the piece's
/// transition Φ well conditioned (short pieces), M = T⁻¹ of T = [[Φ, Γ],
/// [0, I]] (z = F; Φ's position columns are exact unit vectors, so a
/// position nothing has measured keeps exactly zero information); else
/// (Φ singular to double precision after a long piece) M = [S⁺ | null(S)]
/// from a QR factorisation of Sᵀ.
pub(super) fn marginalise(y: &M9, s: &S69) -> M6 {
    let phi_d: Matrix4<f64> = s.fixed_view::<4, 4>(2, 2).into_owned();
    let norm1 = |m: &Matrix4<f64>| {
        (0..4)
            .map(|j| m.column(j).iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max)
    };
    let m = match phi_d.try_inverse() {
        Some(inv) if norm1(&phi_d) * norm1(&inv) <= CHOL_MAX_COND => {
            let mut phi_inv = M6::identity();
            phi_inv.fixed_view_mut::<4, 4>(2, 2).copy_from(&inv);
            let a = s.fixed_view::<2, 4>(0, 2) * inv;
            phi_inv.fixed_view_mut::<2, 4>(0, 2).copy_from(&(-a));
            let gamma = s.fixed_view::<6, 3>(0, 6);
            let mut m = M9::identity();
            m.fixed_view_mut::<6, 6>(0, 0).copy_from(&phi_inv);
            m.fixed_view_mut::<6, 3>(0, 6)
                .copy_from(&(-(phi_inv * gamma)));
            m
        }
        _ => {
            // Jacobi-scaled first: Y's entries span many orders (the
            // piece's start velocities are pinned far better than the
            // state at its end), and the transform would mix them before
            // the Schur complement scales.
            let (d, ys) = jacobi_scaled(y);
            let ss = S69::from_fn(|i, j| s[(i, j)] / d[j]);
            let m = range_null_basis(&ss);
            return schur_f(&(m.transpose() * ys * m));
        }
    };
    schur_f(&(m.transpose() * y * m))
}

/// [S⁺ | null(S)] for a 6 × 9 S of full row rank: Sᵀ = Q R, S⁺ = Q₁ R⁻ᵀ
/// and the last three columns of the full Q span the null space.
fn range_null_basis(s: &S69) -> M9 {
    let qr = s.transpose().qr();
    let mut qt = M9::identity();
    qr.q_tr_mul(&mut qt);
    let q = qt.transpose();
    let r = qr.r();
    let mut m = M9::zeros();
    // Q₁ R⁻ᵀ: solve R X = Q₁ᵀ, then transpose.
    let q1t: SMatrix<f64, 6, 9> = q.fixed_view::<9, 6>(0, 0).transpose();
    if let Some(x) = r.solve_upper_triangular(&q1t) {
        m.fixed_view_mut::<9, 6>(0, 0).copy_from(&x.transpose());
    }
    m.fixed_view_mut::<9, 3>(0, 6)
        .copy_from(&q.fixed_view::<9, 3>(0, 6));
    m
}

/// The forward filter: the prior about the piece start from the earlier
/// data, and the piece's own data.
#[derive(Debug, Clone)]
pub(super) struct Info {
    /// Information about w from the data before the piece.
    pub q: M6,
    /// Information about (w, F) from the piece's data.
    pub y: M9,
}

impl Info {
    /// Nothing known.
    pub fn zero() -> Self {
        Self {
            q: M6::zeros(),
            y: M9::zeros(),
        }
    }

    /// Q ⊕ 0 + the piece's data.
    pub fn total(&self) -> M9 {
        let mut t = self.y;
        t.fixed_view_mut::<6, 6>(0, 0).add_assign(&self.q);
        t
    }

    /// The piece ended with sensitivities `s`: the next piece's prior.
    pub fn end_piece(&mut self, s: &S69) {
        self.q = marginalise(&self.total(), s);
        self.y = M9::zeros();
    }
}

/// Receives the bounds, in time order within each floor (the causal ones
/// first).
pub(super) trait Visit {
    /// A causal bound and the nominal state there.
    fn causal(&mut self, s: &FloorSample, nominal: [f64; 6]);
    /// A smoothed bound and the nominal state there.
    fn smoothed(&mut self, s: &FloorSample, nominal: [f64; 6]);
}

/// One piece for the backward pass: its prior, its data, its end
/// sensitivities.
#[derive(Debug, Clone)]
struct Record {
    q: M6,
    y: M9,
    s: S69,
}

/// The walk and the forward filter at a block's first piece.
#[derive(Debug, Clone)]
struct Checkpoint {
    walker: Walker,
    info: Info,
}

/// Walks the run once for the causal floor (and the smoothed floor's
/// checkpoints), then, if `smoothed`, the backward pass and the smoothed
/// bounds: two walks when the run has at most [`BLOCK`] pieces, four
/// (the backward pass block by block from the end) beyond.
pub(super) fn run(plan: &Plan, causal: bool, smoothed: bool, visit: &mut impl Visit) {
    run_blocks(plan, causal, smoothed, BLOCK, visit);
}

/// [`run`] with `block` pieces per block (the tests use small ones).
pub(super) fn run_blocks(
    plan: &Plan,
    causal: bool,
    smoothed: bool,
    block: usize,
    visit: &mut impl Visit,
) {
    let mut cursor = ForcingCursor::new(&plan.sc.forcing, plan.tol);
    let mut w = Walker::start(plan, &mut cursor);
    let mut forces = Forces::Record(cursor, Vec::new());
    let mut info = Info::zero();
    let mut checkpoints = vec![Checkpoint {
        walker: w.clone(),
        info: info.clone(),
    }];
    // The records of a run of at most block pieces, kept on the way.
    let mut records = Vec::new();
    loop {
        match w.next(plan, &mut forces) {
            Event::Sample {
                t_s,
                fresh_gnss,
                imu,
            } => {
                measure(plan, &w.sens, fresh_gnss, imu, &mut info.y);
                if causal {
                    let b = Bounder::new(&info.total());
                    visit.causal(&b.sample(&w.sens, t_s, fresh_gnss), w.nominal());
                }
            }
            Event::Boundary => {
                if smoothed && w.piece <= block {
                    records.push(Record {
                        q: info.q,
                        y: info.y,
                        s: w.sens,
                    });
                } else {
                    records = Vec::new();
                }
                info.end_piece(&w.sens);
                w.new_piece();
                if smoothed && w.piece.is_multiple_of(block) {
                    checkpoints.push(Checkpoint {
                        walker: w.clone(),
                        info: info.clone(),
                    });
                }
            }
            Event::End => {
                if smoothed && w.piece < block {
                    records.push(Record {
                        q: info.q,
                        y: info.y,
                        s: w.sens,
                    });
                }
                break;
            }
        }
    }
    if !smoothed {
        return;
    }
    let mut forces = match forces {
        Forces::Record(_, rec) | Forces::Replay(rec) => Forces::Replay(rec),
    };
    if w.piece < block {
        smooth_block(
            plan,
            &checkpoints[0],
            &records,
            M6::zeros(),
            &mut forces,
            visit,
        );
        return;
    }
    drop(records);
    // b_start[j]: information about the state at block j's start from the
    // data from there on.
    let nb = checkpoints.len();
    let mut b_start = vec![M6::zeros(); nb + 1];
    for j in (0..nb).rev() {
        let recs = collect(plan, &checkpoints[j], (j + 1) * block, &mut forces, false);
        b_start[j] = backward(&recs, b_start[j + 1]).1;
    }
    for (j, ckpt) in checkpoints.iter().enumerate() {
        let recs = collect(plan, ckpt, (j + 1) * block, &mut forces, true);
        smooth_block(plan, ckpt, &recs, b_start[j + 1], &mut forces, visit);
    }
}

/// The records of the pieces from `ckpt` up to piece `end_piece` (or the
/// run's end); `with_prior` runs the forward filter for their priors.
fn collect(
    plan: &Plan,
    ckpt: &Checkpoint,
    end_piece: usize,
    forces: &mut Forces,
    with_prior: bool,
) -> Vec<Record> {
    let mut w = ckpt.walker.clone();
    let mut info = ckpt.info.clone();
    let mut recs = Vec::with_capacity(end_piece - w.piece);
    loop {
        match w.next(plan, forces) {
            Event::Sample {
                fresh_gnss, imu, ..
            } => measure(plan, &w.sens, fresh_gnss, imu, &mut info.y),
            Event::Boundary => {
                recs.push(Record {
                    q: info.q,
                    y: info.y,
                    s: w.sens,
                });
                if with_prior {
                    info.end_piece(&w.sens);
                } else {
                    info.y = M9::zeros();
                }
                w.new_piece();
                if w.piece == end_piece {
                    return recs;
                }
            }
            Event::End => {
                recs.push(Record {
                    q: info.q,
                    y: info.y,
                    s: w.sens,
                });
                return recs;
            }
        }
    }
}

/// The backward information filter over `recs` from `b_end` (about the
/// state after the last record): per record the information about its end
/// state from the later data, and the information about the first record's
/// start state.
fn backward(recs: &[Record], b_end: M6) -> (Vec<M6>, M6) {
    let mut b = b_end;
    let mut after = vec![M6::zeros(); recs.len()];
    for (k, r) in recs.iter().enumerate().rev() {
        after[k] = b;
        b = schur_f(&(r.y + r.s.transpose() * b * r.s));
    }
    (after, b)
}

/// The smoothed bounds of one block: each piece's all-data information,
/// then a walk from `ckpt` evaluating it.
fn smooth_block(
    plan: &Plan,
    ckpt: &Checkpoint,
    recs: &[Record],
    b_end: M6,
    forces: &mut Forces,
    visit: &mut impl Visit,
) {
    let (after, _) = backward(recs, b_end);
    // A piece's factorisation is made when its first sample comes (the
    // samples come in piece order): a piece shorter than the sample
    // interval has none and needs none (with thousands of such pieces the
    // factorisations dominated, issue 25).
    let mut current: Option<(usize, Bounder)> = None;
    let bounder_of = |k: usize| {
        let (r, b) = (&recs[k], &after[k]);
        let mut y = r.y + r.s.transpose() * b * r.s;
        y.fixed_view_mut::<6, 6>(0, 0).add_assign(&r.q);
        Bounder::new(&y)
    };
    let mut w = ckpt.walker.clone();
    let first = w.piece;
    loop {
        match w.next(plan, forces) {
            Event::Sample {
                t_s, fresh_gnss, ..
            } => {
                let k = w.piece - first;
                if current.as_ref().is_some_and(|c| c.0 != k) {
                    current = None;
                }
                let (_, b) = current.get_or_insert_with(|| (k, bounder_of(k)));
                visit.smoothed(&b.sample(&w.sens, t_s, fresh_gnss), w.nominal());
            }
            Event::Boundary => {
                w.new_piece();
                if w.piece - first == recs.len() {
                    return;
                }
            }
            Event::End => return,
        }
    }
}

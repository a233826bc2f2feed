//! The 9-state body-frame filter (SPEC §3.6; thesis eqs 3–7, 12, 45–47).
//!
//! State [x_r, y_r, ψ, u, v, r, a_x, a_y, α]: three axes (x, y, ψ), each a
//! constant-acceleration chain (position, rate, acceleration). Index
//! `3·order + axis`. Under the thesis model nothing in F, Q, H or P0 couples
//! the axes, so P stays block diagonal and [`UpdatePath::Structured`] runs
//! three 3-state filters. The [`BodyFrame::Rotating`] variant couples them
//! (u̇ = a_x + r v, v̇ = a_y − r u); the filter then keeps the cross-axis
//! blocks and runs on the full 9×9 covariance.

use super::params::{BodyFrame, BodyModel, BodyProcessNoise, UpdatePath};
use crate::ca_model::{axis_noise, axis_transition};
pub use crate::ca_model::{body_process_noise, body_transition};
use crate::kalman;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use vdbench_types::wrap_angle;

/// Body filter state [x_r, y_r, ψ, u, v, r, a_x, a_y, α].
pub type BodyState = SVector<f64, 9>;
/// Body filter covariance.
pub type BodyCov = SMatrix<f64, 9, 9>;
/// Body filter measurement [b_x, b_y, ψ_imu, z_vx, z_vy, r_imu, a_x, a_y].
pub type BodyMeas = SVector<f64, 8>;

/// Index of x_r, the body-frame x position \[m\].
pub const X_R: usize = 0;
/// Index of y_r \[m\].
pub const Y_R: usize = 1;
/// Index of ψ \[rad\].
pub const PSI: usize = 2;
/// Index of u (surge) [m/s].
pub const U: usize = 3;
/// Index of v (sway) [m/s].
pub const V: usize = 4;
/// Index of r (yaw rate) [rad/s].
pub const R: usize = 5;
/// Index of a_x [m/s²].
pub const AX: usize = 6;
/// Index of a_y [m/s²].
pub const AY: usize = 7;
/// Index of α (yaw acceleration) [rad/s²], not measured.
pub const ALPHA: usize = 8;

/// The rotating-frame prediction of the state (SPEC §3.4 variant, crate
/// README "Variants"): x ← F(dt)·x of `model`, then the Euler terms of
/// u̇ = a_x + r v, v̇ = a_y − r u evaluated at the previous state:
/// u += dt·r·v, v −= dt·r·u.
pub fn rotating_predict_state(x: &BodyState, dt_s: f64, model: BodyModel) -> BodyState {
    let mut out = body_transition(dt_s, model) * x;
    let (u, v, r) = (x[U], x[V], x[R]);
    out[U] += dt_s * r * v;
    out[V] -= dt_s * r * u;
    out
}

/// The Jacobian of [`rotating_predict_state`] at `x`: F(dt) of `model` plus
/// ∂u'/∂v = dt·r, ∂u'/∂r = dt·v, ∂v'/∂u = −dt·r, ∂v'/∂r = −dt·u.
pub fn rotating_jacobian(x: &BodyState, dt_s: f64, model: BodyModel) -> BodyCov {
    let mut j = body_transition(dt_s, model);
    let (u, v, r) = (x[U], x[V], x[R]);
    j[(U, V)] = dt_s * r;
    j[(U, R)] = dt_s * v;
    j[(V, U)] = -dt_s * r;
    j[(V, R)] = -dt_s * u;
    j
}

/// H = [I₈ | 0]: every row measures one state; α is unmeasured.
pub fn body_measurement_matrix() -> SMatrix<f64, 8, 9> {
    SMatrix::<f64, 8, 9>::identity()
}

const ANGLE_ROWS: [bool; 8] = [false, false, true, false, false, false, false, false];
const ROWS: [usize; 8] = [0, 1, 2, 3, 4, 5, 6, 7];

/// Index into [`BodyFilter`]'s cross blocks of the axis pair (a, b), a < b.
#[inline]
fn pair(a: usize, b: usize) -> usize {
    a + b - 1
}

/// The body filter: three decoupled constant-acceleration axes (x, y, ψ),
/// each a 3-state filter over (position, rate, acceleration).
///
/// Stored per axis because nothing couples the axes (F, Q, H, R and P0 are all
/// block diagonal per axis, so P stays so): that makes
/// [`UpdatePath::Structured`] three 3-state filters. The dense paths assemble
/// the 9×9 matrices, run the generic core and split the result back (the
/// off-axis blocks they compute are exactly zero: every term multiplies a
/// zero entry).
///
/// The [`BodyFrame::Rotating`] prediction couples the axes; from the first
/// such prediction on, the filter also keeps the three cross-axis blocks and
/// every path runs on the full 9×9 matrices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyFilter {
    /// Per axis (x, y, ψ): [position, rate, acceleration].
    x: [Vector3<f64>; 3],
    /// Per axis covariance.
    p: [Matrix3<f64>; 3],
    /// Cross-axis covariance blocks of the pairs (x, y), (x, ψ), (y, ψ):
    /// `cross[pair(a, b)][(o, q)]` = Cov(axis a order o, axis b order q).
    /// Exactly zero (and never written) while the axes are decoupled.
    cross: [Matrix3<f64>; 3],
    /// Whether a coupling prediction has run (the cross blocks are live).
    coupled: bool,
}

/// The 9-state index of (axis, order).
#[inline]
fn index(axis: usize, order: usize) -> usize {
    3 * order + axis
}

impl BodyFilter {
    /// A filter at state `x` with diagonal covariance `var` (SPEC §3.8).
    pub fn new(x: &BodyState, var: &BodyState) -> Self {
        let mut f = Self {
            x: [Vector3::zeros(); 3],
            p: [Matrix3::zeros(); 3],
            cross: [Matrix3::zeros(); 3],
            coupled: false,
        };
        for axis in 0..3 {
            for o in 0..3 {
                f.x[axis][o] = x[index(axis, o)];
                f.p[axis][(o, o)] = var[index(axis, o)];
            }
        }
        f
    }

    /// State element `i` (use the index constants, e.g. [`U`]); NaN if out of range.
    #[inline]
    pub fn get(&self, i: usize) -> f64 {
        if i < 9 {
            self.x[i % 3][i / 3]
        } else {
            f64::NAN
        }
    }

    /// Covariance entry (i, j); 0 across axes while they are decoupled, NaN
    /// if out of range.
    #[inline]
    pub fn cov_entry(&self, i: usize, j: usize) -> f64 {
        if i >= 9 || j >= 9 {
            f64::NAN
        } else if i % 3 == j % 3 {
            self.p[i % 3][(i / 3, j / 3)]
        } else if !self.coupled {
            0.0
        } else if i % 3 < j % 3 {
            self.cross[pair(i % 3, j % 3)][(i / 3, j / 3)]
        } else {
            self.cross[pair(j % 3, i % 3)][(j / 3, i / 3)]
        }
    }

    /// Whether the axes are coupled (a [`BodyFrame::Rotating`] prediction has
    /// run), so that the cross-axis covariance blocks may be nonzero.
    pub fn is_coupled(&self) -> bool {
        self.coupled
    }

    /// The full state [x_r, y_r, ψ, u, v, r, a_x, a_y, α].
    pub fn state(&self) -> BodyState {
        BodyState::from_fn(|i, _| self.get(i))
    }

    /// The full 9×9 covariance.
    pub fn cov(&self) -> BodyCov {
        BodyCov::from_fn(|i, j| self.cov_entry(i, j))
    }

    /// Stores a full state and covariance; the cross-axis blocks only when
    /// the axes are coupled (decoupled, they are exactly zero and stay unread).
    fn set_dense(&mut self, x: &BodyState, p: &BodyCov) {
        for axis in 0..3 {
            for o in 0..3 {
                self.x[axis][o] = x[index(axis, o)];
                for q in 0..3 {
                    self.p[axis][(o, q)] = p[(index(axis, o), index(axis, q))];
                }
            }
        }
        if self.coupled {
            for (a, b) in [(0, 1), (0, 2), (1, 2)] {
                for o in 0..3 {
                    for q in 0..3 {
                        self.cross[pair(a, b)][(o, q)] = p[(index(a, o), index(b, q))];
                    }
                }
            }
        }
    }

    /// Time update over `dt_s` in the thesis frame (x ← F x, P ← F P Fᵀ + Q,
    /// eq 12); ψ is wrapped after. Same as [`BodyFilter::predict_in_frame`]
    /// with [`BodyFrame::Thesis`].
    pub fn predict(&mut self, dt_s: f64, model: BodyModel, q: &BodyProcessNoise, path: UpdatePath) {
        self.predict_in_frame(dt_s, model, BodyFrame::Thesis, q, path);
    }

    /// Time update over `dt_s`; ψ is wrapped after.
    ///
    /// [`BodyFrame::Thesis`]: x ← F x, P ← F P Fᵀ + Q (eq 12).
    /// [`BodyFrame::Rotating`]: x ← [`rotating_predict_state`], P ← J P Jᵀ + Q
    /// with J = [`rotating_jacobian`] at the previous state, on the full
    /// matrices for every path (the Jacobian couples the axes).
    pub fn predict_in_frame(
        &mut self,
        dt_s: f64,
        model: BodyModel,
        frame: BodyFrame,
        q: &BodyProcessNoise,
        path: UpdatePath,
    ) {
        if frame == BodyFrame::Rotating {
            let (x, mut p) = (self.state(), self.cov());
            let j = rotating_jacobian(&x, dt_s, model);
            kalman::propagate_covariance(&mut p, &j, &body_process_noise(q, dt_s));
            self.coupled = true;
            self.set_dense(&rotating_predict_state(&x, dt_s, model), &p);
            self.x[PSI][0] = wrap_angle(self.x[PSI][0]);
            return;
        }
        let path = if self.coupled {
            // Live cross blocks: the per-axis path would drop them.
            UpdatePath::Dense
        } else {
            path
        };
        match path {
            UpdatePath::Dense | UpdatePath::Sequential => {
                let (mut x, mut p) = (self.state(), self.cov());
                let f = body_transition(dt_s, model);
                let qm = body_process_noise(q, dt_s);
                kalman::predict(&mut x, &mut p, &f, &qm);
                self.set_dense(&x, &p);
            }
            UpdatePath::Structured => {
                let f = axis_transition(dt_s, model);
                for axis in 0..3 {
                    kalman::predict(
                        &mut self.x[axis],
                        &mut self.p[axis],
                        &f,
                        &axis_noise(q, axis, dt_s),
                    );
                }
            }
        }
        self.x[PSI][0] = wrap_angle(self.x[PSI][0]);
    }

    /// A gate reset ([`crate::gate::reset_unit_rows`]): each state
    /// `state_index[i]` set to `z[i]`, its covariance row and column zeroed
    /// and its variance set to `r_var[i]`.
    pub fn reset_rows<const M: usize>(
        &mut self,
        z: &SVector<f64, M>,
        state_index: &[usize; M],
        r_var: &SVector<f64, M>,
    ) {
        let (mut x, mut p) = (self.state(), self.cov());
        crate::gate::reset_unit_rows(&mut x, &mut p, z, state_index, r_var);
        self.set_dense(&x, &p);
    }

    /// The gate's NIS of a measurement of states `state_index`
    /// ([`crate::gate::nis_unit_rows`]).
    pub fn nis<const M: usize>(
        &self,
        z: &SVector<f64, M>,
        state_index: &[usize; M],
        r_var: &SVector<f64, M>,
    ) -> f64 {
        crate::gate::nis_unit_rows(&self.state(), &self.cov(), z, state_index, r_var)
    }

    /// Measurement update in Joseph form with z = [b_x, b_y, ψ_imu, z_vx, z_vy,
    /// r_imu, a_x, a_y] and variances `r_var` (R diagonal, SPEC §3.6). NaN
    /// values or non-finite variances skip their row; the heading innovation
    /// is wrapped and ψ re-wrapped after. Returns the number of rows used.
    pub fn update(&mut self, z: &BodyMeas, r_var: &BodyMeas, path: UpdatePath) -> usize {
        let used = match path {
            UpdatePath::Dense | UpdatePath::Sequential => {
                let (mut x, mut p) = (self.state(), self.cov());
                let h = body_measurement_matrix();
                let used = if path == UpdatePath::Dense {
                    kalman::update_dense(&mut x, &mut p, z, &h, r_var, &ANGLE_ROWS)
                } else {
                    kalman::update_sequential(&mut x, &mut p, z, &h, r_var, &ANGLE_ROWS)
                };
                self.set_dense(&x, &p);
                used
            }
            UpdatePath::Structured if self.coupled => {
                // Coupled axes: the unit-row update on the full covariance.
                let (mut x, mut p) = (self.state(), self.cov());
                let used = kalman::update_unit_rows(&mut x, &mut p, z, &ROWS, r_var, &ANGLE_ROWS);
                self.set_dense(&x, &p);
                used
            }
            UpdatePath::Structured => {
                let mut used = 0;
                for axis in 0..3 {
                    // Rows of this axis: position, rate, acceleration (α unmeasured).
                    let (za, ra) = if axis == PSI {
                        (
                            Vector3::new(z[PSI], z[R], f64::NAN),
                            Vector3::new(r_var[PSI], r_var[R], f64::NAN),
                        )
                    } else {
                        (
                            Vector3::new(z[axis], z[3 + axis], z[6 + axis]),
                            Vector3::new(r_var[axis], r_var[3 + axis], r_var[6 + axis]),
                        )
                    };
                    let angles = [axis == PSI, false, false];
                    used += kalman::update_unit_rows(
                        &mut self.x[axis],
                        &mut self.p[axis],
                        &za,
                        &[0, 1, 2],
                        &ra,
                        &angles,
                    );
                }
                used
            }
        };
        self.x[PSI][0] = wrap_angle(self.x[PSI][0]);
        used
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn filter() -> BodyFilter {
        // x = [1, 2, 0.1, 0.5, −0.2, 0.05, 0.3, 0.1, 0.01], P = diag(1, 1, 0.01, 0.25, 0.25, 0.01, 0.36, 0.36, 1).
        let x = BodyState::from_column_slice(&[1.0, 2.0, 0.1, 0.5, -0.2, 0.05, 0.3, 0.1, 0.01]);
        let var =
            BodyState::from_column_slice(&[1.0, 1.0, 0.01, 0.25, 0.25, 0.01, 0.36, 0.36, 1.0]);
        BodyFilter::new(&x, &var)
    }

    /// dt = 0.1, thesis F, Q = diag(q)·dt with q = 0.1 for every state.
    /// x axis: x_r = 1 + 0.1·0.5 = 1.05, u = 0.5 + 0.1·0.3 = 0.53, a_x = 0.3.
    /// P_xx = 1 + 0.01·0.25 + 0.01 = 1.0125, P_xu = 0.1·0.25 = 0.025
    /// (F P Fᵀ: row x = [1, dt, 0]), P_uu = 0.25 + 0.01·0.36 + 0.01 = 0.2636,
    /// P_ua = 0.1·0.36 = 0.036, P_aa = 0.37, P_xa = 0.
    /// ψ axis: ψ = 0.1 + 0.1·0.05 = 0.105, r = 0.05 + 0.1·0.01 = 0.051.
    #[test]
    fn predict_by_hand_all_paths() {
        let q = BodyProcessNoise::Diagonal { density: [0.1; 9] };
        for path in UpdatePath::ALL {
            let mut f = filter();
            f.predict(0.1, BodyModel::Thesis, &q, path);
            assert_relative_eq!(f.get(X_R), 1.05, epsilon = 1e-15);
            assert_relative_eq!(f.get(U), 0.53, epsilon = 1e-15);
            assert_relative_eq!(f.get(AX), 0.3, epsilon = 1e-15);
            assert_relative_eq!(f.get(PSI), 0.105, epsilon = 1e-15);
            assert_relative_eq!(f.get(R), 0.051, epsilon = 1e-15);
            assert_relative_eq!(f.cov_entry(X_R, X_R), 1.0125, epsilon = 1e-14);
            assert_relative_eq!(f.cov_entry(X_R, U), 0.025, epsilon = 1e-15);
            assert_relative_eq!(f.cov_entry(U, U), 0.2636, epsilon = 1e-14);
            assert_relative_eq!(f.cov_entry(U, AX), 0.036, epsilon = 1e-15);
            assert_relative_eq!(f.cov_entry(AX, AX), 0.37, epsilon = 1e-14);
            assert_eq!(f.cov_entry(X_R, AX), 0.0);
            assert_eq!(f.cov_entry(X_R, Y_R), 0.0, "axes stay decoupled");
            assert_eq!(f.cov_entry(U, V), 0.0);
        }
        // Second order adds ½dt²·a = 0.005·0.3 to x_r.
        let mut f = filter();
        f.predict(0.1, BodyModel::SecondOrder, &q, UpdatePath::Structured);
        assert_relative_eq!(f.get(X_R), 1.0515, epsilon = 1e-15);
    }

    /// White jerk block for q = 2, dt = 0.5: [dt⁵/20, dt⁴/8, dt³/6; …; dt]·q.
    #[test]
    fn white_jerk_block_by_hand() {
        let q = body_process_noise(
            &BodyProcessNoise::WhiteJerk {
                jerk_psd: [2.0, 0.0, 0.0],
            },
            0.5,
        );
        assert_relative_eq!(q[(X_R, X_R)], 2.0 * 0.03125 / 20.0);
        assert_relative_eq!(q[(X_R, U)], 2.0 * 0.0625 / 8.0);
        assert_relative_eq!(q[(X_R, AX)], 2.0 * 0.125 / 6.0);
        assert_relative_eq!(q[(U, U)], 2.0 * 0.125 / 3.0);
        assert_relative_eq!(q[(U, AX)], 2.0 * 0.25 / 2.0);
        assert_relative_eq!(q[(AX, AX)], 1.0);
        assert_eq!(q[(Y_R, Y_R)], 0.0);
    }

    /// One update from `filter()`: z = [1.5, 2, 0.1, 0.5, −0.2, 0.05, 0.3, 0.1]
    /// with R = [1, ∞, ∞, 0.25, NaN, …] measures x_r and u only (their P block
    /// is diagonal, so each is a scalar update):
    /// x_r: K = 1/(1+1) = 0.5 → 1 + 0.5·0.5 = 1.25, P = 0.5.
    /// u: z = 0.8, K = 0.25/0.5 = 0.5 → 0.5 + 0.5·0.3 = 0.65, P = 0.125.
    /// ψ row: z = −π + 0.05 against 0.1 with R = 0.01: the wrapped innovation
    /// is −π + 0.05 − 0.1 + 2π… i.e. wrap(−3.1916) = 3.0916 → ψ = 0.1 + 0.5·3.0916.
    #[test]
    fn update_by_hand_all_paths() {
        let pi = std::f64::consts::PI;
        let z = BodyMeas::from_column_slice(&[1.5, 0.0, -pi + 0.05, 0.8, 0.0, 0.0, 0.0, 0.0]);
        let inf = f64::INFINITY;
        let r = BodyMeas::from_column_slice(&[1.0, inf, 0.01, 0.25, f64::NAN, inf, inf, inf]);
        for path in UpdatePath::ALL {
            let mut f = filter();
            let used = f.update(&z, &r, path);
            assert_eq!(used, 3, "{path:?}");
            assert_relative_eq!(f.get(X_R), 1.25, epsilon = 1e-15);
            assert_relative_eq!(f.cov_entry(X_R, X_R), 0.5, epsilon = 1e-15);
            assert_relative_eq!(f.get(U), 0.65, epsilon = 1e-15);
            assert_relative_eq!(f.cov_entry(U, U), 0.125, epsilon = 1e-15);
            let innov = wrap_angle(-pi + 0.05 - 0.1);
            assert_relative_eq!(innov, pi - 0.05, epsilon = 1e-12);
            assert_relative_eq!(f.get(PSI), wrap_angle(0.1 + 0.5 * innov), epsilon = 1e-12);
            assert_relative_eq!(f.cov_entry(PSI, PSI), 0.005, epsilon = 1e-15);
            // Unmeasured states untouched (diagonal P: no cross gain).
            assert_eq!(f.get(Y_R), 2.0);
            assert_eq!(f.get(V), -0.2);
            assert_eq!(f.cov_entry(ALPHA, ALPHA), 1.0);
        }
    }

    /// A correlated block: after a predict x_r and u correlate, so measuring
    /// x_r moves u. P_xx = 1.0125, P_xu = 0.025 (from `predict_by_hand`),
    /// R = 1, innovation 1.5 − 1.05 = 0.45: K = [1.0125, 0.025]/2.0125,
    /// u = 0.53 + 0.025/2.0125·0.45.
    #[test]
    fn correlated_update_by_hand() {
        let q = BodyProcessNoise::Diagonal { density: [0.1; 9] };
        let nan = f64::NAN;
        let z = BodyMeas::from_column_slice(&[1.5, nan, nan, nan, nan, nan, nan, nan]);
        let r = BodyMeas::from_column_slice(&[1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]);
        for path in UpdatePath::ALL {
            let mut f = filter();
            f.predict(0.1, BodyModel::Thesis, &q, path);
            f.update(&z, &r, path);
            assert_relative_eq!(f.get(X_R), 1.05 + 1.0125 / 2.0125 * 0.45, epsilon = 1e-14);
            assert_relative_eq!(f.get(U), 0.53 + 0.025 / 2.0125 * 0.45, epsilon = 1e-14);
            assert_relative_eq!(
                f.cov_entry(U, U),
                0.2636 - 0.025 * 0.025 / 2.0125,
                epsilon = 1e-14
            );
        }
    }

    /// Rotating frame from `filter()` (u = 0.5, v = −0.2, r = 0.05,
    /// a = (0.3, 0.1)), dt = 0.1, thesis layout:
    /// u' = 0.5 + 0.1·0.3 + 0.1·0.05·(−0.2) = 0.529,
    /// v' = −0.2 + 0.1·0.1 − 0.1·0.05·0.5 = −0.1925; x_r, ψ, r as eq 12
    /// (x_r' = 1.05 from the previous u). Jacobian: ∂u'/∂v = dt·r = 0.005,
    /// ∂u'/∂r = dt·v = −0.02, ∂v'/∂u = −0.005, ∂v'/∂r = −dt·u = −0.05.
    #[test]
    fn rotating_state_and_jacobian_by_hand() {
        let x = filter().state();
        let xp = rotating_predict_state(&x, 0.1, BodyModel::Thesis);
        assert_relative_eq!(xp[U], 0.529, epsilon = 1e-15);
        assert_relative_eq!(xp[V], -0.1925, epsilon = 1e-15);
        assert_relative_eq!(xp[X_R], 1.05, epsilon = 1e-15);
        assert_relative_eq!(xp[Y_R], 2.0 - 0.02, epsilon = 1e-15);
        assert_relative_eq!(xp[PSI], 0.105, epsilon = 1e-15);
        assert_relative_eq!(xp[R], 0.051, epsilon = 1e-15);
        let j = rotating_jacobian(&x, 0.1, BodyModel::Thesis);
        assert_relative_eq!(j[(U, V)], 0.005, epsilon = 1e-15);
        assert_relative_eq!(j[(U, R)], -0.02, epsilon = 1e-15);
        assert_relative_eq!(j[(V, U)], -0.005, epsilon = 1e-15);
        assert_relative_eq!(j[(V, R)], -0.05, epsilon = 1e-15);
        assert_eq!(j[(U, AX)], 0.1);
        assert_eq!(j[(X_R, AX)], 0.0, "thesis layout: no ½dt²");
        // Second order keeps its ½dt² block and adds the same terms.
        let j2 = rotating_jacobian(&x, 0.1, BodyModel::SecondOrder);
        assert_relative_eq!(j2[(X_R, AX)], 0.005, epsilon = 1e-15);
        assert_eq!(j2[(U, V)], j[(U, V)]);
        // J is the derivative: f is bilinear in (u, v, r), so central
        // differences are exact up to rounding.
        let h = 1e-3;
        for k in 0..9 {
            let mut e = BodyState::zeros();
            e[k] = h;
            let fd = (rotating_predict_state(&(x + e), 0.1, BodyModel::SecondOrder)
                - rotating_predict_state(&(x - e), 0.1, BodyModel::SecondOrder))
                / (2.0 * h);
            for i in 0..9 {
                assert_relative_eq!(fd[i], j2[(i, k)], epsilon = 1e-12);
            }
        }
    }

    /// The coupled covariance from `filter()`'s diagonal P with Q = 0 and the
    /// Jacobian above: P'_uu = 0.25 + 0.005²·0.25 + 0.02²·0.01 + 0.1²·0.36
    /// = 0.25361025; P'_uv = 1·0.25·(−0.005) + 0.005·0.25·1 + (−0.02)·0.01·(−0.05)
    /// = 1e-5; P'_ur = −0.02·0.01 = −2e-4; P'_vr = −0.05·0.01 = −5e-4;
    /// across the position axis P'_{x_r,v} = dt·P_uu·(−0.005) = −1.25e-4.
    /// Then measuring r (z = r' + 0.1, R = 0.02; P'_rr = 0.01 + dt²·1 = 0.02)
    /// moves u by P'_ur/(P'_rr + R)·0.1 = −5e-4.
    #[test]
    fn rotating_covariance_couples_the_axes_all_paths() {
        let q = BodyProcessNoise::Diagonal { density: [0.0; 9] };
        let nan = f64::NAN;
        for path in UpdatePath::ALL {
            let mut f = filter();
            assert!(!f.is_coupled());
            f.predict_in_frame(0.1, BodyModel::Thesis, BodyFrame::Rotating, &q, path);
            assert!(f.is_coupled());
            assert_relative_eq!(f.get(U), 0.529, epsilon = 1e-15);
            assert_relative_eq!(f.cov_entry(U, U), 0.25361025, epsilon = 1e-15);
            assert_relative_eq!(f.cov_entry(U, V), 1e-5, epsilon = 1e-15);
            assert_relative_eq!(f.cov_entry(U, R), -2e-4, epsilon = 1e-15);
            assert_relative_eq!(f.cov_entry(V, R), -5e-4, epsilon = 1e-15);
            assert_relative_eq!(f.cov_entry(X_R, V), -1.25e-4, epsilon = 1e-15);
            assert_relative_eq!(f.cov_entry(R, R), 0.02, epsilon = 1e-15);
            assert_eq!(f.cov(), f.cov().transpose(), "symmetric");
            let u_before = f.get(U);
            let r_before = f.get(R);
            let z =
                BodyMeas::from_column_slice(&[nan, nan, nan, nan, nan, r_before + 0.1, nan, nan]);
            let rv = BodyMeas::repeat(0.02);
            assert_eq!(f.update(&z, &rv, path), 1, "{path:?}");
            assert_relative_eq!(f.get(U), u_before - 5e-4, epsilon = 1e-15);
            assert_relative_eq!(f.get(R), r_before + 0.05, epsilon = 1e-15);
            // P'_uu loses P_ur²/(P_rr + R) = 4e-8/0.04 = 1e-6.
            assert_relative_eq!(f.cov_entry(U, U), 0.25361025 - 1e-6, epsilon = 1e-15);
        }
    }

    /// The thesis frame never touches the cross blocks: `predict` is
    /// `predict_in_frame(Thesis)` and P stays exactly block diagonal.
    #[test]
    fn thesis_frame_stays_decoupled() {
        let q = BodyProcessNoise::Diagonal { density: [0.1; 9] };
        for path in UpdatePath::ALL {
            let (mut a, mut b) = (filter(), filter());
            a.predict(0.1, BodyModel::Thesis, &q, path);
            b.predict_in_frame(0.1, BodyModel::Thesis, BodyFrame::Thesis, &q, path);
            assert_eq!(a, b);
            assert!(!a.is_coupled());
            assert_eq!(a.cov_entry(X_R, V).to_bits(), 0f64.to_bits());
        }
    }
}

//! The 6-state hybrid-frame filter (SPEC §3.7; thesis eqs 48–51): map
//! position, body-frame twist. Its ψ, u, v, r get "arbitrarily large" process
//! noise and are measured by the body filter's update, so they follow it; its
//! job is the map position, predicted through the rotation written into F.

use super::params::{HybridModel, HybridProcessNoise, HybridTwistVariance, UpdatePath};
use crate::kalman;
use nalgebra::{SMatrix, SVector};
use vdbench_types::portable;
use vdbench_types::wrap_angle;

/// Hybrid state [x_m, y_m, ψ, u, v, r].
pub type HybridState = SVector<f64, 6>;
/// Hybrid covariance.
pub type HybridCov = SMatrix<f64, 6, 6>;

/// Index of x_m (map east) \[m\].
pub const XM: usize = 0;
/// Index of y_m (map north) \[m\].
pub const YM: usize = 1;
/// Index of ψ \[rad\].
pub const HPSI: usize = 2;
/// Index of u [m/s].
pub const HU: usize = 3;
/// Index of v [m/s].
pub const HV: usize = 4;
/// Index of r [rad/s].
pub const HR: usize = 5;

/// Eq 49: F(ψ̂, dt) = I with x_m += (u cos ψ − v sin ψ)·dt and
/// y_m += (u sin ψ + v cos ψ)·dt; ψ, u, v, r held. F·x is the exact nonlinear
/// prediction because F is evaluated at the current ψ̂.
pub fn hybrid_transition(psi_rad: f64, dt_s: f64) -> HybridCov {
    let (s, c) = portable::sin_cos(psi_rad);
    let mut f = HybridCov::identity();
    f[(XM, HU)] = c * dt_s;
    f[(XM, HV)] = -s * dt_s;
    f[(YM, HU)] = s * dt_s;
    f[(YM, HV)] = c * dt_s;
    f
}

/// The EKF Jacobian of the same prediction: F plus the ψ column
/// ∂x_m/∂ψ = −(u sin ψ + v cos ψ)·dt, ∂y_m/∂ψ = (u cos ψ − v sin ψ)·dt.
pub fn hybrid_jacobian(x: &HybridState, dt_s: f64) -> HybridCov {
    let mut j = hybrid_transition(x[HPSI], dt_s);
    let (s, c) = portable::sin_cos(x[HPSI]);
    j[(XM, HPSI)] = -(x[HU] * s + x[HV] * c) * dt_s;
    j[(YM, HPSI)] = (x[HU] * c - x[HV] * s) * dt_s;
    j
}

/// Q(dt) = diag(density)·dt.
pub fn hybrid_process_noise(q: &HybridProcessNoise, dt_s: f64) -> HybridCov {
    HybridCov::from_diagonal(&(HybridState::from_column_slice(&q.density) * dt_s))
}

/// Variances of the hybrid filter's û, v̂ rows (SPEC §3.7, eq 51; the
/// [`HybridTwistVariance`] variants): the pseudo-measurement's `var_v`, the
/// body filter's posterior `body_var` = [P_uu, P_vv], or that posterior times
/// max(T/dt, 1) with T = `gnss_period_s` and dt = `dt_s`. For
/// [`HybridTwistVariance::BodyPosteriorSinceFix`] the caller passes the
/// window max(T, t − t_fix) as `gnss_period_s`.
pub fn twist_variance(
    kind: HybridTwistVariance,
    var_v: [f64; 2],
    body_var: [f64; 2],
    gnss_period_s: f64,
    dt_s: f64,
) -> [f64; 2] {
    match kind {
        HybridTwistVariance::PseudoMeasurement => var_v,
        HybridTwistVariance::BodyPosterior => body_var,
        HybridTwistVariance::BodyPosteriorPerFix | HybridTwistVariance::BodyPosteriorSinceFix => {
            let k = (gnss_period_s / dt_s).max(1.0);
            [k * body_var[0], k * body_var[1]]
        }
    }
}

const ANGLE_ROWS: [bool; 6] = [false, false, true, false, false, false];
const ROWS: [usize; 6] = [0, 1, 2, 3, 4, 5];

/// State and covariance of the hybrid filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridFilter {
    /// State [x_m, y_m, ψ, u, v, r].
    pub x: HybridState,
    /// Covariance.
    pub p: HybridCov,
}

impl HybridFilter {
    /// Time update over `dt_s` (SPEC §3.7); ψ is wrapped after.
    ///
    /// [`UpdatePath::Structured`] uses that F − I (and J − I) is nonzero only
    /// in the x_m, y_m rows and the ψ, u, v columns: F P Fᵀ then changes only
    /// the x_m, y_m rows and columns (48 multiply-adds instead of 432).
    pub fn predict(
        &mut self,
        dt_s: f64,
        model: HybridModel,
        q: &HybridProcessNoise,
        path: UpdatePath,
    ) {
        let j = match model {
            HybridModel::Thesis => hybrid_transition(self.x[HPSI], dt_s),
            HybridModel::EkfJacobian => hybrid_jacobian(&self.x, dt_s),
        };
        // F·x is the exact prediction for both models (F at the current ψ̂).
        let (s, c) = portable::sin_cos(self.x[HPSI]);
        let (u, v) = (self.x[HU], self.x[HV]);
        self.x[XM] += (u * c - v * s) * dt_s;
        self.x[YM] += (u * s + v * c) * dt_s;
        match path {
            UpdatePath::Dense | UpdatePath::Sequential => {
                kalman::propagate_covariance(&mut self.p, &j, &hybrid_process_noise(q, dt_s));
            }
            UpdatePath::Structured => {
                let p = &mut self.p;
                // M = J P: only rows x_m, y_m change.
                for r in [XM, YM] {
                    for b in 0..6 {
                        p[(r, b)] += j[(r, HPSI)] * p[(HPSI, b)]
                            + j[(r, HU)] * p[(HU, b)]
                            + j[(r, HV)] * p[(HV, b)];
                    }
                }
                // P' = M Jᵀ: only columns x_m, y_m change.
                for r in [XM, YM] {
                    for a in 0..6 {
                        p[(a, r)] += p[(a, HPSI)] * j[(r, HPSI)]
                            + p[(a, HU)] * j[(r, HU)]
                            + p[(a, HV)] * j[(r, HV)];
                    }
                }
                for i in 0..6 {
                    p[(i, i)] += q.density[i] * dt_s;
                }
                kalman::symmetrise(p);
            }
        }
        self.x[HPSI] = wrap_angle(self.x[HPSI]);
    }

    /// Measurement update in Joseph form, H = I₆ (SPEC §3.7, eqs 50–51):
    /// z = [GNSS x, GNSS y, ψ̂, û, v̂, r̂] with variances `r_var`. Returns the
    /// number of rows used.
    pub fn update(&mut self, z: &HybridState, r_var: &HybridState, path: UpdatePath) -> usize {
        let h = HybridCov::identity();
        let used = match path {
            UpdatePath::Dense => {
                kalman::update_dense(&mut self.x, &mut self.p, z, &h, r_var, &ANGLE_ROWS)
            }
            UpdatePath::Sequential => {
                kalman::update_sequential(&mut self.x, &mut self.p, z, &h, r_var, &ANGLE_ROWS)
            }
            UpdatePath::Structured => {
                kalman::update_unit_rows(&mut self.x, &mut self.p, z, &ROWS, r_var, &ANGLE_ROWS)
            }
        };
        self.x[HPSI] = wrap_angle(self.x[HPSI]);
        used
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::FRAC_PI_2;

    fn filter(psi: f64) -> HybridFilter {
        HybridFilter {
            x: HybridState::from_column_slice(&[10.0, 20.0, psi, 2.0, 0.5, 0.1]),
            p: HybridCov::from_diagonal(&HybridState::from_column_slice(&[
                1.0, 1.0, 0.01, 0.04, 0.04, 0.01,
            ])),
        }
    }

    /// ψ = 90°, (u, v) = (2, 0.5), dt = 0.1: the body moves north by 0.2 m
    /// and west by 0.05 m → (9.95, 20.2). P_xx = 1 + dt²·P_vv = 1.0004,
    /// P_yy = 1 + dt²·P_uu = 1.0004, P_xv = −dt·P_vv = −0.004,
    /// P_yu = dt·P_uu = 0.004; Q = diag(0.01, 0.01, 1e6…)·dt adds 0.001 and 1e5.
    #[test]
    fn predict_quarter_turn_by_hand() {
        for path in UpdatePath::ALL {
            predict_quarter_turn(path);
        }
    }

    fn predict_quarter_turn(path: UpdatePath) {
        let q = HybridProcessNoise {
            density: [0.01, 0.01, 1e6, 1e6, 1e6, 1e6],
        };
        let mut f = filter(FRAC_PI_2);
        f.predict(0.1, HybridModel::Thesis, &q, path);
        assert_relative_eq!(f.x[XM], 9.95, epsilon = 1e-12);
        assert_relative_eq!(f.x[YM], 20.2, epsilon = 1e-12);
        assert_relative_eq!(f.p[(XM, XM)], 1.0004 + 0.001, epsilon = 1e-12);
        assert_relative_eq!(f.p[(YM, YM)], 1.0004 + 0.001, epsilon = 1e-12);
        assert_relative_eq!(f.p[(XM, HV)], -0.004, epsilon = 1e-12);
        assert_relative_eq!(f.p[(YM, HU)], 0.004, epsilon = 1e-12);
        assert_relative_eq!(f.p[(HU, HU)], 0.04 + 1e5, epsilon = 1e-9);
        assert_eq!(f.p[(XM, HPSI)], 0.0, "thesis F has no ψ terms");
        // EKF Jacobian: ∂x/∂ψ = −(2·1 + 0.5·0)·0.1 = −0.2, ∂y/∂ψ = (0 − 0.5)·0.1 = −0.05.
        // P_xx gains 0.04·0.01 = 0.0004, P_xψ = −0.2·0.01 = −0.002.
        let mut e = filter(FRAC_PI_2);
        e.predict(0.1, HybridModel::EkfJacobian, &q, path);
        assert_relative_eq!(e.x[XM], 9.95, epsilon = 1e-12);
        assert_relative_eq!(e.p[(XM, XM)], 1.0004 + 0.0004 + 0.001, epsilon = 1e-12);
        assert_relative_eq!(e.p[(YM, YM)], 1.0004 + 0.000025 + 0.001, epsilon = 1e-12);
        assert_relative_eq!(e.p[(XM, HPSI)], -0.002, epsilon = 1e-12);
    }

    /// z = [11, 19, 0.2, 2.1, 0.5, 0.1], R = [1, 3, 0.01, 0.04, ∞, NaN] from
    /// the diagonal P of `filter(0)`: x: K = 0.5 → 10.5 (P 0.5); y: K = 0.25 →
    /// 19.75 (P 0.75); ψ: K = 0.5 → 0.1 (P 0.005); u: K = 0.5 → 2.05 (P 0.02).
    #[test]
    fn update_by_hand_all_paths() {
        let z = HybridState::from_column_slice(&[11.0, 19.0, 0.2, 2.1, 0.5, 0.1]);
        let r = HybridState::from_column_slice(&[1.0, 3.0, 0.01, 0.04, f64::INFINITY, f64::NAN]);
        for path in UpdatePath::ALL {
            let mut f = filter(0.0);
            assert_eq!(f.update(&z, &r, path), 4);
            assert_relative_eq!(f.x[XM], 10.5, epsilon = 1e-14);
            assert_relative_eq!(f.x[YM], 19.75, epsilon = 1e-14);
            assert_relative_eq!(f.x[HPSI], 0.1, epsilon = 1e-14);
            assert_relative_eq!(f.x[HU], 2.05, epsilon = 1e-14);
            assert_relative_eq!(f.p[(XM, XM)], 0.5, epsilon = 1e-14);
            assert_relative_eq!(f.p[(YM, YM)], 0.75, epsilon = 1e-14);
            assert_relative_eq!(f.p[(HPSI, HPSI)], 0.005, epsilon = 1e-14);
            assert_relative_eq!(f.p[(HU, HU)], 0.02, epsilon = 1e-14);
            assert_eq!(f.x[HV], 0.5);
            assert_eq!(f.p[(HR, HR)], 0.01);
        }
    }

    /// var_v = (1.5, 1.6), body posterior (0.04, 0.09), T = 1 s: at
    /// dt = 0.05 s the per-fix rule scales by 20 → (0.8, 1.8); an iteration
    /// longer than the GNSS period (dt = 2 s) does not shrink it (factor 1).
    #[test]
    fn twist_variance_by_hand() {
        let (vv, bv) = ([1.5, 1.6], [0.04, 0.09]);
        let tv = twist_variance;
        assert_eq!(
            tv(HybridTwistVariance::PseudoMeasurement, vv, bv, 1.0, 0.05),
            vv
        );
        assert_eq!(
            tv(HybridTwistVariance::BodyPosterior, vv, bv, 1.0, 0.05),
            bv
        );
        let per_fix = tv(HybridTwistVariance::BodyPosteriorPerFix, vv, bv, 1.0, 0.05);
        assert_relative_eq!(per_fix[0], 0.8, epsilon = 1e-15);
        assert_relative_eq!(per_fix[1], 1.8, epsilon = 1e-15);
        assert_eq!(
            tv(HybridTwistVariance::BodyPosteriorPerFix, vv, bv, 1.0, 2.0),
            bv
        );
    }
}

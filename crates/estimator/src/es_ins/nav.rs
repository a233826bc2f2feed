//! The error-state mechanisation of `es-ins`: nominal state, strapdown
//! propagation, the error-state transition F and noise Q, and the error
//! injection; the O(N²) scalar Joseph update is the shared core's
//! ([`crate::kalman::update_error_row`]). Module docs of [`super`] give
//! the equations.

use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector2, Vector3};
use vdbench_types::portable;

/// Error-state size: δp (x, y), δv (x, y, z), δθ (x, y, z), δb_a (3),
/// δb_g (3), and the residual mount yaw and pitch of the IMU on the vehicle
/// (2, the non-holonomic constraint's axes; KF-GINS and OB_GINS carry them).
pub const N: usize = 16;
/// δp east, north \[m\] (indices 0, 1).
pub const P: usize = 0;
/// δv east, north, up [m/s] (indices 2..5).
pub const V: usize = 2;
/// δθ, the attitude error in the map frame [rad] (indices 5..8; 7 is yaw).
pub const TH: usize = 5;
/// δb_a, accelerometer bias in body axes [m/s²] (indices 8..11).
pub const BA: usize = 8;
/// δb_g, gyro bias in body axes [rad/s] (indices 11..14).
pub const BG: usize = 11;
/// δm, the residual mount yaw and pitch \[rad\] (indices 14, 15): the
/// vehicle's axes in the body are R_z(m_yaw) R_y(m_pitch) of the body's.
/// Constant states, seen only through the non-holonomic constraint.
pub const MOUNT: usize = 14;

/// Error-state covariance.
pub type Cov = SMatrix<f64, N, N>;
/// Error-state vector (or one measurement row).
pub type ErrVec = SVector<f64, N>;

/// The nominal state: map-frame (ENU) position and velocity, body → map
/// attitude, biases in body axes (x forward, y left, z up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nominal {
    /// Position east, north \[m\] (height is not estimated: GNSS is planar here).
    pub p_m: Vector2<f64>,
    /// Velocity east, north, up [m/s].
    pub v_mps: Vector3<f64>,
    /// Attitude, body → map.
    pub q: UnitQuaternion<f64>,
    /// Accelerometer bias [m/s²].
    pub ba_mps2: Vector3<f64>,
    /// Gyro bias [rad/s].
    pub bg_radps: Vector3<f64>,
    /// Residual mount yaw and pitch of the vehicle axes in the body \[rad\].
    pub mount_rad: Vector2<f64>,
}

/// The IMU sample held over the next interval (zero-order hold, as `ins-ekf`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Control {
    /// Measured specific force, body axes [m/s²].
    pub f_mps2: Vector3<f64>,
    /// Measured angular rate, body axes [rad/s].
    pub w_radps: Vector3<f64>,
}

/// Per-sample white-noise variances and bias random-walk densities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseVars {
    /// Accelerometer variance per sample, per body axis [(m/s²)²].
    pub accel_var: Vector3<f64>,
    /// Gyro variance per sample, per body axis [(rad/s)²] (a level
    /// mechanisation has no x, y gyro and sets theirs to 0).
    pub gyro_var: Vector3<f64>,
    /// Accelerometer-bias random walk [(m/s²)²/s].
    pub accel_bias_rw_var_per_s: f64,
    /// Gyro-bias random walk [(rad/s)²/s].
    pub gyro_bias_rw_var_per_s: f64,
}

/// The skew-symmetric matrix [a]× with [a]× b = a × b.
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a[2], a[1], a[2], 0.0, -a[0], -a[1], a[0], 0.0)
}

/// Heading ψ of a body → map attitude: the map angle of the body x axis.
pub fn yaw_of(q: &UnitQuaternion<f64>) -> f64 {
    let r = q.to_rotation_matrix();
    let m = r.matrix();
    portable::atan2(m[(1, 0)], m[(0, 0)])
}

/// ∂ψ/∂δθ for the map-frame attitude error (R ← (I + [δθ]×) R): with
/// n = R₀₀² + R₁₀², (−R₀₀R₂₀/n, −R₁₀R₂₀/n, 1) — e_z when level.
pub fn yaw_jacobian(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let r = q.to_rotation_matrix();
    let m = r.matrix();
    let n = (portable::sq(m[(0, 0)]) + portable::sq(m[(1, 0)])).max(1e-12);
    Vector3::new(-m[(0, 0)] * m[(2, 0)] / n, -m[(1, 0)] * m[(2, 0)] / n, 1.0)
}

/// One strapdown step of `dt_s` with the held control `u`: returns the
/// propagated nominal state, the error-state transition F and Q.
///
/// ω = ω_m − b_g, a = f_m − b_a, q_m = q ⊗ exp(½ω dt) (mid-interval
/// attitude, as `ins-ekf`'s mid-interval heading), a_n = R(q_m) a + (0, 0, −g),
/// p ← p + v dt + ½ a_n dt², v ← v + a_n dt, q ← q ⊗ exp(ω dt).
///
/// Error dynamics (map-frame attitude error): δa = −[R a]× δθ − R δb_a (+ the
/// mid-interval δθ from δb_g), δθ̇ = −R δb_g. The white noise of the held
/// sample enters exactly like a bias over one interval: Q = G Σ Gᵀ with G the
/// bias columns of F and Σ = diag(σ_a² I₃, σ_g² I₃) per sample; biases
/// add their random walk σ² dt.
pub fn propagate(
    x: &Nominal,
    u: &Control,
    dt_s: f64,
    gravity_mps2: f64,
    nv: &NoiseVars,
) -> (Nominal, Cov, Cov) {
    let w = u.w_radps - x.bg_radps;
    let a_b = u.f_mps2 - x.ba_mps2;
    let q_mid = x.q * UnitQuaternion::from_scaled_axis(w * (0.5 * dt_s));
    let r_mid = q_mid.to_rotation_matrix().into_inner();
    let sf_n = r_mid * a_b;
    let a_n = sf_n - Vector3::new(0.0, 0.0, gravity_mps2);
    let h2 = 0.5 * dt_s * dt_s;

    let mut xp = *x;
    xp.p_m += x.v_mps.xy() * dt_s + a_n.xy() * h2;
    xp.v_mps += a_n * dt_s;
    xp.q = x.q * UnitQuaternion::from_scaled_axis(w * dt_s);

    let mut f = Cov::identity();
    let sk = skew(&sf_n);
    // Columns of F for δb_a and δb_g (they are −G, the noise input).
    let dv_dba = -r_mid * dt_s;
    let dv_dbg = sk * r_mid * h2; // through the mid-interval attitude
    let dth_dbg = -r_mid * dt_s;
    for i in 0..2 {
        f[(P + i, V + i)] = dt_s;
    }
    for i in 0..3 {
        for j in 0..3 {
            f[(V + i, TH + j)] = -sk[(i, j)] * dt_s;
            f[(V + i, BA + j)] = dv_dba[(i, j)];
            f[(V + i, BG + j)] = dv_dbg[(i, j)];
            f[(TH + i, BG + j)] = dth_dbg[(i, j)];
            if i < 2 {
                f[(P + i, TH + j)] = -sk[(i, j)] * h2;
                f[(P + i, BA + j)] = dv_dba[(i, j)] * 0.5 * dt_s;
                f[(P + i, BG + j)] = dv_dbg[(i, j)] * 0.5 * dt_s;
            }
        }
    }
    // Q = G Σ Gᵀ over the navigation rows (0..8).
    let mut g = SMatrix::<f64, N, 6>::zeros();
    for r in 0..BA {
        for j in 0..3 {
            g[(r, j)] = f[(r, BA + j)];
            g[(r, 3 + j)] = f[(r, BG + j)];
        }
    }
    let mut gs = g;
    for r in 0..N {
        for j in 0..3 {
            gs[(r, j)] *= nv.accel_var[j];
            gs[(r, 3 + j)] *= nv.gyro_var[j];
        }
    }
    let mut q = gs * g.transpose();
    for i in 0..3 {
        q[(BA + i, BA + i)] += nv.accel_bias_rw_var_per_s * dt_s;
        q[(BG + i, BG + i)] += nv.gyro_bias_rw_var_per_s * dt_s;
    }
    (xp, f, q)
}

/// Zeroes the rows and columns of the states not estimated (`active[i]`
/// false): they then take no process noise and no correction.
pub fn apply_mask(p: &mut Cov, active: &[bool; N]) {
    for (i, &on) in active.iter().enumerate() {
        if !on {
            for j in 0..N {
                p[(i, j)] = 0.0;
                p[(j, i)] = 0.0;
            }
        }
    }
}

/// One scalar measurement row on the error state: the shared core's
/// [`crate::kalman::update_error_row`] (innovation `y` against the nominal
/// state, row `h`, variance `r`; the correction accumulates in `dx`; P gets
/// the Joseph form in O(N²)). Returns false (and changes nothing) for a
/// non-finite row or s ≤ 0.
pub fn scalar_update(p: &mut Cov, dx: &mut ErrVec, h: &ErrVec, y: f64, r: f64) -> bool {
    crate::kalman::update_error_row(p, dx, h, y, r)
}

/// Symmetrises P in place.
pub fn symmetrise(p: &mut Cov) {
    crate::kalman::symmetrise(p);
}

/// Adds the accumulated error `dx` to the nominal state (attitude on the
/// left: R ← (I + [δθ]×) R) and clears it. The attitude reset's effect on P
/// (I − ½[δθ]×, second order) is neglected, as in most ES-EKFs.
pub fn inject(x: &mut Nominal, dx: &mut ErrVec) {
    x.p_m += Vector2::new(dx[P], dx[P + 1]);
    x.v_mps += Vector3::new(dx[V], dx[V + 1], dx[V + 2]);
    let dth = Vector3::new(dx[TH], dx[TH + 1], dx[TH + 2]);
    x.q = UnitQuaternion::from_scaled_axis(dth) * x.q;
    x.ba_mps2 += Vector3::new(dx[BA], dx[BA + 1], dx[BA + 2]);
    x.bg_radps += Vector3::new(dx[BG], dx[BG + 1], dx[BG + 2]);
    x.mount_rad += Vector2::new(dx[MOUNT], dx[MOUNT + 1]);
    *dx = ErrVec::zeros();
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn level(psi: f64) -> Nominal {
        Nominal {
            p_m: Vector2::zeros(),
            v_mps: Vector3::zeros(),
            q: UnitQuaternion::from_euler_angles(0.0, 0.0, psi),
            ba_mps2: Vector3::zeros(),
            bg_radps: Vector3::zeros(),
            mount_rad: Vector2::zeros(),
        }
    }

    fn no_noise() -> NoiseVars {
        NoiseVars {
            accel_var: Vector3::zeros(),
            gyro_var: Vector3::zeros(),
            accel_bias_rw_var_per_s: 0.0,
            gyro_bias_rw_var_per_s: 0.0,
        }
    }

    #[test]
    fn gravity_cancels_at_rest_on_a_tilted_mount() {
        // Pitched 10° nose up: at rest the accelerometer reads
        // g (−sin θ, 0, cos θ)... in body axes of a pitched body, R f = (0,0,g).
        let theta = 10f64.to_radians();
        let mut x = level(0.3);
        x.q = UnitQuaternion::from_euler_angles(0.0, -theta, 0.3);
        let g = 9.8;
        let f_b = x.q.inverse() * Vector3::new(0.0, 0.0, g);
        let u = Control {
            f_mps2: f_b,
            w_radps: Vector3::zeros(),
        };
        let (xp, _, _) = propagate(&x, &u, 0.05, g, &no_noise());
        assert_relative_eq!(xp.v_mps, Vector3::zeros(), epsilon = 1e-12);
        assert_relative_eq!(xp.p_m, Vector2::zeros(), epsilon = 1e-12);
    }

    #[test]
    fn level_step_matches_the_planar_mid_heading_model() {
        // ψ = 0, r = 1 rad/s, f = (1, 0, g), dt = 0.1: ψ_m = 0.05,
        // v = dt (cos 0.05, sin 0.05), p = ½ dt² (cos 0.05, sin 0.05).
        let g = 9.8;
        let u = Control {
            f_mps2: Vector3::new(1.0, 0.0, g),
            w_radps: Vector3::new(0.0, 0.0, 1.0),
        };
        let (xp, f, _) = propagate(&level(0.0), &u, 0.1, g, &no_noise());
        let (s, c) = portable::sin_cos(0.05f64);
        assert_relative_eq!(
            xp.v_mps,
            Vector3::new(0.1 * c, 0.1 * s, 0.0),
            epsilon = 1e-12
        );
        assert_relative_eq!(xp.p_m, Vector2::new(0.005 * c, 0.005 * s), epsilon = 1e-12);
        assert_relative_eq!(yaw_of(&xp.q), 0.1, epsilon = 1e-12);
        // ∂v/∂ψ = dt (−sin ψ_m a, cos ψ_m a): ins-ekf's F column.
        assert_relative_eq!(f[(V, TH + 2)], -0.1 * s, epsilon = 1e-12);
        assert_relative_eq!(f[(V + 1, TH + 2)], 0.1 * c, epsilon = 1e-12);
        assert_relative_eq!(f[(P, V)], 0.1);
    }

    #[test]
    fn noise_of_one_held_sample() {
        // Level, ψ = 0, no rotation, yaw gyro only (a level mechanisation):
        // per axis position ¼dt⁴σ², velocity dt²σ², heading dt²σ_g² (ins-ekf's Q).
        let nv = NoiseVars {
            accel_var: Vector3::new(4.0, 4.0, 4.0),
            gyro_var: Vector3::new(0.0, 0.0, 9.0),
            ..no_noise()
        };
        let u = Control {
            f_mps2: Vector3::new(0.0, 0.0, 9.8),
            w_radps: Vector3::zeros(),
        };
        let (_, _, q) = propagate(&level(0.0), &u, 0.5, 9.8, &nv);
        assert_relative_eq!(
            q[(P, P)],
            0.25 * portable::powi(0.5f64, 4) * 4.0,
            epsilon = 1e-12
        );
        assert_relative_eq!(q[(V, V)], 0.25 * 4.0, epsilon = 1e-12);
        assert_relative_eq!(q[(P, V)], 0.5 * 0.125 * 4.0, epsilon = 1e-12);
        assert_relative_eq!(q[(TH + 2, TH + 2)], 0.25 * 9.0, epsilon = 1e-12);
        // A roll-rate gyro's noise tilts gravity into the horizontal: ¼dt³ g σ_g on y.
        let nv = NoiseVars {
            gyro_var: Vector3::new(9.0, 0.0, 0.0),
            ..no_noise()
        };
        let (_, _, q) = propagate(&level(0.0), &u, 0.5, 9.8, &nv);
        assert_relative_eq!(
            q[(P + 1, P + 1)],
            portable::sq(0.25 * 0.125 * 9.8f64) * 9.0,
            epsilon = 1e-12
        );
        assert_relative_eq!(q[(P, P)], 0.0, epsilon = 1e-15);
    }

    #[test]
    fn scalar_update_matches_the_textbook_form() {
        // P = diag(4, 1, …), h = e_0, r = 4: k_0 = ½, P_00 → 2, y = 2 → dx_0 = 1.
        let mut p = Cov::identity();
        p[(0, 0)] = 4.0;
        p[(0, 1)] = 1.0;
        p[(1, 0)] = 1.0;
        let mut dx = ErrVec::zeros();
        let mut h = ErrVec::zeros();
        h[0] = 1.0;
        assert!(scalar_update(&mut p, &mut dx, &h, 2.0, 4.0));
        assert_relative_eq!(dx[0], 1.0, epsilon = 1e-12);
        assert_relative_eq!(dx[1], 0.25, epsilon = 1e-12);
        assert_relative_eq!(p[(0, 0)], 2.0, epsilon = 1e-12);
        // P_11 − P_10² / s = 1 − 1/8.
        assert_relative_eq!(p[(1, 1)], 0.875, epsilon = 1e-12);
        assert_relative_eq!(p[(0, 1)], 0.5, epsilon = 1e-12);
        assert!(!scalar_update(&mut p, &mut dx, &h, f64::NAN, 4.0));
    }

    #[test]
    fn injection_rotates_on_the_left_and_clears() {
        let mut x = level(0.0);
        let mut dx = ErrVec::zeros();
        dx[TH + 2] = 0.2;
        dx[P] = 1.0;
        inject(&mut x, &mut dx);
        assert_relative_eq!(yaw_of(&x.q), 0.2, epsilon = 1e-12);
        assert_relative_eq!(x.p_m[0], 1.0);
        assert_eq!(dx, ErrVec::zeros());
        assert_relative_eq!(
            yaw_jacobian(&x.q),
            Vector3::new(0.0, 0.0, 1.0),
            epsilon = 1e-12
        );
    }
}

//! The Kalman core shared by every filter: predict, a row-selective update in
//! Joseph form, symmetrisation and heading-innovation wrapping.
//!
//! Everything is statically sized (`SMatrix`), so a filter iteration does not
//! allocate. A measurement row is *skipped* when its value is NaN ("missing",
//! as in adskalman) or its variance is not finite (`inf` = rejected by the
//! covariance gain, SPEC §3.1 "update limiting").
//!
//! Two update paths give the same result up to rounding:
//! * [`update_dense`] — the textbook batch form `K = P Hᵀ S⁻¹` with skipped rows
//!   masked out (their H row zeroed, so their gain column is exactly zero);
//! * [`update_sequential`] — one scalar update per row, valid because R is
//!   diagonal (no matrix inverse; exploited for speed).
use nalgebra::{SMatrix, SVector};
use vdbench_types::wrap_angle;

/// Time update: x ← F x, P ← F P Fᵀ + Q, then symmetrise P.
pub fn predict<const N: usize>(
    x: &mut SVector<f64, N>,
    p: &mut SMatrix<f64, N, N>,
    f: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
) {
    *x = f * *x;
    *p = f * *p * f.transpose() + q;
    symmetrise(p);
}

/// Replaces P by ½(P + Pᵀ), removing the asymmetry that rounding accumulates.
pub fn symmetrise<const N: usize>(p: &mut SMatrix<f64, N, N>) {
    for i in 0..N {
        for j in (i + 1)..N {
            let m = 0.5 * (p[(i, j)] + p[(j, i)]);
            p[(i, j)] = m;
            p[(j, i)] = m;
        }
    }
}

/// Whether row `i` takes part in an update: a finite value and a finite, positive variance.
#[inline]
pub fn row_is_used(z: f64, r_var: f64) -> bool {
    z.is_finite() && r_var.is_finite() && r_var > 0.0
}

/// Innovation of row `i`, wrapped to (−π, π] when the row is an angle.
#[inline]
fn innovation(z: f64, predicted: f64, is_angle: bool) -> f64 {
    let y = z - predicted;
    if is_angle {
        wrap_angle(y)
    } else {
        y
    }
}

/// Batch measurement update in Joseph form over the usable rows.
///
/// `r_diag[i]` is the variance of row i (R is diagonal in every vdbench
/// filter); rows failing [`row_is_used`] are skipped. `angle_rows[i]` marks
/// rows whose innovation is an angle to wrap. Returns the number of rows used.
/// If the innovation covariance is singular the update is skipped (returns 0).
pub fn update_dense<const N: usize, const M: usize>(
    x: &mut SVector<f64, N>,
    p: &mut SMatrix<f64, N, N>,
    z: &SVector<f64, M>,
    h: &SMatrix<f64, M, N>,
    r_diag: &SVector<f64, M>,
    angle_rows: &[bool; M],
) -> usize {
    let mut h_used = *h;
    let mut r = SMatrix::<f64, M, M>::zeros();
    let mut y = SVector::<f64, M>::zeros();
    let hx = h * *x;
    let mut used = 0;
    for i in 0..M {
        if row_is_used(z[i], r_diag[i]) {
            r[(i, i)] = r_diag[i];
            y[i] = innovation(z[i], hx[i], angle_rows[i]);
            used += 1;
        } else {
            // A zero H row and unit variance give a zero gain column: the row
            // has no effect and S stays invertible.
            h_used.row_mut(i).fill(0.0);
            r[(i, i)] = 1.0;
        }
    }
    if used == 0 {
        return 0;
    }
    let pht = *p * h_used.transpose();
    let s = h_used * pht + r;
    let Some(s_inv) = s.try_inverse() else {
        return 0;
    };
    let k = pht * s_inv;
    *x += k * y;
    let i_kh = SMatrix::<f64, N, N>::identity() - k * h_used;
    // Joseph form: stays symmetric positive definite for any gain.
    *p = i_kh * *p * i_kh.transpose() + k * r * k.transpose();
    // Masked rows contributed K·1·Kᵀ with a zero K column: nothing.
    symmetrise(p);
    used
}

/// Sequential scalar updates, one per usable row, each in Joseph form.
///
/// Equivalent to [`update_dense`] for diagonal R (up to rounding), without a
/// matrix inverse. The innovation of each row is formed against the state
/// already corrected by the previous rows, as sequential processing requires.
pub fn update_sequential<const N: usize, const M: usize>(
    x: &mut SVector<f64, N>,
    p: &mut SMatrix<f64, N, N>,
    z: &SVector<f64, M>,
    h: &SMatrix<f64, M, N>,
    r_diag: &SVector<f64, M>,
    angle_rows: &[bool; M],
) -> usize {
    let mut used = 0;
    for i in 0..M {
        if !row_is_used(z[i], r_diag[i]) {
            continue;
        }
        let h_row = h.row(i).transpose(); // N×1
        let ph = *p * h_row; // N×1
        let s = h_row.dot(&ph) + r_diag[i];
        if s.is_nan() || s <= 0.0 {
            continue;
        }
        let k = ph / s;
        let y = innovation(z[i], h_row.dot(x), angle_rows[i]);
        *x += k * y;
        // Joseph form for a scalar row: (I − k hᵀ) P (I − k hᵀ)ᵀ + k r kᵀ.
        let i_kh = SMatrix::<f64, N, N>::identity() - k * h_row.transpose();
        *p = i_kh * *p * i_kh.transpose() + k * k.transpose() * r_diag[i];
        used += 1;
    }
    if used > 0 {
        symmetrise(p);
    }
    used
}

/// EKF time update of the covariance only: P ← J P Jᵀ + Q, then symmetrise.
///
/// For filters whose state prediction is a nonlinear f(x) computed by the
/// caller and whose covariance is propagated with the Jacobian J = ∂f/∂x
/// (the hybrid filter's `ekf_jacobian` variant, SPEC §3.7).
pub fn propagate_covariance<const N: usize>(
    p: &mut SMatrix<f64, N, N>,
    j: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
) {
    *p = j * *p * j.transpose() + q;
    symmetrise(p);
}

/// One scalar measurement row on an error state, in Joseph form in O(N²)
/// (the update of `es-ins`, whose rows — NHC, heading, ZUPT — have general
/// H): innovation `y` against the nominal state, row `h`, variance `r`. The
/// correction accumulates in `dx` (the innovation is taken against it, as
/// sequential rows need); with ph = P h, s = hᵀph + r, k = ph/s,
/// P' = P − k phᵀ − c kᵀ + r k kᵀ, c = ph − k (s − r), entry by entry as
/// P_ab + ((−k_a ph_b − c_a k_b) + (r k_a) k_b). P is not symmetrised here
/// (the caller does it once after its rows). Returns false (and changes
/// nothing) for a non-finite y or r, r ≤ 0, or s ≤ 0.
///
/// The other paths ([`update_sequential`], [`update_unit_rows`]) give the
/// same result up to rounding, but not bit for bit: they form the innovation
/// against x, and sum the Joseph terms in another order.
pub fn update_error_row<const N: usize>(
    p: &mut SMatrix<f64, N, N>,
    dx: &mut SVector<f64, N>,
    h: &SVector<f64, N>,
    y: f64,
    r: f64,
) -> bool {
    if !(y.is_finite() && r.is_finite() && r > 0.0) {
        return false;
    }
    let ph = *p * h;
    let s = h.dot(&ph) + r;
    if !(s.is_finite() && s > 0.0) {
        return false;
    }
    let k = ph / s;
    *dx += k * (y - h.dot(dx));
    let c = ph - k * (s - r);
    for b in 0..N {
        for a in 0..N {
            p[(a, b)] += -k[a] * ph[b] - c[a] * k[b] + r * k[a] * k[b];
        }
    }
    true
}

/// Sequential scalar Joseph updates for rows that each measure one state
/// directly: row i has H = e_{`state_index[i]`}ᵀ (a selection matrix, as in
/// every vdbench filter: the cascade's H = [I₈ | 0] and H = I₆).
///
/// Same result as [`update_sequential`] with that H (up to rounding), in
/// O(N²) per row instead of O(N³). With h = e_j, s = P_jj + r and k = P e_j / s,
/// the Joseph product (I − k hᵀ) P (I − k hᵀ)ᵀ + r k kᵀ is evaluated without
/// forming the matrices: A = P − k (P e_j)ᵀ, c = A e_j, then
/// P' = A − c kᵀ + r k kᵀ, entry by entry as ((P_ab − k_a ph_b) − c_a k_b) + k_a·r k_b.
/// That keeps the product form's robustness: the measured state's variance
/// comes out as c_j − c_j k_j + r k_j² with 0 ≤ k_j ≤ 1 and c_j ≥ 0, never
/// negative. P is symmetrised once after the rows, as in [`update_sequential`].
/// Rows failing [`row_is_used`] are skipped; returns the number of rows used.
/// Indices outside 0..N are skipped too (never a panic).
pub fn update_unit_rows<const N: usize, const M: usize>(
    x: &mut SVector<f64, N>,
    p: &mut SMatrix<f64, N, N>,
    z: &SVector<f64, M>,
    state_index: &[usize; M],
    r_diag: &SVector<f64, M>,
    angle_rows: &[bool; M],
) -> usize {
    let mut used = 0;
    for i in 0..M {
        let j = state_index[i];
        if j >= N || !row_is_used(z[i], r_diag[i]) {
            continue;
        }
        let ph: SVector<f64, N> = p.column(j).into_owned();
        let r = r_diag[i];
        let s = ph[j] + r;
        if s.is_nan() || s <= 0.0 {
            continue;
        }
        let k = ph / s;
        let y = innovation(z[i], x[j], angle_rows[i]);
        *x += k * y;
        // c = A e_j, the measured column of A = (I − k e_jᵀ) P.
        let c: SVector<f64, N> = ph - k * ph[j];
        // Column by column (column-major storage), so the inner loop vectorises.
        for (b, col) in p.as_mut_slice().chunks_exact_mut(N).enumerate() {
            let (ph_b, k_b, rk_b) = (ph[b], k[b], r * k[b]);
            if ph_b == 0.0 {
                // Uncorrelated with the measured state: k_b = c_b = 0, the
                // column is unchanged (exactly), so skip it (sparse P).
                continue;
            }
            for ((p_ab, k_a), c_a) in col.iter_mut().zip(k.iter()).zip(c.iter()) {
                *p_ab = *p_ab - k_a * ph_b - c_a * k_b + k_a * rk_b;
            }
        }
        used += 1;
    }
    if used > 0 {
        symmetrise(p);
    }
    used
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{Matrix2, Vector1, Vector2};

    #[test]
    fn predict_constant_velocity_by_hand() {
        // x = [p, v] = [1, 2], dt = 0.5: p' = 2; P = I, Q = 0.1 I
        // F P Fᵀ = [[1.25, 0.5], [0.5, 1]] + Q.
        let mut x = Vector2::new(1.0, 2.0);
        let mut p = Matrix2::identity();
        let f = Matrix2::new(1.0, 0.5, 0.0, 1.0);
        let q = Matrix2::identity() * 0.1;
        predict(&mut x, &mut p, &f, &q);
        assert_relative_eq!(x[0], 2.0);
        assert_relative_eq!(p, Matrix2::new(1.35, 0.5, 0.5, 1.1), epsilon = 1e-15);
    }

    #[test]
    fn scalar_update_by_hand() {
        // P = diag(4, 1), measure p with R = 4: K = [0.5, 0], x_p = 0 + 0.5·2 = 1,
        // P_pp = (1−0.5)²·4 + 0.25·4 = 2.
        let mut x = Vector2::new(0.0, 0.0);
        let mut p = Matrix2::new(4.0, 0.0, 0.0, 1.0);
        let h = nalgebra::Matrix1x2::new(1.0, 0.0);
        let used = update_dense(
            &mut x,
            &mut p,
            &Vector1::new(2.0),
            &h,
            &Vector1::new(4.0),
            &[false],
        );
        assert_eq!(used, 1);
        assert_relative_eq!(x[0], 1.0);
        assert_relative_eq!(p[(0, 0)], 2.0);
        assert_relative_eq!(p[(1, 1)], 1.0);
    }

    #[test]
    fn nan_and_infinite_rows_are_skipped() {
        let mut x = Vector2::new(0.0, 0.0);
        let mut p = Matrix2::identity();
        let h = Matrix2::identity();
        let z = Vector2::new(f64::NAN, 1.0);
        let r = Vector2::new(1.0, f64::INFINITY);
        assert_eq!(update_dense(&mut x, &mut p, &z, &h, &r, &[false; 2]), 0);
        assert_eq!(
            update_sequential(&mut x, &mut p, &z, &h, &r, &[false; 2]),
            0
        );
        assert_eq!(x, Vector2::zeros());
        assert_eq!(p, Matrix2::identity());
    }

    #[test]
    fn heading_innovation_is_wrapped() {
        // Estimate 179°, measurement −179°: the innovation is +2°, not −358°.
        let deg = std::f64::consts::PI / 180.0;
        let mut x = Vector1::new(179.0 * deg);
        let mut p = nalgebra::Matrix1::new(1.0);
        let h = nalgebra::Matrix1::new(1.0);
        update_dense(
            &mut x,
            &mut p,
            &Vector1::new(-179.0 * deg),
            &h,
            &Vector1::new(1.0),
            &[true],
        );
        assert_relative_eq!(x[0], 180.0 * deg, epsilon = 1e-12);
    }

    #[test]
    fn dense_and_sequential_agree() {
        let mut x1 = nalgebra::Vector3::new(1.0, -2.0, 0.5);
        let mut p1 = nalgebra::Matrix3::new(2.0, 0.3, 0.1, 0.3, 1.5, -0.2, 0.1, -0.2, 0.8);
        let (mut x2, mut p2) = (x1, p1);
        let h = nalgebra::Matrix2x3::new(1.0, 0.0, 0.0, 0.0, 1.0, 1.0);
        let z = Vector2::new(1.7, -1.0);
        let r = Vector2::new(0.5, 0.25);
        update_dense(&mut x1, &mut p1, &z, &h, &r, &[false; 2]);
        update_sequential(&mut x2, &mut p2, &z, &h, &r, &[false; 2]);
        assert_relative_eq!(x1, x2, epsilon = 1e-12);
        assert_relative_eq!(p1, p2, epsilon = 1e-12);
    }
    #[test]
    fn unit_rows_match_sequential_by_hand_and_generic() {
        // P = diag(4, 1), measure state 0 with R = 4 (as scalar_update_by_hand).
        let mut x = Vector2::new(0.0, 0.0);
        let mut p = Matrix2::new(4.0, 0.0, 0.0, 1.0);
        let used = update_unit_rows(
            &mut x,
            &mut p,
            &Vector1::new(2.0),
            &[0],
            &Vector1::new(4.0),
            &[false],
        );
        assert_eq!(used, 1);
        assert_relative_eq!(x[0], 1.0);
        assert_relative_eq!(p[(0, 0)], 2.0);
        assert_relative_eq!(p[(1, 1)], 1.0);
        // Correlated 3-state P, two selection rows: same as the generic path.
        let mut x1 = nalgebra::Vector3::new(1.0, -2.0, 0.5);
        let mut p1 = nalgebra::Matrix3::new(2.0, 0.3, 0.1, 0.3, 1.5, -0.2, 0.1, -0.2, 0.8);
        let (mut x2, mut p2) = (x1, p1);
        let h = nalgebra::Matrix2x3::new(0.0, 0.0, 1.0, 1.0, 0.0, 0.0);
        let z = Vector2::new(1.7, -1.0);
        let r = Vector2::new(0.5, 0.25);
        update_sequential(&mut x1, &mut p1, &z, &h, &r, &[true, false]);
        update_unit_rows(&mut x2, &mut p2, &z, &[2, 0], &r, &[true, false]);
        assert_relative_eq!(x1, x2, epsilon = 1e-12);
        assert_relative_eq!(p1, p2, epsilon = 1e-12);
        assert_eq!(p2, p2.transpose(), "symmetrised");
    }

    #[test]
    fn propagate_covariance_by_hand() {
        // J = [[1, 0.5], [0, 1]], P = I, Q = 0.1 I: as predict_constant_velocity_by_hand.
        let mut p = Matrix2::identity();
        propagate_covariance(
            &mut p,
            &Matrix2::new(1.0, 0.5, 0.0, 1.0),
            &(Matrix2::identity() * 0.1),
        );
        assert_relative_eq!(p, Matrix2::new(1.35, 0.5, 0.5, 1.1), epsilon = 1e-15);
    }
}

//! Innovation gating: a χ² test on the normalised innovation squared (NIS)
//! with a reset after sustained rejection, shared by every online estimator
//! (`cascade`, `naive-ca`, `ins-ekf` and `es-ins`).
//!
//! A measurement z with prediction ẑ = H x̂ and innovation covariance
//! S = H P Hᵀ + R has, when the filter is consistent, a NIS
//! ν = (z − ẑ)ᵀ S⁻¹ (z − ẑ) distributed χ² with m = dim z degrees of freedom.
//! The gate rejects the measurement when ν exceeds a threshold
//! ([`GateParams::chi2`]); the default, [`CHI2_2DOF_P999`] = 13.82, is the
//! 0.999 quantile for m = 2 (a consistent filter rejects one good 2D fix in a
//! thousand), while a 50 m outlier on a 2.5 m σ fix has ν ≈ 200.
//!
//! A gate alone can lock a filter out: after an outage, or once the filter is
//! wrong and overconfident, every *good* measurement fails the test too. So,
//! as PX4 EKF2 does for GNSS (its position is reset to the measurement once
//! fixes have been rejected for a timeout), a measurement rejected
//! continuously for [`GateParams::reset_after_s`] seconds is accepted as a
//! **reset** ([`GateDecision::Reset`]): the measured states are set to the
//! measurement and their covariance to R, uncorrelated with the rest
//! ([`reset_unit_rows`]). Before any measurement has passed the gate (the
//! state rests on the single fix it was initialised on, which may itself be
//! the outlier) or after a reset, a rejection resets at once.
//!
//! `es-ins` keeps PX4's own clock ([`ResetClock::SinceLastAccept`]): the
//! timeout runs from the last accepted measurement (or the start, or the
//! last reset), a reset also needs [`GateParams::min_rejections`]
//! rejections in a row (so that one outlier after an outage cannot capture
//! the filter), and nothing resets at once. The defaults of
//! [`GateParams`] (one rejection, [`ResetClock::SinceFirstRejection`]) are
//! the rule above, unchanged.
//!
//! A filter is initialised on a single fix, which may itself be the outlier;
//! then every good fix after it fails the test. So a gated filter
//! initialises only on a fix that agrees with the one before it
//! ([`fixes_agree`]: the same χ² test on their difference); the first
//! filter state then rests on two mutually consistent fixes.
//!
//! The pieces are pure functions and a two-field state machine, so any
//! filter can adopt them:
//!
//! ```
//! use nalgebra::{Matrix2, Vector2};
//! use vdbench_estimator::gate::{nis, GateDecision, GateParams, GateState};
//!
//! let gate = GateParams::default();
//! let mut state = GateState::default();
//! // A fix within the gate: ν = 2.
//! assert_eq!(state.check(&gate, 2.0, 9.0), GateDecision::Accept);
//! // Innovation 50 m on x with S = diag(12.5, 12.5): ν = 200 > 13.8.
//! let s = Matrix2::new(12.5, 0.0, 0.0, 12.5);
//! let nu = nis(&Vector2::new(50.0, 0.0), &s);
//! assert_eq!(state.check(&gate, nu, 10.0), GateDecision::Reject);
//! // Still rejected 5 s later: accepted as a reset.
//! assert_eq!(state.check(&gate, nu, 15.0), GateDecision::Reset);
//! ```
//!
//! Which estimators gate by default: none (crate README, "Gating"). The
//! thesis cascade and naive-ca stay thesis-faithful, and ins-ekf keeps the
//! published baseline numbers; each turns the gate on with
//! `gate = { chi2 = …, reset_after_s = … }` under `[estimators.X]`.
use nalgebra::{SMatrix, SVector};
use vdbench_types::portable;

use crate::ParamError;

/// The 0.999 quantile of χ² with 2 degrees of freedom, −2 ln(0.001).
pub const CHI2_2DOF_P999: f64 = 13.815_510_557_964_274;

/// Where the reset timeout [`GateParams::reset_after_s`] is counted from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ResetClock {
    /// From the first rejection of the current run of rejections; before
    /// any measurement has passed (or after a reset) a rejection resets at
    /// once. The rule of `cascade`, `naive-ca` and `ins-ekf`.
    #[default]
    SinceFirstRejection,
    /// From the last accepted measurement, the last reset, or the time the
    /// state was created at ([`GateState::accepted_at`]); never at once.
    /// The rule of `es-ins` (PX4 EKF2 counts from the last fused fix).
    SinceLastAccept,
}

/// Parameters of a χ² innovation gate with reset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GateParams {
    /// NIS threshold: a measurement with ν > `chi2` is rejected. Default
    /// [`CHI2_2DOF_P999`] (every gated measurement in vdbench is 2D: a GNSS
    /// position or the cascade's two velocity pseudo-measurements).
    pub chi2: f64,
    /// After this long of consecutive rejections \[s\] the next rejected
    /// measurement resets the measured states to it. Default 5 s (PX4 EKF2
    /// resets GNSS position after a comparable timeout). `inf`: never reset.
    pub reset_after_s: f64,
    /// Rejections in a row a reset needs besides the timeout (≥ 1). Default
    /// 1: the timeout alone decides.
    pub min_rejections: u32,
    /// Where the timeout counts from. Default
    /// [`ResetClock::SinceFirstRejection`]; the estimator's, not a file key.
    pub clock: ResetClock,
}

impl Default for GateParams {
    fn default() -> Self {
        Self {
            chi2: CHI2_2DOF_P999,
            reset_after_s: 5.0,
            min_rejections: 1,
            clock: ResetClock::SinceFirstRejection,
        }
    }
}

impl GateParams {
    /// Checks the fields: `chi2` > 0 (`inf`: nothing is rejected),
    /// `reset_after_s` ≥ 0 (`inf` allowed), `min_rejections` ≥ 1. `field`
    /// prefixes the names in the error (`"gate"` gives `"gate.chi2"`).
    pub fn validate(&self, field: &str) -> Result<(), ParamError> {
        if self.chi2.is_nan() || self.chi2 <= 0.0 {
            return Err(ParamError::OutOfRange {
                field: format!("{field}.chi2"),
                value: self.chi2,
                allowed:
                    "> 0 (e.g. 13.82, the 0.999 quantile of chi-square with 2 dof; inf: no gate)",
            });
        }
        if self.min_rejections == 0 {
            return Err(ParamError::OutOfRange {
                field: format!("{field}.min_rejections"),
                value: 0.0,
                allowed: "an integer >= 1",
            });
        }
        if self.reset_after_s.is_nan() || self.reset_after_s < 0.0 {
            return Err(ParamError::OutOfRange {
                field: format!("{field}.reset_after_s"),
                value: self.reset_after_s,
                allowed: ">= 0 (inf: never reset)",
            });
        }
        Ok(())
    }
}

/// What to do with one measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GateDecision {
    /// Within the gate: update as usual.
    Accept,
    /// Outside the gate: skip it.
    Reject,
    /// Outside the gate for [`GateParams::reset_after_s`]: reset the measured
    /// states to it ([`reset_unit_rows`]).
    Reset,
}

/// The gate's memory: when the current run of rejections began, how long
/// it is, and when a measurement last passed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GateState {
    rejecting_since_s: Option<f64>,
    /// Whether a measurement has passed since the start or the last reset.
    verified: bool,
    /// Rejections in the current run.
    run: u32,
    /// When a measurement last passed (or the state was reset or created
    /// by [`GateState::accepted_at`]): the origin of
    /// [`ResetClock::SinceLastAccept`].
    last_accept_s: Option<f64>,
    rejected: u64,
    resets: u64,
}

impl GateState {
    /// A gate whose state is already verified: for a filter initialised on
    /// two fixes that agree ([`fixes_agree`]), so that a first rejection
    /// waits for the timeout instead of resetting at once.
    pub fn verified() -> Self {
        Self {
            verified: true,
            ..Self::default()
        }
    }

    /// A verified gate whose [`ResetClock::SinceLastAccept`] clock starts at
    /// `t_s` (the fix a filter was initialised on counts as accepted).
    pub fn accepted_at(t_s: f64) -> Self {
        Self {
            last_accept_s: Some(t_s),
            ..Self::verified()
        }
    }

    /// Records a measurement taken without a test (the gate is open, e.g.
    /// `es-ins` while its heading is unknown): as an accepted one.
    pub fn accept(&mut self, t_s: f64) {
        self.rejecting_since_s = None;
        self.verified = true;
        self.run = 0;
        self.last_accept_s = Some(t_s);
    }

    /// Decides on a measurement at time `t_s` with NIS `nis` (a NaN NIS is
    /// rejected like a large one; [`screen`] does not gate unusable rows).
    ///
    /// A reset needs [`GateParams::min_rejections`] rejections in a row and
    /// the timeout on the gate's [`ResetClock`]. With
    /// [`ResetClock::SinceFirstRejection`], until one measurement has passed
    /// since the start (the filter was initialised on a single, unchecked
    /// fix) or since the last reset, a failed test cannot be blamed on the
    /// new measurement rather than on the state: it resets at once instead
    /// of waiting for the timeout.
    pub fn check(&mut self, gate: &GateParams, nis: f64, t_s: f64) -> GateDecision {
        if nis <= gate.chi2 {
            self.accept(t_s);
            return GateDecision::Accept;
        }
        let since = *self.rejecting_since_s.get_or_insert(t_s);
        self.run = self.run.saturating_add(1);
        let due = match gate.clock {
            ResetClock::SinceFirstRejection => !self.verified || t_s - since >= gate.reset_after_s,
            ResetClock::SinceLastAccept => {
                t_s - self.last_accept_s.unwrap_or(since) >= gate.reset_after_s
            }
        };
        if self.run >= gate.min_rejections && due {
            self.rejecting_since_s = None;
            self.verified = false;
            self.run = 0;
            self.last_accept_s = Some(t_s);
            self.resets += 1;
            GateDecision::Reset
        } else {
            self.rejected += 1;
            GateDecision::Reject
        }
    }

    /// Measurements rejected so far (resets not counted).
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Resets so far.
    pub fn resets(&self) -> u64 {
        self.resets
    }

    /// When a measurement last passed, the state was reset, or created by
    /// [`GateState::accepted_at`] (None: none of these yet).
    pub fn last_accept_s(&self) -> Option<f64> {
        self.last_accept_s
    }
}

/// The gate in one call, for measurements that each observe one state
/// (as [`nis_unit_rows`]): `None` gate, or a measurement with an unusable
/// row, is [`GateDecision::Accept`]ed untouched; a [`GateDecision::Reset`]
/// has already been applied to x and P ([`reset_unit_rows`]) when this
/// returns, so the caller skips its update for both Reject and Reset.
/// `r_diag` should be the measurement's nominal variance (no covariance gain).
#[allow(clippy::too_many_arguments)]
pub fn screen<const N: usize, const M: usize>(
    gate: Option<&GateParams>,
    state: &mut GateState,
    x: &mut SVector<f64, N>,
    p: &mut SMatrix<f64, N, N>,
    z: &SVector<f64, M>,
    state_index: &[usize; M],
    r_diag: &SVector<f64, M>,
    t_s: f64,
) -> GateDecision {
    let Some(gate) = gate else {
        return GateDecision::Accept;
    };
    let nu = nis_unit_rows(x, p, z, state_index, r_diag);
    if nu.is_nan() {
        return GateDecision::Accept;
    }
    let decision = state.check(gate, nu, t_s);
    if decision == GateDecision::Reset {
        reset_unit_rows(x, p, z, state_index, r_diag);
    }
    decision
}

/// Whether two fixes are consistent for initialisation: the NIS of their
/// difference d = p₂ − p₁ with S = (2σ_g² + σ_v²Δt²)·I (both fixes' noise
/// plus the displacement an initial velocity σ `vel_sigma_mps` allows over
/// Δt = t₂ − t₁) is within the gate. An out-of-order pair disagrees.
pub fn fixes_agree(
    gate: &GateParams,
    first: &crate::GnssFix,
    second: &crate::GnssFix,
    gnss_sigma_m: f64,
    vel_sigma_mps: f64,
) -> bool {
    let dt = second.t_s - first.t_s;
    if dt.is_nan() || dt < 0.0 {
        return false;
    }
    let var = 2.0 * gnss_sigma_m * gnss_sigma_m + portable::sq(vel_sigma_mps * dt);
    let d = nalgebra::Vector2::new(second.x_m - first.x_m, second.y_m - first.y_m);
    nis(&d, &(nalgebra::Matrix2::identity() * var)) <= gate.chi2
}

/// The NIS ν = yᵀ S⁻¹ y of innovation `y` with covariance `s`; +∞ when S
/// is singular or ν is not finite (so the gate rejects it).
pub fn nis<const M: usize>(y: &SVector<f64, M>, s: &SMatrix<f64, M, M>) -> f64 {
    match s.try_inverse() {
        Some(s_inv) => {
            let v = (y.transpose() * s_inv * y)[(0, 0)];
            if v.is_finite() {
                v
            } else {
                f64::INFINITY
            }
        }
        None => f64::INFINITY,
    }
}

/// The NIS of measurements that each observe one state directly (row i
/// measures state `state_index[i]` with variance `r_diag[i]`, as in every
/// vdbench filter): y_i = z_i − x_{j_i}, S = P_sel + diag(r). NaN when a row
/// is unusable (NaN z or non-finite r): such a measurement is not gated.
pub fn nis_unit_rows<const N: usize, const M: usize>(
    x: &SVector<f64, N>,
    p: &SMatrix<f64, N, N>,
    z: &SVector<f64, M>,
    state_index: &[usize; M],
    r_diag: &SVector<f64, M>,
) -> f64 {
    let mut y = SVector::<f64, M>::zeros();
    let mut s = SMatrix::<f64, M, M>::zeros();
    for a in 0..M {
        let ja = state_index[a];
        if ja >= N || !crate::kalman::row_is_used(z[a], r_diag[a]) {
            return f64::NAN;
        }
        y[a] = z[a] - x[ja];
        for b in 0..M {
            s[(a, b)] = p[(ja, state_index[b])];
        }
        s[(a, a)] += r_diag[a];
    }
    nis(&y, &s)
}

/// A reset to the measurement (PX4 EKF2 style): for each row i, state
/// `state_index[i]` is set to `z[i]`, its covariance row and column are
/// zeroed and its variance set to `r_diag[i]` (the measurement's own
/// uncertainty, uncorrelated with the other states). Rows that are unusable
/// or out of range are left alone.
pub fn reset_unit_rows<const N: usize, const M: usize>(
    x: &mut SVector<f64, N>,
    p: &mut SMatrix<f64, N, N>,
    z: &SVector<f64, M>,
    state_index: &[usize; M],
    r_diag: &SVector<f64, M>,
) {
    for i in 0..M {
        let j = state_index[i];
        if j >= N || !crate::kalman::row_is_used(z[i], r_diag[i]) {
            continue;
        }
        x[j] = z[i];
        p.row_mut(j).fill(0.0);
        p.column_mut(j).fill(0.0);
        p[(j, j)] = r_diag[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

    #[test]
    fn nis_by_hand() {
        // S = [[4, 0], [0, 1]], y = (2, 1): ν = 4/4 + 1/1 = 2.
        let s = Matrix2::new(4.0, 0.0, 0.0, 1.0);
        assert_relative_eq!(nis(&Vector2::new(2.0, 1.0), &s), 2.0);
        // Correlated S = [[2, 1], [1, 2]], S⁻¹ = [[2, −1], [−1, 2]]/3, y = (1, 1): ν = 2/3.
        let s = Matrix2::new(2.0, 1.0, 1.0, 2.0);
        assert_relative_eq!(nis(&Vector2::new(1.0, 1.0), &s), 2.0 / 3.0, epsilon = 1e-15);
        assert_eq!(
            nis(&Vector2::new(1.0, 1.0), &Matrix2::zeros()),
            f64::INFINITY
        );
    }

    #[test]
    fn nis_unit_rows_selects_the_block() {
        // States 0, 2 measured; P block [[3, 0.5], [0.5, 1]] + R = diag(1, 1)
        // → S = [[4, 0.5], [0.5, 2]], det 7.75; y = (2, −1):
        // ν = (2·4 − 2·0.5·2·(−1) + 4·1)/7.75 = (8 + 2 + 4)/7.75.
        let x = Vector3::new(1.0, 9.0, 0.0);
        let p = Matrix3::new(3.0, 0.2, 0.5, 0.2, 5.0, 0.1, 0.5, 0.1, 1.0);
        let z = Vector2::new(3.0, -1.0);
        let r = Vector2::new(1.0, 1.0);
        let v = nis_unit_rows(&x, &p, &z, &[0, 2], &r);
        assert_relative_eq!(v, 14.0 / 7.75, epsilon = 1e-14);
        // A NaN row: not gated.
        assert!(nis_unit_rows(&x, &p, &Vector2::new(f64::NAN, 0.0), &[0, 2], &r).is_nan());
    }

    #[test]
    fn gate_rejects_then_resets_after_the_timeout() {
        let gate = GateParams {
            chi2: 10.0,
            reset_after_s: 3.0,
            ..GateParams::default()
        };
        let mut st = GateState::default();
        // Unverified (nothing passed yet): the first rejection resets.
        assert_eq!(st.check(&gate, 50.0, -1.0), GateDecision::Reset);
        assert_eq!(st.check(&gate, 9.9, 0.0), GateDecision::Accept);
        assert_eq!(st.check(&gate, 50.0, 1.0), GateDecision::Reject);
        assert_eq!(st.check(&gate, 50.0, 2.0), GateDecision::Reject);
        // An accepted one in between restarts the clock.
        assert_eq!(st.check(&gate, 1.0, 3.0), GateDecision::Accept);
        assert_eq!(st.check(&gate, 50.0, 4.0), GateDecision::Reject);
        assert_eq!(st.check(&gate, f64::NAN, 6.0), GateDecision::Reject);
        assert_eq!(st.check(&gate, 50.0, 7.0), GateDecision::Reset);
        // After a reset the state is unverified again.
        assert_eq!(st.check(&gate, 50.0, 8.0), GateDecision::Reset);
        assert_eq!(st.check(&gate, 1.0, 9.0), GateDecision::Accept);
        assert_eq!(st.check(&gate, 50.0, 10.0), GateDecision::Reject);
        assert_eq!((st.rejected(), st.resets()), (5, 3));
        let never = GateParams {
            reset_after_s: f64::INFINITY,
            ..gate
        };
        assert_eq!(st.check(&never, 50.0, 1e9), GateDecision::Reject);
    }

    #[test]
    fn es_ins_clock_counts_from_the_last_accept_and_needs_a_run() {
        // es-ins' rule: 5 s since the last accepted fix and 3 rejections in a row.
        let gate = GateParams {
            chi2: 10.0,
            reset_after_s: 5.0,
            min_rejections: 3,
            clock: ResetClock::SinceLastAccept,
        };
        let mut st = GateState::accepted_at(0.0);
        // Never at once, and not before 3 in a row.
        assert_eq!(st.check(&gate, 50.0, 1.0), GateDecision::Reject);
        assert_eq!(st.check(&gate, 50.0, 5.0), GateDecision::Reject);
        // 3 in a row and 6 s since the last accept (0 s): reset.
        assert_eq!(st.check(&gate, 50.0, 6.0), GateDecision::Reset);
        // The clock restarts at the reset (6 s), the run at 0.
        assert_eq!(st.check(&gate, 50.0, 7.0), GateDecision::Reject);
        assert_eq!(st.check(&gate, 50.0, 8.0), GateDecision::Reject);
        assert_eq!(st.check(&gate, 50.0, 9.0), GateDecision::Reject);
        assert_eq!(st.check(&gate, 50.0, 11.0), GateDecision::Reset);
        // An untested measurement counts as accepted.
        st.accept(12.0);
        assert_eq!(st.check(&gate, 50.0, 13.0), GateDecision::Reject);
        assert_eq!(st.check(&gate, 1.0, 14.0), GateDecision::Accept);
        assert_eq!((st.rejected(), st.resets()), (6, 2));
        // The default rule with min_rejections 2: the unverified reset waits for the run.
        let two = GateParams {
            min_rejections: 2,
            ..GateParams::default()
        };
        let mut st = GateState::default();
        assert_eq!(st.check(&two, 50.0, 0.0), GateDecision::Reject);
        assert_eq!(st.check(&two, 50.0, 0.1), GateDecision::Reset);
    }

    #[test]
    fn fixes_agree_by_hand() {
        // σ_g = 2.5, σ_v = 1, Δt = 1: S = 2·6.25 + 1 = 13.5 per axis.
        // d = (10, 0): ν = 100/13.5 = 7.4 ≤ 13.8; d = (15, 0): 16.7 > 13.8.
        let fix = |t_s, x_m| crate::GnssFix {
            t_s,
            x_m,
            y_m: 0.0,
            vel_enu_mps: None,
            sigma_m: None,
        };
        let g = GateParams::default();
        assert!(fixes_agree(&g, &fix(0.0, 0.0), &fix(1.0, 10.0), 2.5, 1.0));
        assert!(!fixes_agree(&g, &fix(0.0, 0.0), &fix(1.0, 15.0), 2.5, 1.0));
        assert!(!fixes_agree(&g, &fix(1.0, 0.0), &fix(0.0, 0.0), 2.5, 1.0));
    }

    #[test]
    fn reset_sets_state_and_decorrelates() {
        let mut x = Vector3::new(1.0, 2.0, 3.0);
        let mut p = Matrix3::new(3.0, 0.2, 0.5, 0.2, 5.0, 0.1, 0.5, 0.1, 1.0);
        reset_unit_rows(
            &mut x,
            &mut p,
            &Vector2::new(7.0, 8.0),
            &[0, 2],
            &Vector2::new(4.0, 6.0),
        );
        assert_eq!(x, Vector3::new(7.0, 2.0, 8.0));
        assert_eq!(p, Matrix3::new(4.0, 0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0, 6.0));
    }

    #[test]
    fn validate_names_the_field() {
        assert!(GateParams::default().validate("gate").is_ok());
        let bad = GateParams {
            chi2: 0.0,
            ..GateParams::default()
        };
        assert!(matches!(bad.validate("gate"),
            Err(ParamError::OutOfRange { field, .. }) if field == "gate.chi2"));
        let bad = GateParams {
            reset_after_s: -1.0,
            ..GateParams::default()
        };
        assert!(matches!(bad.validate("gate"),
            Err(ParamError::OutOfRange { field, .. }) if field == "gate.reset_after_s"));
        let bad = GateParams {
            min_rejections: 0,
            ..GateParams::default()
        };
        assert!(matches!(bad.validate("gate"),
            Err(ParamError::OutOfRange { field, .. }) if field == "gate.min_rejections"));
        let off = GateParams {
            chi2: f64::INFINITY,
            ..GateParams::default()
        };
        assert!(off.validate("gate").is_ok());
    }
}

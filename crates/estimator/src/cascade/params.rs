//! Parameters of the cascade (SPEC §3): every thesis variant is a runtime enum
//! so that one binary can sweep them side by side.

use crate::gain::GainProfile;
use crate::SensorNoise;

/// The largest moving-mean length `n` (SPEC §3.3). The last n + 1 fixes live in
/// a fixed ring buffer of this capacity + 1, so an iteration never allocates.
pub const MAX_WINDOW_N: usize = 64;

pub use crate::ca_model::{BodyModel, BodyProcessNoise};
pub use crate::ParamError;

/// Which heading rotates a GNSS increment into the discrete-time body frame
/// (SPEC §3.2, ψ_ref of eqs 15–19).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum PsiRef {
    /// SPEC decision: the IMU heading measurement of the iteration in which the
    /// previous fix arrived (the body frame "at k−1"). If that sample had no
    /// heading (NaN), the body filter's estimate of that iteration is used.
    #[default]
    ImuAtPreviousFix,
    /// The body filter's heading estimate (posterior) of the iteration in which
    /// the previous fix arrived — the same epoch as the default, estimate
    /// instead of measurement.
    BodyFilterEstimate,
    /// The midpoint of the interval: ψ_prev + ½·wrap(ψ_now − ψ_prev), with
    /// ψ_prev as the default and ψ_now the IMU heading of the current
    /// iteration (the body filter's prediction if NaN). The chord of a
    /// constant-rate turn points along this heading.
    Midpoint,
}

/// The frame of the trapezoidal integration of acceleration (SPEC §3.4, eq 39).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum TrapezoidFrame {
    /// Thesis eq 39: v_tr = v̂_{k−1} + ½(a_{k−1} + a_k)·dt (rotating-frame terms omitted).
    #[default]
    Body,
    /// Adds the terms the thesis omits: u̇ = a_x + r v, v̇ = a_y − r u, with
    /// r the mean of the two gyro samples and (u, v) = v̂_{k−1}.
    Rotating,
}

/// How the two velocity pseudo-measurements are combined (SPEC §3.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Combination {
    /// Thesis eqs 43–44: z_v = ½(v_fd + v_tr), var_v = ½·var_fd.
    #[default]
    Mean,
    /// Eqs 41–42: the inverse-variance weighted mean, with
    /// var_tr = P_vv,k−1 + ½·dt²·σ_a².
    InverseVariance,
}

/// Whether the body filter's transition accounts for the rotation of the body
/// frame (an improvement variant, crate README "Variants"; SPEC §3.4, §3.6).
///
/// An accelerometer on a turning body measures the specific force
/// (u̇ − r v, v̇ + r u), not (u̇, v̇). Eq 12 integrates it as if the frame did
/// not turn (v̇ = a_y), so on a steady turn the centripetal term r·u drives the
/// sway estimate away from the truth.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum BodyFrame {
    /// Thesis eq 12: u̇ = a_x, v̇ = a_y — three decoupled axes.
    #[default]
    Thesis,
    /// u̇ = a_x + r v, v̇ = a_y − r u, propagated as an EKF: the state through
    /// the nonlinear Euler step, the covariance through its Jacobian at the
    /// previous estimate (∂u̇/∂v = r, ∂u̇/∂r = v, ∂v̇/∂u = −r, ∂v̇/∂r = −u). The
    /// Jacobian couples the x, y and ψ axes, so both filters' updates then run
    /// on the full 9×9 covariance (every [`UpdatePath`]). Pair it with
    /// [`TrapezoidFrame::Rotating`] so the pseudo-measurement uses the same
    /// kinematics.
    Rotating,
}

/// How the held forward difference v_fd is weighted over the interval between
/// two fixes (an improvement variant, crate README "Variants"; SPEC §3.1,
/// §3.3, §3.5).
///
/// v_fd changes only when a fix arrives, but the filter iterates 20 times per
/// fix. Under the thesis rule its variance follows the GNSS rows' sliding
/// gain, G = 1 for Δt in [0.05, 0.2] s: the same v_fd enters four times at
/// full weight, as if it were four independent measurements.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum VelocityGain {
    /// Thesis: var_fd = 2σ_g²·G_g/span² with the GNSS rows' gain G_g, every
    /// iteration (combined with v_tr by [`Combination`]).
    #[default]
    SameAsGnss,
    /// v_fd enters once, on the iteration in which its fix arrives, with its
    /// nominal variance 2σ_g²/span² (G = 1), combined with v_tr by
    /// [`Combination`]; on every other iteration there is no velocity
    /// pseudo-measurement (the rows are skipped: the prediction already
    /// integrates the accelerometer, and v_tr is built from the filter's own
    /// previous estimate, so it carries no new information).
    FreshOnly,
    /// As [`VelocityGain::FreshOnly`] on the fresh iteration; on every other
    /// iteration the trapezoid alone, z_v = v_tr with var_tr =
    /// P_vv,k−1 + ½dt²σ_a². Measured for comparison: v_tr is the filter's
    /// previous estimate plus the accelerometer increment, so this counts the
    /// prior a second time on every iteration.
    FreshThenTrapezoid,
    /// No velocity pseudo-measurement at all: the body filter estimates its
    /// velocity from the b rows and the accelerometer alone. The ablation of
    /// v_fd: v_fd = (b_i − b_{i−n})/span is a linear function of the very
    /// positions the b rows already measure (its correlation with the b_i row
    /// is 1/√2), so it adds no information the filter does not have.
    Never,
}

/// The variance of the hybrid filter's û, v̂ rows (an improvement variant,
/// crate README "Variants"; SPEC §3.7, eq 51).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum HybridTwistVariance {
    /// Eq 51: the combined pseudo-measurement variance var_v (the rows are
    /// skipped on iterations without a pseudo-measurement).
    #[default]
    PseudoMeasurement,
    /// The body filter's posterior variances P_uu, P_vv of this iteration: û
    /// and v̂ are the body filter's estimates, so their own variance is what
    /// they carry. Measured for comparison: the hybrid treats each
    /// iteration's û as an independent measurement, but the body filter's
    /// velocity error changes little between fixes, so the integrated
    /// position variance is underestimated about T/dt-fold.
    BodyPosterior,
    /// The body posterior scaled for that correlation: R = P_uu·max(T/dt, 1)
    /// with T the GNSS period and dt the iteration step. A velocity error
    /// constant over one fix interval integrates to a position variance
    /// T²·P_uu; N = T/dt independent rows of variance R give N·dt²·R = T·dt·R,
    /// equal when R = (T/dt)·P_uu. Gives the hybrid twist rows a variance on
    /// every iteration, which [`VelocityGain::FreshOnly`] and
    /// [`VelocityGain::Never`] need (var_v exists at most once per fix).
    BodyPosteriorPerFix,
    /// The per-fix rule with the window grown to the time since the latest
    /// fix: R = P_uu·max(max(T, t − t_fix)/dt, 1). Identical to
    /// [`HybridTwistVariance::BodyPosteriorPerFix`] while fixes arrive every
    /// T; during an outage the body filter's velocity error stays correlated
    /// over the whole gap, so the N = (t − t_fix)/dt rows since the fix carry
    /// no more information than one, and the hybrid's integrated position
    /// variance grows like that of a velocity error held over the gap
    /// (≈ P_uu·(t − t_fix)²/2) instead of shrinking with every row. Part of
    /// [`CascadeParams::outage_honest`].
    BodyPosteriorSinceFix,
}

/// The hybrid filter's covariance propagation (SPEC §3.7, eq 49).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum HybridModel {
    /// F evaluated at the current ψ̂, no derivative terms in ψ (thesis).
    #[default]
    Thesis,
    /// The EKF Jacobian: adds ∂x/∂ψ = −(u sin ψ + v cos ψ)·dt and
    /// ∂y/∂ψ = (u cos ψ − v sin ψ)·dt to the covariance propagation.
    EkfJacobian,
}

/// When the cascade iterates (SPEC §3, §3.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum IterationRate {
    /// Once per IMU sample (thesis default).
    #[default]
    Imu,
    /// Synchronisation (thesis Figure 8): iterate only at the first IMU sample
    /// at or after each GNSS fix; dt is the time between those iterations.
    /// Pair it with [`GainProfile::none`] for the GNSS rows to reproduce the
    /// figure (every iteration then sees a fresh fix at full weight).
    Gnss,
}

/// Which Kalman-core path the filters use. All give the same output up to
/// rounding (a test checks 1e-9 over a whole run); they differ in cost.
/// Variant order is the order a scenario file's error lists them in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum UpdatePath {
    /// The structure exploited (default, the fastest): the body filter is three
    /// decoupled 3-state axes (x, y, ψ — F, Q, P0 and H never couple them, so
    /// P stays block diagonal), and every row of both filters measures one
    /// state directly (`kalman::update_unit_rows`, O(N²) per row).
    #[default]
    Structured,
    /// Full matrices: `kalman::predict` and the batch `kalman::update_dense`.
    Dense,
    /// Full-matrix predict, `kalman::update_sequential` (one scalar row at a time).
    Sequential,
}

/// The open-loop velocity bias factor β multiplying v_fd (SPEC §3.3),
/// checked once where it is made ([`Beta::new`]: finite and > 0), so the
/// cascade, its `cascade-b<β>` names and the scenario key share one rule
/// and nothing downstream checks it again.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Beta(f64);

impl Beta {
    /// β = 1: no bias correction (the default; the thesis uses 1.35 from its
    /// Figure 23 on).
    pub const ONE: Self = Self(1.0);

    /// `value` if it is finite and > 0 (field name `beta` in the error).
    pub fn new(value: f64) -> Result<Self, ParamError> {
        check_positive("beta", value)?;
        Ok(Self(value))
    }

    /// The factor.
    pub const fn get(self) -> f64 {
        self.0
    }
}

impl Default for Beta {
    /// [`Beta::ONE`].
    fn default() -> Self {
        Self::ONE
    }
}

/// Process noise of the 6-state hybrid filter: Q = diag(density)·dt in the
/// state order [x_m, y_m, ψ, u, v, r] (SPEC §3.7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridProcessNoise {
    /// Per-state spectral densities [state unit² per second]. ψ, u, v, r are
    /// "arbitrarily large" (1e6, thesis §3.4) so that the body filter's values,
    /// fed in as measurements, dominate; the position densities are small and
    /// tuned (crate README, "Choosing Q").
    pub density: [f64; 6],
}

impl HybridProcessNoise {
    /// The tuned default (crate README, "Choosing Q"): position density
    /// 0.01 m²/s per axis, 1e6 for ψ, u, v, r. Over the same 60 tuning runs
    /// the mean position RMSE is flat from 0 to 1e-3 (2.6668 m) and 2.6674 m
    /// at 0.01; the largest density within 0.1 % of the best is taken, keeping
    /// some process noise for motion the constant-velocity model misses.
    pub const TUNED: Self = Self {
        density: [0.01, 0.01, 1e6, 1e6, 1e6, 1e6],
    };
}

impl Default for HybridProcessNoise {
    /// [`HybridProcessNoise::TUNED`].
    fn default() -> Self {
        Self::TUNED
    }
}

impl UpdatePath {
    /// Every path, for the tests and benches that run each (the output must
    /// agree across them).
    pub const ALL: [Self; 3] = [Self::Dense, Self::Sequential, Self::Structured];
}

/// A standard deviation of the initial covariance: the matching sensor's σ
/// (SPEC §3.8) or an explicit value.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum InitialSigma {
    /// The sensor's σ from [`SensorNoise`] (σ_g, σ_ψ, σ_r or σ_a).
    #[default]
    FromSensor,
    /// An explicit standard deviation (in the state's unit).
    Value(f64),
}

impl InitialSigma {
    fn resolve(self, sensor_sigma: f64) -> f64 {
        match self {
            Self::FromSensor => sensor_sigma,
            Self::Value(s) => s,
        }
    }
}

/// The diagonal initial covariance of both filters (SPEC §3.8), as standard
/// deviations (squared when P0 is built).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitialCovariance {
    /// Position σ \[m\] (default σ_g).
    pub position_sigma_m: InitialSigma,
    /// Heading σ \[rad\] (default σ_ψ). With no AHRS heading at the first sample
    /// the heading starts at 0 with at least π/√3 (a uniform heading).
    pub heading_sigma_rad: InitialSigma,
    /// Velocity σ [m/s] (default 1).
    pub velocity_sigma_mps: f64,
    /// Yaw-rate σ [rad/s] (default σ_r).
    pub yaw_rate_sigma_radps: InitialSigma,
    /// Acceleration σ [m/s²] (default σ_a).
    pub accel_sigma_mps2: InitialSigma,
    /// Yaw-acceleration σ [rad/s²] (default 1).
    pub yaw_accel_sigma_radps2: f64,
}

impl Default for InitialCovariance {
    fn default() -> Self {
        Self {
            position_sigma_m: InitialSigma::FromSensor,
            heading_sigma_rad: InitialSigma::FromSensor,
            velocity_sigma_mps: 1.0,
            yaw_rate_sigma_radps: InitialSigma::FromSensor,
            accel_sigma_mps2: InitialSigma::FromSensor,
            yaw_accel_sigma_radps2: 1.0,
        }
    }
}

/// Resolved initial standard deviations (internal).
#[derive(Debug, Clone, Copy)]
pub(crate) struct InitialSigmas {
    pub pos: f64,
    pub psi: f64,
    pub vel: f64,
    pub r: f64,
    pub acc: f64,
    pub alpha: f64,
}

impl InitialCovariance {
    pub(crate) fn resolve(&self, noise: &SensorNoise) -> InitialSigmas {
        InitialSigmas {
            pos: self.position_sigma_m.resolve(noise.gnss_sigma_m),
            psi: self.heading_sigma_rad.resolve(noise.heading_sigma_rad),
            vel: self.velocity_sigma_mps,
            r: self.yaw_rate_sigma_radps.resolve(noise.gyro_sigma_radps),
            acc: self.accel_sigma_mps2.resolve(noise.accel_sigma_mps2),
            alpha: self.yaw_accel_sigma_radps2,
        }
    }
}

/// Every parameter of the cascade. `Default` is the thesis-faithful
/// configuration (SPEC §3), with the tuned process noise.
#[derive(Debug, Clone, PartialEq)]
pub struct CascadeParams {
    /// Gain profile of the GNSS rows (default: thesis sliding, SPEC §3.1).
    pub gnss_gain: GainProfile,
    /// Gain profile of the IMU rows (default: thesis binary, SPEC §3.1).
    pub imu_gain: GainProfile,
    /// Reference heading of the GNSS body-frame transform (SPEC §3.2).
    pub psi_ref: PsiRef,
    /// Moving-mean length n of the forward difference, 1..=[`MAX_WINDOW_N`]
    /// (default 2, the thesis minimum; SPEC §3.3).
    pub n: usize,
    /// Open-loop velocity bias factor β multiplying v_fd (default 1.0; the
    /// thesis uses 1.35 from its Figure 23 on; SPEC §3.3), checked on
    /// construction.
    pub beta: Beta,
    /// Frame of the trapezoidal integration (SPEC §3.4).
    pub trapezoid_frame: TrapezoidFrame,
    /// Combination rule of the pseudo-measurements (SPEC §3.5).
    pub combination: Combination,
    /// Body filter transition model (SPEC §3.6).
    pub body_model: BodyModel,
    /// Rotating-frame terms in the body filter (variant; default thesis).
    pub body_frame: BodyFrame,
    /// Weighting of the held v_fd between fixes (variant; default thesis).
    pub velocity_gain: VelocityGain,
    /// Variance of the hybrid filter's twist rows (variant; default thesis).
    pub hybrid_twist_variance: HybridTwistVariance,
    /// Hybrid filter covariance propagation (SPEC §3.7).
    pub hybrid_model: HybridModel,
    /// Iterate per IMU sample or per GNSS fix (SPEC §3.1).
    pub rate: IterationRate,
    /// Body filter process noise (SPEC §3.6).
    pub body_q: BodyProcessNoise,
    /// Hybrid filter process noise (SPEC §3.7).
    pub hybrid_q: HybridProcessNoise,
    /// Initial covariance of both filters (SPEC §3.8).
    pub p0: InitialCovariance,
    /// Kalman-core path (identical output; default the fastest).
    pub update_path: UpdatePath,
    /// χ² gate ([`crate::gate`]) on each fresh fix (against the hybrid
    /// filter's predicted map position, R = σ_g²) and on the two velocity
    /// pseudo-measurements (against the body filter's u, v, R = var_v). A
    /// rejected fix is not used at all (neither position nor forward
    /// difference); a reset sets the hybrid position to the fix, the body
    /// position to its b_i and restarts the forward difference. Default `None`
    /// (thesis: ungated).
    pub gate: Option<crate::gate::GateParams>,
}

impl Default for CascadeParams {
    fn default() -> Self {
        Self {
            gnss_gain: GainProfile::sliding_default(),
            imu_gain: GainProfile::binary_default(),
            psi_ref: PsiRef::default(),
            n: 2,
            beta: Beta::ONE,
            trapezoid_frame: TrapezoidFrame::default(),
            combination: Combination::default(),
            body_model: BodyModel::default(),
            body_frame: BodyFrame::default(),
            velocity_gain: VelocityGain::default(),
            hybrid_twist_variance: HybridTwistVariance::default(),
            hybrid_model: HybridModel::default(),
            rate: IterationRate::default(),
            body_q: BodyProcessNoise::default(),
            hybrid_q: HybridProcessNoise::default(),
            p0: InitialCovariance::default(),
            update_path: UpdatePath::default(),
            gate: None,
        }
    }
}

impl CascadeParams {
    /// The combined improvement preset (crate README, "Variants"; each part
    /// is an independent field, so sweeps can cross them): the thesis
    /// defaults with
    ///
    /// * the rotating-frame body model and trapezoid ([`BodyFrame::Rotating`],
    ///   [`TrapezoidFrame::Rotating`]) — removes the circle's sway bias;
    /// * the midpoint reference heading ([`PsiRef::Midpoint`]) — removes the
    ///   chord tilt of the GNSS increments on a turn;
    /// * every sample used once: GNSS rows with update limiting (binary
    ///   profile, G_max = ∞: a fix at full weight on its own iteration, dropped
    ///   afterwards) and v_fd once per fix ([`VelocityGain::FreshOnly`]);
    /// * hybrid twist rows weighted by the body posterior, scaled for its
    ///   correlation over a fix interval
    ///   ([`HybridTwistVariance::BodyPosteriorPerFix`]).
    pub fn improved() -> Self {
        Self {
            body_frame: BodyFrame::Rotating,
            trapezoid_frame: TrapezoidFrame::Rotating,
            psi_ref: PsiRef::Midpoint,
            gnss_gain: GainProfile {
                g_max: f64::INFINITY,
                ..GainProfile::binary_default()
            },
            velocity_gain: VelocityGain::FreshOnly,
            hybrid_twist_variance: HybridTwistVariance::BodyPosteriorPerFix,
            ..Self::default()
        }
    }

    /// The outage-honest variant (crate README, "Outages"): the position
    /// covariance grows with the real error while no fix arrives. The
    /// thesis default re-applies the held fix (and the held forward
    /// difference) on every iteration with G_max = 10: during an outage the
    /// stale fix enters 20 times a second as if new, P stays at a few m² and
    /// the estimate is pinned to where the outage began (position NEES in the
    /// thousands). This preset is [`CascadeParams::improved`] (every sample
    /// used once: update limiting and [`VelocityGain::FreshOnly`]) with the
    /// hybrid twist rows weighted for the correlation over the whole gap
    /// ([`HybridTwistVariance::BodyPosteriorSinceFix`]).
    pub fn outage_honest() -> Self {
        Self {
            hybrid_twist_variance: HybridTwistVariance::BodyPosteriorSinceFix,
            ..Self::improved()
        }
    }
}

use crate::param_error::{check_nonneg, check_positive, out_of_range};

impl CascadeParams {
    /// Checks every field but β (a [`Beta`] is checked when made); the error
    /// names the first offending field and its allowed range.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.gnss_gain.validate("gnss_gain")?;
        self.imu_gain.validate("imu_gain")?;
        if !(1..=MAX_WINDOW_N).contains(&self.n) {
            return Err(out_of_range("n", self.n as f64, "an integer in 1..=64"));
        }
        match self.body_q {
            BodyProcessNoise::Diagonal { density } => {
                for (i, q) in density.iter().enumerate() {
                    check_nonneg(format!("body_q.density[{i}]"), *q)?;
                }
            }
            BodyProcessNoise::WhiteJerk { jerk_psd } => {
                for (i, q) in jerk_psd.iter().enumerate() {
                    check_nonneg(format!("body_q.jerk_psd[{i}]"), *q)?;
                }
            }
        }
        for (i, q) in self.hybrid_q.density.iter().enumerate() {
            check_nonneg(format!("hybrid_q.density[{i}]"), *q)?;
        }
        let p0 = &self.p0;
        for (name, s) in [
            ("p0.position_sigma_m", p0.position_sigma_m),
            ("p0.heading_sigma_rad", p0.heading_sigma_rad),
            ("p0.yaw_rate_sigma_radps", p0.yaw_rate_sigma_radps),
            ("p0.accel_sigma_mps2", p0.accel_sigma_mps2),
        ] {
            if let InitialSigma::Value(v) = s {
                check_positive(name, v)?;
            }
        }
        check_positive("p0.velocity_sigma_mps", p0.velocity_sigma_mps)?;
        check_positive("p0.yaw_accel_sigma_radps2", p0.yaw_accel_sigma_radps2)?;
        if let Some(g) = &self.gate {
            g.validate("gate")?;
        }
        Ok(())
    }
}

/// Checks the sensor description the cascade is built for (see
/// [`SensorNoise::validate`]; every estimator checks the same).
pub fn validate_noise(noise: &SensorNoise) -> Result<(), ParamError> {
    noise.validate()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_faithful() {
        let p = CascadeParams::default();
        assert_eq!(p.validate(), Ok(()));
        assert_eq!(p.n, 2);
        assert_eq!(p.beta.get(), 1.0);
        assert_eq!(p.gnss_gain, GainProfile::sliding_default());
        assert_eq!(p.imu_gain, GainProfile::binary_default());
        assert_eq!(p.psi_ref, PsiRef::ImuAtPreviousFix);
        assert_eq!(p.combination, Combination::Mean);
        assert_eq!(p.body_model, BodyModel::Thesis);
        assert_eq!(p.hybrid_model, HybridModel::Thesis);
        assert_eq!(p.rate, IterationRate::Imu);
        assert_eq!(&p.hybrid_q.density[2..], &[1e6; 4]);
        assert_eq!(validate_noise(&SensorNoise::default()), Ok(()));
    }

    #[test]
    fn validation_errors_name_field_and_range() {
        let err = |p: CascadeParams| match p.validate().unwrap_err() {
            ParamError::OutOfRange { field, value, .. } => (field, value),
        };
        assert_eq!(
            err(CascadeParams {
                n: 0,
                ..Default::default()
            }),
            ("n".into(), 0.0)
        );
        assert_eq!(
            err(CascadeParams {
                n: 65,
                ..Default::default()
            }),
            ("n".into(), 65.0)
        );
        assert!(CascadeParams {
            n: 64,
            ..Default::default()
        }
        .validate()
        .is_ok());
        for bad in [0.0, -1.0, f64::INFINITY] {
            assert!(
                matches!(Beta::new(bad), Err(ParamError::OutOfRange { field, value, .. }) if field == "beta" && value == bad)
            );
        }
        assert!(Beta::new(f64::NAN).is_err());
        assert_eq!(Beta::new(1.35).map(Beta::get), Ok(1.35));
        let q = BodyProcessNoise::Diagonal {
            density: [0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        };
        assert_eq!(
            err(CascadeParams {
                body_q: q,
                ..Default::default()
            }),
            ("body_q.density[3]".into(), -1.0)
        );
        let h = HybridProcessNoise {
            density: [0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0],
        };
        let (f, v) = err(CascadeParams {
            hybrid_q: h,
            ..Default::default()
        });
        assert_eq!(f, "hybrid_q.density[1]");
        assert!(v.is_nan());
        let g = GainProfile {
            g_max: 0.9,
            ..GainProfile::binary_default()
        };
        assert_eq!(
            err(CascadeParams {
                imu_gain: g,
                ..Default::default()
            }),
            ("imu_gain.g_max".into(), 0.9)
        );
        let p0 = InitialCovariance {
            heading_sigma_rad: InitialSigma::Value(0.0),
            ..Default::default()
        };
        assert_eq!(
            err(CascadeParams {
                p0,
                ..Default::default()
            }),
            ("p0.heading_sigma_rad".into(), 0.0)
        );
        let msg = CascadeParams {
            n: 0,
            ..Default::default()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(msg.contains("n = 0") && msg.contains("1..=64"), "{msg}");
        let noise = SensorNoise {
            gnss_rate_hz: 0.0,
            ..Default::default()
        };
        assert!(
            matches!(validate_noise(&noise), Err(ParamError::OutOfRange { field, .. }) if field == "noise.gnss_rate_hz")
        );
    }

    #[test]
    fn variant_defaults_are_the_thesis_and_the_preset_is_valid() {
        let p = CascadeParams::default();
        assert_eq!(p.body_frame, BodyFrame::Thesis);
        assert_eq!(p.velocity_gain, VelocityGain::SameAsGnss);
        assert_eq!(
            p.hybrid_twist_variance,
            HybridTwistVariance::PseudoMeasurement
        );
        let i = CascadeParams::improved();
        assert_eq!(i.validate(), Ok(()));
        assert_eq!(i.body_frame, BodyFrame::Rotating);
        assert_eq!(i.trapezoid_frame, TrapezoidFrame::Rotating);
        assert_eq!(i.psi_ref, PsiRef::Midpoint);
        assert_eq!(i.velocity_gain, VelocityGain::FreshOnly);
        assert_eq!(
            i.hybrid_twist_variance,
            HybridTwistVariance::BodyPosteriorPerFix
        );
        assert_eq!(i.gnss_gain.kind, crate::gain::ProfileKind::Binary);
        assert_eq!(i.gnss_gain.g_max, f64::INFINITY);
        // Everything else stays at the thesis default.
        assert_eq!(
            CascadeParams {
                body_frame: p.body_frame,
                trapezoid_frame: p.trapezoid_frame,
                psi_ref: p.psi_ref,
                gnss_gain: p.gnss_gain,
                velocity_gain: p.velocity_gain,
                hybrid_twist_variance: p.hybrid_twist_variance,
                ..i
            },
            p
        );
    }
}

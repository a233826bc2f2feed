//! `ins-ekf` and `ins-rts` (SPEC §4): a loosely coupled 2D INS/GNSS extended
//! Kalman filter — the approach of PX4 EKF2, ArduPilot EKF3 and
//! robot_localization with an IMU — and its Rauch–Tung–Striebel smoother.
//!
//! # Model
//!
//! State `[x, y, v_x, v_y, ψ]` (map-frame position and velocity, heading),
//! optionally followed by accelerometer biases `[b_ax, b_ay]` (body frame) and
//! a gyro bias `b_g` ([`BiasStates`]). The IMU is a *control input*, not a
//! measurement: over the interval `[t_{k−1}, t_k)` the sample of `t_{k−1}` is
//! held (zero-order hold). This matches the simulator exactly at forcing
//! steps, because a segment is active on `t_start ≤ t < t_end` and the
//! accelerometer reads the new force from the first sample at `t_start` on.
//!
//! ```text
//! ω   = ω_m − b_g,                a = f_m − b_a          (body frame)
//! ψ_m = ψ + ½ ω dt                                       (mid-interval heading)
//! p  ← p + v dt + ½ R(ψ_m) a dt²
//! v  ← v + R(ψ_m) a dt
//! ψ  ← wrap(ψ + ω dt)                  biases held (random walk)
//! ```
//!
//! The planar accelerometer measures the inertial acceleration expressed in
//! the body frame (SPEC §2: a = ν̇ + (−r v, r u)), so rotating it into the map
//! frame needs no Coriolis correction.
//!
//! F = ∂f/∂x is the EKF Jacobian (including ∂R(ψ_m)a/∂ψ and the bias columns).
//! The process noise is the accelerometer and gyro white noise pushed through
//! the input Jacobian G = ∂f/∂(f_m, ω_m): Q = G diag(σ_a², σ_a², σ_r²) Gᵀ
//! (per axis: position ¼dt⁴σ_a², velocity dt²σ_a², cross ½dt³σ_a²; heading
//! dt²σ_r²; plus the small terms through ψ_m), and `σ² dt` per bias random walk.
//!
//! Updates: a GNSS fix updates x, y once, when it is fresh; a fix whose time
//! falls strictly inside an IMU interval is applied at its own time (predict to
//! the fix, update, predict on; the two parts treat the held sample's noise as
//! independent, which understates that one interval's velocity noise by up to
//! half — only where a fix falls between IMU samples, never at the default
//! rates). The AHRS heading updates ψ every IMU sample
//! (wrapped innovation; skipped when NaN).
//!
//! Initialisation (like SPEC §3.8): at the first IMU sample at or after the
//! first fix, position = the latest fix (σ_g²), velocity 0 ((1 m/s)²),
//! ψ = the AHRS heading (σ_ψ²) or 0 with a large σ when it is NaN. The fix and
//! heading used for initialisation are not used again as updates.
use nalgebra::{Matrix3, SMatrix, SVector};
use vdbench_types::portable;
use vdbench_types::{body_from_map, wrap_angle};

use crate::gate::{self, GateDecision, GateParams, GateState};
use crate::kalman;
use crate::param_error::{check_nonneg, check_positive};
use crate::pending::{buffer_fix, take_start_fix, PENDING_CAPACITY};
use crate::{Estimate, Estimator, GnssFix, ImuSample, ParamError, SensorNoise};

/// Map x \[m\].
pub const X: usize = 0;
/// Map y \[m\].
pub const Y: usize = 1;
/// Map-frame velocity x [m/s].
pub const VX: usize = 2;
/// Map-frame velocity y [m/s].
pub const VY: usize = 3;
/// Heading ψ \[rad\].
pub const PSI: usize = 4;
/// Accelerometer bias, body x [m/s²] (only with [`BiasStates::AccelAndGyro`]).
pub const BAX: usize = 5;
/// Accelerometer bias, body y [m/s²] (only with [`BiasStates::AccelAndGyro`]).
pub const BAY: usize = 6;
/// Gyro bias [rad/s] (only with [`BiasStates::AccelAndGyro`]).
pub const BG: usize = 7;

/// Number of states without bias states.
pub const N_PLAIN: usize = 5;
/// Number of states with accelerometer and gyro bias states.
pub const N_BIASED: usize = 8;

/// Which IMU bias states the filter carries (each variant has its own static
/// state size, so neither allocates).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum BiasStates {
    /// `[x, y, v_x, v_y, ψ]` only (5 states). The simulator's IMU is unbiased
    /// by default, so this is the default.
    #[default]
    None,
    /// Adds body-frame accelerometer biases and a gyro bias (8 states).
    AccelAndGyro,
}

/// Parameters of `ins-ekf` / `ins-rts`. The sensor noise itself (which sets
/// R and Q) comes from [`SensorNoise`] — by default the simulator's true values.
#[derive(Debug, Clone, PartialEq)]
pub struct InsEkfParams {
    /// Bias states to carry. Default [`BiasStates::None`].
    pub bias_states: BiasStates,
    /// Initial velocity σ per axis [m/s]. Default 1 (SPEC §3.8).
    pub init_vel_sigma_mps: f64,
    /// Initial heading σ when the first AHRS heading is NaN \[rad\]. Default π.
    pub unknown_heading_sigma_rad: f64,
    /// Initial accelerometer-bias σ per axis [m/s²]. Default 0.1.
    pub accel_bias_init_sigma_mps2: f64,
    /// Initial gyro-bias σ [rad/s]. Default 1 °/s.
    pub gyro_bias_init_sigma_radps: f64,
    /// Accelerometer-bias random walk [m/s² per √s]. Default 1e-3.
    pub accel_bias_rw_mps2_per_sqrt_s: f64,
    /// Gyro-bias random walk [rad/s per √s]. Default 1e-4.
    pub gyro_bias_rw_radps_per_sqrt_s: f64,
    /// χ² gate on the GNSS position with reset after sustained rejection
    /// ([`crate::gate`]; R = σ_g² per axis). Default `None` (ungated, the
    /// published baseline); `Some(GateParams::default())` is the PX4-like setup.
    pub gate: Option<GateParams>,
}

impl Default for InsEkfParams {
    fn default() -> Self {
        Self {
            bias_states: BiasStates::None,
            init_vel_sigma_mps: 1.0,
            unknown_heading_sigma_rad: std::f64::consts::PI,
            accel_bias_init_sigma_mps2: 0.1,
            gyro_bias_init_sigma_radps: 1f64.to_radians(),
            accel_bias_rw_mps2_per_sqrt_s: 1e-3,
            gyro_bias_rw_radps_per_sqrt_s: 1e-4,
            gate: None,
        }
    }
}

impl InsEkfParams {
    /// Checks every field: initial σ finite and > 0, random walks finite and ≥ 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        let positive = [
            ("init_vel_sigma_mps", self.init_vel_sigma_mps),
            ("unknown_heading_sigma_rad", self.unknown_heading_sigma_rad),
            (
                "accel_bias_init_sigma_mps2",
                self.accel_bias_init_sigma_mps2,
            ),
            (
                "gyro_bias_init_sigma_radps",
                self.gyro_bias_init_sigma_radps,
            ),
        ];
        for (field, value) in positive {
            check_positive(field, value)?;
        }
        let non_negative = [
            (
                "accel_bias_rw_mps2_per_sqrt_s",
                self.accel_bias_rw_mps2_per_sqrt_s,
            ),
            (
                "gyro_bias_rw_radps_per_sqrt_s",
                self.gyro_bias_rw_radps_per_sqrt_s,
            ),
        ];
        for (field, value) in non_negative {
            check_nonneg(field, value)?;
        }
        if let Some(g) = &self.gate {
            g.validate("gate")?;
        }
        Ok(())
    }
}

/// The 3×3 covariance block of (v_x, v_y, ψ) at state indices `idx`, the
/// input [`body_velocity_and_cov`] needs (shared with `naive-ca`).
pub(crate) fn velocity_heading_cov<const N: usize>(
    p: &nalgebra::SMatrix<f64, N, N>,
    idx: [usize; 3],
) -> Matrix3<f64> {
    Matrix3::from_fn(|r, c| p[(idx[r], idx[c])])
}

/// Body-frame velocity and its covariance from a map-frame velocity, the
/// heading and the 3×3 covariance of `[v_x, v_y, ψ]`.
///
/// ν = R(ψ)ᵀ v; first order, Σ_ν = J Σ Jᵀ with J = [R(ψ)ᵀ | ∂ν/∂ψ] and
/// ∂ν/∂ψ = (v_body, −u_body): the heading uncertainty adds sideways velocity
/// uncertainty proportional to the speed (ignoring it would make the
/// velocity NEES optimistic when moving).
pub(crate) fn body_velocity_and_cov(
    v_map: [f64; 2],
    psi_rad: f64,
    cov_v_psi: &Matrix3<f64>,
) -> ([f64; 2], [[f64; 2]; 2]) {
    let nu = body_from_map(psi_rad, v_map);
    let (s, c) = portable::sin_cos(psi_rad);
    let j = SMatrix::<f64, 2, 3>::new(c, s, nu[1], -s, c, -nu[0]);
    let cov = j * cov_v_psi * j.transpose();
    let sym = 0.5 * (cov[(0, 1)] + cov[(1, 0)]);
    (nu, [[cov[(0, 0)], sym], [sym, cov[(1, 1)]]])
}

/// The IMU sample held as the control input over the next interval.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Control {
    /// Measured specific force, body frame [m/s²].
    f_mps2: [f64; 2],
    /// Measured yaw rate [rad/s].
    omega_radps: f64,
}

/// Variances the filter needs, from [`SensorNoise`] and [`InsEkfParams`].
#[derive(Debug, Clone, Copy, PartialEq)]
struct NoiseVars {
    accel_var: f64,
    gyro_var: f64,
    gnss_var: f64,
    heading_var: f64,
    accel_bias_rw_var_per_s: f64,
    gyro_bias_rw_var_per_s: f64,
}

impl NoiseVars {
    fn new(noise: &SensorNoise, p: &InsEkfParams) -> Self {
        Self {
            accel_var: portable::sq(noise.accel_sigma_mps2),
            gyro_var: portable::sq(noise.gyro_sigma_radps),
            gnss_var: portable::sq(noise.gnss_sigma_m),
            heading_var: portable::sq(noise.heading_sigma_rad),
            accel_bias_rw_var_per_s: portable::sq(p.accel_bias_rw_mps2_per_sqrt_s),
            gyro_bias_rw_var_per_s: portable::sq(p.gyro_bias_rw_radps_per_sqrt_s),
        }
    }
}

/// One EKF time update: the predicted state, F = ∂f/∂x and Q, for a step of
/// `dt_s` driven by `u` (see the module docs for the equations).
fn propagate<const N: usize>(
    x: &SVector<f64, N>,
    u: &Control,
    dt_s: f64,
    nv: &NoiseVars,
) -> (SVector<f64, N>, SMatrix<f64, N, N>, SMatrix<f64, N, N>) {
    let biased = N >= N_BIASED;
    let (bax, bay, bg) = if biased {
        (x[BAX], x[BAY], x[BG])
    } else {
        (0.0, 0.0, 0.0)
    };
    let omega = u.omega_radps - bg;
    let a = [u.f_mps2[0] - bax, u.f_mps2[1] - bay];
    let psi_mid = x[PSI] + 0.5 * omega * dt_s;
    let (s, c) = portable::sin_cos(psi_mid);
    let a_map = [c * a[0] - s * a[1], s * a[0] + c * a[1]];
    // ∂(R(ψ) a)/∂ψ
    let da = [-s * a[0] - c * a[1], c * a[0] - s * a[1]];
    let dt2h = 0.5 * dt_s * dt_s;

    let mut xp = *x;
    xp[X] += x[VX] * dt_s + dt2h * a_map[0];
    xp[Y] += x[VY] * dt_s + dt2h * a_map[1];
    xp[VX] += a_map[0] * dt_s;
    xp[VY] += a_map[1] * dt_s;
    xp[PSI] = wrap_angle(x[PSI] + omega * dt_s);

    // Input Jacobian G = ∂f/∂(f_x, f_y, ω_m).
    let mut g = SMatrix::<f64, N, 3>::zeros();
    let rot = [[c, -s], [s, c]];
    for i in 0..2 {
        for j in 0..2 {
            g[(X + i, j)] = dt2h * rot[i][j];
            g[(VX + i, j)] = dt_s * rot[i][j];
        }
        // ω enters through ψ_m = ψ + ½ω dt.
        g[(X + i, 2)] = dt2h * da[i] * 0.5 * dt_s;
        g[(VX + i, 2)] = dt_s * da[i] * 0.5 * dt_s;
    }
    g[(PSI, 2)] = dt_s;

    let mut f = SMatrix::<f64, N, N>::identity();
    f[(X, VX)] = dt_s;
    f[(Y, VY)] = dt_s;
    for i in 0..2 {
        f[(X + i, PSI)] = dt2h * da[i];
        f[(VX + i, PSI)] = dt_s * da[i];
    }
    if biased {
        // Biases subtract from the measured inputs: ∂f/∂b = −G (navigation
        // rows; the bias rows keep their identity).
        for r in 0..BAX {
            f[(r, BAX)] = -g[(r, 0)];
            f[(r, BAY)] = -g[(r, 1)];
            f[(r, BG)] = -g[(r, 2)];
        }
    }

    let sigma = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(
        nv.accel_var,
        nv.accel_var,
        nv.gyro_var,
    ));
    let mut q = g * sigma * g.transpose();
    if biased {
        q[(BAX, BAX)] += nv.accel_bias_rw_var_per_s * dt_s;
        q[(BAY, BAY)] += nv.accel_bias_rw_var_per_s * dt_s;
        q[(BG, BG)] += nv.gyro_bias_rw_var_per_s * dt_s;
    }
    (xp, f, q)
}

/// GNSS position update (rows x, y; R = σ_g²).
fn update_gnss<const N: usize>(
    x: &mut SVector<f64, N>,
    p: &mut SMatrix<f64, N, N>,
    fix: &GnssFix,
    gnss_var: f64,
) -> usize {
    let mut h = SMatrix::<f64, 2, N>::zeros();
    h[(0, X)] = 1.0;
    h[(1, Y)] = 1.0;
    let z = nalgebra::Vector2::new(fix.x_m, fix.y_m);
    let r = nalgebra::Vector2::new(gnss_var, gnss_var);
    kalman::update_sequential(x, p, &z, &h, &r, &[false; 2])
}

/// [`update_gnss`] behind the optional χ² gate ([`gate::screen`]): a rejected
/// fix is skipped, a reset (already applied by the gate) replaces the update.
fn update_gnss_gated<const N: usize>(
    x: &mut SVector<f64, N>,
    p: &mut SMatrix<f64, N, N>,
    fix: &GnssFix,
    gnss_var: f64,
    (params, state): (Option<&GateParams>, &mut GateState),
) -> usize {
    let z = nalgebra::Vector2::new(fix.x_m, fix.y_m);
    let r = nalgebra::Vector2::new(gnss_var, gnss_var);
    match gate::screen(params, state, x, p, &z, &[X, Y], &r, fix.t_s) {
        GateDecision::Accept => update_gnss(x, p, fix, gnss_var),
        GateDecision::Reject | GateDecision::Reset => 0,
    }
}

/// AHRS heading update (wrapped innovation; a NaN heading is skipped by the core).
fn update_heading<const N: usize>(
    x: &mut SVector<f64, N>,
    p: &mut SMatrix<f64, N, N>,
    psi_rad: f64,
    heading_var: f64,
) -> usize {
    let mut h = SMatrix::<f64, 1, N>::zeros();
    h[(0, PSI)] = 1.0;
    let used = kalman::update_sequential(
        x,
        p,
        &nalgebra::Vector1::new(psi_rad),
        &h,
        &nalgebra::Vector1::new(heading_var),
        &[true],
    );
    x[PSI] = wrap_angle(x[PSI]);
    used
}

/// What an iteration needs, besides x and P, to build its [`Estimate`].
#[derive(Debug, Clone, Copy, PartialEq)]
struct OutputInputs {
    /// Measured yaw rate of this sample [rad/s].
    omega_radps: f64,
    /// Measured specific force of this sample [m/s²].
    f_mps2: [f64; 2],
    /// Whether a fresh fix entered this iteration.
    fresh_gnss: bool,
}

fn make_estimate<const N: usize>(
    t_s: f64,
    x: &SVector<f64, N>,
    p: &SMatrix<f64, N, N>,
    out: &OutputInputs,
    nv: &NoiseVars,
) -> Estimate {
    let biased = N >= N_BIASED;
    let cov3 = velocity_heading_cov(p, [VX, VY, PSI]);
    let (nu, vel_cov) = body_velocity_and_cov([x[VX], x[VY]], x[PSI], &cov3);
    let (bax, bay, bg, bg_var) = if biased {
        (x[BAX], x[BAY], x[BG], p[(BG, BG)])
    } else {
        (0.0, 0.0, 0.0, 0.0)
    };
    let pos_sym = 0.5 * (p[(X, Y)] + p[(Y, X)]);
    Estimate {
        t_s,
        x_m: x[X],
        y_m: x[Y],
        psi_rad: x[PSI],
        u_mps: nu[0],
        v_mps: nu[1],
        // The gyro is an input, not a state: its (bias-corrected) sample is the estimate.
        r_radps: out.omega_radps - bg,
        ax_mps2: out.f_mps2[0] - bax,
        ay_mps2: out.f_mps2[1] - bay,
        pos_cov: [[p[(X, X)], pos_sym], [pos_sym, p[(Y, Y)]]],
        vel_cov,
        psi_var: p[(PSI, PSI)],
        r_var: nv.gyro_var + bg_var,
        fresh_gnss: out.fresh_gnss,
    }
}

/// One stored filter step for the smoother: the prediction into this node,
/// the transition used, and the filtered result.
#[derive(Debug, Clone, PartialEq)]
struct Node<const N: usize> {
    t_s: f64,
    /// Transition Jacobian from the previous node (identity for the first).
    f: SMatrix<f64, N, N>,
    x_prior: SVector<f64, N>,
    p_prior: SMatrix<f64, N, N>,
    /// Filtered values; overwritten with the smoothed ones by [`rts_smooth`].
    x_post: SVector<f64, N>,
    p_post: SMatrix<f64, N, N>,
    /// `Some` for IMU iterations (emitted), `None` for fix-time sub-steps.
    output: Option<OutputInputs>,
}

/// Rauch–Tung–Striebel backward pass over `nodes` in place (x_post, p_post
/// become the smoothed values):
///
/// ```text
/// C_k   = P⁺_k F_{k+1}ᵀ (P⁻_{k+1})⁻¹
/// x^s_k = x⁺_k + C_k (x^s_{k+1} − x⁻_{k+1})
/// P^s_k = P⁺_k + C_k (P^s_{k+1} − P⁻_{k+1}) C_kᵀ
/// ```
///
/// `angle_state` marks the state whose difference is wrapped. The inverse is
/// taken by Cholesky (P⁻ is symmetric positive definite); if that fails the
/// node keeps its filtered value (C = 0).
fn rts_smooth<const N: usize>(nodes: &mut [Node<N>], angle_state: Option<usize>) {
    if nodes.len() < 2 {
        return;
    }
    for k in (0..nodes.len() - 1).rev() {
        let (head, tail) = nodes.split_at_mut(k + 1);
        let cur = &mut head[k];
        let next = &tail[0];
        let Some(chol) = next.p_prior.cholesky() else {
            continue;
        };
        // P⁻ Cᵀ = F P⁺ (P⁺ and P⁻ symmetric) → C = (P⁻⁻¹ F P⁺)ᵀ.
        let c = chol.solve(&(next.f * cur.p_post)).transpose();
        let mut dx = next.x_post - next.x_prior;
        if let Some(a) = angle_state {
            dx[a] = wrap_angle(dx[a]);
        }
        cur.x_post += c * dx;
        if let Some(a) = angle_state {
            cur.x_post[a] = wrap_angle(cur.x_post[a]);
        }
        cur.p_post += c * (next.p_post - next.p_prior) * c.transpose();
        kalman::symmetrise(&mut cur.p_post);
    }
}

/// The running filter state after initialisation.
#[derive(Debug, Clone, PartialEq)]
struct Running<const N: usize> {
    x: SVector<f64, N>,
    p: SMatrix<f64, N, N>,
    /// Time of x and P \[s\].
    t_s: f64,
    /// The IMU sample held over the next interval.
    control: Control,
}

/// The filter of either static size, optionally recording for the smoother.
#[derive(Debug, Clone, PartialEq)]
struct Filter<const N: usize> {
    params: InsEkfParams,
    nv: NoiseVars,
    running: Option<Running<N>>,
    pending: Vec<GnssFix>,
    /// The GNSS gate's memory (unused without [`InsEkfParams::gate`]).
    gate: GateState,
    /// With a gate: the previous fix, which the initialising fix must agree with.
    init_candidate: Option<GnssFix>,
    /// `Some` when recording nodes for the RTS smoother.
    history: Option<Vec<Node<N>>>,
}

impl<const N: usize> Filter<N> {
    fn new(params: InsEkfParams, noise: &SensorNoise, record: bool) -> Self {
        let nv = NoiseVars::new(noise, &params);
        Self {
            params,
            nv,
            running: None,
            pending: Vec::with_capacity(PENDING_CAPACITY),
            gate: GateState::default(),
            init_candidate: None,
            history: record.then(Vec::new),
        }
    }

    fn on_gnss(&mut self, fix: &GnssFix) {
        buffer_fix(&mut self.pending, fix);
    }

    fn initialise(&mut self, imu: &ImuSample, fix: GnssFix) -> Running<N> {
        let nv = &self.nv;
        let p = &self.params;
        let mut x = SVector::<f64, N>::zeros();
        let mut p0 = SMatrix::<f64, N, N>::zeros();
        x[X] = fix.x_m;
        x[Y] = fix.y_m;
        p0[(X, X)] = nv.gnss_var;
        p0[(Y, Y)] = nv.gnss_var;
        let v0 = portable::sq(p.init_vel_sigma_mps);
        p0[(VX, VX)] = v0;
        p0[(VY, VY)] = v0;
        if imu.psi_rad.is_finite() {
            x[PSI] = wrap_angle(imu.psi_rad);
            p0[(PSI, PSI)] = nv.heading_var;
        } else {
            p0[(PSI, PSI)] = portable::sq(p.unknown_heading_sigma_rad);
        }
        if N >= N_BIASED {
            p0[(BAX, BAX)] = portable::sq(p.accel_bias_init_sigma_mps2);
            p0[(BAY, BAY)] = portable::sq(p.accel_bias_init_sigma_mps2);
            p0[(BG, BG)] = portable::sq(p.gyro_bias_init_sigma_radps);
        }
        Running {
            x,
            p: p0,
            t_s: imu.t_s,
            control: Control {
                f_mps2: finite_or([imu.ax_mps2, imu.ay_mps2], [0.0, 0.0]),
                omega_radps: finite_or([imu.r_radps], [0.0])[0],
            },
        }
    }

    /// Without a gate every fix may initialise; with one, only a fix that
    /// agrees with the previous one ([`gate::fixes_agree`]).
    fn init_fix_agrees(&mut self, fix: GnssFix) -> bool {
        let Some(g) = self.params.gate.as_ref() else {
            return true;
        };
        let sigma = self.nv.gnss_var.sqrt();
        let v0 = self.params.init_vel_sigma_mps;
        match self.init_candidate.replace(fix) {
            Some(prev) => gate::fixes_agree(g, &prev, &fix, sigma, v0),
            None => false,
        }
    }

    /// Predicts the running state to `t_s` (no-op for t ≤ its time) and
    /// returns the prior and F for the history.
    fn predict_to(run: &mut Running<N>, t_s: f64, nv: &NoiseVars) -> SMatrix<f64, N, N> {
        let dt = t_s - run.t_s;
        if dt.is_nan() || dt <= 0.0 {
            return SMatrix::identity();
        }
        let (xp, f, q) = propagate(&run.x, &run.control, dt, nv);
        run.x = xp;
        run.p = f * run.p * f.transpose() + q;
        kalman::symmetrise(&mut run.p);
        run.t_s = t_s;
        f
    }

    fn on_imu(&mut self, imu: &ImuSample) -> Option<Estimate> {
        if !imu.t_s.is_finite() {
            return None;
        }
        let t = imu.t_s;
        let out = OutputInputs {
            omega_radps: imu.r_radps,
            f_mps2: [imu.ax_mps2, imu.ay_mps2],
            fresh_gnss: false,
        };
        let Some(mut run) = self.running.take() else {
            // Initialise on the latest fix at or before this sample.
            let fix = take_start_fix(&mut self.pending, t)?;
            if !self.init_fix_agrees(fix) {
                return None;
            }
            self.gate = GateState::verified(); // initialised on two agreeing fixes
            let run = self.initialise(imu, fix);
            let out = OutputInputs {
                fresh_gnss: true,
                ..out
            };
            if let Some(h) = self.history.as_mut() {
                h.push(Node {
                    t_s: t,
                    f: SMatrix::identity(),
                    x_prior: run.x,
                    p_prior: run.p,
                    x_post: run.x,
                    p_post: run.p,
                    output: Some(out),
                });
            }
            let est = make_estimate(t, &run.x, &run.p, &out, &self.nv);
            self.running = Some(run);
            return Some(est);
        };

        // Fixes strictly inside (t_prev, t): their own sub-step nodes.
        let mut fresh = false;
        let mut coincident: [Option<GnssFix>; PENDING_CAPACITY] = [None; PENDING_CAPACITY];
        let mut n_coincident = 0;
        let mut i = 0;
        // Unstable sort: in place, no allocation (times are finite, see on_gnss).
        self.pending
            .sort_unstable_by(|a, b| a.t_s.total_cmp(&b.t_s));
        while i < self.pending.len() {
            let fix = self.pending[i];
            if fix.t_s > t + 1e-9 {
                i += 1; // a fix from the future waits for its IMU sample
                continue;
            }
            self.pending.remove(i);
            fresh = true;
            if fix.t_s < t - 1e-9 {
                // Inside (t_prev, t): predict to the fix time and update there.
                // A stale fix (t ≤ t_prev) is applied at t_prev (dt = 0).
                let f = Self::predict_to(&mut run, fix.t_s, &self.nv);
                let (x_prior, p_prior) = (run.x, run.p);
                let g = (self.params.gate.as_ref(), &mut self.gate);
                update_gnss_gated(&mut run.x, &mut run.p, &fix, self.nv.gnss_var, g);
                if let Some(h) = self.history.as_mut() {
                    h.push(Node {
                        t_s: run.t_s,
                        f,
                        x_prior,
                        p_prior,
                        x_post: run.x,
                        p_post: run.p,
                        output: None,
                    });
                }
            } else {
                coincident[n_coincident] = Some(fix);
                n_coincident += 1;
            }
        }

        let f = Self::predict_to(&mut run, t, &self.nv);
        let (x_prior, p_prior) = (run.x, run.p);
        for fix in coincident.iter().take(n_coincident).flatten() {
            let g = (self.params.gate.as_ref(), &mut self.gate);
            update_gnss_gated(&mut run.x, &mut run.p, fix, self.nv.gnss_var, g);
        }
        update_heading(&mut run.x, &mut run.p, imu.psi_rad, self.nv.heading_var);
        if imu.ax_mps2.is_finite() && imu.ay_mps2.is_finite() {
            run.control.f_mps2 = [imu.ax_mps2, imu.ay_mps2];
        }
        if imu.r_radps.is_finite() {
            run.control.omega_radps = imu.r_radps;
        }
        let out = OutputInputs {
            fresh_gnss: fresh,
            ..out
        };
        if let Some(h) = self.history.as_mut() {
            h.push(Node {
                t_s: t,
                f,
                x_prior,
                p_prior,
                x_post: run.x,
                p_post: run.p,
                output: Some(out),
            });
        }
        let est = make_estimate(t, &run.x, &run.p, &out, &self.nv);
        self.running = Some(run);
        Some(est)
    }

    /// Smooths the recorded pass and returns one estimate per IMU iteration.
    fn finish(&mut self) -> Vec<Estimate> {
        let Some(mut nodes) = self.history.replace(Vec::new()) else {
            return Vec::new();
        };
        rts_smooth(&mut nodes, Some(PSI));
        nodes
            .iter()
            .filter_map(|n| {
                n.output
                    .map(|o| make_estimate(n.t_s, &n.x_post, &n.p_post, &o, &self.nv))
            })
            .collect()
    }
}

fn finite_or<const K: usize>(v: [f64; K], fallback: [f64; K]) -> [f64; K] {
    if v.iter().all(|a| a.is_finite()) {
        v
    } else {
        fallback
    }
}

/// The two static sizes behind one type (boxed once, at construction: the
/// variants differ by hundreds of bytes of inline matrices).
#[derive(Debug, Clone, PartialEq)]
enum Core {
    Plain(Box<Filter<N_PLAIN>>),
    Biased(Box<Filter<N_BIASED>>),
}

impl Core {
    fn new(params: InsEkfParams, noise: &SensorNoise, record: bool) -> Self {
        match params.bias_states {
            BiasStates::None => Core::Plain(Box::new(Filter::new(params, noise, record))),
            BiasStates::AccelAndGyro => Core::Biased(Box::new(Filter::new(params, noise, record))),
        }
    }
    fn on_gnss(&mut self, fix: &GnssFix) {
        match self {
            Core::Plain(f) => f.on_gnss(fix),
            Core::Biased(f) => f.on_gnss(fix),
        }
    }
    fn on_imu(&mut self, imu: &ImuSample) -> Option<Estimate> {
        match self {
            Core::Plain(f) => f.on_imu(imu),
            Core::Biased(f) => f.on_imu(imu),
        }
    }
    fn finish(&mut self) -> Vec<Estimate> {
        match self {
            Core::Plain(f) => f.finish(),
            Core::Biased(f) => f.finish(),
        }
    }
}

/// `ins-ekf`: the online loosely coupled INS/GNSS EKF (module docs give the model).
#[derive(Debug, Clone, PartialEq)]
pub struct InsEkf {
    core: Core,
}

impl InsEkf {
    /// Builds the filter for sensors described by `noise` (R and Q use its
    /// σ), or returns the first invalid parameter.
    pub fn new(params: InsEkfParams, noise: SensorNoise) -> Result<Self, ParamError> {
        params.validate()?;
        noise.validate()?;
        Ok(Self::from_checked(params, noise))
    }

    /// [`InsEkf::new`] for parameters and noise already checked by
    /// [`crate::EstimatorConfig::check`], so a configuration is validated
    /// once on its way to the filter, not again per build.
    pub(crate) fn from_checked(params: InsEkfParams, noise: SensorNoise) -> Self {
        Self {
            core: Core::new(params, &noise, false),
        }
    }
}

impl Estimator for InsEkf {
    fn name(&self) -> &str {
        "ins-ekf"
    }
    fn on_gnss(&mut self, fix: &GnssFix) {
        self.core.on_gnss(fix);
    }
    fn on_imu(&mut self, imu: &ImuSample) -> Option<Estimate> {
        self.core.on_imu(imu)
    }
}

/// `ins-rts`: [`InsEkf`] recording every step, then a Rauch–Tung–Striebel
/// backward pass in [`Estimator::finish`] (offline: `on_imu` returns `None`).
///
/// Stores x⁻, P⁻, x⁺, P⁺ and F per step (about 0.5 kB per step with 5
/// states): the history grows with the pass, the only allocation.
#[derive(Debug, Clone, PartialEq)]
pub struct InsRts {
    core: Core,
}

impl InsRts {
    /// Builds the smoother for sensors described by `noise`, or returns the
    /// first invalid parameter.
    pub fn new(params: InsEkfParams, noise: SensorNoise) -> Result<Self, ParamError> {
        params.validate()?;
        noise.validate()?;
        Ok(Self::from_checked(params, noise))
    }

    /// [`InsRts::new`] for parameters and noise already checked by
    /// [`crate::EstimatorConfig::check`], so a configuration is validated
    /// once on its way to the filter, not again per build.
    pub(crate) fn from_checked(params: InsEkfParams, noise: SensorNoise) -> Self {
        Self {
            core: Core::new(params, &noise, true),
        }
    }
}

impl Estimator for InsRts {
    fn name(&self) -> &str {
        "ins-rts"
    }
    fn on_gnss(&mut self, fix: &GnssFix) {
        self.core.on_gnss(fix);
    }
    fn on_imu(&mut self, imu: &ImuSample) -> Option<Estimate> {
        self.core.on_imu(imu);
        None
    }
    fn finish(&mut self) -> Vec<Estimate> {
        self.core.finish()
    }
}

#[cfg(test)]
mod tests;

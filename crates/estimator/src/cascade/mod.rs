//! The thesis's cascading, dual-frame, motion-tracking estimator (SPEC §3;
//! thesis ch. 3).
//!
//! One iteration per IMU sample (or per GNSS fix under
//! [`IterationRate::Gnss`]):
//!
//! 1. **Predict** both filters over dt = t_k − t_{k−1} (successive iteration
//!    times, any monotonic spacing).
//! 2. **A fresh fix** (one delivered since the last iteration; a fix between
//!    two IMU samples is used at the next one) is rotated into the
//!    discrete-time body frame, b_i = b_{i−1} + R(ψ_ref)ᵀ(p_i − p_{i−1})
//!    (§3.2), and stored in the ring of the last n + 1 positions; the forward
//!    difference of the moving mean v_fd = β·(b_i − b_{i−n})/(t_i − t_{i−n})
//!    is recomputed (§3.3) and held until the next fix.
//! 3. **Gains** (§3.1): the GNSS age Δt is 0 on the iteration a fix arrives and
//!    t_k − t_fix afterwards; the IMU sample of the iteration is always fresh.
//! 4. **Pseudo-measurements** (§3.4–3.5): the trapezoid from the body filter's
//!    previous velocity estimate, combined with v_fd (var_fd = 2σ_g²G_g/span²).
//! 5. **Body filter update** (§3.6), z = [b, ψ_imu, z_v, r_imu, a], Joseph form.
//! 6. **Hybrid filter update** (§3.7), z = [GNSS (map, held), ψ̂, û, v̂, r̂].
//!
//! Initialisation (§3.8) happens at the first IMU sample at or after the first
//! fix and emits the initial state (no update: the state *is* that sample's
//! heading and that fix). The output (§3.9) takes the map position from the
//! hybrid filter and everything else from the body filter.
//!
//! Every iteration is allocation free: statically sized matrices and a fixed
//! ring buffer ([`MAX_WINDOW_N`]).
//!
//! Improvement variants beyond the thesis (crate README, "Variants"; all
//! default to the thesis, bit for bit): [`BodyFrame`] (rotating-frame terms
//! in step 1), [`VelocityGain`] (how the held v_fd enters step 4) and
//! [`HybridTwistVariance`] (the twist rows' R in step 6);
//! [`CascadeParams::improved`] combines them.

pub mod body;
pub mod hybrid;
mod params;
pub mod pseudo;

pub use params::{
    validate_noise, Beta, BodyFrame, BodyModel, BodyProcessNoise, CascadeParams, Combination,
    HybridModel, HybridProcessNoise, HybridTwistVariance, InitialCovariance, InitialSigma,
    IterationRate, ParamError, PsiRef, TrapezoidFrame, UpdatePath, VelocityGain, MAX_WINDOW_N,
};

use crate::gate::{self, GateDecision, GateState};
use crate::{Estimate, Estimator, GnssFix, ImuSample, SensorNoise};
use body::{BodyFilter, BodyMeas, BodyState};
use hybrid::{HybridCov, HybridFilter, HybridState};
use nalgebra::Vector2;
use pseudo::FixRing;
use vdbench_types::{wrap_angle, CascadeDiagnostics};

/// The running state of an initialised cascade.
#[derive(Debug, Clone)]
struct Running {
    body: BodyFilter,
    hybrid: HybridFilter,
    /// Time of the previous iteration \[s\].
    t_prev_s: f64,
    /// Accelerometer sample of the previous iteration [m/s²].
    a_prev_mps2: [f64; 2],
    /// Gyro sample of the previous iteration [rad/s].
    r_prev_radps: f64,
    /// Body-frame positions of the last fixes.
    ring: FixRing,
    /// Current body-frame position measurement b_i \[m\] (held).
    b_m: [f64; 2],
    /// Latest fix, map frame \[m\] (held).
    fix_map_m: [f64; 2],
    /// Time of the latest fix \[s\].
    fix_t_s: f64,
    /// IMU heading of the iteration in which the latest fix arrived (NaN if absent).
    psi_at_fix_imu_rad: f64,
    /// Body filter heading (posterior) of that iteration.
    psi_at_fix_est_rad: f64,
    /// Held forward difference β·v_fd [m/s] (NaN before n + 1 fixes).
    v_fd_mps: [f64; 2],
    /// Its span t_i − t_{i−n} \[s\].
    fd_span_s: f64,
    /// Memory of the fix gate ([`CascadeParams::gate`]).
    gate_fix: GateState,
    /// Memory of the velocity pseudo-measurement gate.
    gate_pseudo: GateState,
}

/// The cascading dual-frame estimator (SPEC §3). Build it with
/// [`Cascade::new`] (or [`crate::EstimatorConfig::try_build`]); drive it through [`Estimator`].
#[derive(Debug, Clone)]
pub struct Cascade {
    params: CascadeParams,
    noise: SensorNoise,
    gnss_period_s: f64,
    imu_period_s: f64,
    /// The latest fix not yet used by an iteration.
    pending: Option<GnssFix>,
    /// Time of the latest accepted fix (NaN before any).
    last_fix_t_s: f64,
    /// With a gate: the previous fix, which the initialising fix must agree with.
    init_candidate: Option<GnssFix>,
    run: Option<Running>,
    /// The diagnostics of the latest estimate ([`Estimator::diagnostics`]).
    diag: Option<CascadeDiagnostics>,
}

impl Cascade {
    /// Builds the cascade for sensors described by `noise`, or returns the
    /// first invalid parameter ([`CascadeParams::validate`],
    /// [`SensorNoise::validate`]): there is no inert cascade.
    pub fn new(params: CascadeParams, noise: SensorNoise) -> Result<Self, ParamError> {
        params.validate()?;
        noise.validate()?;
        Ok(Self::from_checked(params, noise))
    }

    /// [`Cascade::new`] for parameters and noise already checked by
    /// [`crate::EstimatorConfig::check`], so a configuration is validated
    /// once on its way to the filter, not again per build.
    pub(crate) fn from_checked(params: CascadeParams, noise: SensorNoise) -> Self {
        Self {
            gnss_period_s: 1.0 / noise.gnss_rate_hz,
            imu_period_s: 1.0 / noise.imu_rate_hz,
            params,
            noise,
            pending: None,
            last_fix_t_s: f64::NAN,
            init_candidate: None,
            run: None,
            diag: None,
        }
    }

    /// The parameters it was built with.
    pub fn params(&self) -> &CascadeParams {
        &self.params
    }

    /// Whether it has initialised (SPEC §3.8).
    pub fn is_initialised(&self) -> bool {
        self.run.is_some()
    }

    fn initialise(&self, imu: &ImuSample, fix: &GnssFix) -> Running {
        let s = self.params.p0.resolve(&self.noise);
        let (psi0, psi_sigma) = if imu.psi_rad.is_finite() {
            (wrap_angle(imu.psi_rad), s.psi)
        } else {
            // No AHRS heading: start at 0, at least as uncertain as a uniform heading.
            (0.0, s.psi.max(std::f64::consts::PI / 3f64.sqrt()))
        };
        let mut bx = BodyState::zeros();
        bx[body::PSI] = psi0;
        let bvar = [
            s.pos, s.pos, psi_sigma, s.vel, s.vel, s.r, s.acc, s.acc, s.alpha,
        ]
        .map(|sigma| sigma * sigma);
        let hx = HybridState::from_column_slice(&[fix.x_m, fix.y_m, psi0, 0.0, 0.0, 0.0]);
        let hvar = [s.pos, s.pos, psi_sigma, s.vel, s.vel, s.r].map(|sigma| sigma * sigma);
        let mut ring = FixRing::default();
        ring.push(fix.t_s, [0.0, 0.0]); // b_0 = (0, 0)
        Running {
            body: BodyFilter::new(&bx, &BodyState::from_column_slice(&bvar)),
            hybrid: HybridFilter {
                x: hx,
                p: HybridCov::from_diagonal(&HybridState::from_column_slice(&hvar)),
            },
            t_prev_s: imu.t_s,
            a_prev_mps2: [imu.ax_mps2, imu.ay_mps2],
            r_prev_radps: imu.r_radps,
            ring,
            b_m: [0.0, 0.0],
            fix_map_m: [fix.x_m, fix.y_m],
            fix_t_s: fix.t_s,
            psi_at_fix_imu_rad: imu.psi_rad,
            psi_at_fix_est_rad: psi0,
            v_fd_mps: [f64::NAN; 2],
            fd_span_s: f64::NAN,
            // With a gate, initialisation needed two agreeing fixes.
            gate_fix: GateState::verified(),
            gate_pseudo: GateState::default(),
        }
    }
}

/// ψ_ref for the increment from the previous fix to the current one (SPEC §3.2).
fn reference_heading(psi_ref: PsiRef, run: &Running, psi_now_imu: f64) -> f64 {
    let at_prev = if run.psi_at_fix_imu_rad.is_finite() {
        run.psi_at_fix_imu_rad
    } else {
        run.psi_at_fix_est_rad
    };
    match psi_ref {
        PsiRef::ImuAtPreviousFix => at_prev,
        PsiRef::BodyFilterEstimate => run.psi_at_fix_est_rad,
        PsiRef::Midpoint => {
            let now = if psi_now_imu.is_finite() {
                psi_now_imu
            } else {
                run.body.get(body::PSI)
            };
            wrap_angle(at_prev + 0.5 * wrap_angle(now - at_prev))
        }
    }
}

/// Sensor periods that set the gain windows \[s\].
#[derive(Debug, Clone, Copy)]
struct Periods {
    gnss_s: f64,
    imu_s: f64,
}

/// The correlation window of the hybrid twist rows: the GNSS period, or for
/// [`HybridTwistVariance::BodyPosteriorSinceFix`] the time since the latest
/// fix when that is longer.
fn twist_window_s(kind: HybridTwistVariance, gnss_period_s: f64, since_fix_s: f64) -> f64 {
    if kind == HybridTwistVariance::BodyPosteriorSinceFix && since_fix_s > gnss_period_s {
        since_fix_s
    } else {
        gnss_period_s
    }
}

/// The fix gate ([`CascadeParams::gate`]) on a fresh fix, against the
/// predicted hybrid position with R = σ_g²: `(fix to use, reset)`. A
/// rejected fix is dropped (the iteration runs as if none arrived); a reset
/// has already set the hybrid position to the fix.
fn screen_fix(
    p: &CascadeParams,
    nz: &SensorNoise,
    run: &mut Running,
    fresh: Option<GnssFix>,
) -> (Option<GnssFix>, bool) {
    let Some(fix) = fresh else {
        return (None, false);
    };
    let var = nz.gnss_sigma_m * nz.gnss_sigma_m;
    let (z, r) = (Vector2::new(fix.x_m, fix.y_m), Vector2::new(var, var));
    let (h, rows) = (&mut run.hybrid, &[hybrid::XM, hybrid::YM]);
    match gate::screen(
        p.gate.as_ref(),
        &mut run.gate_fix,
        &mut h.x,
        &mut h.p,
        &z,
        rows,
        &r,
        fix.t_s,
    ) {
        GateDecision::Accept => (Some(fix), false),
        GateDecision::Reject => (None, false),
        GateDecision::Reset => (Some(fix), true),
    }
}

/// After a fix-gate reset: the body position is set to b_i (σ_g²) and the
/// forward difference restarts from this fix, so that no v_fd spans the jump.
fn reset_body_frame(nz: &SensorNoise, run: &mut Running, fix_t_s: f64) {
    let var = nz.gnss_sigma_m * nz.gnss_sigma_m;
    run.body.reset_rows(
        &Vector2::from(run.b_m),
        &[body::X_R, body::Y_R],
        &Vector2::new(var, var),
    );
    run.ring = FixRing::default();
    run.ring.push(fix_t_s, run.b_m);
    run.v_fd_mps = [f64::NAN; 2];
    run.fd_span_s = f64::NAN;
}

/// The pseudo-measurement gate ([`CascadeParams::gate`]) on (z_v, var_v)
/// against the predicted body u, v: a rejected pair is dropped (NaN), a
/// reset sets u, v to it (and drops it from the update).
fn screen_pseudo(
    p: &CascadeParams,
    run: &mut Running,
    z_v: &mut [f64; 2],
    var_v: [f64; 2],
    t_s: f64,
) {
    let Some(g) = p.gate.as_ref() else {
        return;
    };
    let (z, r, rows) = (
        Vector2::from(*z_v),
        Vector2::from(var_v),
        &[body::U, body::V],
    );
    let nu = run.body.nis(&z, rows, &r);
    if nu.is_nan() {
        return;
    }
    match run.gate_pseudo.check(g, nu, t_s) {
        GateDecision::Accept => {}
        GateDecision::Reject => *z_v = [f64::NAN; 2],
        GateDecision::Reset => {
            run.body.reset_rows(&z, rows, &r);
            *z_v = [f64::NAN; 2];
        }
    }
}

/// Step 2 of [`iterate`]: a fresh fix into the discrete-time body frame
/// (§3.2) and the forward difference (§3.3); the body frame restarts at
/// the fix after a `reset`.
fn take_fix(
    p: &CascadeParams,
    nz: &SensorNoise,
    run: &mut Running,
    fix: &GnssFix,
    imu_psi_rad: f64,
    reset: bool,
) {
    let psi_ref = reference_heading(p.psi_ref, run, imu_psi_rad);
    let db = pseudo::body_increment(psi_ref, run.fix_map_m, [fix.x_m, fix.y_m]);
    run.b_m = [run.b_m[0] + db[0], run.b_m[1] + db[1]];
    run.ring.push(fix.t_s, run.b_m);
    if let Some((v, span)) = run.ring.forward_difference(p.n) {
        let beta = p.beta.get();
        run.v_fd_mps = [beta * v[0], beta * v[1]];
        run.fd_span_s = span;
    }
    run.fix_map_m = [fix.x_m, fix.y_m];
    run.fix_t_s = fix.t_s;
    run.psi_at_fix_imu_rad = imu_psi_rad;
    if reset {
        reset_body_frame(nz, run, fix.t_s);
    }
}

/// Step 6 of [`iterate`]: the hybrid filter's update from the last fix and
/// the body filter's heading and twist (§3.7, eq 51); `var_gpr` are the
/// variances of the fix, the heading and the yaw rate.
fn hybrid_step(
    p: &CascadeParams,
    periods: Periods,
    run: &mut Running,
    var_v: [f64; 2],
    var_gpr: [f64; 3],
    t_s: f64,
    dt: f64,
) {
    let [var_g, var_psi, var_r] = var_gpr;
    let bf = &run.body;
    let zh = HybridState::from_column_slice(&[
        run.fix_map_m[0],
        run.fix_map_m[1],
        bf.get(body::PSI),
        bf.get(body::U),
        bf.get(body::V),
        bf.get(body::R),
    ]);
    let var_twist = hybrid::twist_variance(
        p.hybrid_twist_variance,
        var_v,
        [
            bf.cov_entry(body::U, body::U),
            bf.cov_entry(body::V, body::V),
        ],
        twist_window_s(p.hybrid_twist_variance, periods.gnss_s, t_s - run.fix_t_s),
        dt,
    );
    let rh =
        HybridState::from_column_slice(&[var_g, var_g, var_psi, var_twist[0], var_twist[1], var_r]);
    run.hybrid.update(&zh, &rh, p.update_path);
}

/// One cascade iteration at IMU sample `imu` (steps 1–6 of the module docs).
fn iterate(
    p: &CascadeParams,
    nz: &SensorNoise,
    periods: Periods,
    run: &mut Running,
    fresh: Option<GnssFix>,
    imu: &ImuSample,
) -> (Estimate, CascadeDiagnostics) {
    let dt = imu.t_s - run.t_prev_s;

    // The body filter's previous velocity estimate anchors the trapezoid (§3.4).
    let v_prev = [run.body.get(body::U), run.body.get(body::V)];
    let p_vel_prev = [
        run.body.cov_entry(body::U, body::U),
        run.body.cov_entry(body::V, body::V),
    ];

    // 1. Predict.
    run.body
        .predict_in_frame(dt, p.body_model, p.body_frame, &p.body_q, p.update_path);
    run.hybrid
        .predict(dt, p.hybrid_model, &p.hybrid_q, p.update_path);
    let (fresh, reset) = screen_fix(p, nz, run, fresh);

    // 2. A fresh fix into the discrete-time body frame (§3.2) and the forward difference (§3.3).
    if let Some(fix) = fresh {
        take_fix(p, nz, run, &fix, imu.psi_rad, reset);
    }

    // 3. Covariance gains (§3.1).
    let age = if fresh.is_some() {
        0.0
    } else {
        imu.t_s - run.fix_t_s
    };
    let g_g = p.gnss_gain.gain(age, periods.gnss_s, fresh.is_some());
    let g_i = p.imu_gain.gain(0.0, periods.imu_s, true);

    // 4. Pseudo-measurements (§3.4–3.5).
    let a_cur = [imu.ax_mps2, imu.ay_mps2];
    let v_tr = pseudo::trapezoid(
        p.trapezoid_frame,
        v_prev,
        run.a_prev_mps2,
        a_cur,
        run.r_prev_radps,
        imu.r_radps,
        dt,
    );
    let mut z_v = [f64::NAN; 2];
    let mut var_v = [f64::NAN; 2];
    for ax in 0..2 {
        let inputs = pseudo::PseudoInputs {
            fresh: fresh.is_some(),
            v_fd_mps: run.v_fd_mps[ax],
            span_s: run.fd_span_s,
            v_tr_mps: v_tr[ax],
            var_tr: pseudo::trapezoid_variance(p_vel_prev[ax], nz.accel_sigma_mps2, dt),
            gnss_sigma_m: nz.gnss_sigma_m,
            gain_gnss: g_g,
        };
        (z_v[ax], var_v[ax]) = pseudo::velocity_pseudo(p.velocity_gain, p.combination, &inputs);
    }
    screen_pseudo(p, run, &mut z_v, var_v, imu.t_s);

    // 5. Body filter update (§3.6).
    // After a reset the fix has already set the positions: not used twice.
    let var_g = if reset {
        f64::INFINITY
    } else {
        nz.gnss_sigma_m * nz.gnss_sigma_m * g_g
    };
    let var_psi = nz.heading_sigma_rad * nz.heading_sigma_rad * g_i;
    let var_r = nz.gyro_sigma_radps * nz.gyro_sigma_radps * g_i;
    let var_a = nz.accel_sigma_mps2 * nz.accel_sigma_mps2 * g_i;
    let zb = BodyMeas::from_column_slice(&[
        run.b_m[0],
        run.b_m[1],
        imu.psi_rad,
        z_v[0],
        z_v[1],
        imu.r_radps,
        imu.ax_mps2,
        imu.ay_mps2,
    ]);
    let rb = BodyMeas::from_column_slice(&[
        var_g, var_g, var_psi, var_v[0], var_v[1], var_r, var_a, var_a,
    ]);
    run.body.update(&zb, &rb, p.update_path);

    // 6. Hybrid filter update (§3.7, eq 51).
    hybrid_step(p, periods, run, var_v, [var_g, var_psi, var_r], imu.t_s, dt);

    if fresh.is_some() {
        run.psi_at_fix_est_rad = run.body.get(body::PSI);
    }
    run.t_prev_s = imu.t_s;
    run.a_prev_mps2 = a_cur;
    run.r_prev_radps = imu.r_radps;

    let diag = CascadeDiagnostics {
        v_fd_mps: run.v_fd_mps,
        v_tr_mps: v_tr,
        z_v_mps: z_v,
        // The combined variance of the surge axis (the two axes differ only
        // under the inverse-variance rule).
        var_v: var_v[0],
        gain_gnss: g_g,
        gain_imu: g_i,
        body_pos_m: run.b_m,
        body_state: [0.0; 9],
        body_var: [0.0; 9],
    };
    output(imu.t_s, run, fresh.is_some(), diag)
}

/// The filters' state as an estimate (SPEC §3.9): map position from the
/// hybrid filter, everything else from the body filter; and `diag` completed
/// with the body filter's state.
fn output(
    t_s: f64,
    run: &Running,
    fresh_gnss: bool,
    mut diag: CascadeDiagnostics,
) -> (Estimate, CascadeDiagnostics) {
    let b = &run.body;
    let (hx, hp) = (&run.hybrid.x, &run.hybrid.p);
    for i in 0..9 {
        diag.body_state[i] = b.get(i);
        diag.body_var[i] = b.cov_entry(i, i);
    }
    let (u, v) = (body::U, body::V);
    let e = Estimate {
        t_s,
        x_m: hx[hybrid::XM],
        y_m: hx[hybrid::YM],
        psi_rad: b.get(body::PSI),
        u_mps: b.get(u),
        v_mps: b.get(v),
        r_radps: b.get(body::R),
        ax_mps2: b.get(body::AX),
        ay_mps2: b.get(body::AY),
        pos_cov: [[hp[(0, 0)], hp[(0, 1)]], [hp[(1, 0)], hp[(1, 1)]]],
        vel_cov: [
            [b.cov_entry(u, u), b.cov_entry(u, v)],
            [b.cov_entry(v, u), b.cov_entry(v, v)],
        ],
        psi_var: b.cov_entry(body::PSI, body::PSI),
        r_var: b.cov_entry(body::R, body::R),
        fresh_gnss,
    };
    (e, diag)
}

impl Estimator for Cascade {
    fn name(&self) -> &str {
        "cascade"
    }

    /// Holds the fix for the next iteration. Ignored: non-finite fixes, and
    /// fixes not later than the latest accepted one (out of sequence).
    fn on_gnss(&mut self, fix: &GnssFix) {
        if !(fix.t_s.is_finite() && fix.x_m.is_finite() && fix.y_m.is_finite()) {
            return;
        }
        if fix.t_s <= self.last_fix_t_s {
            return;
        }
        self.last_fix_t_s = fix.t_s;
        // Only the latest fix is used (SPEC §3: "the latest sample of every sensor").
        self.pending = Some(*fix);
    }

    /// One iteration. `None` before initialisation, for invalid parameters, for
    /// a sample whose time is not finite or not later than the previous
    /// iteration's, and (under [`IterationRate::Gnss`]) for samples without a
    /// fresh fix.
    fn on_imu(&mut self, imu: &ImuSample) -> Option<Estimate> {
        if !imu.t_s.is_finite() {
            return None;
        }
        match &self.run {
            None => {
                let fix = self.pending.filter(|f| f.t_s <= imu.t_s)?;
                self.pending = None;
                if let Some(g) = self.params.gate.as_ref() {
                    // Gated: initialise only on a fix that agrees with the one before.
                    let prev = self.init_candidate.replace(fix);
                    let (s, v0) = (self.noise.gnss_sigma_m, self.params.p0.velocity_sigma_mps);
                    if !prev.is_some_and(|p| gate::fixes_agree(g, &p, &fix, s, v0)) {
                        return None;
                    }
                }
                let run = self.initialise(imu, &fix);
                let g_g = self.params.gnss_gain.gain(0.0, self.gnss_period_s, true);
                let g_i = self.params.imu_gain.gain(0.0, self.imu_period_s, true);
                // No pseudo-measurement yet; `output` fills the body filter's part.
                let diag = CascadeDiagnostics {
                    gain_gnss: g_g,
                    gain_imu: g_i,
                    body_pos_m: run.b_m,
                    ..CascadeDiagnostics::nan()
                };
                let (est, diag) = output(imu.t_s, &run, true, diag);
                self.run = Some(run);
                self.diag = Some(diag);
                Some(est)
            }
            Some(run) => {
                if imu.t_s <= run.t_prev_s {
                    return None;
                }
                if self.params.rate == IterationRate::Gnss && self.pending.is_none() {
                    return None;
                }
                let fresh = self.pending.take();
                let periods = Periods {
                    gnss_s: self.gnss_period_s,
                    imu_s: self.imu_period_s,
                };
                let run = self.run.as_mut()?;
                let (est, diag) = iterate(&self.params, &self.noise, periods, run, fresh, imu);
                self.diag = Some(diag);
                Some(est)
            }
        }
    }

    fn diagnostics(&self) -> Option<&CascadeDiagnostics> {
        self.diag.as_ref()
    }
}

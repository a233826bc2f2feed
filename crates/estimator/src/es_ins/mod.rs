//! `es-ins`: a loosely coupled error-state INS/GNSS filter for real robots —
//! what KF-GINS, PX4 EKF2 and MATLAB's `insfilterNonholonomic` do, scored on
//! the plane like every other vdbench estimator.
//!
//! # Model
//!
//! Nominal state: map-frame (ENU) position (east, north), velocity (east,
//! north, up), body → map attitude as a unit quaternion, accelerometer and
//! gyro biases in body axes. Error state (14): δp (2), δv (3), δθ (3, the
//! attitude error in the map frame: R = (I + [δθ]×) R̂), δb_a (3), δb_g (3).
//! Height is not a state: the GNSS fixes are planar here, and no output needs it.
//!
//! The IMU is the control input, held over each interval (zero-order hold,
//! like `ins-ekf`); [`nav::propagate`] gives the strapdown step and the
//! error-state F and Q. Gravity is removed in the map frame (R a − g), so a
//! grade or a tilted mount leaks nothing into the horizontal channels once
//! the attitude is right.
//!
//! * **3D attitude** when the stream carries the unlevelled 3D reading
//!   ([`vdbench_types::Imu3d`], real logs). On planar streams (the simulator:
//!   no a_z, g_x, g_y) the filter runs **level**: f = (a_x, a_y, g),
//!   ω = (0, 0, r), and the states a planar stream cannot see (v_up, roll,
//!   pitch, b_az, b_gx, b_gy) are clamped (their covariance rows zeroed, so
//!   they take neither noise nor corrections). It is then the 5-state
//!   `ins-ekf` plus three bias states, and sweeps like it.
//! * **GNSS position** (σ per fix when the fix has one, else
//!   `SensorNoise::gnss_sigma_m`) with the shared χ² innovation gate
//!   ([`crate::gate`], `gate = { chi2, reset_after_s, min_rejections }`):
//!   after `reset_after_s` without an accepted fix and `min_rejections`
//!   rejections in a row ([`crate::gate::ResetClock::SinceLastAccept`]),
//!   the position is reset to the fix (PX4 EKF2). **GNSS velocity** when
//!   the fix has one.
//! * **NHC** (wheeled): body lateral and vertical velocity 0 ± σ, every
//!   `constraint_interval_s`. Without NHC a weak v_up ≈ 0 row at each fix
//!   bounds the vertical channel (nothing else observes it).
//! * **ZUPT** (wheeled): when the specific force is steady and the rates
//!   small (moving statistics over `zupt_window_s`) *and* the speed is
//!   low — the receiver's velocity when the fix has one, else the filter's
//!   own GNSS-corrected speed — v = 0 ± σ and ω_m = b_g (a zero-rate
//!   update, σ = the gyro's per-sample σ).
//! * **Heading**: the first finite ψ of the stream initialises it; later ψ
//!   are fused per [`HeadingUpdates`].
//!
//! # Initialisation
//!
//! At the first IMU sample at or after the first fix: position = that fix;
//! velocity = its receiver velocity; else on planar streams 0 with
//! `init_vel_sigma_mps`, on 3D streams (real logs, which may start in
//! motion) the velocity of a line through the first three fixes (an outlier
//! among them is dropped and the start waits for another);
//! heading = the sample's ψ (the front end's AHRS, or its gyro heading
//! seeded from the GNSS course — for an in-motion start that is the GNSS
//! course), else the course of the receiver velocity above 1 m/s, else
//! unknown (`unknown_heading_sigma_rad`, NHC held off until σ_ψ < 15°).
//! Roll and pitch (3D): the rotation that takes the sample's 3D specific
//! force onto the front end's levelled (a_x, a_y) — its levelling, static
//! or in motion — with `init_tilt_sigma_rad`; the gyro bias about the
//! levelled up axis is the front end's (the 3D rate minus its de-biased r),
//! the rest 0 with `gyro_bias_init_sigma_radps`.
//!
//! Allocation free per iteration: static 14-state matrices, scalar Joseph
//! updates in O(N²) (the shared core's [`crate::kalman::update_error_row`],
//! through [`nav::scalar_update`]), a fixed-capacity fix buffer.

pub mod nav;
mod params;

pub use params::{Attitude, EsInsParams, HeadingUpdates, ImuNoise, ES_INS_GATE};

use nalgebra::{Matrix3, SMatrix, UnitQuaternion, Vector2, Vector3};
use vdbench_types::portable;
use vdbench_types::wrap_angle;

use crate::gate::{GateDecision, GateState};
use crate::ins_ekf::body_velocity_and_cov;
use crate::pending::{buffer_fix, take_start_fix, PENDING_CAPACITY};
use crate::{Estimate, Estimator, GnssFix, ImuSample, SensorNoise};
use nav::{Control, Cov, ErrVec, NoiseVars, Nominal, BA, BG, MOUNT, N, P, TH, V};

/// NHC is held off while the heading σ exceeds this [rad] (its rows are
/// linearised in the heading).
const NHC_MAX_HEADING_SIGMA_RAD: f64 = 0.26;
/// Initial σ of the residual mount yaw and pitch \[rad\]: what the replay
/// front end's alignment and levelling leave in the 3D stream (it turns the
/// stream by the α at completion and leaves the refinement to these
/// states; a levelling on a sloped parking spot leaves the slope in the
/// pitch). Measured on the development drive (ESTIMATORS.md): 0.25 rad,
/// the completion σ, gains 0.006 m/s of velocity RMSE on the drive but lets
/// some seeds of its in-motion 10 Hz cut diverge; 0.05 does not.
const MOUNT_INIT_SIGMA_RAD: f64 = 0.05;
/// A heading σ above this means "unknown": a later first finite ψ of a 3D
/// stream initialises the yaw \[rad\].
const UNKNOWN_HEADING_SIGMA_RAD: f64 = 0.5;
/// Fixes a 3D stream without receiver velocity starts from: the velocity
/// of a line through them (three, so that one outlier shows).
const START_FIXES: usize = 3;
/// Shortest time spanned by the fixes a 3D stream's starting velocity is
/// taken from \[s\].
const MIN_START_BASELINE_S: f64 = 0.5;
/// A fix whose innovation exceeds this χ² (2 dof, 99 %) ends a stop.
const STOP_BREAK_CHI2: f64 = 9.21;

/// The moving statistics of the stillness detector (exponential, so any
/// IMU rate and no buffer).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Stillness {
    f_mean: Vector3<f64>,
    /// Short-term mean (a fifth of the window), for the change test.
    f_fast: Vector3<f64>,
    f_var: f64,
    w_mean: f64,
    /// Time the statistics have run \[s\].
    age_s: f64,
    /// The short-term mean when the current stop began.
    f_ref: Option<Vector3<f64>>,
    /// When the current stop began \[s\].
    stop_start_t_s: f64,
}

impl Stillness {
    fn new(f: Vector3<f64>) -> Self {
        Self {
            f_mean: f,
            f_fast: f,
            f_var: 0.0,
            w_mean: 0.0,
            age_s: 0.0,
            f_ref: None,
            stop_start_t_s: f64::NAN,
        }
    }

    /// Adds one sample (specific force, bias-corrected rate magnitude) of `dt_s`.
    fn push(&mut self, f: &Vector3<f64>, w_norm: f64, dt_s: f64, tau_s: f64) {
        let a = 1.0 - portable::exp(-dt_s / tau_s);
        let d = f - self.f_mean;
        self.f_mean += d * a;
        self.f_var = (1.0 - a) * (self.f_var + a * d.norm_squared());
        let a_fast = 1.0 - portable::exp(-5.0 * dt_s / tau_s);
        self.f_fast += (f - self.f_fast) * a_fast;
        self.w_mean += a * (w_norm - self.w_mean);
        self.age_s += dt_s;
    }
}

/// The running filter.
#[derive(Debug, Clone, PartialEq)]
struct Running {
    x: Nominal,
    p: Cov,
    t_s: f64,
    u: Control,
    /// Whether this stream is mechanised in 3D (else level).
    three_d: bool,
    active: [bool; N],
    last_constraint_t_s: f64,
    still: Stillness,
    /// Latest receiver speed and its time (for the stillness test).
    gnss_speed: (f64, f64),
    /// The GNSS gate's memory (its clock starts at the first fix).
    gate: GateState,
    /// The noise of this stream's mechanisation (level: no a_z, g_x, g_y noise).
    nv: NoiseVars,
    /// Whether the white noise is measured from the samples (density mode).
    measure_noise: bool,
    /// The density-based per-sample variances: the floor of the measured ones.
    nv_floor: NoiseVars,
}

/// `es-ins` (module docs give the model).
#[derive(Debug, Clone, PartialEq)]
pub struct EsIns {
    params: EsInsParams,
    noise: SensorNoise,
    nv: NoiseVars,
    running: Option<Box<Running>>,
    pending: Vec<GnssFix>,
    /// The first fixes of a 3D stream without receiver velocity, held until
    /// [`START_FIXES`] of them give the starting velocity.
    early: [GnssFix; START_FIXES],
    /// Fixes held in `early`.
    early_len: usize,
    /// That starting velocity's variance per axis [m²/s²] (NaN: none).
    first_fix_vel_var: f64,
}

impl EsIns {
    /// Builds the filter for sensors described by `noise`, or returns the
    /// first invalid parameter (never an inert filter).
    pub fn new(params: EsInsParams, noise: SensorNoise) -> Result<Self, crate::ParamError> {
        params.validate()?;
        noise.validate()?;
        Ok(Self::from_checked(params, noise))
    }

    /// [`EsIns::new`] for parameters and noise already checked by
    /// [`crate::EstimatorConfig::check`], so a configuration is validated
    /// once on its way to the filter, not again per build.
    pub(crate) fn from_checked(params: EsInsParams, noise: SensorNoise) -> Self {
        let a = portable::sq(noise.accel_sigma_mps2);
        let g = portable::sq(noise.gyro_sigma_radps);
        let nv = NoiseVars {
            accel_var: Vector3::new(a, a, a),
            gyro_var: Vector3::new(g, g, g),
            accel_bias_rw_var_per_s: portable::sq(params.accel_bias_rw_mps2_per_sqrt_s),
            gyro_bias_rw_var_per_s: portable::sq(params.gyro_bias_rw_radps_per_sqrt_s),
        };
        Self {
            params,
            noise,
            nv,
            running: None,
            pending: Vec::with_capacity(PENDING_CAPACITY),
            early: [GnssFix {
                t_s: f64::NAN,
                x_m: 0.0,
                y_m: 0.0,
                vel_enu_mps: None,
                sigma_m: None,
            }; START_FIXES],
            early_len: 0,
            first_fix_vel_var: f64::NAN,
        }
    }

    /// GNSS fixes the gate rejected so far (those that reset included).
    pub fn rejected_fixes(&self) -> usize {
        self.running.as_ref().map_or(0, |r| {
            usize::try_from(r.gate.rejected() + r.gate.resets()).unwrap_or(usize::MAX)
        })
    }

    /// Position resets after sustained rejection so far.
    pub fn position_resets(&self) -> usize {
        self.running.as_ref().map_or(0, |r| {
            usize::try_from(r.gate.resets()).unwrap_or(usize::MAX)
        })
    }

    /// The current nominal roll and pitch [rad] (None before initialisation).
    pub fn roll_pitch_rad(&self) -> Option<(f64, f64)> {
        self.running.as_ref().map(|r| {
            let (roll, pitch, _) = r.x.q.euler_angles();
            (roll, pitch)
        })
    }

    /// The current nominal biases (accelerometer [m/s²], gyro [rad/s]).
    pub fn biases(&self) -> Option<([f64; 3], [f64; 3])> {
        self.running
            .as_ref()
            .map(|r| (r.x.ba_mps2.into(), r.x.bg_radps.into()))
    }

    /// The white noise of a stream's mechanisation ([`ImuNoise`]); a level
    /// one has no a_z, g_x, g_y (their variance is 0).
    fn stream_noise(&self, three_d: bool) -> NoiseVars {
        let pr = &self.params;
        let density = self.density_mode(three_d);
        let mut nv = self.nv;
        if density {
            let rate = self.noise.imu_rate_hz;
            let a = portable::sq(pr.accel_noise_density_mps2_per_sqrt_hz) * rate;
            let g = portable::sq(pr.gyro_noise_density_radps_per_sqrt_hz) * rate;
            nv.accel_var = Vector3::new(a, a, a);
            nv.gyro_var = Vector3::new(g, g, g);
        }
        if !three_d {
            nv.accel_var[2] = 0.0;
            nv.gyro_var[0] = 0.0;
            nv.gyro_var[1] = 0.0;
        }
        nv
    }

    fn density_mode(&self, three_d: bool) -> bool {
        match self.params.imu_noise {
            ImuNoise::Auto => three_d,
            ImuNoise::Sensor => false,
            ImuNoise::Density => true,
        }
    }

    fn three_d_for(&self, imu: &ImuSample) -> bool {
        self.params.attitude == Attitude::ThreeD && imu.imu3d.is_some()
    }

    /// The control input of a sample in this stream's mechanisation.
    fn control_of(&self, imu: &ImuSample, three_d: bool) -> Option<Control> {
        if three_d {
            let m = imu.imu3d?;
            let u = Control {
                f_mps2: Vector3::from(m.f_mps2),
                w_radps: Vector3::from(m.w_radps),
            };
            (u.f_mps2
                .iter()
                .chain(u.w_radps.iter())
                .all(|v| v.is_finite()))
            .then_some(u)
        } else {
            let ok = imu.ax_mps2.is_finite() && imu.ay_mps2.is_finite() && imu.r_radps.is_finite();
            ok.then(|| Control {
                f_mps2: Vector3::new(imu.ax_mps2, imu.ay_mps2, self.params.gravity_mps2),
                w_radps: Vector3::new(0.0, 0.0, imu.r_radps),
            })
        }
    }

    /// The fix to start from: `fix` itself when it has a velocity or the
    /// stream is planar; else, on a 3D stream (a real log, which may start
    /// in motion), None until [`START_FIXES`] fixes spanning at least
    /// [`MIN_START_BASELINE_S`] lie on a line within 4σ; the last then
    /// carries the line's velocity (its σ² per axis, σ²/Σ(t − t̄)², goes
    /// with it in `first_fix_vel_var`).
    fn velocity_from_fixes(&mut self, imu: &ImuSample, fix: GnssFix) -> Option<GnssFix> {
        let has_vel = fix
            .vel_enu_mps
            .is_some_and(|v| v.iter().all(|c| c.is_finite()));
        if has_vel || !self.three_d_for(imu) {
            return Some(fix);
        }
        let sigma = |f: &GnssFix| {
            f.sigma_m
                .filter(|s| s.is_finite() && *s > 0.0)
                .unwrap_or(self.noise.gnss_sigma_m)
        };
        if self.early_len == START_FIXES {
            self.early.copy_within(1.., 0);
            self.early_len -= 1;
        }
        self.early[self.early_len] = fix;
        self.early_len += 1;
        let w = &self.early[..self.early_len];
        if self.early_len < START_FIXES || w[w.len() - 1].t_s - w[0].t_s < MIN_START_BASELINE_S {
            return None;
        }
        // A line through the first fixes; one that disagrees with it by more
        // than 4σ (an outlier) is dropped and the start waits for another.
        let n = w.len() as f64;
        let tm = w.iter().map(|f| f.t_s).sum::<f64>() / n;
        let stt: f64 = w.iter().map(|f| portable::sq(f.t_s - tm)).sum();
        let line = |g: fn(&GnssFix) -> f64| {
            let m = w.iter().map(g).sum::<f64>() / n;
            (
                m,
                w.iter().map(|f| (f.t_s - tm) * (g(f) - m)).sum::<f64>() / stt,
            )
        };
        let (lx, ly) = (line(|f| f.x_m), line(|f| f.y_m));
        let worst = w
            .iter()
            .enumerate()
            .map(|(k, f)| {
                let dx = f.x_m - lx.0 - lx.1 * (f.t_s - tm);
                let dy = f.y_m - ly.0 - ly.1 * (f.t_s - tm);
                (k, portable::hypot(dx, dy) / sigma(f))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((k, _)) = worst.filter(|&(_, z)| z > 4.0) {
            self.early.copy_within(k + 1.., k);
            self.early_len -= 1;
            return None;
        }
        let var = w.iter().map(|f| portable::sq(sigma(f))).fold(0.0, f64::max);
        self.first_fix_vel_var = var / stt;
        Some(GnssFix {
            vel_enu_mps: Some([lx.1, ly.1]),
            ..fix
        })
    }

    fn initialise(&self, imu: &ImuSample, fix: &GnssFix) -> Option<Box<Running>> {
        let pr = &self.params;
        let three_d = self.three_d_for(imu);
        let u = self.control_of(imu, three_d)?;
        let mut active = [true; N];
        if !three_d {
            for i in [V + 2, TH, TH + 1, BA + 2, BG, BG + 1] {
                active[i] = false;
            }
        }
        if !pr.bias_states {
            for a in active.iter_mut().skip(BA).take(6) {
                *a = false;
            }
        }
        // The residual mount is seen only through the NHC of a 3D stream.
        if !(three_d && pr.nhc) {
            active[MOUNT] = false;
            active[MOUNT + 1] = false;
        }
        let gnss_sigma = fix.sigma_m.filter(|s| s.is_finite() && *s > 0.0);
        let gnss_var = portable::sq(gnss_sigma.unwrap_or(self.noise.gnss_sigma_m));
        let mut p = Cov::zeros();
        p[(P, P)] = gnss_var;
        p[(P + 1, P + 1)] = gnss_var;
        let mut v = Vector3::zeros();
        let fix_vel = fix.vel_enu_mps.filter(|v| v.iter().all(|c| c.is_finite()));
        let vv = match fix_vel {
            Some(fv) => {
                v = Vector3::new(fv[0], fv[1], 0.0);
                if self.first_fix_vel_var.is_finite() {
                    self.first_fix_vel_var
                } else {
                    portable::sq(pr.gnss_vel_sigma_mps)
                }
            }
            None => portable::sq(pr.init_vel_sigma_mps),
        };
        for i in 0..3 {
            p[(V + i, V + i)] = vv;
        }
        let (psi, psi_var) = if imu.psi_rad.is_finite() {
            (
                wrap_angle(imu.psi_rad),
                portable::sq(self.noise.heading_sigma_rad),
            )
        } else if let Some(fv) = fix_vel
            .filter(|v| portable::hypot(v[0], v[1]) > 1.0 && !self.first_fix_vel_var.is_finite())
        {
            (
                portable::atan2(fv[1], fv[0]),
                portable::sq(0.1 / portable::hypot(fv[0], fv[1])) + 0.01,
            )
        } else {
            (0.0, portable::sq(pr.unknown_heading_sigma_rad))
        };
        p[(TH + 2, TH + 2)] = psi_var;
        let (tilt, bg) = if three_d {
            p[(TH, TH)] = portable::sq(pr.init_tilt_sigma_rad);
            p[(TH + 1, TH + 1)] = portable::sq(pr.init_tilt_sigma_rad);
            initial_tilt_and_gyro_bias(imu, &u)
        } else {
            (UnitQuaternion::identity(), Vector3::zeros())
        };
        for i in 0..3 {
            p[(BA + i, BA + i)] = portable::sq(pr.accel_bias_init_sigma_mps2);
            p[(BG + i, BG + i)] = portable::sq(pr.gyro_bias_init_sigma_radps);
        }
        for i in 0..2 {
            p[(MOUNT + i, MOUNT + i)] = portable::sq(MOUNT_INIT_SIGMA_RAD);
        }
        nav::apply_mask(&mut p, &active);
        let x = Nominal {
            p_m: Vector2::new(fix.x_m, fix.y_m),
            v_mps: v,
            q: UnitQuaternion::from_euler_angles(0.0, 0.0, psi) * tilt,
            ba_mps2: Vector3::zeros(),
            bg_radps: bg,
            mount_rad: Vector2::zeros(),
        };
        Some(Box::new(Running {
            x,
            p,
            t_s: imu.t_s,
            u,
            three_d,
            active,
            last_constraint_t_s: imu.t_s,
            still: Stillness::new(u.f_mps2),
            gnss_speed: fix_vel.map_or((f64::NAN, f64::NAN), |fv| {
                (portable::hypot(fv[0], fv[1]), fix.t_s)
            }),
            gate: GateState::accepted_at(fix.t_s),
            nv: self.stream_noise(three_d),
            measure_noise: self.density_mode(three_d),
            nv_floor: self.stream_noise(three_d),
        }))
    }

    /// Predicts to `t_s` with the held control (no-op for t ≤ the state's time).
    fn predict_to(&self, run: &mut Running, t_s: f64) {
        let dt = t_s - run.t_s;
        if dt.is_nan() || dt <= 0.0 {
            return;
        }
        let (xp, f, q) = nav::propagate(&run.x, &run.u, dt, self.params.gravity_mps2, &run.nv);
        run.x = xp;
        run.p = f * run.p * f.transpose() + q;
        nav::apply_mask(&mut run.p, &run.active);
        nav::symmetrise(&mut run.p);
        run.t_s = t_s;
        if !run.three_d {
            // Level: nothing the planar stream cannot see may drift.
            run.x.v_mps[2] = 0.0;
        }
    }

    /// The GNSS update of one fix (gate, reset, position, velocity, v_up).
    fn update_gnss(&mut self, run: &mut Running, fix: &GnssFix) {
        let pr = &self.params;
        let sigma = fix
            .sigma_m
            .filter(|s| s.is_finite() && *s > 0.0)
            .unwrap_or(self.noise.gnss_sigma_m);
        let r = sigma * sigma;
        let y = Vector2::new(fix.x_m - run.x.p_m[0], fix.y_m - run.x.p_m[1]);
        let s = nalgebra::Matrix2::new(
            run.p[(P, P)] + r,
            run.p[(P, P + 1)],
            run.p[(P + 1, P)],
            run.p[(P + 1, P + 1)] + r,
        );
        let nis = s
            .try_inverse()
            .map_or(f64::INFINITY, |si| (y.transpose() * si * y)[0]);
        if nis > STOP_BREAK_CHI2 {
            // The fixes disagree with a stop: the stillness test starts over,
            // and a stop in progress ends with the velocity σ the innovation
            // implies (the distance moved since the stop began, per second).
            run.still.age_s = 0.0;
            if run.still.f_ref.take().is_some() {
                let dt = (fix.t_s - run.still.stop_start_t_s).max(1.0);
                let v_var = portable::sq(y.norm() / dt).max(portable::sq(pr.zupt_max_speed_mps));
                for i in 0..2 {
                    run.p[(V + i, V + i)] += v_var;
                }
            }
        }
        // The gate trusts the linearised innovation covariance, which a
        // filter whose heading is still unknown does not have (its errors
        // grow with the heading error, not as P says): open until σ_ψ is
        // below the NHC's limit.
        let heading_known = run.p[(TH + 2, TH + 2)] < portable::sq(NHC_MAX_HEADING_SIGMA_RAD);
        // The previous accept: the Δt of a reset's velocity variance.
        let last_accept_t_s = run.gate.last_accept_s().unwrap_or(fix.t_s);
        let decision = if heading_known && !nis.is_nan() {
            run.gate.check(&pr.gate, nis, fix.t_s)
        } else {
            run.gate.accept(fix.t_s);
            GateDecision::Accept
        };
        if decision != GateDecision::Accept {
            if decision == GateDecision::Reset {
                // Reset (PX4 EKF2): position to the fix with covariance R and
                // no correlations; the horizontal velocity's variance is raised
                // to what the innovation implies (the error accumulated since
                // the last accepted fix: |y| / Δt), so the next fixes can
                // correct the velocity that carried the filter away.
                let dt = (fix.t_s - last_accept_t_s).max(1e-3);
                let v_var = portable::sq(y.norm() / dt).max(portable::sq(pr.init_vel_sigma_mps));
                run.x.p_m = Vector2::new(fix.x_m, fix.y_m);
                for i in 0..2 {
                    for j in 0..N {
                        run.p[(P + i, j)] = 0.0;
                        run.p[(j, P + i)] = 0.0;
                    }
                    run.p[(P + i, P + i)] = r;
                    if run.p[(V + i, V + i)] < v_var {
                        for j in 0..N {
                            run.p[(V + i, j)] = 0.0;
                            run.p[(j, V + i)] = 0.0;
                        }
                        run.p[(V + i, V + i)] = v_var;
                    }
                }
                nav::apply_mask(&mut run.p, &run.active);
            }
            return;
        }
        let mut dx = ErrVec::zeros();
        for i in 0..2 {
            let h = unit(P + i);
            nav::scalar_update(&mut run.p, &mut dx, &h, y[i], r);
        }
        if let Some(fv) = fix.vel_enu_mps.filter(|v| v.iter().all(|c| c.is_finite())) {
            let rv = portable::sq(pr.gnss_vel_sigma_mps);
            let yv = Vector2::new(fv[0] - run.x.v_mps[0], fv[1] - run.x.v_mps[1]);
            let sv = nalgebra::Matrix2::new(
                run.p[(V, V)] + rv,
                run.p[(V, V + 1)],
                run.p[(V + 1, V)],
                run.p[(V + 1, V + 1)] + rv,
            );
            let nis_v = sv
                .try_inverse()
                .map_or(f64::INFINITY, |si| (yv.transpose() * si * yv)[0]);
            if nis_v <= pr.gate.chi2 {
                for i in 0..2 {
                    nav::scalar_update(&mut run.p, &mut dx, &unit(V + i), yv[i], rv);
                }
            }
            run.gnss_speed = (portable::hypot(fv[0], fv[1]), fix.t_s);
        }
        if !pr.nhc && run.active[V + 2] {
            let y = -run.x.v_mps[2];
            nav::scalar_update(
                &mut run.p,
                &mut dx,
                &unit(V + 2),
                y,
                portable::sq(pr.vertical_vel_sigma_mps),
            );
        }
        self.finish_update(run, &mut dx);
    }

    fn finish_update(&self, run: &mut Running, dx: &mut ErrVec) {
        nav::inject(&mut run.x, dx);
        nav::symmetrise(&mut run.p);
    }

    /// A 3D stream whose ψ arrives after the start (the front end seeds it
    /// once the heading is known): the first finite ψ sets the yaw while the
    /// filter's own heading is still unknown, as it would have at the start.
    fn reinitialise_heading(&self, run: &mut Running, psi_rad: f64) {
        let d = wrap_angle(psi_rad - nav::yaw_of(&run.x.q));
        run.x.q = UnitQuaternion::from_euler_angles(0.0, 0.0, d) * run.x.q;
        for j in 0..N {
            run.p[(TH + 2, j)] = 0.0;
            run.p[(j, TH + 2)] = 0.0;
        }
        run.p[(TH + 2, TH + 2)] = portable::sq(self.noise.heading_sigma_rad);
    }

    /// NHC and ZUPT at the constraint interval; the heading row per sample.
    fn update_constraints(&self, run: &mut Running, imu: &ImuSample) {
        let pr = &self.params;
        let mut dx = ErrVec::zeros();
        let mut any = false;
        let fuse_heading = match pr.heading_updates {
            HeadingUpdates::Auto => !run.three_d,
            HeadingUpdates::Always => true,
            HeadingUpdates::Never => false,
        };
        if fuse_heading && imu.psi_rad.is_finite() {
            let hj = nav::yaw_jacobian(&run.x.q);
            let mut h = ErrVec::zeros();
            for i in 0..3 {
                h[TH + i] = hj[i];
            }
            let y = wrap_angle(imu.psi_rad - nav::yaw_of(&run.x.q));
            any |= nav::scalar_update(
                &mut run.p,
                &mut dx,
                &h,
                y,
                portable::sq(self.noise.heading_sigma_rad),
            );
        }
        let due = run.t_s - run.last_constraint_t_s >= pr.constraint_interval_s - 1e-9;
        if due && (pr.nhc || pr.zupt) {
            run.last_constraint_t_s = run.t_s;
            let r = run.x.q.to_rotation_matrix().into_inner();
            if pr.zupt && self.is_still(run) {
                if run.still.f_ref.is_none() {
                    run.still.f_ref = Some(run.still.f_fast);
                    run.still.stop_start_t_s = run.t_s;
                }
                any |= zero_velocity(
                    run,
                    &mut dx,
                    portable::sq(pr.zupt_sigma_mps),
                    run.nv.gyro_var[2],
                );
            } else {
                if run.still.f_ref.take().is_some() {
                    // A stop ended: the ZUPTs left the velocity σ near 0;
                    // give it back the stop's own speed bound, so that the
                    // next fixes and the IMU (not a re-triggered stop) carry it.
                    run.still.age_s = 0.0;
                    for i in 0..2 {
                        run.p[(V + i, V + i)] += portable::sq(pr.zupt_max_speed_mps);
                    }
                }
                if pr.nhc && run.p[(TH + 2, TH + 2)] < portable::sq(NHC_MAX_HEADING_SIGMA_RAD) {
                    any |= nhc(run, &r, &mut dx, portable::sq(pr.nhc_sigma_mps));
                }
            }
        }
        if any {
            self.finish_update(run, &mut dx);
        }
    }

    fn is_still(&self, run: &Running) -> bool {
        let pr = &self.params;
        let st = &run.still;
        if st.age_s < pr.zupt_window_s {
            return false;
        }
        // The speed: the receiver's when recent; else the filter's plus its
        // 1σ, so that an uncertain filter (at the start, after an ended stop
        // or a reset) never declares a stop on the IMU alone.
        let sd = run.p[(V, V)].max(run.p[(V + 1, V + 1)]).sqrt();
        let speed = if run.t_s - run.gnss_speed.1 <= 1.5 {
            run.gnss_speed.0
        } else {
            run.x.v_mps.xy().norm() + sd
        };
        let unchanged = st
            .f_ref
            .is_none_or(|f0| (st.f_fast - f0).norm() <= pr.zupt_max_accel_std_mps2);
        st.f_var.sqrt() <= pr.zupt_max_accel_std_mps2
            && unchanged
            && st.w_mean <= pr.zupt_max_gyro_radps
            && speed <= pr.zupt_max_speed_mps
    }

    fn estimate(&self, run: &Running, fresh_gnss: bool) -> Estimate {
        let x = &run.x;
        let p = &run.p;
        // The vehicle's heading: the body's plus the residual mount yaw (0,
        // and not a state, unless the NHC of a 3D stream estimates it).
        let psi = match x.mount_rad[0] {
            0.0 => nav::yaw_of(&x.q),
            m => wrap_angle(nav::yaw_of(&x.q) + m),
        };
        let hj = nav::yaw_jacobian(&x.q);
        let mut j = SMatrix::<f64, 3, N>::zeros();
        j[(0, V)] = 1.0;
        j[(1, V + 1)] = 1.0;
        for i in 0..3 {
            j[(2, TH + i)] = hj[i];
        }
        j[(2, MOUNT)] = 1.0;
        let cov3: Matrix3<f64> = j * p * j.transpose();
        let (nu, vel_cov) = body_velocity_and_cov([x.v_mps[0], x.v_mps[1]], psi, &cov3);
        let r = x.q.to_rotation_matrix().into_inner();
        let w_map = r * (run.u.w_radps - x.bg_radps);
        let a_map =
            r * (run.u.f_mps2 - x.ba_mps2) - Vector3::new(0.0, 0.0, self.params.gravity_mps2);
        let a_body = vdbench_types::body_from_map(psi, [a_map[0], a_map[1]]);
        let rz = r.row(2).transpose();
        let pbg = p.fixed_view::<3, 3>(BG, BG);
        let pos_sym = 0.5 * (p[(P, P + 1)] + p[(P + 1, P)]);
        Estimate {
            t_s: run.t_s,
            x_m: x.p_m[0],
            y_m: x.p_m[1],
            psi_rad: psi,
            u_mps: nu[0],
            v_mps: nu[1],
            r_radps: w_map[2],
            ax_mps2: a_body[0],
            ay_mps2: a_body[1],
            pos_cov: [[p[(P, P)], pos_sym], [pos_sym, p[(P + 1, P + 1)]]],
            vel_cov,
            psi_var: cov3[(2, 2)],
            r_var: run.nv.gyro_var[2] + (rz.transpose() * pbg * rz)[0],
            fresh_gnss,
        }
    }
}

/// Time constant of the measured IMU noise \[s\].
const NOISE_TAU_S: f64 = 10.0;

/// Measures the per-sample white noise from the samples themselves: half
/// the mean squared difference of successive samples (per axis, moving
/// average over [`NOISE_TAU_S`]) estimates the white variance when the
/// signal changes slowly between samples — a point-sampled vibrating IMU is
/// far noisier than its density suggests, a block-averaged one is not. The
/// variance used is the larger of this and the density's.
fn measure_noise(run: &mut Running, u: &Control, dt_s: f64) {
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return;
    }
    let a = 1.0 - portable::exp(-dt_s / NOISE_TAU_S);
    let df = u.f_mps2 - run.u.f_mps2;
    let dw = u.w_radps - run.u.w_radps;
    for i in 0..3 {
        let (fa, fg) = (run.nv_floor.accel_var[i], run.nv_floor.gyro_var[i]);
        if fa > 0.0 {
            let m = run.nv.accel_var[i] + a * (0.5 * df[i] * df[i] - run.nv.accel_var[i]);
            run.nv.accel_var[i] = m.max(fa);
        }
        if fg > 0.0 {
            let m = run.nv.gyro_var[i] + a * (0.5 * dw[i] * dw[i] - run.nv.gyro_var[i]);
            run.nv.gyro_var[i] = m.max(fg);
        }
    }
}

/// The unit row e_i.
fn unit(i: usize) -> ErrVec {
    let mut h = ErrVec::zeros();
    h[i] = 1.0;
    h
}

/// ZUPT rows (v = 0 in the map frame) and the zero-rate rows (ω_m = b_g).
fn zero_velocity(run: &mut Running, dx: &mut ErrVec, r_v: f64, r_w: f64) -> bool {
    let mut any = false;
    for i in 0..3 {
        let y = -run.x.v_mps[i];
        any |= nav::scalar_update(&mut run.p, dx, &unit(V + i), y, r_v);
    }
    for i in 0..3 {
        let y = run.u.w_radps[i] - run.x.bg_radps[i];
        any |= nav::scalar_update(&mut run.p, dx, &unit(BG + i), y, r_w);
    }
    any
}

/// NHC rows: body lateral and vertical velocity 0. With v_b = R̂ᵀ v and the
/// map-frame attitude error, row j of H is c_jᵀ on δv and (c_j × v̂)ᵀ on
/// δθ, c_j = column j of R̂.
fn nhc(run: &mut Running, r: &Matrix3<f64>, dx: &mut ErrVec, r_var: f64) -> bool {
    // The vehicle's lateral and vertical axes in the map: the body's turned
    // by the residual mount (yaw m_y about z, pitch m_p about y, small):
    // y_v ≈ y_b − m_y x_b, z_v ≈ z_b + m_p x_b. The constraint v · axis = 0.
    let (cx, v) = (r.column(0).into_owned(), run.x.v_mps);
    let along = cx.dot(&v);
    let m = run.x.mount_rad;
    let mut any = false;
    for j in 1..3 {
        let c = r.column(j).into_owned();
        let (axis, k, sign) = if j == 1 {
            (c - cx * m[0], MOUNT, -1.0)
        } else {
            (c + cx * m[1], MOUNT + 1, 1.0)
        };
        let h_th = axis.cross(&v);
        let mut h = ErrVec::zeros();
        for i in 0..3 {
            h[V + i] = axis[i];
            h[TH + i] = h_th[i];
        }
        h[k] = sign * along;
        let y = -axis.dot(&v);
        any |= nav::scalar_update(&mut run.p, dx, &h, y, r_var);
    }
    any
}

/// The initial tilt (body → level) and gyro bias of a 3D sample: the
/// rotation taking the 3D specific force onto the front end's levelled
/// (a_x, a_y, ·) (gravity's direction when those are absent), and the gyro
/// bias about the levelled up axis that the front end removed from r.
fn initial_tilt_and_gyro_bias(imu: &ImuSample, u: &Control) -> (UnitQuaternion<f64>, Vector3<f64>) {
    let f = u.f_mps2;
    let fn2 = f.norm_squared();
    let lev = if imu.ax_mps2.is_finite() && imu.ay_mps2.is_finite() {
        let h2 = portable::sq(imu.ax_mps2) + portable::sq(imu.ay_mps2);
        Vector3::new(imu.ax_mps2, imu.ay_mps2, (fn2 - h2).max(0.0).sqrt())
    } else {
        Vector3::new(0.0, 0.0, 1.0)
    };
    let tilt = if fn2 > 1.0 && lev[2] > 0.0 {
        // Roll and pitch only (the front end's C = R_y(θ) R_x(φ) has no yaw).
        let m = UnitQuaternion::rotation_between(&f, &lev).unwrap_or_else(UnitQuaternion::identity);
        let (roll, pitch, _) = m.euler_angles();
        UnitQuaternion::from_euler_angles(roll, pitch, 0.0)
    } else {
        UnitQuaternion::identity()
    };
    let mut bg = Vector3::zeros();
    if imu.r_radps.is_finite() {
        let b_up = (tilt * u.w_radps)[2] - imu.r_radps;
        if b_up.abs() < 0.05 {
            bg = tilt.inverse() * Vector3::new(0.0, 0.0, b_up);
        }
    }
    (tilt, bg)
}

impl Estimator for EsIns {
    fn name(&self) -> &str {
        "es-ins"
    }

    fn on_gnss(&mut self, fix: &GnssFix) {
        buffer_fix(&mut self.pending, fix);
    }

    fn on_imu(&mut self, imu: &ImuSample) -> Option<Estimate> {
        if !imu.t_s.is_finite() {
            return None;
        }
        let t = imu.t_s;
        let Some(mut run) = self.running.take() else {
            let fix = take_start_fix(&mut self.pending, t)?;
            // A 3D stream (a real log) may start in motion: without a
            // receiver velocity, wait for a second fix and start from the
            // velocity of the two (a planar stream keeps the prior, so the
            // simulator's results are as before).
            let fix = self.velocity_from_fixes(imu, fix)?;
            let run = self.initialise(imu, &fix)?;
            let est = self.estimate(&run, true);
            self.running = Some(run);
            return Some(est);
        };
        let t_prev = run.t_s;
        self.pending
            .sort_unstable_by(|a, b| a.t_s.total_cmp(&b.t_s));
        let mut fresh = false;
        while let Some(fix) = self.pending.first().copied() {
            if fix.t_s > t + 1e-9 {
                break;
            }
            self.pending.remove(0);
            fresh = true;
            self.predict_to(&mut run, fix.t_s.min(t));
            self.update_gnss(&mut run, &fix);
        }
        self.predict_to(&mut run, t);
        if let Some(u) = self.control_of(imu, run.three_d) {
            if run.measure_noise {
                measure_noise(&mut run, &u, t - t_prev);
            }
            run.u = u;
            let w = (u.w_radps - run.x.bg_radps).norm();
            run.still
                .push(&u.f_mps2, w, t - t_prev, self.params.zupt_window_s);
        }
        if run.three_d
            && imu.psi_rad.is_finite()
            && run.p[(TH + 2, TH + 2)] > portable::sq(UNKNOWN_HEADING_SIGMA_RAD)
        {
            self.reinitialise_heading(&mut run, imu.psi_rad);
        }
        self.update_constraints(&mut run, imu);
        let est = self.estimate(&run, fresh);
        self.running = Some(run);
        Some(est)
    }
}

#[cfg(test)]
mod tests;

//! `naive-ca` (SPEC §4): the thesis's "general" estimator (thesis ch. 2,
//! §2.6) — one 9-state constant-acceleration Kalman filter in the *map* frame,
//! what a user would build from the textbook before reading chapter 3.
//!
//! State `[x, y, ψ, v_x, v_y, r, a_x, a_y, α]` (map-frame position, velocity
//! and acceleration per axis x, y, ψ), with the same transition and process
//! noise types as the cascade's body filter (eq 12,
//! [`crate::ca_model::body_transition`] and
//! [`crate::ca_model::body_process_noise`]), so the two differ only in
//! frame and measurements. Every IMU sample is one iteration, using the latest
//! sample of every sensor (SPEC §3):
//!
//! ```text
//! z = [GNSS x, GNSS y (map, held), ψ_imu, r_imu, R(ψ_imu)·(a_x, a_y)_imu]
//! H selects [x, y, ψ, r, a_x, a_y];  no velocity measurement
//! R = diag(σ_g² G_g, σ_g² G_g, σ_ψ² G_i, σ_r² G_i, σ_a² G_i, σ_a² G_i)
//! ```
//!
//! G_g follows the GNSS gain profile over the fix age (sliding by default),
//! G_i the IMU profile (binary by default: every iteration has a fresh IMU
//! sample, so G_i = 1) — "the same covariance profiles" as the cascade
//! (SPEC §3.1). With a finite G_max the held fix re-enters every iteration
//! as if it were a new, independent measurement, so the filter is
//! overconfident in position (NEES well above 2); a binary GNSS profile with
//! `g_max = inf` (update only on fresh fixes) removes that. The accelerometer is rotated with the *measured* heading, as
//! the thesis's general estimator does; its variance is kept at σ_a² per axis
//! (a rotation preserves an isotropic covariance; the extra ≈ |a|²σ_ψ² from the
//! heading noise is not modelled, as in the thesis). When the AHRS heading is
//! NaN the predicted heading ψ̂ rotates the accelerations and the ψ row is
//! skipped.
//!
//! Initialisation at the first IMU sample at or after the first fix: position
//! = that fix (σ_g²), ψ = the AHRS heading (σ_ψ², or 0 with
//! `unknown_heading_sigma_rad`), r = the gyro (σ_r²), map accelerations = the
//! rotated accelerometer (σ_a²), velocity 0 ((1 m/s)²), α = 0 ((1 rad/s²)²).
//! These are the measurements' own variances, so that iteration performs no
//! update (it would count them twice).
//!
//! Output: body velocity ν = R(ψ̂)ᵀ v_map with its covariance rotated (plus
//! the heading term, see [`crate::ins_ekf`]), body accelerations R(ψ̂)ᵀ a_map.
use nalgebra::{SMatrix, SVector};
use vdbench_types::portable;
use vdbench_types::{body_from_map, map_from_body, wrap_angle};

use crate::ca_model::{body_process_noise, body_transition};
use crate::cascade::{BodyModel, BodyProcessNoise};
use crate::gain::GainProfile;
use crate::gate::{self, GateDecision, GateParams, GateState};
use crate::ins_ekf::{body_velocity_and_cov, velocity_heading_cov};
use crate::kalman;
use crate::param_error::{check_nonneg, check_positive};
use crate::ParamError;
use crate::{Estimate, Estimator, GnssFix, ImuSample, SensorNoise};

/// State vector `[x, y, ψ, v_x, v_y, r, a_x, a_y, α]` (map frame).
pub type NaiveState = SVector<f64, 9>;
/// Its covariance.
pub type NaiveCov = SMatrix<f64, 9, 9>;

/// Map x \[m\].
pub const X: usize = 0;
/// Map y \[m\].
pub const Y: usize = 1;
/// Heading ψ \[rad\].
pub const PSI: usize = 2;
/// Map velocity x [m/s].
pub const VX: usize = 3;
/// Map velocity y [m/s].
pub const VY: usize = 4;
/// Yaw rate r [rad/s].
pub const R: usize = 5;
/// Map acceleration x [m/s²].
pub const AX: usize = 6;
/// Map acceleration y [m/s²].
pub const AY: usize = 7;
/// Yaw acceleration α [rad/s²].
pub const ALPHA: usize = 8;

/// The states the six measurement rows observe, in row order.
const MEASURED: [usize; 6] = [X, Y, PSI, R, AX, AY];
const ANGLE_ROWS: [bool; 6] = [false, false, true, false, false, false];

/// Parameters of `naive-ca`.
#[derive(Debug, Clone, PartialEq)]
pub struct NaiveCaParams {
    /// Transition model: eq 12 as printed (default) or with the ½dt² terms.
    pub model: BodyModel,
    /// Process noise (per-state densities or white jerk per axis x, y, ψ).
    /// Default: white jerk, the cascade's tuned value
    /// ([`BodyProcessNoise::TUNED`]), so both filters share their process
    /// model. Checked for naive-ca itself on seeds 1000–1019 of the three
    /// thesis scenarios: its mean velocity RMSE is flat in the linear jerk
    /// density (within 0.2 % from 0.03 to 1, rising 3.5 % by 30) and insensitive
    /// to the heading one (0.1–10), so no separate tuning is warranted.
    pub process_noise: BodyProcessNoise,
    /// Gain profile of the GNSS rows. Default [`GainProfile::sliding_default`].
    pub gnss_gain: GainProfile,
    /// Gain profile of the IMU rows. Default [`GainProfile::binary_default`].
    pub imu_gain: GainProfile,
    /// Initial velocity σ per axis [m/s]. Default 1 (SPEC §3.8).
    pub init_vel_sigma_mps: f64,
    /// Initial yaw-acceleration σ [rad/s²]. Default 1 (SPEC §3.8).
    pub init_yaw_accel_sigma_radps2: f64,
    /// Initial heading σ when the first AHRS heading is NaN \[rad\]. Default π.
    pub unknown_heading_sigma_rad: f64,
    /// χ² gate on each fresh GNSS fix, against the predicted position with
    /// R = σ_g² (no covariance gain), with reset after sustained rejection
    /// ([`crate::gate`]). A rejected fix is never held: the previous one stays.
    /// Default `None` (thesis: ungated).
    pub gate: Option<GateParams>,
}

impl Default for NaiveCaParams {
    fn default() -> Self {
        Self {
            model: BodyModel::Thesis,
            process_noise: BodyProcessNoise::TUNED,
            gnss_gain: GainProfile::sliding_default(),
            imu_gain: GainProfile::binary_default(),
            init_vel_sigma_mps: 1.0,
            init_yaw_accel_sigma_radps2: 1.0,
            unknown_heading_sigma_rad: std::f64::consts::PI,
            gate: None,
        }
    }
}

impl NaiveCaParams {
    /// The outage-honest variant (crate README, "Outages"): the GNSS rows
    /// with update limiting (binary profile, G_max = ∞: each fix at full
    /// weight on its own iteration, dropped afterwards). The default sliding
    /// profile re-applies the held fix on every iteration at G_max = 10, so
    /// during an outage the stale fix enters 20 times a second as if new:
    /// P stays at a few m² while the error grows to hundreds of metres.
    pub fn outage_honest() -> Self {
        Self {
            gnss_gain: GainProfile {
                g_max: f64::INFINITY,
                ..GainProfile::binary_default()
            },
            ..Self::default()
        }
    }

    /// Checks every field (densities ≥ 0, gain profiles, initial σ > 0);
    /// the error names the field.
    pub fn validate(&self) -> Result<(), ParamError> {
        match self.process_noise {
            BodyProcessNoise::Diagonal { density } => {
                for (i, q) in density.iter().enumerate() {
                    check_nonneg(format!("process_noise.density[{i}]"), *q)?;
                }
            }
            BodyProcessNoise::WhiteJerk { jerk_psd } => {
                for (i, q) in jerk_psd.iter().enumerate() {
                    check_nonneg(format!("process_noise.jerk_psd[{i}]"), *q)?;
                }
            }
        }
        self.gnss_gain.validate("gnss_gain")?;
        self.imu_gain.validate("imu_gain")?;
        if let Some(g) = &self.gate {
            g.validate("gate")?;
        }
        for (field, v) in [
            ("init_vel_sigma_mps", self.init_vel_sigma_mps),
            (
                "init_yaw_accel_sigma_radps2",
                self.init_yaw_accel_sigma_radps2,
            ),
            ("unknown_heading_sigma_rad", self.unknown_heading_sigma_rad),
        ] {
            check_positive(field, v)?;
        }
        Ok(())
    }
}

/// The held GNSS fix and whether it is new to the next iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
struct HeldFix {
    fix: GnssFix,
    fresh: bool,
}

/// The six measurement rows of one iteration and their variances.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Rows {
    z: SVector<f64, 6>,
    r_var: SVector<f64, 6>,
    gain_gnss: f64,
}

/// Builds z and R for an iteration at `t_s` (module docs): the held fix with
/// G_g(age), the IMU rows with G_i, the accelerometer rotated by the measured
/// heading (or by `psi_pred_rad` when that is NaN).
fn measurement_rows(
    t_s: f64,
    held: Option<&HeldFix>,
    imu: &ImuSample,
    psi_pred_rad: f64,
    params: &NaiveCaParams,
    noise: &SensorNoise,
) -> Rows {
    let nan = f64::NAN;
    let (gx, gy, gain_gnss) = match held {
        Some(h) => {
            let age = (t_s - h.fix.t_s).max(0.0);
            let g = params
                .gnss_gain
                .gain(age, 1.0 / noise.gnss_rate_hz, h.fresh);
            (h.fix.x_m, h.fix.y_m, g)
        }
        None => (nan, nan, nan),
    };
    // Every iteration carries a fresh IMU sample (age 0).
    let g_i = params.imu_gain.gain(0.0, 1.0 / noise.imu_rate_hz, true);
    let psi_rot = if imu.psi_rad.is_finite() {
        imu.psi_rad
    } else {
        psi_pred_rad
    };
    let a_map = map_from_body(psi_rot, [imu.ax_mps2, imu.ay_mps2]);
    let var_g = portable::sq(noise.gnss_sigma_m) * gain_gnss;
    let var_a = portable::sq(noise.accel_sigma_mps2) * g_i;
    Rows {
        z: SVector::<f64, 6>::from([gx, gy, imu.psi_rad, imu.r_radps, a_map[0], a_map[1]]),
        r_var: SVector::<f64, 6>::from([
            var_g,
            var_g,
            portable::sq(noise.heading_sigma_rad) * g_i,
            portable::sq(noise.gyro_sigma_radps) * g_i,
            var_a,
            var_a,
        ]),
        gain_gnss,
    }
}

/// H: row i observes state `MEASURED[i]`.
fn measurement_matrix() -> SMatrix<f64, 6, 9> {
    let mut h = SMatrix::<f64, 6, 9>::zeros();
    for (row, &state) in MEASURED.iter().enumerate() {
        h[(row, state)] = 1.0;
    }
    h
}

/// The running filter.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Running {
    x: NaiveState,
    p: NaiveCov,
    t_s: f64,
}

/// `naive-ca`: the map-frame constant-acceleration KF (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct NaiveCa {
    params: NaiveCaParams,
    noise: SensorNoise,
    h: SMatrix<f64, 6, 9>,
    held: Option<HeldFix>,
    /// The last accepted fix, restored when the gate rejects a new one.
    accepted: Option<HeldFix>,
    gate: GateState,
    running: Option<Running>,
}

impl NaiveCa {
    /// Builds the filter for sensors described by `noise`, or returns the
    /// first invalid parameter ([`NaiveCaParams::validate`],
    /// [`SensorNoise::validate`]).
    pub fn new(params: NaiveCaParams, noise: SensorNoise) -> Result<Self, ParamError> {
        params.validate()?;
        noise.validate()?;
        Ok(Self::from_checked(params, noise))
    }

    /// [`NaiveCa::new`] for parameters and noise already checked by
    /// [`crate::EstimatorConfig::check`], so a configuration is validated
    /// once on its way to the filter, not again per build.
    pub(crate) fn from_checked(params: NaiveCaParams, noise: SensorNoise) -> Self {
        Self {
            params,
            noise,
            h: measurement_matrix(),
            held: None,
            accepted: None,
            gate: GateState::default(),
            running: None,
        }
    }

    fn initialise(&self, imu: &ImuSample, fix: &GnssFix) -> Running {
        let n = &self.noise;
        let mut x = NaiveState::zeros();
        let mut p = NaiveCov::zeros();
        x[X] = fix.x_m;
        x[Y] = fix.y_m;
        p[(X, X)] = portable::sq(n.gnss_sigma_m);
        p[(Y, Y)] = portable::sq(n.gnss_sigma_m);
        if imu.psi_rad.is_finite() {
            x[PSI] = wrap_angle(imu.psi_rad);
            p[(PSI, PSI)] = portable::sq(n.heading_sigma_rad);
        } else {
            p[(PSI, PSI)] = portable::sq(self.params.unknown_heading_sigma_rad);
        }
        let v0 = portable::sq(self.params.init_vel_sigma_mps);
        p[(VX, VX)] = v0;
        p[(VY, VY)] = v0;
        x[R] = if imu.r_radps.is_finite() {
            imu.r_radps
        } else {
            0.0
        };
        p[(R, R)] = portable::sq(n.gyro_sigma_radps);
        let a_map = map_from_body(x[PSI], [imu.ax_mps2, imu.ay_mps2]);
        if a_map.iter().all(|a| a.is_finite()) {
            x[AX] = a_map[0];
            x[AY] = a_map[1];
        }
        p[(AX, AX)] = portable::sq(n.accel_sigma_mps2);
        p[(AY, AY)] = portable::sq(n.accel_sigma_mps2);
        p[(ALPHA, ALPHA)] = portable::sq(self.params.init_yaw_accel_sigma_radps2);
        Running { x, p, t_s: imu.t_s }
    }

    /// The gate on a fresh fix ([`NaiveCaParams::gate`]): a rejected fix is
    /// replaced by the last accepted one (held, not fresh); after a reset the
    /// fix is held but not fresh, so it does not update the state it set.
    fn screen_fresh_fix(&mut self, run: &mut Running) {
        let Some(h) = self.held.filter(|h| h.fresh) else {
            return;
        };
        let z = nalgebra::Vector2::new(h.fix.x_m, h.fix.y_m);
        let var = portable::sq(self.noise.gnss_sigma_m);
        let r = nalgebra::Vector2::new(var, var);
        let g = self.params.gate.as_ref();
        match gate::screen(
            g,
            &mut self.gate,
            &mut run.x,
            &mut run.p,
            &z,
            &[X, Y],
            &r,
            h.fix.t_s,
        ) {
            GateDecision::Accept => {}
            GateDecision::Reject => self.held = self.accepted,
            GateDecision::Reset => {
                self.held = Some(HeldFix { fresh: false, ..h });
            }
        }
    }

    fn estimate(&self, run: &Running, fresh_gnss: bool) -> Estimate {
        let (x, p) = (&run.x, &run.p);
        let cov3 = velocity_heading_cov(p, [VX, VY, PSI]);
        let (nu, vel_cov) = body_velocity_and_cov([x[VX], x[VY]], x[PSI], &cov3);
        let a_body = body_from_map(x[PSI], [x[AX], x[AY]]);
        let pos_sym = 0.5 * (p[(X, Y)] + p[(Y, X)]);
        Estimate {
            t_s: run.t_s,
            x_m: x[X],
            y_m: x[Y],
            psi_rad: x[PSI],
            u_mps: nu[0],
            v_mps: nu[1],
            r_radps: x[R],
            ax_mps2: a_body[0],
            ay_mps2: a_body[1],
            pos_cov: [[p[(X, X)], pos_sym], [pos_sym, p[(Y, Y)]]],
            vel_cov,
            psi_var: p[(PSI, PSI)],
            r_var: p[(R, R)],
            fresh_gnss,
        }
    }
}

impl Estimator for NaiveCa {
    fn name(&self) -> &str {
        "naive-ca"
    }

    fn on_gnss(&mut self, fix: &GnssFix) {
        if fix.t_s.is_finite() && fix.x_m.is_finite() && fix.y_m.is_finite() {
            if self.held.is_some_and(|h| !h.fresh) {
                self.accepted = self.held; // used by an iteration: it passed the gate
            }
            self.held = Some(HeldFix {
                fix: *fix,
                fresh: true,
            });
        }
    }

    fn on_imu(&mut self, imu: &ImuSample) -> Option<Estimate> {
        if !imu.t_s.is_finite() {
            return None;
        }
        let Some(mut run) = self.running else {
            let held = self.held.as_mut()?;
            let fresh = std::mem::replace(&mut held.fresh, false); // consumed
            let fix = held.fix;
            if let Some(g) = self.params.gate.as_ref() {
                // Gated: initialise only on a fix that agrees with the one before.
                let prev = self.accepted.replace(HeldFix { fix, fresh: false });
                let (s, v0) = (self.noise.gnss_sigma_m, self.params.init_vel_sigma_mps);
                if !(fresh && prev.is_some_and(|p| gate::fixes_agree(g, &p.fix, &fix, s, v0))) {
                    return None;
                }
                self.gate = GateState::verified();
            }
            let run = self.initialise(imu, &fix);
            self.running = Some(run);
            return Some(self.estimate(&run, true));
        };
        let dt = imu.t_s - run.t_s;
        if dt > 0.0 {
            let f = body_transition(dt, self.params.model);
            let q = body_process_noise(&self.params.process_noise, dt);
            kalman::predict(&mut run.x, &mut run.p, &f, &q);
            run.x[PSI] = wrap_angle(run.x[PSI]);
            run.t_s = imu.t_s;
        }
        self.screen_fresh_fix(&mut run);
        let rows = measurement_rows(
            imu.t_s,
            self.held.as_ref(),
            imu,
            run.x[PSI],
            &self.params,
            &self.noise,
        );
        kalman::update_sequential(
            &mut run.x,
            &mut run.p,
            &rows.z,
            &self.h,
            &rows.r_var,
            &ANGLE_ROWS,
        );
        run.x[PSI] = wrap_angle(run.x[PSI]);
        let fresh = match self.held.as_mut() {
            Some(h) => std::mem::replace(&mut h.fresh, false),
            None => false,
        };
        self.running = Some(run);
        Some(self.estimate(&run, fresh))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

    fn imu(t_s: f64, psi_rad: f64, r: f64, ax: f64) -> ImuSample {
        ImuSample {
            t_s,
            psi_rad,
            r_radps: r,
            ax_mps2: ax,
            ay_mps2: 0.0,
            imu3d: None,
        }
    }

    #[test]
    fn one_predict_by_hand() {
        // Eq 12 without ½dt²: x = [0, 0, 0, 1, 2, 0.1, 0.5, 0, 0.2], dt = 0.1 →
        // x' = [0.1, 0.2, 0.01, 1.05, 2, 0.12, 0.5, 0, 0.2].
        let mut x = NaiveState::from([0.0, 0.0, 0.0, 1.0, 2.0, 0.1, 0.5, 0.0, 0.2]);
        let mut p = NaiveCov::identity();
        let f = body_transition(0.1, BodyModel::Thesis);
        let q = body_process_noise(&BodyProcessNoise::Diagonal { density: [1.0; 9] }, 0.1);
        kalman::predict(&mut x, &mut p, &f, &q);
        let want = NaiveState::from([0.1, 0.2, 0.01, 1.05, 2.0, 0.12, 0.5, 0.0, 0.2]);
        assert_relative_eq!(x, want, epsilon = 1e-15);
        // P = F Fᵀ + 0.1 I: P_xx = 1 + dt² + 0.1, P_x,vx = dt, P_vx = 1 + dt² + 0.1,
        // P_vx,ax = dt, P_ax = 1.1, P_x,ax = 0.
        assert_relative_eq!(p[(X, X)], 1.11, epsilon = 1e-15);
        assert_relative_eq!(p[(X, VX)], 0.1, epsilon = 1e-15);
        assert_relative_eq!(p[(VX, VX)], 1.11, epsilon = 1e-15);
        assert_relative_eq!(p[(VX, AX)], 0.1, epsilon = 1e-15);
        assert_relative_eq!(p[(AX, AX)], 1.1, epsilon = 1e-15);
        assert_eq!(p[(X, AX)], 0.0);
        assert_eq!(p[(X, Y)], 0.0);
        // Second order adds ½dt²·a: x = 0.1 + 0.005·0.5.
        let mut x2 = NaiveState::from([0.0, 0.0, 0.0, 1.0, 2.0, 0.1, 0.5, 0.0, 0.2]);
        let mut p2 = NaiveCov::identity();
        kalman::predict(
            &mut x2,
            &mut p2,
            &body_transition(0.1, BodyModel::SecondOrder),
            &q,
        );
        assert_relative_eq!(x2[X], 0.1025, epsilon = 1e-15);
    }

    /// The measurement rows at `t_s` with default parameters and noise, a
    /// held (not fresh) fix at (1, 2) taken at `fix_t_s`, the IMU reading
    /// ψ = `psi_imu`, r = 0.1 and a forward 1 m/s², the predicted ψ 0.
    fn rows_with_fix(fix_t_s: f64, t_s: f64, psi_imu: f64) -> Rows {
        let held = HeldFix {
            fix: GnssFix::position(fix_t_s, 1.0, 2.0),
            fresh: false,
        };
        measurement_rows(
            t_s,
            Some(&held),
            &imu(t_s, psi_imu, 0.1, 1.0),
            0.0,
            &NaiveCaParams::default(),
            &SensorNoise::default(),
        )
    }

    #[test]
    fn measurement_rows_rotate_with_the_measured_heading_and_apply_gains() {
        // ψ_imu = 90°: a body-forward 1 m/s² is map +y.
        let rows = rows_with_fix(1.0, 1.05, FRAC_PI_2);
        assert_relative_eq!(rows.z[4], 0.0, epsilon = 1e-15);
        assert_relative_eq!(rows.z[5], 1.0, epsilon = 1e-15);
        // Sliding profile at age 0.05 s: G = 1 (SPEC §3.1 worked values).
        assert_eq!(rows.gain_gnss, 1.0);
        assert_relative_eq!(rows.r_var[0], 6.25);
        assert_relative_eq!(rows.r_var[4], 0.36, epsilon = 1e-15);
        // Age 0.5 s: rejected region, G = 10.
        let rows = rows_with_fix(1.0, 1.5, FRAC_PI_2);
        assert_relative_eq!(rows.r_var[0], 62.5, epsilon = 1e-12);
        // NaN heading: the predicted heading (here 0) rotates; the ψ row is NaN (skipped).
        let rows = rows_with_fix(1.0, 1.5, f64::NAN);
        assert_eq!((rows.z[4], rows.z[5]), (1.0, 0.0));
        assert!(rows.z[2].is_nan());
    }

    #[test]
    fn one_update_by_hand() {
        // Diagonal P = the measurement variances (σ_g² = 6.25, σ_ψ², σ_r², σ_a² = 0.36),
        // x = 0: every used row has K = 0.5 and the rows are independent.
        // fix (1, 2), G = 1 → x = 0.5, y = 1, P_xx = 3.125; ψ_imu = 90° → ψ = 45°;
        // r = 0.1 → 0.05; a_map = (0, 1) → a_y = 0.5. Velocity untouched.
        let rows = rows_with_fix(0.0, 0.05, FRAC_PI_2);
        let mut x = NaiveState::zeros();
        let mut p = NaiveCov::identity();
        for (row, &s) in MEASURED.iter().enumerate() {
            p[(s, s)] = rows.r_var[row];
        }
        let used = kalman::update_sequential(
            &mut x,
            &mut p,
            &rows.z,
            &measurement_matrix(),
            &rows.r_var,
            &ANGLE_ROWS,
        );
        assert_eq!(used, 6);
        let want = NaiveState::from([0.5, 1.0, FRAC_PI_4, 0.0, 0.0, 0.05, 0.0, 0.5, 0.0]);
        assert_relative_eq!(x, want, epsilon = 1e-12);
        assert_relative_eq!(p[(X, X)], 3.125, epsilon = 1e-12);
        assert_relative_eq!(p[(AY, AY)], 0.18, epsilon = 1e-12);
        assert_eq!(p[(VX, VX)], 1.0);
    }

    #[test]
    fn initialisation_uses_the_measurements_and_outputs_body_frame() {
        let mut ca = NaiveCa::new(NaiveCaParams::default(), SensorNoise::default())
            .expect("valid parameters");
        assert!(
            ca.on_imu(&imu(0.0, FRAC_PI_2, 0.1, 1.0)).is_none(),
            "no fix yet"
        );
        ca.on_gnss(&GnssFix {
            t_s: 0.05,
            x_m: 3.0,
            y_m: 4.0,
            vel_enu_mps: None,
            sigma_m: None,
        });
        let e = ca.on_imu(&imu(0.05, FRAC_PI_2, 0.1, 1.0)).unwrap();
        assert_eq!(
            (e.x_m, e.y_m, e.psi_rad, e.r_radps),
            (3.0, 4.0, FRAC_PI_2, 0.1)
        );
        // Map acceleration (0, 1) rotated back by ψ̂ = 90°: body (1, 0).
        assert_relative_eq!(e.ax_mps2, 1.0, epsilon = 1e-15);
        assert_relative_eq!(e.ay_mps2, 0.0, epsilon = 1e-15);
        assert_eq!((e.u_mps, e.v_mps), (0.0, 0.0));
        assert_relative_eq!(e.pos_cov[0][0], 6.25);
        assert!(e.fresh_gnss);
        let e = ca.on_imu(&imu(0.1, FRAC_PI_2, 0.1, 1.0)).unwrap();
        assert!(!e.fresh_gnss);
        // Accelerating along map +y for 0.05 s: body surge > 0.
        assert!(e.u_mps > 0.0 && e.u_mps < 0.1, "{e:?}");
    }

    #[test]
    fn nan_heading_is_handled() {
        let mut ca = NaiveCa::new(NaiveCaParams::default(), SensorNoise::default())
            .expect("valid parameters");
        let mut last = None;
        for k in 0..400 {
            let t = 0.05 * k as f64;
            if k % 20 == 0 {
                ca.on_gnss(&GnssFix {
                    t_s: t,
                    x_m: 0.05 * t * t,
                    y_m: 0.0,
                    vel_enu_mps: None,
                    sigma_m: None,
                });
            }
            let e = ca.on_imu(&imu(t, f64::NAN, 0.0, 0.1)).unwrap();
            crate::driver::assert_nan_heading_estimate(k, &e);
            last = Some(e);
        }
        // The accelerations were rotated with ψ̂ ≈ 0, so they stay forward.
        let e = last.unwrap();
        assert!(e.ax_mps2 > 0.05, "{e:?}");
    }

    #[test]
    fn validate_names_the_field() {
        assert_eq!(NaiveCaParams::default().validate(), Ok(()));
        let p = NaiveCaParams {
            process_noise: BodyProcessNoise::WhiteJerk {
                jerk_psd: [1.0, -1.0, 1.0],
            },
            ..Default::default()
        };
        assert!(matches!(p.validate(),
            Err(ParamError::OutOfRange { field, .. }) if field == "process_noise.jerk_psd[1]"));
    }
}

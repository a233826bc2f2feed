//! The plain data that flows between vdbench crates.
//!
//! The simulator and the log importer *produce* [`GnssFix`], [`ImuSample`] and
//! [`TruthSample`] streams; every estimator *consumes* the two sensor streams
//! and emits one [`Estimate`] per iteration; the metrics compare estimates with
//! truth. Nothing here knows where the numbers came from.
//!
//! Frames (SPEC §1): map frame ENU (x east, y north), body frame x forward,
//! y left, heading ψ counter-clockwise from map x, wrapped to (−π, π].
#![warn(missing_docs)]

use std::f64::consts::PI;

mod normal;
pub mod portable;

pub use normal::{PortableNormal, ZigguratTable, ZIGGURAT_R, ZIGGURAT_V};

/// An error in what the user asked for (command-line arguments, input
/// files) rather than in the machine: `vdbench` exits with status 2. It
/// lives in the lowest crate so that every layer that checks input (config,
/// study) raises the one type the binary maps to status 2.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UsageError(pub String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UsageError {}

/// One GNSS position fix in the map frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GnssFix {
    /// Sample time \[s\].
    pub t_s: f64,
    /// Map x (east) \[m\].
    pub x_m: f64,
    /// Map y (north) \[m\].
    pub y_m: f64,
    /// Receiver-reported horizontal velocity (east, north) \[m/s\]; `None`
    /// when the log has none (the simulator never reports one).
    pub vel_enu_mps: Option<[f64; 2]>,
    /// Receiver-reported horizontal position σ per axis \[m\]; `None` when
    /// the log has none (estimators then use their nominal σ).
    pub sigma_m: Option<f64>,
}

impl GnssFix {
    /// A position-only fix (no receiver velocity, no per-fix σ).
    pub fn position(t_s: f64, x_m: f64, y_m: f64) -> Self {
        Self {
            t_s,
            x_m,
            y_m,
            vel_enu_mps: None,
            sigma_m: None,
        }
    }
}

/// The full 3D IMU reading in vehicle axes (x forward, y left, z up; mount
/// rotation applied, *not* levelled), for estimators that model attitude in
/// 3D. Planar streams (the simulator) carry none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Imu3d {
    /// Specific force (x, y, z) \[m/s²\]; at rest on level ground z reads +g.
    pub f_mps2: [f64; 3],
    /// Angular rate (x, y, z) \[rad/s\].
    pub w_radps: [f64; 3],
}

/// One IMU sample: AHRS heading, gyro yaw rate and body-frame specific force.
///
/// `psi_rad` may be NaN when the IMU has no AHRS heading (real logs); an
/// estimator then skips the heading row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSample {
    /// Sample time \[s\].
    pub t_s: f64,
    /// AHRS heading ψ \[rad\], counter-clockwise from map x; NaN if absent.
    pub psi_rad: f64,
    /// Gyro yaw rate r \[rad/s\].
    pub r_radps: f64,
    /// Body-frame specific force, forward \[m/s²\].
    pub ax_mps2: f64,
    /// Body-frame specific force, left \[m/s²\].
    pub ay_mps2: f64,
    /// The unlevelled 3D reading, when the source has one (real logs).
    pub imu3d: Option<Imu3d>,
}

/// The true state of the vehicle at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TruthSample {
    /// Time \[s\].
    pub t_s: f64,
    /// Map x (east) \[m\].
    pub x_m: f64,
    /// Map y (north) \[m\].
    pub y_m: f64,
    /// Heading ψ \[rad\], wrapped to (−π, π].
    pub psi_rad: f64,
    /// Surge u (body x velocity) \[m/s\].
    pub u_mps: f64,
    /// Sway v (body y velocity) \[m/s\].
    pub v_mps: f64,
    /// Yaw rate r \[rad/s\].
    pub r_radps: f64,
    /// True body specific force, forward \[m/s²\] (what a perfect accelerometer reads).
    pub ax_mps2: f64,
    /// True body specific force, left \[m/s²\].
    pub ay_mps2: f64,
}

/// Diagnostics that only the cascade produces (SPEC §3.3–§3.5): the velocity
/// pseudo-measurements and the covariance gains of this iteration. They come
/// beside an [`Estimate`], not in it (an estimator without them pays
/// nothing): `Estimator::diagnostics`, and [`Trace`] where they are kept.
///
/// Components that do not exist yet (before n+1 fixes) are NaN.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CascadeDiagnostics {
    /// The forward difference of the moving mean *after* the open-loop
    /// bias, β·v_fd (SPEC §3.3), body frame (u, v) \[m/s\]: what enters
    /// z_v (equal to v_fd at the default β = 1).
    pub v_fd_mps: [f64; 2],
    /// Trapezoidal integration of acceleration, body frame (u, v) \[m/s\].
    pub v_tr_mps: [f64; 2],
    /// Combined velocity pseudo-measurement z_v (u, v) \[m/s\].
    pub z_v_mps: [f64; 2],
    /// Variance of z_v on the **surge** (u) axis \[(m/s)²\]. The two axes
    /// differ only under `Combination::InverseVariance` (SPEC §3.5); the
    /// sway variance is not reported.
    pub var_v: f64,
    /// Covariance gain applied to the GNSS rows.
    pub gain_gnss: f64,
    /// Covariance gain applied to the IMU rows.
    pub gain_imu: f64,
    /// Body-frame position measurement b_i (held) \[m\].
    pub body_pos_m: [f64; 2],
    /// The body filter's state [x_r, y_r, ψ, u, v, r, a_x, a_y, α] after this update.
    pub body_state: [f64; 9],
    /// The diagonal of the body filter's covariance after this update.
    pub body_var: [f64; 9],
}

/// One estimator output, at the time of the iteration that produced it.
///
/// Position is in the map frame, velocity in the body frame (surge, sway), so
/// every estimator is scored alike whatever its internal frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Iteration time \[s\].
    pub t_s: f64,
    /// Map x \[m\].
    pub x_m: f64,
    /// Map y \[m\].
    pub y_m: f64,
    /// Heading ψ \[rad\].
    pub psi_rad: f64,
    /// Surge u \[m/s\].
    pub u_mps: f64,
    /// Sway v \[m/s\].
    pub v_mps: f64,
    /// Yaw rate r \[rad/s\].
    pub r_radps: f64,
    /// Body acceleration, forward \[m/s²\] (NaN if the estimator has none).
    pub ax_mps2: f64,
    /// Body acceleration, left \[m/s²\] (NaN if the estimator has none).
    pub ay_mps2: f64,
    /// Map-position covariance [[xx, xy], [yx, yy]] \[m²\].
    pub pos_cov: [[f64; 2]; 2],
    /// Body-velocity covariance [[uu, uv], [vu, vv]] \[(m/s)²\].
    pub vel_cov: [[f64; 2]; 2],
    /// Heading variance \[rad²\].
    pub psi_var: f64,
    /// Yaw-rate variance \[(rad/s)²\].
    pub r_var: f64,
    /// Whether a fresh GNSS fix entered this iteration (false = dead reckoning).
    pub fresh_gnss: bool,
}

impl Estimate {
    /// An estimate with every value NaN at time `t_s`, for estimators to fill.
    pub fn nan(t_s: f64) -> Self {
        let n = f64::NAN;
        Self {
            t_s,
            x_m: n,
            y_m: n,
            psi_rad: n,
            u_mps: n,
            v_mps: n,
            r_radps: n,
            ax_mps2: n,
            ay_mps2: n,
            pos_cov: [[n; 2]; 2],
            vel_cov: [[n; 2]; 2],
            psi_var: n,
            r_var: n,
            fresh_gnss: false,
        }
    }
}

impl CascadeDiagnostics {
    /// Every value NaN: the diagnostics of an estimate that came without
    /// them, in a [`Trace`] whose other estimates have them.
    pub fn nan() -> Self {
        let n = f64::NAN;
        Self {
            v_fd_mps: [n; 2],
            v_tr_mps: [n; 2],
            z_v_mps: [n; 2],
            var_v: n,
            gain_gnss: n,
            gain_imu: n,
            body_pos_m: [n; 2],
            body_state: [n; 9],
            body_var: [n; 9],
        }
    }
}

/// One estimator's estimates in order, with its diagnostics beside them when
/// it reports any. Reads as the slice of its estimates (`Deref`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    /// Every estimate.
    pub estimates: Vec<Estimate>,
    /// Empty for an estimator without diagnostics, else one per estimate
    /// (NaN ones for estimates that came without).
    pub diagnostics: Vec<CascadeDiagnostics>,
}

impl Trace {
    /// Appends `e` with its diagnostics `d`.
    pub fn push(&mut self, e: &Estimate, d: Option<&CascadeDiagnostics>) {
        if let Some(d) = d {
            let n = self.estimates.len();
            self.diagnostics.resize(n, CascadeDiagnostics::nan());
            self.diagnostics.push(*d);
        } else if !self.diagnostics.is_empty() {
            self.diagnostics.push(CascadeDiagnostics::nan());
        }
        self.estimates.push(*e);
    }

    /// The diagnostics of estimate `i`, if the trace has diagnostics.
    pub fn diagnostics_of(&self, i: usize) -> Option<&CascadeDiagnostics> {
        self.diagnostics.get(i)
    }

    /// Every estimate with its diagnostics.
    pub fn iter_diagnosed(
        &self,
    ) -> impl Iterator<Item = (&Estimate, Option<&CascadeDiagnostics>)> + '_ {
        (0..self.estimates.len()).map(|i| (&self.estimates[i], self.diagnostics_of(i)))
    }

    /// `(estimate, diagnostics)` of the estimates that have diagnostics.
    pub fn diagnosed(&self) -> impl Iterator<Item = (&Estimate, &CascadeDiagnostics)> + '_ {
        self.estimates.iter().zip(&self.diagnostics)
    }
}

impl From<Vec<Estimate>> for Trace {
    /// A trace without diagnostics.
    fn from(estimates: Vec<Estimate>) -> Self {
        Self {
            estimates,
            diagnostics: Vec::new(),
        }
    }
}

impl std::ops::Deref for Trace {
    type Target = [Estimate];
    fn deref(&self) -> &[Estimate] {
        &self.estimates
    }
}

impl<'a> IntoIterator for &'a Trace {
    type Item = &'a Estimate;
    type IntoIter = std::slice::Iter<'a, Estimate>;
    fn into_iter(self) -> Self::IntoIter {
        self.estimates.iter()
    }
}

/// Wraps an angle to (−π, π] (SPEC §1: every heading difference is wrapped).
pub fn wrap_angle(a: f64) -> f64 {
    if !a.is_finite() {
        return a;
    }
    let mut w = a.rem_euclid(2.0 * PI); // [0, 2π)
    if w > PI {
        w -= 2.0 * PI;
    }
    w
}

/// Rotates a body-frame vector into the map frame: R(ψ)·(bx, by) (SPEC §1).
pub fn map_from_body(psi_rad: f64, body: [f64; 2]) -> [f64; 2] {
    let (s, c) = portable::sin_cos(psi_rad);
    [c * body[0] - s * body[1], s * body[0] + c * body[1]]
}

/// Rotates a map-frame vector into the body frame: R(ψ)ᵀ·(mx, my).
pub fn body_from_map(psi_rad: f64, map: [f64; 2]) -> [f64; 2] {
    let (s, c) = portable::sin_cos(psi_rad);
    [c * map[0] + s * map[1], -s * map[0] + c * map[1]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_maps_into_half_open_interval() {
        assert_eq!(wrap_angle(0.0), 0.0);
        assert!((wrap_angle(PI) - PI).abs() < 1e-15);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-15, "−π maps to +π");
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert!((wrap_angle(-7.0 * PI / 2.0) - PI / 2.0).abs() < 1e-12);
        assert!(wrap_angle(f64::NAN).is_nan());
    }

    #[test]
    fn quarter_turn_rotations() {
        // ψ = 90°: body forward points map north.
        let m = map_from_body(PI / 2.0, [1.0, 0.0]);
        assert!((m[0]).abs() < 1e-15 && (m[1] - 1.0).abs() < 1e-15);
        let b = body_from_map(PI / 2.0, [0.0, 1.0]);
        assert!((b[0] - 1.0).abs() < 1e-15 && b[1].abs() < 1e-15);
        let b = body_from_map(PI / 2.0, [1.0, 0.0]);
        assert!(
            b[0].abs() < 1e-15 && (b[1] + 1.0).abs() < 1e-15,
            "east is to the right"
        );
    }

    #[test]
    fn a_trace_keeps_its_diagnostics_aligned_with_its_estimates() {
        let d = CascadeDiagnostics {
            gain_gnss: 2.0,
            ..CascadeDiagnostics::nan()
        };
        let mut plain = Trace::default();
        plain.push(&Estimate::nan(0.0), None);
        plain.push(&Estimate::nan(0.1), None);
        assert!(plain.diagnostics.is_empty(), "no diagnostics: nothing kept");
        assert_eq!(plain.diagnostics_of(1), None);
        // Diagnostics from the third estimate on: the first two get NaN ones.
        let mut t = plain.clone();
        t.push(&Estimate::nan(0.2), Some(&d));
        t.push(&Estimate::nan(0.3), None);
        assert_eq!(t.len(), 4);
        assert_eq!(t.diagnostics.len(), 4);
        let gains: Vec<f64> = t.diagnosed().map(|(_, d)| d.gain_gnss).collect();
        assert!(gains[0].is_nan() && gains[1].is_nan() && gains[3].is_nan());
        assert_eq!(gains[2], 2.0);
        assert_eq!(t.iter_diagnosed().nth(2).map(|(e, _)| e.t_s), Some(0.2));
        // The estimate is small: the 29 diagnostics are not in it.
        assert_eq!(std::mem::size_of::<Estimate>(), 160);
    }
}

/// The GNSS receiver of SPEC §2 Table 3, written once: the simulator's
/// default sensor, the estimators' default assumption, and the replay's
/// degraded GNSS all take it from here.
pub mod spec_gnss {
    /// GNSS rate \[Hz\].
    pub const RATE_HZ: f64 = 1.0;
    /// GNSS white noise per axis \[m\] (Table 3's "variance" column read as σ).
    pub const SIGMA_M: f64 = 2.5;
}

/// The IMU of SPEC §2 Table 3, written once (as [`spec_gnss`]): the
/// simulator's default sensor, the estimators' default assumption and the
/// scenario file's defaults (in the file's degrees) take it from here.
pub mod spec_imu {
    /// IMU rate \[Hz\] (the cascade iterates once per sample).
    pub const RATE_HZ: f64 = 20.0;
    /// AHRS heading σ \[°\].
    pub const HEADING_SIGMA_DEG: f64 = 5.0;
    /// Gyro yaw-rate σ \[°/s\].
    pub const GYRO_SIGMA_DPS: f64 = 5.0;
    /// Accelerometer σ per axis \[m/s²\].
    pub const ACCEL_SIGMA_MPS2: f64 = 0.6;
}

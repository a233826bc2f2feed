//! Initialisation: how level the IMU is, its gyro bias and accelerometer
//! scale, from a static window or in motion ([`crate::InitMode`]).
//!
//! In motion the mean specific force over a short window is gravity *plus*
//! the vehicle's acceleration: f̄ = Cᵀ·(ā + g ẑ) in the IMU's (axis-mapped)
//! body axes, with C the levelling rotation of [`Levelling`] and ā the mean
//! acceleration in the level frame. The GNSS gives ā in ENU
//! (Δv/Δt over the window); the course turns it into the vehicle's level
//! frame (forward, left, up) and the mount yaw α into the IMU's, so
//! g ẑ = C·f̄ − ā_imu-level and C is found by a fixed-point iteration
//! (|ā| ≪ g: three rounds converge to far below the sensor noise).

use nalgebra::{Matrix3, Vector3};
use vdbench_types::body_from_map;
use vdbench_types::portable;

use crate::align::line_speed_sigmas_mps;
use crate::frontend::{interpolate, Levelling};
use crate::records::TrackPoint;
use crate::ReplayError;

/// Which initialisation the front end used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InitUsed {
    /// A static window (gravity at rest, gyro bias = the window's mean).
    Static,
    /// In motion, levelled from f̄ − ā_GNSS.
    MovingGnss,
    /// In motion, levelled from the log's `roll_rad`/`pitch_rad` (AHRS).
    MovingAhrs,
}

/// What an estimator needs to start: the front end's initialisation, in the
/// frame of [`vdbench_types::Imu3d`] (the IMU's vehicle axes, not levelled).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Initialisation {
    /// How it was found.
    pub used: InitUsed,
    /// The window it averages, relative to the log's common start \[s\].
    pub window_s: [f64; 2],
    /// Roll of the `imu3d` axes relative to level over the window \[rad\]
    /// (right-handed about x forward; [`Levelling`]'s convention: at rest
    /// f = |g| (−sin θ, sin φ cos θ, cos φ cos θ)). 0 when not levelled.
    pub roll_rad: f64,
    /// Pitch of the `imu3d` axes \[rad\] (right-handed about y left, so
    /// positive is nose down). 0 when not levelled.
    pub pitch_rad: f64,
    /// Heading ψ of the vehicle's x axis at the window's middle (the GNSS
    /// course, CCW from east) \[rad\]; NaN below 1 m/s, where the course is
    /// noise.
    pub psi_rad: f64,
    /// GNSS velocity (east, north, up) at the window's middle [m/s]; up is
    /// NaN when the log has no vertical velocity.
    pub vel_enu_mps: [f64; 3],
    /// Gyro bias in `imu3d` axes [rad/s]: the static window's mean, zeros in
    /// motion (left to the filter).
    pub gyro_bias_radps: [f64; 3],
    /// The scale applied to the planar accelerometer stream (1 = none;
    /// `imu3d` is never scaled).
    pub accel_scale: f64,
}

impl Default for Initialisation {
    /// No initialisation: level, no heading or velocity, no bias, scale 1.
    fn default() -> Self {
        Self {
            used: InitUsed::Static,
            window_s: [f64::NAN; 2],
            roll_rad: 0.0,
            pitch_rad: 0.0,
            psi_rad: f64::NAN,
            vel_enu_mps: [f64::NAN; 3],
            gyro_bias_radps: [0.0; 3],
            accel_scale: 1.0,
        }
    }
}

/// Largest GNSS speed in [t_start, t_end] [m/s] of a time-sorted track:
/// the receiver velocity where every fix there has one, else the slope of a
/// least-squares straight line through the positions (robust to per-fix
/// noise, unlike differences of neighbours). With fewer than two fixes
/// inside, the fixes either side are used; NaN if there are still fewer.
pub fn window_speed_mps(track: &[TrackPoint], t_start: f64, t_end: f64) -> f64 {
    let lo = track.partition_point(|p| p.t_s < t_start);
    let hi = track.partition_point(|p| p.t_s <= t_end);
    let (lo, hi) = if hi - lo >= 2 {
        (lo, hi)
    } else {
        (lo.saturating_sub(1), (hi + 1).min(track.len()))
    };
    let w = &track[lo..hi];
    if w.is_empty() {
        return f64::NAN;
    }
    let has_vel = w
        .iter()
        .all(|p| p.vel_enu_mps[0].is_finite() && p.vel_enu_mps[1].is_finite());
    if has_vel {
        return w
            .iter()
            .map(|p| portable::hypot(p.vel_enu_mps[0], p.vel_enu_mps[1]))
            .fold(0.0, f64::max);
    }
    if w.len() < 2 {
        return f64::NAN;
    }
    let n = w.len() as f64;
    let tm = w.iter().map(|p| p.t_s).sum::<f64>() / n;
    let stt: f64 = w.iter().map(|p| portable::sq(p.t_s - tm)).sum();
    if stt <= 0.0 {
        return f64::NAN;
    }
    let slope = |f: fn(&TrackPoint) -> f64| {
        let m = w.iter().map(f).sum::<f64>() / n;
        w.iter().map(|p| (p.t_s - tm) * (f(p) - m)).sum::<f64>() / stt
    };
    portable::hypot(slope(|p| p.x_m), slope(|p| p.y_m))
}

/// Three standard errors of [`window_speed_mps`]'s least-squares slope
/// over [t_start, t_end] from the fixes' own σ (0 where the fixes carry a
/// receiver velocity or no σ): a noisy receiver's speed over a short window
/// is mostly its noise, so the static test asks for the speed beyond this.
pub fn window_speed_noise_mps(track: &[TrackPoint], t_start: f64, t_end: f64) -> f64 {
    let lo = track.partition_point(|p| p.t_s < t_start);
    let hi = track.partition_point(|p| p.t_s <= t_end);
    let w = &track[lo..hi];
    if w.len() < 2
        || w.iter()
            .all(|p| p.vel_enu_mps[0].is_finite() && p.vel_enu_mps[1].is_finite())
    {
        return 0.0;
    }
    line_speed_sigmas_mps(w, 3.0).unwrap_or(0.0)
}

/// The GNSS kinematics over an in-motion initialisation window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GnssKinematics {
    /// Mean acceleration Δv/Δt in the vehicle's level frame (forward, left,
    /// up; the course at the window's middle) [m/s²]. Up is 0 when the log
    /// has no vertical velocity.
    pub accel_body_level_mps2: [f64; 3],
    /// Velocity (east, north, up) at the window's middle [m/s].
    pub vel_mid_enu_mps: [f64; 3],
    /// ψ of the course at the window's middle \[rad\].
    pub course_psi_rad: f64,
    /// The span the acceleration is the mean over \[s\] (the window, or
    /// for line fits the span between the outer thirds' mean fix times):
    /// the specific force must be averaged over the same span.
    pub span_s: [f64; 2],
}

/// Velocity (east, north, up) of each fix: the receiver's where present,
/// else central differences of the positions (up: NaN without the receiver's).
pub fn track_velocities(track: &[TrackPoint]) -> Vec<[f64; 3]> {
    (0..track.len())
        .map(|i| {
            let v = track[i].vel_enu_mps;
            let n = track.len();
            if v[0].is_finite() && v[1].is_finite() {
                v
            } else if n < 2 {
                [0.0, 0.0, f64::NAN]
            } else if n >= 3 && (i == 0 || i == n - 1) {
                // The ends: the derivative of the quadratic through three
                // fixes (second order, as the central difference inside; a
                // two-point difference is off by a·h/2 when accelerating).
                let j = if i == 0 { 0 } else { n - 3 };
                let (p, q, r) = (&track[j], &track[j + 1], &track[j + 2]);
                let w = end_weights(p.t_s, q.t_s, r.t_s, i != 0);
                [
                    w[0] * p.x_m + w[1] * q.x_m + w[2] * r.x_m,
                    w[0] * p.y_m + w[1] * q.y_m + w[2] * r.y_m,
                    v[2],
                ]
            } else {
                let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
                let dt = track[b].t_s - track[a].t_s;
                [
                    (track[b].x_m - track[a].x_m) / dt,
                    (track[b].y_m - track[a].y_m) / dt,
                    v[2],
                ]
            }
        })
        .collect()
}

/// Weights of f(t0), f(t1), f(t2) in the derivative of their interpolating
/// quadratic at t0 (`at_last` false) or at t2.
fn end_weights(t0: f64, t1: f64, t2: f64, at_last: bool) -> [f64; 3] {
    let (h1, h2) = (t1 - t0, t2 - t1);
    if at_last {
        [
            h2 / (h1 * (h1 + h2)),
            -(h1 + h2) / (h1 * h2),
            (h1 + 2.0 * h2) / (h2 * (h1 + h2)),
        ]
    } else {
        [
            -(2.0 * h1 + h2) / (h1 * (h1 + h2)),
            (h1 + h2) / (h1 * h2),
            -h1 / (h2 * (h1 + h2)),
        ]
    }
}

/// The GNSS acceleration over [t_a, t_b] from the track's velocities
/// (interpolated at both ends; a window end beyond the track is moved to
/// its end fix); None when the track covers less than half the window.
pub fn gnss_kinematics(track: &[TrackPoint], t_a: f64, t_b: f64) -> Option<GnssKinematics> {
    let t: Vec<f64> = track.iter().map(|p| p.t_s).collect();
    let (first, last) = (*t.first()?, *t.last()?);
    let (a, b) = (t_a.max(first), t_b.min(last));
    if b <= a || b - a < 0.5 * (t_b - t_a) {
        return None;
    }
    let (t_a, t_b) = (a, b);
    let vel = track_velocities(track);
    let at = |c: usize, tq: f64| {
        let ys: Vec<f64> = vel.iter().map(|v| v[c]).collect();
        interpolate(&t, &ys, tq)
    };
    let dt = t_b - t_a;
    let mid = 0.5 * (t_a + t_b);
    let mut a_enu = [0.0; 3];
    let mut v_mid = [f64::NAN; 3];
    for c in 0..3 {
        let (va, vb, vm) = (at(c, t_a), at(c, t_b), at(c, mid));
        if c < 2 && (va.is_none() || vb.is_none()) {
            return None;
        }
        let (va, vb) = (va.unwrap_or(f64::NAN), vb.unwrap_or(f64::NAN));
        let a = (vb - va) / dt;
        a_enu[c] = if a.is_finite() { a } else { 0.0 };
        v_mid[c] = vm.unwrap_or(f64::NAN);
    }
    let course_psi_rad = portable::atan2(v_mid[1], v_mid[0]);
    let [fwd, left] = body_from_map(course_psi_rad, [a_enu[0], a_enu[1]]);
    Some(GnssKinematics {
        accel_body_level_mps2: [fwd, left, a_enu[2]],
        vel_mid_enu_mps: v_mid,
        course_psi_rad,
        span_s: [t_a, t_b],
    })
}

/// [`gnss_kinematics`] for fixes without receiver velocity (a low-cost
/// receiver's, metres of noise): velocities are least-squares lines over
/// the window's first and last thirds (a difference of two noisy fixes would
/// read metres per second of noise), and the mean acceleration is taken in
/// the vehicle frame directly — forward the rate of change of the speed,
/// left the speed times the rate of change of the course — so a turn inside
/// the window does not smear it. None when a third holds fewer than two
/// fixes.
pub fn gnss_kinematics_lsq(track: &[TrackPoint], t_a: f64, t_b: f64) -> Option<GnssKinematics> {
    let third = (t_b - t_a) / 3.0;
    let half = 0.5 * third;
    // Each line's velocity belongs to the mean time of its fixes.
    let mean_t = |a: f64, b: f64| {
        let ts: Vec<f64> = track
            .iter()
            .map(|p| p.t_s)
            .filter(|&t| t >= a - 1e-9 && t <= b + 1e-9)
            .collect();
        (ts.len() >= 2).then(|| ts.iter().sum::<f64>() / ts.len() as f64)
    };
    let (ca, cb) = (mean_t(t_a, t_a + third)?, mean_t(t_b - third, t_b)?);
    let va = crate::align::window_velocity_min(track, t_a + half, half, 2)?;
    let vb = crate::align::window_velocity_min(track, t_b - half, half, 2)?;
    let vm = crate::align::window_velocity_min(track, 0.5 * (t_a + t_b), 1.5 * third, 2)?;
    let dt = cb - ca;
    if dt <= 0.0 {
        return None;
    }
    let (sa, sb) = (portable::hypot(va[0], va[1]), portable::hypot(vb[0], vb[1]));
    let speed = portable::hypot(vm[0], vm[1]);
    let turn =
        vdbench_types::wrap_angle(portable::atan2(vb[1], vb[0]) - portable::atan2(va[1], va[0]));
    Some(GnssKinematics {
        accel_body_level_mps2: [(sb - sa) / dt, speed * turn / dt, 0.0],
        vel_mid_enu_mps: [vm[0], vm[1], f64::NAN],
        course_psi_rad: portable::atan2(vm[1], vm[0]),
        span_s: [ca, cb],
    })
}

fn rz(alpha: f64) -> Matrix3<f64> {
    let (s, c) = portable::sin_cos(alpha);
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

fn matrix(l: &Levelling) -> Matrix3<f64> {
    let m = &l.level_from_body;
    Matrix3::new(
        m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2],
    )
}

/// Levels a moving IMU: `accel_mean_mps2` is the mean specific force over
/// the window in the IMU's body axes, `accel_body_level_mps2` the vehicle's
/// mean acceleration in its level frame (from [`gnss_kinematics`]), and
/// `mount_yaw_rad` the IMU's yaw on the vehicle (α of [`crate::MountYaw`]:
/// vehicle-level = R_z(α) · IMU-level). Returns the levelling C with
/// C·f̄ − R_z(−α)·ā = |g| ẑ; its `gravity_norm_mps2` is that |g|.
pub fn moving_levelling(
    accel_mean_mps2: [f64; 3],
    accel_body_level_mps2: [f64; 3],
    mount_yaw_rad: f64,
) -> Result<Levelling, ReplayError> {
    let f = Vector3::from(accel_mean_mps2);
    let a = Vector3::from(accel_body_level_mps2);
    // ā in the IMU's level frame.
    let a_imu = rz(-mount_yaw_rad) * a;
    let mut lev = Levelling::from_gravity(accel_mean_mps2)?;
    for _ in 0..6 {
        // Gravity in body axes: Cᵀ (C f̄ − ā_imu) = f̄ − Cᵀ ā_imu.
        let g_body = f - matrix(&lev).transpose() * a_imu;
        lev = Levelling::from_gravity([g_body[0], g_body[1], g_body[2]])?;
    }
    Ok(lev)
}

/// The rotation that turns the IMU's body axes into the `imu3d` axes: the
/// mount yaw α about the *level* vertical, expressed in body axes,
/// M = Cᵀ R_z(α) C. Then C · M = R_z(α) · C: levelling an `imu3d` vector by
/// the same C gives the planar stream's axes, and the `imu3d` axes have the
/// roll and pitch of C.
pub fn imu3d_from_body(levelling: &Levelling, mount_yaw_rad: f64) -> [[f64; 3]; 3] {
    let c = matrix(levelling);
    let m = c.transpose() * rz(mount_yaw_rad) * c;
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = m[(i, j)];
        }
    }
    out
}

/// Applies a row-major 3×3 matrix.
pub fn apply3(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    fn tp(t: f64, x: f64, y: f64, v: [f64; 3]) -> TrackPoint {
        TrackPoint {
            t_s: t,
            x_m: x,
            y_m: y,
            z_m: 0.0,
            vel_enu_mps: v,
            psi_rad: f64::NAN,
            sigma_m: f64::NAN,
            quality: None,
        }
    }

    #[test]
    fn window_speed_uses_velocity_else_a_line_fit() {
        let nan = [f64::NAN; 3];
        // Positions along x at 2 m/s with ±1 m alternating noise: a line fit
        // over 0..=4 s gives slope 2 + Σ(t−2)(±1)/10 = 2 + (−2·1 + −1·−1 + 0
        // + 1·−1 + 2·1)/10 = 2.0 (the noise is symmetric), where neighbour
        // differences would read 2 ± 2 m/s.
        let track: Vec<TrackPoint> = (0..5)
            .map(|k| {
                let t = k as f64;
                let noise = if k % 2 == 0 { 1.0 } else { -1.0 };
                tp(t, 2.0 * t + noise, 0.0, nan)
            })
            .collect();
        assert_abs_diff_eq!(window_speed_mps(&track, 0.0, 4.0), 2.0, epsilon = 1e-12);
        // With receiver velocity: the largest |v| inside.
        let v: Vec<TrackPoint> = (0..5)
            .map(|k| tp(k as f64, 0.0, 0.0, [0.1 * k as f64, 0.0, 0.0]))
            .collect();
        assert_abs_diff_eq!(window_speed_mps(&v, 0.5, 3.5), 0.3, epsilon = 1e-12);
        // One fix inside: its neighbours join; none at all: NaN.
        assert_abs_diff_eq!(window_speed_mps(&v, 1.9, 2.1), 0.3, epsilon = 1e-12);
        assert!(window_speed_mps(&[], 0.0, 1.0).is_nan());
    }

    #[test]
    fn end_velocities_are_second_order() {
        // x = 3 t² + t at t = 0, 0.5, 1.5 (uneven): x'(0) = 1, x'(1.5) = 10.
        let nan = [f64::NAN; 3];
        let x = |t: f64| 3.0 * t * t + t;
        let track: Vec<TrackPoint> = [0.0, 0.5, 1.5]
            .iter()
            .map(|&t| tp(t, x(t), 0.0, nan))
            .collect();
        let v = track_velocities(&track);
        assert_abs_diff_eq!(v[0][0], 1.0, epsilon = 1e-12);
        assert_abs_diff_eq!(v[2][0], 10.0, epsilon = 1e-12);
    }

    #[test]
    fn kinematics_of_a_straight_acceleration() {
        // North at v = 2 + 0.5 t: ā = 0.5 m/s² forward, course ψ = 90°.
        let track: Vec<TrackPoint> = (0..11)
            .map(|k| {
                let t = 0.5 * k as f64;
                tp(t, 0.0, 2.0 * t + 0.25 * t * t, [0.0, 2.0 + 0.5 * t, 0.0])
            })
            .collect();
        let k = gnss_kinematics(&track, 1.0, 3.0).unwrap();
        assert_abs_diff_eq!(k.accel_body_level_mps2[0], 0.5, epsilon = 1e-12);
        assert_abs_diff_eq!(k.accel_body_level_mps2[1], 0.0, epsilon = 1e-12);
        assert_abs_diff_eq!(
            k.course_psi_rad,
            std::f64::consts::FRAC_PI_2,
            epsilon = 1e-12
        );
        assert_abs_diff_eq!(k.vel_mid_enu_mps[1], 3.0, epsilon = 1e-12);
        assert!(
            gnss_kinematics(&track, 4.5, 7.0).is_none(),
            "past the track"
        );
        // Half inside: the window shrinks to the track.
        let k = gnss_kinematics(&track, 4.0, 6.0).unwrap();
        assert_abs_diff_eq!(k.accel_body_level_mps2[0], 0.5, epsilon = 1e-12);
    }

    #[test]
    fn moving_levelling_removes_the_vehicle_acceleration() {
        // IMU rolled 3°, pitched −4°, mount yaw 180° (x backwards). The
        // vehicle accelerates 1.5 m/s² forward and 0.8 m/s² left. In the
        // IMU's level frame that is (−1.5, −0.8, 0); f̄ = Cᵀ (ā + g ẑ).
        let (roll, pitch, g) = (3f64.to_radians(), (-4f64).to_radians(), 9.8);
        let true_c = Levelling::from_gravity({
            // f at rest for (roll, pitch): g (−sin θ, sin φ cos θ, cos φ cos θ).
            [
                -g * portable::sin(pitch),
                g * portable::sin(roll) * portable::cos(pitch),
                g * portable::cos(roll) * portable::cos(pitch),
            ]
        })
        .unwrap();
        let a_imu_level = Vector3::new(-1.5, -0.8, 0.0);
        let f = matrix(&true_c).transpose() * (a_imu_level + Vector3::new(0.0, 0.0, g));
        let f = [f[0], f[1], f[2]];
        let naive = Levelling::from_gravity(f).unwrap();
        assert!(
            (naive.pitch_rad - pitch).abs() > 5f64.to_radians(),
            "f̄ alone is off"
        );
        let lev = moving_levelling(f, [1.5, 0.8, 0.0], std::f64::consts::PI).unwrap();
        assert_abs_diff_eq!(lev.roll_rad, roll, epsilon = 1e-9);
        assert_abs_diff_eq!(lev.pitch_rad, pitch, epsilon = 1e-9);
        assert_abs_diff_eq!(lev.gravity_norm_mps2, g, epsilon = 1e-9);
    }

    #[test]
    fn imu3d_axes_level_onto_the_planar_axes() {
        let lev = Levelling::from_gravity([1.1535, 0.3024, 9.8614]).unwrap();
        let alpha = 174f64.to_radians();
        let m = imu3d_from_body(&lev, alpha);
        let v = [0.3, -1.2, 9.7];
        let planar = {
            let l = lev.apply(v);
            let [x, y] = vdbench_types::map_from_body(alpha, [l[0], l[1]]);
            [x, y, l[2]]
        };
        let via = lev.apply(apply3(&m, v));
        for i in 0..3 {
            assert_abs_diff_eq!(via[i], planar[i], epsilon = 1e-12);
        }
        // Without tilt M is the plain yaw: x backwards for α = 180°.
        let m0 = imu3d_from_body(&Levelling::NONE, std::f64::consts::PI);
        let r = apply3(&m0, [1.0, 2.0, 3.0]);
        assert_abs_diff_eq!(r[0], -1.0, epsilon = 1e-12);
        assert_abs_diff_eq!(r[1], -2.0, epsilon = 1e-12);
        assert_abs_diff_eq!(r[2], 3.0, epsilon = 1e-12);
    }
}

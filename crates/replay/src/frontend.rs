//! The IMU and reference front end, one tested step per function: axis
//! mapping, static-window detection, levelling, block averaging, gyro heading
//! integration, and the RTK-track → [`TruthSample`] conversion.

use std::f64::consts::FRAC_PI_2;
use vdbench_types::portable;

use nalgebra::{Matrix3, Vector3};
use vdbench_types::{body_from_map, wrap_angle, TruthSample};

use crate::records::{RawImuSample, TrackPoint};
use crate::ReplayError;

// ------------------------------------------------------------ axes ----

/// A signed sensor axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SensorAxis {
    /// +x of the sensor.
    PlusX,
    /// −x of the sensor.
    MinusX,
    /// +y of the sensor.
    PlusY,
    /// −y of the sensor.
    MinusY,
    /// +z of the sensor.
    PlusZ,
    /// −z of the sensor.
    MinusZ,
}

impl SensorAxis {
    fn unit(self) -> [f64; 3] {
        match self {
            Self::PlusX => [1.0, 0.0, 0.0],
            Self::MinusX => [-1.0, 0.0, 0.0],
            Self::PlusY => [0.0, 1.0, 0.0],
            Self::MinusY => [0.0, -1.0, 0.0],
            Self::PlusZ => [0.0, 0.0, 1.0],
            Self::MinusZ => [0.0, 0.0, -1.0],
        }
    }
}

/// Which sensor axis is body forward (x), left (y) and up (z) (SPEC §1).
///
/// Applied first, to the raw sensor vectors. A yaw of the mount that is not
/// a multiple of 90° is left to [`crate::MountYaw`] after levelling.
///
/// The drive's ICM45686 reads +g on z at rest and its gyro z is CCW about up,
/// but its x axis points *backwards* and y to the right: as mounted, a_x
/// correlates with the RTK longitudinal acceleration at −0.87 and a_y with
/// the centripetal u·r at −0.90. The default mount-yaw fit finds α ≈ 174°
/// (x backwards, turned ~6° further), after which both correlate at +0.88 and
/// +0.90 (the real-drive test measures all of this).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AxisMap {
    /// Sensor axis pointing forward.
    pub body_x: SensorAxis,
    /// Sensor axis pointing left.
    pub body_y: SensorAxis,
    /// Sensor axis pointing up.
    pub body_z: SensorAxis,
}

impl Default for AxisMap {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl AxisMap {
    /// Sensor axes are body axes.
    pub const IDENTITY: Self = Self {
        body_x: SensorAxis::PlusX,
        body_y: SensorAxis::PlusY,
        body_z: SensorAxis::PlusZ,
    };

    fn matrix(&self) -> Matrix3<f64> {
        let [a, b, c] = [self.body_x.unit(), self.body_y.unit(), self.body_z.unit()];
        Matrix3::new(a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2])
    }

    /// Checks that the map is a proper rotation (distinct axes, right-handed).
    pub fn validate(&self) -> Result<(), ReplayError> {
        let det = self.matrix().determinant();
        if (det - 1.0).abs() < 1e-12 {
            Ok(())
        } else {
            Err(ReplayError::InvalidParameter {
                field: "axes".into(),
                value: det,
                allowed: "a right-handed permutation of the sensor axes (determinant +1)".into(),
            })
        }
    }

    /// Sensor-axis vector → body-axis vector. NaN components stay NaN only
    /// where they are used (a zero coefficient never touches a NaN).
    pub fn apply(&self, v: [f64; 3]) -> [f64; 3] {
        [self.body_x, self.body_y, self.body_z].map(|ax| {
            let u = ax.unit();
            (0..3).filter(|&i| u[i] != 0.0).map(|i| u[i] * v[i]).sum()
        })
    }
}

// ------------------------------------------------------------ repeats ----

/// What [`drop_repeats`] removed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RepeatsDropped {
    /// Rows whose six values equal the previous row's (a stale re-read).
    pub identical_values: usize,
    /// Rows with the previous row's time (dt = 0 cannot be integrated).
    pub same_time: usize,
}

/// Drops rows that repeat the previous row: the same time always; identical
/// accelerometer and gyro values (bitwise, so absent NaN axes compare equal)
/// when `identical_values` is set. The drive's capture re-reads a stale sample
/// on ~2 % of rows, with a fresh tick; six identical 3-decimal values by
/// chance are vanishingly unlikely with the sensor's noise.
pub fn drop_repeats(
    samples: &[RawImuSample],
    identical_values: bool,
) -> (Vec<RawImuSample>, RepeatsDropped) {
    let bits = |s: &RawImuSample| {
        let mut b = [0u64; 6];
        for i in 0..3 {
            b[i] = s.accel_mps2[i].to_bits();
            b[i + 3] = s.gyro_radps[i].to_bits();
        }
        b
    };
    let mut kept = Vec::with_capacity(samples.len());
    let mut dropped = RepeatsDropped::default();
    let mut prev: Option<&RawImuSample> = None;
    for s in samples {
        match prev {
            Some(p) if p.t_s == s.t_s => dropped.same_time += 1,
            Some(p) if identical_values && bits(p) == bits(s) => dropped.identical_values += 1,
            _ => kept.push(*s),
        }
        prev = Some(s);
    }
    (kept, dropped)
}

// ------------------------------------------------------ static window ----

/// How to find the static start used for levelling and gyro bias.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticDetect {
    /// Window length \[s\]. Default 5.0.
    pub window_s: f64,
    /// Search only the first this many seconds of the IMU log \[s\]. Default 60.
    pub max_search_s: f64,
    /// Largest per-axis accelerometer standard deviation in the window
    /// [m/s²]. Default 0.3 (the drive idles at 0.05–0.14: engine vibration).
    pub max_accel_std_mps2: f64,
    /// Largest per-axis gyro standard deviation in the window [rad/s].
    /// Default 0.1 (the drive idles at 0.001–0.046).
    pub max_gyro_std_radps: f64,
    /// Largest GNSS speed inside the window [m/s] (`--static-max-speed`).
    /// Default 0.5: a window the IMU finds quiet but the GNSS sees moving
    /// (a steady curve) is not static. The speed is the receiver velocity
    /// where the log has one, else the slope of a straight-line fit of the
    /// window's positions (noisy GNSS without velocity may need more).
    pub max_gnss_speed_mps: f64,
}

impl Default for StaticDetect {
    fn default() -> Self {
        Self {
            window_s: 5.0,
            max_search_s: 60.0,
            max_accel_std_mps2: 0.3,
            max_gyro_std_radps: 0.1,
            max_gnss_speed_mps: 0.5,
        }
    }
}

/// A static window found at the start of the log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticWindow {
    /// First sample index (inclusive).
    pub start: usize,
    /// Last sample index (exclusive).
    pub end: usize,
    /// Start time \[s\].
    pub t_start_s: f64,
    /// End time \[s\] (time of the last sample in the window).
    pub t_end_s: f64,
    /// Mean specific force [m/s²] (NaN for absent axes).
    pub accel_mean_mps2: [f64; 3],
    /// Mean angular rate [rad/s] — the gyro bias at rest (NaN for absent axes).
    pub gyro_mean_radps: [f64; 3],
    /// Largest per-axis accelerometer std [m/s²].
    pub accel_std_mps2: f64,
    /// Largest per-axis gyro std [rad/s].
    pub gyro_std_radps: f64,
}

fn mean_std(values: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let n = values.clone().count() as f64;
    let mean = values.clone().sum::<f64>() / n;
    let var = values.map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// Slides a window (in 0.5 s steps) over the first `max_search_s` of
/// `samples` and returns the first one whose per-axis accelerometer and gyro
/// standard deviations are all below the thresholds. Axes that are NaN
/// (absent) are skipped. No GNSS check: see [`find_static_window_checked`].
pub fn find_static_window(
    samples: &[RawImuSample],
    params: &StaticDetect,
) -> Result<StaticWindow, ReplayError> {
    find_static_window_checked(samples, params, |_, _| 0.0)
}

/// Per-axis mean and the largest per-axis std of a window (NaN axes skipped).
fn window_stats(w: &[RawImuSample]) -> ([f64; 3], [f64; 3], f64, f64) {
    let mut accel_mean = [f64::NAN; 3];
    let mut gyro_mean = [f64::NAN; 3];
    let (mut a_std, mut g_std) = (0.0_f64, 0.0_f64);
    for ax in 0..3 {
        if w.iter().all(|s| s.accel_mps2[ax].is_finite()) {
            let (m, s) = mean_std(w.iter().map(|s| s.accel_mps2[ax]));
            accel_mean[ax] = m;
            a_std = a_std.max(s);
        }
        if w.iter().all(|s| s.gyro_radps[ax].is_finite()) {
            let (m, s) = mean_std(w.iter().map(|s| s.gyro_radps[ax]));
            gyro_mean[ax] = m;
            g_std = g_std.max(s);
        }
    }
    (accel_mean, gyro_mean, a_std, g_std)
}

/// As [`find_static_window`], and the window must also be static by the
/// GNSS: `gnss_speed_mps(t_start, t_end)` (the largest GNSS speed in the
/// window, NaN when unknown) must not exceed
/// [`StaticDetect::max_gnss_speed_mps`]. Quiet windows the GNSS sees moving
/// are skipped; when no window passes and one was skipped, the error is
/// [`ReplayError::StaticWindowMoving`] naming the first such window and its
/// speed (a steady curve is quiet to the IMU but not static).
pub fn find_static_window_checked(
    samples: &[RawImuSample],
    params: &StaticDetect,
    gnss_speed_mps: impl Fn(f64, f64) -> f64,
) -> Result<StaticWindow, ReplayError> {
    // The quietest window seen, for the error message: (accel std, gyro std).
    let mut best = (f64::INFINITY, f64::INFINITY);
    let mut first_moving: Option<(f64, f64, f64)> = None;
    let score = |a: f64, g: f64| (a / params.max_accel_std_mps2).max(g / params.max_gyro_std_radps);
    let fail = |best: (f64, f64), moving: Option<(f64, f64, f64)>| match moving {
        Some((t_start_s, t_end_s, speed_mps)) => ReplayError::StaticWindowMoving {
            t_start_s,
            t_end_s,
            speed_mps,
            max_speed_mps: params.max_gnss_speed_mps,
        },
        None => ReplayError::NoStaticWindow {
            window_s: params.window_s,
            search_s: params.max_search_s,
            best_accel_std_mps2: best.0,
            best_gyro_std_radps: best.1,
            max_accel_std_mps2: params.max_accel_std_mps2,
            max_gyro_std_radps: params.max_gyro_std_radps,
        },
    };
    let Some(first) = samples.first() else {
        return Err(fail(best, None));
    };
    let t_first = first.t_s;
    let mut start = 0;
    while start < samples.len()
        && samples[start].t_s - t_first + params.window_s <= params.max_search_s + 1e-9
    {
        let t_start = samples[start].t_s;
        let end = samples[start..]
            .iter()
            .position(|s| s.t_s >= t_start + params.window_s)
            .map(|p| start + p);
        let Some(end) = end else { break };
        let (accel_mean, gyro_mean, a_std, g_std) = window_stats(&samples[start..end]);
        if score(a_std, g_std) < score(best.0, best.1) {
            best = (a_std, g_std);
        }
        if a_std <= params.max_accel_std_mps2 && g_std <= params.max_gyro_std_radps {
            let t_end = samples[end - 1].t_s;
            let speed = gnss_speed_mps(t_start, t_end);
            if speed.is_nan() || speed <= params.max_gnss_speed_mps {
                return Ok(StaticWindow {
                    start,
                    end,
                    t_start_s: t_start,
                    t_end_s: t_end,
                    accel_mean_mps2: accel_mean,
                    gyro_mean_radps: gyro_mean,
                    accel_std_mps2: a_std,
                    gyro_std_radps: g_std,
                });
            }
            first_moving.get_or_insert((t_start, t_end, speed));
        }
        let next_t = t_start + 0.5;
        start += samples[start..]
            .iter()
            .position(|s| s.t_s >= next_t)
            .unwrap_or(samples.len() - start);
    }
    Err(fail(best, first_moving))
}

// ------------------------------------------------------------ levelling ----

/// The rotation that levels the IMU: body-level vector = C · sensor-body vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Levelling {
    /// C = R_y(pitch) · R_x(roll), row-major.
    pub level_from_body: [[f64; 3]; 3],
    /// Rotation about body x that the mount adds \[rad\]: φ = atan2(f_y, f_z).
    pub roll_rad: f64,
    /// Rotation about body y that the mount adds \[rad\]: θ = atan2(−f_x, √(f_y² + f_z²)).
    pub pitch_rad: f64,
    /// |f̄|, the mean specific-force magnitude at rest [m/s²].
    pub gravity_norm_mps2: f64,
}

impl Levelling {
    /// No rotation (for logs without a z accelerometer).
    pub const NONE: Self = Self {
        level_from_body: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        roll_rad: 0.0,
        pitch_rad: 0.0,
        gravity_norm_mps2: f64::NAN,
    };

    /// From the mean specific force at rest f̄ (pointing up, +g on a level z).
    ///
    /// A sensor rolled by φ and pitched by θ (yaw 0) reads at rest
    /// f = |g| (−sin θ, sin φ cos θ, cos φ cos θ); inverting gives φ and θ, and
    /// C = R_y(θ) R_x(φ) maps f back onto (0, 0, |g|). Yaw of the mount cannot
    /// be seen from gravity: the axis map fixes it.
    pub fn from_gravity(accel_mean_mps2: [f64; 3]) -> Result<Self, ReplayError> {
        let [fx, fy, fz] = accel_mean_mps2;
        let norm = (fx * fx + fy * fy + fz * fz).sqrt();
        if !norm.is_finite() || norm < 1.0 {
            return Err(ReplayError::NoGravity { norm_mps2: norm });
        }
        let roll = portable::atan2(fy, fz);
        let pitch = portable::atan2(-fx, portable::hypot(fy, fz));
        let mut l = Self::from_roll_pitch(roll, pitch);
        l.gravity_norm_mps2 = norm;
        Ok(l)
    }

    /// From a roll φ and pitch θ (an AHRS's, in this type's convention:
    /// right-handed about body x forward and y left). `gravity_norm_mps2`
    /// is NaN (no reading).
    pub fn from_roll_pitch(roll: f64, pitch: f64) -> Self {
        let (sr, cr) = portable::sin_cos(roll);
        let (sp, cp) = portable::sin_cos(pitch);
        let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
        let ry = Matrix3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
        let c = ry * rx;
        let mut m = [[0.0; 3]; 3];
        for (i, row) in m.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = c[(i, j)];
            }
        }
        Self {
            level_from_body: m,
            roll_rad: roll,
            pitch_rad: pitch,
            gravity_norm_mps2: f64::NAN,
        }
    }

    /// Rotates a body-axis vector into the level frame.
    pub fn apply(&self, v: [f64; 3]) -> [f64; 3] {
        let m = &self.level_from_body;
        let c = Matrix3::new(
            m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2],
        );
        let r = c * Vector3::new(v[0], v[1], v[2]);
        [r[0], r[1], r[2]]
    }
}

// ------------------------------------------------------ block average ----

/// The result of [`block_average`].
#[derive(Debug, Clone, PartialEq)]
pub struct BlockAveraged<const N: usize> {
    /// Output times k / rate \[s\].
    pub t_s: Vec<f64>,
    /// Mean of each channel over the bin.
    pub values: Vec<[f64; N]>,
    /// Bins dropped for holding fewer than half the expected samples (the
    /// ends, and gaps in the log).
    pub sparse_bins_dropped: usize,
}

/// Decimates by block averaging (a boxcar anti-alias filter): bin k collects
/// the samples with t in [(k − ½)/rate, (k + ½)/rate) and is output at
/// t = k / rate as their mean. A bin is kept when it holds at least half the
/// expected count (`native_rate_hz / rate_hz`).
///
/// For a sine of frequency f sampled at fs and averaged over n samples, the
/// gain is |sin(π f n / fs) / (n sin(π f / fs))| (tested).
pub fn block_average<const N: usize>(
    t_s: &[f64],
    values: &[[f64; N]],
    native_rate_hz: f64,
    rate_hz: f64,
) -> BlockAveraged<N> {
    let expected = native_rate_hz / rate_hz;
    let mut out = BlockAveraged {
        t_s: Vec::new(),
        values: Vec::new(),
        sparse_bins_dropped: 0,
    };
    let bin_of = |t: f64| (t * rate_hz + 0.5).floor() as i64;
    let mut i = 0;
    let n = t_s.len().min(values.len());
    while i < n {
        let k = bin_of(t_s[i]);
        let mut sum = [0.0; N];
        let mut count = 0usize;
        while i < n && bin_of(t_s[i]) == k {
            for (s, v) in sum.iter_mut().zip(values[i]) {
                *s += v;
            }
            count += 1;
            i += 1;
        }
        if 2.0 * count as f64 >= expected {
            out.t_s.push(k as f64 / rate_hz);
            out.values.push(sum.map(|s| s / count as f64));
        } else {
            out.sparse_bins_dropped += 1;
        }
    }
    out
}

/// Median sample interval → rate \[Hz\] (robust to gaps and dropped repeats).
pub fn median_rate_hz(t_s: &[f64]) -> f64 {
    let mut dt: Vec<f64> = t_s
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 0.0)
        .collect();
    if dt.is_empty() {
        return f64::NAN;
    }
    dt.sort_by(f64::total_cmp);
    1.0 / dt[dt.len() / 2]
}

// ---------------------------------------------------------- mount yaw ----

/// The mount yaw α about the level z that best rotates the IMU's horizontal
/// specific force onto the reference body acceleration: the 2-D Procrustes
/// solution of min_α Σ |R(α) f_k − a_k|², α = atan2(Σ f × a, Σ f · a).
/// Returns None without pairs or when both sums vanish.
///
/// Gravity cannot see the yaw of a mount; the vehicle's own accelerations
/// (forward when speeding up, left in a left turn) can.
pub fn fit_mount_yaw(imu_xy: &[[f64; 2]], reference_xy: &[[f64; 2]]) -> Option<f64> {
    let (mut cross, mut dot) = (0.0, 0.0);
    for (f, a) in imu_xy.iter().zip(reference_xy) {
        cross += f[0] * a[1] - f[1] * a[0];
        dot += f[0] * a[0] + f[1] * a[1];
    }
    (cross != 0.0 || dot != 0.0).then(|| portable::atan2(cross, dot))
}

// ------------------------------------------------------------ heading ----

/// Integrates a yaw rate by the trapezoid rule from ψ = 0 (unwrapped) \[rad\].
pub fn integrate_yaw_rate(t_s: &[f64], r_radps: &[f64]) -> Vec<f64> {
    let mut psi = Vec::with_capacity(t_s.len());
    let mut acc = 0.0;
    for i in 0..t_s.len().min(r_radps.len()) {
        if i > 0 {
            acc += 0.5 * (r_radps[i - 1] + r_radps[i]) * (t_s[i] - t_s[i - 1]);
        }
        psi.push(acc);
    }
    psi
}

/// RTK course (clockwise from north) → ψ (counter-clockwise from east), wrapped.
pub fn psi_from_course(course_rad: f64) -> f64 {
    wrap_angle(FRAC_PI_2 - course_rad)
}

/// Unwraps a sequence of angles (each step taken as the wrapped difference).
pub fn unwrap_angles(psi_rad: &[f64]) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::with_capacity(psi_rad.len());
    for (i, &p) in psi_rad.iter().enumerate() {
        if i == 0 || !out[i - 1].is_finite() {
            out.push(p);
        } else {
            let prev: f64 = out[i - 1];
            out.push(prev + wrap_angle(p - prev));
        }
    }
    out
}

/// Linear interpolation of `y` at `t` (None outside [t_0, t_last]).
pub fn interpolate(ts: &[f64], ys: &[f64], t: f64) -> Option<f64> {
    let n = ts.len().min(ys.len());
    if n == 0 || !(ts[0]..=ts[n - 1]).contains(&t) {
        return None;
    }
    let j = ts[..n].partition_point(|&x| x < t);
    if j == 0 {
        return Some(ys[0]);
    }
    let w = (t - ts[j - 1]) / (ts[j] - ts[j - 1]);
    Some(ys[j - 1] + w * (ys[j] - ys[j - 1]))
}

// -------------------------------------------------------------- truth ----

fn central_diff(t: &[f64], y: &[f64], i: usize) -> f64 {
    let n = t.len();
    if n < 2 {
        return 0.0;
    }
    let (a, b) = if i == 0 {
        (0, 1)
    } else if i == n - 1 {
        (n - 2, n - 1)
    } else {
        (i - 1, i + 1)
    };
    (y[b] - y[a]) / (t[b] - t[a])
}

/// The reference track → [`TruthSample`]s (same times).
///
/// * x, y: the track's ENU position.
/// * ψ: the track's own heading if it has one; else the course of the
///   velocity, ψ = atan2(v_n, v_e) (= π/2 − course), while the speed is at
///   least `min_speed_mps`; held while slower; samples before the first fast
///   one take its heading (a car cannot turn in place). Course-as-heading
///   assumes forward driving and zero sideslip.
/// * u, v: the map velocity rotated into the body frame with that ψ
///   (so v ≈ 0 while moving, by construction of a course heading).
/// * r: central differences of the unwrapped ψ.
/// * ax, ay: central differences of the map velocity, rotated into the body
///   frame (planar kinematic acceleration, centripetal part included).
///
/// Velocities missing from the track are central differences of positions.
pub fn truth_from_track(track: &[TrackPoint], min_speed_mps: f64) -> Vec<TruthSample> {
    let t: Vec<f64> = track.iter().map(|p| p.t_s).collect();
    let xs: Vec<f64> = track.iter().map(|p| p.x_m).collect();
    let ys: Vec<f64> = track.iter().map(|p| p.y_m).collect();
    let vel: Vec<[f64; 2]> = (0..track.len())
        .map(|i| {
            let v = track[i].vel_enu_mps;
            if v[0].is_finite() && v[1].is_finite() {
                [v[0], v[1]]
            } else {
                [central_diff(&t, &xs, i), central_diff(&t, &ys, i)]
            }
        })
        .collect();
    let mut psi: Vec<f64> = vec![f64::NAN; track.len()];
    let mut held = f64::NAN;
    for i in 0..track.len() {
        let own = track[i].psi_rad;
        let speed = portable::hypot(vel[i][0], vel[i][1]);
        if own.is_finite() {
            held = own;
        } else if speed >= min_speed_mps {
            held = portable::atan2(vel[i][1], vel[i][0]);
        }
        psi[i] = held;
    }
    if let Some(first) = psi.iter().position(|p| p.is_finite()) {
        let v = psi[first];
        psi[..first].fill(v);
    }
    let psi_u = unwrap_angles(&psi);
    let ve: Vec<f64> = vel.iter().map(|v| v[0]).collect();
    let vn: Vec<f64> = vel.iter().map(|v| v[1]).collect();
    (0..track.len())
        .map(|i| {
            let p = psi[i];
            let [u, v] = body_from_map(p, vel[i]);
            let [ax, ay] = body_from_map(p, [central_diff(&t, &ve, i), central_diff(&t, &vn, i)]);
            TruthSample {
                t_s: t[i],
                x_m: xs[i],
                y_m: ys[i],
                psi_rad: wrap_angle(p),
                u_mps: u,
                v_mps: v,
                r_radps: central_diff(&t, &psi_u, i),
                ax_mps2: ax,
                ay_mps2: ay,
            }
        })
        .collect()
}

/// Linear interpolation of a truth stream at `t_s` (ψ by its wrapped
/// difference); None outside the stream's time span.
pub fn interpolate_truth(reference: &[TruthSample], t_s: f64) -> Option<TruthSample> {
    let n = reference.len();
    if n == 0 || !(reference[0].t_s..=reference[n - 1].t_s).contains(&t_s) {
        return None;
    }
    let j = reference.partition_point(|s| s.t_s < t_s);
    if j == 0 || reference[j].t_s == t_s {
        return Some(TruthSample {
            t_s,
            ..reference[j]
        });
    }
    let (a, b) = (&reference[j - 1], &reference[j]);
    let w = (t_s - a.t_s) / (b.t_s - a.t_s);
    let lerp = |x: f64, y: f64| x + w * (y - x);
    Some(TruthSample {
        t_s,
        x_m: lerp(a.x_m, b.x_m),
        y_m: lerp(a.y_m, b.y_m),
        psi_rad: wrap_angle(a.psi_rad + w * wrap_angle(b.psi_rad - a.psi_rad)),
        u_mps: lerp(a.u_mps, b.u_mps),
        v_mps: lerp(a.v_mps, b.v_mps),
        r_radps: lerp(a.r_radps, b.r_radps),
        ax_mps2: lerp(a.ax_mps2, b.ax_mps2),
        ay_mps2: lerp(a.ay_mps2, b.ay_mps2),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;
    use std::f64::consts::PI;

    fn sample(t: f64, a: [f64; 3], g: [f64; 3]) -> RawImuSample {
        RawImuSample {
            t_s: t,
            accel_mps2: a,
            gyro_radps: g,
            ahrs_psi_rad: f64::NAN,
            ahrs_roll_pitch_rad: [f64::NAN; 2],
        }
    }

    #[test]
    fn repeats_are_dropped() {
        let a = |t: f64, v: f64| sample(t, [v, 0.0, 9.8], [0.0, 0.0, v]);
        let rows = [
            a(0.0, 0.1),
            a(0.01, 0.2),
            a(0.019, 0.2),
            a(0.029, 0.3),
            a(0.029, 0.4),
            a(0.04, 0.2),
        ];
        let (kept, d) = drop_repeats(&rows, true);
        assert_eq!(
            d,
            RepeatsDropped {
                identical_values: 1,
                same_time: 1
            }
        );
        assert_eq!(
            kept.iter().map(|s| s.t_s).collect::<Vec<_>>(),
            [0.0, 0.01, 0.029, 0.04]
        );
        let (kept, d) = drop_repeats(&rows, false);
        assert_eq!((kept.len(), d.same_time, d.identical_values), (5, 1, 0));
    }

    #[test]
    fn levelling_a_synthetic_tilted_imu() {
        // A level IMU reads f = (0, 0, g) at rest and, while the vehicle
        // accelerates forward at 1 m/s² and turns at 0.2 rad/s,
        // f = (1, 0, g), ω = (0, 0, 0.2). Tilt it by a known mount rotation
        // M (sensor = M · level) and check that levelling from the rest
        // reading alone recovers the level readings.
        let g = 9.81;
        let (roll, pitch) = (0.03_f64, -0.116_f64);
        let (sr, cr) = portable::sin_cos(roll);
        let (sp, cp) = portable::sin_cos(pitch);
        let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
        let ry = Matrix3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
        let mount = (ry * rx).transpose(); // sensor_from_level
        let tilt = |v: [f64; 3]| {
            let r = mount * Vector3::new(v[0], v[1], v[2]);
            [r[0], r[1], r[2]]
        };
        let rest = tilt([0.0, 0.0, g]);
        // Hand check of the forward model: f = g (−sin θ, sin φ cos θ, cos φ cos θ).
        assert_abs_diff_eq!(rest[0], -g * portable::sin(pitch), epsilon = 1e-12);
        assert_abs_diff_eq!(
            rest[1],
            g * portable::sin(roll) * portable::cos(pitch),
            epsilon = 1e-12
        );
        let lev = Levelling::from_gravity(rest).unwrap();
        assert_abs_diff_eq!(lev.roll_rad, roll, epsilon = 1e-12);
        assert_abs_diff_eq!(lev.pitch_rad, pitch, epsilon = 1e-12);
        assert_abs_diff_eq!(lev.gravity_norm_mps2, g, epsilon = 1e-12);
        let l = lev.apply(rest);
        assert_abs_diff_eq!(l[0], 0.0, epsilon = 1e-12);
        assert_abs_diff_eq!(l[1], 0.0, epsilon = 1e-12);
        assert_abs_diff_eq!(l[2], g, epsilon = 1e-12);
        let moving = lev.apply(tilt([1.0, 0.0, g]));
        assert_abs_diff_eq!(moving[0], 1.0, epsilon = 1e-12);
        assert_abs_diff_eq!(moving[1], 0.0, epsilon = 1e-12);
        let w = lev.apply(tilt([0.0, 0.0, 0.2]));
        assert_abs_diff_eq!(w[2], 0.2, epsilon = 1e-12);
        assert_abs_diff_eq!(w[0], 0.0, epsilon = 1e-12);
    }

    #[test]
    fn levelling_the_drive_reading_by_hand() {
        // The drive at rest reads (1.1535, 0.3024, 9.8614) m/s²:
        // roll = atan2(0.3024, 9.8614) = 1.7565°, pitch = atan2(−1.1535, 9.8660) = −6.6686°.
        let lev = Levelling::from_gravity([1.1535, 0.3024, 9.8614]).unwrap();
        assert_abs_diff_eq!(lev.roll_rad.to_degrees(), 1.7565, epsilon = 1e-3);
        assert_abs_diff_eq!(lev.pitch_rad.to_degrees(), -6.6686, epsilon = 1e-3);
        assert!(matches!(
            Levelling::from_gravity([0.0, 0.0, 0.1]),
            Err(ReplayError::NoGravity { .. })
        ));
    }

    #[test]
    fn static_window_skips_motion_at_the_start() {
        // 100 Hz; the first 3 s vibrate (±1 m/s² square wave), then rest.
        let s: Vec<RawImuSample> = (0..2000)
            .map(|k| {
                let t = k as f64 / 100.0;
                let a = if t < 3.0 {
                    if k % 2 == 0 {
                        1.0
                    } else {
                        -1.0
                    }
                } else {
                    0.0
                };
                sample(t, [a, 0.1, 9.8], [0.0, 0.0, 0.003])
            })
            .collect();
        let w = find_static_window(&s, &StaticDetect::default()).unwrap();
        assert_abs_diff_eq!(w.t_start_s, 3.0, epsilon = 1e-9);
        assert_abs_diff_eq!(w.accel_mean_mps2[1], 0.1, epsilon = 1e-12);
        assert_abs_diff_eq!(w.gyro_mean_radps[2], 0.003, epsilon = 1e-12);
        let never = StaticDetect {
            max_search_s: 6.0,
            ..StaticDetect::default()
        };
        assert!(matches!(
            find_static_window(&s[..300], &never),
            Err(ReplayError::NoStaticWindow { .. })
        ));
    }

    #[test]
    fn block_average_of_a_ramp_is_exact_at_bin_centres() {
        // 100 Hz samples of y = 2 t + 1 → 20 Hz: an interior bin holds
        // t = kT − 0.02 … kT + 0.02 symmetrically, so its mean is y(kT).
        let t: Vec<f64> = (0..1000).map(|k| k as f64 / 100.0).collect();
        let v: Vec<[f64; 1]> = t.iter().map(|t| [2.0 * t + 1.0]).collect();
        let out = block_average(&t, &v, 100.0, 20.0);
        // Bins k = 0..=199 (t up to 9.99 → bin 200 holds 9.98, 9.99: 2 < 2.5 → dropped).
        assert_eq!(out.t_s.len(), 200);
        assert_eq!(out.sparse_bins_dropped, 1);
        for (t, v) in out.t_s.iter().zip(&out.values).skip(1) {
            assert_abs_diff_eq!(v[0], 2.0 * t + 1.0, epsilon = 1e-9);
        }
        // Bin 0 holds t = 0, 0.01, 0.02 only: mean 1.02.
        assert_abs_diff_eq!(out.values[0][0], 1.02, epsilon = 1e-12);
    }

    #[test]
    fn block_average_gain_on_a_sine() {
        // f = 10 Hz, fs = 100 Hz, n = 5: gain = sin(π/2) / (5 sin(π/10)) = 0.647214.
        let t: Vec<f64> = (0..2000).map(|k| k as f64 / 100.0).collect();
        let v: Vec<[f64; 1]> = t
            .iter()
            .map(|t| [portable::sin(2.0 * PI * 10.0 * t + 0.3)])
            .collect();
        let out = block_average(&t, &v, 100.0, 20.0);
        // Output k averages sin(2π·10·(kT + j/100) + 0.3), j = −2..=2, which is
        // gain · sin(πk + 0.3) = ±gain · sin 0.3 for every interior bin.
        let gain = 1.0 / (5.0 * portable::sin(PI / 10.0));
        assert_abs_diff_eq!(gain, 0.647_213_6, epsilon = 1e-6);
        for (k, v) in out
            .values
            .iter()
            .enumerate()
            .skip(1)
            .take(out.values.len() - 2)
        {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            assert_abs_diff_eq!(v[0], sign * gain * portable::sin(0.3f64), epsilon = 1e-9);
        }
        // A 1 Hz sine passes nearly unchanged: gain sin(π/20)/(5 sin(π/100)) = 0.9935.
        let v1: Vec<[f64; 1]> = t.iter().map(|t| [portable::cos(2.0 * PI * t)]).collect();
        let o1 = block_average(&t, &v1, 100.0, 20.0);
        let g1 = portable::sin(PI / 20.0) / (5.0 * portable::sin(PI / 100.0));
        // t = 1 s is a bin centre where cos peaks.
        assert_abs_diff_eq!(o1.values[20][0], g1, epsilon = 1e-9);
    }

    #[test]
    fn mount_yaw_fit_recovers_a_known_rotation() {
        // Body accelerations a_k; an IMU yawed by −α reads f_k = R(−α) a_k,
        // so R(α) f_k = a_k and the fit must return α.
        for alpha in [0.0, 0.5, PI, -2.0] {
            let a: Vec<[f64; 2]> = (0..50)
                .map(|k| {
                    [
                        portable::sin(k as f64 * 0.7),
                        portable::cos(k as f64 * 0.3) * 0.5,
                    ]
                })
                .collect();
            let f: Vec<[f64; 2]> = a
                .iter()
                .map(|v| vdbench_types::map_from_body(-alpha, *v))
                .collect();
            let got = fit_mount_yaw(&f, &a).unwrap();
            assert_abs_diff_eq!(wrap_angle(got - alpha), 0.0, epsilon = 1e-12);
        }
        assert!(fit_mount_yaw(&[], &[]).is_none());
    }

    #[test]
    fn yaw_integration_and_course_conversion() {
        let t = [0.0, 0.5, 1.0, 2.0];
        let r = [0.1, 0.1, 0.3, 0.3];
        let psi = integrate_yaw_rate(&t, &r);
        // 0.05, +0.1, +0.3.
        assert_abs_diff_eq!(psi[3], 0.05 + 0.1 + 0.3, epsilon = 1e-15);
        // North (course 0) is ψ = π/2; east (course 90°) ψ = 0; west ψ = π.
        assert_abs_diff_eq!(psi_from_course(0.0), FRAC_PI_2, epsilon = 1e-15);
        assert_abs_diff_eq!(psi_from_course(FRAC_PI_2), 0.0, epsilon = 1e-15);
        assert_abs_diff_eq!(psi_from_course(1.5 * PI), PI, epsilon = 1e-12);
        // Course 135° (south-east): ψ = −45°.
        assert_abs_diff_eq!(psi_from_course(0.75 * PI), -PI / 4.0, epsilon = 1e-12);
        let u = unwrap_angles(&[3.0, -3.0, -2.5]);
        assert_abs_diff_eq!(u[1], -3.0 + 2.0 * PI, epsilon = 1e-12);
        assert_abs_diff_eq!(u[2], -2.5 + 2.0 * PI, epsilon = 1e-12);
    }

    #[test]
    fn axis_map_permutes_and_rejects_mirrors() {
        let m = AxisMap {
            body_x: SensorAxis::PlusY,
            body_y: SensorAxis::MinusX,
            body_z: SensorAxis::PlusZ,
        };
        m.validate().unwrap();
        assert_eq!(m.apply([1.0, 2.0, 3.0]), [2.0, -1.0, 3.0]);
        let mirror = AxisMap {
            body_y: SensorAxis::MinusY,
            ..AxisMap::IDENTITY
        };
        assert!(mirror.validate().is_err());
        // An absent (NaN) axis does not leak into the others.
        let r = AxisMap::IDENTITY.apply([1.0, 2.0, f64::NAN]);
        assert_eq!(&r[..2], &[1.0, 2.0]);
    }

    fn tp(t: f64, x: f64, y: f64, ve: f64, vn: f64) -> TrackPoint {
        TrackPoint {
            t_s: t,
            x_m: x,
            y_m: y,
            z_m: 0.0,
            vel_enu_mps: [ve, vn, 0.0],
            psi_rad: f64::NAN,
            sigma_m: 0.01,
            quality: None,
        }
    }

    #[test]
    fn truth_on_a_circle() {
        // Counter-clockwise circle of radius 10 m at 2 m/s (r = 0.2 rad/s),
        // sampled at 4 Hz; the first two samples are at rest.
        let (rad, w) = (10.0, 0.2);
        let mut track = vec![
            tp(-0.5, 10.0, 0.0, 0.0, 0.0),
            tp(-0.25, 10.0, 0.0, 0.0, 0.0),
        ];
        for k in 0..100 {
            let t = k as f64 * 0.25;
            let a = w * t;
            track.push(tp(
                t,
                rad * portable::cos(a),
                rad * portable::sin(a),
                -rad * w * portable::sin(a),
                rad * w * portable::cos(a),
            ));
        }
        let truth = truth_from_track(&track, 1.0);
        // Held before motion: the first moving heading (north, ψ = π/2).
        assert_abs_diff_eq!(truth[0].psi_rad, FRAC_PI_2, epsilon = 1e-12);
        for s in &truth[3..truth.len() - 1] {
            let a = w * s.t_s;
            assert_abs_diff_eq!(s.psi_rad, wrap_angle(a + FRAC_PI_2), epsilon = 1e-9);
            assert_abs_diff_eq!(s.u_mps, 2.0, epsilon = 1e-9);
            assert_abs_diff_eq!(s.v_mps, 0.0, epsilon = 1e-9);
            assert_abs_diff_eq!(s.r_radps, w, epsilon = 1e-9);
            // Centripetal acceleration u·r = 0.4 m/s² to the left; central
            // differences of a rotating vector shrink it by sin(wh)/(wh), h = 0.25.
            let shrink = portable::sin(w * 0.25) / (w * 0.25);
            assert_abs_diff_eq!(s.ay_mps2, 0.4 * shrink, epsilon = 1e-9);
            assert_abs_diff_eq!(s.ax_mps2, 0.0, epsilon = 1e-9);
        }
        let mid = interpolate_truth(&truth, 10.125).unwrap();
        assert_abs_diff_eq!(
            mid.psi_rad,
            wrap_angle(w * 10.125 + FRAC_PI_2),
            epsilon = 1e-9
        );
        assert!(interpolate_truth(&truth, 1e6).is_none());
    }

    #[test]
    fn interpolation_across_the_wrap() {
        let a = TruthSample {
            t_s: 0.0,
            psi_rad: PI - 0.1,
            ..TruthSample::default()
        };
        let b = TruthSample {
            t_s: 1.0,
            psi_rad: -PI + 0.1,
            ..TruthSample::default()
        };
        let m = interpolate_truth(&[a, b], 0.5).unwrap();
        assert_abs_diff_eq!(m.psi_rad.abs(), PI, epsilon = 1e-12);
        assert_abs_diff_eq!(interpolate(&[0.0, 2.0], &[1.0, 3.0], 0.5).unwrap(), 1.5);
    }
}

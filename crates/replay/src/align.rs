//! Coarse alignment in motion from the fused GNSS alone: the IMU's yaw on
//! the vehicle (the mount yaw α, of any size — an IMU mounted backwards
//! included) and the vehicle's heading, found causally and without a
//! reference (issue 22, item 4).
//!
//! Gravity fixes roll and pitch; the yaw of a mount is seen only through the
//! vehicle's own accelerations. In the vehicle's level frame (forward, left)
//! the acceleration is (dv/dt, v·r): the rate of change of the GNSS speed v,
//! and the centripetal term from the speed and the levelled gyro yaw rate r
//! (a rate about the vertical does not depend on α). The levelled horizontal
//! specific force f measured in the IMU's level axes is that acceleration
//! turned by −α, so α is the 2-D Procrustes angle between the two series
//! ([`crate::frontend::fit_mount_yaw`]). Every quantity is a mean over a
//! window of ±H around a GNSS epoch, so the speed's derivative and the mean
//! force are the same low-pass of the motion; H is long enough that the
//! speed of a 1 Hz, metre-level receiver is a least-squares slope over
//! several fixes, not a difference of two.
//!
//! Causal by construction: the epochs are taken in time order and the
//! alignment is complete at the first epoch where α is known to within
//! [`AlignParams::max_yaw_sigma_rad`]; nothing after that epoch's window is
//! read, and the front end starts the estimators there.
//!
//! The heading at that time follows from the same epochs: the course of each
//! epoch minus the gyro-integrated heading change since the first sample,
//! averaged on the circle with the weight v², plus the gyro heading at the
//! end.

use vdbench_types::portable;
use vdbench_types::wrap_angle;

use crate::records::TrackPoint;
use crate::ReplayError;

/// Parameters of the coarse alignment (`--align-…`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlignParams {
    /// Half-width H of the window around each GNSS epoch \[s\]. Default 3.0:
    /// seven fixes of a 1 Hz receiver (the speed's σ is then about σ_fix/5
    /// per axis).
    pub half_window_s: f64,
    /// Only epochs at least this fast enter [m/s], when the fixes state no
    /// σ. Default 2.0 (below, the speed of noisy fixes is biased by their
    /// noise and the course is noise). Fixes with a σ use three standard
    /// errors of the window's speed instead, but never less than
    /// [`MIN_SPEED_FLOOR_MPS`]: a 1 Hz, 2.5 m receiver needs about this
    /// 2 m/s, an RTK one walking pace.
    pub min_speed_mps: f64,
    /// Complete once α's standard error is at most this \[rad\]. Default
    /// 15°: the coarse alignment has to decide the quadrant (an IMU turned
    /// sideways or mounted backwards), which 3σ = 45° does; the fine yaw
    /// follows, refined causally after that ([`Alignment::refined`]). A
    /// yaw error δα turns the measured acceleration by δα, an error of
    /// |a|·sin δα that the GNSS corrects at every fix.
    pub max_yaw_sigma_rad: f64,
    /// And at least this many epochs entered. Default 10.
    pub min_epochs: usize,
    /// The gyro heading is seeded once the heading's standard error is at
    /// most this \[rad\] (NaN before). Default 180°: at completion. A later,
    /// better seed helps the planar estimators, which fuse ψ, but es-ins
    /// (which only starts from ψ and corrects it) then runs without a
    /// heading until it comes; on the development drive a 5° threshold cost
    /// es-ins 0.65 → 0.82 m/s of velocity error (ESTIMATORS.md).
    pub max_heading_sigma_rad: f64,
}

impl Default for AlignParams {
    fn default() -> Self {
        Self {
            half_window_s: 3.0,
            min_speed_mps: 2.0,
            max_yaw_sigma_rad: 15f64.to_radians(),
            min_epochs: 10,
            max_heading_sigma_rad: std::f64::consts::PI,
        }
    }
}

impl AlignParams {
    /// Checks every value; errors name the option key.
    pub fn validate(&self) -> Result<(), ReplayError> {
        let bad = |field: &str, value: f64, allowed: &str| ReplayError::InvalidParameter {
            field: field.into(),
            value,
            allowed: allowed.into(),
        };
        if !(self.half_window_s.is_finite() && self.half_window_s > 0.0) {
            return Err(bad("align.half_window_s", self.half_window_s, "> 0 s"));
        }
        if !(self.min_speed_mps.is_finite() && self.min_speed_mps >= 0.0) {
            return Err(bad("align.min_speed_mps", self.min_speed_mps, "≥ 0 m/s"));
        }
        if !(self.max_yaw_sigma_rad.is_finite() && self.max_yaw_sigma_rad > 0.0) {
            return Err(bad(
                "align.max_yaw_sigma_deg",
                self.max_yaw_sigma_rad.to_degrees(),
                "> 0°",
            ));
        }
        if self.min_epochs < 3 {
            return Err(bad("align.min_epochs", self.min_epochs as f64, "≥ 3"));
        }
        Ok(())
    }
}

/// The levelled IMU stream the alignment reads (front-end rate).
#[derive(Debug, Clone, Copy)]
pub struct LevelledImu<'a> {
    /// Times \[s\], increasing.
    pub t_s: &'a [f64],
    /// Levelled horizontal specific force in the IMU's level axes [m/s²].
    pub f_xy_mps2: &'a [[f64; 2]],
    /// Levelled, de-biased yaw rate [rad/s].
    pub r_radps: &'a [f64],
    /// The yaw rate integrated from the first sample \[rad\].
    pub psi_gyro_rad: &'a [f64],
}

/// The result of [`align_in_motion`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Alignment {
    /// The mount yaw α: (a_x, a_y) of the IMU's level axes turned by α are
    /// the vehicle's (forward, left) \[rad\].
    pub mount_yaw_rad: f64,
    /// Its standard error at completion \[rad\].
    pub mount_yaw_sigma_rad: f64,
    /// The vehicle's heading ψ at `heading_t_s` (CCW from east) \[rad\]: the
    /// gyro heading's seed.
    pub heading_rad: f64,
    /// When the heading is known to [`AlignParams::max_heading_sigma_rad`]
    /// (at or after `t_done_s`; `t_done_s` itself when it never is) \[s\].
    pub heading_t_s: f64,
    /// The heading's standard error then \[rad\].
    pub heading_sigma_rad: f64,
    /// When the alignment is complete: the end of the last window read \[s\].
    pub t_done_s: f64,
    /// GNSS epochs that entered.
    pub epochs: usize,
    /// After completion, α refined causally: (from this time \[s\], α
    /// \[rad\], its σ \[rad\]) each time the σ has halved since the last
    /// entry, so the stream at time t is turned by what was known at t.
    pub refined: [(f64, f64, f64); MAX_REFINEMENTS],
    /// Entries of `refined` in use.
    pub refined_len: usize,
}

/// Most refinements of α after completion (each halves its σ).
pub const MAX_REFINEMENTS: usize = 6;

impl Alignment {
    /// α in force at `t_s` (the completion's before the first refinement).
    pub fn yaw_at(&self, t_s: f64) -> f64 {
        self.refined[..self.refined_len]
            .iter()
            .rev()
            .find(|r| t_s >= r.0)
            .map_or(self.mount_yaw_rad, |r| r.1)
    }
}

/// Velocity (east, north) at `t` from the fixes in [t − h, t + h]: the
/// receiver's where every fix there has one, else least-squares slopes.
pub(crate) fn window_velocity(track: &[TrackPoint], t: f64, h: f64) -> Option<[f64; 2]> {
    window_velocity_min(track, t, h, 3)
}

/// [`window_velocity`] with at least `min_fixes` fixes in the window.
pub(crate) fn window_velocity_min(
    track: &[TrackPoint],
    t: f64,
    h: f64,
    min_fixes: usize,
) -> Option<[f64; 2]> {
    let lo = track.partition_point(|p| p.t_s < t - h - 1e-9);
    let hi = track.partition_point(|p| p.t_s <= t + h + 1e-9);
    let w = &track[lo..hi];
    if w.len() < min_fixes.max(2) {
        return None;
    }
    if w.iter()
        .all(|p| p.vel_enu_mps[0].is_finite() && p.vel_enu_mps[1].is_finite())
    {
        let n = w.len() as f64;
        let m = |c: usize| w.iter().map(|p| p.vel_enu_mps[c]).sum::<f64>() / n;
        return Some([m(0), m(1)]);
    }
    line_slopes(w, min_fixes.max(2))
}

/// A fix is an outlier only this far off the window's line, whatever its σ
/// \[m\]: a line over a few seconds cannot follow an accelerating or
/// turning vehicle to an RTK fix's centimetres (it is off by a·h²/6, metres
/// for a car), and an outlier worth dropping is a multipath or
/// wrong-ambiguity jump of many metres.
const OUTLIER_MIN_M: f64 = 5.0;

/// Most fixes a window's line fit drops as outliers.
const MAX_OUTLIERS_DROPPED: usize = 2;

/// Least-squares slopes (east, north) through the fixes of `w`, dropping
/// up to [`MAX_OUTLIERS_DROPPED`] fixes whose residual exceeds 4σ of their
/// own stated σ and [`OUTLIER_MIN_M`] (a multipath or wrong-ambiguity fix would otherwise turn a
/// window's velocity by metres per second); never below `min_fixes`.
fn line_slopes(w: &[TrackPoint], min_fixes: usize) -> Option<[f64; 2]> {
    let mut keep = vec![true; w.len()];
    for round in 0..=MAX_OUTLIERS_DROPPED {
        let used: Vec<&TrackPoint> = w
            .iter()
            .zip(&keep)
            .filter(|(_, k)| **k)
            .map(|(p, _)| p)
            .collect();
        let n = used.len() as f64;
        let tm = used.iter().map(|p| p.t_s).sum::<f64>() / n;
        let stt: f64 = used.iter().map(|p| portable::sq(p.t_s - tm)).sum();
        if stt <= 0.0 {
            return None;
        }
        let fit = |f: fn(&TrackPoint) -> f64| {
            let m = used.iter().map(|p| f(p)).sum::<f64>() / n;
            let b = used.iter().map(|p| (p.t_s - tm) * (f(p) - m)).sum::<f64>() / stt;
            (m, b)
        };
        let (fx, fy) = (fit(|p| p.x_m), fit(|p| p.y_m));
        // The worst residual against its own σ (fixes without one: none dropped).
        let worst = w
            .iter()
            .enumerate()
            .filter(|(i, p)| keep[*i] && p.sigma_m.is_finite() && p.sigma_m > 0.0)
            .map(|(i, p)| {
                let dx = p.x_m - (fx.0 + fx.1 * (p.t_s - tm));
                let dy = p.y_m - (fy.0 + fy.1 * (p.t_s - tm));
                (i, portable::hypot(dx, dy) / p.sigma_m)
            })
            .max_by(|a, b| a.1.total_cmp(&b.1));
        match worst {
            Some((i, z))
                if z > 4.0
                    && z * w[i].sigma_m > OUTLIER_MIN_M
                    && used.len() > min_fixes
                    && round < MAX_OUTLIERS_DROPPED =>
            {
                keep[i] = false;
            }
            _ => return Some([fx.1, fy.1]),
        }
    }
    None
}

/// `k` standard errors of the speed of a least-squares line through the
/// fixes `w` from their stated σ (the largest): k √2 σ / √Σ(t − t̄)² (two
/// axes: about √2 times one slope's). None without a σ > 0 or without two
/// distinct times.
pub(crate) fn line_speed_sigmas_mps(w: &[TrackPoint], k: f64) -> Option<f64> {
    let sigma = w
        .iter()
        .map(|p| p.sigma_m)
        .filter(|s| s.is_finite())
        .fold(0.0, f64::max);
    if w.len() < 2 || sigma <= 0.0 {
        return None;
    }
    let n = w.len() as f64;
    let tm = w.iter().map(|p| p.t_s).sum::<f64>() / n;
    let stt: f64 = w.iter().map(|p| portable::sq(p.t_s - tm)).sum();
    (stt > 0.0).then(|| k * std::f64::consts::SQRT_2 * sigma / stt.sqrt())
}

/// The slowest speed an epoch at `t` may have (see [`AlignParams::min_speed_mps`]).
fn min_speed_mps(gnss: &[TrackPoint], t: f64, h: f64, p: &AlignParams) -> f64 {
    let lo = gnss.partition_point(|q| q.t_s < t - h - 1e-9);
    let hi = gnss.partition_point(|q| q.t_s <= t + h + 1e-9);
    line_speed_sigmas_mps(&gnss[lo..hi], 3.0)
        .map_or(p.min_speed_mps, |s| s.max(MIN_SPEED_FLOOR_MPS))
}

/// The lowest speed floor of the alignment's epochs [m/s]: below it a
/// walker's course wanders with every step.
pub const MIN_SPEED_FLOOR_MPS: f64 = 0.5;

/// Means of the stream over [a, b]: (f_x, f_y, r, ψ_gyro at the middle).
fn imu_means(imu: &LevelledImu<'_>, a: f64, b: f64) -> Option<([f64; 2], f64, f64)> {
    let lo = imu.t_s.partition_point(|&t| t < a);
    let hi = imu.t_s.partition_point(|&t| t <= b);
    if hi <= lo + 1 {
        return None;
    }
    let n = (hi - lo) as f64;
    let mut f = [0.0; 2];
    let mut r = 0.0;
    for i in lo..hi {
        f[0] += imu.f_xy_mps2[i][0];
        f[1] += imu.f_xy_mps2[i][1];
        r += imu.r_radps[i];
    }
    let mid = imu.t_s.partition_point(|&t| t < 0.5 * (a + b)).min(hi - 1);
    Some(([f[0] / n, f[1] / n], r / n, imu.psi_gyro_rad[mid]))
}

/// One GNSS epoch's window: the vehicle-frame acceleration, the mean
/// force, the course and the gyro heading.
struct Epoch {
    accel_fwd_left: [f64; 2],
    force_xy: [f64; 2],
    speed_mps: f64,
    course_rad: f64,
    psi_gyro_rad: f64,
}

fn epoch_at(imu: &LevelledImu<'_>, gnss: &[TrackPoint], t: f64, p: &AlignParams) -> Option<Epoch> {
    let h = p.half_window_s;
    let v = window_velocity(gnss, t, h)?;
    let speed = portable::hypot(v[0], v[1]);
    if speed < min_speed_mps(gnss, t, h, p) {
        return None;
    }
    // dv/dt from the speeds a window either side (each a slope over ±h):
    // the mean acceleration over about [t − 1.5h, t + 1.5h], which is where
    // the force is averaged too.
    let before = window_velocity(gnss, t - h, h)?;
    let after = window_velocity(gnss, t + h, h)?;
    let dv = portable::hypot(after[0], after[1]) - portable::hypot(before[0], before[1]);
    let (f, r, psi_gyro) = imu_means(imu, t - 1.5 * h, t + 1.5 * h)?;
    Some(Epoch {
        accel_fwd_left: [dv / (2.0 * h), speed * r],
        force_xy: f,
        speed_mps: speed,
        course_rad: portable::atan2(v[1], v[0]),
        psi_gyro_rad: psi_gyro,
    })
}

/// Smallest RMS acceleration about the mean the yaw fit needs [m/s²].
const MIN_EXCITATION_MPS2: f64 = 0.1;
/// Smallest residual per degree of freedom the yaw's σ assumes [m/s²].
const RESIDUAL_FLOOR_MPS2: f64 = 0.02;

/// The heading offset's memory, in GNSS epochs (an exponential forgetting).
const HEADING_MEMORY_EPOCHS: f64 = 10.0;

/// Running Procrustes sums and the heading's circular mean.
#[derive(Default)]
struct Sums {
    cross: f64,
    dot: f64,
    ff: f64,
    aa: f64,
    f_sum: [f64; 2],
    a_sum: [f64; 2],
    heading_c: f64,
    heading_s: f64,
    heading_w: f64,
    heading_w2: f64,
    n: usize,
}

impl Sums {
    fn add(&mut self, e: &Epoch) {
        let (f, a) = (e.force_xy, e.accel_fwd_left);
        self.cross += f[0] * a[1] - f[1] * a[0];
        self.dot += f[0] * a[0] + f[1] * a[1];
        self.ff += f[0] * f[0] + f[1] * f[1];
        self.aa += a[0] * a[0] + a[1] * a[1];
        for i in 0..2 {
            self.f_sum[i] += f[i];
            self.a_sum[i] += a[i];
        }
        // The heading offset ψ − ψ_gyro, weighted by v² (the course's error
        // falls as 1/v) and forgetting older epochs (the gyro's bias, left
        // in when the log starts in motion, drifts ψ_gyro between them).
        let w = e.speed_mps * e.speed_mps;
        let (s, c) = portable::sin_cos(e.course_rad - e.psi_gyro_rad);
        let keep = portable::exp(-1.0 / HEADING_MEMORY_EPOCHS);
        self.heading_c = keep * self.heading_c + w * c;
        self.heading_s = keep * self.heading_s + w * s;
        self.heading_w = keep * self.heading_w + w;
        self.heading_w2 = keep * self.heading_w2 + w * w;
        self.n += 1;
    }

    /// The heading offset ψ − ψ_gyro and its standard error: the circular
    /// standard deviation √(−2 ln R̄) of the weighted courses over the
    /// effective count (Σw)²/Σw², inflated by √k for the k-fold overlap.
    fn heading_offset(&self, overlap: f64) -> (f64, f64) {
        let r = portable::hypot(self.heading_c, self.heading_s) / self.heading_w.max(1e-300);
        let spread = (-2.0 * portable::ln(r.clamp(1e-12, 1.0))).sqrt();
        let se = spread * self.heading_w2.sqrt() / self.heading_w.max(1e-300) * overlap.sqrt();
        (portable::atan2(self.heading_s, self.heading_c), se)
    }

    /// α and its standard error, about the means: a constant force offset
    /// (a levelling made on a sloped parking spot leaks g·sin θ into the
    /// horizontal axes; an accelerometer bias) drops out. The residual
    /// Σ|R(α) f̃ − ã|² = Σ|f̃|² + Σ|ã|² − 2 √(cross² + dot²) over 2n − 3
    /// degrees of freedom, divided by the excitation Σ|ã|², inflated by the
    /// k-fold overlap of the windows.
    fn yaw(&self, overlap: f64) -> Option<(f64, f64)> {
        let n = self.n as f64;
        let (fm, am) = (self.f_sum.map(|v| v / n), self.a_sum.map(|v| v / n));
        let cross = self.cross - n * (fm[0] * am[1] - fm[1] * am[0]);
        let dot = self.dot - n * (fm[0] * am[0] + fm[1] * am[1]);
        let ff = self.ff - n * (fm[0] * fm[0] + fm[1] * fm[1]);
        let aa = self.aa - n * (am[0] * am[0] + am[1] * am[1]);
        // A constant acceleration (a steady circle) has no excitation about
        // its mean: below 0.1 m/s² RMS the fit is not attempted.
        if (cross == 0.0 && dot == 0.0) || aa <= n * portable::sq(MIN_EXCITATION_MPS2) {
            return None;
        }
        // atan2(Σ f̃ × ã, Σ f̃ · ã): crate::frontend::fit_mount_yaw on the sums.
        let alpha = portable::atan2(cross, dot);
        let dof = (2 * self.n).saturating_sub(3).max(1) as f64;
        // Exact data would claim a zero error: the residual never counts as
        // less than a MEMS accelerometer's noise over a window.
        let resid = (ff + aa - 2.0 * portable::hypot(cross, dot))
            .max(dof * portable::sq(RESIDUAL_FLOOR_MPS2));
        let sigma = (resid / dof / aa * overlap).sqrt();
        Some((alpha, sigma))
    }
}

/// Aligns in motion from `t_from_s` on: the first GNSS epoch at which α is
/// known to within [`AlignParams::max_yaw_sigma_rad`]. `fixed_yaw_rad`
/// skips the yaw test (the user stated the mount): the alignment is then
/// complete once `min_epochs` moving epochs give the heading.
pub fn align_in_motion(
    imu: &LevelledImu<'_>,
    gnss: &[TrackPoint],
    t_from_s: f64,
    fixed_yaw_rad: Option<f64>,
    p: &AlignParams,
) -> Result<Alignment, ReplayError> {
    p.validate()?;
    let mut sums = Sums::default();
    let rate = gnss_rate_hz(gnss);
    let overlap = (3.0 * p.half_window_s * rate).max(1.0);
    let t_last = imu.t_s.last().copied().unwrap_or(f64::NAN);
    let mut best_sigma = f64::INFINITY;
    let mut done: Option<Alignment> = None;
    let mut heading_seeded = false;
    let reach = 2.0 * p.half_window_s;
    for fix in gnss.iter().filter(|f| f.t_s - reach >= t_from_s) {
        if fix.t_s + reach > t_last {
            break;
        }
        let Some(e) = epoch_at(imu, gnss, fix.t_s, p) else {
            continue;
        };
        sums.add(&e);
        if sums.n < p.min_epochs {
            continue;
        }
        let (alpha, sigma) = match fixed_yaw_rad {
            Some(a) => (a, 0.0),
            None => match sums.yaw(overlap) {
                Some(y) => y,
                None => continue,
            },
        };
        best_sigma = best_sigma.min(sigma);
        let t_read = fix.t_s + reach;
        let end = imu.t_s.partition_point(|&t| t <= t_read).saturating_sub(1);
        let (offset, heading_se) = sums.heading_offset(overlap);
        let heading_now = wrap_angle(offset + imu.psi_gyro_rad[end]);
        match done.as_mut() {
            None if sigma <= p.max_yaw_sigma_rad => {
                done = Some(Alignment {
                    mount_yaw_rad: wrap_angle(alpha),
                    mount_yaw_sigma_rad: sigma,
                    heading_rad: heading_now,
                    heading_t_s: imu.t_s[end],
                    heading_sigma_rad: heading_se,
                    t_done_s: imu.t_s[end],
                    epochs: sums.n,
                    refined: [(f64::NAN, f64::NAN, f64::NAN); MAX_REFINEMENTS],
                    refined_len: 0,
                });
                heading_seeded = heading_se <= p.max_heading_sigma_rad;
            }
            Some(a) => {
                if !heading_seeded {
                    a.heading_rad = heading_now;
                    a.heading_t_s = imu.t_s[end];
                    a.heading_sigma_rad = heading_se;
                    heading_seeded = heading_se <= p.max_heading_sigma_rad;
                }
                let last = match a.refined_len {
                    0 => a.mount_yaw_sigma_rad,
                    k => a.refined[k - 1].2,
                };
                if fixed_yaw_rad.is_none() && a.refined_len < MAX_REFINEMENTS && sigma <= 0.5 * last
                {
                    a.refined[a.refined_len] = (t_read, wrap_angle(alpha), sigma);
                    a.refined_len += 1;
                }
            }
            None => {}
        }
    }
    if let Some(a) = done {
        return Ok(a);
    }
    Err(ReplayError::AlignmentFailed {
        epochs: sums.n,
        best_sigma_deg: best_sigma.to_degrees(),
        max_sigma_deg: p.max_yaw_sigma_rad.to_degrees(),
        min_speed_mps: p.min_speed_mps,
    })
}

fn gnss_rate_hz(gnss: &[TrackPoint]) -> f64 {
    match (gnss.first(), gnss.last()) {
        (Some(a), Some(b)) if b.t_s > a.t_s => (gnss.len() - 1) as f64 / (b.t_s - a.t_s),
        _ => 1.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vdbench_types::map_from_body;

    /// A vehicle that accelerates, turns left, brakes, turns right, with an
    /// IMU turned by `alpha` on it; exact GNSS at `gnss_hz` (no velocity).
    fn drive(alpha: f64, gnss_hz: f64) -> (Vec<f64>, Vec<[f64; 2]>, Vec<f64>, Vec<TrackPoint>) {
        let dt = 0.05;
        let (mut x, mut y, mut psi, mut v) = (0.0, 0.0, 0.3_f64, 0.0_f64);
        let (mut t, mut f, mut r) = (vec![], vec![], vec![]);
        let mut track = vec![];
        let n = (120.0 / dt) as usize;
        for k in 0..=n {
            let tk = k as f64 * dt;
            let (a, w) = match tk {
                s if s < 10.0 => (1.0, 0.0),
                s if s < 30.0 => (0.0, 0.15),
                s if s < 40.0 => (-0.5, 0.0),
                s if s < 60.0 => (0.2, -0.2),
                _ => (0.0, 0.1 * portable::sin(0.2 * tk)),
            };
            // IMU force in the IMU's level axes: the body acceleration turned by −α.
            f.push(map_from_body(-alpha, [a, v * w]));
            r.push(w);
            t.push(tk);
            if (tk * gnss_hz).fract().abs() < 1e-6 || (tk * gnss_hz).fract() > 1.0 - 1e-6 {
                track.push(TrackPoint {
                    t_s: tk,
                    x_m: x,
                    y_m: y,
                    z_m: 0.0,
                    vel_enu_mps: [f64::NAN; 3],
                    psi_rad: f64::NAN,
                    sigma_m: f64::NAN,
                    quality: None,
                });
            }
            let (sp, cp) = portable::sin_cos(psi);
            x += v * cp * dt;
            y += v * sp * dt;
            psi += w * dt;
            v = (v + a * dt).max(0.0);
        }
        (t, f, r, track)
    }

    fn run(alpha: f64) -> Alignment {
        let (t, f, r, track) = drive(alpha, 1.0);
        let psi = crate::frontend::integrate_yaw_rate(&t, &r);
        let imu = LevelledImu {
            t_s: &t,
            f_xy_mps2: &f,
            r_radps: &r,
            psi_gyro_rad: &psi,
        };
        align_in_motion(&imu, &track, 0.0, None, &AlignParams::default()).unwrap()
    }

    #[test]
    fn finds_any_mount_yaw_including_backwards() {
        for deg in [0.0, 37.0, -90.0, 174.38, 180.0] {
            let a = run(f64::to_radians(deg));
            let err = wrap_angle(a.mount_yaw_rad - deg.to_radians()).to_degrees();
            // Exact data: the force is a mean over ±1.5 H and the speed's
            // derivative a difference of two ±H line fits, two different
            // smoothings of the same motion; at its speed steps they differ,
            // which costs up to 1.96° at completion here (measured).
            assert!(
                err.abs() < 2.5,
                "{deg}°: α = {:.2}°",
                a.mount_yaw_rad.to_degrees()
            );
            assert!(a.t_done_s < 40.0, "done at {}", a.t_done_s);
        }
    }

    #[test]
    fn heading_at_completion_is_the_vehicles() {
        let a = run(0.5);
        // ψ(t) = 0.3 + ∫ r dt; the yaw rate of the test is known in closed form
        // only piecewise, so compare with the integrated one.
        let (t, _, r, _) = drive(0.5, 1.0);
        let psi = crate::frontend::integrate_yaw_rate(&t, &r);
        let k = t.partition_point(|&x| x < a.t_done_s);
        let truth = 0.3 + psi[k];
        assert!(wrap_angle(a.heading_rad - truth).abs() < 2f64.to_radians());
    }

    #[test]
    fn refuses_when_never_moving_and_names_why() {
        let t: Vec<f64> = (0..2000).map(|k| f64::from(k) * 0.05).collect();
        let f = vec![[0.0, 0.0]; t.len()];
        let r = vec![0.0; t.len()];
        let track: Vec<TrackPoint> = (0..100)
            .map(|k| TrackPoint {
                t_s: f64::from(k),
                x_m: 0.0,
                y_m: 0.0,
                z_m: 0.0,
                vel_enu_mps: [f64::NAN; 3],
                psi_rad: f64::NAN,
                sigma_m: f64::NAN,
                quality: None,
            })
            .collect();
        let imu = LevelledImu {
            t_s: &t,
            f_xy_mps2: &f,
            r_radps: &r,
            psi_gyro_rad: &r,
        };
        let e = align_in_motion(&imu, &track, 0.0, None, &AlignParams::default()).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("--imu-mount-rpy-deg"), "{msg}");
        assert!(msg.contains("0 GNSS epochs"), "{msg}");
    }
}

//! The initialisation step of [`crate::process_drive`]: static, moving or
//! auto ([`InitMode`]); the maths is in [`crate::init`].

use crate::frontend::{find_static_window_checked, Levelling, StaticWindow};
use crate::init::{
    apply3, gnss_kinematics, gnss_kinematics_lsq, imu3d_from_body, moving_levelling,
    window_speed_mps, window_speed_noise_mps, InitUsed, Initialisation,
};
use crate::options::{AccelScale, FrontEndOptions, GyroBias, InitMode, LevelMode};
use crate::records::{RawImuSample, TrackPoint};
use crate::ReplayError;
use vdbench_types::portable;
use vdbench_types::GnssFix;

/// The GNSS stream in the span, times relative to t0.
pub(crate) struct GnssStream {
    /// The track in the span, relative times.
    pub(crate) track: Vec<TrackPoint>,
    pub(crate) fixes: Vec<GnssFix>,
    pub(crate) not_fixed: usize,
}

/// The front end's initialisation, internal form.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Init {
    pub(crate) used: InitUsed,
    pub(crate) window_s: [f64; 2],
    /// The static window (static only).
    pub(crate) window: Option<StaticWindow>,
    pub(crate) levelling: Option<Levelling>,
    /// Gyro bias in body axes, removed from the planar stream.
    pub(crate) gyro_bias: [f64; 3],
    pub(crate) accel_scale: f64,
    pub(crate) psi_rad: f64,
    pub(crate) vel_enu_mps: [f64; 3],
}

impl Init {
    pub(crate) fn public(&self, mount_yaw_rad: f64) -> Initialisation {
        let lev = self.levelling.unwrap_or(Levelling::NONE);
        let m = imu3d_from_body(&lev, mount_yaw_rad);
        Initialisation {
            used: self.used,
            window_s: self.window_s,
            roll_rad: lev.roll_rad,
            pitch_rad: lev.pitch_rad,
            psi_rad: self.psi_rad,
            vel_enu_mps: self.vel_enu_mps,
            gyro_bias_radps: apply3(&m, self.gyro_bias),
            accel_scale: self.accel_scale,
        }
    }
}

fn mean3(samples: &[RawImuSample], f: impl Fn(&RawImuSample) -> [f64; 3]) -> [f64; 3] {
    let n = samples.len().max(1) as f64;
    [0, 1, 2].map(|i| samples.iter().map(|s| f(s)[i]).sum::<f64>() / n)
}

/// Static, moving or auto ([`InitMode`]); `alpha` is the mount yaw the
/// moving levelling assumes.
pub(crate) fn initialise(
    imu: &[RawImuSample],
    gnss: &GnssStream,
    opts: &FrontEndOptions,
    gravity: f64,
    alpha: f64,
    notes: &mut Vec<String>,
) -> Result<Init, ReplayError> {
    let needs = opts.level == LevelMode::FromStaticStart
        || opts.gyro_bias == GyroBias::StaticMean
        || opts.accel_scale == AccelScale::ToNormalGravity;
    // The IMU decides what is still; the GNSS is a second opinion that
    // vetoes a window only when its speed is beyond its own noise.
    let speed = |a: f64, b: f64| {
        (window_speed_mps(&gnss.track, a, b) - window_speed_noise_mps(&gnss.track, a, b)).max(0.0)
    };
    let found = match opts.init {
        _ if !needs => None,
        InitMode::Moving => None,
        InitMode::Static => Some(find_static_window_checked(imu, &opts.static_detect, speed)?),
        InitMode::Auto => match find_static_window_checked(imu, &opts.static_detect, speed) {
            Ok(w) => Some(w),
            Err(
                e @ (ReplayError::NoStaticWindow { .. } | ReplayError::StaticWindowMoving { .. }),
            ) => {
                notes.push(format!("init auto: in motion, because {e}"));
                None
            }
            Err(e) => return Err(e),
        },
    };
    let mut init = match found {
        Some(w) => static_init(&w, opts, speed(w.t_start_s, w.t_end_s), notes)?,
        None if !needs => Init {
            used: InitUsed::Static,
            window_s: [f64::NAN; 2],
            window: None,
            levelling: None,
            gyro_bias: [0.0; 3],
            accel_scale: 1.0,
            psi_rad: f64::NAN,
            vel_enu_mps: [f64::NAN; 3],
        },
        None => moving_init(imu, gnss, opts, alpha, notes)?,
    };
    let k = gnss_kinematics(&gnss.track, init.window_s[0], init.window_s[1]);
    if let Some(k) = k {
        init.vel_enu_mps = k.vel_mid_enu_mps;
        let moving = portable::hypot(k.vel_mid_enu_mps[0], k.vel_mid_enu_mps[1]) >= 1.0;
        init.psi_rad = if moving { k.course_psi_rad } else { f64::NAN };
    }
    init.accel_scale = accel_scale(&init, opts, gravity, notes);
    if let Some(l) = &init.levelling {
        notes.push(format!(
            "levelled: roll {:.3}°, pitch {:.3}° (C = R_y(pitch)·R_x(roll))",
            l.roll_rad.to_degrees(),
            l.pitch_rad.to_degrees()
        ));
    }
    if opts.gyro_bias == GyroBias::StaticMean {
        let b = init.gyro_bias;
        notes.push(match init.used {
            InitUsed::Static => {
                format!("gyro bias removed: ({:.5}, {:.5}, {:.5}) rad/s", b[0], b[1], b[2])
            }
            _ => "gyro bias: none removed (in motion it cannot be told from the turn rate; left to the filter)".into(),
        });
    }
    Ok(init)
}

fn static_init(
    w: &StaticWindow,
    opts: &FrontEndOptions,
    speed_mps: f64,
    notes: &mut Vec<String>,
) -> Result<Init, ReplayError> {
    notes.push(format!(
        "static window {:.2}–{:.2} s: accel std ≤ {:.3} m/s², gyro std ≤ {:.4} rad/s, GNSS speed ≤ {:.3} m/s, mean f = ({:.4}, {:.4}, {:.4}) m/s²",
        w.t_start_s, w.t_end_s, w.accel_std_mps2, w.gyro_std_radps, speed_mps,
        w.accel_mean_mps2[0], w.accel_mean_mps2[1], w.accel_mean_mps2[2]
    ));
    let gyro_bias = match opts.gyro_bias {
        GyroBias::StaticMean => w
            .gyro_mean_radps
            .map(|b| if b.is_finite() { b } else { 0.0 }),
        GyroBias::None => [0.0; 3],
    };
    let levelling = match opts.level {
        LevelMode::FromStaticStart if w.accel_mean_mps2[2].is_finite() => {
            Some(Levelling::from_gravity(w.accel_mean_mps2)?)
        }
        LevelMode::FromStaticStart => {
            notes.push("no z accelerometer: levelling skipped (IMU assumed level)".into());
            None
        }
        LevelMode::None => None,
    };
    let a = w.accel_mean_mps2;
    Ok(Init {
        used: InitUsed::Static,
        window_s: [w.t_start_s, w.t_end_s],
        window: Some(*w),
        levelling,
        gyro_bias,
        // |f| at rest; turned into the scale by `accel_scale`.
        accel_scale: (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt(),
        psi_rad: f64::NAN,
        vel_enu_mps: [f64::NAN; 3],
    })
}

fn moving_init(
    imu: &[RawImuSample],
    gnss: &GnssStream,
    opts: &FrontEndOptions,
    alpha: f64,
    notes: &mut Vec<String>,
) -> Result<Init, ReplayError> {
    let t_a = imu[0]
        .t_s
        .max(gnss.track.first().map_or(f64::NAN, |p| p.t_s));
    let t_b = t_a + opts.moving_init.window_s;
    let w: Vec<RawImuSample> = imu
        .iter()
        .filter(|s| s.t_s >= t_a && s.t_s <= t_b)
        .copied()
        .collect();
    let unavailable = |detail: String| ReplayError::Unavailable {
        option: "init",
        detail,
    };
    // A receiver without velocity: line fits, not differences of fixes.
    let has_vel = gnss
        .track
        .iter()
        .filter(|p| p.t_s >= t_a && p.t_s <= t_b)
        .all(|p| p.vel_enu_mps[0].is_finite() && p.vel_enu_mps[1].is_finite());
    let k = if has_vel {
        gnss_kinematics(&gnss.track, t_a, t_b)
    } else {
        gnss_kinematics_lsq(&gnss.track, t_a, t_b)
    };
    let k = k.ok_or_else(|| {
        unavailable(format!(
            "in-motion initialisation over {t_a:.2}–{t_b:.2} s needs GNSS fixes spanning it (--moving-init-window)"
        ))
    })?;
    if w.len() < 2 {
        return Err(unavailable(format!(
            "in-motion initialisation: fewer than 2 IMU samples in {t_a:.2}–{t_b:.2} s"
        )));
    }
    // The force over the span the GNSS acceleration is the mean over.
    let span: Vec<RawImuSample> = w
        .iter()
        .filter(|s| s.t_s >= k.span_s[0] && s.t_s <= k.span_s[1])
        .copied()
        .collect();
    let f = mean3(if span.len() >= 2 { &span } else { &w }, |s| s.accel_mps2);
    let rp =
        [0, 1].map(|i| w.iter().map(|s| s.ahrs_roll_pitch_rad[i]).sum::<f64>() / w.len() as f64);
    let a = k.accel_body_level_mps2;
    let (levelling, used) = match opts.level {
        LevelMode::None => (None, InitUsed::MovingGnss),
        LevelMode::FromStaticStart if rp.iter().all(|v| v.is_finite()) => (
            Some(Levelling::from_roll_pitch(rp[0], rp[1])),
            InitUsed::MovingAhrs,
        ),
        LevelMode::FromStaticStart if f[2].is_finite() => {
            (Some(moving_levelling(f, a, alpha)?), InitUsed::MovingGnss)
        }
        LevelMode::FromStaticStart => {
            notes.push("no z accelerometer: levelling skipped (IMU assumed level)".into());
            (None, InitUsed::MovingGnss)
        }
    };
    notes.push(format!(
        "init in motion over {t_a:.2}–{t_b:.2} s: {}, GNSS acceleration ({:.3}, {:.3}, {:.3}) m/s² (forward, left, up), mean f = ({:.4}, {:.4}, {:.4}) m/s², mount yaw {:.2}°",
        match (used, &levelling) {
            (_, None) => "not levelled",
            (InitUsed::MovingAhrs, _) => "levelled from the log's roll_rad/pitch_rad",
            _ => "levelled from the mean specific force minus the GNSS acceleration",
        },
        a[0], a[1], a[2], f[0], f[1], f[2], alpha.to_degrees()
    ));
    // |g| seen by the accelerometer: gravity in body axes has the norm of
    // C·f̄ − ā_imu-level, which `moving_levelling` returns.
    let g_norm = match (used, &levelling) {
        (InitUsed::MovingGnss, Some(l)) => l.gravity_norm_mps2,
        _ => f64::NAN,
    };
    Ok(Init {
        used,
        window_s: [t_a, t_b],
        window: None,
        levelling,
        gyro_bias: [0.0; 3],
        accel_scale: g_norm,
        psi_rad: f64::NAN,
        vel_enu_mps: [f64::NAN; 3],
    })
}

/// Turns the |g| the accelerometer read (in `init.accel_scale`) into the
/// scale factor [`AccelScale`] asks for.
fn accel_scale(init: &Init, opts: &FrontEndOptions, gravity: f64, notes: &mut Vec<String>) -> f64 {
    let read = init.accel_scale;
    match opts.accel_scale {
        AccelScale::ToNormalGravity if read.is_finite() && read > 1.0 => {
            let s = gravity / read;
            notes.push(format!(
                "accelerometer scaled by {s:.5}: |g| read {read:.4} → gravity {gravity:.4} m/s²"
            ));
            s
        }
        AccelScale::ToNormalGravity => {
            notes.push("accelerometer scale left at 1 (no |g| reading: no z accelerometer, or levelled from an AHRS)".into());
            1.0
        }
        AccelScale::None => 1.0,
    }
}

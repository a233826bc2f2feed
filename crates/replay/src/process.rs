//! [`process_drive`]: the front end, one step per function (crate README,
//! "The front end"), and [`load_drive`]: import, then the front end. Each step's maths is tested in [`crate::frontend`] and
//! [`crate::init`]; this file wires them and writes the notes.

use std::path::Path;

use vdbench_types::portable;

use rand::Rng;
use vdbench_types::PortableNormal;
use vdbench_types::{map_from_body, wrap_angle, GnssFix, Imu3d, ImuSample, TruthSample};

use crate::align::{align_in_motion, AlignParams, Alignment, LevelledImu};
use crate::degrade::noise_rng;
use crate::drive::{
    detect_format, read_drive, DriveFormat, FrontEndReport, GnssSource, ReferenceTrack, ReplayData,
    RobotLog,
};
use crate::frontend::{
    block_average, drop_repeats, fit_mount_yaw, integrate_yaw_rate, interpolate, interpolate_truth,
    median_rate_hz, unwrap_angles, Levelling, RepeatsDropped,
};
use crate::geodesy::{normal_gravity_mps2, Geodetic, LocalTangentPlane};
use crate::init::{apply3, imu3d_from_body, InitUsed};
use crate::init_step::{initialise, GnssStream, Init};
use crate::options::{
    FrontEndOptions, GradeCompensation, HeadingSource, ImuRate, MountYaw, RepeatedRows,
};
use crate::records::{
    dedup_time, project, FixQuality, Position, PositionRecord, RawImuSample, Span, TrackPoint,
};
use crate::reference::reference_truth_in_span;
use crate::rtklib::STANDARD_GRAVITY_MPS2;
use crate::ReplayError;

/// Most levelling ↔ mount-yaw rounds of the in-motion initialisation.
const MAX_MOVING_PASSES: usize = 20;

/// IMU intervals the native rate is measured on (the first ones only, so
/// that the rate, and so the decimation, does not depend on what follows).
const RATE_PREFIX: usize = 2000;

/// Channels carried through levelling and decimation: levelled a_x, a_y,
/// r; the gyro-integrated ψ; the AHRS ψ; the body-axis specific force and
/// angular rate as measured (for `imu3d`).
const CH: usize = 11;

/// Loads a drive from `path` (a directory, or a file in it): detects the
/// format, imports it and runs the front end on the robot's data with its
/// GNSS as recorded; the reference (if any) comes back beside it, for the
/// scorer. See the crate docs.
pub fn load_drive(
    path: &Path,
    opts: &FrontEndOptions,
) -> Result<(ReplayData, Option<ReferenceTrack>), ReplayError> {
    opts.validate()?;
    let format = detect_format(path)?;
    let raw = read_drive(&format, opts.imu_time_base)?;
    let data = process_drive(&raw.robot_as_recorded(), opts)?;
    Ok((data, raw.reference_track()))
}

/// Runs the front end on the robot's data (the second half of
/// [`crate::load_drive`]). It reads nothing but `robot`: no reference, no
/// sample after the time an output depends on (issue 22). The options
/// named *oracle* are refused here; [`process_drive_oracle`] takes them.
pub fn process_drive(robot: &RobotLog, opts: &FrontEndOptions) -> Result<ReplayData, ReplayError> {
    process(robot, None, opts)
}

/// [`process_drive`] with the options named *oracle* allowed: they read
/// `oracle`, the reference (the mount yaw fitted to it over the whole log,
/// grade from it, its heading). Every note they write says ORACLE; an
/// estimate made this way is not evidence of what a robot can do online.
pub fn process_drive_oracle(
    robot: &RobotLog,
    oracle: &ReferenceTrack,
    opts: &FrontEndOptions,
) -> Result<ReplayData, ReplayError> {
    process(robot, Some(oracle), opts)
}

/// The first note: where the fused GNSS comes from.
fn gnss_source_note(source: &GnssSource) -> String {
    match source {
        GnssSource::AsRecorded => {
            "GNSS: as recorded (the receiver's fixes, rate, σ and velocity; nothing added)".into()
        }
        GnssSource::Degraded { recipe, seed } => format!(
            "GNSS: degraded from the log's RTK-grade track ({recipe}, seed {seed}); the estimators and the front end see only these fixes"
        ),
    }
}

fn oracle_needed(option: &'static str) -> ReplayError {
    ReplayError::Unavailable {
        option,
        detail: "this is an oracle option (it reads the reference): pass --oracle to allow it, and the log must have a reference".into(),
    }
}

fn process(
    robot: &RobotLog,
    oracle: Option<&ReferenceTrack>,
    opts: &FrontEndOptions,
) -> Result<ReplayData, ReplayError> {
    opts.validate()?;
    let mut notes = vec![gnss_source_note(&robot.gnss_source)];
    notes.extend(robot.notes.iter().cloned());
    let drop_identical = match opts.repeated_rows {
        RepeatedRows::Drop => true,
        RepeatedRows::Keep => false,
        RepeatedRows::DropInRawCaptures => matches!(robot.format, DriveFormat::RtklibTrio { .. }),
    };
    let (imu_all, repeats) = drop_repeats(&robot.imu, drop_identical);
    let span = common_span(&imu_all, &robot.gnss, opts, &mut notes)?;
    let tracks = project_gnss(robot, &mut notes);
    let plane = tracks.origin.map(LocalTangentPlane::new);
    let oracle_truth = oracle
        .map(|r| {
            reference_truth_in_span(r, plane.as_ref(), &tracks.gnss, span, opts, &mut Vec::new())
        })
        .transpose()?;
    let gnss = gnss_stream(&tracks.gnss, span, &mut notes);
    let imu_rel = imu_window(&imu_all, span, opts);
    imu_note(robot, &imu_rel, &repeats, &mut notes);
    if imu_rel.len() < 2 {
        return Err(no_overlap(&imu_all, &robot.gnss));
    }
    let gravity = tracks.origin.map_or(STANDARD_GRAVITY_MPS2, |o| {
        normal_gravity_mps2(o.lat_rad, o.height_m)
    });
    let native_rate = causal_rate_hz(&imu_rel);
    let ctx = Ctx {
        imu: &imu_rel,
        gnss: &gnss,
        opts,
        gravity,
        native_rate,
    };
    let (init, mut stream, mount) = match (opts.mount_yaw, &oracle_truth) {
        (MountYaw::OracleFitToReference { .. }, Some(truth)) => {
            oracle_mount(&ctx, truth, &mut notes)?
        }
        (MountYaw::OracleFitToReference { .. }, None) => return Err(oracle_needed("mount_yaw")),
        (MountYaw::Auto(p), _) => aligned_mount(&ctx, &p, false, &mut notes)?,
        (MountYaw::Fixed(p), _) => aligned_mount(&ctx, &p, true, &mut notes)?,
    };
    rotate_planar(&mut stream, &|t| mount.yaw_at(t));
    if opts.grade == GradeCompensation::OracleFromReference {
        let r = oracle.ok_or_else(|| oracle_needed("grade"))?;
        let track = project(&r.track, plane.as_ref());
        grade(&mut stream, &track, span.t0, gravity, &mut notes)?;
    }
    let (psi_out, heading_used, heading_seed_t_s) = heading(
        &stream,
        &imu_rel,
        &gnss,
        oracle_truth.as_deref(),
        mount.alignment.as_ref(),
        opts,
        &mut notes,
    )?;
    let start_s = [mount.start_s, init.window_s[1], 0.0]
        .into_iter()
        .filter(|t| t.is_finite())
        .fold(0.0, f64::max);
    notes.push(format!(
        "estimators start at {start_s:.2} s (the end of the alignment they need; no estimate before)"
    ));
    let (imu, imu_before_start): (Vec<ImuSample>, Vec<ImuSample>) =
        assemble(&stream, &psi_out, &init, mount.yaw_rad)
            .into_iter()
            .partition(|s| s.t_s >= start_s);
    let fixes: Vec<GnssFix> = gnss
        .fixes
        .iter()
        .filter(|f| f.t_s >= start_s)
        .copied()
        .collect();
    let report = FrontEndReport {
        imu_lines_read: robot.imu_lines_read,
        imu_boundary_lines_dropped: robot.imu_boundary_lines_dropped,
        imu_repeats_dropped: repeats.identical_values,
        imu_same_time_dropped: repeats.same_time,
        imu_native_rate_hz: native_rate,
        imu_mean_rate_hz: mean_rate(&imu_rel),
        imu_rate_hz: stream.rate_hz,
        static_window_s: init.window.map(|w| [w.t_start_s, w.t_end_s]),
        levelling: init.levelling,
        gyro_bias_radps: init.gyro_bias,
        accel_scale: init.accel_scale,
        gravity_mps2: gravity,
        heading_used,
        heading_seed_t_s,
        mount_yaw_rad: mount.yaw_rad,
        alignment: mount.alignment,
        gnss_fixes: fixes.len(),
        gnss_not_fixed: gnss.not_fixed,
        span_s: span.t_end - span.t0,
    };
    let initialisation = init.public(mount.yaw_rad);
    Ok(ReplayData {
        imu,
        gnss: fixes,
        imu_before_start,
        gnss_source: robot.gnss_source.clone(),
        origin: tracks.origin,
        estimates_start_s: start_s,
        notes,
        t0_s: span.t0,
        report,
        init: initialisation,
    })
}

/// What the initialisation and alignment steps share.
struct Ctx<'a> {
    imu: &'a [RawImuSample],
    gnss: &'a GnssStream,
    opts: &'a FrontEndOptions,
    gravity: f64,
    native_rate: f64,
}

impl Ctx<'_> {
    fn init(&self, alpha: f64, notes: &mut Vec<String>) -> Result<Init, ReplayError> {
        initialise(self.imu, self.gnss, self.opts, self.gravity, alpha, notes)
    }

    fn level(&self, init: &Init, notes: &mut Vec<String>) -> Result<Stream, ReplayError> {
        level_and_decimate(self.imu, init, self.opts, self.native_rate, notes)
    }
}

/// The mount as the front end found it.
struct Mount {
    /// α at the start (0 when the user fixed it).
    yaw_rad: f64,
    /// Whether α is the user's (no refinement).
    fixed: bool,
    alignment: Option<Alignment>,
    /// The latest time any alignment pass read \[s\].
    start_s: f64,
}

impl Mount {
    /// α in force at `t_s`: the alignment's, refined causally, unless fixed.
    fn yaw_at(&self, t_s: f64) -> f64 {
        match (&self.alignment, self.fixed) {
            (Some(a), false) => a.yaw_at(t_s),
            _ => self.yaw_rad,
        }
    }
}

/// The native IMU rate from the first [`RATE_PREFIX`] intervals only, so a
/// log cut later gives the same rate (and the same decimation bins).
fn causal_rate_hz(imu: &[RawImuSample]) -> f64 {
    let n = imu.len().min(RATE_PREFIX + 1);
    median_rate_hz(&imu[..n].iter().map(|s| s.t_s).collect::<Vec<_>>())
}

/// The in-motion coarse alignment on a levelled stream from `t_from_s` on.
fn align_stream(
    s: &Stream,
    t_from_s: f64,
    gnss: &GnssStream,
    fixed: bool,
    p: &AlignParams,
) -> Result<Alignment, ReplayError> {
    let f: Vec<[f64; 2]> = s.v.iter().map(|v| [v[0], v[1]]).collect();
    let r: Vec<f64> = s.v.iter().map(|v| v[2]).collect();
    let psi: Vec<f64> = s.v.iter().map(|v| v[3]).collect();
    let imu = LevelledImu {
        t_s: &s.t_s,
        f_xy_mps2: &f,
        r_radps: &r,
        psi_gyro_rad: &psi,
    };
    let from = if t_from_s.is_finite() { t_from_s } else { 0.0 };
    align_in_motion(&imu, &gnss.track, from, fixed.then_some(0.0), p)
}

/// Initialisation and mount from the robot's data alone: level (static or
/// in motion), then the in-motion coarse alignment for the mount yaw and
/// the heading. In motion the levelling needs α and α the levelling:
/// passes until α settles, the start being the latest time any pass read.
fn aligned_mount(
    ctx: &Ctx<'_>,
    p: &AlignParams,
    fixed: bool,
    notes: &mut Vec<String>,
) -> Result<(Init, Stream, Mount), ReplayError> {
    let mut scratch = Vec::new();
    let mut alpha = 0.0;
    let mut latest = f64::NEG_INFINITY;
    let mut init = ctx.init(alpha, &mut scratch)?;
    if init.used != InitUsed::Static && !fixed {
        for _ in 0..MAX_MOVING_PASSES {
            let s = ctx.level(&init, &mut scratch)?;
            let a = align_stream(&s, init.window_s[1], ctx.gnss, fixed, p)?;
            latest = latest.max(a.t_done_s);
            let converged = wrap_angle(a.mount_yaw_rad - alpha).abs() < 1e-3;
            alpha = a.mount_yaw_rad;
            init = ctx.init(alpha, &mut scratch)?;
            if converged {
                break;
            }
        }
    }
    let init = ctx.init(alpha, notes)?;
    let stream = ctx.level(&init, notes)?;
    let a = match align_stream(&stream, init.window_s[1], ctx.gnss, fixed, p) {
        Ok(a) => a,
        // A stated mount needs no alignment: without enough motion for the
        // heading the estimators start unaligned (ψ unknown) after the
        // initialisation.
        Err(e @ ReplayError::AlignmentFailed { .. }) if fixed => {
            notes.push(format!(
                "mount yaw fixed by the user's axes/mount; no in-motion heading alignment ({e}): ψ unknown at the start"
            ));
            let mount = Mount {
                yaw_rad: 0.0,
                fixed: true,
                alignment: None,
                start_s: init.window_s[1],
            };
            return Ok((init, stream, mount));
        }
        Err(e) => return Err(e),
    };
    let yaw = if fixed { 0.0 } else { a.mount_yaw_rad };
    notes.push(if fixed {
        format!(
            "mount yaw fixed by the user's axes/mount (no yaw fitted); heading aligned in motion from {} GNSS epochs by {:.2} s: ψ = {:.2}°",
            a.epochs,
            a.t_done_s,
            a.heading_rad.to_degrees()
        )
    } else {
        format!(
            "mount yaw aligned in motion from the GNSS (speed changes and turns against the levelled force, {} epochs ≥ {} m/s, no reference): α = {:.2}° ± {:.2}° by {:.2} s; heading then ψ = {:.2}°",
            a.epochs,
            p.min_speed_mps,
            a.mount_yaw_rad.to_degrees(),
            a.mount_yaw_sigma_rad.to_degrees(),
            a.t_done_s,
            a.heading_rad.to_degrees()
        )
    });
    let mount = Mount {
        yaw_rad: yaw,
        fixed,
        alignment: Some(a),
        start_s: latest.max(a.t_done_s),
    };
    Ok((init, stream, mount))
}

/// ORACLE: the mount yaw fitted to the reference over the whole log (the
/// behaviour before issue 22), iterated with the in-motion levelling.
fn oracle_mount(
    ctx: &Ctx<'_>,
    truth: &[TruthSample],
    notes: &mut Vec<String>,
) -> Result<(Init, Stream, Mount), ReplayError> {
    let mut alpha = 0.0;
    let mut scratch = Vec::new();
    let first = ctx.init(alpha, &mut scratch)?;
    if first.used != InitUsed::Static {
        let mut init = first;
        for _ in 0..MAX_MOVING_PASSES {
            let s = ctx.level(&init, &mut scratch)?;
            let a = oracle_mount_yaw(&s, truth, ctx.opts, &mut scratch);
            let converged = wrap_angle(a - alpha).abs() < 1e-6;
            alpha = a;
            if converged {
                break;
            }
            init = ctx.init(alpha, &mut scratch)?;
        }
    }
    let init = ctx.init(alpha, notes)?;
    let stream = ctx.level(&init, notes)?;
    let yaw = oracle_mount_yaw(&stream, truth, ctx.opts, notes);
    let mount = Mount {
        yaw_rad: yaw,
        fixed: true,
        alignment: None,
        start_s: init.window_s[1],
    };
    Ok((init, stream, mount))
}

fn no_overlap(imu: &[RawImuSample], gnss: &[PositionRecord]) -> ReplayError {
    let f = |v: Option<f64>| v.unwrap_or(f64::NAN);
    ReplayError::NoOverlap {
        imu_start_s: f(imu.first().map(|s| s.t_s)),
        imu_end_s: f(imu.last().map(|s| s.t_s)),
        gnss_start_s: f(gnss.first().map(|s| s.t_s)),
        gnss_end_s: f(gnss.last().map(|s| s.t_s)),
    }
}

/// The later of the two starts to the earlier of the two ends (and
/// `max_duration_s`).
fn common_span(
    imu: &[RawImuSample],
    gnss: &[PositionRecord],
    opts: &FrontEndOptions,
    notes: &mut Vec<String>,
) -> Result<Span, ReplayError> {
    let (Some(i0), Some(i1), Some(g0), Some(g1)) =
        (imu.first(), imu.last(), gnss.first(), gnss.last())
    else {
        return Err(no_overlap(imu, gnss));
    };
    let t0 = i0.t_s.max(g0.t_s);
    let mut t_end = i1.t_s.min(g1.t_s);
    if t_end <= t0 {
        return Err(no_overlap(imu, gnss));
    }
    if let Some(d) = opts.max_duration_s {
        t_end = t_end.min(t0 + d);
    }
    notes.push(format!(
        "common span: t0 = {t0:.3} s (IMU {:.3}–{:.3}, GNSS {:.3}–{:.3}), kept {:.3} s{}",
        i0.t_s,
        i1.t_s,
        g0.t_s,
        g1.t_s,
        t_end - t0,
        opts.max_duration_s
            .map_or_else(String::new, |d| format!(" (max_duration_s = {d})"))
    ));
    Ok(Span { t0, t_end })
}

/// The GNSS track in the map frame (absolute times).
struct Tracks {
    origin: Option<Geodetic>,
    gnss: Vec<TrackPoint>,
}

pub(crate) fn first_geodetic(records: &[PositionRecord]) -> Option<Geodetic> {
    records.iter().find_map(|r| match r.position {
        Position::Geodetic(g) => Some(g),
        Position::Local { .. } => None,
    })
}

/// Map frame: ENU at the first geodetic GNSS fix (local-x/y GNSS: its own frame).
fn project_gnss(robot: &RobotLog, notes: &mut Vec<String>) -> Tracks {
    let origin = first_geodetic(&robot.gnss);
    let plane = origin.map(LocalTangentPlane::new);
    if let Some(o) = origin {
        notes.push(format!(
            "map frame: ENU at lat {:.7}°, lon {:.7}°, h {:.3} m",
            o.lat_rad.to_degrees(),
            o.lon_rad.to_degrees(),
            o.height_m
        ));
    }
    let (gnss, gnss_dups) = dedup_time(project(&robot.gnss, plane.as_ref()));
    if gnss_dups > 0 {
        notes.push(format!("GNSS: {gnss_dups} rows at a repeated time dropped"));
    }
    Tracks { origin, gnss }
}

fn gnss_stream(track: &[TrackPoint], span: Span, notes: &mut Vec<String>) -> GnssStream {
    let kept: Vec<TrackPoint> = track
        .iter()
        .filter(|p| span.contains(p.t_s))
        .map(|p| TrackPoint {
            t_s: p.t_s - span.t0,
            ..*p
        })
        .collect();
    let fixes: Vec<GnssFix> = kept
        .iter()
        .map(|p| {
            let v = p.vel_enu_mps;
            GnssFix {
                t_s: p.t_s,
                x_m: p.x_m,
                y_m: p.y_m,
                vel_enu_mps: (v[0].is_finite() && v[1].is_finite()).then_some([v[0], v[1]]),
                sigma_m: (p.sigma_m.is_finite() && p.sigma_m > 0.0).then_some(p.sigma_m),
            }
        })
        .collect();
    let not_fixed = kept
        .iter()
        .filter(|p| p.quality.is_some_and(|q| q != FixQuality::Fix))
        .count();
    let mut sig: Vec<f64> = kept
        .iter()
        .map(|p| p.sigma_m)
        .filter(|s| s.is_finite())
        .collect();
    sig.sort_by(f64::total_cmp);
    let with_vel = fixes.iter().filter(|f| f.vel_enu_mps.is_some()).count();
    notes.push(format!(
        "GNSS: {} fixes, {} not RTK-fixed{}, {with_vel} with receiver velocity",
        fixes.len(),
        not_fixed,
        sig.get(sig.len() / 2)
            .map_or_else(String::new, |m| format!(", median σ {m:.4} m"))
    ));
    GnssStream {
        track: kept,
        fixes,
        not_fixed,
    }
}

/// The IMU in the span, relative times, in body axes: the axis map, then
/// the user's stated mount ([`FrontEndOptions::mount_rpy_rad`]).
fn imu_window(imu: &[RawImuSample], span: Span, opts: &FrontEndOptions) -> Vec<RawImuSample> {
    let mount = opts
        .mount_rpy_rad
        .map(|[r, p, y]| nalgebra::Rotation3::from_euler_angles(r, p, y).into_inner());
    let rot = |v: [f64; 3]| match &mount {
        // Absent axes (NaN) of a planar log are left out of the rotation.
        Some(m) => {
            let f = v.map(|c| if c.is_finite() { c } else { 0.0 });
            let o = m * nalgebra::Vector3::new(f[0], f[1], f[2]);
            [o[0], o[1], o[2]]
        }
        None => v,
    };
    imu.iter()
        .filter(|s| span.contains(s.t_s))
        .map(|s| RawImuSample {
            t_s: s.t_s - span.t0,
            accel_mps2: rot(opts.axes.apply(s.accel_mps2)),
            gyro_radps: rot(opts.axes.apply(s.gyro_radps)),
            ..*s
        })
        .collect()
}

fn mean_rate(imu: &[RawImuSample]) -> f64 {
    match (imu.first(), imu.last()) {
        (Some(a), Some(b)) if b.t_s > a.t_s => (imu.len() - 1) as f64 / (b.t_s - a.t_s),
        _ => f64::NAN,
    }
}

fn imu_note(raw: &RobotLog, imu: &[RawImuSample], r: &RepeatsDropped, notes: &mut Vec<String>) {
    let t: Vec<f64> = imu.iter().map(|s| s.t_s).collect();
    notes.push(format!(
        "IMU: {} lines, {} boundary lines unparsed, {} repeated rows dropped ({:.2} %), {} same-time rows dropped; {} samples kept, median rate {:.2} Hz, mean {:.2} Hz",
        raw.imu_lines_read,
        raw.imu_boundary_lines_dropped,
        r.identical_values,
        100.0 * r.identical_values as f64 / raw.imu.len().max(1) as f64,
        r.same_time,
        imu.len(),
        median_rate_hz(&t),
        mean_rate(imu)
    ));
}

/// The decimated stream: times, [`CH`] channels, its rate.
struct Stream {
    t_s: Vec<f64>,
    v: Vec<[f64; CH]>,
    rate_hz: f64,
    has_3d: bool,
    /// The gyro-integrated ψ at the native rate (the heading seed reads it).
    native_t_s: Vec<f64>,
    native_psi_gyro: Vec<f64>,
}

/// Levels, scales and de-biases every sample (planar channels), integrates
/// the gyro heading, and decimates per [`ImuRate`].
fn level_and_decimate(
    imu: &[RawImuSample],
    init: &Init,
    opts: &FrontEndOptions,
    native_rate: f64,
    notes: &mut Vec<String>,
) -> Result<Stream, ReplayError> {
    let rotation = init.levelling.unwrap_or(Levelling::NONE);
    let b = init.gyro_bias;
    let fill = |v: [f64; 3]| v.map(|c| if c.is_finite() { c } else { 0.0 });
    let t: Vec<f64> = imu.iter().map(|s| s.t_s).collect();
    let mut ch: Vec<[f64; CH]> = imu
        .iter()
        .map(|s| {
            // Absent axes (NaN) enter the rotation as 0 so they cannot
            // poison the present ones; with Levelling::NONE this is the identity.
            let f = fill(s.accel_mps2);
            let w = fill(s.gyro_radps);
            let a = rotation.apply(f);
            let g = rotation.apply([w[0] - b[0], w[1] - b[1], w[2] - b[2]]);
            let k = init.accel_scale;
            [
                a[0] * k,
                a[1] * k,
                g[2],
                0.0,
                s.ahrs_psi_rad,
                f[0],
                f[1],
                f[2],
                w[0],
                w[1],
                w[2],
            ]
        })
        .collect();
    let r: Vec<f64> = ch.iter().map(|c| c[2]).collect();
    let ahrs = unwrap_angles(&imu.iter().map(|s| s.ahrs_psi_rad).collect::<Vec<_>>());
    for ((c, p), a) in ch.iter_mut().zip(integrate_yaw_rate(&t, &r)).zip(ahrs) {
        c[3] = p;
        c[4] = a;
    }
    let native_psi_gyro: Vec<f64> = ch.iter().map(|c| c[3]).collect();
    // From the first sample only (causal): later absent axes enter as 0.
    let has_3d = imu.first().is_some_and(|s| {
        s.accel_mps2
            .iter()
            .chain(&s.gyro_radps)
            .all(|v| v.is_finite())
    });
    let rate = match opts.imu_rate {
        ImuRate::Native => None,
        ImuRate::Auto if native_rate < ImuRate::AUTO_NATIVE_BELOW_HZ => None,
        ImuRate::Auto => Some(ImuRate::AUTO_RATE_HZ),
        ImuRate::BlockAverage { rate_hz } if (rate_hz / native_rate - 1.0).abs() <= 0.01 => None,
        ImuRate::BlockAverage { rate_hz } if rate_hz > native_rate => {
            return Err(ReplayError::InvalidParameter {
                field: "imu_rate".into(),
                value: rate_hz,
                allowed: format!(
                    "at most this log's native IMU rate {native_rate:.2} Hz (block averaging only decimates), or `native`"
                ),
            })
        }
        ImuRate::BlockAverage { rate_hz } => Some(rate_hz),
    };
    Ok(match rate {
        None => {
            notes.push(format!(
                "IMU at its native rate {native_rate:.2} Hz (no decimation)"
            ));
            Stream {
                native_t_s: t.clone(),
                t_s: t,
                v: ch,
                rate_hz: native_rate,
                has_3d,
                native_psi_gyro,
            }
        }
        Some(rate_hz) => {
            let out = block_average(&t, &ch, native_rate, rate_hz);
            notes.push(format!(
                "decimated {native_rate:.2} Hz → {rate_hz} Hz by block averaging ({} output samples, {} sparse bins dropped)",
                out.t_s.len(),
                out.sparse_bins_dropped
            ));
            Stream {
                t_s: out.t_s,
                v: out.values,
                rate_hz,
                has_3d,
                native_t_s: t,
                native_psi_gyro,
            }
        }
    })
}

/// ORACLE: the mount yaw α fitted to the reference (0 when not fittable).
fn oracle_mount_yaw(
    s: &Stream,
    reference: &[TruthSample],
    opts: &FrontEndOptions,
    notes: &mut Vec<String>,
) -> f64 {
    let MountYaw::OracleFitToReference { min_speed_mps } = opts.mount_yaw else {
        return 0.0;
    };
    let (f, a): (Vec<[f64; 2]>, Vec<[f64; 2]>) = s
        .t_s
        .iter()
        .zip(&s.v)
        .filter_map(|(&t, v)| {
            interpolate_truth(reference, t)
                .filter(|r| portable::hypot(r.u_mps, r.v_mps) >= min_speed_mps)
                .map(|r| ([v[0], v[1]], [r.ax_mps2, r.ay_mps2]))
        })
        .unzip();
    match fit_mount_yaw(&f, &a) {
        Some(alpha) => {
            notes.push(format!(
                "ORACLE: mount yaw fitted to the reference over the whole log on {} samples ≥ {min_speed_mps} m/s: α = {:.2}° (a_x, a_y rotated by it)",
                f.len(),
                alpha.to_degrees()
            ));
            alpha
        }
        None => {
            notes.push("ORACLE: mount yaw not fitted (no moving reference samples): α = 0".into());
            0.0
        }
    }
}

/// Turns (a_x, a_y) of each sample by the mount yaw in force at its time.
fn rotate_planar(s: &mut Stream, alpha_at: &dyn Fn(f64) -> f64) {
    for (v, &t) in s.v.iter_mut().zip(&s.t_s) {
        let alpha = alpha_at(t);
        if alpha == 0.0 {
            continue;
        }
        let [x, y] = map_from_body(alpha, [v[0], v[1]]);
        v[0] = x;
        v[1] = y;
    }
}

/// Grade: in the body frame, so after the mount yaw.
fn grade(
    s: &mut Stream,
    tr: &[TrackPoint],
    t0: f64,
    gravity: f64,
    notes: &mut Vec<String>,
) -> Result<(), ReplayError> {
    let tt: Vec<f64> = tr.iter().map(|p| p.t_s - t0).collect();
    let vu: Vec<f64> = tr.iter().map(|p| p.vel_enu_mps[2]).collect();
    let vh: Vec<f64> = tr
        .iter()
        .map(|p| portable::hypot(p.vel_enu_mps[0], p.vel_enu_mps[1]))
        .collect();
    if vu.iter().all(|v| !v.is_finite()) {
        return Err(ReplayError::Unavailable {
            option: "grade",
            detail: "the reference has no vertical velocity (vu)".into(),
        });
    }
    let mut compensated = 0usize;
    for (v, &t) in s.v.iter_mut().zip(&s.t_s) {
        if let (Some(u), Some(h)) = (interpolate(&tt, &vu, t), interpolate(&tt, &vh, t)) {
            if h >= 1.0 && u.is_finite() {
                v[0] -= gravity * portable::sin(portable::atan2(u, h));
                compensated += 1;
            }
        }
    }
    notes.push(format!(
        "ORACLE: grade compensated from the reference on {compensated} of {} samples",
        s.t_s.len()
    ));
    Ok(())
}

/// ψ per [`HeadingSource`]: (ψ per output sample, the source used, the
/// gyro seed time or NaN). Causal: no ψ before the time it is known.
fn heading(
    s: &Stream,
    imu: &[RawImuSample],
    gnss: &GnssStream,
    oracle_truth: Option<&[TruthSample]>,
    alignment: Option<&Alignment>,
    opts: &FrontEndOptions,
    notes: &mut Vec<String>,
) -> Result<(Vec<f64>, HeadingSource, f64), ReplayError> {
    let n = s.t_s.len();
    match opts.heading {
        HeadingSource::None => Ok((vec![f64::NAN; n], HeadingSource::None, f64::NAN)),
        HeadingSource::Ahrs => {
            if imu.iter().all(|s| !s.ahrs_psi_rad.is_finite()) {
                return Err(ReplayError::Unavailable {
                    option: "heading",
                    detail: "the AHRS heading needs a psi_rad column in the IMU log".into(),
                });
            }
            notes.push("heading: the log's AHRS ψ".into());
            Ok((
                s.v.iter().map(|v| wrap_angle(v[4])).collect(),
                HeadingSource::Ahrs,
                f64::NAN,
            ))
        }
        HeadingSource::GyroSeededFromGnssCourse { min_speed_mps } => {
            let (seed_t, offset) = if let Some(a) = alignment {
                let at = interpolate(
                    &s.t_s,
                    &s.v.iter().map(|v| v[3]).collect::<Vec<_>>(),
                    a.heading_t_s,
                )
                .unwrap_or(0.0);
                notes.push(format!(
                    "heading: gyro z integrated, seeded by the in-motion alignment at {:.2} s (ψ = {:.2}° ± {:.2}°, the courses of its epochs weighted by v²); NaN before",
                    a.heading_t_s,
                    a.heading_rad.to_degrees(),
                    a.heading_sigma_rad.to_degrees()
                ));
                (a.heading_t_s, a.heading_rad - at)
            } else {
                // Velocity from a least-squares line over ±3 s of fixes (a
                // difference of two noisy fixes would read metres per second
                // at rest); the seed time is the end of that window.
                let h = AlignParams::default().half_window_s;
                let seed = gnss.track.iter().find_map(|p| {
                    crate::align::window_velocity(&gnss.track, p.t_s, h)
                        .filter(|v| portable::hypot(v[0], v[1]) >= min_speed_mps)
                        .map(|v| {
                            (
                                TrackPoint {
                                    t_s: p.t_s + h,
                                    ..*p
                                },
                                v,
                            )
                        })
                });
                let Some((p, v)) = seed else {
                    notes.push(format!(
                        "heading: GNSS speed never reaches {min_speed_mps} m/s: no seed, ψ = NaN"
                    ));
                    return Ok((vec![f64::NAN; n], HeadingSource::None, f64::NAN));
                };
                let course_psi = portable::atan2(v[1], v[0]);
                let at = interpolate(&s.native_t_s, &s.native_psi_gyro, p.t_s - h).unwrap_or(0.0);
                notes.push(format!(
                    "heading: gyro z integrated, seeded from the GNSS course (a line over ±{h} s of fixes) at {:.2} s ({:.2} m/s, ψ = {:.2}°); NaN before",
                    p.t_s,
                    portable::hypot(v[0], v[1]),
                    course_psi.to_degrees()
                ));
                (p.t_s, course_psi - at)
            };
            Ok((
                s.t_s
                    .iter()
                    .zip(&s.v)
                    .map(|(&t, v)| {
                        if t >= seed_t {
                            wrap_angle(v[3] + offset)
                        } else {
                            f64::NAN
                        }
                    })
                    .collect(),
                opts.heading,
                seed_t,
            ))
        }
        HeadingSource::OracleReference {
            noise_sigma_rad,
            seed,
        } => {
            let reference = oracle_truth.ok_or_else(|| oracle_needed("heading"))?;
            let mut rng = noise_rng(seed, "heading.reference");
            notes.push(format!(
                "heading: ORACLE: reference ψ + N(0, {noise_sigma_rad} rad) (seed {seed})"
            ));
            let psi = s
                .t_s
                .iter()
                .map(|&t| {
                    let w: f64 = rng.sample(PortableNormal);
                    interpolate_truth(reference, t)
                        .map_or(f64::NAN, |r| wrap_angle(r.psi_rad + noise_sigma_rad * w))
                })
                .collect();
            Ok((psi, opts.heading, f64::NAN))
        }
    }
}

/// The output samples: planar channels as levelled, `imu3d` as measured in
/// the IMU's vehicle axes (rotation M of [`imu3d_from_body`]).
/// The output samples: planar channels as levelled and turned by the mount
/// yaw in force at each time (refined causally), `imu3d` as measured in the
/// IMU's vehicle axes by the mount yaw at the start (rotation M of
/// [`imu3d_from_body`]): a 3D estimator refines the residual mount itself
/// (es-ins's mount states), and a stream whose axes jumped at each of the
/// front end's refinements would jump its attitude with them.
fn assemble(s: &Stream, psi: &[f64], init: &Init, mount_yaw_rad: f64) -> Vec<ImuSample> {
    let m = imu3d_from_body(&init.levelling.unwrap_or(Levelling::NONE), mount_yaw_rad);
    s.t_s
        .iter()
        .zip(&s.v)
        .zip(psi)
        .map(|((&t_s, v), &psi_rad)| ImuSample {
            t_s,
            psi_rad,
            r_radps: v[2],
            ax_mps2: v[0],
            ay_mps2: v[1],
            imu3d: s.has_3d.then(|| Imu3d {
                f_mps2: apply3(&m, [v[5], v[6], v[7]]),
                w_radps: apply3(&m, [v[8], v[9], v[10]]),
            }),
        })
        .collect()
}

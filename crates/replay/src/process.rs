//! [`process_drive`]: the front end, one step per function (crate README,
//! "The front end"). Each step's maths is tested in [`crate::frontend`] and
//! [`crate::init`]; this file wires them and writes the notes.

use std::path::PathBuf;
use vdbench_types::portable;

use rand::Rng;
use vdbench_types::PortableNormal;
use vdbench_types::{map_from_body, wrap_angle, GnssFix, Imu3d, ImuSample, TruthSample};

use crate::degrade::noise_rng;
use crate::drive::{DriveFormat, FrontEndReport, RawDrive, ReplayData};
use crate::frontend::{
    block_average, drop_repeats, fit_mount_yaw, integrate_yaw_rate, interpolate, interpolate_truth,
    median_rate_hz, truth_from_track, unwrap_angles, Levelling, RepeatsDropped,
};
use crate::geodesy::{normal_gravity_mps2, Geodetic, LocalTangentPlane};
use crate::init::{apply3, imu3d_from_body, track_velocities, InitUsed};
use crate::init_step::{initialise, Init};
use crate::options::{
    FrontEndOptions, GradeCompensation, HeadingSource, ImuRate, MountYaw, RepeatedRows,
};
use crate::records::{project, FixQuality, Position, PositionRecord, RawImuSample, TrackPoint};
use crate::rtklib::STANDARD_GRAVITY_MPS2;
use crate::ReplayError;

/// Most levelling ↔ mount-yaw rounds of the in-motion initialisation.
const MAX_MOVING_PASSES: usize = 20;

/// The reference must cover at least this fraction of the replayed span.
const MIN_REFERENCE_COVERAGE: f64 = 0.9;

/// Channels carried through levelling and decimation: levelled a_x, a_y,
/// r; the gyro-integrated ψ; the AHRS ψ; the body-axis specific force and
/// angular rate as measured (for `imu3d`).
const CH: usize = 11;

/// The common span, absolute times \[s\].
#[derive(Debug, Clone, Copy)]
struct Span {
    t0: f64,
    t_end: f64,
}

impl Span {
    fn contains(&self, t: f64) -> bool {
        t >= self.t0 - 1e-9 && t <= self.t_end + 1e-9
    }
}

/// Runs the front end on an imported drive (the second half of
/// [`crate::load_drive`]).
pub fn process_drive(raw: RawDrive, opts: &FrontEndOptions) -> Result<ReplayData, ReplayError> {
    opts.validate()?;
    let mut notes = raw.notes.clone();
    let drop_identical = match opts.repeated_rows {
        RepeatedRows::Drop => true,
        RepeatedRows::Keep => false,
        RepeatedRows::DropInRawCaptures => matches!(raw.format, DriveFormat::RtklibTrio { .. }),
    };
    let (imu_all, repeats) = drop_repeats(&raw.imu, drop_identical);
    let span = common_span(&imu_all, &raw.gnss, opts, &mut notes)?;
    let tracks = project_tracks(&raw, &mut notes)?;
    let reference = reference_stream(
        &raw.format,
        tracks.reference.as_deref(),
        span,
        opts,
        &mut notes,
    )?;
    let gnss = gnss_stream(&tracks.gnss, span, &mut notes);
    let imu_rel = imu_window(&imu_all, span, opts);
    imu_note(&raw, &imu_rel, &repeats, &mut notes);
    if imu_rel.len() < 2 {
        return Err(no_overlap(&imu_all, &raw.gnss));
    }
    let gravity = tracks.origin.map_or(STANDARD_GRAVITY_MPS2, |o| {
        normal_gravity_mps2(o.lat_rad, o.height_m)
    });

    // In motion the levelling needs the mount yaw, which is fitted on the
    // levelled stream: a first pass with α = 0 finds it (static levelling
    // does not depend on α).
    let native_rate = median_rate_hz(&imu_rel.iter().map(|s| s.t_s).collect::<Vec<_>>());
    let core = &reference[reference_core(&reference, &tracks, span)];
    let mut alpha = 0.0;
    let mut scratch = Vec::new();
    let first = initialise(&imu_rel, &gnss, opts, gravity, alpha, &mut scratch)?;
    if first.used != InitUsed::Static && matches!(opts.mount_yaw, MountYaw::FitToReference { .. }) {
        // Levelling and yaw are coupled in motion (a tilt error leaks g·sin
        // into the horizontal force the yaw is fitted on): iterate to a
        // fixed point.
        let mut init = first;
        for _ in 0..MAX_MOVING_PASSES {
            let s = level_and_decimate(&imu_rel, &init, opts, native_rate, &mut scratch)?;
            let a = mount_yaw(&s, core, opts, &mut scratch);
            let converged = wrap_angle(a - alpha).abs() < 1e-6;
            alpha = a;
            if converged {
                break;
            }
            init = initialise(&imu_rel, &gnss, opts, gravity, alpha, &mut scratch)?;
        }
    }
    let init = initialise(&imu_rel, &gnss, opts, gravity, alpha, &mut notes)?;
    let mut stream = level_and_decimate(&imu_rel, &init, opts, native_rate, &mut notes)?;
    let mount_yaw_rad = mount_yaw(&stream, core, opts, &mut notes);
    rotate_planar(&mut stream, mount_yaw_rad);
    if opts.grade == GradeCompensation::FromReference {
        grade(
            &mut stream,
            tracks.reference.as_deref(),
            span.t0,
            gravity,
            &mut notes,
        )?;
    }
    let (psi_out, heading_used, heading_seed_t_s) =
        heading(&stream, &imu_rel, &gnss, &reference, opts, &mut notes)?;
    let imu = assemble(&stream, &psi_out, &init, mount_yaw_rad);
    let report = FrontEndReport {
        imu_lines_read: raw.imu_lines_read,
        imu_boundary_lines_dropped: raw.imu_boundary_lines_dropped,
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
        mount_yaw_rad,
        gnss_fixes: gnss.fixes.len(),
        gnss_not_fixed: gnss.not_fixed,
        span_s: span.t_end - span.t0,
    };
    let initialisation = init.public(mount_yaw_rad);
    Ok(ReplayData {
        imu,
        reference,
        rtk_fixes: gnss.fixes,
        notes,
        t0_s: span.t0,
        report,
        init: initialisation,
    })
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

/// The GNSS and reference tracks in the map frame (absolute times).
struct Tracks {
    origin: Option<Geodetic>,
    gnss: Vec<TrackPoint>,
    reference: Option<Vec<TrackPoint>>,
}

fn first_geodetic(records: &[PositionRecord]) -> Option<Geodetic> {
    records.iter().find_map(|r| match r.position {
        Position::Geodetic(g) => Some(g),
        Position::Local { .. } => None,
    })
}

fn dedup_time(track: Vec<TrackPoint>) -> (Vec<TrackPoint>, usize) {
    let n = track.len();
    let mut out: Vec<TrackPoint> = Vec::with_capacity(n);
    for p in track {
        if out.last().is_some_and(|l| l.t_s == p.t_s) {
            continue;
        }
        out.push(p);
    }
    let d = n - out.len();
    (out, d)
}

/// Map frame: ENU at the first geodetic fix (GNSS first, else reference).
fn project_tracks(raw: &RawDrive, notes: &mut Vec<String>) -> Result<Tracks, ReplayError> {
    let origin =
        first_geodetic(&raw.gnss).or_else(|| raw.reference.as_deref().and_then(first_geodetic));
    let plane = origin.map(LocalTangentPlane::new);
    if let (Some(g), Some(r)) = (
        raw.gnss.first(),
        raw.reference.as_deref().and_then(|r| r.first()),
    ) {
        if matches!(g.position, Position::Geodetic(_))
            != matches!(r.position, Position::Geodetic(_))
        {
            return Err(ReplayError::Unavailable {
                option: "reference",
                detail:
                    "gnss.csv and reference.csv must both be geodetic (lat/lon) or both local (x/y)"
                        .into(),
            });
        }
    }
    if let Some(o) = origin {
        notes.push(format!(
            "map frame: ENU at lat {:.7}°, lon {:.7}°, h {:.3} m",
            o.lat_rad.to_degrees(),
            o.lon_rad.to_degrees(),
            o.height_m
        ));
    }
    let (gnss, gnss_dups) = dedup_time(project(&raw.gnss, plane.as_ref()));
    if gnss_dups > 0 {
        notes.push(format!("GNSS: {gnss_dups} rows at a repeated time dropped"));
    }
    let reference = match (&raw.format, raw.reference.as_deref()) {
        (_, Some(r)) => Some(dedup_time(project(r, plane.as_ref())).0),
        (DriveFormat::RtklibTrio { .. }, None) => Some(gnss.clone()),
        (DriveFormat::DocumentedCsv { .. } | DriveFormat::Rosbag { .. }, None) => None,
    };
    Ok(Tracks {
        origin,
        gnss,
        reference,
    })
}

fn reference_file(format: &DriveFormat) -> PathBuf {
    match format {
        DriveFormat::DocumentedCsv {
            reference, gnss, ..
        } => reference
            .clone()
            .unwrap_or_else(|| gnss.with_file_name("reference.csv")),
        DriveFormat::RtklibTrio { pos, .. } => pos.clone(),
        DriveFormat::Rosbag { bag, .. } => bag.clone(),
    }
}

/// Reference → truth (computed on the whole track so the differences at
/// the span's edges use real neighbours), cut to the span, with a sample
/// interpolated at each edge of the span the track brackets (so every
/// estimate inside the reference is scored, the last ones included), then
/// shifted to t0. Refused when it covers < 90 % of the span.
fn reference_stream(
    format: &DriveFormat,
    track: Option<&[TrackPoint]>,
    span: Span,
    opts: &FrontEndOptions,
    notes: &mut Vec<String>,
) -> Result<Vec<TruthSample>, ReplayError> {
    let Some(track) = track else {
        return Ok(Vec::new());
    };
    let full = truth_from_track(track, opts.reference_min_speed_mps);
    let mut cut: Vec<TruthSample> = Vec::with_capacity(full.len() + 2);
    let edge = |t: f64| interpolate_truth(&full, t);
    cut.extend(full.iter().filter(|s| span.contains(s.t_s)).copied());
    if let Some(s) = edge(span.t0).filter(|_| full.first().is_some_and(|f| f.t_s < span.t0)) {
        if cut.first().map_or(true, |f| f.t_s > s.t_s + 1e-9) {
            cut.insert(0, s);
        }
    }
    if let Some(s) = edge(span.t_end).filter(|_| full.last().is_some_and(|l| l.t_s > span.t_end)) {
        if cut.last().map_or(true, |l| l.t_s < s.t_s - 1e-9) {
            cut.push(s);
        }
    }
    for s in &mut cut {
        s.t_s -= span.t0;
    }
    let len = span.t_end - span.t0;
    let (a, b) = (
        cut.first().map_or(f64::NAN, |s| s.t_s),
        cut.last().map_or(f64::NAN, |s| s.t_s),
    );
    let covered = if a.is_finite() && b.is_finite() {
        (b - a) / len
    } else {
        0.0
    };
    if covered.is_nan() || covered < MIN_REFERENCE_COVERAGE {
        return Err(ReplayError::ReferenceCoverage {
            file: reference_file(format),
            reference_start_s: a,
            reference_end_s: b,
            span_start_s: 0.0,
            span_end_s: len,
            percent: 100.0 * covered,
        });
    }
    notes.push(format!(
        "reference: {} samples over {a:.3}–{b:.3} s ({:.1} % of the span); ψ = course at ≥ {} m/s (held below), u,v = velocity in that heading, r and a from central differences",
        cut.len(),
        100.0 * covered,
        opts.reference_min_speed_mps
    ));
    Ok(cut)
}

/// The reference samples that lie in the span by their own times (without
/// the interpolated edge samples): the mount-yaw fit uses these, so adding
/// the edges for scoring leaves the IMU stream as it was.
fn reference_core(
    reference: &[TruthSample],
    tracks: &Tracks,
    span: Span,
) -> std::ops::Range<usize> {
    let own = |t: f64| {
        tracks
            .reference
            .as_deref()
            .is_some_and(|tr| tr.iter().any(|p| (p.t_s - span.t0 - t).abs() <= 1e-9))
    };
    let lo = usize::from(reference.first().is_some_and(|s| !own(s.t_s)));
    let hi = reference.len()
        - usize::from(reference.len() > lo && !own(reference[reference.len() - 1].t_s));
    lo..hi.max(lo)
}

/// The GNSS stream in the span, times relative to t0.
pub(crate) struct GnssStream {
    /// The track in the span, relative times.
    pub(crate) track: Vec<TrackPoint>,
    /// Velocity (east, north, up) per point (receiver's, else differences).
    pub(crate) vel: Vec<[f64; 3]>,
    pub(crate) fixes: Vec<GnssFix>,
    pub(crate) not_fixed: usize,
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
        vel: track_velocities(&kept),
        track: kept,
        fixes,
        not_fixed,
    }
}

/// The IMU in the span, relative times, in body axes.
fn imu_window(imu: &[RawImuSample], span: Span, opts: &FrontEndOptions) -> Vec<RawImuSample> {
    imu.iter()
        .filter(|s| span.contains(s.t_s))
        .map(|s| RawImuSample {
            t_s: s.t_s - span.t0,
            accel_mps2: opts.axes.apply(s.accel_mps2),
            gyro_radps: opts.axes.apply(s.gyro_radps),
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

fn imu_note(raw: &RawDrive, imu: &[RawImuSample], r: &RepeatsDropped, notes: &mut Vec<String>) {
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
    let has_3d = imu.iter().all(|s| {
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

/// The mount yaw α per [`MountYaw`] (0 when fixed or not fittable).
fn mount_yaw(
    s: &Stream,
    reference: &[TruthSample],
    opts: &FrontEndOptions,
    notes: &mut Vec<String>,
) -> f64 {
    let MountYaw::FitToReference { min_speed_mps } = opts.mount_yaw else {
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
                "mount yaw fitted to the reference on {} samples ≥ {min_speed_mps} m/s: α = {:.2}° (a_x, a_y rotated by it)",
                f.len(),
                alpha.to_degrees()
            ));
            alpha
        }
        None => {
            notes.push("mount yaw not fitted (no moving reference samples): α = 0".into());
            0.0
        }
    }
}

fn rotate_planar(s: &mut Stream, alpha: f64) {
    if alpha == 0.0 {
        return;
    }
    for v in &mut s.v {
        let [x, y] = map_from_body(alpha, [v[0], v[1]]);
        v[0] = x;
        v[1] = y;
    }
}

/// Grade: in the body frame, so after the mount yaw.
fn grade(
    s: &mut Stream,
    track: Option<&[TrackPoint]>,
    t0: f64,
    gravity: f64,
    notes: &mut Vec<String>,
) -> Result<(), ReplayError> {
    let tr = track.ok_or(ReplayError::Unavailable {
        option: "grade",
        detail: "grade compensation needs a reference track".into(),
    })?;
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
        "grade compensated from the reference (semi-synthetic) on {compensated} of {} samples",
        s.t_s.len()
    ));
    Ok(())
}

/// ψ per [`HeadingSource`]: (ψ per output sample, the source used, the
/// gyro seed time or NaN).
fn heading(
    s: &Stream,
    imu: &[RawImuSample],
    gnss: &GnssStream,
    reference: &[TruthSample],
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
            let seed = gnss
                .track
                .iter()
                .zip(&gnss.vel)
                .find(|(_, v)| portable::hypot(v[0], v[1]) >= min_speed_mps);
            let Some((p, v)) = seed else {
                notes.push(format!(
                    "heading: GNSS speed never reaches {min_speed_mps} m/s: no seed, ψ = NaN"
                ));
                return Ok((vec![f64::NAN; n], HeadingSource::None, f64::NAN));
            };
            let course_psi = portable::atan2(v[1], v[0]);
            let at = interpolate(&s.native_t_s, &s.native_psi_gyro, p.t_s).unwrap_or(0.0);
            let offset = course_psi - at;
            notes.push(format!(
                "heading: gyro z integrated, seeded from the GNSS course at {:.2} s ({:.2} m/s, ψ = {:.2}°)",
                p.t_s,
                portable::hypot(v[0], v[1]),
                course_psi.to_degrees()
            ));
            Ok((
                s.v.iter().map(|v| wrap_angle(v[3] + offset)).collect(),
                opts.heading,
                p.t_s,
            ))
        }
        HeadingSource::Reference {
            noise_sigma_rad,
            seed,
        } => {
            if reference.is_empty() {
                return Err(ReplayError::Unavailable {
                    option: "heading",
                    detail: "the reference heading needs a reference".into(),
                });
            }
            let mut rng = noise_rng(seed, "heading.reference");
            notes.push(format!(
                "heading: reference ψ + N(0, {noise_sigma_rad} rad) (semi-synthetic, seed {seed})"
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

//! `load_drive`: format detection, import, and the front end that turns a
//! real log into the streams an estimator consumes.

use std::path::{Path, PathBuf};

use rand::Rng;
use rand_distr::StandardNormal;
use vdbench_types::{map_from_body, wrap_angle, GnssFix, ImuSample, TruthSample};

use crate::degrade::noise_rng;
use crate::frontend::{
    block_average, drop_repeats, find_static_window, fit_mount_yaw, integrate_yaw_rate,
    interpolate, interpolate_truth, median_rate_hz, truth_from_track, unwrap_angles, AxisMap,
    Levelling, StaticDetect,
};
use crate::geodesy::{normal_gravity_mps2, Geodetic, LocalTangentPlane};
use crate::records::{project, FixQuality, Position, PositionRecord, RawImuSample, TrackPoint};
use crate::rtklib::{
    imu_times_s, read_pos, read_raw_imu, read_time_tag, ImuTimeBase, STANDARD_GRAVITY_MPS2,
};
use crate::{logcsv, ReplayError};

// ------------------------------------------------------------ options ----

/// The IMU rate the estimator sees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ImuRate {
    /// Every (de-duplicated) sample, as logged.
    Native,
    /// Block-average down to `rate_hz` (below the native rate).
    BlockAverage {
        /// Output rate \[Hz\]. Default 20 (SPEC Table 3).
        rate_hz: f64,
    },
}

/// Where `ImuSample::psi_rad` comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HeadingSource {
    /// The log's AHRS heading column (`psi_rad` of `imu.csv`); an error if absent.
    Ahrs,
    /// Integrate the levelled, bias-corrected gyro z; the constant of
    /// integration makes ψ equal the GNSS course the first time the GNSS
    /// speed reaches `min_speed_mps`.
    GyroSeededFromGnssCourse {
        /// Speed at which the course is trusted [m/s]. Default 3.0.
        min_speed_mps: f64,
    },
    /// Semi-synthetic: the reference heading plus white Gaussian noise.
    Reference {
        /// Noise standard deviation \[rad\] (0 = the reference itself).
        noise_sigma_rad: f64,
        /// Seed of the noise (ChaCha20, stream "heading.reference").
        seed: u64,
    },
    /// No heading: ψ is NaN and estimators skip the heading row.
    None,
}

/// Whether to level the IMU from the static start.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LevelMode {
    /// Rotate accelerometer and gyro so the static-start gravity is along z.
    FromStaticStart,
    /// Assume the IMU is level.
    None,
}

/// Gyro bias handling.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GyroBias {
    /// Subtract the static-start mean of each gyro axis (the drive's z bias
    /// is 0.176 °/s, ≈ 96° over the drive if left in).
    StaticMean,
    /// Leave the gyro as logged.
    None,
}

/// Accelerometer scale handling.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AccelScale {
    /// Scale all axes so the static-start |f| equals WGS-84 normal gravity at
    /// the first fix (9.80665 m/s² for local-x/y logs). The drive reads
    /// |f| = 9.933 m/s² at every stop where local gravity is 9.797.
    ToNormalGravity,
    /// Leave the accelerometer as logged.
    None,
}

/// Road-grade handling for the forward specific force.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GradeCompensation {
    /// None: on a grade θ the levelled a_x carries g·sin θ (the planar model's
    /// limit; the drive has up to 12 % grades, ≈1.2 m/s²).
    None,
    /// Semi-synthetic: subtract g·sin θ with θ = atan2(v_up, v_horizontal)
    /// from the reference (only above 1 m/s, where θ is defined).
    FromReference,
}

/// How the IMU's yaw on the vehicle is found (gravity fixes roll and pitch only).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MountYaw {
    /// Trust [`FrontEndOptions::axes`]: no yaw rotation beyond it.
    Fixed,
    /// Fit α about the level z (see [`crate::frontend::fit_mount_yaw`]) on the
    /// samples where the reference speed is at least `min_speed_mps`, and
    /// rotate (a_x, a_y) by it. The drive's IMU fits α ≈ 180°: its x axis
    /// points backwards and y to the right. Needs a reference; without one
    /// α = 0 (noted).
    FitToReference {
        /// Fit only while at least this fast [m/s]. Default 2.0.
        min_speed_mps: f64,
    },
}

/// Repeated-row handling.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RepeatedRows {
    /// Drop identical rows in raw captures (the RTKLIB trio's IMU re-reads a
    /// stale sample on ~2 % of rows), keep them in the documented CSV format
    /// (a noise-free simulated IMU legitimately repeats itself).
    DropInRawCaptures,
    /// Drop rows identical to the previous one in every format.
    Drop,
    /// Keep them (rows at the previous row's time are dropped regardless).
    Keep,
}

/// Everything the front end can be told. `Default` is the setting the
/// real-drive test and `vdbench replay` use.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontEndOptions {
    /// Estimator IMU rate. Default block average to 20 Hz.
    pub imu_rate: ImuRate,
    /// Heading source. Default gyro seeded from the GNSS course above 3 m/s.
    pub heading: HeadingSource,
    /// Levelling. Default from the static start.
    pub level: LevelMode,
    /// Gyro bias. Default static-start mean.
    pub gyro_bias: GyroBias,
    /// Accelerometer scale. Default to normal gravity.
    pub accel_scale: AccelScale,
    /// Road grade. Default none.
    pub grade: GradeCompensation,
    /// Static-window detection.
    pub static_detect: StaticDetect,
    /// Sensor → body axes (x forward, y left, z up). Default identity.
    pub axes: AxisMap,
    /// Mount yaw after levelling. Default fit to the reference above 2 m/s.
    pub mount_yaw: MountYaw,
    /// Tick → time rule for RTKLIB raw IMU captures. Default tick from tag start.
    pub imu_time_base: ImuTimeBase,
    /// Repeated rows. Default drop in raw captures only.
    pub repeated_rows: RepeatedRows,
    /// Reference heading is the course only at or above this speed [m/s];
    /// held below. Default 1.0.
    pub reference_min_speed_mps: f64,
    /// Keep only the first this many seconds after t0 \[s\]. Default all.
    pub max_duration_s: Option<f64>,
}

impl Default for FrontEndOptions {
    fn default() -> Self {
        Self {
            imu_rate: ImuRate::BlockAverage { rate_hz: 20.0 },
            heading: HeadingSource::GyroSeededFromGnssCourse { min_speed_mps: 3.0 },
            level: LevelMode::FromStaticStart,
            gyro_bias: GyroBias::StaticMean,
            accel_scale: AccelScale::ToNormalGravity,
            grade: GradeCompensation::None,
            static_detect: StaticDetect::default(),
            axes: AxisMap::IDENTITY,
            mount_yaw: MountYaw::FitToReference { min_speed_mps: 2.0 },
            imu_time_base: ImuTimeBase::default(),
            repeated_rows: RepeatedRows::DropInRawCaptures,
            reference_min_speed_mps: 1.0,
            max_duration_s: None,
        }
    }
}

impl FrontEndOptions {
    /// Checks every value; errors name the option.
    pub fn validate(&self) -> Result<(), ReplayError> {
        let bad = |field: &str, value: f64, allowed: &str| ReplayError::InvalidParameter {
            field: field.into(),
            value,
            allowed: allowed.into(),
        };
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if let ImuRate::BlockAverage { rate_hz } = self.imu_rate {
            if !pos(rate_hz) {
                return Err(bad("imu_rate.rate_hz", rate_hz, "a finite rate > 0 Hz"));
            }
        }
        match self.heading {
            HeadingSource::GyroSeededFromGnssCourse { min_speed_mps } if !pos(min_speed_mps) => {
                return Err(bad(
                    "heading.min_speed_mps",
                    min_speed_mps,
                    "a finite speed > 0 m/s",
                ));
            }
            HeadingSource::Reference {
                noise_sigma_rad, ..
            } if !(noise_sigma_rad.is_finite() && noise_sigma_rad >= 0.0) => {
                return Err(bad(
                    "heading.noise_sigma_rad",
                    noise_sigma_rad,
                    "a finite std ≥ 0 rad",
                ));
            }
            _ => {}
        }
        if let MountYaw::FitToReference { min_speed_mps } = self.mount_yaw {
            if !(min_speed_mps.is_finite() && min_speed_mps >= 0.0) {
                return Err(bad(
                    "mount_yaw.min_speed_mps",
                    min_speed_mps,
                    "a finite speed ≥ 0 m/s",
                ));
            }
        }
        let sd = &self.static_detect;
        if !pos(sd.window_s) {
            return Err(bad(
                "static_detect.window_s",
                sd.window_s,
                "a finite time > 0 s",
            ));
        }
        if !(sd.max_search_s.is_finite() && sd.max_search_s >= sd.window_s) {
            return Err(bad(
                "static_detect.max_search_s",
                sd.max_search_s,
                "finite and ≥ window_s",
            ));
        }
        if !pos(sd.max_accel_std_mps2) {
            return Err(bad(
                "static_detect.max_accel_std_mps2",
                sd.max_accel_std_mps2,
                "a finite std > 0",
            ));
        }
        if !pos(sd.max_gyro_std_radps) {
            return Err(bad(
                "static_detect.max_gyro_std_radps",
                sd.max_gyro_std_radps,
                "a finite std > 0",
            ));
        }
        self.axes.validate()?;
        if !(self.reference_min_speed_mps.is_finite() && self.reference_min_speed_mps >= 0.0) {
            return Err(bad(
                "reference_min_speed_mps",
                self.reference_min_speed_mps,
                "a finite speed ≥ 0 m/s",
            ));
        }
        if let Some(d) = self.max_duration_s {
            if !pos(d) {
                return Err(bad("max_duration_s", d, "a finite time > 0 s"));
            }
        }
        Ok(())
    }
}

// ------------------------------------------------------------ formats ----

/// A log on disk, as [`detect_format`] found it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DriveFormat {
    /// The documented CSV format (crate README).
    DocumentedCsv {
        /// `gnss.csv`.
        gnss: PathBuf,
        /// `imu.csv`.
        imu: PathBuf,
        /// `reference.csv`, if present.
        reference: Option<PathBuf>,
    },
    /// RTKLIB `.pos` + raw IMU capture + its `.tag` (rtklibexplorer GNSS_IMU).
    RtklibTrio {
        /// The `.pos` solution (GNSS and reference).
        pos: PathBuf,
        /// The raw IMU capture (`ax,ay,az,gx,gy,gz,tick`).
        imu: PathBuf,
        /// The capture's RTKLIB time tag (`<imu>.tag`).
        tag: PathBuf,
    },
}

/// Finds the log in `path` (a directory, or a file inside one: a `.pos`
/// picks that solution when the directory holds several).
///
/// A directory with `gnss.csv` and `imu.csv` is the documented format;
/// otherwise it needs one `.pos` and one `X` with an `X.tag` beside it.
pub fn detect_format(path: &Path) -> Result<DriveFormat, ReplayError> {
    let (dir, chosen_pos) = if path.is_file() {
        let dir = path
            .parent()
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf);
        let pos = (path.extension().is_some_and(|e| e == "pos")).then(|| path.to_path_buf());
        (dir, pos)
    } else {
        (path.to_path_buf(), None)
    };
    let (gnss, imu) = (dir.join("gnss.csv"), dir.join("imu.csv"));
    if gnss.is_file() && imu.is_file() {
        let reference = Some(dir.join("reference.csv")).filter(|p| p.is_file());
        return Ok(DriveFormat::DocumentedCsv {
            gnss,
            imu,
            reference,
        });
    }
    let entries = std::fs::read_dir(&dir).map_err(|source| ReplayError::Io {
        file: dir.clone(),
        source,
    })?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    let poss: Vec<&PathBuf> = files
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "pos"))
        .collect();
    let tagged: Vec<(PathBuf, PathBuf)> = files
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "tag"))
        .filter_map(|tag| {
            let raw = tag.with_extension("");
            raw.is_file().then(|| (raw, tag.clone()))
        })
        .collect();
    let names = |v: &[&PathBuf]| {
        v.iter()
            .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let pos = match (chosen_pos, poss.as_slice()) {
        (Some(p), _) => p,
        (None, [one]) => (*one).clone(),
        (None, []) => {
            return Err(ReplayError::UnknownFormat {
                dir,
                detail: "expected gnss.csv + imu.csv, or one RTKLIB .pos with a raw IMU capture and its .tag".into(),
            })
        }
        (None, many) => {
            return Err(ReplayError::UnknownFormat {
                dir,
                detail: format!("several .pos files ({}): name one", names(many)),
            })
        }
    };
    match tagged.as_slice() {
        [(imu, tag)] => Ok(DriveFormat::RtklibTrio {
            pos,
            imu: imu.clone(),
            tag: tag.clone(),
        }),
        [] => Err(ReplayError::UnknownFormat {
            dir,
            detail: format!(
                "found {} but no raw IMU capture with a `.tag` beside it (X and X.tag)",
                pos.display()
            ),
        }),
        many => Err(ReplayError::UnknownFormat {
            dir,
            detail: format!(
                "several tagged captures ({})",
                many.iter()
                    .map(|(r, _)| r.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }),
    }
}

// -------------------------------------------------------------- import ----

/// A log read into memory, in absolute time, before the front end.
#[derive(Debug, Clone, PartialEq)]
pub struct RawDrive {
    /// Where it came from.
    pub format: DriveFormat,
    /// GNSS fixes (the RTK track for RTKLIB logs).
    pub gnss: Vec<PositionRecord>,
    /// A separate reference track, if any (`reference.csv`). RTKLIB logs use
    /// the `.pos` as both GNSS and reference.
    pub reference: Option<Vec<PositionRecord>>,
    /// IMU samples in sensor axes, SI units (repeats still in).
    pub imu: Vec<RawImuSample>,
    /// Lines read from the IMU file (all non-empty lines).
    pub imu_lines_read: usize,
    /// Boundary lines of a raw capture that were not parsed.
    pub imu_boundary_lines_dropped: usize,
    /// What the import did.
    pub notes: Vec<String>,
}

/// Reads the files of `format` (no processing beyond units and time).
pub fn read_drive(format: &DriveFormat, time_base: ImuTimeBase) -> Result<RawDrive, ReplayError> {
    let name = |p: &Path| {
        p.file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
    };
    match format {
        DriveFormat::DocumentedCsv {
            gnss,
            imu,
            reference,
        } => {
            let g = logcsv::read_positions(gnss)?;
            let i = logcsv::read_imu(imu)?;
            let r = reference
                .as_deref()
                .map(logcsv::read_positions)
                .transpose()?;
            let mut notes = vec![format!(
                "format: documented CSV ({}, {}{})",
                name(gnss),
                name(imu),
                reference
                    .as_deref()
                    .map_or_else(String::new, |p| format!(", {}", name(p)))
            )];
            if r.is_none() {
                notes.push("no reference.csv: the reference stream is empty".into());
            }
            Ok(RawDrive {
                format: format.clone(),
                gnss: g,
                reference: r,
                imu_lines_read: i.len(),
                imu: i,
                imu_boundary_lines_dropped: 0,
                notes,
            })
        }
        DriveFormat::RtklibTrio { pos, imu, tag } => {
            let g = read_pos(pos)?;
            let t = read_time_tag(tag)?;
            let log = read_raw_imu(imu)?;
            let times = imu_times_s(&log.rows, &t, time_base, tag)?;
            let samples = log
                .rows
                .iter()
                .zip(&times)
                .map(|(r, &t_s)| RawImuSample {
                    t_s,
                    accel_mps2: r.accel_g.map(|a| a * STANDARD_GRAVITY_MPS2),
                    gyro_radps: r.gyro_dps.map(f64::to_radians),
                    ahrs_psi_rad: f64::NAN,
                })
                .collect();
            let notes = vec![
                format!("format: RTKLIB trio ({}, {} + {})", name(pos), name(imu), name(tag)),
                format!(
                    "time tag `{}`: start GPST {:.3} s, {} records ({}-byte fpos), duration {:.3} s",
                    t.header_text,
                    t.start_time_s,
                    t.records.len(),
                    t.fpos_size_bytes,
                    t.duration_s()
                ),
                format!(
                    "IMU tick span {:.3} s, time base {:?}",
                    log.rows.last().zip(log.rows.first()).map_or(0.0, |(l, f)| (l.tick_ms as f64 - f.tick_ms as f64) / 1000.0),
                    time_base
                ),
            ];
            Ok(RawDrive {
                format: format.clone(),
                gnss: g,
                reference: None,
                imu: samples,
                imu_lines_read: log.lines_total,
                imu_boundary_lines_dropped: log.boundary_lines_dropped,
                notes,
            })
        }
    }
}

// ------------------------------------------------------------- output ----

/// The numbers behind the notes, for tests and reports.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontEndReport {
    /// IMU lines read.
    pub imu_lines_read: usize,
    /// Boundary lines of a raw capture not parsed.
    pub imu_boundary_lines_dropped: usize,
    /// Rows dropped as repeats (identical values).
    pub imu_repeats_dropped: usize,
    /// Rows dropped for repeating the previous time.
    pub imu_same_time_dropped: usize,
    /// Native IMU rate from the median interval \[Hz\].
    pub imu_native_rate_hz: f64,
    /// Native IMU rate from the sample count over the span \[Hz\].
    pub imu_mean_rate_hz: f64,
    /// Output IMU rate \[Hz\] (the native median rate when not decimated).
    pub imu_rate_hz: f64,
    /// The static window used, relative to t0 \[s\].
    pub static_window_s: Option<[f64; 2]>,
    /// The levelling applied (None when not levelled).
    pub levelling: Option<Levelling>,
    /// Gyro bias subtracted, body axes [rad/s].
    pub gyro_bias_radps: [f64; 3],
    /// Accelerometer scale factor applied.
    pub accel_scale: f64,
    /// Gravity the scale targets [m/s²].
    pub gravity_mps2: f64,
    /// The heading source actually used.
    pub heading_used: HeadingSource,
    /// For the gyro heading: when it was seeded from the course, t0-relative \[s\]; else NaN.
    pub heading_seed_t_s: f64,
    /// Mount yaw α applied to (a_x, a_y) \[rad\] (0 when fixed or not fitted).
    pub mount_yaw_rad: f64,
    /// GNSS fixes kept.
    pub gnss_fixes: usize,
    /// Of these, fixes with a known quality that is not RTK fixed.
    pub gnss_not_fixed: usize,
    /// The common span kept: last − first time \[s\].
    pub span_s: f64,
}

/// The streams of one replayed drive, times relative to `t0_s`.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayData {
    /// Levelled, decimated IMU in body axes; ψ per [`HeadingSource`] (NaN if none).
    pub imu: Vec<ImuSample>,
    /// Reference ("truth") at the reference track's own times.
    pub reference: Vec<TruthSample>,
    /// Every GNSS fix (full rate) in the map frame.
    pub rtk_fixes: Vec<GnssFix>,
    /// What the front end did, one line each.
    pub notes: Vec<String>,
    /// The common start, absolute (GPST seconds, unix-epoch style, for RTKLIB logs) \[s\].
    pub t0_s: f64,
    /// The numbers behind the notes.
    pub report: FrontEndReport,
}

impl ReplayData {
    /// The reference interpolated at `t_s` (None outside it).
    pub fn reference_at(&self, t_s: f64) -> Option<TruthSample> {
        interpolate_truth(&self.reference, t_s)
    }

    /// The reference interpolated at every IMU sample time (samples outside
    /// the reference are skipped) — what a per-iteration scorer needs.
    pub fn reference_at_imu_times(&self) -> Vec<TruthSample> {
        self.imu
            .iter()
            .filter_map(|s| self.reference_at(s.t_s))
            .collect()
    }
}

/// Loads a drive from `path` (a directory, or a file in it): detects the
/// format, imports it and runs the front end. See the crate docs.
pub fn load_drive(path: &Path, opts: &FrontEndOptions) -> Result<ReplayData, ReplayError> {
    opts.validate()?;
    let format = detect_format(path)?;
    let raw = read_drive(&format, opts.imu_time_base)?;
    process_drive(raw, opts)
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

/// GNSS speed [m/s] at each point: the velocity if present, else central
/// differences of positions.
fn track_speeds(track: &[TrackPoint]) -> Vec<(f64, f64)> {
    (0..track.len())
        .map(|i| {
            let v = track[i].vel_enu_mps;
            if v[0].is_finite() && v[1].is_finite() {
                (v[0], v[1])
            } else if track.len() < 2 {
                (0.0, 0.0)
            } else {
                let (a, b) = (i.saturating_sub(1), (i + 1).min(track.len() - 1));
                let dt = track[b].t_s - track[a].t_s;
                (
                    (track[b].x_m - track[a].x_m) / dt,
                    (track[b].y_m - track[a].y_m) / dt,
                )
            }
        })
        .collect()
}

/// Runs the front end on an imported drive (the second half of [`load_drive`]).
pub fn process_drive(raw: RawDrive, opts: &FrontEndOptions) -> Result<ReplayData, ReplayError> {
    opts.validate()?;
    let mut notes = raw.notes;
    let drop_identical = match opts.repeated_rows {
        RepeatedRows::Drop => true,
        RepeatedRows::Keep => false,
        RepeatedRows::DropInRawCaptures => matches!(raw.format, DriveFormat::RtklibTrio { .. }),
    };
    let (imu_all, repeats) = drop_repeats(&raw.imu, drop_identical);
    let (Some(i0), Some(i1), Some(g0), Some(g1)) = (
        imu_all.first(),
        imu_all.last(),
        raw.gnss.first(),
        raw.gnss.last(),
    ) else {
        return Err(ReplayError::NoOverlap {
            imu_start_s: f64::NAN,
            imu_end_s: f64::NAN,
            gnss_start_s: f64::NAN,
            gnss_end_s: f64::NAN,
        });
    };
    let t0 = i0.t_s.max(g0.t_s);
    let mut t_end = i1.t_s.min(g1.t_s);
    if t_end <= t0 {
        return Err(ReplayError::NoOverlap {
            imu_start_s: i0.t_s,
            imu_end_s: i1.t_s,
            gnss_start_s: g0.t_s,
            gnss_end_s: g1.t_s,
        });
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

    // Map frame: ENU at the first geodetic fix (GNSS first, else reference).
    let origin =
        first_geodetic(&raw.gnss).or_else(|| raw.reference.as_deref().and_then(first_geodetic));
    let plane = origin.map(LocalTangentPlane::new);
    let kinds_differ = |a: &[PositionRecord], b: &[PositionRecord]| {
        a.first().zip(b.first()).is_some_and(|(x, y)| {
            matches!(x.position, Position::Geodetic(_))
                != matches!(y.position, Position::Geodetic(_))
        })
    };
    if let Some(r) = raw.reference.as_deref() {
        if kinds_differ(&raw.gnss, r) {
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
    let (gnss_track, gnss_dups) = dedup_time(project(&raw.gnss, plane.as_ref()));
    if gnss_dups > 0 {
        notes.push(format!("GNSS: {gnss_dups} rows at a repeated time dropped"));
    }
    let ref_track: Option<Vec<TrackPoint>> = match (&raw.format, raw.reference.as_deref()) {
        (_, Some(r)) => Some(dedup_time(project(r, plane.as_ref())).0),
        (DriveFormat::RtklibTrio { .. }, None) => Some(gnss_track.clone()),
        (DriveFormat::DocumentedCsv { .. }, None) => None,
    };
    let in_window = |t: f64| t >= t0 - 1e-9 && t <= t_end + 1e-9;

    // Reference → truth (computed on the whole track so the differences at
    // the window edges use real neighbours), then cut and shifted.
    let reference: Vec<TruthSample> = ref_track
        .as_deref()
        .map(|tr| truth_from_track(tr, opts.reference_min_speed_mps))
        .unwrap_or_default()
        .into_iter()
        .filter(|s| in_window(s.t_s))
        .map(|s| TruthSample {
            t_s: s.t_s - t0,
            ..s
        })
        .collect();
    if ref_track.is_some() {
        notes.push(format!(
            "reference: {} samples; ψ = course at ≥ {} m/s (held below), u,v = velocity in that heading, r and a from central differences",
            reference.len(),
            opts.reference_min_speed_mps
        ));
    }

    // GNSS stream.
    let gnss_kept: Vec<TrackPoint> = gnss_track
        .iter()
        .filter(|p| in_window(p.t_s))
        .copied()
        .collect();
    let gnss_speeds = track_speeds(&gnss_kept);
    let rtk_fixes: Vec<GnssFix> = gnss_kept
        .iter()
        .map(|p| GnssFix {
            t_s: p.t_s - t0,
            x_m: p.x_m,
            y_m: p.y_m,
            vel_enu_mps: None,
            sigma_m: None,
        })
        .collect();
    let gnss_not_fixed = gnss_kept
        .iter()
        .filter(|p| p.quality.is_some_and(|q| q != FixQuality::Fix))
        .count();
    let mut sig: Vec<f64> = gnss_kept
        .iter()
        .map(|p| p.sigma_m)
        .filter(|s| s.is_finite())
        .collect();
    sig.sort_by(f64::total_cmp);
    notes.push(format!(
        "GNSS: {} fixes, {} not RTK-fixed{}",
        rtk_fixes.len(),
        gnss_not_fixed,
        sig.get(sig.len() / 2)
            .map_or_else(String::new, |m| format!(", median σ {m:.4} m"))
    ));

    // ---------------- IMU ----------------
    let imu_rel: Vec<RawImuSample> = imu_all
        .iter()
        .filter(|s| in_window(s.t_s))
        .map(|s| RawImuSample {
            t_s: s.t_s - t0,
            accel_mps2: opts.axes.apply(s.accel_mps2),
            gyro_radps: opts.axes.apply(s.gyro_radps),
            ahrs_psi_rad: s.ahrs_psi_rad,
        })
        .collect();
    let t_imu: Vec<f64> = imu_rel.iter().map(|s| s.t_s).collect();
    let native_rate = median_rate_hz(&t_imu);
    let mean_rate = match (t_imu.first(), t_imu.last()) {
        (Some(a), Some(b)) if b > a => (t_imu.len() - 1) as f64 / (b - a),
        _ => f64::NAN,
    };
    notes.push(format!(
        "IMU: {} lines, {} boundary lines unparsed, {} repeated rows dropped ({:.2} %), {} same-time rows dropped; {} samples kept, median rate {:.2} Hz, mean {:.2} Hz",
        raw.imu_lines_read,
        raw.imu_boundary_lines_dropped,
        repeats.identical_values,
        100.0 * repeats.identical_values as f64 / raw.imu.len().max(1) as f64,
        repeats.same_time,
        imu_rel.len(),
        native_rate,
        mean_rate
    ));
    if imu_rel.len() < 2 {
        return Err(ReplayError::NoOverlap {
            imu_start_s: i0.t_s,
            imu_end_s: i1.t_s,
            gnss_start_s: g0.t_s,
            gnss_end_s: g1.t_s,
        });
    }

    let need_static = opts.level == LevelMode::FromStaticStart
        || opts.gyro_bias == GyroBias::StaticMean
        || opts.accel_scale == AccelScale::ToNormalGravity;
    let window = if need_static {
        let w = find_static_window(&imu_rel, &opts.static_detect)?;
        notes.push(format!(
            "static window {:.2}–{:.2} s: accel std ≤ {:.3} m/s², gyro std ≤ {:.4} rad/s, mean f = ({:.4}, {:.4}, {:.4}) m/s²",
            w.t_start_s, w.t_end_s, w.accel_std_mps2, w.gyro_std_radps,
            w.accel_mean_mps2[0], w.accel_mean_mps2[1], w.accel_mean_mps2[2]
        ));
        // Cross-check the IMU's idea of "static" against the GNSS speed.
        let moving = gnss_kept
            .iter()
            .zip(&gnss_speeds)
            .find(|(p, v)| v.0.hypot(v.1) > 0.5 && p.t_s - t0 >= w.t_start_s);
        if let Some((p, _)) = moving.filter(|(p, _)| p.t_s - t0 < w.t_end_s) {
            notes.push(format!(
                "warning: GNSS speed exceeds 0.5 m/s at {:.2} s, inside the static window",
                p.t_s - t0
            ));
        }
        Some(w)
    } else {
        None
    };
    let gyro_bias = match (opts.gyro_bias, &window) {
        (GyroBias::StaticMean, Some(w)) => {
            w.gyro_mean_radps
                .map(|b| if b.is_finite() { b } else { 0.0 })
        }
        _ => [0.0; 3],
    };
    let levelling = match (opts.level, &window) {
        (LevelMode::FromStaticStart, Some(w)) if w.accel_mean_mps2[2].is_finite() => {
            Some(Levelling::from_gravity(w.accel_mean_mps2)?)
        }
        (LevelMode::FromStaticStart, _) => {
            notes.push("no z accelerometer: levelling skipped (IMU assumed level)".into());
            None
        }
        (LevelMode::None, _) => None,
    };
    let gravity = origin.map_or(STANDARD_GRAVITY_MPS2, |o| {
        normal_gravity_mps2(o.lat_rad, o.height_m)
    });
    let rest_norm = window.map_or(f64::NAN, |w| {
        let a = w.accel_mean_mps2;
        (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
    });
    let accel_scale = match opts.accel_scale {
        AccelScale::ToNormalGravity if rest_norm.is_finite() && rest_norm > 1.0 => {
            gravity / rest_norm
        }
        AccelScale::ToNormalGravity => {
            notes.push("no z accelerometer: accelerometer scale left at 1".into());
            1.0
        }
        AccelScale::None => 1.0,
    };
    if let Some(levelling) = &levelling {
        notes.push(format!(
            "levelled: roll {:.3}°, pitch {:.3}° (C = R_y(pitch)·R_x(roll))",
            levelling.roll_rad.to_degrees(),
            levelling.pitch_rad.to_degrees()
        ));
    }
    if opts.gyro_bias == GyroBias::StaticMean {
        notes.push(format!(
            "gyro bias removed: ({:.5}, {:.5}, {:.5}) rad/s",
            gyro_bias[0], gyro_bias[1], gyro_bias[2]
        ));
    }
    if opts.accel_scale == AccelScale::ToNormalGravity {
        notes.push(format!(
            "accelerometer scaled by {accel_scale:.5}: |f| at rest {rest_norm:.4} → gravity {gravity:.4} m/s²"
        ));
    }

    // Level, scale and de-bias every sample; keep (ax, ay, r).
    let rotation = levelling.unwrap_or(Levelling::NONE);
    let mut ax: Vec<f64> = Vec::with_capacity(imu_rel.len());
    let mut ay = Vec::with_capacity(imu_rel.len());
    let mut r = Vec::with_capacity(imu_rel.len());
    for s in &imu_rel {
        let fill = |v: [f64; 3]| v.map(|c| if c.is_finite() { c } else { 0.0 });
        // Absent axes (NaN) enter the rotation as 0 so they cannot poison
        // the present ones; with Levelling::NONE this is the identity.
        let a = rotation.apply(fill(s.accel_mps2));
        let g = rotation.apply(fill([
            s.gyro_radps[0] - gyro_bias[0],
            s.gyro_radps[1] - gyro_bias[1],
            s.gyro_radps[2] - gyro_bias[2],
        ]));
        ax.push(a[0] * accel_scale);
        ay.push(a[1] * accel_scale);
        r.push(g[2]);
    }
    let psi_gyro = integrate_yaw_rate(&t_imu, &r);
    let ahrs: Vec<f64> = unwrap_angles(&imu_rel.iter().map(|s| s.ahrs_psi_rad).collect::<Vec<_>>());

    // Decimate.
    let channels: Vec<[f64; 5]> = (0..t_imu.len())
        .map(|i| [ax[i], ay[i], r[i], psi_gyro[i], ahrs[i]])
        .collect();
    let (t_out, v_out, out_rate) = match opts.imu_rate {
        ImuRate::Native => (t_imu.clone(), channels, native_rate),
        ImuRate::BlockAverage { rate_hz } => {
            if rate_hz >= native_rate * 0.99 {
                return Err(ReplayError::InvalidParameter {
                    field: "imu_rate.rate_hz".into(),
                    value: rate_hz,
                    allowed: format!(
                        "below the native rate {native_rate:.2} Hz (or ImuRate::Native)"
                    ),
                });
            }
            let b = block_average(&t_imu, &channels, native_rate, rate_hz);
            notes.push(format!(
                "decimated {native_rate:.2} Hz → {rate_hz} Hz by block averaging ({} output samples, {} sparse bins dropped)",
                b.t_s.len(),
                b.sparse_bins_dropped
            ));
            (b.t_s, b.values, rate_hz)
        }
    };

    // Mount yaw: rotate the decimated horizontal specific force.
    let mut v_out = v_out;
    let mut mount_yaw_rad = 0.0;
    if let MountYaw::FitToReference { min_speed_mps } = opts.mount_yaw {
        let pairs: Vec<([f64; 2], [f64; 2])> = t_out
            .iter()
            .zip(&v_out)
            .filter_map(|(&t, v)| {
                interpolate_truth(&reference, t)
                    .filter(|r| r.u_mps.hypot(r.v_mps) >= min_speed_mps)
                    .map(|r| ([v[0], v[1]], [r.ax_mps2, r.ay_mps2]))
            })
            .collect();
        let (f, a): (Vec<[f64; 2]>, Vec<[f64; 2]>) = pairs.into_iter().unzip();
        match fit_mount_yaw(&f, &a) {
            Some(alpha) => {
                mount_yaw_rad = alpha;
                for v in &mut v_out {
                    let [x, y] = map_from_body(alpha, [v[0], v[1]]);
                    v[0] = x;
                    v[1] = y;
                }
                notes.push(format!(
                    "mount yaw fitted to the reference on {} samples ≥ {min_speed_mps} m/s: α = {:.2}° (a_x, a_y rotated by it)",
                    f.len(),
                    alpha.to_degrees()
                ));
            }
            None => notes.push("mount yaw not fitted (no moving reference samples): α = 0".into()),
        }
    }

    // Grade: in the body frame, so after the mount yaw.
    if opts.grade == GradeCompensation::FromReference {
        let tr = ref_track.as_deref().ok_or(ReplayError::Unavailable {
            option: "grade",
            detail: "grade compensation needs a reference track".into(),
        })?;
        let tt: Vec<f64> = tr.iter().map(|p| p.t_s - t0).collect();
        let vu: Vec<f64> = tr.iter().map(|p| p.vel_enu_mps[2]).collect();
        let vh: Vec<f64> = tr
            .iter()
            .map(|p| p.vel_enu_mps[0].hypot(p.vel_enu_mps[1]))
            .collect();
        if vu.iter().all(|v| !v.is_finite()) {
            return Err(ReplayError::Unavailable {
                option: "grade",
                detail: "the reference has no vertical velocity (vu)".into(),
            });
        }
        let mut compensated = 0usize;
        for (v, &t) in v_out.iter_mut().zip(&t_out) {
            if let (Some(u), Some(h)) = (interpolate(&tt, &vu, t), interpolate(&tt, &vh, t)) {
                if h >= 1.0 && u.is_finite() {
                    v[0] -= gravity * u.atan2(h).sin();
                    compensated += 1;
                }
            }
        }
        notes.push(format!(
            "grade compensated from the reference (semi-synthetic) on {compensated} of {} samples",
            t_out.len()
        ));
    }
    // Heading.
    let mut heading_seed_t_s = f64::NAN;
    let (psi_out, heading_used): (Vec<f64>, HeadingSource) = match opts.heading {
        HeadingSource::None => (vec![f64::NAN; t_out.len()], HeadingSource::None),
        HeadingSource::Ahrs => {
            if imu_rel.iter().all(|s| !s.ahrs_psi_rad.is_finite()) {
                return Err(ReplayError::Unavailable {
                    option: "heading",
                    detail: "HeadingSource::Ahrs but the IMU log has no psi_rad values".into(),
                });
            }
            notes.push("heading: the log's AHRS ψ".into());
            (
                v_out.iter().map(|v| wrap_angle(v[4])).collect(),
                HeadingSource::Ahrs,
            )
        }
        HeadingSource::GyroSeededFromGnssCourse { min_speed_mps } => {
            let seed = gnss_kept
                .iter()
                .zip(&gnss_speeds)
                .find(|(_, v)| v.0.hypot(v.1) >= min_speed_mps);
            match seed {
                Some((p, v)) => {
                    let t_seed = p.t_s - t0;
                    let course_psi = v.1.atan2(v.0);
                    let at = interpolate(&t_imu, &psi_gyro, t_seed).unwrap_or(0.0);
                    let offset = course_psi - at;
                    heading_seed_t_s = t_seed;
                    notes.push(format!(
                        "heading: gyro z integrated, seeded from the GNSS course at {t_seed:.2} s ({:.2} m/s, ψ = {:.2}°)",
                        v.0.hypot(v.1),
                        course_psi.to_degrees()
                    ));
                    (
                        v_out.iter().map(|v| wrap_angle(v[3] + offset)).collect(),
                        opts.heading,
                    )
                }
                None => {
                    notes.push(format!(
                        "heading: GNSS speed never reaches {min_speed_mps} m/s: no seed, ψ = NaN"
                    ));
                    (vec![f64::NAN; t_out.len()], HeadingSource::None)
                }
            }
        }
        HeadingSource::Reference {
            noise_sigma_rad,
            seed,
        } => {
            if reference.is_empty() {
                return Err(ReplayError::Unavailable {
                    option: "heading",
                    detail: "HeadingSource::Reference but the log has no reference".into(),
                });
            }
            let mut rng = noise_rng(seed, "heading.reference");
            notes.push(format!(
                "heading: reference ψ + N(0, {noise_sigma_rad} rad) (semi-synthetic, seed {seed})"
            ));
            let psi = t_out
                .iter()
                .map(|&t| {
                    let w: f64 = rng.sample(StandardNormal);
                    interpolate_truth(&reference, t)
                        .map_or(f64::NAN, |s| wrap_angle(s.psi_rad + noise_sigma_rad * w))
                })
                .collect();
            (psi, opts.heading)
        }
    };

    let imu: Vec<ImuSample> = t_out
        .iter()
        .zip(&v_out)
        .zip(&psi_out)
        .map(|((&t_s, v), &psi_rad)| ImuSample {
            t_s,
            psi_rad,
            r_radps: v[2],
            ax_mps2: v[0],
            ay_mps2: v[1],
            imu3d: None,
        })
        .collect();
    let report = FrontEndReport {
        imu_lines_read: raw.imu_lines_read,
        imu_boundary_lines_dropped: raw.imu_boundary_lines_dropped,
        imu_repeats_dropped: repeats.identical_values,
        imu_same_time_dropped: repeats.same_time,
        imu_native_rate_hz: native_rate,
        imu_mean_rate_hz: mean_rate,
        imu_rate_hz: out_rate,
        static_window_s: window.map(|w| [w.t_start_s, w.t_end_s]),
        levelling,
        gyro_bias_radps: gyro_bias,
        accel_scale,
        gravity_mps2: gravity,
        heading_used,
        heading_seed_t_s,
        mount_yaw_rad,
        gnss_fixes: rtk_fixes.len(),
        gnss_not_fixed,
        span_s: t_end - t0,
    };
    Ok(ReplayData {
        imu,
        reference,
        rtk_fixes,
        notes,
        t0_s: t0,
        report,
    })
}

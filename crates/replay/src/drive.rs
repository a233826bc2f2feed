//! `load_drive`: format detection and import; the front end itself is
//! [`crate::process_drive`] (src/process.rs), its options [`crate::options`].

use std::path::{Path, PathBuf};

use vdbench_types::{GnssFix, ImuSample, TruthSample};

use crate::frontend::{interpolate_truth, Levelling};
use crate::init::Initialisation;
use crate::options::{FrontEndOptions, HeadingSource};
use crate::process::process_drive;
use crate::records::{PositionRecord, RawImuSample};
use crate::rtklib::{
    imu_times_s, read_pos, read_raw_imu, read_time_tag, ImuTimeBase, STANDARD_GRAVITY_MPS2,
};
use crate::{logcsv, ReplayError};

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
    /// A ROS 2 bag (MCAP + CDR), imported by the `vdbench-rosbag` crate
    /// (`vdbench_rosbag::read_drive`); [`detect_format`] never returns it.
    /// Treated like the documented CSV: repeats kept, no reference unless
    /// a reference topic is read.
    Rosbag {
        /// The bag.
        bag: PathBuf,
        /// The `sensor_msgs/msg/Imu` topic read.
        imu_topic: String,
        /// The `sensor_msgs/msg/NavSatFix` topic read as GNSS.
        gnss_topic: String,
        /// The reference topic read, if any.
        reference_topic: Option<String>,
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
        DriveFormat::Rosbag { bag, .. } => Err(ReplayError::UnknownFormat {
            dir: bag.clone(),
            detail: "a ROS 2 bag is imported by vdbench_rosbag::read_drive, not read_drive".into(),
        }),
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
                    ahrs_roll_pitch_rad: [f64::NAN; 2],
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
    /// The static window used, relative to t0 \[s\] (None when initialised in motion).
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
    /// Levelled, decimated IMU in body axes; ψ per [`HeadingSource`] (NaN if
    /// none); `imu3d` the same samples as measured in the IMU's vehicle axes
    /// (when the log has all six axes).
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
    /// The initialisation, for estimators that start from it (es-ins): the
    /// attitude of the `imu3d` axes, heading, velocity, gyro bias.
    pub init: Initialisation,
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

//! Format detection and import ([`read_drive`]); the front end itself is
//! [`crate::process_drive`] (src/process.rs), its options [`crate::options`],
//! and [`crate::load_drive`] (src/process.rs) does both.

use std::path::{Path, PathBuf};

use vdbench_types::{GnssFix, ImuSample, TruthSample};

use crate::frontend::{interpolate_truth, Levelling};
use crate::geodesy::Geodetic;
use crate::init::Initialisation;
use crate::options::HeadingSource;
use crate::records::{FixQuality, PositionRecord, RawImuSample};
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
    // A log folder as upstream publishes it also holds the receiver's raw
    // binary stream with its own time tag (X.ubx + X.ubx.tag): an IMU
    // capture is text, so binary captures are not candidates.
    let tagged: Vec<(PathBuf, PathBuf)> = files
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "tag"))
        .filter_map(|tag| {
            let raw = tag.with_extension("");
            (raw.is_file() && looks_like_text(&raw)).then(|| (raw, tag.clone()))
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

/// Whether the first 4 KiB of `path` are printable text (an IMU capture),
/// not a binary stream (UBX, RTCM).
fn looks_like_text(path: &Path) -> bool {
    use std::io::Read;
    let mut buf = [0u8; 4096];
    let n = std::fs::File::open(path)
        .and_then(|mut f| f.read(&mut buf))
        .unwrap_or(0);
    // An empty capture is a candidate: its reader names it as empty.
    buf[..n]
        .iter()
        .all(|&b| b == b'\n' || b == b'\r' || b == b'\t' || (0x20..0x7f).contains(&b))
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
    /// The clock its times are on (how a receiver's GPST goes onto it).
    pub clock: crate::time::LogClock,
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
                clock: crate::time::LogClock::Unknown,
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
                clock: crate::time::LogClock::Gpst,
                notes,
            })
        }
    }
}

// --------------------------------------------- robot data / reference ----

/// Where the GNSS the estimators fuse comes from (the first line of the
/// front end's notes says which).
#[derive(Debug, Clone, PartialEq)]
pub enum GnssSource {
    /// The receiver's fixes as the log recorded them: their times, rate, σ
    /// and velocity where present; nothing added.
    AsRecorded,
    /// An experiment made from an RTK-grade track: decimated and noised
    /// (`--degrade`); the recipe in words and the noise seed.
    Degraded {
        /// The recipe, in words.
        recipe: String,
        /// The noise seed.
        seed: u64,
    },
}

/// What the robot itself recorded: its IMU, the GNSS its estimators fuse
/// (as recorded, or degraded from an RTK track), and what the import noted.
/// It holds no reference: the front end ([`crate::process_drive`]) and every
/// estimator are built from this type, so a reference cannot leak into
/// them (issue 22). The reference is a [`ReferenceTrack`], read only by the
/// scorer ([`crate::reference_truth`]) and by options named *oracle*.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotLog {
    /// Where it came from.
    pub format: DriveFormat,
    /// The GNSS fixes the estimators fuse, absolute time.
    pub gnss: Vec<PositionRecord>,
    /// Where those fixes come from.
    pub gnss_source: GnssSource,
    /// IMU samples in sensor axes, SI units (repeats still in).
    pub imu: Vec<RawImuSample>,
    /// Lines read from the IMU file.
    pub imu_lines_read: usize,
    /// Boundary lines of a raw capture that were not parsed.
    pub imu_boundary_lines_dropped: usize,
    /// What the import did.
    pub notes: Vec<String>,
}

/// A reference track: for scoring only (and for explicit oracle options).
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceTrack {
    /// The file (or bag) it was read from, for messages.
    pub file: PathBuf,
    /// The track, absolute time.
    pub track: Vec<PositionRecord>,
}

impl RawDrive {
    /// The robot's own data with its GNSS as recorded.
    pub fn robot_as_recorded(&self) -> RobotLog {
        RobotLog {
            format: self.format.clone(),
            gnss: self.gnss.clone(),
            gnss_source: GnssSource::AsRecorded,
            imu: self.imu.clone(),
            imu_lines_read: self.imu_lines_read,
            imu_boundary_lines_dropped: self.imu_boundary_lines_dropped,
            notes: self.notes.clone(),
        }
    }

    /// The robot's data with its GNSS replaced by `gnss` (a degraded track).
    pub fn robot_with_gnss(&self, gnss: Vec<PositionRecord>, source: GnssSource) -> RobotLog {
        RobotLog {
            gnss,
            gnss_source: source,
            ..self.robot_as_recorded()
        }
    }

    /// The reference to score against: the log's separate reference, else —
    /// when its only position source is an RTK-grade track — that track.
    pub fn reference_track(&self) -> Option<ReferenceTrack> {
        match (&self.reference, &self.format) {
            (Some(r), _) => Some(ReferenceTrack {
                file: reference_file(&self.format),
                track: r.clone(),
            }),
            (None, _) if self.gnss_is_rtk_grade() => Some(ReferenceTrack {
                file: reference_file(&self.format),
                track: self.gnss.clone(),
            }),
            (None, _) => None,
        }
    }

    /// Whether the log's only position source is an RTK-grade track (no
    /// separate reference, and the GNSS is an RTKLIB solution or at least
    /// 90 % of its fixes say RTK fixed or float): then the default replay
    /// degrades it into a low-cost receiver and scores against it.
    pub fn only_source_is_rtk(&self) -> bool {
        self.reference.is_none() && self.gnss_is_rtk_grade()
    }

    fn gnss_is_rtk_grade(&self) -> bool {
        if matches!(self.format, DriveFormat::RtklibTrio { .. }) {
            return true;
        }
        let rtk = self
            .gnss
            .iter()
            .filter(|r| matches!(r.quality, Some(FixQuality::Fix | FixQuality::Float)))
            .count();
        !self.gnss.is_empty() && rtk as f64 >= 0.9 * self.gnss.len() as f64
    }
}

/// The file a log's reference comes from, for messages.
pub fn reference_file(format: &DriveFormat) -> PathBuf {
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
    /// The in-motion coarse alignment, when the front end ran one.
    pub alignment: Option<crate::align::Alignment>,
    /// GNSS fixes kept.
    pub gnss_fixes: usize,
    /// Of these, fixes with a known quality that is not RTK fixed.
    pub gnss_not_fixed: usize,
    /// The common span kept: last − first time \[s\].
    pub span_s: f64,
}

/// The streams of one replayed drive, times relative to `t0_s`: what the
/// estimators receive. Built from a [`RobotLog`] only (no reference).
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayData {
    /// Levelled, decimated IMU in body axes from [`Self::estimates_start_s`]
    /// on; ψ per [`HeadingSource`] (NaN if none); `imu3d` the same samples
    /// as measured in the IMU's vehicle axes (when the log has all six axes).
    pub imu: Vec<ImuSample>,
    /// The GNSS fixes the estimators fuse (from `estimates_start_s` on), in
    /// the map frame.
    pub gnss: Vec<GnssFix>,
    /// The front end's stream before `estimates_start_s` (its alignment
    /// windows): no estimator sees it; the replay measures the IMU's noise
    /// at rest on it.
    pub imu_before_start: Vec<ImuSample>,
    /// Where they come from.
    pub gnss_source: GnssSource,
    /// The map frame's origin (ENU there); None for local-x/y logs.
    pub origin: Option<Geodetic>,
    /// When the estimators start: the end of the alignment the front end
    /// needed (static levelling, in-motion coarse alignment), relative to
    /// `t0_s` \[s\]. No estimate exists before it (causal, issue 22).
    pub estimates_start_s: f64,
    /// What the front end did, one line each; the first says where the GNSS
    /// comes from.
    pub notes: Vec<String>,
    /// The common start, absolute (GPST seconds, unix-epoch style, for RTKLIB logs) \[s\].
    pub t0_s: f64,
    /// The numbers behind the notes.
    pub report: FrontEndReport,
    /// The initialisation, for estimators that start from it (es-ins): the
    /// attitude of the `imu3d` axes, heading, velocity, gyro bias.
    pub init: Initialisation,
}

/// The reference interpolated at `t_s` (None outside it).
pub fn reference_at(reference: &[TruthSample], t_s: f64) -> Option<TruthSample> {
    interpolate_truth(reference, t_s)
}

/// The reference interpolated at every IMU sample time (samples outside the
/// reference are skipped) — what a per-iteration scorer needs.
pub fn reference_at_imu_times(reference: &[TruthSample], imu: &[ImuSample]) -> Vec<TruthSample> {
    imu.iter()
        .filter_map(|s| interpolate_truth(reference, s.t_s))
        .collect()
}

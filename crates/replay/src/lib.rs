#![doc = include_str!("../README.md")]
#![deny(missing_docs)]

pub mod align;
pub mod allan;
pub mod degrade;
mod drive;
mod error;
pub mod frontend;
pub mod geodesy;
pub mod init;
mod init_step;
pub mod logcsv;
pub mod nmea;
pub mod options;
mod process;
pub mod records;
mod reference;
mod reference_frame;
pub mod rtklib;
mod table;
pub mod time;
pub mod ubx;

pub use align::{AlignParams, Alignment};
pub use degrade::{degrade, degrade_records, DegradeParams, PlanarPosition};
pub use drive::{
    detect_format, read_drive, reference_at, reference_at_imu_times, reference_file, DriveFormat,
    FrontEndReport, GnssSource, RawDrive, ReferenceTrack, ReplayData, RobotLog,
};
pub use error::ReplayError;
pub use frontend::{interpolate_truth, AxisMap, Levelling, SensorAxis, StaticDetect};
pub use init::{InitUsed, Initialisation};
pub use options::{
    AccelScale, FrontEndOptions, GradeCompensation, GyroBias, HeadingSource, ImuRate, InitMode,
    LevelMode, MountYaw, MovingInit, RepeatedRows,
};
pub use process::{load_drive, process_drive, process_drive_oracle};
pub use records::{FixQuality, Position, PositionRecord, RawImuSample, TrackPoint};
pub use reference::{reference_truth, reference_truth_noted};
pub use reference_frame::{ReferenceFrame, REFERENCE_ORIGIN_RANGES};
pub use rtklib::ImuTimeBase;

/// The file `name` in the log's directory (a log file's parent), if it
/// exists: where the files that belong to a log (`imu.yaml`, the robot's
/// `calibration.toml`) are looked for, by study and config alike.
pub fn beside_log(log: &std::path::Path, name: &str) -> Option<std::path::PathBuf> {
    let dir = if log.is_dir() {
        Some(log)
    } else {
        log.parent()
    };
    dir.map(|d| d.join(name)).filter(|p| p.is_file())
}

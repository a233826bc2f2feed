#![doc = include_str!("../README.md")]
#![deny(missing_docs)]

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
pub mod rtklib;
mod table;
pub mod time;
pub mod ubx;

pub use degrade::{degrade, DegradeParams, PlanarPosition};
pub use drive::{
    detect_format, load_drive, read_drive, DriveFormat, FrontEndReport, RawDrive, ReplayData,
};
pub use error::ReplayError;
pub use frontend::{interpolate_truth, AxisMap, Levelling, SensorAxis, StaticDetect};
pub use init::{InitUsed, Initialisation};
pub use options::{
    AccelScale, FrontEndOptions, GradeCompensation, GyroBias, HeadingSource, ImuRate, InitMode,
    LevelMode, MountYaw, MovingInit, RepeatedRows,
};
pub use process::process_drive;
pub use records::{FixQuality, Position, PositionRecord, RawImuSample, TrackPoint};
pub use rtklib::ImuTimeBase;

#![doc = include_str!("../README.md")]
#![deny(missing_docs)]

pub mod degrade;
mod drive;
mod error;
pub mod frontend;
pub mod geodesy;
pub mod logcsv;
pub mod records;
pub mod rtklib;
mod table;
pub mod time;

pub use degrade::{degrade, DegradeParams, PlanarPosition};
pub use drive::{
    detect_format, load_drive, process_drive, read_drive, AccelScale, DriveFormat, FrontEndOptions,
    FrontEndReport, GradeCompensation, GyroBias, HeadingSource, ImuRate, LevelMode, MountYaw,
    RawDrive, RepeatedRows, ReplayData,
};
pub use error::ReplayError;
pub use frontend::{interpolate_truth, AxisMap, Levelling, SensorAxis, StaticDetect};
pub use records::{FixQuality, Position, PositionRecord, RawImuSample, TrackPoint};
pub use rtklib::ImuTimeBase;

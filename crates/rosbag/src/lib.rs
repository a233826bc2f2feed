//! ROS 2 bags in, Foxglove out.
//!
//! * [`Bag`] reads a rosbag2 MCAP file (the default storage since ROS 2
//!   Iron) with the `mcap` crate; [`Bag::topics`] lists its topics, types,
//!   counts and rates (`vdbench replay BAG.mcap --list`).
//! * [`msgs`] decodes the CDR of `sensor_msgs/msg/Imu`,
//!   `sensor_msgs/msg/NavSatFix`, `nav_msgs/msg/Odometry` and
//!   `geometry_msgs/msg/PoseStamped` ([`cdr`]: a small reader with alignment
//!   and both byte orders).
//! * [`read_drive`] turns the chosen topics into the replay crate's
//!   [`vdbench_replay::RawDrive`], which the replay front end processes like
//!   any other log: header stamps; REP 103 axes (ENU world, FLU body); an
//!   [`ImuMount`] rotation for an IMU not mounted x-forward; NavSatFix
//!   `NO_FIX` messages dropped and σ from the position covariance; Imu
//!   orientation only where its covariance says it is valid (REP 145).
//! * [`export`] writes a run (truth, GNSS, IMU, every estimator's pose,
//!   twist and covariance, the cascade's diagnostics) as an MCAP file that
//!   Foxglove opens (`vdbench run|replay --mcap OUT.mcap`).
//!
//! Architecture invariant: reads bags and writes MCAP exports, knows no
//! estimator and no flags. A bad bag — truncated, corrupt, an unknown or
//! wrong type on a topic, stamps zero or going backwards, NaN fields — is a
//! [`RosbagError`] naming the file, topic, message index and field; never a
//! panic.
#![warn(missing_docs)]
// Errors carry the file, topic, field and the bag's listing for the user;
// they are built once, on the cold path, so their size does not matter.
#![allow(clippy::result_large_err)]

mod bag;
pub mod cdr;
mod convert;
mod error;
pub mod export;
pub mod msgs;
pub mod ros1;
pub mod write;

pub use bag::{listing, Bag, TopicInfo};
pub use convert::{
    choose_topics, drive_from_topics, is_mcap, read_drive, read_drive_file, BagSelection,
    ChosenTopics, ImuMount,
};
pub use error::RosbagError;

//! Robot bags in, Foxglove out.
//!
//! * [`Bag`] reads a bag of any storage a recorder writes — ROS 2 as MCAP
//!   (rosbag2's default since Iron), as SQLite `.db3` (the default up to
//!   Humble) or as a bag directory (`metadata.yaml` and its split files),
//!   and ROS 1 `.bag` (format 2.0, chunks uncompressed, bz2 or lz4) — as
//!   one topic layer: topics, types, encodings, messages. [`Bag::topics`]
//!   lists them (`vdbench replay BAG --list`).
//! * [`msgs`] decodes the CDR of `sensor_msgs/msg/Imu`,
//!   `sensor_msgs/msg/NavSatFix`, `nav_msgs/msg/Odometry` and
//!   `geometry_msgs/msg/PoseStamped` ([`cdr`]: a small reader with alignment
//!   and both byte orders); [`ros1`] the same types in ROS 1 serialisation.
//! * [`read_drive`] turns the chosen topics into the replay crate's
//!   [`vdbench_replay::RawDrive`], which the replay front end processes like
//!   any other log: header stamps as integer nanoseconds, seconds from the
//!   first stamp; REP 103 axes (ENU world, FLU body); an [`ImuMount`]
//!   rotation for an IMU not mounted x-forward; NavSatFix `NO_FIX` messages
//!   dropped and σ from the position covariance; Imu orientation only where
//!   its covariance says it is valid (REP 145).
//! * [`export`] writes a run (truth, GNSS, IMU, every estimator's pose,
//!   twist and covariance, the cascade's diagnostics) as an MCAP file that
//!   Foxglove opens (`vdbench run|replay --mcap OUT.mcap`).
//!
//! Architecture invariant: reads bags and writes MCAP exports, knows no
//! estimator and no flags. A bad bag — truncated, corrupt, an unknown or
//! wrong type on a topic, stamps going backwards, NaN fields — is a
//! [`RosbagError`] naming the file, topic, message index and field; never a
//! panic.
#![warn(missing_docs)]
// Errors carry the file, topic, field and the bag's listing for the user;
// they are built once, on the cold path, so their size does not matter.
#![allow(clippy::result_large_err)]

mod bag;
mod bagdir;
pub mod cdr;
mod checks;
mod convert;
mod db3;
mod error;
pub mod export;
mod mcap_file;
pub mod msgs;
pub mod ros1;
mod to_records;
mod topics;
pub mod write;

pub use topics::{Storage, TopicInfo, TopicMeta};

pub use bag::{is_bag, listing, Bag};
pub use convert::{
    choose_topics, drive_from_topics, read_drive, read_drive_file, BagSelection, ChosenTopics,
    ImuMount,
};
pub use error::RosbagError;

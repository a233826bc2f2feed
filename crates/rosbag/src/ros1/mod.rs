//! ROS 1 bags (format 2.0): interface the topic layer uses; the reader
//! itself lands from the `ros1` branch (this placeholder refuses every
//! ROS 1 bag with a clear error until then, and is replaced at the merge).

use std::path::{Path, PathBuf};

use crate::msgs::{DecodeError, Imu, NavSatFix, Odometry, PoseStamped};
use crate::{RosbagError, TopicInfo};

/// The first bytes of a ROS 1 bag.
pub const MAGIC: &[u8] = b"#ROSBAG V2.0\n";
/// The encoding name the topic layer gives ROS 1 topics.
pub const ENCODING: &str = "ros1";

/// A ROS 1 connection.
#[derive(Debug, Clone)]
pub struct Ros1Connection {
    /// Topic.
    pub topic: String,
    /// ROS 1 type.
    pub type_name: String,
    /// md5sum.
    pub md5sum: String,
}

/// A ROS 1 bag.
#[derive(Debug)]
pub struct Ros1Bag {
    path: PathBuf,
    bytes: Vec<u8>,
}

impl Ros1Bag {
    /// Reads the file.
    pub fn open(path: &Path) -> Result<Self, RosbagError> {
        let bytes = std::fs::read(path).map_err(|source| RosbagError::Io {
            file: path.to_path_buf(),
            source,
        })?;
        Ok(Self::from_bytes(path, bytes))
    }
    /// In memory.
    pub fn from_bytes(path: &Path, bytes: Vec<u8>) -> Self {
        Self {
            path: path.to_path_buf(),
            bytes,
        }
    }
    /// Size.
    pub fn len_bytes(&self) -> usize {
        self.bytes.len()
    }
    /// Walk.
    pub fn walk(
        &self,
        _on_connection: impl FnMut(u32, &Ros1Connection) -> Result<(), RosbagError>,
        _on_message: impl FnMut(u32, u64, &[u8]) -> Result<(), RosbagError>,
    ) -> Result<(), RosbagError> {
        Err(RosbagError::NotABag {
            file: self.path.clone(),
            detail: "ROS 1 bags are not read yet".into(),
        })
    }
    /// Summary.
    pub fn summary_topics(&self) -> Option<Vec<TopicInfo>> {
        None
    }
}

fn pending() -> DecodeError {
    DecodeError {
        field: "(ros1)",
        cdr: crate::cdr::CdrError {
            offset: 0,
            detail: "ROS 1 messages are not decoded yet".into(),
        },
    }
}
/// Imu.
pub fn decode_imu(_b: &[u8]) -> Result<Imu, DecodeError> {
    Err(pending())
}
/// NavSatFix.
pub fn decode_nav_sat_fix(_b: &[u8]) -> Result<NavSatFix, DecodeError> {
    Err(pending())
}
/// Odometry.
pub fn decode_odometry(_b: &[u8]) -> Result<Odometry, DecodeError> {
    Err(pending())
}
/// PoseStamped.
pub fn decode_pose_stamped(_b: &[u8]) -> Result<PoseStamped, DecodeError> {
    Err(pending())
}

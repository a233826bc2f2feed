//! The ROS 2 messages vdbench reads, decoded from CDR field by field (the
//! `.msg` definitions of `sensor_msgs`, `nav_msgs`, `geometry_msgs`,
//! `std_msgs`, `builtin_interfaces`), and their CDR encoders (for the
//! bench and the tests). A decode error names the field it was reading.

use crate::cdr::{CdrError, CdrReader, CdrWriter};
use vdbench_types::portable;

/// The ROS 2 type names read (the schema name of an MCAP channel).
pub mod type_name {
    /// `sensor_msgs/msg/Imu`.
    pub const IMU: &str = "sensor_msgs/msg/Imu";
    /// `sensor_msgs/msg/NavSatFix`.
    pub const NAV_SAT_FIX: &str = "sensor_msgs/msg/NavSatFix";
    /// `nav_msgs/msg/Odometry`.
    pub const ODOMETRY: &str = "nav_msgs/msg/Odometry";
    /// `geometry_msgs/msg/PoseStamped`.
    pub const POSE_STAMPED: &str = "geometry_msgs/msg/PoseStamped";
}

/// A decode failure: the field being read and the CDR error.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DecodeError {
    /// Dotted field path, e.g. `header.stamp.sec`, `linear_acceleration.z`.
    pub field: &'static str,
    /// Where and why.
    pub cdr: CdrError,
}

trait Field<T> {
    fn at(self, field: &'static str) -> Result<T, DecodeError>;
}

impl<T> Field<T> for Result<T, CdrError> {
    fn at(self, field: &'static str) -> Result<T, DecodeError> {
        self.map_err(|cdr| DecodeError { field, cdr })
    }
}

/// `std_msgs/msg/Header`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Header {
    /// `stamp.sec`.
    pub sec: i32,
    /// `stamp.nanosec`.
    pub nanosec: u32,
    /// `frame_id`.
    pub frame_id: String,
}

impl Header {
    /// The stamp in seconds: `sec + nanosec · 1e-9` (as the fixture script
    /// computes it, so a CSV of the same data holds the same doubles).
    pub fn t_s(&self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }

    fn read(r: &mut CdrReader) -> Result<Self, DecodeError> {
        Ok(Self {
            sec: r.i32().at("header.stamp.sec")?,
            nanosec: r.u32().at("header.stamp.nanosec")?,
            frame_id: r.string().at("header.frame_id")?,
        })
    }

    fn write(&self, w: &mut CdrWriter) {
        w.i32(self.sec).u32(self.nanosec).string(&self.frame_id);
    }
}

/// `sensor_msgs/msg/Imu`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Imu {
    /// Header (stamp, frame of the IMU).
    pub header: Header,
    /// `orientation` (x, y, z, w).
    pub orientation_xyzw: [f64; 4],
    /// `orientation_covariance`; element 0 = −1 means "no orientation" (REP 145).
    pub orientation_covariance: [f64; 9],
    /// `angular_velocity` [rad/s].
    pub angular_velocity: [f64; 3],
    /// `angular_velocity_covariance`.
    pub angular_velocity_covariance: [f64; 9],
    /// `linear_acceleration` [m/s²] (specific force: +g up at rest).
    pub linear_acceleration: [f64; 3],
    /// `linear_acceleration_covariance`.
    pub linear_acceleration_covariance: [f64; 9],
}

impl Imu {
    /// Decodes a CDR payload.
    pub fn decode(bytes: &[u8]) -> Result<Self, DecodeError> {
        let mut r = CdrReader::new(bytes).at("(encapsulation)")?;
        Ok(Self {
            header: Header::read(&mut r)?,
            orientation_xyzw: r.f64_array().at("orientation")?,
            orientation_covariance: r.f64_array().at("orientation_covariance")?,
            angular_velocity: r.f64_array().at("angular_velocity")?,
            angular_velocity_covariance: r.f64_array().at("angular_velocity_covariance")?,
            linear_acceleration: r.f64_array().at("linear_acceleration")?,
            linear_acceleration_covariance: r.f64_array().at("linear_acceleration_covariance")?,
        })
    }

    /// Encodes as CDR little-endian.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = CdrWriter::new();
        self.header.write(&mut w);
        w.f64s(&self.orientation_xyzw)
            .f64s(&self.orientation_covariance)
            .f64s(&self.angular_velocity)
            .f64s(&self.angular_velocity_covariance)
            .f64s(&self.linear_acceleration)
            .f64s(&self.linear_acceleration_covariance);
        w.into_bytes()
    }
}

/// `sensor_msgs/msg/NavSatFix` (with its `NavSatStatus`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NavSatFix {
    /// Header.
    pub header: Header,
    /// `status.status`: −1 no fix, 0 fix, 1 SBAS, 2 GBAS.
    pub status: i8,
    /// `status.service` bit mask (GPS 1, GLONASS 2, COMPASS 4, GALILEO 8).
    pub service: u16,
    /// `latitude` \[deg\].
    pub latitude_deg: f64,
    /// `longitude` \[deg\].
    pub longitude_deg: f64,
    /// `altitude` above the WGS-84 ellipsoid \[m\].
    pub altitude_m: f64,
    /// `position_covariance` in ENU \[m²\], row-major.
    pub position_covariance: [f64; 9],
    /// `position_covariance_type`: 0 unknown, 1 approximated, 2 diagonal known, 3 known.
    pub position_covariance_type: u8,
}

impl NavSatFix {
    /// `status.status` of a receiver without a fix.
    pub const STATUS_NO_FIX: i8 = -1;
    /// `position_covariance_type` when the covariance is unknown.
    pub const COVARIANCE_TYPE_UNKNOWN: u8 = 0;

    /// Decodes a CDR payload.
    pub fn decode(bytes: &[u8]) -> Result<Self, DecodeError> {
        let mut r = CdrReader::new(bytes).at("(encapsulation)")?;
        Ok(Self {
            header: Header::read(&mut r)?,
            status: r.i8().at("status.status")?,
            service: r.u16().at("status.service")?,
            latitude_deg: r.f64().at("latitude")?,
            longitude_deg: r.f64().at("longitude")?,
            altitude_m: r.f64().at("altitude")?,
            position_covariance: r.f64_array().at("position_covariance")?,
            position_covariance_type: r.u8().at("position_covariance_type")?,
        })
    }

    /// Encodes as CDR little-endian.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = CdrWriter::new();
        self.header.write(&mut w);
        w.i8(self.status)
            .u16(self.service)
            .f64s(&[self.latitude_deg, self.longitude_deg, self.altitude_m])
            .f64s(&self.position_covariance)
            .u8(self.position_covariance_type);
        w.into_bytes()
    }
}

/// `geometry_msgs/msg/Pose`: position and orientation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    /// `position` (x, y, z) \[m\].
    pub position: [f64; 3],
    /// `orientation` (x, y, z, w).
    pub orientation_xyzw: [f64; 4],
}

impl Pose {
    fn read(r: &mut CdrReader, p: &'static str, o: &'static str) -> Result<Self, DecodeError> {
        Ok(Self {
            position: r.f64_array().at(p)?,
            orientation_xyzw: r.f64_array().at(o)?,
        })
    }
}

/// `nav_msgs/msg/Odometry`.
#[derive(Debug, Clone, PartialEq)]
pub struct Odometry {
    /// Header (the pose's frame, e.g. `map` or `odom`).
    pub header: Header,
    /// `child_frame_id` (the twist's frame, e.g. `base_link`).
    pub child_frame_id: String,
    /// `pose.pose`.
    pub pose: Pose,
    /// `pose.covariance` (6×6, row-major; x, y, z, roll, pitch, yaw).
    pub pose_covariance: [f64; 36],
    /// `twist.twist.linear` in the child frame [m/s].
    pub twist_linear: [f64; 3],
    /// `twist.twist.angular` in the child frame [rad/s].
    pub twist_angular: [f64; 3],
    /// `twist.covariance` (6×6).
    pub twist_covariance: [f64; 36],
}

impl Odometry {
    /// Decodes a CDR payload.
    pub fn decode(bytes: &[u8]) -> Result<Self, DecodeError> {
        let mut r = CdrReader::new(bytes).at("(encapsulation)")?;
        Ok(Self {
            header: Header::read(&mut r)?,
            child_frame_id: r.string().at("child_frame_id")?,
            pose: Pose::read(&mut r, "pose.pose.position", "pose.pose.orientation")?,
            pose_covariance: r.f64_array().at("pose.covariance")?,
            twist_linear: r.f64_array().at("twist.twist.linear")?,
            twist_angular: r.f64_array().at("twist.twist.angular")?,
            twist_covariance: r.f64_array().at("twist.covariance")?,
        })
    }

    /// Encodes as CDR little-endian.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = CdrWriter::new();
        self.header.write(&mut w);
        w.string(&self.child_frame_id)
            .f64s(&self.pose.position)
            .f64s(&self.pose.orientation_xyzw)
            .f64s(&self.pose_covariance)
            .f64s(&self.twist_linear)
            .f64s(&self.twist_angular)
            .f64s(&self.twist_covariance);
        w.into_bytes()
    }
}

/// `geometry_msgs/msg/PoseStamped`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PoseStamped {
    /// Header.
    pub header: Header,
    /// `pose`.
    pub pose: Pose,
}

impl PoseStamped {
    /// Decodes a CDR payload.
    pub fn decode(bytes: &[u8]) -> Result<Self, DecodeError> {
        let mut r = CdrReader::new(bytes).at("(encapsulation)")?;
        Ok(Self {
            header: Header::read(&mut r)?,
            pose: Pose::read(&mut r, "pose.position", "pose.orientation")?,
        })
    }

    /// Encodes as CDR little-endian.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = CdrWriter::new();
        self.header.write(&mut w);
        w.f64s(&self.pose.position)
            .f64s(&self.pose.orientation_xyzw);
        w.into_bytes()
    }
}

/// Yaw ψ \[rad\] of a unit quaternion (x, y, z, w): the rotation about z of
/// its ZYX Euler angles, CCW from the world x axis (east in an ENU world,
/// REP 103) — the heading convention of SPEC §1.
pub fn yaw_of(q: [f64; 4]) -> f64 {
    let [x, y, z, w] = q;
    portable::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> Header {
        Header {
            sec: 1_752_003_262,
            nanosec: 250_000_000,
            frame_id: "imu_link".into(),
        }
    }

    #[test]
    fn imu_bytes_by_hand() {
        // header: sec (4), nanosec (4), frame_id "a" (len 2 → 4 + 2 bytes),
        // relative offset 14 → pad 2 → orientation at 16.
        let mut b = vec![0, 1, 0, 0];
        b.extend(10i32.to_le_bytes());
        b.extend(5u32.to_le_bytes());
        b.extend(2u32.to_le_bytes());
        b.extend(b"a\0");
        b.extend([0, 0]);
        let values: Vec<f64> = (0..4 + 9 + 3 + 9 + 3 + 9).map(f64::from).collect();
        for v in &values {
            b.extend(v.to_le_bytes());
        }
        let m = Imu::decode(&b).unwrap();
        assert_eq!((m.header.sec, m.header.nanosec), (10, 5));
        assert_eq!(m.header.frame_id, "a");
        assert_eq!(m.orientation_xyzw, [0.0, 1.0, 2.0, 3.0]);
        assert_eq!(m.angular_velocity, [13.0, 14.0, 15.0]);
        assert_eq!(m.linear_acceleration, [25.0, 26.0, 27.0]);
        assert_eq!(m.linear_acceleration_covariance[8], 36.0);
        assert_eq!(m.encode(), b, "the encoder writes the same bytes");
        // Cut inside linear_acceleration: the error names it.
        let e = Imu::decode(&b[..b.len() - 9 * 8 - 4]).unwrap_err();
        assert_eq!(e.field, "linear_acceleration");
    }

    #[test]
    fn navsatfix_status_and_alignment() {
        let m = NavSatFix {
            header: header(),
            status: -1,
            service: 1,
            latitude_deg: 40.1,
            longitude_deg: -105.1,
            altitude_m: 1601.5,
            position_covariance: [0.01, 0.0, 0.0, 0.0, 0.02, 0.0, 0.0, 0.0, 0.04],
            position_covariance_type: 2,
        };
        let b = m.encode();
        // header 4 + sec 4 + ns 4 + len 4 + "imu_link\0" 9 = 25 → status at
        // 25, service aligned to 26, latitude at 28 (relative 24: 8-aligned).
        assert_eq!(b[25], 0xFF);
        assert_eq!(u16::from_le_bytes([b[26], b[27]]), 1);
        assert_eq!(f64::from_le_bytes(b[28..36].try_into().unwrap()), 40.1);
        assert_eq!(b.len(), 28 + 3 * 8 + 9 * 8 + 1);
        assert_eq!(NavSatFix::decode(&b).unwrap(), m);
        let e = NavSatFix::decode(&b[..b.len() - 1]).unwrap_err();
        assert_eq!(e.field, "position_covariance_type");
    }

    #[test]
    fn odometry_and_pose_round_trip() {
        let o = Odometry {
            header: Header {
                frame_id: "map".into(),
                ..header()
            },
            child_frame_id: "base_link".into(),
            pose: Pose {
                position: [1.0, 2.0, 3.0],
                orientation_xyzw: [0.0, 0.0, portable::sin(0.5), portable::cos(0.5)],
            },
            pose_covariance: [0.5; 36],
            twist_linear: [4.0, 0.1, 0.0],
            twist_angular: [0.0, 0.0, 0.2],
            twist_covariance: [0.25; 36],
        };
        assert_eq!(Odometry::decode(&o.encode()).unwrap(), o);
        assert!((yaw_of(o.pose.orientation_xyzw) - 1.0).abs() < 1e-15);
        let p = PoseStamped {
            header: header(),
            pose: o.pose,
        };
        assert_eq!(PoseStamped::decode(&p.encode()).unwrap(), p);
        let e = PoseStamped::decode(&p.encode()[..40]).unwrap_err();
        assert_eq!(e.field, "pose.position");
    }

    #[test]
    fn stamp_in_seconds() {
        assert_eq!(header().t_s(), 1_752_003_262.0 + 0.25);
    }
}

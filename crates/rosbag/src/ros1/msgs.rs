//! The ROS 1 serialisation of the four message types vdbench reads,
//! decoded into the same structs as the ROS 2 CDR decoders
//! ([`crate::msgs`]), and encoded (for the bench and the tests).
//!
//! ROS 1 serialisation: little-endian, packed (no alignment, no
//! encapsulation header); a `string` is `u32` length + bytes (no NUL); a
//! fixed array just its elements; `std_msgs/Header` is `seq u32`, `stamp`
//! (`secs u32`, `nsecs u32`), `frame_id`. A decode error names the field
//! with its ROS 1 name (`header.stamp.secs`) and the byte offset.

use crate::cdr::CdrError;
use crate::msgs::{DecodeError, Header, Imu, NavSatFix, Odometry, Pose, PoseStamped};

/// The ROS 1 type names read (a connection's `type` field).
pub mod type_name {
    /// `sensor_msgs/Imu`.
    pub const IMU: &str = "sensor_msgs/Imu";
    /// `sensor_msgs/NavSatFix`.
    pub const NAV_SAT_FIX: &str = "sensor_msgs/NavSatFix";
    /// `nav_msgs/Odometry`.
    pub const ODOMETRY: &str = "nav_msgs/Odometry";
    /// `geometry_msgs/PoseStamped`.
    pub const POSE_STAMPED: &str = "geometry_msgs/PoseStamped";
}

/// The md5sum of the standard definition of a ROS 1 type (as `rosmsg md5`
/// and every recorder write it), for the four types read; `None` for any
/// other. A connection with another md5sum was recorded from a different
/// definition, whose bytes these decoders would misread.
pub fn ros1_md5(type_name: &str) -> Option<&'static str> {
    match type_name {
        type_name::IMU => Some("6a62c6daae103f4ff57a132d6f95cec2"),
        type_name::NAV_SAT_FIX => Some("2d3a8cd499b9b4a0249fb98fd05cfa48"),
        type_name::ODOMETRY => Some("cd5e73d190d741a2f92e81eda573aca7"),
        type_name::POSE_STAMPED => Some("d3812c3cbc69362b77dc0b19b345f8f5"),
        _ => None,
    }
}

/// The ROS 2 name of a ROS 1 type (`sensor_msgs/Imu` →
/// `sensor_msgs/msg/Imu`), the names [`crate::msgs::type_name`] holds;
/// `None` for a name that is not `package/Type`.
pub fn ros2_type_name(ros1: &str) -> Option<String> {
    let (package, ty) = ros1.split_once('/')?;
    (!package.is_empty() && !ty.is_empty() && !ty.contains('/'))
        .then(|| format!("{package}/msg/{ty}"))
}

/// Reads one ROS 1 message: packed little-endian.
struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn new(buf: &'a [u8]) -> Self {
        Self { buf, pos: 0 }
    }

    fn fail(&self, field: &'static str, n: usize, what: &str) -> DecodeError {
        DecodeError {
            field,
            cdr: CdrError {
                offset: self.pos.min(self.buf.len()),
                detail: format!(
                    "the message ends before its {what} ({n} bytes, {} left)",
                    self.buf.len().saturating_sub(self.pos)
                ),
            },
        }
    }

    fn take<const N: usize>(
        &mut self,
        field: &'static str,
        what: &str,
    ) -> Result<[u8; N], DecodeError> {
        let end = self.pos + N;
        let Some(b) = self.buf.get(self.pos..end) else {
            return Err(self.fail(field, N, what));
        };
        let mut a = [0u8; N];
        a.copy_from_slice(b);
        self.pos = end;
        Ok(a)
    }

    fn i8(&mut self, field: &'static str) -> Result<i8, DecodeError> {
        Ok(i8::from_le_bytes(self.take::<1>(field, "int8")?))
    }

    fn u8(&mut self, field: &'static str) -> Result<u8, DecodeError> {
        Ok(self.take::<1>(field, "uint8")?[0])
    }

    fn u16(&mut self, field: &'static str) -> Result<u16, DecodeError> {
        Ok(u16::from_le_bytes(self.take::<2>(field, "uint16")?))
    }

    fn u32(&mut self, field: &'static str) -> Result<u32, DecodeError> {
        Ok(u32::from_le_bytes(self.take::<4>(field, "uint32")?))
    }

    fn f64(&mut self, field: &'static str) -> Result<f64, DecodeError> {
        Ok(f64::from_le_bytes(self.take::<8>(field, "float64")?))
    }

    /// `float64[N]`, or `N` consecutive `float64` fields (a `Vector3`).
    fn f64s<const N: usize>(&mut self, field: &'static str) -> Result<[f64; N], DecodeError> {
        let need = 8 * N;
        let Some(b) = self.buf.get(self.pos..self.pos + need) else {
            return Err(self.fail(field, need, "float64 values"));
        };
        let mut out = [0.0; N];
        for (v, c) in out.iter_mut().zip(b.chunks_exact(8)) {
            *v = f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]);
        }
        self.pos += need;
        Ok(out)
    }

    fn string(&mut self, field: &'static str) -> Result<String, DecodeError> {
        let at = self.pos;
        let len = self.u32(field)? as usize;
        let start = self.pos;
        let Some(bytes) = start.checked_add(len).and_then(|e| self.buf.get(start..e)) else {
            return Err(DecodeError {
                field,
                cdr: CdrError {
                    offset: at,
                    detail: format!(
                        "a string of {len} bytes, but only {} bytes are left",
                        self.buf.len() - start
                    ),
                },
            });
        };
        let s = std::str::from_utf8(bytes).map_err(|e| DecodeError {
            field,
            cdr: CdrError {
                offset: start + e.valid_up_to(),
                detail: "a string that is not UTF-8".into(),
            },
        })?;
        self.pos = start + len;
        Ok(s.to_owned())
    }

    /// `std_msgs/Header`; `seq` is read and dropped (nothing uses it), a
    /// `secs` above `i32::MAX` (after 2038-01-19) is refused: the shared
    /// [`Header`] holds ROS 2's `int32 sec`.
    fn header(&mut self) -> Result<Header, DecodeError> {
        self.u32("header.seq")?;
        let at = self.pos;
        let secs = self.u32("header.stamp.secs")?;
        let sec = i32::try_from(secs).map_err(|_| DecodeError {
            field: "header.stamp.secs",
            cdr: CdrError {
                offset: at,
                detail: format!(
                    "{secs} s is after 2038-01-19 (above {}, the largest stamp a ROS 2 header holds)",
                    i32::MAX
                ),
            },
        })?;
        Ok(Header {
            sec,
            nanosec: self.u32("header.stamp.nsecs")?,
            frame_id: self.string("header.frame_id")?,
        })
    }

    fn pose(&mut self, p: &'static str, o: &'static str) -> Result<Pose, DecodeError> {
        Ok(Pose {
            position: self.f64s(p)?,
            orientation_xyzw: self.f64s(o)?,
        })
    }

    /// Every byte read: a longer message is another type (or definition).
    fn end(self) -> Result<(), DecodeError> {
        if self.pos == self.buf.len() {
            return Ok(());
        }
        Err(DecodeError {
            field: "(end of message)",
            cdr: CdrError {
                offset: self.pos,
                detail: format!(
                    "{} bytes after the last field: the message is longer than its type",
                    self.buf.len() - self.pos
                ),
            },
        })
    }
}

/// Decodes a ROS 1 `sensor_msgs/Imu`.
pub fn decode_imu(bytes: &[u8]) -> Result<Imu, DecodeError> {
    let mut r = Reader::new(bytes);
    let m = Imu {
        header: r.header()?,
        orientation_xyzw: r.f64s("orientation")?,
        orientation_covariance: r.f64s("orientation_covariance")?,
        angular_velocity: r.f64s("angular_velocity")?,
        angular_velocity_covariance: r.f64s("angular_velocity_covariance")?,
        linear_acceleration: r.f64s("linear_acceleration")?,
        linear_acceleration_covariance: r.f64s("linear_acceleration_covariance")?,
    };
    r.end()?;
    Ok(m)
}

/// Decodes a ROS 1 `sensor_msgs/NavSatFix` (with its `NavSatStatus`).
pub fn decode_nav_sat_fix(bytes: &[u8]) -> Result<NavSatFix, DecodeError> {
    let mut r = Reader::new(bytes);
    let m = NavSatFix {
        header: r.header()?,
        status: r.i8("status.status")?,
        service: r.u16("status.service")?,
        latitude_deg: r.f64("latitude")?,
        longitude_deg: r.f64("longitude")?,
        altitude_m: r.f64("altitude")?,
        position_covariance: r.f64s("position_covariance")?,
        position_covariance_type: r.u8("position_covariance_type")?,
    };
    r.end()?;
    Ok(m)
}

/// Decodes a ROS 1 `nav_msgs/Odometry`.
pub fn decode_odometry(bytes: &[u8]) -> Result<Odometry, DecodeError> {
    let mut r = Reader::new(bytes);
    let m = Odometry {
        header: r.header()?,
        child_frame_id: r.string("child_frame_id")?,
        pose: r.pose("pose.pose.position", "pose.pose.orientation")?,
        pose_covariance: r.f64s("pose.covariance")?,
        twist_linear: r.f64s("twist.twist.linear")?,
        twist_angular: r.f64s("twist.twist.angular")?,
        twist_covariance: r.f64s("twist.covariance")?,
    };
    r.end()?;
    Ok(m)
}

/// Decodes a ROS 1 `geometry_msgs/PoseStamped`.
pub fn decode_pose_stamped(bytes: &[u8]) -> Result<PoseStamped, DecodeError> {
    let mut r = Reader::new(bytes);
    let m = PoseStamped {
        header: r.header()?,
        pose: r.pose("pose.position", "pose.orientation")?,
    };
    r.end()?;
    Ok(m)
}

/// Writes ROS 1 messages (the bench and the tests; vdbench never writes
/// ROS 1 data). `seq` is the header's sequence number.
pub mod encode {
    use super::{Header, Imu, NavSatFix, Odometry, PoseStamped};

    fn f64s(b: &mut Vec<u8>, v: &[f64]) {
        for x in v {
            b.extend(x.to_le_bytes());
        }
    }

    fn string(b: &mut Vec<u8>, s: &str) {
        b.extend(u32::try_from(s.len()).unwrap_or(u32::MAX).to_le_bytes());
        b.extend(s.as_bytes());
    }

    fn header(b: &mut Vec<u8>, seq: u32, h: &Header) {
        b.extend(seq.to_le_bytes());
        // A negative ROS 2 sec has no ROS 1 form; the writer stores 0.
        b.extend(u32::try_from(h.sec).unwrap_or(0).to_le_bytes());
        b.extend(h.nanosec.to_le_bytes());
        string(b, &h.frame_id);
    }

    /// `sensor_msgs/Imu`.
    pub fn imu(seq: u32, m: &Imu) -> Vec<u8> {
        let mut b = Vec::with_capacity(4 + 12 + m.header.frame_id.len() + 37 * 8);
        header(&mut b, seq, &m.header);
        f64s(&mut b, &m.orientation_xyzw);
        f64s(&mut b, &m.orientation_covariance);
        f64s(&mut b, &m.angular_velocity);
        f64s(&mut b, &m.angular_velocity_covariance);
        f64s(&mut b, &m.linear_acceleration);
        f64s(&mut b, &m.linear_acceleration_covariance);
        b
    }

    /// `sensor_msgs/NavSatFix`.
    pub fn nav_sat_fix(seq: u32, m: &NavSatFix) -> Vec<u8> {
        let mut b = Vec::new();
        header(&mut b, seq, &m.header);
        b.extend(m.status.to_le_bytes());
        b.extend(m.service.to_le_bytes());
        f64s(&mut b, &[m.latitude_deg, m.longitude_deg, m.altitude_m]);
        f64s(&mut b, &m.position_covariance);
        b.push(m.position_covariance_type);
        b
    }

    /// `nav_msgs/Odometry`.
    pub fn odometry(seq: u32, m: &Odometry) -> Vec<u8> {
        let mut b = Vec::new();
        header(&mut b, seq, &m.header);
        string(&mut b, &m.child_frame_id);
        f64s(&mut b, &m.pose.position);
        f64s(&mut b, &m.pose.orientation_xyzw);
        f64s(&mut b, &m.pose_covariance);
        f64s(&mut b, &m.twist_linear);
        f64s(&mut b, &m.twist_angular);
        f64s(&mut b, &m.twist_covariance);
        b
    }

    /// `geometry_msgs/PoseStamped`.
    pub fn pose_stamped(seq: u32, m: &PoseStamped) -> Vec<u8> {
        let mut b = Vec::new();
        header(&mut b, seq, &m.header);
        f64s(&mut b, &m.pose.position);
        f64s(&mut b, &m.pose.orientation_xyzw);
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn imu_bytes_by_hand() {
        // seq 3, secs 1300000000, nsecs 5, frame_id "ab" (len 2, no NUL),
        // then 37 float64 without padding: header is 4 + 8 + 4 + 2 = 18 bytes.
        let mut b = 3u32.to_le_bytes().to_vec();
        b.extend(1_300_000_000u32.to_le_bytes());
        b.extend(5u32.to_le_bytes());
        b.extend(2u32.to_le_bytes());
        b.extend(b"ab");
        assert_eq!(b.len(), 18);
        for v in 0..37 {
            b.extend(f64::from(v).to_le_bytes());
        }
        let m = decode_imu(&b).unwrap();
        assert_eq!((m.header.sec, m.header.nanosec), (1_300_000_000, 5));
        assert_eq!(m.header.frame_id, "ab");
        assert_eq!(m.orientation_xyzw, [0.0, 1.0, 2.0, 3.0]);
        assert_eq!(m.orientation_covariance[8], 12.0);
        assert_eq!(m.angular_velocity, [13.0, 14.0, 15.0]);
        assert_eq!(m.linear_acceleration, [25.0, 26.0, 27.0]);
        assert_eq!(m.linear_acceleration_covariance[8], 36.0);
        assert_eq!(encode::imu(3, &m), b, "the encoder writes the same bytes");
        // Cut inside linear_acceleration (byte 18 + 25·8 + 4): named, with
        // the offset where that field starts.
        let e = decode_imu(&b[..18 + 25 * 8 + 4]).unwrap_err();
        assert_eq!(e.field, "linear_acceleration");
        assert_eq!(e.cdr.offset, 18 + 25 * 8);
        // One byte too many: another type.
        let mut long = b.clone();
        long.push(0);
        assert_eq!(decode_imu(&long).unwrap_err().field, "(end of message)");
    }

    #[test]
    fn a_stamp_after_2038_is_refused_by_name() {
        let mut b = 0u32.to_le_bytes().to_vec();
        b.extend((i32::MAX as u32 + 1).to_le_bytes());
        b.extend([0; 8]);
        let e = decode_pose_stamped(&b).unwrap_err();
        assert_eq!(e.field, "header.stamp.secs");
        assert_eq!(e.cdr.offset, 4);
        assert!(e.cdr.detail.contains("2147483648 s"), "{}", e.cdr);
        // i32::MAX itself is read.
        let m = PoseStamped {
            header: Header {
                sec: i32::MAX,
                ..Header::default()
            },
            ..PoseStamped::default()
        };
        assert_eq!(
            decode_pose_stamped(&encode::pose_stamped(0, &m)).unwrap(),
            m
        );
    }

    #[test]
    fn navsatfix_odometry_pose_round_trip_packed() {
        let header = Header {
            sec: 1_300_000_001,
            nanosec: 999_999_999,
            frame_id: "gnss".into(),
        };
        let f = NavSatFix {
            header: header.clone(),
            status: -1,
            service: 9,
            latitude_deg: 22.3,
            longitude_deg: 114.18,
            altitude_m: 5.5,
            position_covariance: [0.5; 9],
            position_covariance_type: 2,
        };
        let b = encode::nav_sat_fix(7, &f);
        // Packed: status right after the frame id (byte 4+8+4+4 = 20),
        // service at 21, latitude at 23.
        assert_eq!(b[20], 0xFF);
        assert_eq!(u16::from_le_bytes([b[21], b[22]]), 9);
        assert_eq!(f64::from_le_bytes(b[23..31].try_into().unwrap()), 22.3);
        assert_eq!(b.len(), 23 + 12 * 8 + 1);
        assert_eq!(decode_nav_sat_fix(&b).unwrap(), f);
        let e = decode_nav_sat_fix(&b[..b.len() - 1]).unwrap_err();
        assert_eq!(e.field, "position_covariance_type");
        let o = Odometry {
            header: header.clone(),
            child_frame_id: "base_link".into(),
            pose: Pose {
                position: [1.0, 2.0, 3.0],
                orientation_xyzw: [0.0, 0.0, 0.6, 0.8],
            },
            pose_covariance: [0.25; 36],
            twist_linear: [4.0, 0.0, 0.0],
            twist_angular: [0.0, 0.0, 0.1],
            twist_covariance: [0.125; 36],
        };
        let b = encode::odometry(1, &o);
        assert_eq!(b.len(), 4 + 8 + 8 + 13 + 7 * 8 + 36 * 8 + 6 * 8 + 36 * 8);
        assert_eq!(decode_odometry(&b).unwrap(), o);
        // A string length past the end names child_frame_id.
        let mut bad = b.clone();
        bad[20..24].copy_from_slice(&u32::MAX.to_le_bytes());
        let e = decode_odometry(&bad).unwrap_err();
        assert_eq!(e.field, "child_frame_id");
        assert!(e.cdr.detail.contains("4294967295 bytes"), "{}", e.cdr);
        let p = PoseStamped {
            header,
            pose: o.pose,
        };
        assert_eq!(
            decode_pose_stamped(&encode::pose_stamped(2, &p)).unwrap(),
            p
        );
    }

    #[test]
    fn md5_table_and_ros2_names() {
        assert_eq!(
            ros1_md5("sensor_msgs/Imu"),
            Some("6a62c6daae103f4ff57a132d6f95cec2")
        );
        assert_eq!(ros1_md5("sensor_msgs/msg/Imu"), None);
        assert_eq!(ros1_md5("std_msgs/String"), None);
        assert_eq!(
            ros2_type_name("nav_msgs/Odometry").as_deref(),
            Some(crate::msgs::type_name::ODOMETRY)
        );
        for ty in [
            type_name::IMU,
            type_name::NAV_SAT_FIX,
            type_name::ODOMETRY,
            type_name::POSE_STAMPED,
        ] {
            assert!(ros2_type_name(ty).is_some());
        }
        assert_eq!(ros2_type_name("Imu"), None);
        assert_eq!(ros2_type_name("a/msg/Imu"), None);
    }
}

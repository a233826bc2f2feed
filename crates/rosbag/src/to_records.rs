//! One decoded message → a replay record: the Imu in body axes (mount
//! rotation, REP 145 orientation), a NavSatFix with its σ, an Odometry or
//! PoseStamped reference in its local frame. [`Wire`] picks the decoder of
//! the topic's encoding (ROS 2 CDR or ROS 1).

use vdbench_replay::geodesy::Geodetic;
use vdbench_replay::{Position, PositionRecord, RawImuSample};
use vdbench_types::portable;

use crate::checks::{range, At, StampCheck};
use crate::msgs::{type_name, yaw_of, DecodeError, Imu, NavSatFix, Odometry, PoseStamped};
use crate::{ros1, RosbagError};

/// How a topic's messages are serialised.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Wire {
    /// ROS 2: CDR with its encapsulation header.
    Cdr,
    /// ROS 1: packed little-endian.
    Ros1,
}

impl Wire {
    /// The wire of a topic's encoding name; `None` for one vdbench cannot decode.
    pub(crate) fn of(encoding: &str) -> Option<Self> {
        match encoding {
            "cdr" => Some(Self::Cdr),
            ros1::ENCODING => Some(Self::Ros1),
            _ => None,
        }
    }

    pub(crate) fn imu(self, b: &[u8]) -> Result<Imu, DecodeError> {
        match self {
            Self::Cdr => Imu::decode(b),
            Self::Ros1 => ros1::decode_imu(b),
        }
    }

    pub(crate) fn nav_sat_fix(self, b: &[u8]) -> Result<NavSatFix, DecodeError> {
        match self {
            Self::Cdr => NavSatFix::decode(b),
            Self::Ros1 => ros1::decode_nav_sat_fix(b),
        }
    }

    fn odometry(self, b: &[u8]) -> Result<Odometry, DecodeError> {
        match self {
            Self::Cdr => Odometry::decode(b),
            Self::Ros1 => ros1::decode_odometry(b),
        }
    }

    fn pose_stamped(self, b: &[u8]) -> Result<PoseStamped, DecodeError> {
        match self {
            Self::Cdr => PoseStamped::decode(b),
            Self::Ros1 => ros1::decode_pose_stamped(b),
        }
    }
}

/// A type name in its ROS 2 form: ROS 1's `pkg/Type` is `pkg/msg/Type`;
/// a ROS 2 name is kept.
pub(crate) fn ros2_type_name(ty: &str) -> std::borrow::Cow<'_, str> {
    ros1::ros2_type_name(ty).map_or(ty.into(), Into::into)
}

/// What the conversion counted, for the notes.
#[derive(Debug, Default)]
pub(crate) struct Counts {
    pub imu_frames: Vec<String>,
    pub imu_orientation_used: usize,
    pub gnss_no_fix: usize,
    pub gnss_sigma_unknown: usize,
    pub reference_no_fix: usize,
    pub unstamped_dropped: usize,
}

pub(crate) fn mul(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}

/// R_body_imu · v, or v itself (bit for bit, −0.0 kept) without a mount rotation.
pub(crate) fn to_body(mount: Option<&[[f64; 3]; 3]>, v: [f64; 3]) -> [f64; 3] {
    mount.map_or(v, |m| mul(m, v))
}

fn mat_mul_bt(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    // a · bᵀ
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| (0..3).map(|k| a[i][k] * b[j][k]).sum()))
}

/// Rotation matrix of a unit quaternion (x, y, z, w), row-major.
fn quat_matrix(q: [f64; 4]) -> [[f64; 3]; 3] {
    let [x, y, z, w] = q;
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

/// One Imu message → a sample in body axes.
pub(crate) fn imu_sample(
    at: &At,
    msg: &Imu,
    r_body_imu: &[[f64; 3]; 3],
    counts: &mut Counts,
    mount: Option<&[[f64; 3]; 3]>,
) -> Result<RawImuSample, RosbagError> {
    let acc = at.vec3(
        &[
            "linear_acceleration.x",
            "linear_acceleration.y",
            "linear_acceleration.z",
        ],
        msg.linear_acceleration,
        range::ACCEL_MPS2,
        "a finite specific force within ±1000 m/s²",
    )?;
    let gyr = at.vec3(
        &[
            "angular_velocity.x",
            "angular_velocity.y",
            "angular_velocity.z",
        ],
        msg.angular_velocity,
        range::GYRO_RADPS,
        "a finite angular rate within ±100 rad/s",
    )?;
    if !counts.imu_frames.contains(&msg.header.frame_id) && counts.imu_frames.len() < 4 {
        counts.imu_frames.push(msg.header.frame_id.clone());
    }
    let (mut psi, mut roll_pitch) = (f64::NAN, [f64::NAN; 2]);
    // REP 145: orientation_covariance[0] = −1 says "no orientation".
    let c0 = msg.orientation_covariance[0];
    if c0.is_nan() {
        return Err(at.value(
            "orientation_covariance[0]",
            c0,
            "a number (−1: no orientation)",
        ));
    }
    if c0 != -1.0 {
        let q = at.unit_quaternion(
            "orientation",
            msg.orientation_xyzw,
            " while orientation_covariance[0] ≠ −1 says it is valid (set it to −1 when the IMU has no orientation, REP 145)",
        )?;
        // R_world_body = R_world_imu · R_body_imuᵀ; ψ, θ, φ its ZYX angles.
        let wb = mat_mul_bt(&quat_matrix(q), r_body_imu);
        psi = portable::atan2(wb[1][0], wb[0][0]);
        roll_pitch = [
            portable::atan2(wb[2][1], wb[2][2]),
            portable::asin((-wb[2][0]).clamp(-1.0, 1.0)),
        ];
        counts.imu_orientation_used += 1;
    }
    Ok(RawImuSample {
        // Set from the header stamp once the log's time origin is known.
        t_s: f64::NAN,
        accel_mps2: to_body(mount, acc),
        gyro_radps: to_body(mount, gyr),
        ahrs_psi_rad: psi,
        ahrs_roll_pitch_rad: roll_pitch,
    })
}

/// A NavSatFix with a fix → a geodetic record; σ from the covariance's
/// east and north variances when its type is not UNKNOWN.
pub(crate) fn fix_record(at: &At, msg: &NavSatFix) -> Result<PositionRecord, RosbagError> {
    let lat = at.finite_within(
        "latitude",
        msg.latitude_deg,
        90.0,
        "a latitude in [−90, 90]°",
    )?;
    let lon = at.finite_within(
        "longitude",
        msg.longitude_deg,
        360.0,
        "a longitude in [−360, 360]°",
    )?;
    let h = msg.altitude_m;
    if !(h.is_finite() && (range::HEIGHT_M.0..=range::HEIGHT_M.1).contains(&h)) {
        return Err(at.value("altitude", h, "a finite height in [−10 km, 100 km]"));
    }
    let sigma_m = if msg.position_covariance_type == NavSatFix::COVARIANCE_TYPE_UNKNOWN {
        f64::NAN
    } else {
        let c = &msg.position_covariance;
        let (ve, vn) = (c[0], c[4]);
        for (field, v) in [
            ("position_covariance[0]", ve),
            ("position_covariance[4]", vn),
        ] {
            if !(v.is_finite() && (0.0..=range::SIGMA_M * range::SIGMA_M).contains(&v)) {
                return Err(at.value(
                    field,
                    v,
                    "a finite variance in [0, 1e8] m² (or position_covariance_type 0, unknown)",
                ));
            }
        }
        (0.5 * (ve + vn)).sqrt()
    };
    Ok(PositionRecord {
        t_s: f64::NAN,
        position: Position::Geodetic(Geodetic::from_degrees(lat, lon, h)),
        sigma_m,
        quality: None,
        vel_enu_mps: [f64::NAN; 3],
        psi_rad: f64::NAN,
    })
}

/// A reference message → its stamp \[ns\] and record (None for a
/// NavSatFix without a fix).
/// Odometry and PoseStamped positions are local ENU metres (REP 103:
/// x east, y north), taken as the map frame's; Odometry's twist is in its
/// child (body) frame and is rotated into ENU by the pose's orientation.
pub(crate) fn reference_record(
    at: &At,
    ty: &str,
    wire: Wire,
    data: &[u8],
    stamps: &mut StampCheck,
    counts: &mut Counts,
) -> Result<Option<(i64, PositionRecord)>, RosbagError> {
    let local = |at: &At, p: [f64; 3]| -> Result<Position, RosbagError> {
        let xy = "a finite coordinate within ±1e8 m";
        Ok(Position::Local {
            x_m: at.finite_within("position.x", p[0], range::XY_M, xy)?,
            y_m: at.finite_within("position.y", p[1], range::XY_M, xy)?,
        })
    };
    match ros2_type_name(ty).as_ref() {
        type_name::NAV_SAT_FIX => {
            let msg = wire.nav_sat_fix(data).map_err(|e| at.decode(e))?;
            let ns = stamps.check(at, i64::from(msg.header.sec), msg.header.nanosec)?;
            if msg.status == NavSatFix::STATUS_NO_FIX {
                counts.reference_no_fix += 1;
                return Ok(None);
            }
            fix_record(at, &msg).map(|r| Some((ns, r)))
        }
        type_name::ODOMETRY => {
            let msg = wire.odometry(data).map_err(|e| at.decode(e))?;
            let ns = stamps.check(at, i64::from(msg.header.sec), msg.header.nanosec)?;
            let q = at.unit_quaternion("pose.pose.orientation", msg.pose.orientation_xyzw, "")?;
            let lin = at.vec3(
                &[
                    "twist.twist.linear.x",
                    "twist.twist.linear.y",
                    "twist.twist.linear.z",
                ],
                msg.twist_linear,
                range::VEL_MPS,
                "a finite velocity within ±1000 m/s",
            )?;
            let c = &msg.pose_covariance;
            let sigma_m = if c[0] > 0.0 && c[7] > 0.0 && c[0].is_finite() && c[7].is_finite() {
                (0.5 * (c[0] + c[7])).sqrt()
            } else {
                f64::NAN
            };
            Ok(Some((
                ns,
                PositionRecord {
                    t_s: f64::NAN,
                    position: local(at, msg.pose.position)?,
                    sigma_m,
                    quality: None,
                    vel_enu_mps: mul(&quat_matrix(q), lin),
                    psi_rad: yaw_of(q),
                },
            )))
        }
        _ => {
            let msg = wire.pose_stamped(data).map_err(|e| at.decode(e))?;
            let ns = stamps.check(at, i64::from(msg.header.sec), msg.header.nanosec)?;
            let q = at.unit_quaternion("pose.orientation", msg.pose.orientation_xyzw, "")?;
            Ok(Some((
                ns,
                PositionRecord {
                    t_s: f64::NAN,
                    position: local(at, msg.pose.position)?,
                    sigma_m: f64::NAN,
                    quality: None,
                    vel_enu_mps: [f64::NAN; 3],
                    psi_rad: yaw_of(q),
                },
            )))
        }
    }
}

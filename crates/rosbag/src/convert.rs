//! A bag's chosen topics → the replay crate's [`RawDrive`]: header stamps,
//! REP 103 axes (ENU world, FLU body), the IMU mount rotation, NavSatFix
//! status and covariance, Imu orientation only when its covariance says
//! it is valid (REP 145).

use std::path::Path;
use vdbench_types::portable;

use vdbench_replay::geodesy::Geodetic;
use vdbench_replay::{DriveFormat, Position, PositionRecord, RawDrive, RawImuSample};

use crate::bag::{listing, Bag, TopicInfo};
use crate::msgs::{type_name, yaw_of, DecodeError, Imu, NavSatFix, Odometry, PoseStamped};
use crate::RosbagError;

/// Which topics to read, and how the IMU sits on the robot.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BagSelection {
    /// The `sensor_msgs/msg/Imu` topic; `None`: the bag's only one.
    pub imu_topic: Option<String>,
    /// The `sensor_msgs/msg/NavSatFix` GNSS topic; `None`: the bag's only one.
    pub gnss_topic: Option<String>,
    /// The reference: `nav_msgs/msg/Odometry`, `geometry_msgs/msg/PoseStamped`
    /// or a second NavSatFix (an RTK receiver); `None`: the only candidate
    /// if there is exactly one, none if there is none.
    pub reference_topic: Option<String>,
    /// The IMU's orientation on the robot.
    pub mount: ImuMount,
}

/// The IMU frame's orientation in the robot's body frame (REP 103: x
/// forward, y left, z up), as a URDF joint's `rpy`: v_body = Rz(yaw) ·
/// Ry(pitch) · Rx(roll) · v_imu. Zero (the default) for an IMU mounted
/// x-forward, z-up; an IMU mounted backwards is yaw = 180°.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImuMount {
    /// Roll \[deg\].
    pub roll_deg: f64,
    /// Pitch \[deg\].
    pub pitch_deg: f64,
    /// Yaw \[deg\].
    pub yaw_deg: f64,
}

impl ImuMount {
    /// Checks the angles (finite, within ±360°).
    pub fn validate(&self) -> Result<(), RosbagError> {
        for v in [self.roll_deg, self.pitch_deg, self.yaw_deg] {
            if !(v.is_finite() && v.abs() <= 360.0) {
                return Err(RosbagError::InvalidOption {
                    option: "--imu-mount-rpy-deg",
                    value: format!("{},{},{}", self.roll_deg, self.pitch_deg, self.yaw_deg),
                    allowed: "three finite angles within ±360°",
                });
            }
        }
        Ok(())
    }

    /// R_body_imu, row-major.
    pub fn matrix(&self) -> [[f64; 3]; 3] {
        let (r, p, y) = (
            self.roll_deg.to_radians(),
            self.pitch_deg.to_radians(),
            self.yaw_deg.to_radians(),
        );
        let ((sr, cr), (sp, cp), (sy, cy)) = (
            portable::sin_cos(r),
            portable::sin_cos(p),
            portable::sin_cos(y),
        );
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    }

    fn is_identity(&self) -> bool {
        self.roll_deg == 0.0 && self.pitch_deg == 0.0 && self.yaw_deg == 0.0
    }
}

fn mul(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}

/// R_body_imu · v, or v itself (bit for bit, −0.0 kept) without a mount rotation.
fn to_body(mount: Option<&[[f64; 3]; 3]>, v: [f64; 3]) -> [f64; 3] {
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

/// Physical ranges (those of the documented CSV format, crate `replay`).
mod range {
    pub const ACCEL_MPS2: f64 = 1e3;
    pub const GYRO_RADPS: f64 = 100.0;
    pub const HEIGHT_M: (f64, f64) = (-1e4, 1e5);
    pub const XY_M: f64 = 1e8;
    pub const SIGMA_M: f64 = 1e4;
    pub const VEL_MPS: f64 = 1e3;
}

/// What the converter needs to say about one message.
struct At<'a> {
    file: &'a Path,
    topic: &'a str,
    index: usize,
}

impl At<'_> {
    fn value(&self, field: &str, value: impl std::fmt::Display, allowed: &str) -> RosbagError {
        RosbagError::Value {
            file: self.file.to_path_buf(),
            topic: self.topic.to_owned(),
            index: self.index,
            field: field.to_owned(),
            value: value.to_string(),
            allowed: allowed.to_owned(),
        }
    }

    fn decode(&self, e: DecodeError) -> RosbagError {
        RosbagError::Decode {
            file: self.file.to_path_buf(),
            topic: self.topic.to_owned(),
            index: self.index,
            field: e.field.to_owned(),
            detail: e.cdr.to_string(),
        }
    }

    fn finite_within(
        &self,
        field: &str,
        v: f64,
        max_abs: f64,
        allowed: &str,
    ) -> Result<f64, RosbagError> {
        if v.is_finite() && v.abs() <= max_abs {
            Ok(v)
        } else {
            Err(self.value(field, v, allowed))
        }
    }

    fn vec3(
        &self,
        field: &'static [&'static str; 3],
        v: [f64; 3],
        max_abs: f64,
        allowed: &str,
    ) -> Result<[f64; 3], RosbagError> {
        Ok([
            self.finite_within(field[0], v[0], max_abs, allowed)?,
            self.finite_within(field[1], v[1], max_abs, allowed)?,
            self.finite_within(field[2], v[2], max_abs, allowed)?,
        ])
    }

    /// A unit quaternion (|q| within 1e-3 of 1), finite.
    fn unit_quaternion(
        &self,
        field: &str,
        q: [f64; 4],
        why: &str,
    ) -> Result<[f64; 4], RosbagError> {
        let n = q.iter().map(|c| c * c).sum::<f64>().sqrt();
        if n.is_finite() && (n - 1.0).abs() <= 1e-3 {
            Ok(q.map(|c| c / n))
        } else {
            Err(self.value(
                field,
                format!("({}, {}, {}, {})", q[0], q[1], q[2], q[3]),
                &format!("a finite unit quaternion (x, y, z, w){why}"),
            ))
        }
    }
}

/// Stamps of one topic: never zero, never going backwards.
struct StampCheck {
    prev: Option<(i32, u32)>,
}

impl StampCheck {
    fn check(&mut self, at: &At, sec: i32, nanosec: u32) -> Result<f64, RosbagError> {
        let shown = format!("{sec}.{nanosec:09}");
        if nanosec >= 1_000_000_000 {
            return Err(at.value("header.stamp.nanosec", nanosec, "0..=999999999"));
        }
        if sec < 0 || (sec == 0 && nanosec == 0) {
            return Err(at.value(
                "header.stamp",
                shown,
                "a stamp after 1970 (a zero stamp means the driver did not stamp the message)",
            ));
        }
        if let Some(p) = self.prev {
            if (sec, nanosec) < p {
                return Err(at.value(
                    "header.stamp",
                    shown,
                    &format!(
                        "a stamp at or after the previous message's {}.{:09} (stamps must not go backwards)",
                        p.0, p.1
                    ),
                ));
            }
        }
        self.prev = Some((sec, nanosec));
        Ok(f64::from(sec) + f64::from(nanosec) * 1e-9)
    }
}

/// The three roles a topic can play.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Imu,
    Gnss,
    Reference,
}

impl Role {
    fn flag(self) -> &'static str {
        match self {
            Self::Imu => "--imu-topic",
            Self::Gnss => "--gnss-topic",
            Self::Reference => "--reference-topic",
        }
    }

    fn types(self) -> &'static [&'static str] {
        match self {
            Self::Imu => &[type_name::IMU],
            Self::Gnss => &[type_name::NAV_SAT_FIX],
            Self::Reference => &[
                type_name::ODOMETRY,
                type_name::POSE_STAMPED,
                type_name::NAV_SAT_FIX,
            ],
        }
    }
}

/// The topics [`read_drive`] reads.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChosenTopics {
    /// The Imu topic.
    pub imu: String,
    /// The GNSS NavSatFix topic.
    pub gnss: String,
    /// The reference topic and its type, if any.
    pub reference: Option<(String, String)>,
}

/// Resolves the selection against the bag's topics: a named topic must
/// exist with an allowed type; a left-out one must be unique. Errors carry
/// the listing.
pub fn choose_topics(
    file: &Path,
    topics: &[TopicInfo],
    sel: &BagSelection,
) -> Result<ChosenTopics, RosbagError> {
    let list = || listing(file, topics);
    let named = |role: Role, name: &str| -> Result<String, RosbagError> {
        let Some(t) = topics.iter().find(|t| t.topic == name) else {
            return Err(RosbagError::TopicChoice {
                file: file.to_path_buf(),
                detail: format!(
                    "{} {name}: no such topic with messages in the bag",
                    role.flag()
                ),
                listing: list(),
            });
        };
        if role.types().contains(&t.type_name.as_str()) {
            Ok(t.topic.clone())
        } else {
            Err(RosbagError::WrongType {
                file: file.to_path_buf(),
                topic: name.to_owned(),
                role: role.flag(),
                found: if t.type_name.is_empty() {
                    "(no schema)".into()
                } else {
                    t.type_name.clone()
                },
                expected: role.types().join(" or "),
                listing: list(),
            })
        }
    };
    let unique = |role: Role, candidates: Vec<&TopicInfo>| -> Result<Option<String>, RosbagError> {
        match candidates.as_slice() {
            [] => Ok(None),
            [one] => Ok(Some(one.topic.clone())),
            many => Err(RosbagError::TopicChoice {
                file: file.to_path_buf(),
                detail: format!(
                    "several topics could be the {} input ({}): choose one with {}",
                    match role {
                        Role::Imu => "IMU",
                        Role::Gnss => "GNSS",
                        Role::Reference => "reference",
                    },
                    many.iter()
                        .map(|t| t.topic.as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                    role.flag()
                ),
                listing: list(),
            }),
        }
    };
    let of_type = |ty: &str| {
        topics
            .iter()
            .filter(|t| t.type_name == ty)
            .collect::<Vec<_>>()
    };
    let required = |role: Role, given: &Option<String>| -> Result<String, RosbagError> {
        match given {
            Some(n) => named(role, n),
            None => {
                unique(role, of_type(role.types()[0]))?.ok_or_else(|| RosbagError::TopicChoice {
                    file: file.to_path_buf(),
                    detail: format!(
                        "the bag has no {} topic ({} is needed)",
                        role.types()[0],
                        role.flag()
                    ),
                    listing: list(),
                })
            }
        }
    };
    let imu = required(Role::Imu, &sel.imu_topic)?;
    // The GNSS: a NavSatFix that is not the named reference.
    let gnss = match &sel.gnss_topic {
        Some(n) => named(Role::Gnss, n)?,
        None => {
            let c: Vec<&TopicInfo> = of_type(type_name::NAV_SAT_FIX)
                .into_iter()
                .filter(|t| Some(&t.topic) != sel.reference_topic.as_ref())
                .collect();
            unique(Role::Gnss, c)?.ok_or_else(|| RosbagError::TopicChoice {
                file: file.to_path_buf(),
                detail:
                    "the bag has no sensor_msgs/msg/NavSatFix topic for the GNSS (--gnss-topic)"
                        .into(),
                listing: list(),
            })?
        }
    };
    let reference = match &sel.reference_topic {
        Some(n) if *n == gnss => {
            return Err(RosbagError::TopicChoice {
                file: file.to_path_buf(),
                detail: format!("--reference-topic {n} is also the GNSS topic: the reference must be an independent track"),
                listing: list(),
            })
        }
        Some(n) => Some(named(Role::Reference, n)?),
        None => unique(
            Role::Reference,
            topics
                .iter()
                .filter(|t| Role::Reference.types().contains(&t.type_name.as_str()))
                .filter(|t| t.topic != gnss)
                .collect(),
        )?,
    };
    let reference = reference.map(|r| {
        let ty = topics
            .iter()
            .find(|t| t.topic == r)
            .map_or_else(String::new, |t| t.type_name.clone());
        (r, ty)
    });
    Ok(ChosenTopics {
        imu,
        gnss,
        reference,
    })
}

/// What the conversion counted, for the notes.
#[derive(Debug, Default)]
struct Counts {
    imu_frames: Vec<String>,
    imu_orientation_used: usize,
    gnss_no_fix: usize,
    gnss_sigma_unknown: usize,
    reference_no_fix: usize,
}

/// Reads the chosen topics of `bag` into a [`RawDrive`] (times absolute,
/// the header stamps; IMU in body axes after the mount rotation).
pub fn read_drive(bag: &Bag, sel: &BagSelection) -> Result<RawDrive, RosbagError> {
    sel.mount.validate()?;
    // One pass over the messages when the summary names the topics; the
    // full listing pass otherwise, and for any error (its listing is exact).
    if let Some(topics) = bag.summary_topics() {
        if let Ok(chosen) = choose_topics(bag.path(), &topics, sel) {
            return drive_from_topics(bag, &topics, &chosen, &sel.mount);
        }
    }
    let topics = bag.topics()?;
    let chosen = choose_topics(bag.path(), &topics, sel)?;
    drive_from_topics(bag, &topics, &chosen, &sel.mount)
}

/// The role of channel `ch` in the drive (`None`: a topic not chosen),
/// checked: ROS 2 messages are CDR, and each role has its message type.
fn channel_role(
    file: &Path,
    topics: &[TopicInfo],
    chosen: &ChosenTopics,
    ch: &mcap::Channel,
) -> Result<Option<Role>, RosbagError> {
    let ref_name = chosen.reference.as_ref().map(|(n, _)| n.as_str());
    let ref_type = chosen.reference.as_ref().map_or("", |(_, t)| t.as_str());
    let role = if ch.topic == chosen.imu {
        Some(Role::Imu)
    } else if ch.topic == chosen.gnss {
        Some(Role::Gnss)
    } else if Some(ch.topic.as_str()) == ref_name {
        Some(Role::Reference)
    } else {
        None
    };
    if let Some(role) = role {
        if ch.message_encoding != "cdr" {
            return Err(RosbagError::Channel {
                file: file.to_path_buf(),
                topic: ch.topic.clone(),
                detail: format!(
                    "message encoding `{}`: ROS 2 bags are `cdr`",
                    ch.message_encoding
                ),
            });
        }
        let ty = ch.schema.as_ref().map_or("", |s| s.name.as_str());
        let want = match role {
            Role::Imu => type_name::IMU,
            Role::Gnss => type_name::NAV_SAT_FIX,
            Role::Reference => ref_type,
        };
        if ty != want {
            return Err(RosbagError::WrongType {
                file: file.to_path_buf(),
                topic: ch.topic.clone(),
                role: role.flag(),
                found: ty.to_owned(),
                expected: want.to_owned(),
                listing: listing(file, topics),
            });
        }
    }
    Ok(role)
}

/// [`read_drive`] with the topics already chosen.
pub fn drive_from_topics(
    bag: &Bag,
    topics: &[TopicInfo],
    chosen: &ChosenTopics,
    mount: &ImuMount,
) -> Result<RawDrive, RosbagError> {
    let file = bag.path().to_path_buf();
    let r_body_imu = mount.matrix();
    let mut role_of: Vec<Option<Role>> = Vec::new();
    let mut index = [0usize; 3];
    let mut stamps = [
        StampCheck { prev: None },
        StampCheck { prev: None },
        StampCheck { prev: None },
    ];
    let mut imu = Vec::new();
    let mut gnss = Vec::new();
    let mut reference = Vec::new();
    let mut counts = Counts::default();
    let ref_name = chosen.reference.as_ref().map(|(n, _)| n.as_str());
    let ref_type = chosen.reference.as_ref().map_or("", |(_, t)| t.as_str());
    let cells = std::cell::RefCell::new(&mut role_of);
    bag.walk(
        |id, ch| {
            let role = channel_role(&file, topics, chosen, ch)?;
            let mut r = cells.borrow_mut();
            let idx = usize::from(id);
            if r.len() <= idx {
                r.resize(idx + 1, None);
            }
            r[idx] = role;
            Ok(())
        },
        |m| {
            let Some(role) = cells.borrow()[usize::from(m.channel_id)] else {
                return Ok(());
            };
            let k = role as usize;
            let topic = match role {
                Role::Imu => chosen.imu.as_str(),
                Role::Gnss => chosen.gnss.as_str(),
                Role::Reference => ref_name.unwrap_or(""),
            };
            let at = At {
                file: &file,
                topic,
                index: index[k],
            };
            index[k] += 1;
            match role {
                Role::Imu => {
                    let msg = Imu::decode(m.data).map_err(|e| at.decode(e))?;
                    let t_s = stamps[k].check(&at, msg.header.sec, msg.header.nanosec)?;
                    let rotate = (!mount.is_identity()).then_some(&r_body_imu);
                    imu.push(imu_sample(
                        &at,
                        &msg,
                        t_s,
                        &r_body_imu,
                        &mut counts,
                        rotate,
                    )?);
                }
                Role::Gnss => {
                    let msg = NavSatFix::decode(m.data).map_err(|e| at.decode(e))?;
                    let t_s = stamps[k].check(&at, msg.header.sec, msg.header.nanosec)?;
                    if msg.status == NavSatFix::STATUS_NO_FIX {
                        counts.gnss_no_fix += 1;
                    } else {
                        let rec = fix_record(&at, &msg, t_s)?;
                        counts.gnss_sigma_unknown += usize::from(rec.sigma_m.is_nan());
                        gnss.push(rec);
                    }
                }
                Role::Reference => {
                    if let Some(rec) =
                        reference_record(&at, ref_type, m.data, &mut stamps[k], &mut counts)?
                    {
                        reference.push(rec);
                    }
                }
            }
            Ok(())
        },
    )?;
    for (n, what, topic) in [
        (imu.len(), "IMU messages", chosen.imu.as_str()),
        (
            gnss.len(),
            "GNSS fixes (status not NO_FIX)",
            chosen.gnss.as_str(),
        ),
    ] {
        if n < 2 {
            return Err(RosbagError::Empty {
                file: file.clone(),
                topic: topic.to_owned(),
                detail: format!("{n} {what}: at least 2 are needed"),
            });
        }
    }
    let notes = notes(
        bag,
        chosen,
        mount,
        &counts,
        imu.len(),
        gnss.len(),
        reference.len(),
    );
    let imu_lines_read = imu.len();
    Ok(RawDrive {
        format: DriveFormat::Rosbag {
            bag: file.clone(),
            imu_topic: chosen.imu.clone(),
            gnss_topic: chosen.gnss.clone(),
            reference_topic: ref_name.map(str::to_owned),
        },
        gnss,
        reference: chosen.reference.as_ref().map(|_| reference),
        imu,
        imu_lines_read,
        imu_boundary_lines_dropped: 0,
        notes,
    })
}

fn notes(
    bag: &Bag,
    chosen: &ChosenTopics,
    mount: &ImuMount,
    counts: &Counts,
    n_imu: usize,
    n_gnss: usize,
    n_ref: usize,
) -> Vec<String> {
    let name = bag
        .path()
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let mut notes = vec![format!(
        "format: ROS 2 bag {name} (MCAP, CDR): IMU {} ({n_imu} messages, frame {}), GNSS {} ({n_gnss} fixes){}",
        chosen.imu,
        if counts.imu_frames.is_empty() {
            "-".to_string()
        } else {
            counts.imu_frames.join(", ")
        },
        chosen.gnss,
        chosen.reference.as_ref().map_or_else(
            || ", no reference topic".to_string(),
            |(r, t)| format!(", reference {r} ({t}, {n_ref} messages)")
        )
    )];
    notes.push(if mount.is_identity() {
        "IMU axes: REP 103 body (x forward, y left, z up), no mount rotation".to_string()
    } else {
        format!(
            "IMU mount rotation rpy ({}, {}, {})° applied: v_body = Rz·Ry·Rx · v_imu",
            mount.roll_deg, mount.pitch_deg, mount.yaw_deg
        )
    });
    if counts.imu_orientation_used > 0 {
        notes.push(format!(
            "IMU orientation (covariance valid) on {} of {n_imu} messages: AHRS heading, roll, pitch",
            counts.imu_orientation_used
        ));
    }
    if counts.gnss_no_fix > 0 {
        notes.push(format!(
            "GNSS: {} NO_FIX messages dropped",
            counts.gnss_no_fix
        ));
    }
    if counts.gnss_sigma_unknown > 0 {
        notes.push(format!(
            "GNSS: {} fixes with position_covariance_type UNKNOWN (σ not known)",
            counts.gnss_sigma_unknown
        ));
    }
    if counts.reference_no_fix > 0 {
        notes.push(format!(
            "reference: {} NO_FIX messages dropped",
            counts.reference_no_fix
        ));
    }
    notes
}

/// One Imu message → a sample in body axes.
fn imu_sample(
    at: &At,
    msg: &Imu,
    t_s: f64,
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
        t_s,
        accel_mps2: to_body(mount, acc),
        gyro_radps: to_body(mount, gyr),
        ahrs_psi_rad: psi,
        ahrs_roll_pitch_rad: roll_pitch,
    })
}

/// A NavSatFix with a fix → a geodetic record; σ from the covariance's
/// east and north variances when its type is not UNKNOWN.
fn fix_record(at: &At, msg: &NavSatFix, t_s: f64) -> Result<PositionRecord, RosbagError> {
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
        t_s,
        position: Position::Geodetic(Geodetic::from_degrees(lat, lon, h)),
        sigma_m,
        quality: None,
        vel_enu_mps: [f64::NAN; 3],
        psi_rad: f64::NAN,
    })
}

/// A reference message → a record (None for a NavSatFix without a fix).
/// Odometry and PoseStamped positions are local ENU metres (REP 103:
/// x east, y north), taken as the map frame's; Odometry's twist is in its
/// child (body) frame and is rotated into ENU by the pose's orientation.
fn reference_record(
    at: &At,
    ty: &str,
    data: &[u8],
    stamps: &mut StampCheck,
    counts: &mut Counts,
) -> Result<Option<PositionRecord>, RosbagError> {
    let local = |at: &At, p: [f64; 3]| -> Result<Position, RosbagError> {
        let xy = "a finite coordinate within ±1e8 m";
        Ok(Position::Local {
            x_m: at.finite_within("position.x", p[0], range::XY_M, xy)?,
            y_m: at.finite_within("position.y", p[1], range::XY_M, xy)?,
        })
    };
    match ty {
        type_name::NAV_SAT_FIX => {
            let msg = NavSatFix::decode(data).map_err(|e| at.decode(e))?;
            let t_s = stamps.check(at, msg.header.sec, msg.header.nanosec)?;
            if msg.status == NavSatFix::STATUS_NO_FIX {
                counts.reference_no_fix += 1;
                return Ok(None);
            }
            fix_record(at, &msg, t_s).map(Some)
        }
        type_name::ODOMETRY => {
            let msg = Odometry::decode(data).map_err(|e| at.decode(e))?;
            let t_s = stamps.check(at, msg.header.sec, msg.header.nanosec)?;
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
            Ok(Some(PositionRecord {
                t_s,
                position: local(at, msg.pose.position)?,
                sigma_m,
                quality: None,
                vel_enu_mps: mul(&quat_matrix(q), lin),
                psi_rad: yaw_of(q),
            }))
        }
        _ => {
            let msg = PoseStamped::decode(data).map_err(|e| at.decode(e))?;
            let t_s = stamps.check(at, msg.header.sec, msg.header.nanosec)?;
            let q = at.unit_quaternion("pose.orientation", msg.pose.orientation_xyzw, "")?;
            Ok(Some(PositionRecord {
                t_s,
                position: local(at, msg.pose.position)?,
                sigma_m: f64::NAN,
                quality: None,
                vel_enu_mps: [f64::NAN; 3],
                psi_rad: yaw_of(q),
            }))
        }
    }
}

/// Reads the bag at `path` ([`Bag::open`] + [`read_drive`]).
pub fn read_drive_file(path: &Path, sel: &BagSelection) -> Result<RawDrive, RosbagError> {
    read_drive(&Bag::open(path)?, sel)
}

/// Whether `path` names an MCAP file (by its extension).
pub fn is_mcap(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap"))
}

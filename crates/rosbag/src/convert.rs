//! A bag's chosen topics → the replay crate's [`RawDrive`]: header stamps
//! (integer nanoseconds, then seconds since the log's first stamp),
//! REP 103 axes (ENU world, FLU body), the IMU mount rotation, NavSatFix
//! status and covariance, Imu orientation only when its covariance says
//! it is valid (REP 145).

use std::path::Path;
use vdbench_types::portable;

use vdbench_replay::{DriveFormat, PositionRecord, RawDrive, RawImuSample};

use crate::bag::{listing, Bag};
use crate::checks::{describe_origin, origin_ns, At, StampCheck, Stamped};
use crate::msgs::{type_name, NavSatFix};
use crate::to_records::{fix_record, imu_sample, reference_record, ros2_type_name, Counts, Wire};
use crate::topics::{TopicInfo, TopicMeta};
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

/// The named topic `name` for `role`: it must exist with an allowed type.
fn named_topic(
    file: &Path,
    topics: &[TopicInfo],
    role: Role,
    name: &str,
) -> Result<String, RosbagError> {
    let Some(t) = topics.iter().find(|t| t.topic == name) else {
        return Err(RosbagError::TopicChoice {
            file: file.to_path_buf(),
            detail: format!(
                "{} {name}: no such topic with messages in the bag",
                role.flag()
            ),
            listing: listing(file, topics),
        });
    };
    if role
        .types()
        .contains(&ros2_type_name(&t.type_name).as_ref())
    {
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
            listing: listing(file, topics),
        })
    }
}

/// The one candidate topic for a left-out `role` (`None` without any);
/// several are an error that asks for the flag.
fn unique_topic(
    file: &Path,
    topics: &[TopicInfo],
    role: Role,
    candidates: &[&TopicInfo],
) -> Result<Option<String>, RosbagError> {
    match candidates {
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
            listing: listing(file, topics),
        }),
    }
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
    let named = |role: Role, name: &str| named_topic(file, topics, role, name);
    let unique =
        |role: Role, candidates: Vec<&TopicInfo>| unique_topic(file, topics, role, &candidates);
    let of_type = |ty: &str| {
        topics
            .iter()
            .filter(|t| ros2_type_name(&t.type_name) == ty)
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
                .filter(|t| Role::Reference.types().contains(&ros2_type_name(&t.type_name).as_ref()))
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

/// Reads the chosen topics of `bag` into a [`RawDrive`]: times in seconds
/// since the log's first stamp (kept as integer nanoseconds until then),
/// IMU in body axes after the mount rotation.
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

/// The role of topic `meta` in the drive (`None`: a topic not chosen) and
/// its wire, checked: each role has its message type, and the encoding is
/// one vdbench decodes (ROS 2 CDR, ROS 1).
fn topic_role(
    file: &Path,
    topics: &[TopicInfo],
    chosen: &ChosenTopics,
    meta: &TopicMeta,
) -> Result<Option<(Role, Wire)>, RosbagError> {
    let ref_name = chosen.reference.as_ref().map(|(n, _)| n.as_str());
    let ref_type = chosen.reference.as_ref().map_or("", |(_, t)| t.as_str());
    let role = if meta.topic == chosen.imu {
        Role::Imu
    } else if meta.topic == chosen.gnss {
        Role::Gnss
    } else if Some(meta.topic.as_str()) == ref_name {
        Role::Reference
    } else {
        return Ok(None);
    };
    let Some(wire) = Wire::of(&meta.encoding) else {
        return Err(RosbagError::Channel {
            file: file.to_path_buf(),
            topic: meta.topic.clone(),
            detail: format!(
                "message encoding `{}`: vdbench decodes ROS 2 `cdr` and ROS 1 messages",
                meta.encoding
            ),
        });
    };
    let want = match role {
        Role::Imu => type_name::IMU,
        Role::Gnss => type_name::NAV_SAT_FIX,
        Role::Reference => ref_type,
    };
    if ros2_type_name(&meta.type_name) != ros2_type_name(want) {
        return Err(RosbagError::WrongType {
            file: file.to_path_buf(),
            topic: meta.topic.clone(),
            role: role.flag(),
            found: meta.type_name.clone(),
            expected: want.to_owned(),
            listing: listing(file, topics),
        });
    }
    Ok(Some((role, wire)))
}

/// The chosen topics' records, stamped in nanoseconds, as the walk fills them.
#[derive(Default)]
struct Collected {
    imu: Stamped<RawImuSample>,
    gnss: Stamped<PositionRecord>,
    reference: Stamped<PositionRecord>,
    counts: Counts,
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
    let rotate = (!mount.is_identity()).then_some(&r_body_imu);
    let mut role_of: Vec<Option<(Role, Wire)>> = Vec::new();
    let mut index = [0usize; 3];
    let mut stamps: [StampCheck; 3] = Default::default();
    let mut c = Collected::default();
    let ref_name = chosen.reference.as_ref().map(|(n, _)| n.as_str());
    let ref_type = chosen.reference.as_ref().map_or("", |(_, t)| t.as_str());
    let roles = std::cell::RefCell::new(&mut role_of);
    bag.walk(
        &mut |id, meta| {
            let role = topic_role(&file, topics, chosen, meta)?;
            let mut r = roles.borrow_mut();
            let idx = id as usize;
            if r.len() <= idx {
                r.resize(idx + 1, None);
            }
            r[idx] = role;
            Ok(())
        },
        &mut |m| {
            let Some((role, wire)) = roles.borrow().get(m.topic_id as usize).copied().flatten()
            else {
                return Ok(());
            };
            let k = role as usize;
            let at = At {
                file: &file,
                topic: match role {
                    Role::Imu => chosen.imu.as_str(),
                    Role::Gnss => chosen.gnss.as_str(),
                    Role::Reference => ref_name.unwrap_or(""),
                },
                index: index[k],
            };
            index[k] += 1;
            match role {
                Role::Imu => {
                    let msg = wire.imu(m.data).map_err(|e| at.decode(e))?;
                    let ns = stamps[k].check(&at, i64::from(msg.header.sec), msg.header.nanosec)?;
                    let s = imu_sample(&at, &msg, &r_body_imu, &mut c.counts, rotate)?;
                    c.imu.push(ns, s);
                }
                Role::Gnss => {
                    let msg = wire.nav_sat_fix(m.data).map_err(|e| at.decode(e))?;
                    let ns = stamps[k].check(&at, i64::from(msg.header.sec), msg.header.nanosec)?;
                    if msg.status == NavSatFix::STATUS_NO_FIX {
                        c.counts.gnss_no_fix += 1;
                    } else {
                        let rec = fix_record(&at, &msg)?;
                        c.counts.gnss_sigma_unknown += usize::from(rec.sigma_m.is_nan());
                        c.gnss.push(ns, rec);
                    }
                }
                Role::Reference => {
                    let rec = reference_record(
                        &at,
                        ref_type,
                        wire,
                        m.data,
                        &mut stamps[k],
                        &mut c.counts,
                    )?;
                    if let Some((ns, rec)) = rec {
                        c.reference.push(ns, rec);
                    }
                }
            }
            Ok(())
        },
    )?;
    finish(bag, chosen, mount, c)
}

/// Drops unstamped leads, checks the counts, and turns the stamps into
/// seconds since the log's first stamp.
fn finish(
    bag: &Bag,
    chosen: &ChosenTopics,
    mount: &ImuMount,
    mut c: Collected,
) -> Result<RawDrive, RosbagError> {
    let file = bag.path().to_path_buf();
    c.counts.unstamped_dropped = c.imu.drop_unstamped_lead()
        + c.gnss.drop_unstamped_lead()
        + c.reference.drop_unstamped_lead();
    for (n, what, topic) in [
        (c.imu.len(), "IMU messages", chosen.imu.as_str()),
        (
            c.gnss.len(),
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
    let origin = origin_ns([
        c.imu.ns.first().copied(),
        c.gnss.ns.first().copied(),
        c.reference.ns.first().copied(),
    ]);
    let (n_imu, n_gnss, n_ref) = (c.imu.len(), c.gnss.len(), c.reference.len());
    let mut notes = notes(bag, chosen, mount, &c.counts, n_imu, n_gnss, n_ref);
    notes.insert(1, describe_origin(origin));
    let ref_name = chosen.reference.as_ref().map(|(n, _)| n.clone());
    Ok(RawDrive {
        format: DriveFormat::Rosbag {
            bag: file,
            imu_topic: chosen.imu.clone(),
            gnss_topic: chosen.gnss.clone(),
            reference_topic: ref_name,
        },
        gnss: c.gnss.into_seconds(origin, |r, t| r.t_s = t),
        reference: chosen
            .reference
            .as_ref()
            .map(|_| c.reference.into_seconds(origin, |r, t| r.t_s = t)),
        imu: c.imu.into_seconds(origin, |s, t| s.t_s = t),
        imu_lines_read: n_imu,
        imu_boundary_lines_dropped: 0,
        clock: crate::checks::log_clock(origin),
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
    let files = match bag.file_count() {
        1 => String::new(),
        n => format!(", {n} files"),
    };
    let mut notes = vec![format!(
        "format: {} {name}{files}: IMU {} ({n_imu} messages, frame {}), GNSS {} ({n_gnss} fixes){}",
        bag.storage().describe(),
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
    for (n, what) in [
        (counts.gnss_no_fix, "GNSS: {} NO_FIX messages dropped"),
        (
            counts.gnss_sigma_unknown,
            "GNSS: {} fixes with position_covariance_type UNKNOWN (σ not known)",
        ),
        (counts.reference_no_fix, "reference: {} NO_FIX messages dropped"),
        (
            counts.unstamped_dropped,
            "{} messages stamped 0 before the first wall-clock stamp dropped (published before the driver stamped them)",
        ),
    ] {
        if n > 0 {
            notes.push(what.replace("{}", &n.to_string()));
        }
    }
    notes
}

/// Reads the bag at `path` ([`Bag::open`] + [`read_drive`]).
pub fn read_drive_file(path: &Path, sel: &BagSelection) -> Result<RawDrive, RosbagError> {
    read_drive(&Bag::open(path)?, sel)
}

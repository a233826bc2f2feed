//! `vdbench replay BAG`: the bag flags (`--imu-topic`,
//! `--gnss-topic`, `--reference-topic`, `--list`, `--imu-mount-rpy-deg`,
//! `--mcap`) and the import of a log, bag or not, into a
//! [`RawDrive`]. The reading is `vdbench_rosbag`'s; this file maps flags
//! and errors (a bad bag or topic choice exits 2).

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Result;
use vdbench_replay::{detect_format, read_drive, FrontEndOptions, RawDrive};
use vdbench_rosbag::{is_bag, listing, Bag, BagSelection, ImuMount, RosbagError};
use vdbench_study::replay::input_error;

use crate::UsageError;

/// The bag flags of `vdbench replay` (ROS 2 .mcap, .db3 or bag directory;
/// ROS 1 .bag), and `--mcap`.
#[derive(Debug, Clone, Default, PartialEq, clap::Args)]
pub struct BagFlags {
    /// With a bag (LOG = a ROS 2 .mcap, .db3 or bag directory, or a ROS 1
    /// .bag): the sensor_msgs Imu topic [default: the bag's only Imu topic]
    #[arg(long, value_name = "TOPIC")]
    pub imu_topic: Option<String>,
    /// With a bag: the sensor_msgs NavSatFix topic of the GNSS
    /// [default: the bag's only NavSatFix topic]
    #[arg(long, value_name = "TOPIC")]
    pub gnss_topic: Option<String>,
    /// With a bag: the reference (truth) topic: nav_msgs Odometry or
    /// geometry_msgs PoseStamped (a local map frame: see
    /// --reference-origin), or a second NavSatFix (an RTK receiver)
    /// [default: the only candidate]
    #[arg(long, value_name = "TOPIC")]
    pub reference_topic: Option<String>,
    /// With a bag: print its topics, types, message counts and rates, and exit.
    #[arg(long)]
    pub list: bool,
    /// The IMU's orientation on the robot (every log format; a bag's reader
    /// turns its samples) as a URDF joint's roll,pitch,yaw in degrees (v_body = Rz·Ry·Rx·v_imu; REP 103
    /// body axes x forward, y left, z up); e.g. 0,0,180 for an IMU mounted
    /// backwards [default: 0,0,0]
    #[arg(long, value_name = "R,P,Y", value_parser = parse_rpy, allow_hyphen_values = true)]
    pub imu_mount_rpy_deg: Option<[f64; 3]>,
    /// Also write the first seed's run (reference, GNSS, IMU, every
    /// estimator's pose, twist, covariance and error, the cascade's
    /// diagnostics) as an MCAP file for Foxglove (docs/FOXGLOVE.md).
    #[arg(long, value_name = "OUT.mcap")]
    pub mcap: Option<PathBuf>,
}

/// Parses `R,P,Y` (three finite numbers).
pub fn parse_rpy(s: &str) -> std::result::Result<[f64; 3], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| t.trim().parse::<f64>().ok().filter(|x| x.is_finite()))
        .collect::<Option<Vec<f64>>>()
        .ok_or_else(|| format!("expected three finite numbers `R,P,Y` in degrees, got `{s}`"))?;
    <[f64; 3]>::try_from(v)
        .map_err(|_| format!("expected three numbers `R,P,Y` in degrees, got `{s}`"))
}

impl BagFlags {
    fn selection(&self) -> BagSelection {
        let [roll_deg, pitch_deg, yaw_deg] = self.imu_mount_rpy_deg.unwrap_or_default();
        BagSelection {
            imu_topic: self.imu_topic.clone(),
            gnss_topic: self.gnss_topic.clone(),
            reference_topic: self.reference_topic.clone(),
            mount: ImuMount {
                roll_deg,
                pitch_deg,
                yaw_deg,
            },
        }
    }

    /// The bag-only flags given (for the error on a log that is no bag).
    fn bag_only(&self) -> Option<&'static str> {
        [
            (self.imu_topic.is_some(), "--imu-topic"),
            (self.gnss_topic.is_some(), "--gnss-topic"),
            (self.reference_topic.is_some(), "--reference-topic"),
            (self.list, "--list"),
        ]
        .into_iter()
        .find_map(|(given, flag)| given.then_some(flag))
    }
}

fn bag_error(e: RosbagError) -> anyhow::Error {
    UsageError(e.to_string()).into()
}

/// `--list`: prints the bag's topics and returns true (the command is done).
pub fn list(log: &Path, flags: &BagFlags) -> Result<bool> {
    if !flags.list {
        return Ok(false);
    }
    if !is_bag(log) {
        return Err(UsageError(format!(
            "--list lists the topics of a bag: {} is not a ROS 2 .mcap, .db3 or bag directory, nor a ROS 1 .bag",
            log.display()
        ))
        .into());
    }
    let bag = Bag::open(log).map_err(bag_error)?;
    let topics = bag.topics().map_err(bag_error)?;
    let mut out = std::io::stdout().lock();
    write!(out, "{}", listing(log, &topics))?;
    writeln!(
        out,
        "replay it with: vdbench replay {} --imu-topic TOPIC --gnss-topic TOPIC --reference-topic TOPIC",
        log.display()
    )?;
    Ok(true)
}

/// Reads the log: a bag (ROS 2 `.mcap`, `.db3` or bag directory, ROS 1
/// `.bag`) through `vdbench_rosbag`, else a log directory as before
/// (`detect_format` + `read_drive`).
pub fn read_raw(log: &Path, flags: &BagFlags) -> Result<RawDrive> {
    if is_bag(log) {
        return vdbench_rosbag::read_drive_file(log, &flags.selection()).map_err(bag_error);
    }
    if let Some(flag) = flags.bag_only() {
        return Err(UsageError(format!(
            "{flag} applies to a bag (ROS 2 .mcap, .db3 or bag directory; ROS 1 .bag), not to {}",
            log.display()
        ))
        .into());
    }
    let format = detect_format(log).map_err(input_error)?;
    read_drive(&format, FrontEndOptions::default().imu_time_base).map_err(input_error)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpy_parses_three_numbers() {
        assert_eq!(parse_rpy("0,0,180"), Ok([0.0, 0.0, 180.0]));
        assert_eq!(parse_rpy(" -90, 0 ,1.5"), Ok([-90.0, 0.0, 1.5]));
        assert!(parse_rpy("0,0").unwrap_err().contains("R,P,Y"));
        assert!(parse_rpy("0,0,nan").is_err());
        assert!(parse_rpy("a,b,c").is_err());
    }

    #[test]
    fn bag_flags_on_a_directory_are_refused() {
        let f = BagFlags {
            gnss_topic: Some("/fix".into()),
            ..BagFlags::default()
        };
        let e = read_raw(Path::new("some_dir"), &f).unwrap_err().to_string();
        assert!(e.starts_with("--gnss-topic applies to a bag"), "{e}");
        let e = list(
            Path::new("x.csv"),
            &BagFlags {
                list: true,
                ..BagFlags::default()
            },
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("is not a ROS 2 .mcap, .db3 or bag directory"),
            "{e}"
        );
    }
}

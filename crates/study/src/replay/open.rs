//! One way in for every log: [`open_log`] reads a log directory (documented
//! CSV, RTKLIB `.pos` + raw IMU), a ROS 2 bag (`.mcap`, `.db3`, a bag
//! directory) or a ROS 1 `.bag` into a [`RawDrive`], with the same
//! [`LogOptions`] (a bag's topics and IMU mount, the robot's own receiver
//! log and its clock, the cut and thinning of the raw log) for `vdbench
//! replay`, `vdbench tune --replay`, `vdbench allan` and Python's
//! `replay()`.

use std::path::{Path, PathBuf};

use anyhow::Result;
use vdbench_replay::{detect_format, read_drive, FrontEndOptions, RawDrive};
use vdbench_rosbag::{is_bag, listing, Bag, BagSelection, RosbagError};

use super::input_error;
use crate::UsageError;

/// How a log is read before the front end.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LogOptions {
    /// A bag's topics and the IMU's mount on the robot (the bag's reader
    /// turns its samples; other logs get the mount in the front end).
    pub bag: BagSelection,
    /// The robot's own receiver log (UBX, NMEA or a gnss.csv) fused in
    /// place of the log's GNSS (`--gnss-file`).
    pub gnss_file: Option<PathBuf>,
    /// Log time = receiver GPST + this (`--gnss-time-offset`) [s].
    pub gnss_time_offset_s: Option<f64>,
    /// Drop the log's first S seconds after the common start (`--cut-start`).
    pub cut_start_s: Option<f64>,
    /// Keep every N-th raw IMU row (`--imu-every`).
    pub imu_every: Option<u64>,
}

impl LogOptions {
    /// Whether a bag's topic was chosen (such a choice is refused on a log
    /// that is no bag).
    fn bag_only(&self) -> Option<&'static str> {
        [
            (self.bag.imu_topic.is_some(), "--imu-topic"),
            (self.bag.gnss_topic.is_some(), "--gnss-topic"),
            (self.bag.reference_topic.is_some(), "--reference-topic"),
        ]
        .into_iter()
        .find_map(|(given, flag)| given.then_some(flag))
    }

    /// Checks the numbers no reader checks; errors name the flag.
    pub fn validate(&self) -> Result<(), UsageError> {
        if let Some(c) = self.cut_start_s.filter(|c| !(c.is_finite() && *c >= 0.0)) {
            return Err(UsageError(format!(
                "--cut-start {c}: allowed a finite time ≥ 0 s"
            )));
        }
        if let Some(o) = self.gnss_time_offset_s.filter(|o| !o.is_finite()) {
            return Err(UsageError(format!(
                "--gnss-time-offset {o}: allowed a finite number of seconds"
            )));
        }
        Ok(())
    }
}

/// A bad bag or topic choice is the user's input (exit status 2).
pub fn bag_error(e: RosbagError) -> anyhow::Error {
    UsageError(e.to_string()).into()
}

/// Reads the log at `path` with `options`: a bag through
/// `vdbench_rosbag`, any other log through `detect_format` + `read_drive`;
/// then the receiver log in place of its GNSS, then the cut and thinning.
pub fn open_log(path: &Path, options: &LogOptions) -> Result<RawDrive> {
    options.validate()?;
    let mut raw = if is_bag(path) {
        vdbench_rosbag::read_drive_file(path, &options.bag).map_err(bag_error)?
    } else {
        if let Some(flag) = options.bag_only() {
            return Err(UsageError(format!(
                "{flag} applies to a bag (ROS 2 .mcap, .db3 or bag directory; ROS 1 .bag), not to {}",
                path.display()
            ))
            .into());
        }
        let format = detect_format(path).map_err(input_error)?;
        read_drive(&format, FrontEndOptions::default().imu_time_base).map_err(input_error)?
    };
    if let Some(f) = &options.gnss_file {
        super::receiver::replace_gnss(&mut raw, f, options.gnss_time_offset_s)?;
    }
    cut_raw(&mut raw, options.cut_start_s, options.imu_every);
    Ok(raw)
}

/// The topic listing of the bag at `path` (`vdbench replay BAG --list`).
pub fn list_topics(path: &Path) -> Result<String> {
    if !is_bag(path) {
        return Err(UsageError(format!(
            "--list lists the topics of a bag: {} is not a ROS 2 .mcap, .db3 or bag directory, nor a ROS 1 .bag",
            path.display()
        ))
        .into());
    }
    let bag = Bag::open(path).map_err(bag_error)?;
    let topics = bag.topics().map_err(bag_error)?;
    Ok(listing(path, &topics))
}

/// `--cut-start` and `--imu-every` on the raw log: rows before the common
/// start + S dropped (IMU, GNSS, reference), then every N-th IMU row kept.
pub fn cut_raw(raw: &mut RawDrive, cut_start_s: Option<f64>, imu_every: Option<u64>) {
    if let Some(s) = cut_start_s {
        let t0 = match (raw.imu.first(), raw.gnss.first()) {
            (Some(i), Some(g)) => i.t_s.max(g.t_s),
            _ => return,
        };
        let t_cut = t0 + s;
        raw.imu.retain(|r| r.t_s >= t_cut);
        raw.gnss.retain(|r| r.t_s >= t_cut);
        if let Some(r) = raw.reference.as_mut() {
            r.retain(|p| p.t_s >= t_cut);
        }
    }
    if let Some(n) = imu_every.filter(|&n| n > 1) {
        let n = usize::try_from(n).unwrap_or(1);
        raw.imu = std::mem::take(&mut raw.imu)
            .into_iter()
            .step_by(n)
            .collect();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topics_on_a_directory_are_refused() {
        let o = LogOptions {
            bag: BagSelection {
                gnss_topic: Some("/fix".into()),
                ..BagSelection::default()
            },
            ..LogOptions::default()
        };
        let e = open_log(Path::new("some_dir"), &o).unwrap_err().to_string();
        assert!(e.starts_with("--gnss-topic applies to a bag"), "{e}");
        let e = list_topics(Path::new("x.csv")).unwrap_err().to_string();
        assert!(
            e.contains("is not a ROS 2 .mcap, .db3 or bag directory"),
            "{e}"
        );
    }
}

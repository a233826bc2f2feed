//! The log flags `vdbench replay` and `vdbench tune --replay` share
//! ([`LogFlags`], flattened into both): a bag's topics and the IMU's mount,
//! the robot's own receiver log and its clock, a local reference's origin,
//! the cut and thinning of the raw log, the mount yaw and the front end's
//! settings, and the robot's calibration file (read by
//! [`vdbench_config::calibration`]). They become the library's
//! [`LogOptions`] (read by [`vdbench_study::replay::open_log`]) and
//! [`FrontEndOptions`]; the reading is the library's, this file maps flags.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Result;
use vdbench_config::calibration::calibration;
use vdbench_config::replay_table::FrontEndFlags;
use vdbench_replay::{AlignParams, FrontEndOptions, MountYaw, ReferenceFrame};
use vdbench_rosbag::{is_bag, BagSelection, ImuMount};
use vdbench_study::replay::LogOptions;

use crate::UsageError;

/// `--mount-yaw`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MountYawChoice {
    /// The in-motion alignment from the fused GNSS.
    Auto,
    /// As --imu-mount-rpy-deg states it (else the identity).
    Fixed,
    /// ORACLE: fitted to the reference over the whole log (needs --oracle).
    Oracle,
}

/// How every log is read, and its front end: the flags `vdbench replay`
/// and `vdbench tune --replay` share.
#[derive(Debug, Clone, Default, PartialEq, clap::Args)]
pub struct LogFlags {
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
    /// The IMU's orientation on the robot (every log format; a bag's reader
    /// turns its samples) as a URDF joint's roll,pitch,yaw in degrees (v_body = Rz·Ry·Rx·v_imu; REP 103
    /// body axes x forward, y left, z up); e.g. 0,0,180 for an IMU mounted
    /// backwards [default: 0,0,0]
    #[arg(long, value_name = "R,P,Y", value_parser = parse_rpy, allow_hyphen_values = true)]
    pub imu_mount_rpy_deg: Option<[f64; 3]>,
    /// The robot's own receiver log to fuse instead of the log's GNSS, as
    /// recorded: u-blox UBX (NAV-PVT), NMEA (GGA, RMC, VTG, GST) or a
    /// gnss.csv; the log's own track becomes the reference.
    #[arg(long, value_name = "FILE")]
    pub gnss_file: Option<PathBuf>,
    /// How the --gnss-file's times relate to the log's clock: log time =
    /// receiver GPST + SECONDS [default: none needed beside a GPST log
    /// (RTKLIB .pos, a raw capture's .tag) or a bag on a wall clock (through
    /// UTC and the first header stamp); needed for a bag in simulation time
    /// or a CSV log]
    #[arg(
        long,
        value_name = "SECONDS",
        requires = "gnss_file",
        allow_hyphen_values = true
    )]
    pub gnss_time_offset: Option<f64>,
    /// For scoring only: a local-frame reference (Odometry, PoseStamped,
    /// reference.csv in x/y) beside geodetic GNSS has its map frame as ENU
    /// at LAT,LON (degrees), H (m), its x axis YAW degrees CCW from east
    /// [default: YAW 0; without this flag the frame is fitted to the GNSS,
    /// and the note says by how much; the estimators never see either]
    #[arg(long, value_name = "LAT,LON,H[,YAW]", value_parser = parse_reference_origin, allow_hyphen_values = true)]
    pub reference_origin: Option<ReferenceFrame>,
    /// Experiment (a) of issue 10: drop the log's first S seconds (after
    /// the common start) before the front end, so the log starts where the
    /// drive is (e.g. in motion).
    #[arg(long = "cut-start", value_name = "S")]
    pub cut_start: Option<f64>,
    /// Keep only every N-th row of the raw IMU log before the front end
    /// (a lower-rate IMU made from this one: 100 Hz with N = 10 → 10 Hz).
    #[arg(long = "imu-every", value_name = "N", value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub imu_every: Option<u64>,
    /// How the IMU's yaw on the vehicle is found: `auto`, the in-motion
    /// alignment from the fused GNSS (any yaw; the estimators start once it
    /// is certain); `fixed`, as --imu-mount-rpy-deg states it (else the
    /// identity); `oracle`, fitted to the reference (needs --oracle)
    /// [default: auto; fixed with --imu-mount-rpy-deg or --vehicle free]
    #[arg(long, value_enum)]
    pub mount_yaw: Option<MountYawChoice>,
    /// The in-motion alignment is complete (and the estimators start) once
    /// the mount yaw's standard error is at most DEG; it is refined after
    /// [default: 15]
    #[arg(long, value_name = "DEG")]
    pub align_sigma_deg: Option<f64>,
    /// The robot's calibration: `imu_mount_rpy_deg = [R, P, Y]` and
    /// `imu_noise = "imu.yaml"` (a flag given here wins) [default:
    /// calibration.toml beside the log, if there is one]
    #[arg(long, value_name = "FILE")]
    pub calibration: Option<PathBuf>,
    /// The front end's IMU rate, initialisation and static-window thresholds.
    #[command(flatten)]
    pub frontend: FrontEndFlags,
}

/// Parses `R,P,Y` (three finite numbers).
pub fn parse_rpy(s: &str) -> std::result::Result<[f64; 3], String> {
    let v = numbers(s)
        .ok_or_else(|| format!("expected three finite numbers `R,P,Y` in degrees, got `{s}`"))?;
    <[f64; 3]>::try_from(v)
        .map_err(|_| format!("expected three numbers `R,P,Y` in degrees, got `{s}`"))
}

/// Comma-separated finite numbers.
fn numbers(s: &str) -> Option<Vec<f64>> {
    s.split(',')
        .map(|t| t.trim().parse::<f64>().ok().filter(|x| x.is_finite()))
        .collect()
}

/// Parses `LAT,LON,H[,YAW]` into the library's one constructor,
/// [`ReferenceFrame::origin_from_degrees`] (its ranges: latitude ±90°,
/// longitude ±180°, height −10 km … 100 km).
pub fn parse_reference_origin(s: &str) -> std::result::Result<ReferenceFrame, String> {
    let v = numbers(s)
        .ok_or_else(|| format!("expected finite numbers `LAT,LON,H[,YAW]`, got `{s}`"))?;
    ReferenceFrame::origin_from_degrees(&v).map_err(|e| format!("`{s}`: {e}"))
}

impl LogFlags {
    /// The library's reading options.
    pub fn log_options(&self) -> LogOptions {
        let [roll_deg, pitch_deg, yaw_deg] = self.imu_mount_rpy_deg.unwrap_or_default();
        LogOptions {
            bag: BagSelection {
                imu_topic: self.imu_topic.clone(),
                gnss_topic: self.gnss_topic.clone(),
                reference_topic: self.reference_topic.clone(),
                mount: ImuMount {
                    roll_deg,
                    pitch_deg,
                    yaw_deg,
                },
            },
            gnss_file: self.gnss_file.clone(),
            gnss_time_offset_s: self.gnss_time_offset,
            cut_start_s: self.cut_start,
            imu_every: self.imu_every,
        }
    }

    /// The front end's options for `log`; `free_vehicle` (`--vehicle
    /// free`): no forward axis the IMU must be aligned to.
    pub fn frontend_options(&self, log: &Path, free_vehicle: bool) -> FrontEndOptions {
        let mut o = FrontEndOptions::default();
        self.frontend.apply(&mut o);
        if let Some(frame) = self.reference_origin {
            o.reference_frame = frame;
        }
        let mut align = AlignParams::default();
        if let Some(d) = self.align_sigma_deg {
            align.max_yaw_sigma_rad = d.to_radians();
        }
        let stated = self.imu_mount_rpy_deg;
        // A bag's reader turns the samples itself; other logs here.
        if !is_bag(log) {
            o.mount_rpy_rad = stated.map(|d| d.map(f64::to_radians));
        }
        // A free vehicle (no non-holonomic constraint) has no forward
        // axis its IMU must be aligned to: unless told otherwise its
        // mount is the IMU's own axes (es-ins then finds the heading).
        o.mount_yaw = match (self.mount_yaw, stated) {
            (None, None) if free_vehicle => MountYaw::Fixed(align),
            (Some(MountYawChoice::Auto), _) | (None, None) => MountYaw::Auto(align),
            (Some(MountYawChoice::Fixed), _) | (None, Some(_)) => MountYaw::Fixed(align),
            (Some(MountYawChoice::Oracle), _) => {
                MountYaw::OracleFitToReference { min_speed_mps: 2.0 }
            }
        };
        o
    }

    /// For a command that reads only the IMU (`allan`): the flags about the
    /// fused GNSS, the reference's frame, the mount and the front end are
    /// refused by name rather than silently ignored; the topics (a bag is
    /// opened by choosing them), the cut and the thinning apply.
    pub fn only_imu_reading(&self, command: &str) -> std::result::Result<(), UsageError> {
        let set: [(&str, bool); 7] = [
            ("--imu-mount-rpy-deg", self.imu_mount_rpy_deg.is_some()),
            ("--gnss-file", self.gnss_file.is_some()),
            ("--reference-origin", self.reference_origin.is_some()),
            ("--mount-yaw", self.mount_yaw.is_some()),
            ("--align-sigma-deg", self.align_sigma_deg.is_some()),
            ("--calibration", self.calibration.is_some()),
            (
                "the front end's flags (--imu-rate, --init, --static-…)",
                self.frontend != FrontEndFlags::default(),
            ),
        ];
        match set.iter().find(|(_, on)| *on) {
            Some((flag, _)) => Err(UsageError(format!(
                "{flag}: `vdbench {command}` reads the IMU alone, in its own axes \
                 (the topics, --cut-start and --imu-every apply)"
            ))),
            None => self.validate(),
        }
    }

    /// Checks the numbers clap cannot; errors name the flag.
    pub fn validate(&self) -> std::result::Result<(), UsageError> {
        self.log_options().validate()?;
        self.frontend.validate().map_err(UsageError)
    }

    /// The flags with the front-end settings they leave out taken from the
    /// `[replay]` table of `config` (a scenario file), when there is one.
    pub fn with_config(
        &self,
        config: Option<&Path>,
    ) -> std::result::Result<Self, vdbench_config::ConfigError> {
        let mut a = self.clone();
        if let Some(path) = config {
            let sc = vdbench_config::load_scenario(path)?;
            a.frontend.fill_from(&sc.file.replay);
        }
        Ok(a)
    }

    /// The flags with the mount they leave out taken from the robot's
    /// calibration file (`--calibration`, or calibration.toml beside
    /// `log`), and the calibration's IMU noise file, if it names one.
    pub fn with_calibration(&self, log: &Path) -> Result<(Self, Option<PathBuf>)> {
        let mut a = self.clone();
        let mut imu_noise = None;
        if let Some((path, c)) = calibration(log, self.calibration.as_deref())? {
            writeln!(std::io::stdout(), "calibration: {}", path.display())?;
            a.imu_mount_rpy_deg = a.imu_mount_rpy_deg.or(c.imu_mount_rpy_deg);
            imu_noise = c.imu_noise;
        }
        Ok((a, imu_noise))
    }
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
    fn reference_origin_ranges_are_the_library_s() {
        assert!(parse_reference_origin("40.1,-105.1,1600").is_ok());
        assert!(parse_reference_origin("40.1,-105.1,1600,90").is_ok());
        for bad in ["91,0,0", "0,181,0", "0,0,-2e4", "0,0,2e5", "0,0", "a,b,c"] {
            assert!(parse_reference_origin(bad).is_err(), "{bad}");
        }
    }
}

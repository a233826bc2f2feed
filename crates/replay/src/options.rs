//! What the front end can be told ([`FrontEndOptions`]) and its checks.
//!
//! Every option here is settable from the command line (`vdbench replay
//! --imu-rate …`, `--init …`, `--static-…`) or the replay config, so error
//! messages name the option key, never a Rust type.

use crate::align::AlignParams;
use crate::frontend::{AxisMap, StaticDetect};
use crate::reference_frame::ReferenceFrame;
use crate::rtklib::ImuTimeBase;
use crate::ReplayError;

/// The IMU rate the estimators iterate at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ImuRate {
    /// The default: the log's native rate when it is below
    /// [`ImuRate::AUTO_NATIVE_BELOW_HZ`] (10, 20 Hz logs run as logged),
    /// else block-averaged to [`ImuRate::AUTO_RATE_HZ`] (SPEC Table 3's
    /// 20 Hz; a 100 or 200 Hz log).
    Auto,
    /// Every (de-duplicated) sample, as logged (`native`).
    Native,
    /// Block-average down to `rate_hz` (at most the native rate; a rate
    /// within 1 % of the native one runs natively).
    BlockAverage {
        /// Output rate \[Hz\].
        rate_hz: f64,
    },
}

impl ImuRate {
    /// [`ImuRate::Auto`] keeps logs slower than this native \[Hz\]: below
    /// 40 Hz a 20 Hz bin would hold fewer than two samples.
    pub const AUTO_NATIVE_BELOW_HZ: f64 = 40.0;
    /// [`ImuRate::Auto`]'s output rate for faster logs \[Hz\] (SPEC Table 3).
    pub const AUTO_RATE_HZ: f64 = 20.0;
}

/// How the front end initialises levelling, gyro bias and accelerometer
/// scale (`--init`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InitMode {
    /// From a static window ([`StaticDetect`]): it must be static by the
    /// IMU (per-axis std below the thresholds) *and* by the GNSS (speed at
    /// most [`StaticDetect::max_gnss_speed_mps`]); a window the GNSS sees
    /// moving is refused with an error naming it.
    Static,
    /// In motion, over the first [`MovingInit::window_s`] of the log: level
    /// from the mean specific force minus the GNSS-derived acceleration
    /// (or the log's `roll_rad`/`pitch_rad` when present), heading from the
    /// GNSS course, gyro bias left to the filter (none removed).
    Moving,
    /// The default: static where a truly static window exists (as
    /// [`InitMode::Static`]), else moving.
    Auto,
}

/// Parameters of the in-motion initialisation ([`InitMode::Moving`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MovingInit {
    /// Averaging window at the start of the log \[s\]. Default 10.0: the
    /// vehicle's mean acceleration over it comes from the fused GNSS, and a
    /// low-cost receiver's (1 Hz, metres of noise) needs line fits over a few
    /// seconds at each end to give it to a tenth of a m/s² (a 2 s window
    /// read several m/s² of noise as acceleration, issue 22); the attitude
    /// of the mount does not change with the window.
    pub window_s: f64,
}

impl Default for MovingInit {
    fn default() -> Self {
        Self { window_s: 10.0 }
    }
}

/// Where `ImuSample::psi_rad` comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HeadingSource {
    /// The log's AHRS heading column (`psi_rad` of `imu.csv`); an error if absent.
    Ahrs,
    /// Integrate the levelled, bias-corrected gyro z; the constant of
    /// integration makes ψ equal the GNSS course the first time the GNSS
    /// speed reaches `min_speed_mps`.
    GyroSeededFromGnssCourse {
        /// Speed at which the course is trusted [m/s]. Default 3.0.
        min_speed_mps: f64,
    },
    /// ORACLE (reads the reference): the reference heading plus white
    /// Gaussian noise. Never the default, never in a target figure.
    OracleReference {
        /// Noise standard deviation \[rad\] (0 = the reference itself).
        noise_sigma_rad: f64,
        /// Seed of the noise (ChaCha20, stream "heading.reference").
        seed: u64,
    },
    /// No heading: ψ is NaN and estimators skip the heading row.
    None,
}

/// Whether to level the IMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LevelMode {
    /// Rotate accelerometer and gyro so the initialisation's gravity (the
    /// static window's mean specific force, or in motion that minus the
    /// GNSS acceleration) is along z.
    FromStaticStart,
    /// Assume the IMU is level.
    None,
}

/// Gyro bias handling.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GyroBias {
    /// Subtract the static window's mean of each gyro axis (the drive's z
    /// bias is 0.176 °/s, ≈ 96° over the drive if left in). In motion
    /// nothing is removed (the bias cannot be told from the turn rate).
    StaticMean,
    /// Leave the gyro as logged.
    None,
}

/// Accelerometer scale handling.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AccelScale {
    /// Scale all axes so the initialisation's |g| (static: |f| at rest)
    /// equals WGS-84 normal gravity at the first fix (9.80665 m/s² for
    /// local-x/y logs). The drive reads |f| = 9.933 m/s² at every stop where
    /// local gravity is 9.797.
    ToNormalGravity,
    /// Leave the accelerometer as logged.
    None,
}

/// Road-grade handling for the forward specific force.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GradeCompensation {
    /// None: on a grade θ the levelled a_x carries g·sin θ (the planar model's
    /// limit; the drive has up to 12 % grades, ≈1.2 m/s²).
    None,
    /// ORACLE (reads the reference): subtract g·sin θ with θ =
    /// atan2(v_up, v_horizontal) from the reference (only above 1 m/s).
    OracleFromReference,
}

/// How the IMU's yaw on the vehicle is found (gravity fixes roll and pitch only).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MountYaw {
    /// The default: the in-motion coarse alignment from the fused GNSS
    /// ([`crate::align`]): speed changes and turns against the levelled
    /// specific force find α of any size; the estimators start once it is
    /// certain. Refused with an error naming `--imu-mount-rpy-deg` when the
    /// log never moves enough.
    Auto(AlignParams),
    /// Trust [`FrontEndOptions::axes`] and [`FrontEndOptions::mount_rpy_rad`]:
    /// no yaw rotation beyond them (the heading still comes from the
    /// alignment's epochs).
    Fixed(AlignParams),
    /// ORACLE (reads the reference): fit α on the samples where the
    /// reference speed is at least `min_speed_mps`, over the whole log.
    /// Never the default, never in a target figure.
    OracleFitToReference {
        /// Fit only while at least this fast [m/s].
        min_speed_mps: f64,
    },
}

impl MountYaw {
    /// The alignment parameters, when the mount is not an oracle's.
    pub fn align_params(&self) -> Option<&AlignParams> {
        match self {
            Self::Auto(p) | Self::Fixed(p) => Some(p),
            Self::OracleFitToReference { .. } => None,
        }
    }
}

/// Repeated-row handling.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RepeatedRows {
    /// Drop identical rows in raw captures (the RTKLIB trio's IMU re-reads a
    /// stale sample on ~2 % of rows), keep them in the documented CSV format
    /// (a noise-free simulated IMU legitimately repeats itself).
    DropInRawCaptures,
    /// Drop rows identical to the previous one in every format.
    Drop,
    /// Keep them (rows at the previous row's time are dropped regardless).
    Keep,
}

/// Everything the front end can be told. `Default` is the setting the
/// real-drive test and `vdbench replay` use.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontEndOptions {
    /// Estimator IMU rate. Default [`ImuRate::Auto`].
    pub imu_rate: ImuRate,
    /// Initialisation. Default [`InitMode::Auto`].
    pub init: InitMode,
    /// In-motion initialisation parameters.
    pub moving_init: MovingInit,
    /// Heading source. Default the gyro, seeded by the alignment.
    pub heading: HeadingSource,
    /// Levelling. Default from the initialisation.
    pub level: LevelMode,
    /// Gyro bias. Default static-window mean (none in motion).
    pub gyro_bias: GyroBias,
    /// Accelerometer scale. Default to normal gravity.
    pub accel_scale: AccelScale,
    /// Road grade. Default none.
    pub grade: GradeCompensation,
    /// Static-window detection.
    pub static_detect: StaticDetect,
    /// Sensor → body axes (x forward, y left, z up). Default identity.
    pub axes: AxisMap,
    /// Mount yaw after levelling. Default the in-motion coarse alignment.
    pub mount_yaw: MountYaw,
    /// The IMU's orientation on the vehicle as the user states it
    /// (`--imu-mount-rpy-deg`, or `mount_rpy_deg` of a `vdbench-imu.toml`
    /// beside the log): roll, pitch, yaw \[rad\] of the IMU axes in the
    /// vehicle's (x forward, y left, z up), v_vehicle = R_z(y) R_y(p) R_x(r)
    /// v_imu, applied after [`Self::axes`]. With it, the mount yaw is
    /// [`MountYaw::Fixed`] unless set otherwise. Default none.
    pub mount_rpy_rad: Option<[f64; 3]>,
    /// Tick → time rule for RTKLIB raw IMU captures. Default tick from tag start.
    pub imu_time_base: ImuTimeBase,
    /// Repeated rows. Default drop in raw captures only.
    pub repeated_rows: RepeatedRows,
    /// Reference heading is the course only at or above this speed [m/s];
    /// held below. Default 1.0.
    pub reference_min_speed_mps: f64,
    /// How a reference in another frame than the GNSS (a local map frame
    /// beside geodetic fixes) is placed in the map frame, for the scorer
    /// only. Default [`ReferenceFrame::Auto`].
    pub reference_frame: ReferenceFrame,
    /// Keep only the first this many seconds after t0 \[s\]. Default all.
    pub max_duration_s: Option<f64>,
}

impl Default for FrontEndOptions {
    fn default() -> Self {
        Self {
            imu_rate: ImuRate::Auto,
            init: InitMode::Auto,
            moving_init: MovingInit::default(),
            heading: HeadingSource::GyroSeededFromGnssCourse { min_speed_mps: 3.0 },
            level: LevelMode::FromStaticStart,
            gyro_bias: GyroBias::StaticMean,
            accel_scale: AccelScale::ToNormalGravity,
            grade: GradeCompensation::None,
            static_detect: StaticDetect::default(),
            axes: AxisMap::IDENTITY,
            mount_yaw: MountYaw::Auto(AlignParams::default()),
            mount_rpy_rad: None,
            imu_time_base: ImuTimeBase::default(),
            repeated_rows: RepeatedRows::DropInRawCaptures,
            reference_min_speed_mps: 1.0,
            reference_frame: ReferenceFrame::Auto,
            max_duration_s: None,
        }
    }
}

fn bad(field: &str, value: f64, allowed: &str) -> ReplayError {
    ReplayError::InvalidParameter {
        field: field.into(),
        value,
        allowed: allowed.into(),
    }
}

fn positive(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

fn non_negative(v: f64) -> bool {
    v.is_finite() && v >= 0.0
}

impl FrontEndOptions {
    /// Checks every value; errors name the option key (`imu_rate`,
    /// `static_detect.window_s`, …).
    pub fn validate(&self) -> Result<(), ReplayError> {
        if let ImuRate::BlockAverage { rate_hz } = self.imu_rate {
            if !positive(rate_hz) {
                return Err(bad(
                    "imu_rate",
                    rate_hz,
                    "a finite rate > 0 Hz, or `native`",
                ));
            }
        }
        if !positive(self.moving_init.window_s) {
            return Err(bad(
                "moving_init.window_s",
                self.moving_init.window_s,
                "a finite time > 0 s",
            ));
        }
        match self.heading {
            HeadingSource::GyroSeededFromGnssCourse { min_speed_mps }
                if !positive(min_speed_mps) =>
            {
                return Err(bad(
                    "heading.min_speed_mps",
                    min_speed_mps,
                    "a finite speed > 0 m/s",
                ));
            }
            HeadingSource::OracleReference {
                noise_sigma_rad, ..
            } if !non_negative(noise_sigma_rad) => {
                return Err(bad(
                    "heading.noise_sigma_rad",
                    noise_sigma_rad,
                    "a finite std ≥ 0 rad",
                ));
            }
            _ => {}
        }
        if let MountYaw::OracleFitToReference { min_speed_mps } = self.mount_yaw {
            if !non_negative(min_speed_mps) {
                return Err(bad(
                    "mount_yaw.min_speed_mps",
                    min_speed_mps,
                    "a finite speed ≥ 0 m/s",
                ));
            }
        }
        if let Some(p) = self.mount_yaw.align_params() {
            p.validate()?;
        }
        if let Some(rpy) = self.mount_rpy_rad {
            for (v, name) in rpy.iter().zip(["roll", "pitch", "yaw"]) {
                if !(v.is_finite() && v.abs() <= std::f64::consts::TAU) {
                    return Err(bad(
                        &format!("imu_mount_rpy_deg ({name})"),
                        v.to_degrees(),
                        "a finite angle within ±360°",
                    ));
                }
            }
        }
        self.static_detect.validate()?;
        self.axes.validate()?;
        if !non_negative(self.reference_min_speed_mps) {
            return Err(bad(
                "reference_min_speed_mps",
                self.reference_min_speed_mps,
                "a finite speed ≥ 0 m/s",
            ));
        }
        if let Some(d) = self.max_duration_s {
            if !positive(d) {
                return Err(bad("max_duration_s", d, "a finite time > 0 s"));
            }
        }
        Ok(())
    }
}

impl StaticDetect {
    /// Checks the thresholds; errors name the option key.
    pub fn validate(&self) -> Result<(), ReplayError> {
        if !positive(self.window_s) {
            return Err(bad(
                "static_detect.window_s",
                self.window_s,
                "a finite time > 0 s",
            ));
        }
        if !(self.max_search_s.is_finite() && self.max_search_s >= self.window_s) {
            return Err(bad(
                "static_detect.max_search_s",
                self.max_search_s,
                "finite and ≥ static_detect.window_s",
            ));
        }
        if !positive(self.max_accel_std_mps2) {
            return Err(bad(
                "static_detect.max_accel_std_mps2",
                self.max_accel_std_mps2,
                "a finite std > 0 m/s²",
            ));
        }
        if !positive(self.max_gyro_std_radps) {
            return Err(bad(
                "static_detect.max_gyro_std_radps",
                self.max_gyro_std_radps,
                "a finite std > 0 rad/s",
            ));
        }
        if !non_negative(self.max_gnss_speed_mps) {
            return Err(bad(
                "static_detect.max_gnss_speed_mps",
                self.max_gnss_speed_mps,
                "a finite speed ≥ 0 m/s",
            ));
        }
        Ok(())
    }
}

//! Typed errors of the replay crate.
//!
//! Every error about an input file names the file and, where one exists, the
//! 1-based line and the column, so a user can open the file at the fault.

use std::path::PathBuf;

/// Everything that can go wrong while importing a log or preparing streams.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The in-motion coarse alignment never became certain enough.
    #[error("the IMU's mount yaw could not be found from the GNSS: {epochs} GNSS epochs fast enough (≥ {min_speed_mps} m/s, or 3σ of their speed) entered, best standard error {best_sigma_deg:.1}° (needs ≤ {max_sigma_deg:.1}°); the log needs more motion (turns, speed changes), or state the mount with --imu-mount-rpy-deg R,P,Y")]
    AlignmentFailed {
        /// Moving epochs that entered.
        epochs: usize,
        /// The smallest standard error reached [°].
        best_sigma_deg: f64,
        /// The threshold [°].
        max_sigma_deg: f64,
        /// The speed floor of the epochs [m/s].
        min_speed_mps: f64,
    },
    /// The file could not be opened or read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// The file has no header or no data rows.
    #[error("{file}: empty file ({detail})")]
    EmptyFile {
        /// The file.
        file: PathBuf,
        /// What was missing ("no header line", "no data rows").
        detail: &'static str,
    },
    /// A required column is absent from the header.
    #[error("{file}:{line}: missing column `{column}` (header has: {header})")]
    MissingColumn {
        /// The file.
        file: PathBuf,
        /// Line of the header.
        line: u64,
        /// The column (or alternatives, e.g. `lat_deg,lon_deg | x_m,y_m`).
        column: String,
        /// The columns the header does have, comma separated.
        header: String,
    },
    /// A cell that must hold a number does not parse as one.
    #[error("{file}:{line}: column `{column}`: `{cell}` is not a number")]
    NonNumeric {
        /// The file.
        file: PathBuf,
        /// Line of the row.
        line: u64,
        /// The column.
        column: String,
        /// The offending text.
        cell: String,
    },
    /// A required cell is NaN or infinite (a NaN time included).
    #[error("{file}:{line}: column `{column}`: value {value} is not finite")]
    NonFinite {
        /// The file.
        file: PathBuf,
        /// Line of the row.
        line: u64,
        /// The column.
        column: String,
        /// The value read.
        value: f64,
    },
    /// A row's time is earlier than the previous row's.
    #[error("{file}:{line}: time goes backwards: {t_s} s after {previous_t_s} s")]
    TimeBackwards {
        /// The file.
        file: PathBuf,
        /// Line of the row.
        line: u64,
        /// This row's time \[s\].
        t_s: f64,
        /// The previous row's time \[s\].
        previous_t_s: f64,
    },
    /// A row has the wrong number of fields, or is otherwise malformed.
    #[error("{file}:{line}: malformed row: {detail}")]
    MalformedRow {
        /// The file.
        file: PathBuf,
        /// Line of the row.
        line: u64,
        /// What is wrong.
        detail: String,
    },
    /// A cell holds a number outside the values the column allows.
    #[error("{file}:{line}: column `{column}`: {value} is not allowed ({allowed})")]
    InvalidValue {
        /// The file.
        file: PathBuf,
        /// Line of the row.
        line: u64,
        /// The column.
        column: String,
        /// The value read.
        value: f64,
        /// What the column allows.
        allowed: &'static str,
    },
    /// An RTKLIB `.pos` file uses a time system or layout this importer does not read.
    #[error("{file}:{line}: unsupported .pos layout: {detail}")]
    UnsupportedPos {
        /// The file.
        file: PathBuf,
        /// Line of the header.
        line: u64,
        /// What was found.
        detail: String,
    },
    /// An RTKLIB `.tag` time-tag file is malformed.
    #[error("{file}: bad RTKLIB time tag: {detail}")]
    BadTimeTag {
        /// The file.
        file: PathBuf,
        /// What is wrong.
        detail: String,
    },
    /// The directory holds neither log format.
    #[error("{dir}: no log found: {detail}")]
    UnknownFormat {
        /// The directory searched.
        dir: PathBuf,
        /// What was expected and what was found.
        detail: String,
    },
    /// The IMU and GNSS streams do not overlap in time.
    #[error("IMU [{imu_start_s}, {imu_end_s}] s and GNSS [{gnss_start_s}, {gnss_end_s}] s do not overlap")]
    NoOverlap {
        /// First IMU time \[s\].
        imu_start_s: f64,
        /// Last IMU time \[s\].
        imu_end_s: f64,
        /// First GNSS time \[s\].
        gnss_start_s: f64,
        /// Last GNSS time \[s\].
        gnss_end_s: f64,
    },
    /// No static window for levelling was found at the start of the IMU log.
    #[error(
        "no static window of {window_s} s in the first {search_s} s of the IMU log \
         (quietest window: accel std {best_accel_std_mps2:.3} m/s² (max {max_accel_std_mps2}, \
         --static-max-accel-std), gyro std {best_gyro_std_radps:.4} rad/s (max \
         {max_gyro_std_radps}, --static-max-gyro-std)); a log that starts in motion needs \
         --init moving (or auto)"
    )]
    NoStaticWindow {
        /// Window length asked for \[s\].
        window_s: f64,
        /// Span searched \[s\].
        search_s: f64,
        /// Largest per-axis accelerometer std of the quietest window [m/s²].
        best_accel_std_mps2: f64,
        /// Largest per-axis gyro std of the quietest window [rad/s].
        best_gyro_std_radps: f64,
        /// Threshold on the accelerometer std [m/s²].
        max_accel_std_mps2: f64,
        /// Threshold on the gyro std [rad/s].
        max_gyro_std_radps: f64,
    },
    /// The only windows quiet enough for the IMU are moving by the GNSS.
    #[error(
        "static window {t_start_s:.2}–{t_end_s:.2} s is not static: the GNSS speed there is \
         {speed_mps:.2} m/s, above --static-max-speed {max_speed_mps} m/s; initialise in motion \
         with --init moving (or auto), or raise --static-max-speed if the vehicle really stands"
    )]
    StaticWindowMoving {
        /// Window start, relative to the log's common start \[s\].
        t_start_s: f64,
        /// Window end \[s\].
        t_end_s: f64,
        /// The largest GNSS speed in the window [m/s].
        speed_mps: f64,
        /// The threshold [m/s].
        max_speed_mps: f64,
    },
    /// The reference does not cover enough of the replayed span to score it.
    #[error(
        "{file}: the reference covers {reference_start_s:.3}–{reference_end_s:.3} s, \
         {percent:.1} % of the replayed span {span_start_s:.3}–{span_end_s:.3} s \
         (needs ≥ 90 %; times from the log's common start)"
    )]
    ReferenceCoverage {
        /// The reference file (or the `.pos` that serves as one).
        file: PathBuf,
        /// First reference time inside the span \[s\] (NaN if none).
        reference_start_s: f64,
        /// Last reference time inside the span \[s\] (NaN if none).
        reference_end_s: f64,
        /// Replayed span start \[s\] (0).
        span_start_s: f64,
        /// Replayed span end \[s\].
        span_end_s: f64,
        /// Coverage \[%\].
        percent: f64,
    },
    /// The levelling window's mean specific force is too small or not finite.
    #[error("cannot level: mean specific force {norm_mps2} m/s² (needs ≥ 1 m/s² and a z axis)")]
    NoGravity {
        /// The norm of the mean specific force [m/s²].
        norm_mps2: f64,
    },
    /// An option or parameter is out of range.
    #[error("invalid `{field}` = {value}: allowed {allowed}")]
    InvalidParameter {
        /// The option, as a dotted path (e.g. `degrade.rate_hz`).
        field: String,
        /// The value given.
        value: f64,
        /// What is allowed.
        allowed: String,
    },
    /// The options ask for something the log cannot provide.
    #[error("`{option}`: {detail}")]
    Unavailable {
        /// The option.
        option: &'static str,
        /// What is missing.
        detail: String,
    },
}

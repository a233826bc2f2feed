//! [`RosbagError`]: every way a bag can be refused, each naming the file
//! and, for a message, its topic, its index on that topic and the field.

use std::path::PathBuf;

/// Why a bag could not be read or converted, or an export not written.
#[derive(Debug, thiserror::Error)]
pub enum RosbagError {
    /// The file could not be read or written.
    #[error("{}: {source}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// Not a readable MCAP file (truncated, corrupt, bad magic or CRC).
    #[error("{}: not a readable MCAP file ({detail}); a bag cut short by a crash can be repaired with `mcap recover`", file.display())]
    Mcap {
        /// The file.
        file: PathBuf,
        /// The MCAP library's reason.
        detail: String,
    },
    /// Not a readable ROS 1 bag (format 2.0): bad magic, a truncated record,
    /// a bad record header field, an unknown compression, a chunk that does
    /// not decompress, a message for a connection never defined.
    #[error("{}: not a readable ROS 1 bag ({detail})", file.display())]
    Ros1 {
        /// The file.
        file: PathBuf,
        /// What is wrong, and at which byte offset.
        detail: String,
    },
    /// Not a readable rosbag2 SQLite file (corrupt, truncated, or a SQLite
    /// database without rosbag2's `topics` and `messages` tables).
    #[error("{}: not a readable ROS 2 .db3 bag ({detail})", file.display())]
    Sqlite {
        /// The file.
        file: PathBuf,
        /// SQLite's reason.
        detail: String,
    },
    /// A bag directory's `metadata.yaml` that cannot be used.
    #[error("{}:{line}:{column}: key {key}: {detail}", file.display())]
    Metadata {
        /// The metadata file.
        file: PathBuf,
        /// 1-based line (0: unknown).
        line: usize,
        /// 1-based column (0: unknown).
        column: usize,
        /// The key.
        key: String,
        /// What is wrong and what is allowed.
        detail: String,
    },
    /// A path that is no bag of any storage vdbench reads.
    #[error("{}: not a bag: {detail} (vdbench reads ROS 2 bags as .mcap, .db3 or a bag directory, and ROS 1 .bag files)", file.display())]
    NotABag {
        /// The path.
        file: PathBuf,
        /// Why.
        detail: String,
    },
    /// An export that could not be written.
    #[error("{}: writing the MCAP export: {detail}", file.display())]
    Write {
        /// The file.
        file: PathBuf,
        /// The MCAP library's reason.
        detail: String,
    },
    /// A message on a topic with no channel record before it, or a channel
    /// that is not CDR-encoded ROS 2.
    #[error("{}: topic {topic}: {detail}", file.display())]
    Channel {
        /// The file.
        file: PathBuf,
        /// The topic (or channel id when unknown).
        topic: String,
        /// What is wrong.
        detail: String,
    },
    /// A topic chosen (or needed) has a message type vdbench cannot use there.
    #[error("{}: topic {topic} has type {found}; {role} needs {expected}\n{listing}", file.display())]
    WrongType {
        /// The file.
        file: PathBuf,
        /// The topic.
        topic: String,
        /// Which input (`--imu-topic`, …).
        role: &'static str,
        /// Its type in the bag.
        found: String,
        /// The types allowed.
        expected: String,
        /// The bag's topic listing.
        listing: String,
    },
    /// A topic choice that is missing, ambiguous or names no topic.
    #[error("{}: {detail}\n{listing}", file.display())]
    TopicChoice {
        /// The file.
        file: PathBuf,
        /// What to choose and why.
        detail: String,
        /// The bag's topic listing.
        listing: String,
    },
    /// A message that does not decode as its type.
    #[error("{}: topic {topic}, message {index} (0-based): field {field}: {detail}", file.display())]
    Decode {
        /// The file.
        file: PathBuf,
        /// The topic.
        topic: String,
        /// Index of the message on its topic (0-based, file order).
        index: usize,
        /// Dotted field path.
        field: String,
        /// Offset and reason.
        detail: String,
    },
    /// A decoded value outside its physical range, NaN, or a bad stamp.
    #[error("{}: topic {topic}, message {index} (0-based): field {field} = {value}: allowed {allowed}", file.display())]
    Value {
        /// The file.
        file: PathBuf,
        /// The topic.
        topic: String,
        /// Index of the message on its topic (0-based, file order).
        index: usize,
        /// Dotted field path.
        field: String,
        /// The value read (as text: a stamp is `sec.nanosec`).
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// A chosen topic with too few usable messages.
    #[error("{}: topic {topic}: {detail}", file.display())]
    Empty {
        /// The file.
        file: PathBuf,
        /// The topic.
        topic: String,
        /// How many, and why that is too few.
        detail: String,
    },
    /// An option out of range (`--imu-mount-rpy-deg`).
    #[error("{option} {value}: allowed {allowed}")]
    InvalidOption {
        /// The option.
        option: &'static str,
        /// The value given.
        value: String,
        /// What is allowed.
        allowed: &'static str,
    },
}

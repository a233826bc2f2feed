//! What every storage hands the topic layer ([`crate::Bag`]): the topics
//! it announces ([`TopicMeta`]) and lists ([`TopicInfo`]), its messages
//! ([`BagMessage`]) and which storage it is ([`Storage`]).

/// One topic of a bag, as [`crate::Bag::topics`] lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicInfo {
    /// Topic name (`/imu/data`).
    pub topic: String,
    /// The message type as the bag names it (`sensor_msgs/msg/Imu` in a
    /// ROS 2 bag, `sensor_msgs/Imu` in a ROS 1 bag); empty when unknown.
    pub type_name: String,
    /// The message encoding (`cdr` for ROS 2, `ros1` for ROS 1).
    pub encoding: String,
    /// Messages on it.
    pub count: usize,
    /// First and last log time \[s\] (the recorder's receive time).
    pub log_span_s: [f64; 2],
}

impl TopicInfo {
    /// Mean message rate from the log times \[Hz\]; NaN below two messages.
    pub fn rate_hz(&self) -> f64 {
        let span = self.log_span_s[1] - self.log_span_s[0];
        if self.count < 2 || span <= 0.0 {
            f64::NAN
        } else {
            (self.count - 1) as f64 / span
        }
    }
}

/// A topic as a storage announces it before its first message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicMeta {
    /// Topic name.
    pub topic: String,
    /// Message type as the bag names it.
    pub type_name: String,
    /// Message encoding (`cdr`, `ros1`).
    pub encoding: String,
}

/// One message as a storage hands it over.
pub(crate) struct BagMessage<'b> {
    /// The topic's id within the walk (as announced to `on_topic`).
    pub topic_id: u32,
    /// Log (receive) time \[ns\].
    pub log_time_ns: u64,
    /// The serialised payload.
    pub data: &'b [u8],
}

/// The storage a bag is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Storage {
    /// ROS 2, MCAP.
    Mcap,
    /// ROS 2, SQLite (`.db3`).
    Sqlite3,
    /// ROS 1 bag format 2.0.
    Ros1,
}

impl Storage {
    /// How notes and errors name it.
    pub fn describe(self) -> &'static str {
        match self {
            Self::Mcap => "ROS 2 bag (MCAP, CDR)",
            Self::Sqlite3 => "ROS 2 bag (SQLite .db3, CDR)",
            Self::Ros1 => "ROS 1 bag (format 2.0)",
        }
    }
}

//! [`BagWriter`]: writes a ROS 2 bag (MCAP, `ros2` profile, CDR channels);
//! [`write_db3`]: the same as rosbag2's SQLite `.db3`.
//! vdbench never writes bags of its own data; the bench, the tests and the
//! bad-bag cases make bags with it (the committed fixture comes from an
//! independent Python writer, tests/fixtures/rosbag/make_bags.py).

use std::collections::BTreeMap;
use std::io::{Seek, Write};

use mcap::records::MessageHeader;

use crate::msgs::type_name;

/// The `ros2msg` definitions of the types vdbench reads (dependencies
/// appended as rosbag2 stores them), so other tools can decode the bag.
pub fn definition(ty: &str) -> &'static str {
    match ty {
        type_name::IMU => concat!(
            "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\n",
            "float64[9] orientation_covariance\ngeometry_msgs/Vector3 angular_velocity\n",
            "float64[9] angular_velocity_covariance\ngeometry_msgs/Vector3 linear_acceleration\n",
            "float64[9] linear_acceleration_covariance\n",
            "================================================================================\n",
            "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n",
            "================================================================================\n",
            "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n",
            "================================================================================\n",
            "MSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n",
            "================================================================================\n",
            "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n"
        ),
        type_name::NAV_SAT_FIX => concat!(
            "std_msgs/Header header\nsensor_msgs/NavSatStatus status\nfloat64 latitude\n",
            "float64 longitude\nfloat64 altitude\nfloat64[9] position_covariance\n",
            "uint8 position_covariance_type\n",
            "================================================================================\n",
            "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n",
            "================================================================================\n",
            "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n",
            "================================================================================\n",
            "MSG: sensor_msgs/NavSatStatus\nint8 status\nuint16 service\n"
        ),
        _ => "",
    }
}

/// A ROS 2 bag being written.
pub struct BagWriter<W: Write + Seek> {
    w: mcap::Writer<W>,
    channels: BTreeMap<String, (u16, u32)>,
}

impl<W: Write + Seek> BagWriter<W> {
    /// Starts a bag with zstd-compressed chunks (rosbag2's `zstd_fast`
    /// storage preset).
    pub fn new(out: W) -> Result<Self, mcap::McapError> {
        Self::with_compression(out, Some(mcap::Compression::Zstd))
    }

    /// Starts a bag with this chunk compression (`None`: uncompressed
    /// chunks, rosbag2's default storage preset).
    pub fn with_compression(
        out: W,
        compression: Option<mcap::Compression>,
    ) -> Result<Self, mcap::McapError> {
        let w = mcap::WriteOptions::new()
            .profile("ros2")
            .library("vdbench-rosbag")
            .compression(compression)
            .create(out)?;
        Ok(Self {
            w,
            channels: BTreeMap::new(),
        })
    }

    /// Writes one CDR message on `topic` (its channel and schema created on
    /// first use with `ty`); `log_time_ns` is the recorder's receive time.
    pub fn write(
        &mut self,
        topic: &str,
        ty: &str,
        log_time_ns: u64,
        cdr: &[u8],
    ) -> Result<(), mcap::McapError> {
        let (id, seq) = match self.channels.get(topic) {
            Some(&c) => c,
            None => {
                let schema = self
                    .w
                    .add_schema(ty, "ros2msg", definition(ty).as_bytes())?;
                let id = self.w.add_channel(schema, topic, "cdr", &BTreeMap::new())?;
                (id, 0)
            }
        };
        self.channels.insert(topic.to_owned(), (id, seq + 1));
        self.w.write_to_known_channel(
            &MessageHeader {
                channel_id: id,
                sequence: seq,
                log_time: log_time_ns,
                publish_time: log_time_ns,
            },
            cdr,
        )
    }

    /// Writes the summary and returns the output.
    pub fn finish(mut self) -> Result<W, mcap::McapError> {
        self.w.finish()?;
        Ok(self.w.into_inner())
    }
}

/// Writes a ROS 2 SQLite bag (`.db3`: the schema of rosbag2's sqlite3
/// storage plugin, Humble) of CDR `messages` (topic, log time \[ns\],
/// bytes), in one transaction; `topics` (name, type) get ids 1, 2, … in
/// their order. A message on a topic not listed is an error.
pub fn write_db3<S: AsRef<str>, D: AsRef<[u8]>>(
    path: &std::path::Path,
    topics: &[(&str, &str)],
    messages: impl IntoIterator<Item = (S, i64, D)>,
) -> rusqlite::Result<()> {
    let mut c = rusqlite::Connection::open(path)?;
    c.execute_batch(
        "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
           serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);
         CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL,
           timestamp INTEGER NOT NULL, data BLOB NOT NULL);
         CREATE INDEX timestamp_idx ON messages (timestamp ASC);",
    )?;
    let tx = c.transaction()?;
    for (id, (name, ty)) in (1i64..).zip(topics) {
        tx.execute(
            "INSERT INTO topics(id, name, type, serialization_format, offered_qos_profiles) \
             VALUES (?1, ?2, ?3, 'cdr', '')",
            rusqlite::params![id, name, ty],
        )?;
    }
    {
        let mut insert =
            tx.prepare("INSERT INTO messages(topic_id, timestamp, data) VALUES (?1, ?2, ?3)")?;
        for (topic, ns, data) in messages {
            let topic = topic.as_ref();
            let id = (1i64..)
                .zip(topics)
                .find(|(_, (name, _))| *name == topic)
                .map(|(id, _)| id)
                .ok_or_else(|| {
                    rusqlite::Error::InvalidParameterName(format!("topic {topic}: not in `topics`"))
                })?;
            insert.execute(rusqlite::params![id, ns, data.as_ref()])?;
        }
    }
    tx.commit()
}

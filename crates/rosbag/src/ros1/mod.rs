//! ROS 1 bags (format 2.0, the only format `rosbag record` has written
//! since ROS C Turtle): [`Ros1Bag`] walks the messages in file order and
//! lists the topics, from the index section or by walking; [`msgs`] decodes
//! the ROS 1 serialisation of the four types vdbench reads into the same
//! structs as the ROS 2 CDR decoders; [`write`] writes bags for the bench
//! and the tests.
//!
//! A bag is a magic line `#ROSBAG V2.0\n`, a bag header record (where the
//! index section starts, how many connections and chunks), chunks (each
//! uncompressed, bz2 or lz4, holding connection and message records), each
//! chunk followed by index data records (per connection: times and
//! offsets), then the index section: every connection record again and one
//! chunk info record per chunk. A recording cut short by a crash has no
//! index section (`index_pos` 0): [`Ros1Bag::walk`] reads it all the same,
//! [`Ros1Bag::summary_topics`] says `None`.
//!
//! Hand-written rather than the crates.io `rosbag` crate (0.6.3): that one
//! memory-maps the file and slices it with the header's `index_pos`
//! unchecked (a truncated bag panics), and reserves each chunk's `size`
//! from the file before decompressing.

pub mod msgs;
mod record;
pub mod write;

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use crate::topics::TopicInfo;
use crate::RosbagError;
use record::{op, read_bag_header, read_record, Header, Problem, Record};

pub use msgs::{
    decode_imu, decode_nav_sat_fix, decode_odometry, decode_pose_stamped, ros1_md5, ros2_type_name,
};

/// The encoding name the topic layer gives ROS 1 topics (ROS 2 topics: `cdr`).
pub const ENCODING: &str = "ros1";
pub use record::{CHUNK_LIMIT_BYTES, MAGIC};

/// A ROS 1 bag read into memory (a 100 MB bag is read whole, like the
/// MCAP [`crate::Bag`]).
#[derive(Debug, Clone)]
pub struct Ros1Bag {
    path: PathBuf,
    bytes: Vec<u8>,
}

/// One connection of a ROS 1 bag: a topic as one publisher recorded it
/// (ROS 1 records one connection per publisher, so a topic can have
/// several).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Ros1Connection {
    /// Topic name (`/imu/data`).
    pub topic: String,
    /// The ROS 1 type as in the bag (`sensor_msgs/Imu`).
    pub type_name: String,
    /// The md5sum of the type's definition when it was recorded.
    pub md5sum: String,
    /// The full `.msg` text, dependencies appended (may be empty).
    pub message_definition: String,
    /// The publishing node (`callerid`; empty when the bag has none).
    pub callerid: String,
}

/// Whether `bytes` start with the ROS 1 bag magic (format 2.0).
pub fn is_ros1_bag(bytes: &[u8]) -> bool {
    bytes.starts_with(MAGIC)
}

/// A connection record's `conn` id and its fields.
fn parse_connection(r: &Record) -> Result<(u32, Ros1Connection), Problem> {
    let id = r.header.u32("conn")?;
    let topic = r.header.string("topic")?;
    let data_at = r.end - r.data.len();
    let h = Header::parse(r.data, data_at).map_err(|e| {
        format!(
            "connection record at byte {}: its connection header: {e}",
            r.offset
        )
    })?;
    let text = |name: &str| {
        h.get(name.as_bytes())
            .map(|v| String::from_utf8_lossy(v).into_owned())
            .unwrap_or_default()
    };
    Ok((
        id,
        Ros1Connection {
            topic: topic.to_owned(),
            type_name: h.string("type")?.to_owned(),
            md5sum: h.string("md5sum")?.to_owned(),
            message_definition: text("message_definition"),
            callerid: text("callerid"),
        },
    ))
}

/// The connections seen so far while walking, and whether each was
/// handed to `on_connection` yet.
#[derive(Default)]
struct Connections {
    by_id: HashMap<u32, (Ros1Connection, bool)>,
}

impl Connections {
    /// A connection record; a second record for the same id (the index
    /// section repeats them all) must say the same.
    fn define(&mut self, r: &Record, at: &str) -> Result<(), Problem> {
        let (id, c) = parse_connection(r).map_err(|e| format!("{at}{e}"))?;
        match self.by_id.get(&id) {
            None => {
                self.by_id.insert(id, (c, false));
                Ok(())
            }
            Some((old, _))
                if old.topic == c.topic && old.type_name == c.type_name && old.md5sum == c.md5sum =>
            {
                Ok(())
            }
            Some((old, _)) => Err(format!(
                "{at}connection record at byte {}: connection {id} is {} ({}, md5sum {}), an earlier record said {} ({}, md5sum {})",
                r.offset, c.topic, c.type_name, c.md5sum, old.topic, old.type_name, old.md5sum
            )),
        }
    }
}

impl Ros1Bag {
    /// Reads the file (any structural problem shows when it is walked).
    pub fn open(path: &Path) -> Result<Self, RosbagError> {
        let bytes = std::fs::read(path).map_err(|source| RosbagError::Io {
            file: path.to_path_buf(),
            source,
        })?;
        Ok(Self::from_bytes(path, bytes))
    }

    /// A bag already in memory; `path` names it in errors.
    pub fn from_bytes(path: &Path, bytes: Vec<u8>) -> Self {
        Self {
            path: path.to_path_buf(),
            bytes,
        }
    }

    /// The file name used in errors.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Its size \[bytes\].
    pub fn len_bytes(&self) -> usize {
        self.bytes.len()
    }

    fn error(&self, detail: Problem) -> RosbagError {
        // A recording cut short (the recorder killed, the disk full) ends
        // inside a record; `rosbag reindex` drops the torn chunk and
        // writes the index.
        let hint = if detail.starts_with("truncated") {
            "; a bag cut short by a crash can be repaired with `rosbag reindex`"
        } else {
            ""
        };
        RosbagError::Ros1 {
            file: self.path.clone(),
            detail: format!("{detail}{hint}"),
        }
    }

    /// Walks every message in file (chunk) order: `on_connection` sees
    /// each connection (its `conn` id and fields) once, before its first
    /// message; `on_message` every message: its connection id, its record
    /// time \[ns\] (when the recorder received it) and its ROS 1
    /// serialised bytes. Stops at the first error, a callback's included.
    /// Reads to the end of the file, index section included, so an
    /// unindexed bag (a recording cut short) is read as well.
    pub fn walk(
        &self,
        mut on_connection: impl FnMut(u32, &Ros1Connection) -> Result<(), RosbagError>,
        mut on_message: impl FnMut(u32, u64, &[u8]) -> Result<(), RosbagError>,
    ) -> Result<(), RosbagError> {
        let bytes = &self.bytes[..];
        let head = read_bag_header(bytes).map_err(|e| self.error(e))?;
        if head.index_pos > bytes.len() as u64 {
            return Err(self.error(format!(
                "truncated: the bag header puts the index section at byte {}, the file has {} bytes",
                head.index_pos,
                bytes.len()
            )));
        }
        let mut conns = Connections::default();
        let mut message = |conns: &mut Connections,
                           r: &Record,
                           at: &str|
         -> Result<(), RosbagError> {
            let id = r
                .header
                .u32("conn")
                .map_err(|e| self.error(format!("{at}{e}")))?;
            let time = r
                .header
                .time_ns("time")
                .map_err(|e| self.error(format!("{at}{e}")))?;
            let Some((c, announced)) = conns.by_id.get_mut(&id) else {
                return Err(self.error(format!(
                    "{at}message record at byte {}: connection {id}, which no connection record before it defines",
                    r.offset
                )));
            };
            if !*announced {
                *announced = true;
                on_connection(id, c)?;
            }
            on_message(id, time, r.data)
        };
        let mut pos = head.first_record;
        while pos < bytes.len() {
            let r = read_record(bytes, pos).map_err(|e| self.error(e))?;
            match r.op {
                op::CHUNK => {
                    let data = record::chunk_data(&r).map_err(|e| self.error(e))?;
                    let at = format!("in the chunk at byte {}: ", r.offset);
                    let mut inner_pos = 0;
                    while inner_pos < data.len() {
                        let inner = read_record(&data, inner_pos)
                            .map_err(|e| self.error(format!("{at}{e}")))?;
                        match inner.op {
                            op::CONNECTION => conns
                                .define(&inner, &at)
                                .map_err(|e| self.error(e))?,
                            op::MESSAGE_DATA => message(&mut conns, &inner, &at)?,
                            other => {
                                return Err(self.error(format!(
                                    "{at}record at byte {inner_pos} has op 0x{other:02x}; a chunk holds connections (0x07) and messages (0x02)"
                                )))
                            }
                        }
                        inner_pos = inner.end;
                    }
                }
                op::CONNECTION => conns.define(&r, "").map_err(|e| self.error(e))?,
                // Format 2.0 keeps messages in chunks; one outside is read.
                op::MESSAGE_DATA => message(&mut conns, &r, "")?,
                op::INDEX_DATA | op::CHUNK_INFO => {}
                other => {
                    return Err(self.error(format!(
                        "record at byte {pos} has op 0x{other:02x}, not a record of a bag of format 2.0"
                    )))
                }
            }
            pos = r.end;
        }
        Ok(())
    }

    /// A connection whose type is one vdbench decodes but whose md5sum is
    /// not that type's standard one was recorded from another definition
    /// (a custom or changed `.msg`): its bytes would be misread, so it is
    /// refused, naming the topic and both md5sums. Other types pass (the
    /// caller refuses the types it cannot use).
    pub fn check_connection(&self, c: &Ros1Connection) -> Result<(), RosbagError> {
        match ros1_md5(&c.type_name) {
            Some(expected) if c.md5sum != expected => Err(RosbagError::Channel {
                file: self.path.clone(),
                topic: c.topic.clone(),
                detail: format!(
                    "type {} with md5sum {}, but the standard {} has md5sum {expected}: it was recorded from another definition of the type, which vdbench cannot decode",
                    c.type_name, c.md5sum, c.type_name
                ),
            }),
            _ => Ok(()),
        }
    }

    /// The topics as the index section lists them (connection records,
    /// chunk info records for the counts, and the index data after each
    /// chunk for each topic's first and last record time), in connection
    /// order, connections of one topic and type merged — `None` when the
    /// bag has no usable index (a recording cut short has none; a
    /// truncated or inconsistent one is not used). Decompresses nothing,
    /// so [`Ros1Bag::walk`] need not make a first pass to list topics.
    pub fn summary_topics(&self) -> Option<Vec<TopicInfo>> {
        let bytes = &self.bytes[..];
        let head = read_bag_header(bytes).ok()?;
        let index_pos = usize::try_from(head.index_pos).ok()?;
        if index_pos < head.first_record || index_pos >= bytes.len() {
            return None;
        }
        let mut conns: BTreeMap<u32, Ros1Connection> = BTreeMap::new();
        let mut chunks: Vec<(usize, Vec<(u32, u32)>)> = Vec::new();
        let mut pos = index_pos;
        while pos < bytes.len() {
            let r = read_record(bytes, pos).ok()?;
            match r.op {
                op::CONNECTION => {
                    let (id, c) = parse_connection(&r).ok()?;
                    conns.insert(id, c);
                }
                op::CHUNK_INFO => chunks.push(chunk_info(&r)?),
                _ => return None,
            }
            pos = r.end;
        }
        if conns.len() != head.conn_count as usize || chunks.len() != head.chunk_count as usize {
            return None;
        }
        // Per connection: count, first and last record time [ns].
        let mut stats: BTreeMap<u32, (usize, u64, u64)> = BTreeMap::new();
        for (chunk_pos, counts) in &chunks {
            if *chunk_pos < head.first_record || *chunk_pos >= index_pos {
                return None;
            }
            let found = chunk_index(bytes, *chunk_pos, index_pos, &mut stats)?;
            if found != *counts {
                return None;
            }
        }
        let mut topics: Vec<TopicInfo> = Vec::new();
        for (id, (count, first, last)) in stats {
            let c = conns.get(&id)?;
            merge(&mut topics, c, count, first, last);
        }
        (!topics.is_empty()).then_some(topics)
    }

    /// Every topic with messages, in the order of their first message
    /// (connections of one topic and type merged), by walking the bag.
    pub fn topics(&self) -> Result<Vec<TopicInfo>, RosbagError> {
        let mut conns: HashMap<u32, Ros1Connection> = HashMap::new();
        let mut stats: Vec<(u32, usize, u64, u64)> = Vec::new();
        let mut slot: HashMap<u32, usize> = HashMap::new();
        let conns_cell = std::cell::RefCell::new(&mut conns);
        self.walk(
            |id, c| {
                conns_cell.borrow_mut().insert(id, c.clone());
                Ok(())
            },
            |id, t, _| {
                let k = *slot.entry(id).or_insert_with(|| {
                    stats.push((id, 0, t, t));
                    stats.len() - 1
                });
                let s = &mut stats[k];
                s.1 += 1;
                s.2 = s.2.min(t);
                s.3 = s.3.max(t);
                Ok(())
            },
        )?;
        let mut topics = Vec::new();
        for (id, count, first, last) in stats {
            if let Some(c) = conns.get(&id) {
                merge(&mut topics, c, count, first, last);
            }
        }
        Ok(topics)
    }
}

/// A chunk info record: the chunk's position and (connection, count) pairs.
fn chunk_info(r: &Record) -> Option<(usize, Vec<(u32, u32)>)> {
    if r.header.u32("ver").ok()? != 1 {
        return None;
    }
    let pos = usize::try_from(r.header.u64("chunk_pos").ok()?).ok()?;
    let n = r.header.u32("count").ok()? as usize;
    if r.data.len() != n.checked_mul(8)? {
        return None;
    }
    let mut counts: Vec<(u32, u32)> = r
        .data
        .chunks_exact(8)
        .map(|b| {
            (
                u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
                u32::from_le_bytes([b[4], b[5], b[6], b[7]]),
            )
        })
        .collect();
    counts.sort_unstable();
    Some((pos, counts))
}

/// The index data records after the chunk at `chunk_pos`: adds each
/// connection's count and time span to `stats`; returns the sorted
/// (connection, count) pairs found, for the check against the chunk info.
fn chunk_index(
    bytes: &[u8],
    chunk_pos: usize,
    index_pos: usize,
    stats: &mut BTreeMap<u32, (usize, u64, u64)>,
) -> Option<Vec<(u32, u32)>> {
    let chunk = read_record(bytes, chunk_pos).ok()?;
    if chunk.op != op::CHUNK {
        return None;
    }
    let mut found = Vec::new();
    let mut at = chunk.end;
    while at < index_pos {
        let r = read_record(bytes, at).ok()?;
        if r.op != op::INDEX_DATA {
            break;
        }
        if r.header.u32("ver").ok()? != 1 {
            return None;
        }
        let conn = r.header.u32("conn").ok()?;
        let count = r.header.u32("count").ok()?;
        if r.data.len() != (count as usize).checked_mul(12)? {
            return None;
        }
        let s = stats.entry(conn).or_insert((0, u64::MAX, 0));
        for e in r.data.chunks_exact(12) {
            let t = record::time_ns(&[e[0], e[1], e[2], e[3], e[4], e[5], e[6], e[7]]);
            s.0 += 1;
            s.1 = s.1.min(t);
            s.2 = s.2.max(t);
        }
        found.push((conn, count));
        at = r.end;
    }
    found.sort_unstable();
    Some(found)
}

/// Adds a connection's messages to the topic of the same name and type,
/// or a new topic at the end.
fn merge(topics: &mut Vec<TopicInfo>, c: &Ros1Connection, count: usize, first: u64, last: u64) {
    if count == 0 {
        return;
    }
    let span = [first as f64 * 1e-9, last as f64 * 1e-9];
    match topics
        .iter_mut()
        .find(|t| t.topic == c.topic && t.type_name == c.type_name)
    {
        Some(t) => {
            t.count += count;
            t.log_span_s[0] = t.log_span_s[0].min(span[0]);
            t.log_span_s[1] = t.log_span_s[1].max(span[1]);
        }
        None => topics.push(TopicInfo {
            topic: c.topic.clone(),
            type_name: c.type_name.clone(),
            encoding: "ros1".into(),
            count,
            log_span_s: span,
        }),
    }
}

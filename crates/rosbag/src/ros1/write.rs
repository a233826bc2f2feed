//! [`Ros1Writer`]: writes a ROS 1 bag (format 2.0, uncompressed chunks)
//! in memory. vdbench never writes ROS 1 data of its own; the bench and the
//! tests make bags with it (the committed fixtures come from an independent
//! writer, PyPI rosbags: tests/fixtures/rosbag/ros1/make_fixtures.py).

use std::collections::BTreeMap;

use super::msgs::{ros1_md5, type_name};
use super::record::{op, MAGIC};
use super::Ros1Connection;

/// `rosbag record`'s default chunk size \[bytes\].
const DEFAULT_CHUNK_BYTES: usize = 768 << 10;

/// The bag header record with its padding: 4096 bytes after the magic, as
/// rosbag writes it (so the header can be rewritten in place at the end).
const BAG_HEADER_BYTES: usize = 4096;

/// The top-level fields of the four types' definitions: the reader keeps
/// the text but never parses it, so the writer stores no dependencies.
fn definition(ty: &str) -> &'static str {
    match ty {
        type_name::IMU => concat!(
            "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\n",
            "float64[9] orientation_covariance\ngeometry_msgs/Vector3 angular_velocity\n",
            "float64[9] angular_velocity_covariance\ngeometry_msgs/Vector3 linear_acceleration\n",
            "float64[9] linear_acceleration_covariance\n"
        ),
        type_name::NAV_SAT_FIX => concat!(
            "std_msgs/Header header\nsensor_msgs/NavSatStatus status\nfloat64 latitude\n",
            "float64 longitude\nfloat64 altitude\nfloat64[9] position_covariance\n",
            "uint8 position_covariance_type\n"
        ),
        type_name::ODOMETRY => concat!(
            "std_msgs/Header header\nstring child_frame_id\n",
            "geometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n"
        ),
        type_name::POSE_STAMPED => "std_msgs/Header header\ngeometry_msgs/Pose pose\n",
        _ => "",
    }
}

/// Appends one record: header fields (`op` first), then the data.
fn record(out: &mut Vec<u8>, opcode: u8, fields: &[(&str, &[u8])], data: &[u8]) {
    let header_len: usize = 8 + fields
        .iter()
        .map(|(n, v)| 4 + n.len() + 1 + v.len())
        .sum::<usize>();
    out.reserve(8 + header_len + data.len());
    out.extend(len32(header_len));
    out.extend(4u32.to_le_bytes());
    out.extend(b"op=");
    out.push(opcode);
    for (name, value) in fields {
        out.extend(len32(name.len() + 1 + value.len()));
        out.extend(name.as_bytes());
        out.push(b'=');
        out.extend(*value);
    }
    out.extend(len32(data.len()));
    out.extend(data);
}

fn len32(n: usize) -> [u8; 4] {
    u32::try_from(n).unwrap_or(u32::MAX).to_le_bytes()
}

/// A time \[ns\] as ROS `time` (`secs u32, nsecs u32`; saturating).
fn time(ns: u64) -> [u8; 8] {
    let secs = u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX);
    let nsecs = (ns % 1_000_000_000) as u32;
    let mut b = [0u8; 8];
    b[..4].copy_from_slice(&secs.to_le_bytes());
    b[4..].copy_from_slice(&nsecs.to_le_bytes());
    b
}

/// A chunk written: its position, time span and count per connection.
struct ChunkInfo {
    pos: u64,
    start_ns: u64,
    end_ns: u64,
    counts: Vec<(u32, u32)>,
}

/// A ROS 1 bag being written in memory, chunks uncompressed.
pub struct Ros1Writer {
    out: Vec<u8>,
    chunk: Vec<u8>,
    chunk_threshold: usize,
    conns: Vec<Ros1Connection>,
    /// Per connection in the open chunk: (time, offset in the chunk).
    index: BTreeMap<u32, Vec<(u64, u32)>>,
    infos: Vec<ChunkInfo>,
}

impl Default for Ros1Writer {
    fn default() -> Self {
        Self::new()
    }
}

impl Ros1Writer {
    /// A bag with `rosbag record`'s chunk size (768 KiB).
    pub fn new() -> Self {
        Self::with_chunk_threshold(DEFAULT_CHUNK_BYTES)
    }

    /// A bag whose chunks close once they hold `bytes` or more.
    pub fn with_chunk_threshold(bytes: usize) -> Self {
        let mut out = MAGIC.to_vec();
        out.extend(bag_header(0, 0, 0));
        Self {
            out,
            chunk: Vec::new(),
            chunk_threshold: bytes.max(1),
            conns: Vec::new(),
            index: BTreeMap::new(),
            infos: Vec::new(),
        }
    }

    /// A connection of one of the four types (standard md5sum), its record
    /// written into the open chunk; returns its id.
    pub fn add_connection(&mut self, topic: &str, ty: &str) -> u32 {
        self.add_connection_with(Ros1Connection {
            topic: topic.into(),
            type_name: ty.into(),
            md5sum: ros1_md5(ty).unwrap_or("*").into(),
            message_definition: definition(ty).into(),
            callerid: "/vdbench_writer".into(),
        })
    }

    /// A connection with these fields (a wrong md5sum, another type).
    pub fn add_connection_with(&mut self, c: Ros1Connection) -> u32 {
        let id = u32::try_from(self.conns.len()).unwrap_or(u32::MAX);
        connection_record(&mut self.chunk, id, &c);
        self.conns.push(c);
        id
    }

    /// One serialised message on connection `conn` at record time `time_ns`.
    pub fn write(&mut self, conn: u32, time_ns: u64, data: &[u8]) {
        let offset = u32::try_from(self.chunk.len()).unwrap_or(u32::MAX);
        self.index.entry(conn).or_default().push((time_ns, offset));
        record(
            &mut self.chunk,
            op::MESSAGE_DATA,
            &[("conn", &conn.to_le_bytes()), ("time", &time(time_ns))],
            data,
        );
        if self.chunk.len() >= self.chunk_threshold {
            self.close_chunk();
        }
    }

    fn close_chunk(&mut self) {
        if self.chunk.is_empty() {
            return;
        }
        let pos = self.out.len() as u64;
        record(
            &mut self.out,
            op::CHUNK,
            &[("compression", b"none"), ("size", &len32(self.chunk.len()))],
            &self.chunk,
        );
        self.chunk.clear();
        let (mut start_ns, mut end_ns) = (u64::MAX, 0);
        let mut counts = Vec::new();
        for (conn, entries) in std::mem::take(&mut self.index) {
            let mut data = Vec::with_capacity(entries.len() * 12);
            for &(t, offset) in &entries {
                data.extend(time(t));
                data.extend(offset.to_le_bytes());
                start_ns = start_ns.min(t);
                end_ns = end_ns.max(t);
            }
            let count = len32(entries.len());
            record(
                &mut self.out,
                op::INDEX_DATA,
                &[
                    ("ver", &1u32.to_le_bytes()),
                    ("conn", &conn.to_le_bytes()),
                    ("count", &count),
                ],
                &data,
            );
            counts.push((conn, u32::from_le_bytes(count)));
        }
        self.infos.push(ChunkInfo {
            pos,
            start_ns: start_ns.min(end_ns),
            end_ns,
            counts,
        });
    }

    /// Closes the last chunk, writes the index section and the final bag
    /// header; returns the bag.
    pub fn finish(mut self) -> Vec<u8> {
        self.close_chunk();
        let index_pos = self.out.len() as u64;
        for (id, c) in self.conns.iter().enumerate() {
            connection_record(&mut self.out, u32::try_from(id).unwrap_or(u32::MAX), c);
        }
        for info in &self.infos {
            let mut data = Vec::with_capacity(info.counts.len() * 8);
            for (conn, count) in &info.counts {
                data.extend(conn.to_le_bytes());
                data.extend(count.to_le_bytes());
            }
            record(
                &mut self.out,
                op::CHUNK_INFO,
                &[
                    ("ver", &1u32.to_le_bytes()),
                    ("chunk_pos", &info.pos.to_le_bytes()),
                    ("start_time", &time(info.start_ns)),
                    ("end_time", &time(info.end_ns)),
                    ("count", &len32(info.counts.len())),
                ],
                &data,
            );
        }
        let head = bag_header(index_pos, self.conns.len(), self.infos.len());
        self.out[MAGIC.len()..MAGIC.len() + BAG_HEADER_BYTES].copy_from_slice(&head);
        self.out
    }

    /// Closes the last chunk and stops there, as a recording killed
    /// before it wrote its index: `index_pos` 0, no index section.
    pub fn finish_unindexed(mut self) -> Vec<u8> {
        self.close_chunk();
        self.out
    }
}

fn connection_record(out: &mut Vec<u8>, id: u32, c: &Ros1Connection) {
    let mut data = Vec::new();
    for (name, value) in [
        ("topic", &c.topic),
        ("type", &c.type_name),
        ("md5sum", &c.md5sum),
        ("message_definition", &c.message_definition),
        ("callerid", &c.callerid),
    ] {
        data.extend(len32(name.len() + 1 + value.len()));
        data.extend(name.as_bytes());
        data.push(b'=');
        data.extend(value.as_bytes());
    }
    record(
        out,
        op::CONNECTION,
        &[("conn", &id.to_le_bytes()), ("topic", c.topic.as_bytes())],
        &data,
    );
}

/// The bag header record padded with spaces to [`BAG_HEADER_BYTES`].
fn bag_header(index_pos: u64, conns: usize, chunks: usize) -> Vec<u8> {
    let mut h = Vec::with_capacity(BAG_HEADER_BYTES);
    record(
        &mut h,
        op::BAG_HEADER,
        &[
            ("index_pos", &index_pos.to_le_bytes()),
            ("conn_count", &len32(conns)),
            ("chunk_count", &len32(chunks)),
        ],
        &[],
    );
    // Replace the empty data by the padding: its length, then spaces.
    h.truncate(h.len() - 4);
    let pad = BAG_HEADER_BYTES - h.len() - 4;
    h.extend(len32(pad));
    h.resize(BAG_HEADER_BYTES, b' ');
    h
}

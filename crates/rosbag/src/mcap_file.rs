//! The MCAP storage of a ROS 2 bag (rosbag2's default since Iron): the
//! messages in file order, and the topics its summary section lists.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use mcap::read::ChannelAccumulator;
use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

use crate::topics::{BagMessage, TopicInfo, TopicMeta};
use crate::RosbagError;

/// An MCAP file read into memory (a 100 MB bag is read whole: the MCAP
/// reader walks a byte slice).
#[derive(Debug, Clone)]
pub(crate) struct McapFile {
    path: PathBuf,
    bytes: Vec<u8>,
}

/// The largest record (an uncompressed chunk) read \[bytes\]: rosbag2
/// writes chunks of about 1 MiB; a corrupt length asks for at most this.
const RECORD_LENGTH_LIMIT_BYTES: usize = 512 << 20;

/// The MCAP magic that opens (and closes) every MCAP file.
pub(crate) const MAGIC: &[u8] = b"\x89MCAP0\r\n";

impl McapFile {
    /// Reads the file (any MCAP problem shows when its messages are read).
    pub(crate) fn open(path: &Path) -> Result<Self, RosbagError> {
        let bytes = std::fs::read(path).map_err(|source| RosbagError::Io {
            file: path.to_path_buf(),
            source,
        })?;
        Ok(Self::from_bytes(path, bytes))
    }

    /// A bag already in memory; `path` names it in errors.
    pub(crate) fn from_bytes(path: &Path, bytes: Vec<u8>) -> Self {
        Self {
            path: path.to_path_buf(),
            bytes,
        }
    }

    /// Its size \[bytes\].
    pub(crate) fn len_bytes(&self) -> usize {
        self.bytes.len()
    }

    fn mcap_error(&self, e: mcap::McapError) -> RosbagError {
        RosbagError::Mcap {
            file: self.path.clone(),
            detail: e.to_string(),
        }
    }

    /// Walks every message in file order; `on_channel` sees each channel
    /// (topic, schema name, encoding) the first time one of its messages
    /// appears, `on_message` every message (its `topic_id` the channel id).
    /// Stops at the first error.
    pub(crate) fn walk(
        &self,
        on_channel: &mut dyn FnMut(u32, &TopicMeta) -> Result<(), RosbagError>,
        on_message: &mut dyn FnMut(BagMessage) -> Result<(), RosbagError>,
    ) -> Result<(), RosbagError> {
        self.walk_channels(
            |id, ch| on_channel(u32::from(id), &channel_meta(ch)),
            on_message,
        )
    }

    fn walk_channels(
        &self,
        mut on_channel: impl FnMut(u16, &mcap::Channel) -> Result<(), RosbagError>,
        on_message: &mut dyn FnMut(BagMessage) -> Result<(), RosbagError>,
    ) -> Result<(), RosbagError> {
        // The sans-IO reader with a record length limit and chunk CRCs
        // checked: the crate's `RawMessageStream` sets neither, and a
        // corrupt length inside a chunk then asks for an allocation of
        // petabytes (an abort, found by the mutation test).
        let mut reader = LinearReader::new_with_options(
            LinearReaderOptions::default()
                .with_record_length_limit(RECORD_LENGTH_LIMIT_BYTES)
                .with_validate_chunk_crcs(true),
        );
        let mut channels = ChannelAccumulator::default();
        let mut seen: Vec<bool> = Vec::new();
        let mut rest: &[u8] = &self.bytes;
        while let Some(event) = reader.next_event() {
            let (opcode, data) = match event.map_err(|e| self.mcap_error(e))? {
                LinearReadEvent::ReadRequest(need) => {
                    let n = need.min(rest.len());
                    reader.insert(n).copy_from_slice(&rest[..n]);
                    reader.notify_read(n);
                    rest = &rest[n..];
                    continue;
                }
                LinearReadEvent::Record { data, opcode } => (opcode, data),
            };
            match mcap::parse_record(opcode, data).map_err(|e| self.mcap_error(e))? {
                Record::Schema { header, data } => channels
                    .add_schema_from_slice(header, &data)
                    .map_err(|e| self.mcap_error(e))?,
                Record::Channel(ch) => channels.add_channel(ch).map_err(|e| self.mcap_error(e))?,
                Record::Message { header, data } => {
                    let id = header.channel_id;
                    let idx = usize::from(id);
                    if seen.get(idx) != Some(&true) {
                        let channel: Arc<mcap::Channel> =
                            channels.get(id).ok_or_else(|| RosbagError::Channel {
                                file: self.path.clone(),
                                topic: format!("(channel id {id})"),
                                detail: "a message before its channel record".into(),
                            })?;
                        on_channel(id, &channel)?;
                        if seen.len() <= idx {
                            seen.resize(idx + 1, false);
                        }
                        seen[idx] = true;
                    }
                    on_message(BagMessage {
                        topic_id: u32::from(id),
                        log_time_ns: header.log_time,
                        data: &data,
                    })?;
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// The topics as the file's summary section lists them (channels and
    /// the statistics' per-channel counts; the log span is the whole
    /// bag's), in channel-id order — `None` when the file has no usable
    /// summary (a bag cut short by a crash has none). Reads only the end
    /// of the file, so `read_drive` can choose its topics without
    /// a first pass over the messages.
    pub(crate) fn summary_topics(&self) -> Option<Vec<TopicInfo>> {
        let summary = mcap::Summary::read(&self.bytes).ok()??;
        let stats = summary.stats.as_ref()?;
        let span = [
            stats.message_start_time as f64 * 1e-9,
            stats.message_end_time as f64 * 1e-9,
        ];
        let mut ids: Vec<&u16> = summary.channels.keys().collect();
        ids.sort();
        let topics: Vec<TopicInfo> = ids
            .into_iter()
            .filter_map(|id| {
                let ch = &summary.channels[id];
                let count = *stats.channel_message_counts.get(id)?;
                let meta = channel_meta(ch);
                (count > 0).then(|| TopicInfo {
                    topic: meta.topic,
                    type_name: meta.type_name,
                    encoding: meta.encoding,
                    count: usize::try_from(count).unwrap_or(usize::MAX),
                    log_span_s: span,
                })
            })
            .collect();
        (!topics.is_empty()).then_some(topics)
    }
}

/// What the topic layer knows of an MCAP channel: its topic, its schema's
/// name (the message type; empty without a schema) and its encoding.
fn channel_meta(ch: &mcap::Channel) -> TopicMeta {
    TopicMeta {
        topic: ch.topic.clone(),
        type_name: ch
            .schema
            .as_ref()
            .map_or_else(String::new, |s| s.name.clone()),
        encoding: ch.message_encoding.clone(),
    }
}

//! Reading a rosbag2 MCAP file: the messages in file order, and the topic
//! listing (`vdbench replay BAG.mcap --list`).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use mcap::read::ChannelAccumulator;
use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

use crate::RosbagError;

/// A bag read into memory (a 100 MB bag is read whole: the MCAP reader
/// walks a byte slice).
#[derive(Debug, Clone)]
pub struct Bag {
    path: PathBuf,
    bytes: Vec<u8>,
}

/// The largest record (an uncompressed chunk) read \[bytes\]: rosbag2
/// writes chunks of about 1 MiB; a corrupt length asks for at most this.
const RECORD_LENGTH_LIMIT_BYTES: usize = 512 << 20;

/// One topic of a bag, as [`Bag::topics`] lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicInfo {
    /// Topic name (`/imu/data`).
    pub topic: String,
    /// ROS 2 type, the channel's schema name (`sensor_msgs/msg/Imu`);
    /// empty when the channel has no schema.
    pub type_name: String,
    /// The channel's message encoding (`cdr` for ROS 2).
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

/// One message as the reader hands it over.
pub(crate) struct BagMessage<'b> {
    /// The channel's id.
    pub channel_id: u16,
    /// Log time \[ns\].
    pub log_time_ns: u64,
    /// The serialised payload.
    pub data: &'b [u8],
}

impl Bag {
    /// Reads the file (any MCAP problem shows when its messages are read).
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

    fn mcap_error(&self, e: mcap::McapError) -> RosbagError {
        RosbagError::Mcap {
            file: self.path.clone(),
            detail: e.to_string(),
        }
    }

    /// Walks every message in file order; `on_channel` sees each channel
    /// (topic, schema name, encoding) the first time one of its messages
    /// appears, `on_message` every message. Stops at the first error.
    pub(crate) fn walk(
        &self,
        mut on_channel: impl FnMut(u16, &mcap::Channel) -> Result<(), RosbagError>,
        mut on_message: impl FnMut(BagMessage) -> Result<(), RosbagError>,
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
                        channel_id: id,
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
    /// of the file, so [`crate::read_drive`] can choose its topics without
    /// a first pass over the messages.
    pub fn summary_topics(&self) -> Option<Vec<TopicInfo>> {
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
                (count > 0).then(|| TopicInfo {
                    topic: ch.topic.clone(),
                    type_name: ch
                        .schema
                        .as_ref()
                        .map_or_else(String::new, |s| s.name.clone()),
                    encoding: ch.message_encoding.clone(),
                    count: usize::try_from(count).unwrap_or(usize::MAX),
                    log_span_s: span,
                })
            })
            .collect();
        (!topics.is_empty()).then_some(topics)
    }

    /// Every topic with messages, in the order of their first message.
    pub fn topics(&self) -> Result<Vec<TopicInfo>, RosbagError> {
        let mut topics: Vec<TopicInfo> = Vec::new();
        let mut slot: Vec<Option<usize>> = Vec::new();
        let slot_cell = std::cell::RefCell::new(&mut slot);
        let topics_cell = std::cell::RefCell::new(&mut topics);
        self.walk(
            |id, ch| {
                let mut topics = topics_cell.borrow_mut();
                let found = topics.iter().position(|t| t.topic == ch.topic);
                let at = found.unwrap_or_else(|| {
                    topics.push(TopicInfo {
                        topic: ch.topic.clone(),
                        type_name: ch
                            .schema
                            .as_ref()
                            .map_or_else(String::new, |s| s.name.clone()),
                        encoding: ch.message_encoding.clone(),
                        count: 0,
                        log_span_s: [f64::INFINITY, f64::NEG_INFINITY],
                    });
                    topics.len() - 1
                });
                let mut slot = slot_cell.borrow_mut();
                let idx = usize::from(id);
                if slot.len() <= idx {
                    slot.resize(idx + 1, None);
                }
                slot[idx] = Some(at);
                Ok(())
            },
            |m| {
                let at = slot_cell.borrow()[usize::from(m.channel_id)];
                if let Some(at) = at {
                    let mut topics = topics_cell.borrow_mut();
                    let t = &mut topics[at];
                    let s = m.log_time_ns as f64 * 1e-9;
                    t.count += 1;
                    t.log_span_s[0] = t.log_span_s[0].min(s);
                    t.log_span_s[1] = t.log_span_s[1].max(s);
                }
                Ok(())
            },
        )?;
        Ok(topics)
    }
}

/// The listing as `--list` prints it (and topic-choice errors append).
pub fn listing(path: &Path, topics: &[TopicInfo]) -> String {
    let mut s = format!("topics in {} ({}):\n", path.display(), topics.len());
    let w = topics
        .iter()
        .map(|t| t.topic.len())
        .max()
        .unwrap_or(5)
        .max(5);
    let tw = topics
        .iter()
        .map(|t| t.type_name.len())
        .max()
        .unwrap_or(4)
        .max(4);
    s.push_str(&format!(
        "  {:<w$}  {:<tw$}  {:>8}  {:>9}  {:>9}\n",
        "topic", "type", "messages", "rate Hz", "span s"
    ));
    for t in topics {
        let rate = t.rate_hz();
        let rate = if rate.is_finite() {
            format!("{rate:.2}")
        } else {
            "-".into()
        };
        s.push_str(&format!(
            "  {:<w$}  {:<tw$}  {:>8}  {:>9}  {:>9.2}\n",
            t.topic,
            if t.type_name.is_empty() {
                "(no schema)"
            } else {
                &t.type_name
            },
            t.count,
            rate,
            (t.log_span_s[1] - t.log_span_s[0]).max(0.0)
        ));
    }
    s
}

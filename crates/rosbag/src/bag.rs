//! [`Bag`]: one topic layer over every storage a robot's recorder writes —
//! a ROS 2 bag as MCAP or SQLite `.db3` (a single file, or the bag
//! directory rosbag2 writes: `metadata.yaml` and its split files), or a
//! ROS 1 `.bag`. The converter ([`crate::read_drive`]) sees topics, types,
//! encodings and messages, never the storage.

use std::path::{Path, PathBuf};

use crate::bagdir::BagDirectory;
use crate::db3::{self, Db3File};
use crate::mcap_file::{self, McapFile};
use crate::ros1::{self, Ros1Bag};
use crate::topics::{BagMessage, Storage, TopicInfo, TopicMeta};
use crate::RosbagError;

#[derive(Debug)]
enum Part {
    Mcap(McapFile),
    Db3(Db3File),
    Ros1(Ros1Bag),
}

impl Part {
    fn len_bytes(&self) -> usize {
        match self {
            Self::Mcap(f) => f.len_bytes(),
            Self::Db3(f) => f.len_bytes(),
            Self::Ros1(f) => f.len_bytes(),
        }
    }

    fn walk(
        &self,
        on_topic: &mut dyn FnMut(u32, &TopicMeta) -> Result<(), RosbagError>,
        on_message: &mut dyn FnMut(BagMessage) -> Result<(), RosbagError>,
    ) -> Result<(), RosbagError> {
        match self {
            Self::Mcap(f) => f.walk(on_topic, on_message),
            Self::Db3(f) => f.walk(on_topic, on_message),
            Self::Ros1(f) => f.walk(
                |id, c| {
                    f.check_connection(c)?;
                    on_topic(
                        id,
                        &TopicMeta {
                            topic: c.topic.clone(),
                            type_name: c.type_name.clone(),
                            encoding: ros1::ENCODING.into(),
                        },
                    )
                },
                |id, log_time_ns, data| {
                    on_message(BagMessage {
                        topic_id: id,
                        log_time_ns,
                        data,
                    })
                },
            ),
        }
    }

    /// The topics without a pass over the messages, where the storage can.
    fn summary_topics(&self) -> Option<Vec<TopicInfo>> {
        match self {
            Self::Mcap(f) => f.summary_topics(),
            Self::Db3(f) => f.topics().ok(),
            Self::Ros1(f) => f.summary_topics(),
        }
    }
}

/// What a path's first bytes say it is.
fn sniff(path: &Path) -> Result<Option<Storage>, RosbagError> {
    use std::io::Read as _;
    let mut head = [0u8; 16];
    let mut f = std::fs::File::open(path).map_err(|source| RosbagError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    let mut n = 0;
    while n < head.len() {
        match f.read(&mut head[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(source) => {
                return Err(RosbagError::Io {
                    file: path.to_path_buf(),
                    source,
                })
            }
        }
    }
    let head = &head[..n];
    Ok(if head.starts_with(mcap_file::MAGIC) {
        Some(Storage::Mcap)
    } else if head.starts_with(db3::MAGIC) {
        Some(Storage::Sqlite3)
    } else if head.starts_with(ros1::MAGIC) {
        Some(Storage::Ros1)
    } else {
        None
    })
}

/// The storage a file's extension names.
fn by_extension(path: &Path) -> Option<Storage> {
    let e = path.extension()?.to_str()?.to_ascii_lowercase();
    match e.as_str() {
        "mcap" => Some(Storage::Mcap),
        "db3" => Some(Storage::Sqlite3),
        "bag" => Some(Storage::Ros1),
        _ => None,
    }
}

/// Whether `path` is a bag [`Bag::open`] reads: a `.mcap`, `.db3` or
/// `.bag` file (by extension or by its first bytes), or a rosbag2 bag
/// directory (`metadata.yaml`, or `.mcap`/`.db3` files inside).
pub fn is_bag(path: &Path) -> bool {
    if path.is_dir() {
        return BagDirectory::looks_like_bag(path);
    }
    by_extension(path).is_some() || matches!(sniff(path), Ok(Some(_)))
}

fn open_part(path: &Path, storage: Storage) -> Result<Part, RosbagError> {
    Ok(match storage {
        Storage::Mcap => Part::Mcap(McapFile::open(path)?),
        Storage::Sqlite3 => Part::Db3(Db3File::open(path)?),
        Storage::Ros1 => Part::Ros1(Ros1Bag::open(path)?),
    })
}

/// A bag: one file or a bag directory's files, in recording order.
#[derive(Debug)]
pub struct Bag {
    path: PathBuf,
    storage: Storage,
    parts: Vec<Part>,
}

impl Bag {
    /// Opens a bag file (storage by its first bytes, else its extension)
    /// or a rosbag2 bag directory (its `metadata.yaml`).
    pub fn open(path: &Path) -> Result<Self, RosbagError> {
        if path.is_dir() {
            let dir = BagDirectory::read(path)?;
            let parts = dir
                .files
                .iter()
                .map(|f| open_part(f, dir.storage))
                .collect::<Result<Vec<_>, _>>()?;
            return Ok(Self {
                path: path.to_path_buf(),
                storage: dir.storage,
                parts,
            });
        }
        // By its first bytes; a file cut before its magic by its extension
        // (the storage's reader then says what is wrong with it).
        let Some(storage) = sniff(path)?.or_else(|| by_extension(path)) else {
            return Err(RosbagError::NotABag {
                file: path.to_path_buf(),
                detail:
                    "neither an MCAP, a SQLite nor a ROS 1 bag file by its first bytes or its name"
                        .into(),
            });
        };
        Ok(Self {
            path: path.to_path_buf(),
            storage,
            parts: vec![open_part(path, storage)?],
        })
    }

    /// An MCAP bag already in memory; `path` names it in errors.
    pub fn from_bytes(path: &Path, bytes: Vec<u8>) -> Self {
        Self {
            path: path.to_path_buf(),
            storage: Storage::Mcap,
            parts: vec![Part::Mcap(McapFile::from_bytes(path, bytes))],
        }
    }

    /// A ROS 1 bag already in memory; `path` names it in errors.
    pub fn from_ros1_bytes(path: &Path, bytes: Vec<u8>) -> Self {
        Self {
            path: path.to_path_buf(),
            storage: Storage::Ros1,
            parts: vec![Part::Ros1(Ros1Bag::from_bytes(path, bytes))],
        }
    }

    /// The file or directory name used in errors.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Its storage.
    pub fn storage(&self) -> Storage {
        self.storage
    }

    /// The number of files (a split bag directory has several).
    pub fn file_count(&self) -> usize {
        self.parts.len()
    }

    /// Its size \[bytes\], all files together.
    pub fn len_bytes(&self) -> usize {
        self.parts.iter().map(Part::len_bytes).sum()
    }

    /// Walks every message of every file in order; topics are one across
    /// the files (by name: a topic whose type changes between files is an
    /// error), announced once before their first message.
    pub(crate) fn walk(
        &self,
        on_topic: &mut dyn FnMut(u32, &TopicMeta) -> Result<(), RosbagError>,
        on_message: &mut dyn FnMut(BagMessage) -> Result<(), RosbagError>,
    ) -> Result<(), RosbagError> {
        if let [one] = self.parts.as_slice() {
            return one.walk(on_topic, on_message);
        }
        let mut global: Vec<TopicMeta> = Vec::new();
        for part in &self.parts {
            let mut local: Vec<Option<u32>> = Vec::new();
            let local_cell = std::cell::RefCell::new(&mut local);
            part.walk(
                &mut |id, meta| {
                    let g = match global.iter().position(|t| t.topic == meta.topic) {
                        Some(g) if global[g] != *meta => {
                            return Err(RosbagError::Channel {
                                file: self.path.clone(),
                                topic: meta.topic.clone(),
                                detail: format!(
                                    "type {} ({}) in one file of the bag, {} ({}) in another",
                                    global[g].type_name,
                                    global[g].encoding,
                                    meta.type_name,
                                    meta.encoding
                                ),
                            })
                        }
                        Some(g) => g,
                        None => {
                            global.push(meta.clone());
                            on_topic(global.len() as u32 - 1, meta)?;
                            global.len() - 1
                        }
                    };
                    let mut local = local_cell.borrow_mut();
                    let i = id as usize;
                    if local.len() <= i {
                        local.resize(i + 1, None);
                    }
                    local[i] = Some(g as u32);
                    Ok(())
                },
                &mut |m| {
                    let g = local_cell
                        .borrow()
                        .get(m.topic_id as usize)
                        .copied()
                        .flatten();
                    match g {
                        Some(topic_id) => on_message(BagMessage { topic_id, ..m }),
                        None => Ok(()),
                    }
                },
            )?;
        }
        Ok(())
    }

    /// The topics from the files' summaries (MCAP summary section, SQLite
    /// aggregate, ROS 1 index), without a pass over the messages; `None`
    /// when a file has no usable summary (a bag cut short by a crash).
    pub fn summary_topics(&self) -> Option<Vec<TopicInfo>> {
        let mut all: Vec<TopicInfo> = Vec::new();
        for part in &self.parts {
            for t in part.summary_topics()? {
                match all.iter_mut().find(|a| a.topic == t.topic) {
                    Some(a) => {
                        a.count += t.count;
                        a.log_span_s[0] = a.log_span_s[0].min(t.log_span_s[0]);
                        a.log_span_s[1] = a.log_span_s[1].max(t.log_span_s[1]);
                    }
                    None => all.push(t),
                }
            }
        }
        (!all.is_empty()).then_some(all)
    }

    /// Every topic with messages, in the order of their first message,
    /// from a pass over every message.
    pub fn topics(&self) -> Result<Vec<TopicInfo>, RosbagError> {
        let mut topics: Vec<TopicInfo> = Vec::new();
        // Storage topic id → index in `topics` (ids are the storage's own:
        // sparse, and several MCAP channels may share a topic name).
        let mut slot: Vec<Option<usize>> = Vec::new();
        let cells = std::cell::RefCell::new((&mut topics, &mut slot));
        self.walk(
            &mut |id, meta| {
                let (topics, slot) = &mut *cells.borrow_mut();
                let at = match topics.iter().position(|t| t.topic == meta.topic) {
                    Some(at) => at,
                    None => {
                        topics.push(TopicInfo {
                            topic: meta.topic.clone(),
                            type_name: meta.type_name.clone(),
                            encoding: meta.encoding.clone(),
                            count: 0,
                            log_span_s: [f64::INFINITY, f64::NEG_INFINITY],
                        });
                        topics.len() - 1
                    }
                };
                let i = id as usize;
                if slot.len() <= i {
                    slot.resize(i + 1, None);
                }
                slot[i] = Some(at);
                Ok(())
            },
            &mut |m| {
                let (topics, slot) = &mut *cells.borrow_mut();
                if let Some(Some(at)) = slot.get(m.topic_id as usize) {
                    let t = &mut topics[*at];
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

//! The SQLite storage of a ROS 2 bag (`.db3`, rosbag2's default up to
//! Humble): the `topics` table (id, name, type, serialization_format) and
//! the `messages` table (topic_id, timestamp \[ns\], data), read with
//! rusqlite and its bundled SQLite, read-only.

use std::path::{Path, PathBuf};

use rusqlite::{Connection, OpenFlags};

use crate::topics::{BagMessage, TopicInfo, TopicMeta};
use crate::RosbagError;

/// The SQLite magic: the first 16 bytes of every SQLite 3 database.
pub(crate) const MAGIC: &[u8] = b"SQLite format 3\0";

/// A rosbag2 SQLite file, opened read-only.
pub(crate) struct Db3File {
    path: PathBuf,
    conn: Connection,
    len_bytes: usize,
}

impl std::fmt::Debug for Db3File {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Db3File").field("path", &self.path).finish()
    }
}

impl Db3File {
    /// Opens the file read-only (no journal or lock files are written
    /// beside it; a corrupt file shows when its tables are read).
    pub(crate) fn open(path: &Path) -> Result<Self, RosbagError> {
        let len_bytes = std::fs::metadata(path)
            .map_err(|source| RosbagError::Io {
                file: path.to_path_buf(),
                source,
            })?
            .len();
        let conn = Connection::open_with_flags(
            path,
            OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX,
        )
        .map_err(|e| sqlite_error(path, &e))?;
        Ok(Self {
            path: path.to_path_buf(),
            conn,
            len_bytes: usize::try_from(len_bytes).unwrap_or(usize::MAX),
        })
    }

    /// Its size \[bytes\].
    pub(crate) fn len_bytes(&self) -> usize {
        self.len_bytes
    }

    fn error(&self, e: &rusqlite::Error) -> RosbagError {
        sqlite_error(&self.path, e)
    }

    /// The `topics` table: id → (name, type, serialization format).
    fn topic_table(&self) -> Result<Vec<(i64, TopicMeta)>, RosbagError> {
        let mut stmt = self
            .conn
            .prepare("SELECT id, name, type, serialization_format FROM topics ORDER BY id")
            .map_err(|e| self.error(&e))?;
        let rows = stmt
            .query_map([], |r| {
                Ok((
                    r.get::<_, i64>(0)?,
                    TopicMeta {
                        topic: r.get(1)?,
                        type_name: r.get(2)?,
                        encoding: r.get(3)?,
                    },
                ))
            })
            .map_err(|e| self.error(&e))?;
        rows.collect::<Result<Vec<_>, _>>()
            .map_err(|e| self.error(&e))
    }

    /// Walks every message in time order (rosbag2's reader order: receive
    /// timestamp, then insertion), `on_topic` once per topic before its
    /// first message. A message whose topic_id is not in `topics` is an error.
    pub(crate) fn walk(
        &self,
        on_topic: &mut dyn FnMut(u32, &TopicMeta) -> Result<(), RosbagError>,
        on_message: &mut dyn FnMut(BagMessage) -> Result<(), RosbagError>,
    ) -> Result<(), RosbagError> {
        let table = self.topic_table()?;
        let mut announced = vec![false; table.len()];
        let slot_of = |id: i64| table.iter().position(|(t, _)| *t == id);
        let mut stmt = self
            .conn
            .prepare("SELECT topic_id, timestamp, data FROM messages ORDER BY timestamp, id")
            .map_err(|e| self.error(&e))?;
        let mut rows = stmt.query([]).map_err(|e| self.error(&e))?;
        while let Some(row) = rows.next().map_err(|e| self.error(&e))? {
            let topic_id: i64 = row.get(0).map_err(|e| self.error(&e))?;
            let stamp: i64 = row.get(1).map_err(|e| self.error(&e))?;
            let Some(slot) = slot_of(topic_id) else {
                return Err(RosbagError::Channel {
                    file: self.path.clone(),
                    topic: format!("(topic_id {topic_id})"),
                    detail: "a message whose topic_id is not in the topics table".into(),
                });
            };
            if !announced[slot] {
                on_topic(slot as u32, &table[slot].1)?;
                announced[slot] = true;
            }
            let data = match row.get_ref(2).map_err(|e| self.error(&e))? {
                rusqlite::types::ValueRef::Blob(b) => b,
                rusqlite::types::ValueRef::Null => &[],
                other => {
                    return Err(RosbagError::Channel {
                        file: self.path.clone(),
                        topic: table[slot].1.topic.clone(),
                        detail: format!(
                            "a message whose data column is {:?}, not a blob",
                            other.data_type()
                        ),
                    })
                }
            };
            on_message(BagMessage {
                topic_id: slot as u32,
                // A negative receive time (before 1970) cannot be a
                // recorder's clock; 0 keeps it ordered first.
                log_time_ns: u64::try_from(stamp).unwrap_or(0),
                data,
            })?;
        }
        Ok(())
    }

    /// Every topic with messages: counts and receive-time spans from one
    /// aggregate query (no message data is read), in topic-id order.
    pub(crate) fn topics(&self) -> Result<Vec<TopicInfo>, RosbagError> {
        let table = self.topic_table()?;
        let mut stmt = self
            .conn
            .prepare(
                "SELECT topic_id, COUNT(*), MIN(timestamp), MAX(timestamp) \
                 FROM messages GROUP BY topic_id ORDER BY topic_id",
            )
            .map_err(|e| self.error(&e))?;
        let rows = stmt
            .query_map([], |r| {
                Ok((
                    r.get::<_, i64>(0)?,
                    r.get::<_, i64>(1)?,
                    r.get::<_, i64>(2)?,
                    r.get::<_, i64>(3)?,
                ))
            })
            .map_err(|e| self.error(&e))?;
        let mut topics = Vec::new();
        for row in rows {
            let (id, count, first, last) = row.map_err(|e| self.error(&e))?;
            let Some((_, meta)) = table.iter().find(|(t, _)| *t == id) else {
                return Err(RosbagError::Channel {
                    file: self.path.clone(),
                    topic: format!("(topic_id {id})"),
                    detail: "messages whose topic_id is not in the topics table".into(),
                });
            };
            topics.push(TopicInfo {
                topic: meta.topic.clone(),
                type_name: meta.type_name.clone(),
                encoding: meta.encoding.clone(),
                count: usize::try_from(count).unwrap_or(0),
                log_span_s: [first as f64 * 1e-9, last as f64 * 1e-9],
            });
        }
        Ok(topics)
    }
}

fn sqlite_error(path: &Path, e: &rusqlite::Error) -> RosbagError {
    RosbagError::Sqlite {
        file: path.to_path_buf(),
        detail: e.to_string(),
    }
}

//! A rosbag2 bag directory: `metadata.yaml` (storage identifier, the
//! relative paths of its split files, compression) and the files beside
//! it. `ros2 bag record -o NAME` writes one; `--list` and `replay` take
//! the directory itself. Without a `metadata.yaml` (a recorder killed
//! before it wrote one) the directory's `.mcap` or `.db3` files are read in
//! their split order (`NAME_0`, `NAME_1`, …).

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::topics::Storage;
use crate::RosbagError;

/// The file rosbag2 writes beside the storage files.
pub(crate) const METADATA: &str = "metadata.yaml";

#[derive(Debug, Deserialize)]
struct Metadata {
    rosbag2_bagfile_information: Information,
}

#[derive(Debug, Deserialize)]
struct Information {
    #[serde(default)]
    storage_identifier: String,
    #[serde(default)]
    relative_file_paths: Vec<String>,
    #[serde(default)]
    compression_format: String,
    #[serde(default)]
    compression_mode: String,
}

/// A bag directory resolved to its storage and files.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct BagDirectory {
    pub storage: Storage,
    pub files: Vec<PathBuf>,
}

impl BagDirectory {
    /// Whether `dir` holds a rosbag2 bag.
    pub(crate) fn looks_like_bag(dir: &Path) -> bool {
        dir.join(METADATA).is_file() || !storage_files(dir).unwrap_or_default().is_empty()
    }

    /// Reads `dir/metadata.yaml` (or, without one, the storage files).
    pub(crate) fn read(dir: &Path) -> Result<Self, RosbagError> {
        let meta_path = dir.join(METADATA);
        if !meta_path.is_file() {
            return Self::without_metadata(dir);
        }
        let text = std::fs::read_to_string(&meta_path).map_err(|source| RosbagError::Io {
            file: meta_path.clone(),
            source,
        })?;
        Self::from_metadata(dir, &meta_path, &text)
    }

    fn from_metadata(dir: &Path, meta_path: &Path, text: &str) -> Result<Self, RosbagError> {
        let bad = |key: &str, line: usize, column: usize, detail: String| RosbagError::Metadata {
            file: meta_path.to_path_buf(),
            line,
            column,
            key: key.to_owned(),
            detail,
        };
        let meta: Metadata = serde_yaml::from_str(text).map_err(|e| {
            let (line, column) = e.location().map_or((0, 0), |l| (l.line(), l.column()));
            bad("rosbag2_bagfile_information", line, column, e.to_string())
        })?;
        let info = meta.rosbag2_bagfile_information;
        let line_of = |key: &str| {
            text.lines()
                .position(|l| l.trim_start().starts_with(&format!("{key}:")))
                .map_or(0, |i| i + 1)
        };
        let storage = match info.storage_identifier.as_str() {
            "sqlite3" => Storage::Sqlite3,
            "mcap" => Storage::Mcap,
            other => {
                return Err(bad(
                    "storage_identifier",
                    line_of("storage_identifier"),
                    0,
                    format!("`{other}`: allowed sqlite3 or mcap (the rosbag2 storage plugins vdbench reads)"),
                ))
            }
        };
        if !info.compression_format.is_empty() || !info.compression_mode.is_empty() {
            return Err(bad(
                "compression_format",
                line_of("compression_format"),
                0,
                format!(
                    "`{}` ({} mode): a compressed bag; decompress it first with `ros2 bag decompress` (MCAP's own chunk compression, the default, needs nothing)",
                    info.compression_format, info.compression_mode
                ),
            ));
        }
        if info.relative_file_paths.is_empty() {
            return Err(bad(
                "relative_file_paths",
                line_of("relative_file_paths"),
                0,
                "no file listed: the bag directory names no storage file".into(),
            ));
        }
        let files: Vec<PathBuf> = info
            .relative_file_paths
            .iter()
            .map(|rel| {
                // rosbag2 before Foxy wrote paths with the directory's own
                // name in front; both forms name a file in `dir`.
                let p = dir.join(rel);
                if p.is_file() {
                    p
                } else {
                    Path::new(rel)
                        .file_name()
                        .map_or(p.clone(), |n| dir.join(n))
                }
            })
            .collect();
        if let Some(missing) = files.iter().find(|f| !f.is_file()) {
            return Err(bad(
                "relative_file_paths",
                line_of("relative_file_paths"),
                0,
                format!("{} is listed but not in the directory", missing.display()),
            ));
        }
        Ok(Self { storage, files })
    }

    fn without_metadata(dir: &Path) -> Result<Self, RosbagError> {
        let files = storage_files(dir).map_err(|source| RosbagError::Io {
            file: dir.to_path_buf(),
            source,
        })?;
        let Some((storage, _)) = files.first() else {
            return Err(RosbagError::NotABag {
                file: dir.to_path_buf(),
                detail: format!("a directory without {METADATA} and without .mcap or .db3 files"),
            });
        };
        let storage = *storage;
        if files.iter().any(|(s, _)| *s != storage) {
            return Err(RosbagError::NotABag {
                file: dir.to_path_buf(),
                detail: format!(
                    "no {METADATA}, and both .mcap and .db3 files: name the file to replay"
                ),
            });
        }
        Ok(Self {
            storage,
            files: files.into_iter().map(|(_, p)| p).collect(),
        })
    }
}

/// The `.mcap` and `.db3` files of `dir`, in split order: by the number
/// after the last `_` of the stem, then by name.
fn storage_files(dir: &Path) -> std::io::Result<Vec<(Storage, PathBuf)>> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir)? {
        let p = entry?.path();
        let storage = match p.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("mcap") => Storage::Mcap,
            Some(e) if e.eq_ignore_ascii_case("db3") => Storage::Sqlite3,
            _ => continue,
        };
        if p.is_file() {
            files.push((storage, p));
        }
    }
    let split_index = |p: &Path| -> u64 {
        p.file_stem()
            .and_then(|s| s.to_str())
            .and_then(|s| s.rsplit('_').next())
            .and_then(|n| n.parse().ok())
            .unwrap_or(0)
    };
    files.sort_by(|a, b| {
        split_index(&a.1)
            .cmp(&split_index(&b.1))
            .then_with(|| a.1.cmp(&b.1))
    });
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    const HUMBLE: &str = "rosbag2_bagfile_information:
  version: 5
  storage_identifier: sqlite3
  duration:
    nanoseconds: 2000000000
  starting_time:
    nanoseconds_since_epoch: 1300000000000000000
  message_count: 3
  topics_with_message_count:
    - topic_metadata:
        name: /imu
        type: sensor_msgs/msg/Imu
        serialization_format: cdr
        offered_qos_profiles: \"\"
      message_count: 3
  compression_format: \"\"
  compression_mode: \"\"
  relative_file_paths:
    - b_0.db3
    - b_1.db3
";

    #[test]
    fn humble_metadata_names_storage_and_split_files() {
        let dir = tempfile::tempdir().unwrap();
        for f in ["b_0.db3", "b_1.db3"] {
            std::fs::write(dir.path().join(f), b"").unwrap();
        }
        let m = dir.path().join(METADATA);
        let d = BagDirectory::from_metadata(dir.path(), &m, HUMBLE).unwrap();
        assert_eq!(d.storage, Storage::Sqlite3);
        assert_eq!(
            d.files,
            vec![dir.path().join("b_0.db3"), dir.path().join("b_1.db3")]
        );
    }

    #[test]
    fn bad_metadata_names_the_key_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let m = dir.path().join(METADATA);
        let e = BagDirectory::from_metadata(
            dir.path(),
            &m,
            &HUMBLE.replace(
                "storage_identifier: sqlite3",
                "storage_identifier: rosbag_v2",
            ),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("metadata.yaml:3")
                && e.contains("storage_identifier")
                && e.contains("rosbag_v2"),
            "{e}"
        );
        let e = BagDirectory::from_metadata(dir.path(), &m, HUMBLE)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("b_0.db3 is listed but not in the directory"),
            "{e}"
        );
        let e = BagDirectory::from_metadata(
            dir.path(),
            &m,
            &HUMBLE.replace("compression_format: \"\"", "compression_format: zstd"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("ros2 bag decompress"), "{e}");
        let e = BagDirectory::from_metadata(dir.path(), &m, "rosbag2_bagfile_information: [1, 2")
            .unwrap_err()
            .to_string();
        assert!(e.contains("metadata.yaml:1"), "{e}");
    }

    #[test]
    fn without_metadata_the_split_files_in_order() {
        let dir = tempfile::tempdir().unwrap();
        for f in ["r_10.mcap", "r_2.mcap", "r_0.mcap", "notes.txt"] {
            std::fs::write(dir.path().join(f), b"").unwrap();
        }
        assert!(BagDirectory::looks_like_bag(dir.path()));
        let d = BagDirectory::read(dir.path()).unwrap();
        assert_eq!(d.storage, Storage::Mcap);
        let names: Vec<_> = d
            .files
            .iter()
            .map(|p| p.file_name().unwrap().to_str().unwrap().to_owned())
            .collect();
        assert_eq!(names, ["r_0.mcap", "r_2.mcap", "r_10.mcap"]);
        let empty = tempfile::tempdir().unwrap();
        assert!(!BagDirectory::looks_like_bag(empty.path()));
        let e = BagDirectory::read(empty.path()).unwrap_err().to_string();
        assert!(e.contains("without metadata.yaml"), "{e}");
    }
}

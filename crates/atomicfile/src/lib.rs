//! Atomic file writes for every crate of vdbench that writes files (tables,
//! run files, figures): whole files ([`write_atomic`]), streamed files
//! ([`AtomicWriter`]) and temp names for writers that must pick their own
//! extension ([`temp_path_with_extension`], [`rename_into_place`]), and the
//! clean-up of our own stale temp files.
//!
//! Every file vdbench writes goes to a hidden temp file in the target's
//! directory, `.<name>.<pid>.<n>.tmp`, and is renamed over the target once
//! complete. A process killed in between leaves its temp file behind; the
//! next write into that directory removes the temp files of processes that
//! no longer run (issue 11), once per directory and process — the plot
//! crate's `.<name>.<pid>.<n>.tmp.png|svg` too, so a sweep's output
//! directory is cleaned of figures a killed sweep left half-written.
//!
//! **Invariant:** a file vdbench writes is either the old one or the complete
//! new one; a failed write removes its temp file.

use std::collections::HashSet;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// The directory of `path` (`.` for a bare file name) and its file name.
fn split(path: &Path) -> std::io::Result<(PathBuf, String)> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path.file_name().ok_or_else(|| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("{} has no file name", path.display()),
        )
    })?;
    Ok((dir, name.to_string_lossy().into_owned()))
}

/// A fresh temp path for `path`: `.<name>.<pid>.<n>.tmp` beside it. The
/// first call for a directory removes the temp files that killed vdbench
/// processes left there ([`clean_stale_temps`]).
pub fn temp_path_for(path: &Path) -> std::io::Result<PathBuf> {
    temp_path(path, "")
}

/// Like [`temp_path_for`], ending in `.tmp.<ext>` (`ext` is `png` or `svg`)
/// for writers that pick their format from the extension (the PNG encoder).
pub fn temp_path_with_extension(path: &Path, ext: &str) -> std::io::Result<PathBuf> {
    temp_path(path, ext)
}

fn temp_path(path: &Path, ext: &str) -> std::io::Result<PathBuf> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let (dir, name) = split(path)?;
    clean_stale_temps(&dir);
    let dot_ext = if ext.is_empty() {
        String::new()
    } else {
        format!(".{ext}")
    };
    Ok(dir.join(format!(
        ".{name}.{}.{}.tmp{dot_ext}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    )))
}

/// Renames the complete temp file `tmp` over `target`, removing `tmp` if
/// that fails.
pub fn rename_into_place(tmp: &Path, target: &Path) -> std::io::Result<()> {
    std::fs::rename(tmp, target).inspect_err(|_| {
        let _ = std::fs::remove_file(tmp);
    })
}

/// Writes `bytes` to `path` atomically: a temporary file in the same
/// directory, flushed to disk, then renamed over `path`, so a reader (or a
/// resumed sweep after a crash) sees the old file or the new one, never half.
/// The first write into a directory removes the temp files that killed
/// vdbench processes left there ([`clean_stale_temps`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    // A failed write drops the writer, which removes the temp file.
    let mut w = AtomicWriter::create(path)?;
    w.write_all(bytes)?;
    w.commit()
}

/// The writer's process id if `file_name` is one of our temp names.
fn temp_owner(file_name: &str) -> Option<u32> {
    // `.tmp.png` / `.tmp.svg`: the plot crate's temp names (the PNG encoder
    // picks its format from the extension).
    let inner = file_name.strip_prefix('.')?;
    let inner = [".tmp", ".tmp.png", ".tmp.svg"]
        .iter()
        .find_map(|s| inner.strip_suffix(s))?;
    let mut parts = inner.rsplitn(3, '.');
    let counter = parts.next()?;
    let pid = parts.next()?;
    let name = parts.next()?;
    if name.is_empty() || !counter.bytes().all(|b| b.is_ascii_digit()) || counter.is_empty() {
        return None;
    }
    pid.parse().ok()
}

/// Whether process `pid` still runs. Where that cannot be told (no
/// `/proc`), every process counts as running, so nothing is removed.
fn process_runs(pid: u32) -> bool {
    if !Path::new("/proc/self").exists() {
        return true;
    }
    Path::new("/proc").join(pid.to_string()).exists()
}

/// Removes, once per directory and process, the temp files in `dir` that
/// processes no longer running left behind. Best effort: errors are ignored
/// (a directory we cannot list is one we are about to fail to write into,
/// and that error is reported by the write itself).
pub fn clean_stale_temps(dir: &Path) -> usize {
    static DONE: Mutex<Option<HashSet<PathBuf>>> = Mutex::new(None);
    {
        let mut done = DONE
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if !done
            .get_or_insert_with(HashSet::new)
            .insert(dir.to_path_buf())
        {
            return 0;
        }
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let me = std::process::id();
    let mut removed = 0;
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name.to_str().and_then(temp_owner) else {
            continue;
        };
        if pid != me && !process_runs(pid) && std::fs::remove_file(entry.path()).is_ok() {
            removed += 1;
        }
    }
    removed
}

/// A file written row by row and renamed into place by [`AtomicWriter::commit`]:
/// readers see the old file or the complete new one. Dropped without a
/// commit, the temp file is removed.
#[derive(Debug)]
pub struct AtomicWriter {
    path: PathBuf,
    tmp: PathBuf,
    out: Option<BufWriter<std::fs::File>>,
}

impl AtomicWriter {
    /// Starts writing `path` (its directory must exist).
    pub fn create(path: &Path) -> std::io::Result<Self> {
        let tmp = temp_path_for(path)?;
        let file = std::fs::File::create(&tmp)?;
        Ok(Self {
            path: path.to_path_buf(),
            tmp,
            out: Some(BufWriter::with_capacity(1 << 16, file)),
        })
    }

    /// The final path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Flushes, syncs and renames the temp file over the final path.
    pub fn commit(mut self) -> std::io::Result<()> {
        let Some(out) = self.out.take() else {
            return Ok(());
        };
        let result = (|| {
            let file = out
                .into_inner()
                .map_err(std::io::IntoInnerError::into_error)?;
            file.sync_all()?;
            std::fs::rename(&self.tmp, &self.path)
        })();
        if result.is_err() {
            let _ = std::fs::remove_file(&self.tmp);
        }
        result
    }
}

impl Write for AtomicWriter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match &mut self.out {
            Some(out) => out.write(buf),
            None => Err(std::io::Error::other("write after commit")),
        }
    }

    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        match &mut self.out {
            Some(out) => out.write_all(buf),
            None => Err(std::io::Error::other("write after commit")),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match &mut self.out {
            Some(out) => out.flush(),
            None => Ok(()),
        }
    }
}

impl Drop for AtomicWriter {
    fn drop(&mut self) {
        if self.out.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("x.txt");
        write_atomic(&path, b"one").expect("write");
        write_atomic(&path, b"two").expect("overwrite");
        assert_eq!(std::fs::read_to_string(&path).ok().as_deref(), Some("two"));
        let entries = std::fs::read_dir(dir.path())
            .map(|d| d.count())
            .unwrap_or(0);
        assert_eq!(entries, 1);
    }

    #[test]
    fn temp_names_parse_back_to_their_pid() {
        assert_eq!(temp_owner(".table.csv.895.0.tmp"), Some(895));
        assert_eq!(temp_owner(".a.12.345.tmp"), Some(12));
        assert_eq!(temp_owner(".pos_rmse_m.png.77.0.tmp.png"), Some(77));
        assert_eq!(temp_owner("table.csv"), None);
        assert_eq!(temp_owner(".table.csv.tmp"), None);
        assert_eq!(temp_owner("..1.2.tmp"), None);
        assert_eq!(temp_owner(".x.abc.1.tmp"), None);
    }

    #[test]
    fn stale_temps_of_dead_processes_go_and_live_ones_stay() {
        let dir = std::env::temp_dir().join(format!("vdbench-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // A pid far above any pid_max (2^22) runs nowhere.
        let dead = dir.join(".table.csv.4294967295.0.tmp");
        let mine = dir.join(format!(".table.csv.{}.7.tmp", std::process::id()));
        let other = dir.join("notes.tmp");
        for p in [&dead, &mine, &other] {
            std::fs::write(p, b"x").unwrap();
        }
        let mut w = AtomicWriter::create(&dir.join("table.csv")).unwrap();
        w.write_all(b"a,b\n").unwrap();
        w.commit().unwrap();
        assert_eq!(std::fs::read(dir.join("table.csv")).unwrap(), b"a,b\n");
        if Path::new("/proc/self").exists() {
            assert!(!dead.exists(), "a dead process's temp file is removed");
        }
        assert!(
            mine.exists() && other.exists(),
            "ours and foreign files stay"
        );
        // An uncommitted writer leaves nothing behind.
        drop(AtomicWriter::create(&dir.join("b.csv")).unwrap());
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert_eq!(left.len(), 3, "{left:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

//! The `provenance` block of every meta.json (`run`, `sweep`, `replay`;
//! issue 12): git revision and dirty flag of the build, rustc version, the
//! command line and a hash of the input files.

use serde_json::Value;
use std::path::{Path, PathBuf};

/// Every file under `path` (itself if a file), sorted, so a directory hashes
/// the same whatever order the file system lists it in.
fn files_under(path: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    if path.is_dir() {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(path)?
            .map(|e| e.map(|e| e.path()))
            .collect::<Result<_, _>>()?;
        entries.sort();
        for e in entries {
            files_under(&e, out)?;
        }
    } else {
        out.push(path.to_path_buf());
    }
    Ok(())
}

/// The command as typed (`vdbench` for the program).
pub fn command_line() -> Vec<String> {
    std::iter::once("vdbench".to_string())
        .chain(std::env::args().skip(1))
        .collect()
}

/// The provenance block for a result made from `inputs` (files or
/// directories, read whole; `extra` are further inputs that are not files,
/// e.g. `--set` overrides, as `(name, text)`).
pub fn block(inputs: &[&Path], extra: &[(String, String)]) -> std::io::Result<Value> {
    let mut files = Vec::new();
    for p in inputs {
        files_under(p, &mut files)?;
    }
    let contents: Vec<(String, Vec<u8>)> = files
        .iter()
        .map(|f| Ok((f.display().to_string(), std::fs::read(f)?)))
        .collect::<std::io::Result<_>>()?;
    let names: Vec<String> = contents
        .iter()
        .map(|(n, _)| n.clone())
        .chain(extra.iter().map(|(n, _)| n.clone()))
        .collect();
    let hash = vdbench_sweep::provenance::inputs_hash(
        contents
            .iter()
            .map(|(n, b)| (n.as_str(), b.as_slice()))
            .chain(extra.iter().map(|(n, t)| (n.as_str(), t.as_bytes()))),
    );
    Ok(vdbench_sweep::provenance::block(
        &command_line(),
        &names,
        &hash,
    ))
}

/// The code's identity as sweep shards compare it (revision, plus a hash
/// of the uncommitted changes when the tree was dirty).
pub fn code_revision() -> String {
    vdbench_sweep::provenance::code_identity()
}

/// FNV-1a 64 of several byte strings, as 16 hex digits: stable across
/// platforms and Rust versions (the input hash of sweep shards).
pub fn fnv1a64_hex(parts: &[&[u8]]) -> String {
    vdbench_sweep::provenance::inputs_hash(parts.iter().map(|p| ("", *p)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_directory_hashes_its_files_in_sorted_order_and_content_matters() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("b.txt"), "2").unwrap();
        std::fs::write(dir.path().join("a.txt"), "1").unwrap();
        let b1 = block(&[dir.path()], &[]).unwrap();
        let names = b1["inputs"].as_array().unwrap();
        assert!(names[0].as_str().unwrap().ends_with("a.txt"));
        assert!(names[1].as_str().unwrap().ends_with("b.txt"));
        std::fs::write(dir.path().join("b.txt"), "3").unwrap();
        let b2 = block(&[dir.path()], &[]).unwrap();
        assert_ne!(b1["inputs_fnv1a64"], b2["inputs_fnv1a64"]);
        let b3 = block(&[dir.path()], &[("--set".into(), "x=1".into())]).unwrap();
        assert_ne!(b2["inputs_fnv1a64"], b3["inputs_fnv1a64"]);
        assert!(b3["git_revision"].is_string() && b3["rustc"].is_string());
        assert!(block(&[Path::new("/no/such/file")], &[]).is_err());
    }
}

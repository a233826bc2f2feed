//! Where a result came from (issue 12): the code revision captured at build
//! time (`build.rs`), the command line and a hash of the inputs, for the
//! `provenance` block of every meta.json (`run`, `sweep`, `replay`:
//! [`block`]), the resume store's key and the identity of sweep shards
//! ([`code_identity`], [`parts_hash`]). The one home of provenance: the
//! binary re-exports it as `vdbench_cli::provenance`.

use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// The git revision the binary was built from, or "unknown" (no `.git`, no
/// `git`; `VDBENCH_GIT_REVISION` at build time overrides).
pub const GIT_REVISION: &str = env!("VDBENCH_GIT_REVISION");
/// "true" when the tree had uncommitted changes or untracked files at build
/// time, "false" when clean, "unknown" without git.
pub const GIT_DIRTY: &str = env!("VDBENCH_GIT_DIRTY");
/// FNV-1a hash of `git status` and `git diff HEAD` when dirty (else empty):
/// two dirty builds of one revision differ here if their changes differ.
pub const GIT_DIRTY_HASH: &str = env!("VDBENCH_GIT_DIRTY_HASH");
/// `rustc --version` of the compiler that built the binary.
pub const RUSTC_VERSION: &str = env!("VDBENCH_RUSTC_VERSION");

/// The code's identity for keys: revision, plus the dirty hash when dirty.
pub fn code_identity() -> String {
    match GIT_DIRTY {
        "true" => format!("{GIT_REVISION}+dirty.{GIT_DIRTY_HASH}"),
        _ => GIT_REVISION.to_string(),
    }
}

/// FNV-1a, 64 bit, as hex: stable across platforms and Rust versions.
pub fn fnv1a64_hex(bytes: &[u8]) -> String {
    format!("{:016x}", vdbench_sim::rng::fnv1a_64(bytes))
}

/// Hash of named inputs (e.g. file path and content): each as
/// `name\0len\0bytes`, in the given order, so no two lists collide by
/// concatenation.
pub fn inputs_hash<'a>(inputs: impl IntoIterator<Item = (&'a str, &'a [u8])>) -> String {
    let mut all = Vec::new();
    for (name, bytes) in inputs {
        all.extend_from_slice(name.as_bytes());
        all.push(0);
        all.extend_from_slice(bytes.len().to_string().as_bytes());
        all.push(0);
        all.extend_from_slice(bytes);
    }
    fnv1a64_hex(&all)
}

/// FNV-1a 64 of several byte strings, as 16 hex digits ([`inputs_hash`]
/// of unnamed parts): the input hash of sweep shards.
pub fn parts_hash(parts: &[&[u8]]) -> String {
    inputs_hash(parts.iter().map(|p| ("", *p)))
}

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

/// The command as typed, one string a shell reads back: [`command_line`]
/// with every argument outside `[A-Za-z0-9-_./,=+:]` single-quoted (the
/// replay report's "how it was made" line).
pub fn shell_command_line() -> String {
    command_line()
        .into_iter()
        .enumerate()
        .map(|(i, a)| {
            if i == 0
                || a.chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_./,=+:".contains(c))
            {
                a
            } else {
                format!("'{}'", a.replace('\'', r"'\''"))
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// The provenance block of a meta.json for a result made from `inputs`
/// (files or directories, read whole; `extra` are further inputs that are
/// not files, e.g. `--set` overrides, as `(name, text)`), with this
/// process's command line ([`block_of`]).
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
    let hash = inputs_hash(
        contents
            .iter()
            .map(|(n, b)| (n.as_str(), b.as_slice()))
            .chain(extra.iter().map(|(n, t)| (n.as_str(), t.as_bytes()))),
    );
    Ok(block_of(&command_line(), &names, &hash))
}

/// The `provenance` block of a meta.json: revision, dirty flag, rustc,
/// the command line and the inputs' hash with the names that went into it.
pub fn block_of(command_line: &[String], inputs: &[String], inputs_hash: &str) -> Value {
    json!({
        "git_revision": GIT_REVISION,
        "git_dirty": match GIT_DIRTY { "true" => json!(true), "false" => json!(false), _ => Value::Null },
        "git_dirty_hash": (!GIT_DIRTY_HASH.is_empty()).then_some(GIT_DIRTY_HASH),
        "rustc": RUSTC_VERSION,
        "command_line": command_line,
        "inputs": inputs,
        "inputs_fnv1a64": inputs_hash,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inputs_hash_separates_names_and_contents() {
        let a = inputs_hash([("a", b"bc".as_slice())]);
        let b = inputs_hash([("ab", b"c".as_slice())]);
        assert_ne!(a, b);
        assert_eq!(a, inputs_hash([("a", b"bc".as_slice())]));
        assert_eq!(a.len(), 16);
    }

    #[test]
    fn the_build_recorded_a_revision_and_a_compiler() {
        assert!(!GIT_REVISION.is_empty());
        assert!(["true", "false", "unknown"].contains(&GIT_DIRTY));
        assert!(RUSTC_VERSION.starts_with("rustc ") || RUSTC_VERSION == "unknown");
        let b = block_of(&["vdbench".into(), "run".into()], &["x.toml".into()], "00");
        assert_eq!(b["command_line"][1], "run");
        assert_eq!(b["git_revision"], GIT_REVISION);
    }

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

    #[test]
    fn parts_hash_is_the_inputs_hash_of_unnamed_parts() {
        let (a, b) = (b"sweep".as_slice(), b"base".as_slice());
        assert_eq!(parts_hash(&[a, b]), inputs_hash([("", a), ("", b)]));
        assert_ne!(parts_hash(&[a, b]), fnv1a64_hex(b"sweepbase"));
    }
}

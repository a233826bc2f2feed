//! Where a result came from (issue 12): the code revision captured at build
//! time (`build.rs`), the command line and a hash of the inputs, for the
//! meta.json of every run, sweep and replay, and the resume store's key.

use serde_json::{json, Value};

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

/// The `provenance` block of a meta.json: revision, dirty flag, rustc,
/// the command line and the inputs' hash with the names that went into it.
pub fn block(command_line: &[String], inputs: &[String], inputs_hash: &str) -> Value {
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
        let b = block(&["vdbench".into(), "run".into()], &["x.toml".into()], "00");
        assert_eq!(b["command_line"][1], "run");
        assert_eq!(b["git_revision"], GIT_REVISION);
    }
}

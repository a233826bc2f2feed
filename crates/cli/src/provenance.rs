//! The code's provenance, captured at build time by `build.rs`.

/// The git revision the binary was built from ("unknown" outside git).
pub const GIT_REVISION: &str = env!("VDBENCH_GIT_REVISION");
/// "clean", "dirty" (uncommitted changes to tracked files) or "unknown".
pub const GIT_TREE: &str = env!("VDBENCH_GIT_TREE");
/// `rustc --version` of the compiler that built the binary.
pub const RUSTC_VERSION: &str = env!("VDBENCH_RUSTC_VERSION");

/// The revision with a `-dirty` suffix when the tree had uncommitted
/// changes: what sweep shards compare.
pub fn code_revision() -> String {
    if GIT_TREE == "dirty" {
        format!("{GIT_REVISION}-dirty")
    } else {
        GIT_REVISION.to_string()
    }
}

/// FNV-1a 64 of some bytes, as 16 hex digits: stable across platforms and
/// Rust versions (for input hashes in meta files and shards).
pub fn fnv1a64_hex(parts: &[&[u8]]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for part in parts {
        for &b in *part {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        // Separate the parts so ("ab", "c") and ("a", "bc") differ.
        h ^= 0xff;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

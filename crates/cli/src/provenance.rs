//! The `provenance` block of every meta.json (`run`, `sweep`, `replay`;
//! issue 12): git revision and dirty flag of the build, rustc version, the
//! command line and a hash of the input files
//! ([`vdbench_sweep::provenance`]; this file adds the command line).

use serde_json::Value;
use std::path::Path;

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
    vdbench_sweep::provenance::files_block(&command_line(), inputs, extra)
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

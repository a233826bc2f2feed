//! The library half of the `vdbench` binary: the subcommands (`run`,
//! `check`, `sweep`, …) and what they share (output files, progress,
//! provenance). Scenario and sweep files are read by `vdbench-config`; the
//! experiments and reports are `vdbench-study`'s.
//!
//! Architecture invariant: this crate is the edge. It parses flags, reads
//! TOML and shows progress; the simulator, estimators and metrics never do
//! IO, and the experiments and reports (`vdbench-study`) are fed plain
//! parameter structs.
#![warn(missing_docs)]

pub mod cmd_allan;
pub mod cmd_calibrate;
pub mod cmd_claims;
pub mod cmd_replay;
pub mod cmd_reproduce;
pub mod cmd_robustness;
pub mod cmd_score;
pub mod cmd_sweep;
pub mod cmd_sweep_shard;
pub mod cmd_tune;
pub mod log_flags;
pub mod progress;
pub mod sweep_outputs;

pub use vdbench_study::UsageError;
/// The provenance block of meta.json (one home: `vdbench_sweep::provenance`).
pub use vdbench_sweep::provenance;

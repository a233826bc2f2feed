//! The library half of the `vdbench` binary: scenario configuration and
//! output files, shared by every subcommand (`run`, `check`, `sweep`, …),
//! and the subcommands that wire the experiments of `vdbench-study`.
//!
//! Architecture invariant: this crate is the edge. It parses flags, reads
//! TOML and shows progress; the simulator, estimators and metrics never do
//! IO, and the experiments and reports (`vdbench-study`) are fed plain
//! parameter structs.
#![warn(missing_docs)]

pub mod bag_input;
pub mod cmd_calibrate;
pub mod cmd_claims;
pub mod cmd_replay;
pub mod cmd_reproduce;
pub mod cmd_robustness;
pub mod cmd_score;
pub mod cmd_sweep;
pub mod cmd_sweep_shard;
pub mod cmd_tune;
pub mod config;
pub mod floor_report;
pub mod mcap_export;
pub mod output;
pub mod progress;
pub mod provenance;
pub mod replay_frontend;
pub mod run_files;
pub mod sweepfile;
pub mod tune_replay;

pub use vdbench_study::UsageError;

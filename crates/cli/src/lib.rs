//! The library half of the `vdbench` binary: scenario configuration and
//! output files, shared by every subcommand (`run`, `check`, `sweep`, …).
//!
//! Architecture invariant: this crate is the edge. It reads TOML and writes
//! files; the simulator, estimators and metrics never do IO.
#![warn(missing_docs)]

pub mod claims;
pub mod cmd_calibrate;
pub mod cmd_replay;
pub mod cmd_reproduce;
pub mod cmd_sweep;
pub mod cmd_tune;
pub mod config;
pub mod figures;
pub mod output;
pub mod sweepfile;
pub mod tune_replay;

/// An error in what the user asked for (command-line arguments, input
/// files) rather than in the machine: `vdbench` exits with status 2.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

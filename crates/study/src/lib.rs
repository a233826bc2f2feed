//! vdbench's experiments and their reports, fed plain parameter structs:
//!
//! * [`claims`]: the SPEC §8 claims, judged by written rules against the
//!   sweep tables, and the `results/CLAIMS.md` writer;
//! * [`replay`]: the real-data experiment (Monte Carlo over degraded GNSS,
//!   ablations, the comparison with simulation) and its Markdown report
//!   (`results/REAL_DATA.md`);
//! * [`calibrate`]: the search for the open-loop velocity bias β with its
//!   bootstrap statistics;
//! * [`figures`] and [`reproduce`]: the thesis figures of SPEC §8 and the
//!   table that says how each is made;
//! * [`estimators`]: estimator names and the parameters they resolve to;
//! * [`robustness`]: every estimator and its gated / outage-honest variants
//!   under GNSS and IMU faults (`results/ROBUSTNESS.md`);
//! * [`run_mcap`]: `vdbench run --mcap`, the streamed MCAP export of a
//!   simulated run.
//!
//! Architecture invariant: no command-line flags, no TOML, no progress
//! bars. The `vdbench` binary (crates/cli) parses and validates those and
//! calls in here; what this crate writes (reports, figures) it writes
//! atomically.
#![warn(missing_docs)]

pub mod allan;
pub mod calibrate;
pub mod claims;
pub mod estimators;
pub mod figures;
pub mod replay;
pub mod reproduce;
pub mod robustness;
pub mod run_files;
pub mod run_mcap;
pub mod run_report;
pub mod score_target;
pub mod sweep_report;
pub mod tune;

/// An error in what the user asked for: `vdbench` exits with status 2
/// (defined in `vdbench-types`, below config and study, which both raise it).
pub use vdbench_types::UsageError;

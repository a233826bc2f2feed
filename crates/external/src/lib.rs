//! vdbench-external: estimators written in any language, run as a process
//! that speaks the line protocol of `docs/PROTOCOL.md` over stdin/stdout.
//!
//! * [`columns`] — the estimate columns (the header of `estimates/<name>.csv`),
//!   parsed from a header line and read row by row; `vdbench score` reads its
//!   CSV input with the same code.
//! * [`protocol`] — the protocol version, the header vdbench sends and the
//!   sensor lines.
//! * [`process`] — [`ExternalSpec`] (an [`vdbench_estimator::EstimatorFactory`])
//!   and [`ExternalEstimator`]: one process per run, fed by a writer thread,
//!   read by a reader thread, bounded by a per-run timeout; every failure
//!   (cannot start, crash, hang, malformed or missing lines, non-finite
//!   values) becomes a message naming the seed, the line and the tail of the
//!   process's stderr.
//!
//! The estimator crate stays free of IO: this crate is where processes live.
#![warn(missing_docs)]

pub mod columns;
pub mod process;
pub mod protocol;
pub mod trajectory;

pub use columns::{ColumnsError, EstimateColumns, Row, RowError};
pub use process::{ExternalEstimator, ExternalSpec, DEFAULT_TIMEOUT_S};
pub use protocol::PROTOCOL_VERSION;

//! vdbench-sweep: Monte Carlo runs, online metrics, statistics and tables
//! (SPEC §5, §7).
//!
//! * [`metrics`] — per-run metrics of SPEC §5, accumulated online in
//!   constant memory ([`MetricsAccumulator`] → [`Metrics`]).
//! * [`coverage`] — the share of the scored span an estimator estimated,
//!   and its gaps (the `coverage` metric, issue 26).
//! * [`pipeline`] — one run: simulate, drive every estimator, score against
//!   truth ([`run_once`]); [`score_streams`] scores any truth/GNSS/IMU triple
//!   (real-log replay uses it with its RTK reference).
//! * [`plan`] — a validated sweep's runs, outputs, axes and cells
//!   ([`plan::SweepPlan`]), shared by the sweep file's loader and the report.
//! * [`score`] — a finished trajectory (a file) against truth: evo-style time
//!   association, optional SE(2) alignment, the same metrics
//!   ([`score_trajectory`]).
//! * [`stats`] — mean, standard deviation, median and Student-t 95 % CI
//!   ([`Summary`]), paired differences under common random numbers.
//! * [`engine`] — a grid of cells × seeds on a local rayon pool, resumable
//!   and cancellable, bit-identical for any number of jobs ([`run_grid`]).
//! * [`floor`] — each estimator's efficiency floor² / MSE against the causal
//!   Cramér–Rao bound of the simulated run ([`vdbench_sim::floor`]).
//! * [`provenance`] — the code revision, rustc version and input hashes for
//!   meta.json files and the resume store's key.
//! * [`shard`] — one part of a sweep's grid for a cluster array task, and
//!   the bit-exact merge of all parts ([`merge_shards`]).
//! * [`table`] — `table.csv`, `table.md`, `paired.csv` and [`write_atomic`].
//! * [`tune`] — noise-parameter tuning: coordinate search on grids with
//!   k-fold cross-validation over groups (scenarios, drives) and seeds.
//!
//! Architecture invariant: no TOML, no files other than the resume store and
//! the tables, no terminal output; progress goes through a callback.
#![deny(missing_docs)]

mod cell_file;
pub mod cost;
pub mod coverage;
pub mod diverged;
pub mod engine;
pub mod failed;
pub mod files;
pub mod floor;
pub mod floor_report;
pub mod metrics;
pub mod pipeline;
pub mod plan;
pub mod provenance;
pub mod score;
pub mod shard;
mod spec;
pub mod stats;
pub mod stream;
pub mod table;
pub mod tune;

pub use engine::{
    clear_store, run_grid, run_grid_with, Cell, CellResult, EngineError, Grid, GridResult, Progress,
};
pub use metrics::{
    Metrics, MetricsAccumulator, MetricsConfig, MetricsError, RunFailure, RunResult, METRIC_NAMES,
};
pub use pipeline::{
    noise_of, run_once, run_once_keep_going, run_once_with_traces, score_estimators,
    score_estimators_with_traces, score_streams, score_streams_for_run, score_streams_with_traces,
    EstimateTraces, PipelineError, RunSpec, RunTraces, TruthCursor,
};
pub use score::{score_trajectory, Association, ScoreError, ScoreOptions, ScoreReport};
pub use shard::{
    merge_shards, read_shard, read_shard_dir, run_shard_with, write_shard, Shard, ShardError,
    ShardIdentity, ShardSpec,
};
pub use stats::{paired_difference, Summary};
pub use stream::{
    output_names, run_streamed, run_streamed_keep_going, Divergence, NoSink, RunSink, Scored,
    StreamedRun,
};
pub use table::{build_table, write_atomic, Table, TableError, TableOptions};
pub use vdbench_atomicfile::{clean_stale_temps, AtomicWriter};

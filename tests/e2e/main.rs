//! End-to-end tests: the real `vdbench` binary on the real scenario files.
//!
//! * [`run_outputs`] — `vdbench run`: files, headers, TUM, metrics.json,
//!   determinism, common random numbers across GNSS rates, reuse of an
//!   output directory;
//! * [`check_files`] — `vdbench check` on every bundled scenario;
//! * [`validation`] — one test case per validation rule, asserting the
//!   whole message (file, line, column, key, value, allowed range);
//! * [`sweep`] — `vdbench sweep` (1 vs 2 jobs, resume, positioned sweep-file
//!   errors), `calibrate-bias` and `claims` on tiny sweeps;
//! * [`shards`] — `sweep --shard K/N` + `sweep merge` equal one run;
//! * [`robustness`] — bad input of every kind exits 1 or 2, never panics.

mod common;

mod check_files;
mod figures;
mod replay;
mod replay_logs;
mod robustness;
mod run_outputs;
mod shards;
mod sweep;
mod validation;

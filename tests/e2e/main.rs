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
//! * [`robustness`] — bad input of every kind exits 1 or 2, never panics;
//! * [`architecture`] — the paths and functions ARCHITECTURE.md names exist;
//! * [`issue11_corpus`] — each finding of issue 11 as a regression test;
//! * [`fuzz`] — bounded mutation fuzzing of scenario, sweep and log files;
//! * [`faults_report`] — `vdbench robustness` (the fault study, one seed);
//! * [`score`] — `vdbench score` reproduces a run's metrics.json from its files;
//! * [`external`] — the Python example estimator through `run` and `sweep --jobs 2`;
//! * [`keep_going`] — `sweep --keep-going`: failed runs in n_failed, through
//!   resume, shards and merge; without it the first failure stops the sweep;
//! * [`tune`] — `vdbench tune`: report, TOML fragment, resume, input errors;
//! * [`es_ins`] — `es-ins` on the real drive (wheeled) and its replay flags;
//! * [`golden`] — committed hashes of one run's CSVs (portable bits, issue 14).
//! * [`rosbag`] — `replay BAG.mcap` matches the CSV replay, `--list`, bad
//!   bags, and the `--mcap` export of `run` and `replay` read back.
// std math is fine in tests: only production code must give the same bits
// on every machine (issue 14, clippy.toml).
#![allow(clippy::disallowed_methods)]

mod common;

mod architecture;
mod check_files;
mod es_ins;
mod external;
mod faults_report;
mod figures;
mod fuzz;
mod golden;
mod issue11_corpus;
mod keep_going;
mod replay;
mod replay_logs;
mod robustness;
mod rosbag;
mod run_outputs;
mod score;
mod shards;
mod sweep;
mod tune;
mod validation;

//! Runs whose estimator failed, kept by a `--keep-going` sweep (issue 13).
//!
//! Without `--keep-going` the first failed run stops the sweep
//! ([`crate::engine::EngineError::Run`], naming the cell, the seed and the
//! estimator's message). With it, [`crate::pipeline::run_once_keep_going`]
//! records the failure in [`crate::RunResult::failures`] and gives that
//! estimator all-NaN metrics for the run, so the tables leave the run out of
//! its means, CIs and paired differences (it is in `n_nan`) and count it in
//! `n_failed`; [`failed_csv`] names every failure and [`summary`] is the
//! warning a sweep prints. The failures travel with the runs through the
//! resume store and shard files, so a resumed or merged sweep reports the
//! same.

use crate::engine::GridResult;
use crate::table::csv_line;

/// Runs of a cell in which an estimator failed (with the cell's results, [`crate::engine`]).
pub use crate::engine::n_failed;

/// One failure located in the grid.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LocatedFailure<'a> {
    /// The cell's `(axis path, value text)` pairs.
    pub params: &'a [(String, String)],
    /// The run's seed (`seed0 + run index`).
    pub seed: u64,
    /// Output name of the estimator.
    pub estimator: &'a str,
    /// The estimator's message.
    pub message: &'a str,
}

/// Every failure of `result`, in grid order (cell, run, estimator): the
/// same order for any job count, shard count or resume.
pub fn failures(result: &GridResult) -> Vec<LocatedFailure<'_>> {
    let mut out = Vec::new();
    for cell in &result.cells {
        for (i, run) in cell.runs.iter().enumerate() {
            for f in &run.failures {
                out.push(LocatedFailure {
                    params: &cell.params,
                    seed: result.seed0 + i as u64,
                    estimator: &f.estimator,
                    message: &f.message,
                });
            }
        }
    }
    out
}

/// `params…, estimator, seed, message` for every failed (run, estimator),
/// with a header row; `None` when nothing failed. The second value is the
/// number of failures.
pub fn failed_csv(result: &GridResult) -> Option<(String, usize)> {
    let all = failures(result);
    let first = all.first()?;
    let mut text = csv_line(
        first
            .params
            .iter()
            .map(|(k, _)| k.clone())
            .chain(["estimator", "seed", "message"].map(String::from)),
    );
    for f in &all {
        text.push_str(&csv_line(f.params.iter().map(|(_, v)| v.clone()).chain([
            f.estimator.to_string(),
            f.seed.to_string(),
            f.message.to_string(),
        ])));
    }
    Some((text, all.len()))
}

/// The warning of a sweep with failures: how many (run, estimator) pairs
/// failed out of how many, and the first failure with its cell, estimator
/// and seed; `None` when nothing failed.
pub fn summary(result: &GridResult) -> Option<String> {
    let all = failures(result);
    let first = all.first()?;
    let pairs: usize = result
        .cells
        .iter()
        .map(|c| c.runs.first().map_or(0, |r| r.per_estimator.len()) * c.runs.len())
        .sum();
    let at: Vec<String> = first
        .params
        .iter()
        .map(|(k, v)| format!("{k} = {v}"))
        .collect();
    let cell = if at.is_empty() {
        String::new()
    } else {
        format!(" ({})", at.join(", "))
    };
    Some(format!(
        "{} of {pairs} (run, estimator) pairs failed (--keep-going): their metrics are left out \
         of the means, CIs and paired differences and counted in n_failed; the first: estimator \
         {}, seed {}{cell}: {}",
        all.len(),
        first.estimator,
        first.seed,
        first.message
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::CellResult;
    use crate::metrics::{Metrics, RunFailure, RunResult};

    fn run(failed: &[&str]) -> RunResult {
        RunResult {
            gnss_rmse_m: 2.0,
            per_estimator: vec![
                ("ins-ekf".into(), Metrics::nan()),
                ("ext".into(), Metrics::nan()),
            ],
            failures: failed
                .iter()
                .map(|&e| RunFailure {
                    estimator: e.into(),
                    message: format!("{e} exploded, a, \"b\""),
                })
                .collect(),
        }
    }

    fn result() -> GridResult {
        let cell = |index: usize, v: &str, runs: Vec<RunResult>| CellResult {
            index,
            params: vec![("gnss.rate_hz".into(), v.into())],
            runs,
        };
        GridResult {
            runs: 3,
            seed0: 10,
            cells_total: 2,
            cells: vec![
                cell(0, "1", vec![run(&[]), run(&["ext"]), run(&[])]),
                cell(1, "2", vec![run(&["ext"]), run(&[]), run(&["ext"])]),
            ],
            cells_loaded: 0,
            interrupted: false,
        }
    }

    #[test]
    fn failures_are_counted_located_and_summarised_in_grid_order() {
        let r = result();
        assert_eq!(n_failed(&r.cells[0], "ext"), 1);
        assert_eq!(n_failed(&r.cells[1], "ext"), 2);
        assert_eq!(n_failed(&r.cells[1], "ins-ekf"), 0);
        let (csv, n) = failed_csv(&r).expect("three failures");
        assert_eq!(n, 3);
        assert_eq!(
            csv,
            "gnss.rate_hz,estimator,seed,message\n\
             1,ext,11,\"ext exploded, a, \"\"b\"\"\"\n\
             2,ext,10,\"ext exploded, a, \"\"b\"\"\"\n\
             2,ext,12,\"ext exploded, a, \"\"b\"\"\"\n"
        );
        let s = summary(&r).expect("a warning");
        assert!(
            s.starts_with("3 of 12 (run, estimator) pairs failed"),
            "{s}"
        );
        assert!(
            s.ends_with("estimator ext, seed 11 (gnss.rate_hz = 1): ext exploded, a, \"b\""),
            "{s}"
        );
    }

    #[test]
    fn nothing_failed_is_none() {
        let mut r = result();
        for c in &mut r.cells {
            for run in &mut c.runs {
                run.failures.clear();
            }
        }
        assert_eq!(failed_csv(&r), None);
        assert_eq!(summary(&r), None);
    }
}

//! Runs whose estimator diverged, counted per cell and estimator (issue 11:
//! never silently averaged or dropped). [`crate::pipeline::run_once`] stops
//! an estimator whose state goes non-finite and gives it all-NaN metrics
//! ([`crate::stream`]); the tables then exclude those runs from the means
//! and count them in `n_nan`, and [`diverged_csv`] names them.

use crate::engine::GridResult;
use crate::metrics::Metrics;
use crate::table::csv_line;

/// A stopped estimator's metrics: every value NaN, the GNSS RMSE too (which
/// is finite for every estimator that ran to the end of a valid scenario).
pub fn is_diverged(m: &Metrics) -> bool {
    m.iter().all(|(_, v)| v.is_nan())
}

/// `n_diverged` per (cell, estimator) with at least one diverged run:
/// `params…, estimator, n_runs, n_diverged`, with a header row; `None` when
/// no run diverged. The second value is the total of diverged runs.
pub fn diverged_csv(result: &GridResult) -> Option<(String, usize)> {
    let mut text = String::new();
    let mut total = 0;
    for cell in &result.cells {
        let Some(first) = cell.runs.first() else {
            continue;
        };
        for (e, (name, _)) in first.per_estimator.iter().enumerate() {
            let n = cell
                .runs
                .iter()
                .filter(|r| {
                    // A failed run (--keep-going) is counted in n_failed, not here.
                    !r.failed(name) && r.per_estimator.get(e).is_some_and(|(_, m)| is_diverged(m))
                })
                .count();
            if n == 0 {
                continue;
            }
            if text.is_empty() {
                text = csv_line(
                    cell.params
                        .iter()
                        .map(|(k, _)| k.clone())
                        .chain(["estimator", "n_runs", "n_diverged"].map(String::from)),
                );
            }
            total += n;
            text.push_str(&csv_line(
                cell.params.iter().map(|(_, v)| v.clone()).chain([
                    name.clone(),
                    cell.runs.len().to_string(),
                    n.to_string(),
                ]),
            ));
        }
    }
    (total > 0).then_some((text, total))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::CellResult;
    use crate::metrics::RunResult;

    #[test]
    fn counts_all_nan_runs_per_cell_and_estimator() {
        let mut ok = Metrics::nan();
        ok.pos_rmse_m = 1.0;
        let run = |a: Metrics, b: Metrics| RunResult {
            gnss_rmse_m: 2.0,
            per_estimator: vec![("cascade".into(), a), ("ins-ekf".into(), b)],
            failures: Vec::new(),
        };
        let result = GridResult {
            runs: 3,
            seed0: 1,
            cells_total: 1,
            cells: vec![CellResult {
                index: 0,
                params: vec![("gnss.rate_hz".into(), "2".into())],
                runs: vec![
                    run(ok, Metrics::nan()),
                    run(ok, ok),
                    run(ok, Metrics::nan()),
                ],
            }],
            cells_loaded: 0,
            interrupted: false,
        };
        let (csv, total) = diverged_csv(&result).expect("two diverged runs");
        assert_eq!(total, 2);
        assert_eq!(
            csv,
            "gnss.rate_hz,estimator,n_runs,n_diverged\n2,ins-ekf,3,2\n"
        );
        assert!(!is_diverged(&ok));
    }
}

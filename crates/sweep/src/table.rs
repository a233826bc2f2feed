//! Sweep tables: a long-format `table.csv`, a readable `table.md` pivot and
//! paired differences against a reference estimator (`paired.csv`).
//!
//! Floats in CSV are written in Rust's shortest round-trip form (plain
//! decimal for 1e-5 ≤ |x| < 1e16, scientific otherwise; `NaN`, `inf`,
//! `-inf`), so the text is a deterministic function of the bits: equal
//! tables mean equal results.

use std::path::Path;
use vdbench_types::portable;

use crate::engine::GridResult;
use crate::metrics::{metric_index, METRIC_NAMES};
use crate::stats::{paired_difference, Summary};

/// What goes into the table.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TableOptions {
    /// Metric names to include, in column order; empty = all of
    /// [`METRIC_NAMES`].
    pub metrics: Vec<String>,
    /// Estimator against which every other one is compared per seed
    /// (`estimator − reference`); `None` = no paired rows.
    pub reference: Option<String>,
}

/// One row of the long table: one metric of one estimator in one cell.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Cell index in the grid.
    pub cell: usize,
    /// The cell's parameter values, in [`Table::param_names`] order.
    pub params: Vec<String>,
    /// Estimator name.
    pub estimator: String,
    /// Metric name.
    pub metric: &'static str,
    /// Aggregate over the cell's runs.
    pub summary: Summary,
    /// Runs in which the estimator failed (`--keep-going`; issue 13): left
    /// out of `summary` (their values are NaN, so they are in `n_nan`).
    pub n_failed: usize,
}

/// One paired-difference row: `estimator − reference` per seed, aggregated.
#[derive(Debug, Clone, PartialEq)]
pub struct PairedRow {
    /// Cell index in the grid.
    pub cell: usize,
    /// The cell's parameter values.
    pub params: Vec<String>,
    /// The compared estimator.
    pub estimator: String,
    /// The reference estimator.
    pub reference: String,
    /// Metric name.
    pub metric: &'static str,
    /// Aggregate of the per-seed differences.
    pub summary: Summary,
    /// Seeds at which either estimator failed (`--keep-going`): no pair.
    pub n_failed: usize,
}

/// The aggregated results of a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Axis paths (parameter column names).
    pub param_names: Vec<String>,
    /// Selected metric names, in column order.
    pub metrics: Vec<&'static str>,
    /// Rows in cell, estimator, metric order.
    pub rows: Vec<Row>,
    /// Paired rows (empty without a reference).
    pub paired: Vec<PairedRow>,
    /// The reference estimator of `paired`.
    pub reference: Option<String>,
    /// Cells in the grid (more than the cells in `rows` after an interruption).
    pub cells_total: usize,
    /// Cells present in `rows`.
    pub cells_complete: usize,
}

/// Why a table could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TableError {
    /// A selected metric does not exist.
    #[error("unknown metric {name:?}; allowed: {}", METRIC_NAMES.join(", "))]
    UnknownMetric {
        /// The name given.
        name: String,
    },
    /// The reference estimator is not in a cell.
    #[error("reference estimator {name:?} is not in cell {cell}; present: {}", available.join(", "))]
    UnknownReference {
        /// The name given.
        name: String,
        /// Cell index.
        cell: usize,
        /// Estimators present in that cell.
        available: Vec<String>,
    },
    /// Cells of one grid must share their axis paths.
    #[error("cell {cell} has axes {found:?}, cell 0 has {expected:?}")]
    ParamMismatch {
        /// Cell index.
        cell: usize,
        /// Axis paths of the first cell.
        expected: Vec<String>,
        /// Axis paths of this cell.
        found: Vec<String>,
    },
    /// Runs of one cell must report the same estimators in the same order.
    #[error("cell {cell}, run {run} reports estimators {found:?}, run 0 {expected:?}")]
    EstimatorMismatch {
        /// Cell index.
        cell: usize,
        /// Run index.
        run: usize,
        /// Estimators of run 0.
        expected: Vec<String>,
        /// Estimators of this run.
        found: Vec<String>,
    },
}

/// Builds the table of `result`'s complete cells.
pub fn build_table(result: &GridResult, opts: &TableOptions) -> Result<Table, TableError> {
    let metrics: Vec<&'static str> = if opts.metrics.is_empty() {
        METRIC_NAMES.to_vec()
    } else {
        opts.metrics
            .iter()
            .map(|m| {
                metric_index(m)
                    .map(|i| METRIC_NAMES[i])
                    .ok_or_else(|| TableError::UnknownMetric { name: m.clone() })
            })
            .collect::<Result<_, _>>()?
    };
    let param_names: Vec<String> = result
        .cells
        .first()
        .map(|c| c.params.iter().map(|(k, _)| k.clone()).collect())
        .unwrap_or_default();
    let mut rows = Vec::new();
    let mut paired = Vec::new();
    for cell in &result.cells {
        let names: Vec<String> = cell.params.iter().map(|(k, _)| k.clone()).collect();
        if names != param_names {
            return Err(TableError::ParamMismatch {
                cell: cell.index,
                expected: param_names,
                found: names,
            });
        }
        let values: Vec<String> = cell.params.iter().map(|(_, v)| v.clone()).collect();
        let estimators: Vec<String> = cell
            .runs
            .first()
            .map(|r| r.per_estimator.iter().map(|(n, _)| n.clone()).collect())
            .unwrap_or_default();
        for (run, r) in cell.runs.iter().enumerate() {
            let found: Vec<String> = r.per_estimator.iter().map(|(n, _)| n.clone()).collect();
            if found != estimators {
                return Err(TableError::EstimatorMismatch {
                    cell: cell.index,
                    run,
                    expected: estimators,
                    found,
                });
            }
        }
        // series[e][m] = the metric over the runs, in seed order.
        let series = |e: usize, metric: &str| -> Vec<f64> {
            cell.runs
                .iter()
                .map(|r| r.per_estimator[e].1.get(metric).unwrap_or(f64::NAN))
                .collect()
        };
        for (e, est) in estimators.iter().enumerate() {
            let n_failed = crate::engine::n_failed(cell, est);
            for &metric in &metrics {
                rows.push(Row {
                    cell: cell.index,
                    params: values.clone(),
                    estimator: est.clone(),
                    metric,
                    summary: Summary::from_slice(&series(e, metric)),
                    n_failed,
                });
            }
        }
        if let Some(reference) = &opts.reference {
            let r = estimators
                .iter()
                .position(|n| n == reference)
                .ok_or_else(|| TableError::UnknownReference {
                    name: reference.clone(),
                    cell: cell.index,
                    available: estimators.clone(),
                })?;
            for (e, est) in estimators.iter().enumerate().filter(|&(e, _)| e != r) {
                let n_failed = cell
                    .runs
                    .iter()
                    .filter(|run| run.failed(est) || run.failed(reference))
                    .count();
                for &metric in &metrics {
                    // Same runs on both sides, so the lengths always agree.
                    let a = series(e, metric);
                    let b = series(r, metric);
                    if let Ok(summary) = paired_difference(&a, &b) {
                        paired.push(PairedRow {
                            cell: cell.index,
                            params: values.clone(),
                            estimator: est.clone(),
                            reference: reference.clone(),
                            metric,
                            summary,
                            n_failed,
                        });
                    }
                }
            }
        }
    }
    Ok(Table {
        param_names,
        metrics,
        rows,
        paired,
        reference: opts.reference.clone(),
        cells_total: result.cells_total,
        cells_complete: result.cells.len(),
    })
}

/// A float in its shortest round-trip form (see the module docs).
pub fn format_f64(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else if x == 0.0 || (1e-5..1e16).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// A float with 4 significant digits, for the Markdown table.
fn format_sig4(x: f64) -> String {
    if !x.is_finite() {
        return format_f64(x);
    }
    if x == 0.0 {
        return "0".into();
    }
    let exp = portable::log10(x.abs()).floor() as i32;
    if (-3..6).contains(&exp) {
        format!("{:.*}", (3 - exp).max(0) as usize, x)
    } else {
        format!("{x:.3e}")
    }
}

/// One CSV field, quoted when it holds a comma, quote or line break (RFC 4180).
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn summary_fields(s: &Summary, n_failed: usize) -> [String; 8] {
    [
        format_f64(s.mean),
        format_f64(s.std),
        format_f64(s.median),
        format_f64(s.ci_low),
        format_f64(s.ci_high),
        s.n.to_string(),
        s.n_nan.to_string(),
        n_failed.to_string(),
    ]
}

/// The statistics columns of every long table. `n_failed` is always there
/// (0 without `--keep-going`), so tools read one layout; `n + n_nan` is the
/// run count and `n_failed ≤ n_nan` of those runs had a failed estimator.
const SUMMARY_HEADER: [&str; 8] = [
    "mean", "std", "median", "ci_low", "ci_high", "n", "n_nan", "n_failed",
];

/// One CSV line (quoted where a field needs it), with its line end.
pub fn csv_line(fields: impl IntoIterator<Item = String>) -> String {
    let mut line = fields
        .into_iter()
        .map(|f| csv_field(&f))
        .collect::<Vec<_>>()
        .join(",");
    line.push('\n');
    line
}

/// The cell of a Markdown pivot: `mean [ci_low, ci_high]`, plus `(n=k)` when
/// some runs gave NaN.
/// The keys (parameters, estimator, n_failed if `failed`) and the metric
/// cells of the Markdown pivot, one row per `group` rows (a cell ×
/// estimator's metrics); `view` reads a row's parameters, estimator,
/// failures and summary ([`Row`] and [`PairedRow`] alike).
fn pivot_rows<R>(
    rows: &[R],
    group: usize,
    failed: bool,
    view: impl Fn(&R) -> (&Vec<String>, &String, usize, &Summary),
) -> Vec<(Vec<String>, Vec<String>)> {
    rows.chunks(group)
        .map(|chunk| {
            let (params, estimator, n_failed, _) = view(&chunk[0]);
            let mut keys = params.clone();
            keys.push(estimator.clone());
            if failed {
                keys.push(n_failed.to_string());
            }
            (keys, chunk.iter().map(|r| md_cell(view(r).3)).collect())
        })
        .collect()
}

fn md_cell(s: &Summary) -> String {
    let mut text = format!(
        "{} [{}, {}]",
        format_sig4(s.mean),
        format_sig4(s.ci_low),
        format_sig4(s.ci_high)
    );
    if s.n_nan > 0 {
        text.push_str(&format!(" (n={})", s.n));
    }
    text
}

fn md_escape(s: &str) -> String {
    s.replace('|', "\\|")
}

impl Table {
    /// Long format: `params…, estimator, metric, mean, std, median, ci_low,
    /// ci_high, n, n_nan, n_failed`, with a header row.
    pub fn to_csv(&self) -> String {
        let mut out = csv_line(
            self.param_names
                .iter()
                .cloned()
                .chain(["estimator".into(), "metric".into()])
                .chain(SUMMARY_HEADER.map(String::from)),
        );
        for r in &self.rows {
            out.push_str(&csv_line(
                r.params
                    .iter()
                    .cloned()
                    .chain([r.estimator.clone(), r.metric.to_string()])
                    .chain(summary_fields(&r.summary, r.n_failed)),
            ));
        }
        out
    }

    /// Paired differences: `params…, estimator, reference, metric, mean, std,
    /// median, ci_low, ci_high, n, n_nan, n_failed` (statistics of estimator −
    /// reference; `n_failed`: seeds where either failed).
    pub fn paired_to_csv(&self) -> String {
        let mut out = csv_line(
            self.param_names
                .iter()
                .cloned()
                .chain(["estimator".into(), "reference".into(), "metric".into()])
                .chain(SUMMARY_HEADER.map(String::from)),
        );
        for r in &self.paired {
            out.push_str(&csv_line(
                r.params
                    .iter()
                    .cloned()
                    .chain([
                        r.estimator.clone(),
                        r.reference.clone(),
                        r.metric.to_string(),
                    ])
                    .chain(summary_fields(&r.summary, r.n_failed)),
            ));
        }
        out
    }

    /// A pivot with one row per cell × estimator and one column per metric
    /// (`mean [95 % CI]`), then the paired differences in the same layout.
    pub fn to_markdown(&self) -> String {
        let mut out = String::from("# Sweep results\n\n");
        out.push_str("Each entry: mean [95 % CI of the mean, Student t] over the runs.\n");
        if self.cells_complete < self.cells_total {
            out.push_str(&format!(
                "\n**Interrupted:** {} of {} cells complete.\n",
                self.cells_complete, self.cells_total
            ));
        }
        out.push('\n');
        let pivot = |out: &mut String, lead: &[&str], rows: Vec<(Vec<String>, Vec<String>)>| {
            let header: Vec<String> = self
                .param_names
                .iter()
                .map(|p| md_escape(p))
                .chain(lead.iter().map(|s| s.to_string()))
                .chain(self.metrics.iter().map(|m| m.to_string()))
                .collect();
            out.push_str(&format!("| {} |\n", header.join(" | ")));
            out.push_str(&format!("|{}\n", "---|".repeat(header.len())));
            for (keys, cells) in rows {
                let all: Vec<String> = keys.iter().map(|k| md_escape(k)).chain(cells).collect();
                out.push_str(&format!("| {} |\n", all.join(" | ")));
            }
        };
        // Rows come grouped by (cell, estimator) with the metrics in order.
        let group = self.metrics.len().max(1);
        // An n_failed column only when some run failed (--keep-going): the
        // CSV always has it, the page for people only when it says something.
        let failed = self.rows.iter().any(|r| r.n_failed > 0);
        let lead: &[&str] = if failed {
            &["estimator", "n_failed"]
        } else {
            &["estimator"]
        };
        let main = pivot_rows(&self.rows, group, failed, |r| {
            (&r.params, &r.estimator, r.n_failed, &r.summary)
        });
        pivot(&mut out, lead, main);
        out.push_str(&self.unequal_coverage_note());
        if let Some(reference) = &self.reference {
            out.push_str(&format!(
                "\n## Paired differences (estimator − {reference}, same seeds)\n\n"
            ));
            let paired = pivot_rows(&self.paired, group, failed, |r| {
                (&r.params, &r.estimator, r.n_failed, &r.summary)
            });
            pivot(&mut out, lead, paired);
        }
        out
    }

    /// The note under the Markdown pivot for cells whose estimators'
    /// mean `coverage` differs (issue 26): their other metrics are over
    /// different shares of the span, so the comparison is not like for
    /// like. Empty when all are equal (or coverage is not tabulated).
    fn unequal_coverage_note(&self) -> String {
        // Per cell: its index, its parameters, (estimator, mean coverage).
        type CellCoverage<'a> = (usize, &'a [String], Vec<(&'a str, f64)>);
        let mut cells: Vec<CellCoverage> = Vec::new();
        for r in self.rows.iter().filter(|r| r.metric == "coverage") {
            match cells.last_mut() {
                Some((cell, _, v)) if *cell == r.cell => v.push((&r.estimator, r.summary.mean)),
                _ => cells.push((r.cell, &r.params, vec![(&r.estimator, r.summary.mean)])),
            }
        }
        let mut lines = Vec::new();
        for (_, params, v) in &cells {
            if v.windows(2).all(|w| w[0].1 == w[1].1) {
                continue;
            }
            let shares: Vec<String> = v
                .iter()
                .map(|(e, m)| format!("{e} {} %", crate::coverage::percent(*m)))
                .collect();
            let at: Vec<String> = self
                .param_names
                .iter()
                .zip(params.iter())
                .map(|(k, val)| format!("{k} = {val}"))
                .collect();
            lines.push(format!("* {}: {}", at.join(", "), shares.join(", ")));
        }
        if lines.is_empty() {
            return String::new();
        }
        format!(
            "\n**Coverage differs** (mean share of the scored span with estimates): the \
             metrics of these estimators are over different samples, so compare them with \
             care.\n\n{}\n",
            lines.join("\n")
        )
    }

    /// Writes `table.csv`, `table.md` and, with a reference, `paired.csv`
    /// into `dir` (created if missing), each atomically.
    pub fn write_dir(&self, dir: &Path) -> std::io::Result<()> {
        std::fs::create_dir_all(dir)?;
        write_atomic(&dir.join("table.csv"), self.to_csv().as_bytes())?;
        write_atomic(&dir.join("table.md"), self.to_markdown().as_bytes())?;
        if self.reference.is_some() {
            write_atomic(&dir.join("paired.csv"), self.paired_to_csv().as_bytes())?;
        }
        Ok(())
    }
}

pub use vdbench_atomicfile::write_atomic;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::CellResult;
    use crate::metrics::{Metrics, RunResult};

    fn run(a: f64, b: f64) -> RunResult {
        let mut ma = Metrics::nan();
        ma.pos_rmse_m = a;
        ma.gnss_rmse_m = 3.0;
        let mut mb = Metrics::nan();
        mb.pos_rmse_m = b;
        mb.gnss_rmse_m = 3.0;
        RunResult {
            gnss_rmse_m: 3.0,
            per_estimator: vec![("cascade".into(), ma), ("ins-ekf".into(), mb)],
            failures: Vec::new(),
        }
    }

    fn grid() -> GridResult {
        GridResult {
            runs: 4,
            seed0: 1,
            cells_total: 1,
            cells: vec![CellResult {
                index: 0,
                params: vec![("gnss.rate_hz".into(), "1, 2".into())],
                runs: vec![run(1.0, 0.5), run(2.0, 1.0), run(3.0, 1.0), run(4.0, 1.5)],
            }],
            cells_loaded: 0,
            interrupted: false,
        }
    }

    #[test]
    fn formats_are_deterministic_and_round_trip() {
        assert_eq!(format_f64(0.1 + 0.2), "0.30000000000000004");
        assert_eq!(format_f64(2.5), "2.5");
        assert_eq!(format_f64(1e-7), "1e-7");
        assert_eq!(format_f64(1e20), "1e20");
        assert_eq!(format_f64(f64::NAN), "NaN");
        assert_eq!(format_f64(0.0), "0");
        for x in [0.1 + 0.2, 1e-7, 123456.789, -3.25e-12] {
            assert_eq!(format_f64(x).parse::<f64>().ok(), Some(x));
        }
        assert_eq!(format_sig4(2.054260), "2.054");
        assert_eq!(format_sig4(0.0123456), "0.01235");
        assert_eq!(format_sig4(12345.6), "12346");
        assert_eq!(format_sig4(1e-7), "1.000e-7");
    }

    #[test]
    fn long_csv_by_hand() {
        let opts = TableOptions {
            metrics: vec!["pos_rmse_m".into(), "gnss_rmse_m".into()],
            reference: Some("ins-ekf".into()),
        };
        let t = build_table(&grid(), &opts).expect("valid options");
        let csv = t.to_csv();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(
            lines[0],
            "gnss.rate_hz,estimator,metric,mean,std,median,ci_low,ci_high,n,n_nan,n_failed"
        );
        // cascade pos: [1, 2, 3, 4] → mean 2.5, CI 2.5 ± 2.0543 (see stats tests).
        assert!(
            lines[1].starts_with("\"1, 2\",cascade,pos_rmse_m,2.5,1.29099444873580"),
            "{}",
            lines[1]
        );
        assert!(lines[1].ends_with(",4,0,0"));
        // gnss constant 3 → std 0, CI [3, 3].
        assert_eq!(lines[2], "\"1, 2\",cascade,gnss_rmse_m,3,0,3,3,3,4,0,0");
        assert_eq!(lines.len(), 5);
        // Paired: cascade − ins-ekf = [0.5, 1, 2, 2.5] → mean 1.5.
        let paired = t.paired_to_csv();
        let p: Vec<&str> = paired.lines().collect();
        assert!(
            p[1].starts_with("\"1, 2\",cascade,ins-ekf,pos_rmse_m,1.5,"),
            "{}",
            p[1]
        );
        assert_eq!(p.len(), 3);
        let md = t.to_markdown();
        assert!(
            md.contains("| gnss.rate_hz | estimator | pos_rmse_m | gnss_rmse_m |"),
            "{md}"
        );
        assert!(
            md.contains("| 1, 2 | cascade | 2.500 [0.4457, 4.554] | 3.000 [3.000, 3.000] |"),
            "{md}"
        );
        assert!(md.contains("## Paired differences (estimator − ins-ekf"));
    }

    /// Issue 13: a failed run (--keep-going) has NaN metrics, so it is left
    /// out of the mean, CI and pairs, and it is counted in n_failed.
    #[test]
    fn failed_runs_are_left_out_and_counted() {
        let mut g = grid();
        let r = &mut g.cells[0].runs[3];
        r.per_estimator[0].1 = Metrics::nan();
        r.failures.push(crate::metrics::RunFailure {
            estimator: "cascade".into(),
            message: "exit 3".into(),
        });
        let opts = TableOptions {
            metrics: vec!["pos_rmse_m".into()],
            reference: Some("ins-ekf".into()),
        };
        let t = build_table(&g, &opts).expect("valid options");
        let csv = t.to_csv();
        let lines: Vec<&str> = csv.lines().collect();
        // cascade pos over the runs that did not fail: [1, 2, 3] → mean 2.
        assert!(
            lines[1].starts_with("\"1, 2\",cascade,pos_rmse_m,2,1,2,"),
            "{}",
            lines[1]
        );
        assert!(lines[1].ends_with(",3,1,1"), "{}", lines[1]);
        assert!(lines[2].ends_with(",4,0,0"), "{}", lines[2]);
        // Pairs: [0.5, 1, 2] → mean 7/6; the failed seed is no pair.
        let paired = t.paired_to_csv();
        let p: Vec<&str> = paired.lines().collect();
        let mean: f64 = p[1].split(',').nth(5).unwrap_or("").parse().unwrap_or(0.0);
        assert!((mean - 3.5 / 3.0).abs() < 1e-15, "{}", p[1]);
        assert!(p[1].ends_with(",3,1,1"), "{}", p[1]);
        let md = t.to_markdown();
        assert!(
            md.contains("| gnss.rate_hz | estimator | n_failed | pos_rmse_m |"),
            "{md}"
        );
        assert!(md.contains("| 1, 2 | cascade | 1 | 2.000 ["), "{md}");
        assert!(md.contains("| 1, 2 | ins-ekf | 0 | "), "{md}");
    }

    #[test]
    fn unknown_names_are_errors() {
        let opts = TableOptions {
            metrics: vec!["pos_rmse".into()],
            reference: None,
        };
        assert_eq!(
            build_table(&grid(), &opts),
            Err(TableError::UnknownMetric {
                name: "pos_rmse".into()
            })
        );
        let opts = TableOptions {
            metrics: vec![],
            reference: Some("naive-ca".into()),
        };
        assert!(matches!(
            build_table(&grid(), &opts),
            Err(TableError::UnknownReference { cell: 0, .. })
        ));
    }
}

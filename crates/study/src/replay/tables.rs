//! The replay's Monte Carlo aggregate and its plain-text tables.

use std::fmt::Write as _;

use vdbench_sweep::metrics::{Metrics, RunResult, METRIC_COUNT, METRIC_NAMES};
use vdbench_sweep::stats::{paired_difference, Summary};

/// Mean, CI, … of every metric of every estimator over the seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct MonteCarlo {
    /// The seeds, in order.
    pub seeds: Vec<u64>,
    /// Raw GNSS RMSE over the seeds.
    pub gnss_rmse_m: Summary,
    /// `(estimator, one summary per metric in METRIC_NAMES order)`.
    pub per_estimator: Vec<(String, [Summary; METRIC_COUNT])>,
    /// Per-seed values `(estimator, [metric][seed])`, for paired comparisons.
    pub values: Vec<(String, Vec<Vec<f64>>)>,
}

impl MonteCarlo {
    /// Aggregates per-seed results (same estimators in the same order).
    pub fn from_runs(seeds: Vec<u64>, runs: &[RunResult]) -> Self {
        let gnss: Vec<f64> = runs.iter().map(|r| r.gnss_rmse_m).collect();
        let names: Vec<String> = runs
            .first()
            .map(|r| r.per_estimator.iter().map(|(n, _)| n.clone()).collect())
            .unwrap_or_default();
        let mut per_estimator = Vec::with_capacity(names.len());
        let mut values = Vec::with_capacity(names.len());
        for (i, name) in names.iter().enumerate() {
            let cols: Vec<Vec<f64>> = (0..METRIC_COUNT)
                .map(|m| {
                    runs.iter()
                        .map(|r| r.per_estimator[i].1.values()[m])
                        .collect()
                })
                .collect();
            let sums: [Summary; METRIC_COUNT] =
                std::array::from_fn(|m| Summary::from_slice(&cols[m]));
            per_estimator.push((name.clone(), sums));
            values.push((name.clone(), cols));
        }
        Self {
            seeds,
            gnss_rmse_m: Summary::from_slice(&gnss),
            per_estimator,
            values,
        }
    }

    /// The summary of `metric` for `estimator`.
    pub fn get(&self, estimator: &str, metric: &str) -> Option<Summary> {
        let m = METRIC_NAMES.iter().position(|&n| n == metric)?;
        self.per_estimator
            .iter()
            .find(|(n, _)| n == estimator)
            .map(|(_, s)| s[m])
    }

    /// Paired difference `a − b` of `metric` over the same seeds.
    pub fn paired(&self, a: &str, b: &str, metric: &str) -> Option<Summary> {
        let m = METRIC_NAMES.iter().position(|&n| n == metric)?;
        let col = |name: &str| {
            self.values
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, v)| &v[m])
        };
        paired_difference(col(a)?, col(b)?).ok()
    }

    /// `summary.json`: `{"seeds": [...], "gnss_rmse_m": {...}, "estimators":
    /// {name: {metric: {mean, std, median, ci_low, ci_high, n, n_nan}}}}`,
    /// NaN → null.
    pub fn to_json(&self, log: &str) -> String {
        let num = |v: f64| {
            if v.is_finite() {
                serde_json::json!(v)
            } else {
                serde_json::Value::Null
            }
        };
        let summary = |s: &Summary| {
            serde_json::json!({
                "mean": num(s.mean), "std": num(s.std), "median": num(s.median),
                "ci_low": num(s.ci_low), "ci_high": num(s.ci_high),
                "n": s.n, "n_nan": s.n_nan,
            })
        };
        let mut est = serde_json::Map::new();
        for (name, sums) in &self.per_estimator {
            let mut m = serde_json::Map::new();
            for (metric, s) in METRIC_NAMES.iter().zip(sums) {
                m.insert((*metric).to_string(), summary(s));
            }
            est.insert(name.clone(), serde_json::Value::Object(m));
        }
        let v = serde_json::json!({
            "log": log,
            "seeds": self.seeds,
            "gnss_rmse_m": summary(&self.gnss_rmse_m),
            "estimators": serde_json::Value::Object(est),
        });
        let mut text = serde_json::to_string_pretty(&v).unwrap_or_default();
        text.push('\n');
        text
    }
}

/// The metrics the tables show, with their column titles.
pub(crate) const TABLE_COLUMNS: [(&str, &str); 9] = [
    ("pos_rmse_m", "pos m"),
    ("dr_rmse_m", "DR m"),
    ("vel_rmse_mps", "vel m/s"),
    ("vel_u_rmse_mps", "u m/s"),
    ("vel_v_rmse_mps", "v m/s"),
    ("heading_rmse_deg", "ψ °"),
    ("yaw_rate_rmse_dps", "r °/s"),
    ("nees_pos", "NEES pos"),
    ("nees_vel", "NEES vel"),
];

pub(crate) fn fmt3(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3}")
    } else {
        "-".to_string()
    }
}

/// `mean [low, high]` with 3 decimals (`-` for NaN; no interval for n < 2).
pub fn fmt_ci(s: &Summary) -> String {
    if !s.mean.is_finite() {
        return "-".into();
    }
    if s.ci_low.is_finite() && s.ci_high.is_finite() {
        format!("{:.3} [{:.3}, {:.3}]", s.mean, s.ci_low, s.ci_high)
    } else {
        format!("{:.3}", s.mean)
    }
}

/// The single-seed metrics table (plain text).
pub fn metrics_table(per_estimator: &[(String, Metrics)]) -> String {
    let w = per_estimator
        .iter()
        .map(|(n, _)| n.chars().count())
        .max()
        .unwrap_or(0)
        .max(9);
    let mut s = format!("{:<w$}", "estimator");
    // Coverage first: the other columns are over that share of the span.
    let _ = write!(s, " {:>9}", "cover %");
    for (_, title) in TABLE_COLUMNS {
        let _ = write!(s, " {title:>9}");
    }
    s.push('\n');
    for (name, m) in per_estimator {
        let _ = write!(s, "{name:<w$}");
        let _ = write!(s, " {:>9}", vdbench_sweep::coverage::percent(m.coverage));
        for (metric, _) in TABLE_COLUMNS {
            let _ = write!(s, " {:>9}", fmt3(m.get(metric).unwrap_or(f64::NAN)));
        }
        s.push('\n');
    }
    s
}

/// The Monte Carlo table (plain text): mean [95 % CI] per estimator and metric.
pub fn summary_table(mc: &MonteCarlo) -> String {
    let w = mc
        .per_estimator
        .iter()
        .map(|(n, _)| n.chars().count())
        .max()
        .unwrap_or(0)
        .max(9);
    let mut s = String::new();
    for (metric, title) in TABLE_COLUMNS {
        let _ = writeln!(
            s,
            "{title} ({metric}), mean [95 % CI] over {} seeds:",
            mc.seeds.len()
        );
        for (name, sums) in &mc.per_estimator {
            let m = METRIC_NAMES.iter().position(|&n| n == metric).unwrap_or(0);
            let _ = writeln!(s, "  {name:<w$} {}", fmt_ci(&sums[m]));
        }
    }
    let _ = writeln!(s, "raw GNSS RMSE: {} m", fmt_ci(&mc.gnss_rmse_m));
    s
}

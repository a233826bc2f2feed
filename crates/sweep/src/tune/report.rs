//! The Markdown report of `vdbench tune` (issue 17): the tuned values per
//! fold, training and held-out scores with CIs, the pooled held-out change
//! from the defaults, and the values tuned on all data.

use std::fmt::Write as _;

use super::TuneReport;
use crate::stats::Summary;

/// Mean [95 % CI] with three significant digits.
pub fn ci(s: &Summary) -> String {
    format!("{:.4} [{:.4}, {:.4}]", s.mean, s.ci_low, s.ci_high)
}

fn values_text(names: &[String], values: &[f64]) -> String {
    names
        .iter()
        .zip(values)
        .map(|(n, v)| format!("`{n}` = {v:.3e}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// What the report says of how it was run (the command's settings).
#[derive(Debug, Clone)]
pub struct ReportHeader<'a> {
    /// The tuned estimator's name.
    pub estimator: &'a str,
    /// The objective as written.
    pub objective: &'a str,
    /// The group names (scenarios, drives, time blocks), in fold order.
    pub group_names: Vec<&'a str>,
    /// Runs per group.
    pub runs: usize,
    /// The first seed.
    pub seed: u64,
    /// The fold plan as written.
    pub folds: &'a str,
    /// The most coordinate-search passes.
    pub passes: usize,
}

/// The Markdown report of a tuning run.
pub fn report_markdown(h: &ReportHeader<'_>, r: &TuneReport) -> String {
    let mut s = String::new();
    let names = &h.group_names;
    let _ = writeln!(s, "## vdbench tune: `{}`\n", h.estimator);
    let _ = writeln!(
        s,
        "Objective per run: `{}` (lower is better); groups: {}; runs {} per group (seeds {}..{}); folds: `{}`; \
         coordinate search, at most {} passes.\n",
        h.objective,
        names.join(", "),
        h.runs,
        h.seed,
        h.seed + h.runs as u64 - 1,
        h.folds,
        h.passes
    );
    let _ = writeln!(s, "Defaults: {}\n", values_text(&r.names, &r.defaults));
    let _ = writeln!(
        s,
        "| held out | tuned values | training (tuned) | held-out (tuned) | held-out (defaults) | held-out change |\n|---|---|---|---|---|---|"
    );
    for f in &r.folds {
        let held = match (f.fold.group, f.fold.seed_fold) {
            (Some(g), Some(k)) => format!("{}, seed fold {k}", names[g]),
            (Some(g), None) => names[g].to_string(),
            (None, Some(k)) => format!("seed fold {k}"),
            (None, None) => "—".into(),
        };
        let _ = writeln!(
            s,
            "| {held} | {} | {} | {} | {} | {} |",
            values_text(&r.names, &f.tuned),
            ci(&f.train),
            ci(&f.held_out_tuned),
            ci(&f.held_out_default),
            ci(&f.held_out_change)
        );
    }
    let _ = writeln!(
        s,
        "\n**Held out, pooled over folds** (every run once, n = {}): tuned {}, defaults {}, \
         change {} ({:+.1} %).\n",
        r.held_out_tuned.n,
        ci(&r.held_out_tuned),
        ci(&r.held_out_default),
        ci(&r.held_out_change),
        100.0 * r.held_out_change.mean / r.held_out_default.mean
    );
    let _ = writeln!(
        s,
        "**Tuned on all data** ({} passes): {}; training objective {} (defaults {}).\n",
        r.final_passes,
        values_text(&r.names, &r.final_values),
        ci(&r.final_train),
        ci(&r.default_all)
    );
    let _ = writeln!(
        s,
        "Evaluations: {} computed, {} loaded from the store.",
        r.evals_computed, r.evals_loaded
    );
    s
}

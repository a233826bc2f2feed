//! The tables, Markdown report and plots of a finished sweep (`vdbench
//! sweep`, `vdbench sweep merge`, the sweep step of `vdbench reproduce`):
//! `table.csv`, the paired tables (`paired.csv`, `axis_paired.csv`,
//! `steps_paired.csv`), `bound.csv` (the `ins-ekf` model steady state of
//! each cell), `crb.csv` (the true floor), `table.md`, `meta.json` and one
//! plot per metric ([`plot`]). Fed a [`SweepLayout`]: the plain view of a
//! loaded sweep file (the binary makes it from `vdbench_config`'s plan).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde_json::json;
use vdbench_estimator::SensorNoise;
use vdbench_sim::SimScenario;
use vdbench_sweep::plan::{PlanAxis, SweepPlan};
use vdbench_sweep::table::{format_f64, Row};
use vdbench_sweep::{
    build_table, paired_difference, write_atomic, GridResult, Table, TableOptions,
};

pub mod exec;
pub mod failed;
pub mod plot;

/// One axis of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisLayout {
    /// Table column: the config path, or the `name` of a linked axis.
    pub column: String,
    /// Plot label.
    pub label: String,
    /// The value texts in table form.
    pub values: Vec<String>,
    /// The values as numbers when every one is a finite number.
    pub numeric: Option<Vec<f64>>,
    /// A numeric axis plotted on a log scale.
    pub log_scale: bool,
}

/// One cell of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct CellLayout<'a> {
    /// Index of this cell's value on each axis.
    pub coords: Vec<usize>,
    /// `(column, value text)` per axis.
    pub params: Vec<(String, String)>,
    /// What the estimators are told (the `ins-ekf` model steady state).
    pub noise: &'a SensorNoise,
    /// What the cell simulates (its floor).
    pub sim: &'a SimScenario,
    /// The metrics warm-up \[s\].
    pub warmup_s: f64,
}

/// What a sweep's report needs of the sweep file: the shared plan, seen
/// through plain axes and cells.
pub type SweepLayout<'a> = SweepPlan<AxisLayout, CellLayout<'a>>;

impl PlanAxis for AxisLayout {
    fn n_values(&self) -> usize {
        self.values.len()
    }
}

/// Builds every table and writes the output files; returns the Markdown.
///
/// `provenance` is meta.json's provenance block (the caller hashes the
/// inputs); `plots`: draw `<metric>.png` / `.svg`.
pub fn write_outputs(
    plan: &SweepLayout<'_>,
    result: &GridResult,
    dir: &Path,
    plots: bool,
    provenance: &serde_json::Value,
) -> Result<(String, Vec<PathBuf>)> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut files = Vec::new();
    let mut write = |name: &str, text: &str| -> Result<()> {
        let path = dir.join(name);
        write_atomic(&path, text.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        files.push(path);
        Ok(())
    };

    let table_for = |reference: Option<&String>| {
        build_table(
            result,
            &TableOptions {
                metrics: plan.metrics.clone(),
                reference: reference.cloned(),
            },
        )
    };
    let main = table_for(plan.references.first())?;
    write("table.csv", &main.to_csv())?;

    let mut md = markdown_header(plan);
    let main_md = main.to_markdown();
    let body = pivot_only(&main_md);
    if main.cells_complete < main.cells_total {
        md.push_str(&format!(
            "**Interrupted:** {} of {} cells complete.\n\n",
            main.cells_complete, main.cells_total
        ));
    }
    md.push_str(body);

    // Paired differences against each further reference.
    if plan.references.len() > 1 {
        let mut csv = main.paired_to_csv();
        for r in &plan.references[1..] {
            let t = table_for(Some(r))?;
            let extra = t.paired_to_csv();
            csv.push_str(extra.split_once('\n').map_or("", |(_, rest)| rest));
            let t_md = t.to_markdown();
            if let Some(i) = t_md.find("\n## Paired differences") {
                md.push_str(&t_md[i..]);
            }
        }
        write("paired.csv", &csv)?;
    } else if !plan.references.is_empty() {
        write("paired.csv", &main.paired_to_csv())?;
    }

    if let Some(t) = steps_paired_table(plan, result, &main) {
        write("steps_paired.csv", &t.to_csv())?;
    }
    if let Some(t) = axis_paired_table(plan, result, &main) {
        let a = &plan.axes[plan.paired_axis.unwrap_or(0)];
        write("axis_paired.csv", &t.to_csv())?;
        md.push_str(&format!(
            "\n## Differences along `{}` (cell − the cell with {} = {}, same seeds)\n\n",
            a.column, a.column, a.values[0]
        ));
        md.push_str(pivot_only(&t.to_markdown()));
    }

    // ins-ekf's own model in steady state for each cell (SPEC §4): a
    // reference, not a limit of the simulated motion (that is crb.csv).
    let (bounds, bound_csv) = bounds_of(plan, &main, &mut md);
    write("bound.csv", &bound_csv)?;
    // The true floor of each cell and every estimator's efficiency (issue 12).
    let floor_cells: Vec<vdbench_sweep::floor_report::FloorCell<'_>> = plan
        .cells
        .iter()
        .map(|c| vdbench_sweep::floor_report::FloorCell {
            params: &c.params,
            scenario: c.sim,
            warmup_s: c.warmup_s,
        })
        .collect();
    let (crb_csv, crb_md) = vdbench_sweep::floor_report::sweep_tables(&floor_cells, result)
        .context("computing the floor (CRB) of the sweep's cells")?;
    write("crb.csv", &crb_csv)?;
    md.push_str(&crb_md);
    write("table.md", &md)?;

    write("meta.json", &meta_json(plan, provenance))?;

    if plots && !plan.axes.is_empty() {
        for metric in &main.metrics {
            let base = dir.join(metric);
            let f = plot::plot_metric(plan, &main, metric, &bounds, &base)
                .with_context(|| format!("plotting {}", base.display()))?;
            files.push(f.png);
            files.push(f.svg);
        }
    }
    Ok((md, files))
}

/// The Markdown header of a sweep's report: its name, description, files,
/// cells, runs, seeds and estimators.
fn markdown_header(plan: &SweepLayout<'_>) -> String {
    let seeds = if plan.runs == 1 {
        format!("seed {}", plan.seed)
    } else {
        format!("seeds {}–{}", plan.seed, plan.seed + plan.runs as u64 - 1)
    };
    let mut md = format!("# Sweep `{}`\n\n", plan.name);
    if !plan.description.is_empty() {
        md.push_str(&format!("{}\n\n", plan.description));
    }
    md.push_str(&format!(
        "Sweep file `{}`, base scenario `{}`; {} cells × {} runs ({}, the same in every cell); \
         estimators {}.\nEach entry: mean [95 % CI of the mean, Student t] over the runs.\n\n",
        plan.file,
        plan.base.display(),
        plan.cells.len(),
        plan.runs,
        seeds,
        plan.estimators.join(", ")
    ));
    md
}

/// Per-seed differences `cell − baseline cell` along `plan.paired_axis`
/// (baseline: the axis's first value, every other axis equal), as a
/// [`Table`] with one row per non-baseline cell × estimator × metric.
pub fn axis_paired_table(
    plan: &SweepLayout<'_>,
    result: &GridResult,
    main: &Table,
) -> Option<Table> {
    paired_along(plan, result, main, false)
}

/// Per-seed differences between *consecutive* values of the paired axis,
/// `cell(k) − cell(k − 1)` (other axes equal): what a trend claim is judged
/// on (issue 12; `steps_paired.csv`).
pub fn steps_paired_table(
    plan: &SweepLayout<'_>,
    result: &GridResult,
    main: &Table,
) -> Option<Table> {
    paired_along(plan, result, main, true)
}

/// Per-seed differences along the paired axis against its first value, or
/// (`consecutive`) against the previous value.
fn paired_along(
    plan: &SweepLayout<'_>,
    result: &GridResult,
    main: &Table,
    consecutive: bool,
) -> Option<Table> {
    let a = plan.paired_axis?;
    if plan.axes[a].values.len() < 2 || result.cells.len() != plan.cells.len() {
        return None;
    }
    let mut rows = Vec::new();
    for (ci, cell) in plan.cells.iter().enumerate() {
        if cell.coords[a] == 0 {
            continue;
        }
        let mut base_coords = cell.coords.clone();
        base_coords[a] = if consecutive { cell.coords[a] - 1 } else { 0 };
        let bi = plan.cell_index(&base_coords);
        let (c, b) = (&result.cells[ci], &result.cells[bi]);
        let values: Vec<String> = cell.params.iter().map(|(_, v)| v.clone()).collect();
        let Some(first) = c.runs.first() else {
            continue;
        };
        for (e, (est, _)) in first.per_estimator.iter().enumerate() {
            for &metric in &main.metrics {
                let series = |cr: &vdbench_sweep::CellResult| -> Vec<f64> {
                    cr.runs
                        .iter()
                        .map(|r| {
                            r.per_estimator
                                .get(e)
                                .filter(|(n, _)| n == est)
                                .and_then(|(_, m)| m.get(metric))
                                .unwrap_or(f64::NAN)
                        })
                        .collect()
                };
                if let Ok(summary) = paired_difference(&series(c), &series(b)) {
                    // Seeds at which the estimator failed in either cell (--keep-going).
                    let n_failed = c
                        .runs
                        .iter()
                        .zip(&b.runs)
                        .filter(|(x, y)| x.failed(est) || y.failed(est))
                        .count();
                    rows.push(Row {
                        cell: ci,
                        params: values.clone(),
                        estimator: est.clone(),
                        metric,
                        summary,
                        n_failed,
                    });
                }
            }
        }
    }
    Some(Table {
        param_names: main.param_names.clone(),
        metrics: main.metrics.clone(),
        rows,
        paired: Vec::new(),
        reference: None,
        cells_total: main.cells_total,
        cells_complete: main.cells_complete,
    })
}

/// The Markdown pivot of a table without its "# Sweep results" heading.
fn pivot_only(md: &str) -> &str {
    md.find("\n| ").map_or(md, |i| &md[i + 1..])
}

/// The steady-state `ins-ekf` bound of every cell (SPEC §4): the values
/// (for the plots), bound.csv, and its Markdown table appended to `md`.
pub(crate) fn bounds_of(
    plan: &SweepLayout<'_>,
    main: &Table,
    md: &mut String,
) -> (Vec<[f64; 4]>, String) {
    let bounds: Vec<[f64; 4]> = plan
        .cells
        .iter()
        .map(
            |c| match vdbench_estimator::bound::steady_state_bound(c.noise) {
                Ok(b) => [
                    b.pos_rmse_m,
                    b.dr_pos_rmse_m,
                    b.vel_rmse_mps,
                    b.settling_time_s,
                ],
                Err(_) => [f64::NAN; 4],
            },
        )
        .collect();
    let mut bound_csv: String = main
        .param_names
        .iter()
        .map(|p| csv_field(p))
        .chain(
            [
                "pos_rmse_m",
                "dr_pos_rmse_m",
                "vel_rmse_mps",
                "settling_time_s",
            ]
            .map(String::from),
        )
        .collect::<Vec<_>>()
        .join(",");
    bound_csv.push('\n');
    md.push_str(
        "\n## `ins-ekf` model steady state (the best any estimator could do if the motion were \
         the white-acceleration process `ins-ekf` assumes; true white-noise σ, SPEC §4)\n\n",
    );
    let head: Vec<String> = main
        .param_names
        .iter()
        .cloned()
        .chain(["pos_rmse_m", "dr_rmse_m", "vel_rmse_mps", "settling_time_s"].map(String::from))
        .collect();
    md.push_str(&format!(
        "| {} |\n|{}\n",
        head.join(" | "),
        "---|".repeat(head.len())
    ));
    for (c, b) in plan.cells.iter().zip(&bounds) {
        let vals: Vec<String> = c.params.iter().map(|(_, v)| v.clone()).collect();
        let nums: Vec<String> = b.iter().map(|&x| format_f64(x)).collect();
        bound_csv.push_str(
            &vals
                .iter()
                .map(|v| csv_field(v))
                .chain(nums.iter().cloned())
                .collect::<Vec<_>>()
                .join(","),
        );
        bound_csv.push('\n');
        let short: Vec<String> = b.iter().map(|&x| format!("{x:.4}")).collect();
        md.push_str(&format!(
            "| {} |\n",
            vals.iter()
                .chain(&short)
                .cloned()
                .collect::<Vec<_>>()
                .join(" | ")
        ));
    }
    (bounds, bound_csv)
}

/// meta.json: what the sweep ran.
fn meta_json(plan: &SweepLayout<'_>, provenance: &serde_json::Value) -> String {
    let meta = json!({
        "name": plan.name,
        "description": plan.description,
        "file": plan.file,
        "base": plan.base.display().to_string(),
        "runs": plan.runs,
        "seed": plan.seed,
        "estimators": plan.estimators,
        "metrics": plan.metrics,
        "references": plan.references,
        "paired_axis": plan.paired_axis.map(|a| plan.axes[a].column.clone()),
        "plot_estimators": plan.plot_estimators,
        "axes": plan.axes.iter().map(|a| json!({
            "column": a.column, "label": a.label, "values": a.values,
        })).collect::<Vec<_>>(),
        "cells": plan.cells.len(),
        "provenance": provenance,
    });
    format!("{:#}\n", meta)
}

pub(crate) fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pivot_loses_only_its_heading() {
        let md = "# Sweep results\n\nEach entry: …\n\n| a | b |\n|---|---|\n| 1 | 2 |\n";
        assert_eq!(pivot_only(md), "| a | b |\n|---|---|\n| 1 | 2 |\n");
    }
}

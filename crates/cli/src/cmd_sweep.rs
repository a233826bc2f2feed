//! `vdbench sweep SWEEP.toml`: a Monte Carlo parameter sweep (SPEC §6–§7)
//! with tables, paired differences and one plot per metric.
//!
//! Files in the output directory (default `results/tables/<name>/`, the
//! committed tables that `results/CLAIMS.md` is generated from):
//!
//! * `table.csv` — long format, one row per cell × estimator × metric
//!   (mean, std, median, 95 % Student-t CI, n, n_nan, n_failed);
//! * `paired.csv` — per-seed differences `estimator − reference` for each
//!   `reference` of the sweep file;
//! * `axis_paired.csv` — per-seed differences `cell − baseline cell` along
//!   the paired axis (baseline = its first value, other axes equal): common
//!   random numbers make these far tighter than comparing two CIs;
//! * `steps_paired.csv` — per-seed differences between consecutive values of
//!   the paired axis, `cell(k) − cell(k − 1)`: trend claims are judged on
//!   these (with a Holm correction over the steps);
//! * `bound.csv` — the `ins-ekf` model steady state of each cell (SPEC §4):
//!   the best any estimator could do *if* the motion were the
//!   white-acceleration process `ins-ekf` assumes (a reference, not a limit);
//! * `crb.csv` — the true floor of each cell (causal Cramér–Rao bound of its
//!   deterministic unknowns, `vdbench_sim::floor`) with every estimator's
//!   efficiency floor² / MSE and the metrics below the floor;
//! * `table.md` — all of the above as Markdown (also printed on stdout);
//! * `meta.json` — the sweep's definition (file, base, runs, seeds, axes);
//! * `<metric>.png` / `.svg` — the metric against the last axis, 95 % CI
//!   bars, one line per estimator (and per value of the other axes), the
//!   `ins-ekf` model steady state as a reference for the position and
//!   velocity RMSEs.
//!
//! **Decision (resume store):** finished cells go to a store directory,
//! by default `results/runs/sweeps/<name>/` (scratch, not committed) or
//! `<out>/store/` when `--out` is given; `--store` chooses. Without
//! `--resume` the store's cell files are deleted first, so a stale cell
//! (computed by older code: the store's hash does not cover the code) is
//! never used unless asked for.
//!
//! **Decision (`--keep-going`, issue 13):** without it the first failed run
//! (an external estimator that crashed, hung or answered garbage) stops the
//! sweep, exit 1. With it the failed (run, estimator) pairs are left out of
//! the statistics and counted in `n_failed` — a column every long table
//! always has (0 without failures), so tools read one layout — named in
//! `failed.csv`, and a warning with the first failure goes to stderr; the
//! exit status is 0 (docs/PROTOCOL.md, "Failures").
//!
//! Ctrl-C stops new runs; finished cells stay in the store, the command
//! prints how to resume and exits with status 1. A second Ctrl-C quits at
//! once.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::{Context, Result};
use serde_json::json;
use vdbench_plot::{sweep_figure, SweepAxis, SweepLine, SWEEP_SIZE_PX};
use vdbench_sweep::table::{format_f64, Row};
use vdbench_sweep::{
    build_table, paired_difference, run_grid_with, run_once, run_once_keep_going, write_atomic,
    GridResult, Progress, Table, TableOptions,
};

use crate::cmd_sweep_shard::{run_merge, run_shard, MergeArgs, ShardFlags};
pub use crate::progress::default_jobs;
use crate::progress::{ctrl_c_pressed, install_ctrl_c, RunProgress};
use crate::sweep_failed::{refuse_stored_failures, warn_failed, write_failed};
use crate::UsageError;
use vdbench_config::sweepfile::{self, AxisScale, LoadOptions, SweepPlan};

/// Arguments of `vdbench sweep`.
#[derive(Debug, Clone, clap::Args)]
#[command(
    after_help = "\
Writes into the output directory (default results/tables/<name>/):
  table.csv, paired.csv, axis_paired.csv, steps_paired.csv, bound.csv (ins-ekf model steady state),
  crb.csv (the true floor and each estimator's efficiency), table.md (also printed), meta.json,
  <metric>.png and <metric>.svg for every metric of the sweep; failed.csv with --keep-going
  when an estimator failed some runs (each long table has an n_failed column)

With --shard K/N (or --shard-from slurm|env:VAR) it runs only that part of the
(cell, run) grid and writes one shard file; `vdbench sweep merge` turns all shards
into the tables above, byte-identical to an unsharded run (scripts/slurm/ has a
Slurm job-array script).

Examples:
  vdbench sweep scenarios/sweeps/gnss_rate.toml --jobs 2
  vdbench sweep scenarios/sweeps/beta_fbf.toml --runs 20 --out /tmp/beta
  vdbench sweep scenarios/sweeps/beta_fbf.toml --resume     # after Ctrl-C
  vdbench sweep examples/external/cv_kf_sweep.toml --keep-going --jobs 2
      # failed runs are counted in n_failed
  vdbench sweep scenarios/sweeps/gnss_rate.toml --shard 0/4 \\
      --shard-dir /scratch/s   # then --shard 1/4, 2/4 and 3/4
  vdbench sweep merge /scratch/s --out results/tables/gnss_rate",
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true
)]
pub struct SweepArgs {
    /// `merge`: combine shard files into the sweep's tables.
    #[command(subcommand)]
    pub action: Option<SweepAction>,
    /// Sweep file (TOML; see scenarios/sweeps/ for examples).
    #[arg(value_name = "SWEEP", required = true)]
    pub file: Option<PathBuf>,
    /// Output directory [default: results/tables/NAME/, NAME = the sweep's name].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Resume store [default: results/runs/sweeps/NAME/, or OUT/store/ with --out].
    #[arg(long, value_name = "DIR")]
    pub store: Option<PathBuf>,
    /// Monte Carlo runs per cell, instead of the file's `runs`.
    #[arg(long, value_name = "N")]
    pub runs: Option<usize>,
    /// Worker threads [default: the number of CPUs]; the tables do not depend on it.
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Keep the cells a previous (interrupted) call finished instead of recomputing them.
    #[arg(long)]
    pub resume: bool,
    /// Write the tables only, no plots.
    #[arg(long)]
    pub no_plots: bool,
    /// Go on past an estimator that fails a run (an external process that crashes, hangs or
    /// answers garbage): that (run, estimator) is left out of the means, CIs and paired
    /// differences and counted in the tables' n_failed column; failed.csv names each failure
    /// and a warning names the first (exit status 0). Without it the first failure stops the
    /// sweep with the estimator, seed and message (exit status 1).
    #[arg(long)]
    pub keep_going: bool,
    /// Testing aid: stop (as Ctrl-C does) once this many cells are complete.
    #[arg(long, value_name = "K", hide = true)]
    pub stop_after_cells: Option<usize>,
    /// Sharding for clusters.
    #[command(flatten)]
    pub shard: ShardFlags,
}

/// Subcommands of `vdbench sweep`.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum SweepAction {
    /// Merge shard files (from --shard runs) into the sweep's tables and plots.
    Merge(MergeArgs),
}

/// How a sweep is executed (what the command line decides besides the file).
#[derive(Debug, Clone, PartialEq)]
pub struct ExecOptions {
    /// Where the tables and plots go.
    pub out_dir: PathBuf,
    /// Where finished cells are kept for `--resume`.
    pub store_dir: PathBuf,
    /// Worker threads.
    pub jobs: usize,
    /// Load finished cells from the store instead of clearing it.
    pub resume: bool,
    /// Draw the plots.
    pub plots: bool,
    /// Record failed (run, estimator) pairs instead of stopping (`--keep-going`).
    pub keep_going: bool,
    /// Cancel once this many cells are complete (tests).
    pub stop_after_cells: Option<usize>,
    /// The command that resumes this sweep, printed after an interruption.
    pub resume_hint: String,
}

/// What a finished sweep produced.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepOutcome {
    /// The Markdown report (`table.md`).
    pub markdown: String,
    /// Every file written.
    pub files: Vec<PathBuf>,
    /// Wall-clock time of the Monte Carlo part \[s\].
    pub wall_s: f64,
    /// Cells loaded from the store.
    pub cells_loaded: usize,
    /// Runs computed by this call.
    pub runs_computed: usize,
}

/// The sweep stopped before every cell was complete.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "sweep {name} interrupted: {done} of {total} cells complete (kept in {}); resume with:\n  {hint}",
    store.display()
)]
pub struct Interrupted {
    /// Sweep name.
    pub name: String,
    /// Complete cells.
    pub done: usize,
    /// Cells in the sweep.
    pub total: usize,
    /// The resume store.
    pub store: PathBuf,
    /// The command to resume.
    pub hint: String,
}

/// Runs the command.
pub fn run(args: &SweepArgs) -> Result<()> {
    if let Some(SweepAction::Merge(m)) = &args.action {
        return run_merge(m);
    }
    let Some(file) = &args.file else {
        return Err(UsageError("no sweep file given".into()).into());
    };
    let plan = sweepfile::load_sweep(file, &LoadOptions { runs: args.runs })
        .map_err(sweepfile::SweepError::into_anyhow)?;
    if args.shard.requested() {
        let jobs = args.jobs.unwrap_or_else(default_jobs);
        if jobs == 0 {
            return Err(UsageError("--jobs 0: at least one worker thread is needed".into()).into());
        }
        return run_shard(file, &plan, &args.shard, jobs, args.keep_going).map(|_| ());
    }
    let out_dir = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("results").join("tables").join(&plan.name));
    let store_dir = match (&args.store, &args.out) {
        (Some(s), _) => s.clone(),
        (None, Some(o)) => o.join("store"),
        (None, None) => Path::new("results")
            .join("runs")
            .join("sweeps")
            .join(&plan.name),
    };
    let jobs = args.jobs.unwrap_or_else(default_jobs);
    if jobs == 0 {
        return Err(UsageError("--jobs 0: at least one worker thread is needed".into()).into());
    }
    let mut hint = format!("vdbench sweep {} --resume", file.display());
    for (flag, v) in [
        ("--out", args.out.as_ref().map(|p| p.display().to_string())),
        (
            "--store",
            args.store.as_ref().map(|p| p.display().to_string()),
        ),
        ("--runs", args.runs.map(|r| r.to_string())),
        ("--jobs", args.jobs.map(|j| j.to_string())),
    ] {
        if let Some(v) = v {
            hint.push_str(&format!(" {flag} {v}"));
        }
    }
    if args.no_plots {
        hint.push_str(" --no-plots");
    }
    if args.keep_going {
        hint.push_str(" --keep-going");
    }
    let opts = ExecOptions {
        out_dir,
        store_dir,
        jobs,
        resume: args.resume,
        plots: !args.no_plots,
        keep_going: args.keep_going,
        stop_after_cells: args.stop_after_cells,
        resume_hint: hint,
    };
    let outcome = execute(&plan, &opts)?;
    print_tables(&outcome.markdown, outcome.files.len(), &opts.out_dir)
}

/// Prints a sweep's Markdown tables and where its files went (stdout), as
/// `vdbench sweep` and `vdbench sweep merge` both end.
pub(crate) fn print_tables(markdown: &str, files: usize, out_dir: &Path) -> Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(markdown.as_bytes())?;
    writeln!(out, "\nwrote {files} files to {}", out_dir.display())?;
    Ok(())
}

/// Runs every cell of `plan` (or loads it with `resume`), then writes the
/// tables and plots into `opts.out_dir`. A progress bar goes to stderr when
/// it is a terminal; one summary line always does. After an interruption
/// (Ctrl-C, `stop_after_cells`) nothing is written to `out_dir` and the
/// error is [`Interrupted`].
pub fn execute(plan: &SweepPlan, opts: &ExecOptions) -> Result<SweepOutcome> {
    install_ctrl_c();
    if ctrl_c_pressed() {
        anyhow::bail!("interrupted (Ctrl-C) before sweep {} started", plan.name);
    }
    if !opts.resume {
        vdbench_sweep::clear_store(&opts.store_dir)?;
    }
    let grid = plan.grid();
    let cancel = AtomicBool::new(false);
    let display = RunProgress::new(
        &plan.name,
        (grid.cells.len() * plan.runs) as u64,
        opts.stop_after_cells,
    );
    let progress = |p: Progress| display.update(p, &cancel);
    let start = Instant::now();
    let runner = if opts.keep_going {
        run_once_keep_going
    } else {
        run_once
    };
    let result = run_grid_with(
        &grid,
        plan.runs,
        plan.seed,
        opts.jobs,
        Some(&opts.store_dir),
        &cancel,
        &progress,
        &runner,
    );
    display.finish();
    let result = result.with_context(|| format!("sweep {}", plan.name))?;
    if !opts.keep_going {
        refuse_stored_failures(&plan.name, &result)?;
    }
    let wall_s = start.elapsed().as_secs_f64();
    let runs_computed = (result.cells.len() - result.cells_loaded) * plan.runs;
    if result.interrupted {
        return Err(Interrupted {
            name: plan.name.clone(),
            done: result.cells.len(),
            total: result.cells_total,
            store: opts.store_dir.clone(),
            hint: opts.resume_hint.clone(),
        }
        .into());
    }
    // Tables and plots first: a summary line that cannot be written (a full
    // or closed stderr) must not cost the results (issue 11).
    let (markdown, mut files) = write_outputs(plan, &result, opts)?;
    let failed = write_failed(&result, &opts.out_dir, &mut files)?;
    let diverged = vdbench_sweep::diverged::diverged_csv(&result);
    if let Some((csv, _)) = &diverged {
        let path = opts.out_dir.join("diverged.csv");
        write_atomic(&path, csv.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        files.push(path);
    }
    writeln!(
        std::io::stderr(),
        "sweep {}: {} cells × {} runs: {} computed, {} cells loaded from {}; {:.1} s ({:.0} runs/s, {} jobs)",
        plan.name,
        result.cells_total,
        plan.runs,
        runs_computed,
        result.cells_loaded,
        opts.store_dir.display(),
        wall_s,
        runs_computed as f64 / wall_s.max(1e-9),
        opts.jobs
    )
    .context("writing the sweep summary to stderr (the tables were written)")?;
    if let Some(warning) = failed {
        warn_failed(&warning, &opts.out_dir)?;
    }
    // Exit 0 means every number is finite (issue 11): the tables are written,
    // but a sweep with diverged runs is not a success.
    if let Some((_, n)) = diverged {
        anyhow::bail!(
            "{n} of {} runs had an estimator whose state went non-finite; its metrics \
             for those runs are NaN (left out of the means, counted in n_nan); per cell \
             and estimator in {}",
            result.cells.len() * plan.runs,
            opts.out_dir.join("diverged.csv").display()
        );
    }
    Ok(SweepOutcome {
        markdown,
        files,
        wall_s,
        cells_loaded: result.cells_loaded,
        runs_computed,
    })
}

/// Per-seed differences `cell − baseline cell` along `plan.paired_axis`
/// (baseline: the axis's first value, every other axis equal), as a
/// [`Table`] with one row per non-baseline cell × estimator × metric.
pub fn axis_paired_table(plan: &SweepPlan, result: &GridResult, main: &Table) -> Option<Table> {
    paired_along(plan, result, main, false)
}

/// Per-seed differences between *consecutive* values of the paired axis,
/// `cell(k) − cell(k − 1)` (other axes equal): what a trend claim is judged
/// on (issue 12; `steps_paired.csv`).
pub fn steps_paired_table(plan: &SweepPlan, result: &GridResult, main: &Table) -> Option<Table> {
    paired_along(plan, result, main, true)
}

/// Per-seed differences along the paired axis against its first value, or
/// (`consecutive`) against the previous value.
fn paired_along(
    plan: &SweepPlan,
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
fn bounds_of(plan: &SweepPlan, main: &Table, md: &mut String) -> (Vec<[f64; 4]>, String) {
    let bounds: Vec<[f64; 4]> = plan
        .cells
        .iter()
        .map(
            |c| match vdbench_estimator::bound::steady_state_bound(&c.scenario.noise) {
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
fn meta_json(plan: &SweepPlan) -> Result<String> {
    let provenance = crate::provenance::block(&[Path::new(&plan.file), plan.base.as_path()], &[])
        .with_context(|| {
        format!(
            "hashing the inputs {} and {}",
            plan.file,
            plan.base.display()
        )
    })?;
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
    Ok(format!("{:#}\n", meta))
}

/// Builds every table and writes the output files; returns the Markdown.
pub(crate) fn write_outputs(
    plan: &SweepPlan,
    result: &GridResult,
    opts: &ExecOptions,
) -> Result<(String, Vec<PathBuf>)> {
    let dir = &opts.out_dir;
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

    // Markdown: a header naming the sweep, then the tables.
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
            scenario: &c.scenario.sim,
            warmup_s: c.scenario.metrics.warmup_s,
        })
        .collect();
    let (crb_csv, crb_md) = vdbench_sweep::floor_report::sweep_tables(&floor_cells, result)
        .context("computing the floor (CRB) of the sweep's cells")?;
    write("crb.csv", &crb_csv)?;
    md.push_str(&crb_md);
    write("table.md", &md)?;

    write("meta.json", &meta_json(plan)?)?;

    if opts.plots && !plan.axes.is_empty() {
        for metric in &main.metrics {
            let base = dir.join(metric);
            let f = plot_metric(plan, &main, metric, &bounds, &base)
                .with_context(|| format!("plotting {}", base.display()))?;
            files.push(f.png);
            files.push(f.svg);
        }
    }
    Ok((md, files))
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Which bound column belongs on a metric's plot.
fn bound_column(metric: &str) -> Option<usize> {
    match metric {
        "pos_rmse_m" => Some(0),
        "dr_rmse_m" => Some(1),
        "vel_rmse_mps" => Some(2),
        _ => None,
    }
}

/// `(x, mean, ci_low, ci_high)` of a sweep plot.
type PlotPoint = (f64, f64, f64, f64);
/// `(estimator, coordinates of the other axes, points)`.
type PlotLine = (String, Vec<usize>, Vec<PlotPoint>);

/// One plot: the metric against the last axis; one line per estimator and
/// per combination of the other axes (an estimator the other axes do not
/// change gets one line).
fn plot_metric(
    plan: &SweepPlan,
    table: &Table,
    metric: &str,
    bounds: &[[f64; 4]],
    base: &Path,
) -> Result<vdbench_plot::FigureFiles> {
    let last = plan.axes.len() - 1;
    let x_axis = &plan.axes[last];
    let x_of = |coord: usize| -> f64 {
        match &x_axis.numeric {
            Some(n) => n[coord],
            None => coord as f64,
        }
    };
    let axis = match (&x_axis.numeric, x_axis.scale) {
        (Some(_), AxisScale::Log) => SweepAxis::Log10,
        (Some(_), AxisScale::Linear) => SweepAxis::Linear,
        (None, _) => SweepAxis::Categorical(
            x_axis
                .values
                .iter()
                .enumerate()
                .map(|(i, v)| (i as f64, v.clone()))
                .collect(),
        ),
    };
    let group_label = |coords: &[usize]| -> String {
        plan.axes[..last]
            .iter()
            .zip(coords)
            .map(|(a, &c)| format!("{} = {}", a.label, a.values[c]))
            .collect::<Vec<_>>()
            .join(", ")
    };
    // (estimator, group coords) → points in x order.
    let mut lines: Vec<PlotLine> = Vec::new();
    for r in table
        .rows
        .iter()
        .filter(|r| r.metric == metric && plan.plot_estimators.contains(&r.estimator))
    {
        let coords = &plan.cells[r.cell].coords;
        let group = coords[..last].to_vec();
        let point = (
            x_of(coords[last]),
            r.summary.mean,
            r.summary.ci_low,
            r.summary.ci_high,
        );
        match lines
            .iter_mut()
            .find(|(e, g, _)| e == &r.estimator && g == &group)
        {
            Some((_, _, pts)) => pts.push(point),
            None => lines.push((r.estimator.clone(), group, vec![point])),
        }
    }
    let bits = |pts: &[PlotPoint]| -> Vec<[u64; 4]> {
        pts.iter()
            .map(|p| [p.0.to_bits(), p.1.to_bits(), p.2.to_bits(), p.3.to_bits()])
            .collect()
    };
    let mut out: Vec<SweepLine> = Vec::new();
    let mut estimators: Vec<&String> = Vec::new();
    for (e, _, _) in &lines {
        if !estimators.contains(&e) {
            estimators.push(e);
        }
    }
    for est in estimators {
        let mine: Vec<&PlotLine> = lines.iter().filter(|(e, _, _)| e == est).collect();
        let same = mine.windows(2).all(|w| bits(&w[0].2) == bits(&w[1].2));
        if same {
            out.push(SweepLine {
                label: est.clone(),
                points: mine[0].2.clone(),
            });
        } else {
            for (e, g, pts) in mine {
                // With one estimator on the plot, the other axes name the line.
                let label = if plan.plot_estimators.len() == 1 {
                    group_label(g)
                } else {
                    format!("{e} ({})", group_label(g))
                };
                out.push(SweepLine {
                    label,
                    points: pts.clone(),
                });
            }
        }
    }
    // The bound: a reference line when every cell has the same one, else a
    // line of its own (without CI bars).
    let mut reference = None;
    if let Some(col) = bound_column(metric) {
        let vals: Vec<f64> = bounds.iter().map(|b| b[col]).collect();
        let finite = vals.iter().all(|v| v.is_finite());
        if finite && vals.windows(2).all(|w| w[0] == w[1]) {
            reference = vals.first().map(|&v| ("ins-ekf model steady state", v));
        } else if finite {
            let mut groups: Vec<(Vec<usize>, Vec<PlotPoint>)> = Vec::new();
            for (c, v) in plan.cells.iter().zip(&vals) {
                let g = c.coords[..last].to_vec();
                let p = (x_of(c.coords[last]), *v, f64::NAN, f64::NAN);
                match groups.iter_mut().find(|(gg, _)| gg == &g) {
                    Some((_, pts)) => pts.push(p),
                    None => groups.push((g, vec![p])),
                }
            }
            let same = groups.windows(2).all(|w| bits(&w[0].1) == bits(&w[1].1));
            if same {
                out.push(SweepLine {
                    label: "ins-ekf model steady state".into(),
                    points: groups[0].1.clone(),
                });
            } else {
                for (g, pts) in groups {
                    out.push(SweepLine {
                        label: format!("ins-ekf model steady state ({})", group_label(&g)),
                        points: pts,
                    });
                }
            }
        }
    }
    let caption = format!(
        "sweep {}: {} vs {} — base {}, {} runs per cell (same seeds), mean and 95 % CI",
        plan.name,
        metric,
        x_axis.label,
        plan.base.display(),
        plan.runs
    );
    Ok(sweep_figure(
        base,
        &caption,
        &x_axis.label,
        metric,
        &out,
        reference,
        &axis,
        SWEEP_SIZE_PX,
    )?)
}

/// The sweep step of `vdbench reproduce` (its `SweepStep`): every sweep
/// file in `sweeps_dir` in name order, tables into `<out>/tables/<name>/`,
/// stores in `<out>/runs/sweeps/<name>/`, then `<out>/CLAIMS.md`
/// ([`vdbench_study::claims::write_claims`]).
pub fn reproduce_sweeps(
    sweeps_dir: &Path,
    out_root: &Path,
    jobs: usize,
    progress: &mut dyn FnMut(&str),
) -> Result<()> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(sweeps_dir)
        .with_context(|| format!("reading {}", sweeps_dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    let tables = out_root.join("tables");
    for f in &files {
        let plan = sweepfile::load_sweep(f, &LoadOptions::default())
            .map_err(sweepfile::SweepError::into_anyhow)?;
        let opts = ExecOptions {
            out_dir: tables.join(&plan.name),
            store_dir: out_root.join("runs").join("sweeps").join(&plan.name),
            jobs,
            resume: false,
            plots: true,
            keep_going: false,
            stop_after_cells: None,
            resume_hint: format!(
                "vdbench sweep {} --resume --out {} --store {}",
                f.display(),
                tables.join(&plan.name).display(),
                out_root
                    .join("runs")
                    .join("sweeps")
                    .join(&plan.name)
                    .display()
            ),
        };
        let o = execute(&plan, &opts)?;
        progress(&format!(
            "sweep {}: {} files in {} ({:.1} s)",
            plan.name,
            o.files.len(),
            opts.out_dir.display(),
            o.wall_s
        ));
    }
    // Claim 3 also quotes `calibrate-bias` on both β scenarios; the scenario
    // files sit beside the sweeps directory.
    let scenarios_dir = sweeps_dir.parent().unwrap_or(Path::new("."));
    for scenario in ["straight", "forward_backward_forward"] {
        let args = crate::cmd_calibrate::CalibrateArgs {
            scenario: scenarios_dir.join(format!("{scenario}.toml")),
            runs: 200,
            seed: 1,
            jobs: Some(jobs),
            set: Vec::new(),
            tolerance: 0.005,
            out: None,
        };
        let started = std::time::Instant::now();
        let c = crate::cmd_calibrate::calibrate(&args)?;
        let dir = tables.join(format!("calibrate_{scenario}"));
        vdbench_study::calibrate::write_files(&c, &dir)?;
        progress(&format!(
            "calibrate-bias {scenario}: {} ({:.1} s)",
            dir.display(),
            started.elapsed().as_secs_f64()
        ));
    }
    let claims = out_root.join("CLAIMS.md");
    vdbench_study::claims::write_claims(&tables, &claims)?;
    progress(&format!("wrote {}", claims.display()));
    Ok(())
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

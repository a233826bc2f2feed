//! Running a loaded sweep's grid and writing its outputs: what `vdbench
//! sweep` and `vdbench reproduce` share below the binary, which adds only
//! the progress display and Ctrl-C (the `cancel` flag and `progress`).
//!
//! Ctrl-C or `stop_after_cells` stops new runs; finished cells stay in the
//! store and the error is [`Interrupted`], with the command that resumes.
//! Without `keep_going` the first failed run stops the sweep; with it the
//! failed (run, estimator) pairs are counted in `n_failed` and named in
//! failed.csv (docs/PROTOCOL.md, "Failures").

use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::{Context, Result};
use vdbench_sweep::{
    clear_store, run_grid_with, run_once, run_once_keep_going, Grid, GridResult, Progress, RunSpec,
};

use super::failed::{refuse_stored_failures, warn_failed, write_diverged, write_failed};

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

/// The grid of a loaded sweep file and its run count and first seed.
#[derive(Debug, Clone, Copy)]
pub struct SweepRun<'a> {
    /// Sweep name (messages).
    pub name: &'a str,
    /// One cell per parameter combination.
    pub grid: &'a Grid<RunSpec>,
    /// Monte Carlo runs per cell.
    pub runs: usize,
    /// The first run's seed.
    pub seed: u64,
}

/// Runs every cell of `sweep` (or loads it with `opts.resume`), calls
/// `done` when the runs are over (the display's end), then writes the
/// tables and plots with `write_outputs` (returning the Markdown and the
/// files). After an interruption nothing is written to `opts.out_dir` and
/// the error is [`Interrupted`]; a summary line goes to stderr.
pub fn execute_grid(
    sweep: &SweepRun<'_>,
    opts: &ExecOptions,
    cancel: &AtomicBool,
    progress: &(dyn Fn(Progress) + Sync),
    done: impl FnOnce(),
    write_outputs: impl FnOnce(&GridResult) -> Result<(String, Vec<PathBuf>)>,
) -> Result<SweepOutcome> {
    if !opts.resume {
        clear_store(&opts.store_dir)?;
    }
    let start = Instant::now();
    let runner = if opts.keep_going {
        run_once_keep_going
    } else {
        run_once
    };
    let result = run_grid_with(
        sweep.grid,
        sweep.runs,
        sweep.seed,
        opts.jobs,
        Some(&opts.store_dir),
        cancel,
        progress,
        &runner,
    );
    done();
    let result = result.with_context(|| format!("sweep {}", sweep.name))?;
    if !opts.keep_going {
        refuse_stored_failures(sweep.name, &result)?;
    }
    let wall_s = start.elapsed().as_secs_f64();
    let runs_computed = (result.cells.len() - result.cells_loaded) * sweep.runs;
    if result.interrupted {
        return Err(Interrupted {
            name: sweep.name.to_string(),
            done: result.cells.len(),
            total: result.cells_total,
            store: opts.store_dir.clone(),
            hint: opts.resume_hint.clone(),
        }
        .into());
    }
    // Tables and plots first: a summary line that cannot be written (a full
    // or closed stderr) must not cost the results (issue 11).
    let (markdown, mut files) = write_outputs(&result)?;
    let failed = write_failed(&result, &opts.out_dir, &mut files)?;
    let diverged = write_diverged(&result, &opts.out_dir, &mut files)?;
    writeln!(
        std::io::stderr(),
        "sweep {}: {} cells × {} runs: {} computed, {} cells loaded from {}; {:.1} s ({:.0} runs/s, {} jobs)",
        sweep.name,
        result.cells_total,
        sweep.runs,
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
    if let Some(n) = diverged {
        anyhow::bail!(
            "{n} of {} runs had an estimator whose state went non-finite; its metrics \
             for those runs are NaN (left out of the means, counted in n_nan); per cell \
             and estimator in {}",
            result.cells.len() * sweep.runs,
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

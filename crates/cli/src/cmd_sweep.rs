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

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use anyhow::Result;
use vdbench_study::sweep_report::exec;
pub use vdbench_study::sweep_report::exec::{ExecOptions, Interrupted, SweepOutcome};
use vdbench_sweep::Progress;

use crate::cmd_sweep_shard::{run_merge, run_shard, MergeArgs, ShardFlags};
pub use crate::progress::default_jobs;
use crate::progress::{ctrl_c_pressed, install_ctrl_c, RunProgress};
pub use crate::sweep_outputs::layout;
use crate::sweep_outputs::{print_tables, write_outputs};
use crate::UsageError;
use vdbench_config::sweepfile::{self, LoadOptions, SweepPlan};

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

/// Runs every cell of `plan` (or loads it with `resume`), then writes the
/// tables and plots into `opts.out_dir` ([`exec::execute_grid`]), with a
/// progress display on stderr and Ctrl-C as its cancel flag.
pub fn execute(plan: &SweepPlan, opts: &ExecOptions) -> Result<SweepOutcome> {
    install_ctrl_c();
    if ctrl_c_pressed() {
        anyhow::bail!("interrupted (Ctrl-C) before sweep {} started", plan.name);
    }
    let grid = plan.grid();
    let cancel = AtomicBool::new(false);
    let display = RunProgress::new(
        &plan.name,
        (grid.cells.len() * plan.runs) as u64,
        opts.stop_after_cells,
    );
    let progress = |p: Progress| display.update(p, &cancel);
    let sweep = exec::SweepRun {
        name: &plan.name,
        grid: &grid,
        runs: plan.runs,
        seed: plan.seed,
    };
    exec::execute_grid(
        &sweep,
        opts,
        &cancel,
        &progress,
        || display.finish(),
        |result| write_outputs(plan, result, &opts.out_dir, opts.plots),
    )
}

/// What the sweep step of `vdbench reproduce`
/// ([`vdbench_study::reproduce::sequence::sweep_step`]) asks of the binary:
/// a sweep file loaded and run, `calibrate-bias` on a scenario file.
pub struct ReproduceHost {
    /// Worker threads.
    pub jobs: usize,
}

impl vdbench_study::reproduce::sequence::SweepHost for ReproduceHost {
    fn sweep(&self, file: &Path, out_root: &Path) -> Result<(String, usize, f64)> {
        let plan = sweepfile::load_sweep(file, &LoadOptions::default())
            .map_err(sweepfile::SweepError::into_anyhow)?;
        let (out_dir, store_dir) =
            vdbench_study::reproduce::sequence::sweep_dirs(out_root, &plan.name);
        let resume_hint = format!(
            "vdbench sweep {} --resume --out {} --store {}",
            file.display(),
            out_dir.display(),
            store_dir.display()
        );
        let opts = ExecOptions {
            out_dir,
            store_dir,
            jobs: self.jobs,
            resume: false,
            plots: true,
            keep_going: false,
            stop_after_cells: None,
            resume_hint,
        };
        let o = execute(&plan, &opts)?;
        Ok((plan.name.clone(), o.files.len(), o.wall_s))
    }

    fn calibrate(
        &self,
        scenario: &Path,
        p: &vdbench_study::calibrate::CalibrationParams,
    ) -> Result<vdbench_study::calibrate::Calibration> {
        crate::cmd_calibrate::calibrate(&crate::cmd_calibrate::CalibrateArgs {
            scenario: scenario.to_path_buf(),
            runs: p.runs,
            seed: p.seed,
            jobs: Some(p.jobs),
            set: Vec::new(),
            tolerance: p.tolerance,
            out: None,
        })
    }
}

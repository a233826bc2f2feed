//! Sweeps past one machine: `vdbench sweep FILE --shard K/N` (or
//! `--shard-from slurm`, `--shard-from env:VAR`) runs one part of the grid
//! and writes a self-describing shard file; `vdbench sweep merge DIR`
//! checks the shards and writes the very tables and plots an unsharded run
//! writes (the partition and the checks are [`vdbench_sweep::shard`]'s).
//!
//! A shard records the sweep file as given on its command line, a hash of
//! the sweep and base scenario files, the code revision (`build.rs`) and
//! the partition. The merge reloads the sweep file from that path (or
//! `--sweep`), refuses it if its hash changed, and refuses shards from
//! other code, other sweeps, missing, doubled or partial ones.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use anyhow::{Context, Result};
use serde_json::json;
use vdbench_sweep::{
    merge_shards, read_shard_dir, run_once, run_once_keep_going, run_shard_with, write_shard,
    Progress, ShardIdentity, ShardSpec,
};

use crate::progress::RunProgress;
use crate::provenance::code_identity;
use crate::sweep_outputs::{print_tables, write_outputs};
use crate::UsageError;
use vdbench_config::sweepfile::{self, shards, LoadOptions, SweepPlan};
use vdbench_study::sweep_report::failed::{warn_failed, write_failed};

/// Where the shard index comes from (`--shard-from`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ShardSource {
    /// `SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN` of `SLURM_ARRAY_TASK_COUNT`.
    Slurm,
    /// A 0-based index in this environment variable, of `--shards N`.
    EnvVar(String),
}

/// Parses `slurm` or `env:VAR`.
pub fn parse_shard_source(s: &str) -> std::result::Result<ShardSource, String> {
    match s {
        "slurm" => Ok(ShardSource::Slurm),
        _ => match s.strip_prefix("env:") {
            Some(var) if !var.is_empty() => Ok(ShardSource::EnvVar(var.to_string())),
            _ => Err(format!(
                "{s:?}: expected `slurm` or `env:VAR` (e.g. env:JOB_COMPLETION_INDEX)"
            )),
        },
    }
}

/// The shard flags of `vdbench sweep`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ShardFlags {
    /// Run only shard K of N of the (cell, run) grid (K 0-based: 0/4 … 3/4) and write
    /// DIR/shard-KKKK-of-NNNN.json instead of tables; merge with `vdbench sweep merge`.
    #[arg(long, value_name = "K/N", conflicts_with = "shard_from")]
    pub shard: Option<String>,
    /// Take the shard index from the environment: `slurm` (SLURM_ARRAY_TASK_ID − MIN of
    /// SLURM_ARRAY_TASK_COUNT) or `env:VAR` (a 0-based index, with --shards N), e.g.
    /// env:JOB_COMPLETION_INDEX for a Kubernetes indexed job.
    #[arg(long, value_name = "slurm|env:VAR", value_parser = parse_shard_source)]
    pub shard_from: Option<ShardSource>,
    /// The number of shards, with --shard-from env:VAR.
    #[arg(long, value_name = "N")]
    pub shards: Option<usize>,
    /// Directory of the shard files [default: results/runs/shards/NAME/].
    #[arg(long, value_name = "DIR")]
    pub shard_dir: Option<PathBuf>,
}

impl ShardFlags {
    /// Whether any shard flag asks for a shard run.
    pub fn requested(&self) -> bool {
        self.shard.is_some() || self.shard_from.is_some()
    }

    /// The shard to run, from the flags and the environment `env`.
    pub fn spec(&self, env: &dyn Fn(&str) -> Option<String>) -> Result<ShardSpec> {
        let usage = |e: vdbench_sweep::ShardError| UsageError(e.to_string());
        Ok(match (&self.shard, &self.shard_from) {
            (Some(text), _) => ShardSpec::parse(text).map_err(usage)?,
            (None, Some(ShardSource::Slurm)) => ShardSpec::from_slurm(env).map_err(usage)?,
            (None, Some(ShardSource::EnvVar(var))) => {
                let count = self.shards.ok_or_else(|| {
                    UsageError(format!(
                        "--shard-from env:{var} needs --shards N (the number of shards)"
                    ))
                })?;
                ShardSpec::from_env_var(var, count, env).map_err(usage)?
            }
            (None, None) => anyhow::bail!("no shard requested"),
        })
    }
}

/// Arguments of `vdbench sweep merge`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = "\
Checks that the shard-*.json files in SHARD_DIR come from one sweep (same files, same
resolved grid) and one code revision, that every shard 0..N is there exactly once and
complete, then writes table.csv, table.md, paired.csv, axis_paired.csv, bound.csv,
meta.json and the plots, byte-identical to an unsharded `vdbench sweep` run.

Examples:
  vdbench sweep merge results/runs/shards/gnss_rate \\
      --out results/tables/gnss_rate
  vdbench sweep merge /scratch/shards --out /tmp/table \\
      --sweep scenarios/sweeps/gnss_rate.toml")]
pub struct MergeArgs {
    /// Directory holding the shard files.
    #[arg(value_name = "SHARD_DIR")]
    pub shard_dir: PathBuf,
    /// Output directory [default: results/tables/NAME/].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// The sweep file, if it moved since the shards were made [default: the path they record].
    #[arg(long, value_name = "SWEEP")]
    pub sweep: Option<PathBuf>,
    /// Write the tables only, no plots.
    #[arg(long)]
    pub no_plots: bool,
}

/// Runs one shard of `plan` and writes its file; returns the path. With
/// `keep_going` a failed (run, estimator) is recorded in the shard (the
/// merge tabulates it in n_failed) instead of failing the shard.
pub fn run_shard(
    sweep_file: &Path,
    plan: &SweepPlan,
    flags: &ShardFlags,
    jobs: usize,
    keep_going: bool,
) -> Result<PathBuf> {
    let spec = flags.spec(&|k| std::env::var(k).ok())?;
    let dir = flags.shard_dir.clone().unwrap_or_else(|| {
        Path::new("results")
            .join("runs")
            .join("shards")
            .join(&plan.name)
    });
    let identity = ShardIdentity {
        sweep_name: plan.name.clone(),
        input_hash: shards::input_hash(sweep_file, plan)?,
        code_revision: code_identity(),
        extra: json!({ "sweep_file": plan.file }),
    };
    let grid = plan.grid();
    let total = grid.cells.len() * plan.runs;
    let tasks = spec.task_range(total);
    let cancel = AtomicBool::new(false);
    let label = format!("{} shard {}/{}", plan.name, spec.index, spec.count);
    let display = RunProgress::new(&label, tasks.len() as u64, None);
    let progress = |p: Progress| display.update(p, &cancel);
    let runner = if keep_going {
        run_once_keep_going
    } else {
        run_once
    };
    let shard = run_shard_with(
        &grid, plan.runs, plan.seed, spec, identity, jobs, &cancel, &progress, &runner,
    );
    display.finish();
    let shard = shard.with_context(|| format!("sweep {}, shard {}", plan.name, label))?;
    let Some(shard) = shard else {
        anyhow::bail!("{label} interrupted: no shard file written; rerun the same index");
    };
    let path = write_shard(&dir, &shard)?;
    // The shard is written: a failed stderr is an error, not a panic (issue 11).
    std::io::Write::write_fmt(
        &mut std::io::stderr(),
        format_args!(
            "{label}: tasks {}..{} of {total} ({} runs) → {}\n",
            tasks.start,
            tasks.end,
            tasks.len(),
            path.display()
        ),
    )
    .context("writing the shard summary to stderr (the shard was written)")?;
    Ok(path)
}

/// The part of the first shard's head `run_merge` checks the sweep file
/// against, kept while the merge takes the shards' results.
struct FirstShard {
    identity: vdbench_sweep::shard::ShardIdentity,
    grid_hash: String,
    runs: usize,
}

/// `vdbench sweep merge`.
pub fn run_merge(args: &MergeArgs) -> Result<()> {
    // A bad shard set is bad input (exit 2); an unreadable disk is not.
    let input = |e: vdbench_sweep::ShardError| -> anyhow::Error {
        match e {
            vdbench_sweep::ShardError::Io { .. } => e.into(),
            _ => UsageError(e.to_string()).into(),
        }
    };
    let shards = read_shard_dir(&args.shard_dir).map_err(input)?;
    let n_shards = shards.len();
    // The merge takes the shards' results (one copy of the runs, not two);
    // keep what the checks below need of the first shard's head.
    let head = shards.first().map(|(_, s)| FirstShard {
        identity: s.identity.clone(),
        grid_hash: s.grid_hash.clone(),
        runs: s.runs,
    });
    let result = merge_shards(&args.shard_dir, shards).map_err(input)?;
    // merge_shards refuses an empty directory, so there is a first shard.
    let first = head.as_ref().context("no shard files to merge")?;
    let recorded = first
        .identity
        .extra
        .get("sweep_file")
        .and_then(|v| v.as_str())
        .map(PathBuf::from);
    let sweep_file = args.sweep.clone().or(recorded).ok_or_else(|| {
        UsageError("the shards record no sweep file: name it with --sweep FILE".into())
    })?;
    let plan = sweepfile::load_sweep(
        &sweep_file,
        &LoadOptions {
            runs: Some(first.runs),
        },
    )
    .map_err(sweepfile::SweepError::into_anyhow)?;
    shards::check_against(
        &sweep_file,
        &plan,
        &first.identity.input_hash,
        &first.grid_hash,
    )?;
    let out_dir = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("results").join("tables").join(&plan.name));
    // A merge runs nothing: it writes the shards' results (their failures
    // tabulated) as an unsharded sweep would.
    let (markdown, mut files) = write_outputs(&plan, &result, &out_dir, !args.no_plots)?;
    // Shards made with --keep-going carry their failures: the same
    // failed.csv and warning as the unsharded sweep.
    let failed = write_failed(&result, &out_dir, &mut files)?;
    std::io::Write::write_fmt(
        &mut std::io::stderr(),
        format_args!(
            "sweep {}: merged {} shards ({} cells × {} runs, code {})\n",
            plan.name, n_shards, result.cells_total, result.runs, first.identity.code_revision
        ),
    )
    .context("writing the merge summary to stderr (the tables were written)")?;
    if let Some(warning) = failed {
        warn_failed(&warning, &out_dir)?;
    }
    print_tables(&markdown, files.len(), &out_dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_sources_parse() {
        assert_eq!(parse_shard_source("slurm"), Ok(ShardSource::Slurm));
        assert_eq!(
            parse_shard_source("env:JOB_COMPLETION_INDEX"),
            Ok(ShardSource::EnvVar("JOB_COMPLETION_INDEX".into()))
        );
        for bad in ["env:", "k8s", ""] {
            assert!(parse_shard_source(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn env_var_shards_need_a_count() {
        let flags = ShardFlags {
            shard_from: Some(ShardSource::EnvVar("IDX".into())),
            ..ShardFlags::default()
        };
        let env = |k: &str| (k == "IDX").then(|| "2".to_string());
        let e = flags
            .spec(&env)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains("--shards N"), "{e}");
        let flags = ShardFlags {
            shards: Some(3),
            ..flags
        };
        assert_eq!(
            flags.spec(&env).ok(),
            Some(ShardSpec { index: 2, count: 3 })
        );
    }
}

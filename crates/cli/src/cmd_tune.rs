//! `vdbench tune`: choose an estimator's noise parameters by coordinate
//! search with cross-validation over scenarios and seeds (issue 17; method
//! in [`vdbench_sweep::tune`]). This file parses flags and wires: the
//! parameters are dotted paths under `[estimators.NAME]`, parsed and set in
//! the scenario document by [`vdbench_config::tune`]; the data are
//! scenario files (simulated once per seed) or replay logs with a
//! reference (opened as `vdbench replay` opens them, with its log flags:
//! [`vdbench_study::tune`], which also holds the groups, the problem and
//! the orchestration).
//!
//! Output: a Markdown report on stdout (per fold: tuned values, training
//! and held-out objective with 95 % CIs, the paired held-out change from the
//! defaults; then the pooled held-out result and the values tuned on all
//! data) and a TOML fragment to paste (`--write-to FILE` writes it).

use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use vdbench_study::replay::ReplayParams;
use vdbench_study::tune::{self, TuneGroup};
use vdbench_sweep::tune::{FoldPlan, Objective, TuneProgress};
use vdbench_sweep::write_atomic;

use crate::log_flags::LogFlags;
use crate::progress::{ctrl_c_pressed, default_jobs, install_ctrl_c};
use crate::UsageError;
use vdbench_config::tune::{
    configure, parse_param, toml_fragment, tune_params, FragmentHead, GroupDoc, ParamSpec,
};
use vdbench_config::{load_scenario_doc, SourceDoc};

const AFTER_HELP: &str = "\
PARAM is PATHS=SCALE:MIN..MAX:STEPS[@START]: PATHS are dotted paths under
[estimators.NAME] (comma-separated paths share one value, e.g. the x and y
axes of one Q), SCALE is log (log-spaced grid) or lin. START is where the
search begins (default: the value the scenario file, after --set, gives the
first path). An index into an array the file lacks needs the array first:
--set estimators.cascade.body_q.jerk_psd=[0.003,0.003,1e-6] (the crate
defaults are in crates/estimator/README.md, \"Choosing Q\").

OBJECTIVE (per run, lower is better; a candidate's score is the mean):
  vel_rmse_mps | vel_rmse_mps + 0.1*pos_rmse_m | |nees_vel - 2|   (metric names: SPEC §5)

FOLDS: scenarios (leave one scenario out), seeds:K (K folds over seeds),
scenarios+seeds:K (both held out at once). With --replay, groups are the
logs, or the time blocks of one log (--blocks K).

Examples:
  vdbench tune scenarios/straight.toml scenarios/circle.toml \\
      scenarios/slalom.toml --estimator cascade \\
      --set 'estimators.cascade.body_q.jerk_psd=[0.003,0.003,1e-6]' \\
      --param 'body_q.jerk_psd[2]=log:1e-8..1e2:11' --runs 20 --seed 1000
  vdbench tune scenarios/*.toml --estimator naive-ca \\
      --folds scenarios+seeds:2 \\
      --set 'estimators.naive-ca.process_noise.jerk_psd=[0.003,0.003,1e-6]' \\
      --param \\
      'process_noise.jerk_psd[0],process_noise.jerk_psd[1]=log:1e-4..10:11' \\
      --param 'process_noise.jerk_psd[2]=log:1e-8..1e2:11' \\
      --write-to /tmp/q.toml
  vdbench tune --replay ../shared/data/rtklibexplorer_drive_0708 --blocks 4 \\
      --runs 5 --estimator cascade \\
      --set 'estimators.cascade.body_q.jerk_psd=[0.003,0.003,1e-6]' \\
      --param 'body_q.jerk_psd[2]=log:1e-8..1e2:6'

Exit status: 0 success, 2 invalid input, 1 other failures (or interrupted: resume with --resume).";

/// Arguments of `vdbench tune`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = AFTER_HELP)]
pub struct TuneArgs {
    /// Scenario files (TOML): the groups of the cross-validation.
    #[arg(value_name = "SCENARIO", required_unless_present = "replay")]
    pub scenarios: Vec<PathBuf>,
    /// Replay logs with a reference (as `vdbench replay` takes them) instead of scenarios.
    #[arg(long, value_name = "LOG", conflicts_with = "scenarios")]
    pub replay: Vec<PathBuf>,
    /// With one --replay log: split it into K time blocks, the groups.
    #[arg(long, value_name = "K", default_value_t = 1)]
    pub blocks: usize,
    /// The estimator to tune: cascade, naive-ca or ins-ekf.
    #[arg(long, value_name = "NAME")]
    pub estimator: String,
    /// A parameter and its grid (see below); repeat for several.
    #[arg(long = "param", value_name = "PARAM", required = true)]
    pub params: Vec<String>,
    /// What to minimise per run (see below).
    #[arg(long, value_name = "OBJECTIVE", default_value = "vel_rmse_mps")]
    pub objective: String,
    /// Runs (seeds) per group; with --replay, GNSS degradation seeds.
    #[arg(long, value_name = "N", default_value_t = 20)]
    pub runs: usize,
    /// Seed of run 0 (run i uses seed + i, in every group).
    #[arg(long, value_name = "SEED", default_value_t = 1000)]
    pub seed: u64,
    /// Cross-validation folds (see below).
    #[arg(long, value_name = "FOLDS", default_value = "scenarios")]
    pub folds: String,
    /// Most coordinate-search passes.
    #[arg(long, value_name = "N", default_value_t = 3)]
    pub passes: usize,
    /// KEY=VALUE edits of every scenario (or of the replay estimator config) before tuning.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// With --replay: scenario file whose [estimators] table is the base (as replay --config).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Worker threads [default: the number of CPUs]; the report does not depend on it.
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Resume store [default: results/runs/tune/<estimator>/].
    #[arg(long, value_name = "DIR")]
    pub store: Option<PathBuf>,
    /// Keep the values a previous (interrupted) call computed.
    #[arg(long)]
    pub resume: bool,
    /// Write the TOML fragment to FILE (atomically) instead of only printing it.
    #[arg(long, value_name = "FILE")]
    pub write_to: Option<PathBuf>,
    /// Testing aid: stop (as Ctrl-C does) after this many evaluations.
    #[arg(long, value_name = "K", hide = true)]
    pub stop_after_evals: Option<usize>,
    /// With --replay: how each log is read and its front end (the flags
    /// of `vdbench replay`).
    #[command(flatten)]
    pub log_flags: LogFlags,
}

/// Reads the scenario files, applies `--set`, simulates every (scenario, seed).
fn scenario_groups(args: &TuneArgs, jobs: usize) -> Result<(Vec<TuneGroup>, Vec<GroupDoc>)> {
    let (mut groups, mut docs) = (Vec::new(), Vec::new());
    let seeds: Vec<u64> = (0..args.runs as u64).map(|i| args.seed + i).collect();
    for path in &args.scenarios {
        let group = GroupDoc::edited(&SourceDoc::read(path)?, &args.set, false)?;
        let sc = load_scenario_doc(&group.doc, &group.label)?;
        groups.push(
            tune::simulated_group(&sc.name, &sc.sim, sc.noise, sc.metrics, &seeds, jobs)
                .with_context(|| format!("simulating {}", path.display()))?,
        );
        docs.push(group);
    }
    Ok((groups, docs))
}

/// The groups of `--replay`: the logs opened as `vdbench replay` opens
/// them, with its log flags ([`vdbench_study::tune::replay_groups`]); the
/// estimator base is `--config`'s [estimators] table (or the defaults),
/// with `--set`.
fn replay_groups(args: &TuneArgs, jobs: usize) -> Result<(Vec<TuneGroup>, Vec<GroupDoc>)> {
    let src = match &args.config {
        Some(p) => SourceDoc::read(p)?,
        None => SourceDoc::parse("name = \"replay\"\n", "(replay: default estimators)")?,
    };
    let base = GroupDoc::edited(&src, &args.set, true)?;
    load_scenario_doc(&base.doc, &base.label)?;
    if args.blocks == 0 || (args.blocks > 1 && args.replay.len() != 1) {
        return Err(UsageError("--blocks K (K >= 2) splits exactly one --replay log; several logs are the groups themselves".into()).into());
    }
    let flags = args.log_flags.with_config(args.config.as_deref())?;
    flags.validate()?;
    let mut groups = Vec::new();
    for log in &args.replay {
        let (flags, _) = flags.with_calibration(log)?;
        let params = |log: &Path| ReplayParams {
            log: log.to_path_buf(),
            frontend: flags.frontend_options(log, false),
            ..ReplayParams::default()
        };
        let seeds: Vec<u64> = (0..args.runs as u64).map(|i| args.seed + i).collect();
        groups.extend(tune::replay_groups(&tune::ReplayGroups {
            logs: std::slice::from_ref(log),
            log_options: &flags.log_options(),
            params: &params,
            seeds: &seeds,
            blocks: args.blocks,
            jobs,
        })?);
    }
    let docs = groups.iter().map(|_| base.clone()).collect();
    Ok((groups, docs))
}

/// A progress bar over evaluations; also turns Ctrl-C into the cancel flag.
struct Bar {
    bar: ProgressBar,
    highest: AtomicU64,
    stop_after: Option<usize>,
}

impl Bar {
    fn new(stop_after: Option<usize>) -> Self {
        let bar = ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::stderr());
        let style = ProgressStyle::with_template(
            "tune [{bar:30}] {pos}/{len} runs, {msg}, {per_sec}, ETA {eta}",
        )
        .map(|s| s.progress_chars("=> "))
        .unwrap_or_else(|_| ProgressStyle::default_bar());
        bar.set_style(style);
        Self {
            bar,
            highest: AtomicU64::new(0),
            stop_after,
        }
    }

    fn update(&self, p: &TuneProgress, cancel: &AtomicBool) {
        self.bar.set_length(p.evals_planned as u64);
        let pos = self
            .highest
            .fetch_max(p.evals_done as u64, Ordering::SeqCst)
            .max(p.evals_done as u64);
        self.bar.set_position(pos);
        self.bar.set_message(p.stage.clone());
        if ctrl_c_pressed() || self.stop_after.is_some_and(|k| p.evals_done >= k) {
            cancel.store(true, Ordering::SeqCst);
        }
    }
}

/// Checks the flags clap cannot.
fn check_args(args: &TuneArgs) -> Result<(Objective, FoldPlan, Vec<ParamSpec>, usize)> {
    let objective = Objective::from_str(&args.objective).map_err(|e| UsageError(e.to_string()))?;
    let plan = tune::parse_folds(&args.folds)?;
    if !tune::TUNABLE.contains(&args.estimator.as_str()) {
        return Err(UsageError(format!(
            "--estimator `{}`: expected cascade, naive-ca or ins-ekf (ins-rts shares ins-ekf's parameters)",
            args.estimator
        ))
        .into());
    }
    if args.runs == 0 {
        return Err(UsageError("--runs 0: at least one run per group is needed".into()).into());
    }
    let specs: Vec<ParamSpec> = args
        .params
        .iter()
        .map(|p| parse_param(p, &args.estimator))
        .collect::<std::result::Result<_, _>>()?;
    let jobs = args.jobs.unwrap_or_else(default_jobs);
    if jobs == 0 {
        return Err(UsageError("--jobs 0: at least one worker thread is needed".into()).into());
    }
    Ok((objective, plan, specs, jobs))
}

/// Runs the command.
pub fn run(args: &TuneArgs) -> Result<()> {
    let (objective, folds, specs, jobs) = check_args(args)?;
    let (groups, docs) = if args.replay.is_empty() {
        scenario_groups(args, jobs)?
    } else {
        replay_groups(args, jobs)?
    };
    let params = tune_params(&specs, &args.estimator, &docs[0])?;
    let setup = tune::TuneSetup {
        estimator: &args.estimator,
        objective_text: &args.objective,
        objective,
        folds_text: &args.folds,
        folds,
        runs: args.runs,
        seed: args.seed,
        passes: args.passes,
        jobs,
        store: args.store.clone().unwrap_or_else(|| {
            Path::new("results")
                .join("runs")
                .join("tune")
                .join(&args.estimator)
        }),
        resume: args.resume,
        params,
    };
    let configure = |g: usize, values: &[f64]| {
        let d = &docs[g];
        configure(&d.doc, &d.label, &specs, values, &args.estimator).map_err(|e| format!("{e:#}"))
    };
    tune::check_grids(&setup, groups.len(), &configure, &|i| {
        args.params[i].clone()
    })?;
    let texts: Vec<String> = docs.iter().map(|d| d.doc.to_string()).collect();
    let fingerprint = tune::fingerprint(&setup, &groups, &texts);
    install_ctrl_c();
    let bar = Bar::new(args.stop_after_evals);
    let cancel = AtomicBool::new(false);
    let result = tune::run_tune(&setup, &groups, &configure, fingerprint, &cancel, &|p| {
        bar.update(&p, &cancel)
    });
    bar.bar.finish_and_clear();
    let report = result?;
    let md = tune::markdown(&setup, &groups, &report);
    let head = FragmentHead {
        estimator: &args.estimator,
        objective: &args.objective,
        folds: &args.folds,
        runs: args.runs,
        seed: args.seed,
    };
    let fragment = toml_fragment(&head, &docs[0], &specs, &report)?;
    print!("{md}\n```toml\n{fragment}```\n");
    if let Some(path) = &args.write_to {
        write_atomic(path, fragment.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

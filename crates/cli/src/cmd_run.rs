//! `vdbench run SCENARIO`: simulate one scenario with one seed, run the
//! estimators on the same streams and write the SPEC §6 files.

use anyhow::{Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
use vdbench_cli::UsageError;
use vdbench_config::{self as config, estimators::ESTIMATOR_NAMES, Scenario, SourceDoc};
use vdbench_study::run_files::{Collected, RunFiles};
use vdbench_study::run_mcap::McapSink;
use vdbench_study::run_report;
use vdbench_sweep::coverage::Coverage;
use vdbench_sweep::floor::{floor_applies, floor_skipped};
use vdbench_sweep::stream::Tee;

/// Arguments of `vdbench run`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Writes into the output directory (created if needed; existing files are replaced atomically):
  truth.csv, gnss.csv, imu.csv, truth.tum,
  estimates/<estimator>.csv, estimates/<estimator>.tum,
  metrics.json (with a `crb` block: the true floor and every estimator's efficiency floor²/MSE),
  meta.json (provenance: git revision and dirty flag, rustc, command line, hash of the inputs)

Prints the metrics, the ins-ekf model steady state (what ins-ekf would reach if the motion were
its white-acceleration process) and the floor: the causal Cramér–Rao bound of the run's
deterministic unknowns (initial pose and twist, each forcing piece's Fx, Fy, Mz).

Examples:
  vdbench run scenarios/straight.toml
  vdbench run scenarios/circle.toml --seed 7 --estimators cascade,ins-ekf
  vdbench run scenarios/straight.toml --set gnss.rate_hz=4 \\
      --out /tmp/straight-4hz
  vdbench run scenarios/circle.toml --set sim.duration_s=86400 \\
      --estimators cascade,ins-ekf --write-every 20
  vdbench run scenarios/slalom.toml --mcap slalom.mcap   # open it in Foxglove

Memory does not grow with the run length: samples are written and scored as they are
simulated (ins-rts, an offline smoother, keeps its history and has its own duration limit).
Every estimator's metrics carry `coverage`: the share of the scored span it estimated
(metrics.json lists the gaps); the table says so when the estimators' coverage differs.
Exit status 1 when an estimator's state goes non-finite (its time and state are printed;
the files are still written) or an external estimator fails: the others' files are
written, failed.csv and metrics.json name the failed one.")]
pub struct RunArgs {
    /// Scenario file (TOML; see scenarios/straight.toml for every key).
    #[arg(value_name = "SCENARIO")]
    pub scenario: PathBuf,
    /// Output directory (default: results/runs/NAME/, NAME = the scenario's name).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Seed of every noise stream; the same seed gives the same bits.
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub seed: u64,
    /// Comma-separated estimators to run, replacing the file's estimators.run
    /// (default: the file's list, which defaults to all four).
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub estimators: Option<Vec<String>>,
    /// Override a scenario key before validation (repeatable), e.g.
    /// `--set gnss.rate_hz=2` or `--set metrics.steady_state_window_s=[8,15]`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Also draw the thesis-style figures of this run (keeps every sample in memory).
    #[arg(long)]
    pub plot: bool,
    /// Do not compute the true floor (the causal Cramér–Rao bound;
    /// metrics.json's `crb` then says it was skipped), e.g. to time a run
    /// without it [default: computed up to 1e6 IMU samples]
    #[arg(long)]
    pub no_floor: bool,
    /// Write only every N-th row of each CSV and TUM file (1 = every row), for
    /// long runs; the metrics still use every sample.
    #[arg(long, default_value_t = 1, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub write_every: u64,
    /// Also write the run (truth, GNSS, IMU, every estimator's pose, twist,
    /// covariance and error, the cascade's diagnostics) as an MCAP file for
    /// Foxglove (docs/FOXGLOVE.md), streamed like the CSV files.
    #[arg(long, value_name = "OUT.mcap")]
    pub mcap: Option<PathBuf>,
}

/// Runs the command.
pub fn run(args: &RunArgs) -> Result<()> {
    let scenario = load(args)?;
    if args.plot && !scenario.estimators.iter().any(|e| e.name() == "cascade") {
        return Err(UsageError(
            "--plot draws the cascade's figures: include cascade in --estimators (or estimators.run)"
                .to_string(),
        )
        .into());
    }
    let out_dir = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("results").join("runs").join(&scenario.name));
    let spec = scenario.run_spec();
    let names = vdbench_sweep::output_names(&spec);
    let est_dir = out_dir.join("estimates");
    // An earlier run's metrics.json / failed.csv go first: a run that stops
    // half-way leaves a failed.csv, never the old metrics (issue 26).
    run_report::clear_run_index(&out_dir)?;
    let mut sink = RunFiles::create(&out_dir, &names, args.write_every, args.plot)?;
    let mut mcap = args
        .mcap
        .as_deref()
        .map(|p| McapSink::create(p, &names, spec.noise.gnss_sigma_m).map_err(anyhow::Error::from))
        .transpose()?;
    // The true floor (causal CRB of the run's deterministic unknowns),
    // computed beside the streamed run. An estimator that fails (an
    // external process) does not lose the others' results: its lane is
    // marked and the run exits 1 at the end.
    let want_floor = !args.no_floor && floor_applies(&scenario.sim);
    let (run, floor) = vdbench_sweep::floor::with_floor_beside(
        &spec.scenario,
        spec.metrics.warmup_s,
        want_floor,
        || {
            vdbench_sweep::stream::run_streamed_keep_going(
                &spec,
                args.seed,
                &mut Tee::new(
                    &mut sink,
                    mcap.as_mut().map(|m| m as &mut dyn vdbench_sweep::RunSink),
                ),
            )
        },
    );
    let run = match run.with_context(|| format!("running scenario {}", scenario.name)) {
        Ok(run) => run,
        Err(e) => {
            run_report::mark_run_failed(&out_dir, args.seed, &e);
            return Err(e);
        }
    };
    let failures: Vec<(u64, vdbench_sweep::RunFailure)> = run
        .result
        .failures
        .iter()
        .map(|f| (args.seed, f.clone()))
        .collect();
    let coverage: Vec<(String, Option<Coverage>)> = names
        .iter()
        .cloned()
        .zip(run.lanes.iter().map(|l| l.coverage.clone()))
        .collect();
    let floor = floor
        .transpose()
        .with_context(|| format!("computing the floor of scenario {}", scenario.name))?;
    let (mut files, collected) = sink.commit()?;
    files.extend(mcap.map(McapSink::commit).transpose()?);
    // Provenance (issue 12): code revision, rustc, command line, inputs.
    let provenance = vdbench_cli::provenance::block(&[args.scenario.as_path()], &overrides(args))
        .with_context(|| format!("hashing {}", args.scenario.display()))?;
    let index = run_report::RunIndex {
        scenario: &scenario.name,
        seed: args.seed,
        provenance,
        run: &run,
        coverage: &coverage,
        floor: floor.as_ref(),
        floor_skipped: skip_note(args.no_floor),
    };
    run_report::write_run_index(&out_dir, &index, &mut files)?;
    run_report::write_failed(&out_dir, &failures)?;
    // A failed estimator's (empty) estimates are not kept: failed.csv and
    // metrics.json say it failed.
    let produced: Vec<String> = names
        .iter()
        .filter(|n| !run.result.failed(n))
        .cloned()
        .collect();
    let removed = run_report::remove_stale(&est_dir, &produced)?;
    files.retain(|f| f.exists());
    let mut out = std::io::stdout().lock();
    vdbench_study::run_report::write_summary(
        &mut out,
        &vdbench_study::run_report::RunSummary {
            scenario: &scenario.name,
            seed: args.seed,
            duration_s: scenario.sim.sim.duration_s,
            run: &run,
            coverage: &coverage,
            noise: &scenario.noise,
            floor: floor.as_ref(),
            floor_skipped: skip_note(args.no_floor),
            files: files.len(),
            out_dir: &out_dir,
            removed,
        },
    )?;
    if let Some(c) = &collected {
        draw_figures(args, &scenario, c, &out_dir, &mut out)?;
    }
    if let Some(e) = run_report::failures_error(&failures, &out_dir) {
        return Err(e);
    }
    vdbench_study::run_files::check_finite(&run)
}

/// The provenance's overrides: every `--set` and `--estimators`, as typed.
fn overrides(args: &RunArgs) -> Vec<(String, String)> {
    args.set
        .iter()
        .map(|s| ("--set".to_string(), s.clone()))
        .chain(
            args.estimators
                .iter()
                .map(|e| ("--estimators".to_string(), e.join(","))),
        )
        .collect()
}

/// `--plot`: the cascade's figures of the collected streams, and a line
/// saying where they went.
fn draw_figures(
    args: &RunArgs,
    scenario: &Scenario,
    c: &Collected,
    out_dir: &Path,
    out: &mut impl Write,
) -> Result<()> {
    let fig_dir = out_dir.join("figures");
    let caption = vdbench_study::figures::caption(
        &format!("vdbench run {}", args.scenario.display()),
        &scenario.name,
        &scenario.estimator_params.cascade,
        &scenario.noise,
        args.seed,
    );
    let view = vdbench_study::figures::RunView {
        truth: &c.truth,
        gnss: &c.gnss,
        imu: &c.imu,
        estimates: &c.estimates,
        caption: &caption,
    };
    let figs = vdbench_study::figures::run_figures(&fig_dir, &view)
        .with_context(|| format!("drawing figures into {}", fig_dir.display()))?;
    writeln!(
        out,
        "drew {} figures (PNG + SVG) in {}",
        figs.len(),
        fig_dir.display()
    )?;
    Ok(())
}

/// Loads the scenario, applying `--set` and then `--estimators` (as an
/// `estimators.run` override) so that both are validated exactly like keys
/// written in the file.
fn load(args: &RunArgs) -> Result<Scenario> {
    let src = SourceDoc::read(&args.scenario)?;
    let mut assignments = args.set.clone();
    if let Some(names) = &args.estimators {
        let external = config::external::declared_names(&src);
        for n in names {
            if !ESTIMATOR_NAMES.contains(&n.as_str()) && !external.contains(n) {
                let mut allowed: Vec<&str> = ESTIMATOR_NAMES.to_vec();
                allowed.extend(external.iter().map(String::as_str));
                return Err(UsageError(format!(
                    "--estimators: unknown estimator `{n}`; allowed: {} (and names declared in \
                     [estimators.external.<name>])",
                    allowed.join(", ")
                ))
                .into());
            }
        }
        let quoted: Vec<String> = names.iter().map(|n| format!("{n:?}")).collect();
        assignments.push(format!("estimators.run=[{}]", quoted.join(", ")));
    }
    Ok(config::load_scenario_with_overrides(&src, &assignments)?)
}

/// Why the run has no floor: asked (`--no-floor`) or too long.
fn skip_note(asked: bool) -> String {
    if asked {
        "not computed (--no-floor)".into()
    } else {
        floor_skipped()
    }
}

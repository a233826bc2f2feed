//! `vdbench calibrate-bias SCENARIO`: the open-loop velocity bias β
//! (SPEC §3.3) that minimises the cascade's velocity RMSE, with a
//! confidence interval, compared with the thesis's 1.35 (thesis §4.1.2).
//! The search and its statistics are [`vdbench_study::calibrate`]; this
//! module loads the scenario (with `--set` overrides and each β), shows
//! progress and prints or writes the result.

use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use anyhow::Result;
use vdbench_study::calibrate::{
    calibrate as calibrate_with, check, planned_runs, report, write_files, Calibration,
    CalibrationParams, CalibrationProgress,
};
use vdbench_sweep::table::format_f64;

use crate::progress::{default_jobs, RunProgress};
use vdbench_config::{self as config, SourceDoc};

/// Arguments of `vdbench calibrate-bias`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = "\
Prints the grid (β, velocity RMSE and steady-state ratio with 95 % CIs), the
golden-section steps, β* with its bootstrap CI and the comparison with the
thesis's 1.35. With --out DIR also writes DIR/calibration.csv and .json.

Examples:
  vdbench calibrate-bias scenarios/forward_backward_forward.toml --jobs 2
  vdbench calibrate-bias scenarios/straight.toml --runs 50 \\
      --set gnss.rate_hz=2")]
pub struct CalibrateArgs {
    /// Scenario file (its cascade parameters are the starting point).
    #[arg(value_name = "SCENARIO")]
    pub scenario: PathBuf,
    /// Monte Carlo runs per β (seeds SEED … SEED + N − 1 for every β).
    #[arg(long, default_value_t = 200, value_name = "N")]
    pub runs: usize,
    /// Seed of run 0.
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub seed: u64,
    /// Worker threads [default: the number of CPUs]; results do not depend on it.
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Override a scenario key (repeatable), as for `run`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Width of the final golden-section bracket.
    #[arg(long, default_value_t = 0.005, value_name = "Δβ")]
    pub tolerance: f64,
    /// Also write calibration.csv and calibration.json here.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

impl CalibrationProgress for RunProgress {
    fn update(&self, p: vdbench_sweep::Progress, cancel: &AtomicBool) {
        RunProgress::update(self, p, cancel);
    }
    fn advance(&self, runs: u64) {
        RunProgress::advance(self, runs);
    }
    fn extend(&self, runs: u64) {
        RunProgress::extend(self, runs);
    }
    fn finish(&self) {
        RunProgress::finish(self);
    }
}

/// Runs the calibration on the scenario file with `set` overrides.
pub fn calibrate(args: &CalibrateArgs) -> Result<Calibration> {
    let params = CalibrationParams {
        runs: args.runs,
        seed: args.seed,
        jobs: args.jobs.unwrap_or_else(default_jobs),
        tolerance: args.tolerance,
    };
    check(&params)?;
    let src = SourceDoc::read(&args.scenario)?;
    let spec_for = |beta: f64| -> Result<(String, vdbench_sweep::RunSpec)> {
        let mut set = args.set.clone();
        set.push("estimators.run=[\"cascade\"]".into());
        set.push(format!(
            "{}={}",
            vdbench_estimator::registry::CASCADE_BETA_KEY,
            format_f64(beta)
        ));
        let sc = config::load_scenario_with_overrides(&src, &set)?;
        Ok((sc.name.clone(), sc.run_spec()))
    };
    let display = RunProgress::new("calibrate-bias", planned_runs(&params), None);
    calibrate_with(&params, &spec_for, &display)
}

/// Runs the command.
pub fn run(args: &CalibrateArgs) -> Result<()> {
    let c = calibrate(args)?;
    let mut out = std::io::stdout().lock();
    out.write_all(report(&c, args.tolerance).as_bytes())?;
    if let Some(dir) = &args.out {
        let files = write_files(&c, dir)?;
        writeln!(out, "wrote {} files to {}", files.len(), dir.display())?;
    }
    Ok(())
}

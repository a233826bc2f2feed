//! `vdbench`: a workbench for state estimation on velocity-denied planar
//! robots (GNSS + IMU only). See SPEC §6 for the commands and files.
//!
//! This file only parses arguments and dispatches. Each subcommand lives in
//! its own `cmd_<name>.rs` with an `Args` struct (clap derive) and a
//! `run(&Args) -> anyhow::Result<()>`; adding one is a `mod` line, a variant
//! of [`Command`] and a match arm.
#![warn(missing_docs)]

mod cmd_check;
mod cmd_run;

use clap::{Parser, Subcommand};
use std::io::Write;
use std::process::ExitCode;

const EXAMPLES: &str = "\
Examples:
  vdbench check scenarios/*.toml
  vdbench run scenarios/straight.toml
  vdbench run scenarios/circle.toml --seed 7 --estimators cascade,ins-ekf \\
      --out /tmp/circle
  vdbench run scenarios/straight.toml --set gnss.rate_hz=4 \\
      --set estimators.cascade.beta=1.35
  vdbench score my_filter.tum --truth results/runs/straight
  vdbench run examples/external/cv_kf.toml   # Python, docs/PROTOCOL.md
  vdbench allan ../shared/data/rtklibexplorer_drive_0708 --static   # IMU noise
  vdbench tune scenarios/slalom.toml scenarios/circle.toml --estimator cascade \\
      --set 'estimators.cascade.body_q.jerk_psd=[0.003,0.003,1e-6]' \\
      --param 'body_q.jerk_psd[2]=log:1e-8..1e2:11'

Exit status: 0 success, 2 invalid input (arguments, scenario files), 1 other failures.";

/// State estimation workbench for velocity-denied robots (GNSS + IMU only).
///
/// Simulates a planar robot, runs the cascading dual-frame estimator of
/// Yamamoto (2019) next to textbook baselines, and scores them against truth.
#[derive(Debug, Parser)]
#[command(name = "vdbench", version, after_help = EXAMPLES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
enum Command {
    /// Simulate a scenario, run the estimators and write CSV, TUM and metrics files.
    Run(cmd_run::RunArgs),
    /// Validate scenario files without running anything.
    Check(cmd_check::CheckArgs),
    /// Regenerate every thesis figure (SPEC §8) into <OUT>/figures/.
    Reproduce(vdbench_cli::cmd_reproduce::ReproduceArgs),
    /// Run a Monte Carlo parameter sweep: tables with 95 % CIs, paired differences, plots.
    Sweep(vdbench_cli::cmd_sweep::SweepArgs),
    /// Find the open-loop velocity bias β that minimises the cascade's velocity RMSE.
    CalibrateBias(vdbench_cli::cmd_calibrate::CalibrateArgs),
    /// Write results/CLAIMS.md: the SPEC §8 claims tested against the sweep tables.
    Claims(vdbench_cli::cmd_claims::ClaimsArgs),
    /// Replay a recorded GNSS + IMU log: run the estimators on it, scored against its RTK reference.
    Replay(Box<vdbench_cli::cmd_replay::ReplayArgs>),
    /// Write results/ROBUSTNESS.md: every estimator under GNSS outages, outliers, GNSS drift and an IMU bias step.
    Robustness(vdbench_cli::cmd_robustness::RobustnessArgs),
    /// Score any trajectory (TUM or CSV) against a run's truth or a replay's reference.
    Score(Box<vdbench_cli::cmd_score::ScoreArgs>),
    /// Tune an estimator's noise parameters by coordinate search with cross-validation.
    Tune(Box<vdbench_cli::cmd_tune::TuneArgs>),
    /// IMU noise from data: Allan deviation per axis, white noise, bias instability, random walk, a Kalibr imu.yaml.
    Allan(vdbench_cli::cmd_allan::AllanArgs),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // --help and --version are "errors" that exit 0; usage errors exit 2.
            // `print` reports a failed write as an error, never a panic.
            let _ = e.print();
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    let result = match &cli.command {
        Command::Run(args) => cmd_run::run(args),
        Command::Check(args) => cmd_check::run(args),
        Command::Reproduce(args) => vdbench_cli::cmd_reproduce::run(args),
        Command::Sweep(args) => vdbench_cli::cmd_sweep::run(args),
        Command::CalibrateBias(args) => vdbench_cli::cmd_calibrate::run(args),
        Command::Claims(args) => vdbench_cli::cmd_claims::run(args),
        Command::Replay(args) => vdbench_cli::cmd_replay::run(args),
        Command::Robustness(args) => vdbench_cli::cmd_robustness::run(args),
        Command::Score(args) => vdbench_cli::cmd_score::run(args),
        Command::Tune(args) => vdbench_cli::cmd_tune::run(args),
        Command::Allan(args) => vdbench_cli::cmd_allan::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS, // `vdbench … | head`
        Err(e) => {
            // Never panic on a failed stderr (`2>/dev/full`): the exit status
            // still says what happened.
            let _ = writeln!(std::io::stderr(), "error: {e:#}");
            ExitCode::from(exit_code(&e))
        }
    }
}

/// 2 when the user's input is at fault (a config error anywhere in the
/// chain), 1 otherwise (IO, simulation failures).
fn exit_code(e: &anyhow::Error) -> u8 {
    let input = e.chain().any(|c| {
        c.downcast_ref::<vdbench_config::ConfigError>().is_some()
            || c.downcast_ref::<vdbench_cli::UsageError>().is_some()
    });
    if input {
        2
    } else {
        1
    }
}

fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

//! `vdbench robustness`: writes results/ROBUSTNESS.md, every estimator and
//! its gated / outage-honest variants under GNSS and IMU faults
//! ([`vdbench_study::robustness`]).

use std::io::Write as _;
use std::path::PathBuf;

use anyhow::{bail, Result};
use vdbench_study::robustness::{write_report, RobustnessConfig};

/// Arguments of `vdbench robustness`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = "\
Runs the thesis scenarios straight and circle (stretched to 240 s) under a
30 s and a 120 s GNSS outage, 5 % x 50 m outliers, Gauss-Markov GNSS error
and an IMU bias step, for every estimator and the gated / outage-honest
variants, and writes the Markdown report. Same seeds, same bytes, any --jobs.

Examples:
  vdbench robustness          # 100 seeds -> results/ROBUSTNESS.md
  vdbench robustness --seeds 5 --out /tmp/robustness.md --jobs 2")]
pub struct RobustnessArgs {
    /// The report to write.
    #[arg(long, default_value = "results/ROBUSTNESS.md", value_name = "FILE")]
    pub out: PathBuf,
    /// Seeds per (scenario, fault) cell, from --first-seed on (1..=100000).
    #[arg(long, default_value_t = 100, value_name = "N")]
    pub seeds: u64,
    /// First seed.
    #[arg(long, default_value_t = 1, value_name = "SEED")]
    pub first_seed: u64,
    /// Worker threads (the report does not depend on it).
    #[arg(long, default_value_t = 2, value_name = "N")]
    pub jobs: usize,
}

/// Runs the command.
pub fn run(args: &RobustnessArgs) -> Result<()> {
    if !(1..=100_000).contains(&args.seeds) {
        bail!(vdbench_study::UsageError(format!(
            "--seeds {}: allowed 1..=100000",
            args.seeds
        )));
    }
    if args.first_seed.checked_add(args.seeds).is_none() {
        bail!(vdbench_study::UsageError(format!(
            "--first-seed {}: the last seed would overflow",
            args.first_seed
        )));
    }
    let cfg = RobustnessConfig {
        seeds: args.seeds,
        first_seed: args.first_seed,
        jobs: args.jobs,
        ..RobustnessConfig::default()
    };
    let mut command = String::from("vdbench robustness");
    if args.seeds != 100 {
        command += &format!(" --seeds {}", args.seeds);
    }
    if args.first_seed != 1 {
        command += &format!(" --first-seed {}", args.first_seed);
    }
    write_report(&cfg, &args.out, &command)?;
    writeln!(std::io::stdout(), "wrote {}", args.out.display())?;
    Ok(())
}

//! `vdbench claims`: writes results/CLAIMS.md, the SPEC §8 claims judged
//! against the sweep tables by the rules of [`vdbench_study::claims`].

use std::path::PathBuf;

use anyhow::Result;
use vdbench_study::claims::write_claims;

/// Arguments of `vdbench claims`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = "\
Reads <TABLES>/<sweep>/table.csv, paired.csv and axis_paired.csv as written by
`vdbench sweep` and writes the claims report.

Example:
  vdbench claims --tables results/tables --out results/CLAIMS.md")]
pub struct ClaimsArgs {
    /// Folder with one sub-folder of tables per sweep.
    #[arg(long, default_value = "results/tables", value_name = "DIR")]
    pub tables: PathBuf,
    /// The report to write.
    #[arg(long, default_value = "results/CLAIMS.md", value_name = "FILE")]
    pub out: PathBuf,
}

/// Runs the command.
pub fn run(args: &ClaimsArgs) -> Result<()> {
    write_claims(&args.tables, &args.out)?;
    println!("wrote {}", args.out.display());
    Ok(())
}

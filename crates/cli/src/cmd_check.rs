//! `vdbench check FILE…`: validate configuration files without running
//! anything (SPEC §6).
//!
//! The kind of file is read from its content, not its name: a file with a
//! top-level `base` key is a sweep file (SPEC §7: "a sweep file names a base
//! scenario"); anything else is a scenario.

use anyhow::Result;
use std::io::Write;
use std::path::PathBuf;
use vdbench_cli::UsageError;
use vdbench_config::sweepfile;
use vdbench_config::{self as config, SourceDoc};
use vdbench_sweep::cost::{RunCost, LIMIT_MIB, LIMIT_S};

/// Arguments of `vdbench check`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "A scenario's line ends with the estimated cost of `vdbench run` (peak memory, wall time on \
2 cores, from the measurements in BENCHMARKS.md); a run estimated above 2048 MiB or 10 min is refused \
unless --allow-large.\n\nExamples:\n  vdbench check scenarios/straight.toml\n  vdbench check scenarios/*.toml\n  \
vdbench check scenarios/straight.toml --set gnss.rate_hz=4\n  vdbench check scenarios/circle.toml \
--set sim.duration_s=50000 \\\n      --set sim.dt_s=0.00005 --set 'estimators.run=[\"cascade\"]' --allow-large"
)]
pub struct CheckArgs {
    /// Scenario or sweep files to validate; every error names file, line, column and key.
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// Override a scenario key before validation (repeatable), as for `run`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Accept a scenario whose run is estimated above 2048 MiB or 10 min.
    #[arg(long)]
    pub allow_large: bool,
}

/// What a configuration file is, read from its content.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    /// A scenario file (SPEC §7).
    Scenario,
    /// A sweep file: it names a `base` scenario.
    Sweep,
}

/// Classifies a parsed file by its top-level keys.
pub fn file_kind(src: &SourceDoc) -> FileKind {
    if src.document().as_table().contains_key("base") {
        FileKind::Sweep
    } else {
        FileKind::Scenario
    }
}

/// Checks every file, printing one line per valid file and one error per
/// invalid one; fails (exit 2) if any file is invalid.
pub fn run(args: &CheckArgs) -> Result<()> {
    let mut out = std::io::stdout().lock();
    if let [only] = args.files.as_slice() {
        let line = check_one(only, &args.set, args.allow_large)?;
        writeln!(out, "{line}")?;
        return Ok(());
    }
    let mut invalid = 0;
    for path in &args.files {
        match check_one(path, &args.set, args.allow_large) {
            Ok(line) => writeln!(out, "{line}")?,
            Err(e) => {
                // The exit status already says "invalid" if stderr fails too.
                let _ = writeln!(std::io::stderr(), "error: {e:#}");
                invalid += 1;
            }
        }
    }
    if invalid == 0 {
        Ok(())
    } else {
        Err(UsageError(format!(
            "{invalid} of {} files are invalid",
            args.files.len()
        ))
        .into())
    }
}

fn check_one(path: &std::path::Path, set: &[String], allow_large: bool) -> Result<String> {
    let src = SourceDoc::read(path)?;
    match file_kind(&src) {
        FileKind::Scenario => {
            let s = config::load_scenario_with_overrides(&src, set)?;
            let keeps_whole_run = s.estimators.iter().any(|e| e.is_offline());
            let cost = RunCost::estimate(&s.sim, keeps_whole_run);
            if cost.is_large() && !allow_large {
                return Err(UsageError(format!(
                    "{}: the run is estimated at {:.0} MiB and {:.0} s ({}), above the limit of \
                     {LIMIT_MIB:.0} MiB or {LIMIT_S:.0} s: shorten sim.duration_s, raise sim.dt_s \
                     or leave out ins-rts (it keeps the whole run), or pass --allow-large",
                    src.file(),
                    cost.peak_mib,
                    cost.wall_s,
                    cost.describe()
                ))
                .into());
            }
            Ok(format!(
                "{}: ok: {}; {}",
                src.file(),
                summary(&s),
                cost.describe()
            ))
        }
        FileKind::Sweep => {
            if !set.is_empty() {
                return Err(UsageError(format!(
                    "{}: --set applies to scenario files; a sweep file sets its values in `set` and its axes",
                    src.file()
                ))
                .into());
            }
            let dir = path.parent().unwrap_or(std::path::Path::new(""));
            let stem = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let plan = sweepfile::load_sweep_source(&src, dir, &stem, &Default::default())
                .map_err(sweepfile::SweepError::into_anyhow)?;
            let axes: Vec<String> = plan
                .axes
                .iter()
                .map(|a| format!("{} ({} values)", a.column, a.values.len()))
                .collect();
            Ok(format!(
                "{}: ok: sweep \"{}\" on {}, {} cells × {} runs; axes {}; estimators {}",
                src.file(),
                plan.name,
                plan.base.display(),
                plan.cells.len(),
                plan.runs,
                if axes.is_empty() {
                    "none".to_string()
                } else {
                    axes.join(", ")
                },
                plan.estimators.join(", ")
            ))
        }
    }
}

/// One line describing a valid scenario.
fn summary(s: &config::Scenario) -> String {
    let names: Vec<&str> = s.estimators.iter().map(|e| e.name()).collect();
    let g = &s.sim.gnss;
    let mut extras = Vec::new();
    if g.gauss_markov.is_some() {
        extras.push("Gauss–Markov".to_string());
    }
    if !g.outages.is_empty() {
        extras.push(format!("{} outage(s)", g.outages.len()));
    }
    if g.outliers.is_some() {
        extras.push("outliers".to_string());
    }
    if s.sim.imu.bias.is_some() {
        extras.push("IMU bias".to_string());
    }
    format!(
        "scenario \"{}\", {} s, {} forcing segment(s), GNSS {} Hz σ {} m, IMU {} Hz{}; estimators {}",
        s.name,
        s.sim.sim.duration_s,
        s.sim.forcing.len(),
        g.rate_hz,
        g.sigma_m,
        s.sim.imu.rate_hz,
        if extras.is_empty() {
            String::new()
        } else {
            format!(" (+ {})", extras.join(", "))
        },
        names.join(", ")
    )
}

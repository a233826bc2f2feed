//! `vdbench reproduce`: every thesis figure of SPEC §8 from the bundled
//! scenarios, with one command.
//!
//! The table of figures, their drawing and the sequence (figures, then
//! the sweep step with its constants) are in [`vdbench_study::reproduce`]
//! ([`FIGURES`](vdbench_study::reproduce::FIGURES),
//! [`sequence`](vdbench_study::reproduce::sequence)); this module parses
//! the flags and loads each figure's variant — the scenario file edited
//! through the config API ([`config::load_scenario_with_overrides`]), so it
//! is validated exactly as a user's `vdbench run --set …` would be ([`load`]).
//! Figures land in `<out>/figures/<stem>.png` and `.svg`.
//!
//! `reproduce` has a second step: the sweep tables, sweep plots and
//! CLAIMS.md ([`vdbench_study::reproduce::sequence::sweep_step`], the
//! binary's sweeps through [`crate::cmd_sweep::ReproduceHost`]). It is a
//! [`SweepStep`] passed to [`run_with`], so the figures can be drawn
//! without it (tests, `--part figures`).

use std::io::Write as _;
use std::path::{Path, PathBuf};

use vdbench_study::reproduce::sequence::{reproduce, FigureScenario, ReproduceOptions};
use vdbench_study::reproduce::{select, FigureSpec, RUN_ESTIMATORS};

use crate::UsageError;
use vdbench_config::{self as config, SourceDoc};

/// Loads a figure's variant through the config API: its scenario file
/// with the figure's overrides and [`RUN_ESTIMATORS`].
pub fn load(
    spec: &'static FigureSpec,
    scenarios_dir: &Path,
) -> Result<FigureScenario, Box<dyn std::error::Error + Send + Sync>> {
    let src = SourceDoc::read(&scenarios_dir.join(spec.scenario_file))?;
    let mut assignments: Vec<String> = spec.overrides.iter().map(|s| s.to_string()).collect();
    assignments.push(RUN_ESTIMATORS.to_string());
    let sc = config::load_scenario_with_overrides(&src, &assignments)?;
    Ok(FigureScenario {
        name: sc.name.clone(),
        cascade: sc.estimator_params.cascade.clone(),
        noise: sc.noise,
        run: sc.run_spec(),
    })
}

/// The second step of `reproduce`: sweep tables, sweep plots and CLAIMS.md.
/// It gets the output root (`--out`) and a progress sink (one line per
/// item, printed on stderr). [`run`] passes
/// [`vdbench_study::reproduce::sequence::sweep_step`] over `<scenarios>/sweeps/`.
pub type SweepStep<'a> = &'a dyn Fn(&Path, &mut dyn FnMut(&str)) -> anyhow::Result<()>;

/// Which steps `reproduce` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Part {
    /// The figures, then the sweeps and CLAIMS.md.
    All,
    /// The thesis figures only.
    Figures,
    /// The sweep tables, sweep plots and CLAIMS.md only.
    Sweeps,
}

impl Part {
    fn figures(self) -> bool {
        matches!(self, Self::All | Self::Figures)
    }

    fn sweeps(self) -> bool {
        matches!(self, Self::All | Self::Sweeps)
    }
}

/// Arguments of `vdbench reproduce`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = "\
Writes <out>/figures/figNN_<name>.png and .svg for thesis figures 7, 8, 9 and
11–30 (SPEC §8), each captioned with its scenario, estimator settings and seed
(results/README.md says what each figure shows), and <out>/figures/readings.md:
the numbers results/README.md quotes, computed from the plotted series (ranges,
means and deviations over stated windows, fitted circles). Then it runs every
sweep file in <scenarios>/sweeps/ into <out>/tables/ and writes <out>/CLAIMS.md.

Examples:
  vdbench reproduce
  vdbench reproduce --part figures --out /tmp/r
  vdbench reproduce --out /tmp/r --only 12,14,15,16 --seed 7")]
pub struct ReproduceArgs {
    /// Output root: <OUT>/figures/, <OUT>/tables/, <OUT>/CLAIMS.md.
    #[arg(long, default_value = "results", value_name = "DIR")]
    pub out: PathBuf,
    /// Seed of every figure's run.
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub seed: u64,
    /// Directory with the bundled scenario files (and their sweeps/).
    #[arg(long, default_value = "scenarios", value_name = "DIR")]
    pub scenarios: PathBuf,
    /// Which steps to run.
    #[arg(long, value_enum, default_value_t = Part::All)]
    pub part: Part,
    /// Comma-separated thesis figure numbers to draw (e.g. 11,12,13); the
    /// sweep step is skipped when given [default: every figure].
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub only: Option<Vec<u32>>,
    /// Worker threads of the sweep step [default: the number of CPUs].
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
}

/// Runs the command: the figures, then the sweep step of the sweep
/// module ([`vdbench_study::reproduce::sequence::sweep_step`]).
pub fn run(args: &ReproduceArgs) -> anyhow::Result<()> {
    let jobs = args.jobs.unwrap_or_else(crate::progress::default_jobs);
    if jobs == 0 {
        return Err(UsageError("--jobs 0: at least one worker thread is needed".into()).into());
    }
    let sweeps_dir = args.scenarios.join("sweeps");
    let step = move |out: &Path, progress: &mut dyn FnMut(&str)| {
        vdbench_study::reproduce::sequence::sweep_step(
            &sweeps_dir,
            out,
            jobs,
            &crate::cmd_sweep::ReproduceHost { jobs },
            progress,
        )
    };
    run_with(args, Some(&step))
}

/// Runs the figures (unless `--part sweeps`), then `sweeps` (unless
/// `--part figures` or `--only`); without a sweep step it says that none
/// ran.
pub fn run_with(args: &ReproduceArgs, sweeps: Option<SweepStep>) -> anyhow::Result<()> {
    if let Err(e) = select(args.only.as_deref()) {
        return Err(UsageError(format!("--only: {e}")).into());
    }
    if args.only.is_some() && args.part == Part::Sweeps {
        return Err(UsageError(
            "--only selects figures; it cannot be combined with --part sweeps".into(),
        )
        .into());
    }
    // Progress is informational: a failed stderr must not panic or stop the work.
    let mut progress = |line: &str| {
        let _ = writeln!(std::io::stderr(), "{line}");
    };
    if args.part.figures() {
        let opts = ReproduceOptions {
            scenarios_dir: args.scenarios.clone(),
            seed: args.seed,
            only: args.only.clone(),
        };
        let files = reproduce(&args.out, &opts, &load, &mut progress)?;
        writeln!(
            std::io::stdout(),
            "wrote {} figures ({} files) to {}",
            files.len(),
            2 * files.len(),
            args.out.join("figures").display()
        )?;
    }
    if args.part.sweeps() && args.only.is_none() {
        match sweeps {
            Some(step) => step(&args.out, &mut progress)?,
            None => {
                let _ = writeln!(
                    std::io::stderr(),
                    "note: no sweep step in this build; only the figures were written"
                );
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every variant loads through the real config API from the bundled
    /// files and carries the setting its figure is about.
    #[test]
    fn every_variant_loads_with_its_setting() {
        use vdbench_estimator::cascade::IterationRate;
        use vdbench_estimator::gain::ProfileKind;
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        for spec in vdbench_study::reproduce::FIGURES {
            let src = SourceDoc::read(&dir.join(spec.scenario_file)).unwrap();
            let mut set: Vec<String> = spec.overrides.iter().map(|s| s.to_string()).collect();
            set.push(RUN_ESTIMATORS.to_string());
            let sc = config::load_scenario_with_overrides(&src, &set)
                .unwrap_or_else(|e| panic!("{}: {e:#?}", spec.stem));
            assert!(load(spec, &dir).is_ok(), "{}", spec.stem);
            let names: Vec<&str> = sc.estimators.iter().map(|e| e.name()).collect();
            assert_eq!(names, ["cascade", "ins-ekf"], "{}", spec.stem);
            let c = &sc.estimator_params.cascade;
            let expect_beta = if spec.number >= 23 { 1.35 } else { 1.0 };
            assert_eq!(c.beta.get(), expect_beta, "{}", spec.stem);
            // Figures 14–16 vary the GNSS rate, 17–19 the ring length n.
            let (expect_rate, expect_n) = match spec.number {
                14 => (2.0, 2),
                15 => (4.0, 2),
                16 => (8.0, 2),
                17 => (1.0, 4),
                18 => (1.0, 8),
                19 => (1.0, 16),
                _ => (1.0, 2),
            };
            assert_eq!(c.n, expect_n, "{}", spec.stem);
            assert_eq!(sc.sim.gnss.rate_hz, expect_rate, "{}", spec.stem);
            assert_eq!(sc.noise.gnss_rate_hz, expect_rate, "{}", spec.stem);
            let expect_kind = match spec.number {
                7 | 8 => ProfileKind::None,
                28..=30 => ProfileKind::Binary,
                _ => ProfileKind::Sliding,
            };
            assert_eq!(c.gnss_gain.kind, expect_kind, "{}", spec.stem);
            let expect_iter = if spec.number == 8 {
                IterationRate::Gnss
            } else {
                IterationRate::Imu
            };
            assert_eq!(c.rate, expect_iter, "{}", spec.stem);
        }
    }
}

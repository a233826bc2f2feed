//! `vdbench reproduce`: every thesis figure of SPEC §8 from the bundled
//! scenarios, with one command.
//!
//! The table of figures and their drawing are in [`vdbench_study::reproduce`]
//! ([`FIGURES`](vdbench_study::reproduce::FIGURES), [`draw`]); this module loads each figure's variant — the
//! scenario file edited through the config API
//! ([`config::load_scenario_with_overrides`]), so it is validated exactly as
//! a user's `vdbench run --set …` would be — runs it, and prints one progress
//! line per figure. Figures land in `<out>/figures/<stem>.png` and `.svg`.
//!
//! `reproduce` has a second step: the sweep tables, sweep plots and
//! CLAIMS.md ([`crate::cmd_sweep::reproduce_sweeps`]). It is a [`SweepStep`]
//! passed to [`run_with`], so the figures can be drawn without it (tests,
//! `--part figures`).

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use vdbench_plot::FigureFiles;
use vdbench_study::figures::readings;
use vdbench_study::figures::FigureError;
use vdbench_study::reproduce::{
    draw, FigureKind, FigureSource, FigureSpec, UnknownFigure, RUN_ESTIMATORS,
};
use vdbench_sweep::pipeline::{run_once_with_traces, PipelineError, RunTraces};

use crate::UsageError;
use vdbench_config::{self as config, ConfigError, Scenario, SourceDoc};

/// Where `reproduce` reads from and what it draws.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReproduceOptions {
    /// Directory with the bundled scenario files (default `scenarios`).
    pub scenarios_dir: PathBuf,
    /// Seed of every run (default 1).
    pub seed: u64,
    /// Only these thesis figure numbers (`None`: all of [`FIGURES`](vdbench_study::reproduce::FIGURES)).
    pub only: Option<Vec<u32>>,
}

impl Default for ReproduceOptions {
    fn default() -> Self {
        Self {
            scenarios_dir: PathBuf::from("scenarios"),
            seed: 1,
            only: None,
        }
    }
}

/// Why a figure could not be reproduced. Each variant names the figure.
///
/// Large (it carries a [`ConfigError`] by value), and deliberately not
/// boxed: `main` finds the [`ConfigError`] in the error chain by downcasting
/// to choose exit status 2, which a `Box<ConfigError>` source would hide.
/// The error path runs once per command, so the size costs nothing.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReproduceError {
    /// `only` asked for a figure number that is not in [`FIGURES`](vdbench_study::reproduce::FIGURES).
    #[error(transparent)]
    UnknownFigure(#[from] UnknownFigure),
    /// The scenario file (with the figure's overrides) did not load.
    #[error("fig {number} ({stem})")]
    Config {
        /// Thesis figure number.
        number: u32,
        /// File stem.
        stem: &'static str,
        /// The loader's error (file, line, column, key).
        #[source]
        source: ConfigError,
    },
    /// Simulating or running the estimators failed.
    #[error("fig {number} ({stem}): running scenario {scenario}")]
    Run {
        /// Thesis figure number.
        number: u32,
        /// File stem.
        stem: &'static str,
        /// Scenario name.
        scenario: String,
        /// The pipeline's error.
        #[source]
        source: PipelineError,
    },
    /// Drawing the figure failed.
    #[error("fig {number} ({stem}): drawing")]
    Figure {
        /// Thesis figure number.
        number: u32,
        /// File stem.
        stem: &'static str,
        /// The figure module's error.
        #[source]
        source: FigureError,
    },
    /// The output directory could not be created, or `readings.md` not
    /// written.
    #[error("writing {path:?}")]
    Io {
        /// The directory.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

/// The run a figure comes from (figures with equal keys share one run).
#[derive(Debug, Clone, PartialEq, Eq)]
struct RunKey {
    scenario_file: &'static str,
    overrides: &'static [&'static str],
}

/// A loaded scenario and, except for the gain figure, its run.
struct Loaded {
    key: RunKey,
    scenario: Scenario,
    traces: Option<RunTraces>,
}

/// The specs `only` selects, in table order; an unknown number is an error.
#[allow(clippy::result_large_err)] // see ReproduceError
pub fn select(only: Option<&[u32]>) -> Result<Vec<&'static FigureSpec>, ReproduceError> {
    Ok(vdbench_study::reproduce::select(only)?)
}

#[allow(clippy::result_large_err)] // see ReproduceError
fn load(spec: &'static FigureSpec, opts: &ReproduceOptions) -> Result<Scenario, ReproduceError> {
    let cfg_err = |source| ReproduceError::Config {
        number: spec.number,
        stem: spec.stem,
        source,
    };
    let src = SourceDoc::read(&opts.scenarios_dir.join(spec.scenario_file)).map_err(cfg_err)?;
    let mut assignments: Vec<String> = spec.overrides.iter().map(|s| s.to_string()).collect();
    assignments.push(RUN_ESTIMATORS.to_string());
    config::load_scenario_with_overrides(&src, &assignments).map_err(cfg_err)
}

/// Regenerates the thesis figures of SPEC §8 ([`FIGURES`](vdbench_study::reproduce::FIGURES), or those in
/// `opts.only`) into `<out>/figures/` as PNG + SVG, calling `progress` with
/// one line per figure, then writes the numbers read off them
/// ([`readings`]) to `<out>/figures/readings.md` (atomically). Returns the
/// figure files written, in table order.
///
/// Deterministic: the same seed and scenario files give the same figures
/// and the same readings.md bytes.
#[allow(clippy::result_large_err)] // see ReproduceError
pub fn reproduce(
    out: &Path,
    opts: &ReproduceOptions,
    progress: &mut dyn FnMut(&str),
) -> Result<Vec<FigureFiles>, ReproduceError> {
    let specs = select(opts.only.as_deref())?;
    let dir = out.join("figures");
    std::fs::create_dir_all(&dir).map_err(|source| ReproduceError::Io {
        path: dir.clone(),
        source,
    })?;
    let mut written = Vec::with_capacity(specs.len());
    let mut table = Vec::new();
    let mut current: Option<Loaded> = None;
    for (i, spec) in specs.iter().enumerate() {
        let started = Instant::now();
        let key = RunKey {
            scenario_file: spec.scenario_file,
            overrides: spec.overrides,
        };
        let needs_run = spec.kind != FigureKind::Gain;
        let reuse = current
            .as_ref()
            .is_some_and(|c| c.key == key && (c.traces.is_some() || !needs_run));
        if !reuse {
            let scenario = load(spec, opts)?;
            let traces = if needs_run {
                Some(
                    run_once_with_traces(&scenario.run_spec(), opts.seed).map_err(|source| {
                        ReproduceError::Run {
                            number: spec.number,
                            stem: spec.stem,
                            scenario: scenario.name.clone(),
                            source,
                        }
                    })?,
                )
            } else {
                None
            };
            current = Some(Loaded {
                key,
                scenario,
                traces,
            });
        }
        let loaded = current.as_ref().expect("loaded above");
        let src = FigureSource {
            scenario_name: &loaded.scenario.name,
            cascade: &loaded.scenario.estimator_params.cascade,
            noise: &loaded.scenario.noise,
            traces: loaded.traces.as_ref(),
        };
        let files = draw(spec, &src, &dir.join(spec.stem), opts.seed).map_err(|source| {
            ReproduceError::Figure {
                number: spec.number,
                stem: spec.stem,
                source,
            }
        })?;
        table.extend(vdbench_study::reproduce::readings(spec, &src));
        progress(&format!(
            "[{:>2}/{}] fig {:>2}: {} (.png, .svg) — {}, seed {} ({:.1} s)",
            i + 1,
            specs.len(),
            spec.number,
            files.png.with_extension("").display(),
            loaded.scenario.name,
            opts.seed,
            started.elapsed().as_secs_f64()
        ));
        written.push(files);
    }
    let command = readings::command(opts.seed, opts.only.as_deref());
    let path = dir.join("readings.md");
    vdbench_sweep::write_atomic(
        &path,
        readings::markdown(&table, &command, opts.seed).as_bytes(),
    )
    .map_err(|source| ReproduceError::Io {
        path: path.clone(),
        source,
    })?;
    progress(&format!(
        "readings: {} ({} readings of the figures)",
        path.display(),
        table.len()
    ));
    Ok(written)
}

/// The second step of `reproduce`: sweep tables, sweep plots and CLAIMS.md.
/// It gets the output root (`--out`) and a progress sink (one line per
/// item, printed on stderr). [`run`] passes
/// [`crate::cmd_sweep::reproduce_sweeps`] over `<scenarios>/sweeps/`.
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
/// module ([`crate::cmd_sweep::reproduce_sweeps`]).
pub fn run(args: &ReproduceArgs) -> anyhow::Result<()> {
    let jobs = args.jobs.unwrap_or_else(crate::progress::default_jobs);
    if jobs == 0 {
        return Err(UsageError("--jobs 0: at least one worker thread is needed".into()).into());
    }
    let sweeps_dir = args.scenarios.join("sweeps");
    let step = move |out: &Path, progress: &mut dyn FnMut(&str)| {
        crate::cmd_sweep::reproduce_sweeps(&sweeps_dir, out, jobs, progress)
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
        let files = reproduce(&args.out, &opts, &mut progress)?;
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
        let opts = ReproduceOptions {
            scenarios_dir: Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios"),
            ..Default::default()
        };
        for spec in vdbench_study::reproduce::FIGURES {
            let sc = load(spec, &opts).unwrap_or_else(|e| panic!("{}: {e:#?}", spec.stem));
            let names: Vec<&str> = sc.estimators.iter().map(|e| e.name()).collect();
            assert_eq!(names, ["cascade", "ins-ekf"], "{}", spec.stem);
            let c = &sc.estimator_params.cascade;
            let expect_beta = if spec.number >= 23 { 1.35 } else { 1.0 };
            assert_eq!(c.beta, expect_beta, "{}", spec.stem);
            let expect_n = match spec.number {
                17 => 4,
                18 => 8,
                19 => 16,
                _ => 2,
            };
            assert_eq!(c.n, expect_n, "{}", spec.stem);
            let expect_rate = match spec.number {
                14 => 2.0,
                15 => 4.0,
                16 => 8.0,
                _ => 1.0,
            };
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

    #[test]
    fn a_missing_scenario_directory_is_a_config_error_naming_the_figure() {
        let dir = tempfile::tempdir().expect("tempdir");
        let opts = ReproduceOptions {
            scenarios_dir: dir.path().join("nowhere"),
            only: Some(vec![12]),
            ..Default::default()
        };
        let err = reproduce(dir.path(), &opts, &mut |_| {}).unwrap_err();
        assert!(
            matches!(err, ReproduceError::Config { number: 12, .. }),
            "{err:?}"
        );
        assert!(err.to_string().contains("fig12_straight_body"), "{err}");
    }
}

//! The sequence of `vdbench reproduce`: every thesis figure of
//! [`FIGURES`](super::FIGURES) from the bundled scenarios ([`reproduce`]:
//! each variant loaded by the caller, run once, drawn, then the numbers
//! read off the figures), and the sweep step ([`sweep_step`]: every sweep
//! file in name order, the two `calibrate-bias` runs claim 3 quotes, with
//! their constants, then CLAIMS.md). The caller loads the scenario and
//! sweep files (the binary, through the config API) and runs a sweep; the
//! order, the directories and the constants are here, so the committed
//! results are made one way.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use vdbench_estimator::cascade::CascadeParams;
use vdbench_estimator::SensorNoise;
use vdbench_plot::FigureFiles;
use vdbench_sweep::pipeline::{run_once_with_traces, PipelineError, RunTraces};
use vdbench_sweep::{write_atomic, RunSpec};

use super::{draw, readings, select, FigureKind, FigureSource, FigureSpec, UnknownFigure};
use crate::calibrate::{Calibration, CalibrationParams};
use crate::figures::{self, FigureError};

/// Where `reproduce` reads from and what it draws.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReproduceOptions {
    /// Directory with the bundled scenario files (default `scenarios`).
    pub scenarios_dir: PathBuf,
    /// Seed of every run (default 1).
    pub seed: u64,
    /// Only these thesis figure numbers (`None`: all of [`FIGURES`](super::FIGURES)).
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
/// The loader's error is kept as the caller's own error behind a trait
/// object, so that the binary still finds its config error in the chain
/// (by downcasting) and exits with status 2.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReproduceError {
    /// `only` asked for a figure number that is not in [`FIGURES`](super::FIGURES).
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
        source: Box<dyn std::error::Error + Send + Sync>,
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

/// A figure's scenario as the caller loaded it (the file with the
/// figure's overrides and [`RUN_ESTIMATORS`](super::RUN_ESTIMATORS)).
#[derive(Debug, Clone)]
pub struct FigureScenario {
    /// Scenario name (for the caption).
    pub name: String,
    /// The cascade's parameters.
    pub cascade: CascadeParams,
    /// The sensor noise the estimators assume.
    pub noise: SensorNoise,
    /// The run to make.
    pub run: RunSpec,
}

/// Loads a figure's scenario from the scenarios directory.
pub type FigureLoader<'a> = dyn Fn(
        &'static FigureSpec,
        &Path,
    ) -> Result<FigureScenario, Box<dyn std::error::Error + Send + Sync>>
    + 'a;

/// A loaded scenario and, except for the gain figure, its run.
struct Loaded {
    key: RunKey,
    scenario: FigureScenario,
    traces: Option<RunTraces>,
}

/// Regenerates the thesis figures of SPEC §8 ([`FIGURES`](super::FIGURES), or those in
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
    load: &FigureLoader<'_>,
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
            let scenario =
                load(spec, &opts.scenarios_dir).map_err(|source| ReproduceError::Config {
                    number: spec.number,
                    stem: spec.stem,
                    source,
                })?;
            let traces = if needs_run {
                Some(
                    run_once_with_traces(&scenario.run, opts.seed).map_err(|source| {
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
            cascade: &loaded.scenario.cascade,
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
        table.extend(readings(spec, &src));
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
    let command = figures::readings::command(opts.seed, opts.only.as_deref());
    let path = dir.join("readings.md");
    write_atomic(
        &path,
        figures::readings::markdown(&table, &command, opts.seed).as_bytes(),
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

/// The scenarios `calibrate-bias` runs on in the sweep step (claim 3
/// quotes both), as `<scenarios>/<name>.toml`.
pub const CALIBRATE_SCENARIOS: [&str; 2] = ["straight", "forward_backward_forward"];

/// The sweep step's `calibrate-bias` settings: 200 runs per β from seed 1,
/// a final bracket of 0.005 (the command's defaults).
pub fn calibrate_params(jobs: usize) -> CalibrationParams {
    CalibrationParams {
        runs: 200,
        seed: 1,
        jobs,
        tolerance: 0.005,
    }
}

/// Where a sweep's tables and resume store go under the output root:
/// `<out>/tables/<name>/` and `<out>/runs/sweeps/<name>/`.
pub fn sweep_dirs(out_root: &Path, name: &str) -> (PathBuf, PathBuf) {
    (
        out_root.join("tables").join(name),
        out_root.join("runs").join("sweeps").join(name),
    )
}

/// What the sweep step needs of its caller.
pub trait SweepHost {
    /// Runs the sweep file `file` into [`sweep_dirs`] under `out_root` (no
    /// resume, with plots); returns its name, how many files it wrote and
    /// the Monte Carlo's wall time \[s\].
    fn sweep(&self, file: &Path, out_root: &Path) -> Result<(String, usize, f64)>;
    /// `calibrate-bias` on the scenario file `scenario` with `params`.
    fn calibrate(&self, scenario: &Path, params: &CalibrationParams) -> Result<Calibration>;
}

/// The sweep step of `vdbench reproduce`: every sweep file in `sweeps_dir`
/// in name order, then `calibrate-bias` on [`CALIBRATE_SCENARIOS`] (the
/// scenario files beside the sweeps directory) into
/// `<out>/tables/calibrate_<name>/`, then `<out>/CLAIMS.md`
/// ([`crate::claims::write_claims`]).
pub fn sweep_step(
    sweeps_dir: &Path,
    out_root: &Path,
    jobs: usize,
    host: &dyn SweepHost,
    progress: &mut dyn FnMut(&str),
) -> Result<()> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(sweeps_dir)
        .with_context(|| format!("reading {}", sweeps_dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    for f in &files {
        let (name, n, wall_s) = host.sweep(f, out_root)?;
        progress(&format!(
            "sweep {name}: {n} files in {} ({wall_s:.1} s)",
            sweep_dirs(out_root, &name).0.display(),
        ));
    }
    let tables = out_root.join("tables");
    let scenarios_dir = sweeps_dir.parent().unwrap_or(Path::new("."));
    for scenario in CALIBRATE_SCENARIOS {
        let started = Instant::now();
        let path = scenarios_dir.join(format!("{scenario}.toml"));
        let c = host.calibrate(&path, &calibrate_params(jobs))?;
        let dir = tables.join(format!("calibrate_{scenario}"));
        crate::calibrate::write_files(&c, &dir)?;
        progress(&format!(
            "calibrate-bias {scenario}: {} ({:.1} s)",
            dir.display(),
            started.elapsed().as_secs_f64()
        ));
    }
    let claims = out_root.join("CLAIMS.md");
    crate::claims::write_claims(&tables, &claims)?;
    progress(&format!("wrote {}", claims.display()));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_load_is_a_config_error_naming_the_figure() {
        let dir = std::env::temp_dir().join(format!("vdbench-repro-{}", std::process::id()));
        let opts = ReproduceOptions {
            scenarios_dir: dir.join("nowhere"),
            only: Some(vec![12]),
            ..Default::default()
        };
        let load = |_: &'static FigureSpec,
                    _: &Path|
         -> Result<FigureScenario, Box<dyn std::error::Error + Send + Sync>> {
            Err("no such file".into())
        };
        let err = reproduce(&dir, &opts, &load, &mut |_| {}).unwrap_err();
        assert!(
            matches!(err, ReproduceError::Config { number: 12, .. }),
            "{err:?}"
        );
        assert!(err.to_string().contains("fig12_straight_body"), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

//! `sweep`: a sweep file's grid on the sweep engine
//! ([`vdbench_sweep::run_grid_with`]), as `vdbench sweep` runs it — common
//! random numbers, bit-identical for any `jobs`, resumable through a store
//! directory — with the tables of [`vdbench_sweep::build_table`].
//!
//! The engine runs on a worker thread without the GIL; the calling
//! (main) thread waits in slices of 50 ms, and between them takes the GIL
//! to report progress and to check for Ctrl-C (`PyErr_CheckSignals`: only
//! the main thread sees signals). Ctrl-C sets the engine's cancel flag: no
//! new run starts, runs in flight finish, finished cells stay (in the
//! store, and in [`SweepInterrupted`]'s `partial`).

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Mutex};
use std::time::Duration;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use vdbench_config::sweepfile::{self, LoadOptions, SweepPlan};
use vdbench_estimator::{CustomEstimator, EstimatorConfig};
use vdbench_sweep::{
    build_table, run_grid_with, run_once, run_once_keep_going, EngineError, GridResult,
    PipelineError, Progress, Table, TableOptions,
};

use crate::errors;
use crate::pyest::PyFactory;

/// A finished (or interrupted) sweep: the runs and the tables.
#[pyclass(module = "vdbench._vdbench", name = "SweepData", frozen)]
pub struct SweepData {
    plan: SweepPlan,
    result: GridResult,
    main: Table,
    /// paired.csv's text (every reference of the sweep file), if any.
    paired_csv: Option<String>,
    wall_s: f64,
}

impl SweepData {
    fn new(plan: SweepPlan, result: GridResult, wall_s: f64) -> PyResult<Self> {
        let table_for = |reference: Option<&String>| {
            build_table(
                &result,
                &TableOptions {
                    metrics: plan.metrics.clone(),
                    reference: reference.cloned(),
                },
            )
            .map_err(|e| errors::run(&e))
        };
        let main = table_for(plan.references.first())?;
        // paired.csv as `vdbench sweep` writes it: the first reference's
        // rows, then each further reference's without its header.
        let mut paired_csv = (!plan.references.is_empty()).then(|| main.paired_to_csv());
        for r in plan.references.iter().skip(1) {
            let extra = table_for(Some(r))?.paired_to_csv();
            if let Some(csv) = &mut paired_csv {
                csv.push_str(extra.split_once('\n').map_or("", |(_, rest)| rest));
            }
        }
        Ok(Self {
            plan,
            result,
            main,
            paired_csv,
            wall_s,
        })
    }
}

#[pymethods]
impl SweepData {
    #[getter]
    fn name(&self) -> String {
        self.plan.name.clone()
    }

    /// The axis paths (the parameter columns of the tables).
    #[getter]
    fn param_names(&self) -> Vec<String> {
        self.main.param_names.clone()
    }

    #[getter]
    fn cells_done(&self) -> usize {
        self.result.cells.len()
    }

    #[getter]
    fn cells_total(&self) -> usize {
        self.result.cells_total
    }

    #[getter]
    fn cells_loaded(&self) -> usize {
        self.result.cells_loaded
    }

    #[getter]
    fn runs_per_cell(&self) -> usize {
        self.result.runs
    }

    #[getter]
    fn wall_s(&self) -> f64 {
        self.wall_s
    }

    /// table.csv's text, byte for byte `vdbench sweep`'s.
    #[getter]
    fn table_csv(&self) -> String {
        self.main.to_csv()
    }

    /// paired.csv's text (None when the sweep file names no reference).
    #[getter]
    fn paired_csv(&self) -> Option<String> {
        self.paired_csv.clone()
    }

    /// The Markdown pivot of the main table.
    #[getter]
    fn markdown(&self) -> String {
        self.main.to_markdown()
    }

    /// Writes table.csv (and paired.csv when the file names a reference)
    /// into `dir` atomically, the bytes `vdbench sweep` writes; returns the
    /// paths.
    fn to_files(&self, py: Python<'_>, dir: PathBuf) -> PyResult<Vec<PathBuf>> {
        py.allow_threads(|| {
            std::fs::create_dir_all(&dir).map_err(|e| {
                errors::RunError::new_err(format!("creating {}: {e}", dir.display()))
            })?;
            let mut files = vec![crate::run::write(
                &dir.join("table.csv"),
                &self.main.to_csv(),
            )?];
            if let Some(p) = &self.paired_csv {
                files.push(crate::run::write(&dir.join("paired.csv"), p)?);
            }
            Ok(files)
        })
    }

    /// Every run's metrics, long: `{column: list}` with `cell`, one column
    /// per axis (its value as written), `seed`, `estimator`, `metric`,
    /// `value`, `failed`.
    fn runs_long<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let params = &self.main.param_names;
        let (mut cell, mut seed, mut est, mut metric, mut value, mut failed) =
            (vec![], vec![], vec![], vec![], vec![], vec![]);
        let mut axis: Vec<Vec<String>> = vec![Vec::new(); params.len()];
        for c in &self.result.cells {
            for (i, r) in c.runs.iter().enumerate() {
                for (name, m) in &r.per_estimator {
                    for &k in &self.main.metrics {
                        cell.push(c.index);
                        for (a, (_, v)) in axis.iter_mut().zip(&c.params) {
                            a.push(v.clone());
                        }
                        seed.push(self.result.seed0 + i as u64);
                        est.push(name.clone());
                        metric.push(k);
                        value.push(m.get(k).unwrap_or(f64::NAN));
                        failed.push(r.failed(name));
                    }
                }
            }
        }
        let d = PyDict::new(py);
        d.set_item("cell", cell)?;
        for (p, a) in params.iter().zip(axis) {
            d.set_item(p, a)?;
        }
        d.set_item("seed", seed)?;
        d.set_item("estimator", est)?;
        d.set_item("metric", metric)?;
        d.set_item("value", numpy::PyArray1::from_vec(py, value))?;
        d.set_item("failed", failed)?;
        Ok(d)
    }
}

/// Builds the grid: the sweep file's cells, each with the Python
/// estimators `extra` appended.
fn grid_of(
    py: Python<'_>,
    plan: &SweepPlan,
    extra: &[Bound<'_, PyAny>],
) -> PyResult<vdbench_sweep::Grid> {
    let mut grid = plan.grid();
    let mut items = Vec::with_capacity(extra.len());
    for item in extra {
        let t: (String, Py<PyAny>, Option<String>) = item.extract()?;
        items.push(t);
    }
    for (c, cell) in grid.cells.iter_mut().zip(&plan.cells) {
        for (name, factory, key) in &items {
            let f = PyFactory::new(
                py,
                name.clone(),
                factory.clone_ref(py),
                key.clone(),
                &cell.scenario.name,
            );
            c.spec
                .estimators
                .push(EstimatorConfig::Custom(CustomEstimator::new(
                    name.clone(),
                    f,
                )));
        }
    }
    Ok(grid)
}

/// The engine's error as the CLI words it (`sweep NAME: cell C, seed S:
/// …`); an estimator's failure as [`errors::EstimatorError`].
fn engine_error(py: Python<'_>, name: &str, e: &EngineError) -> PyErr {
    let msg = format!("sweep {name}: {}", errors::chain(e));
    if let EngineError::Run { seed, error, .. } = e {
        if let Some(PipelineError::EstimatorFailed { estimator, .. }) =
            error.downcast_ref::<PipelineError>()
        {
            let err = errors::EstimatorError::new_err(msg);
            let _ = err.value(py).setattr("estimator", estimator.clone());
            let _ = err.value(py).setattr("seed", *seed);
            return err;
        }
    }
    errors::RunError::new_err(msg)
}

/// What the caller asked besides the file.
struct Exec {
    jobs: usize,
    store: Option<PathBuf>,
    keep_going: bool,
    stop_after_cells: Option<usize>,
}

/// Runs the grid on a worker thread; the calling thread reports progress
/// and watches for Ctrl-C (see the module docs). Returns the engine's
/// result and whether Ctrl-C (or a failing progress callback) stopped it.
fn run_watched(
    py: Python<'_>,
    plan: &SweepPlan,
    grid: &vdbench_sweep::Grid,
    exec: &Exec,
    progress: Option<&Bound<'_, PyAny>>,
) -> (Result<GridResult, EngineError>, Option<PyErr>) {
    let cancel = AtomicBool::new(false);
    let latest: Mutex<Option<Progress>> = Mutex::new(None);
    let on_progress = |p: Progress| {
        if exec.stop_after_cells.is_some_and(|k| p.cells_done >= k) {
            cancel.store(true, Ordering::SeqCst);
        }
        let mut l = latest.lock().unwrap_or_else(|e| e.into_inner());
        if !matches!(*l, Some(q) if q.runs_done > p.runs_done) {
            *l = Some(p);
        }
    };
    let runner = if exec.keep_going {
        run_once_keep_going
    } else {
        run_once
    };
    let (done_tx, done_rx) = mpsc::channel();
    // A receiver is not Sync; the closure that waits without the GIL must be.
    let done_rx = Mutex::new(done_rx);
    let mut stopped: Option<PyErr> = None;
    let result = std::thread::scope(|s| {
        let worker = s.spawn(|| {
            let r = run_grid_with(
                grid,
                plan.runs,
                plan.seed,
                exec.jobs,
                exec.store.as_deref(),
                &cancel,
                &on_progress,
                &runner,
            );
            let _ = done_tx.send(());
            r
        });
        let mut shown: Option<Progress> = None;
        loop {
            let finished = py.allow_threads(|| {
                let rx = done_rx.lock().unwrap_or_else(|e| e.into_inner());
                !matches!(
                    rx.recv_timeout(Duration::from_millis(50)),
                    Err(mpsc::RecvTimeoutError::Timeout)
                )
            });
            if stopped.is_none() {
                if let Err(e) = py.check_signals() {
                    cancel.store(true, Ordering::SeqCst);
                    stopped = Some(e);
                }
            }
            let now = *latest.lock().unwrap_or_else(|e| e.into_inner());
            if let (Some(cb), Some(p)) = (progress, now) {
                if shown != Some(p) && stopped.is_none() {
                    shown = Some(p);
                    if let Err(e) = report(py, cb, &p) {
                        cancel.store(true, Ordering::SeqCst);
                        stopped = Some(e);
                    }
                }
            }
            if finished {
                break;
            }
        }
        worker.join()
    });
    match result {
        Ok(r) => (r, stopped),
        Err(_) => (
            Err(EngineError::ThreadPool {
                jobs: exec.jobs,
                reason: "the sweep's worker thread panicked".into(),
            }),
            stopped,
        ),
    }
}

fn report(py: Python<'_>, cb: &Bound<'_, PyAny>, p: &Progress) -> PyResult<()> {
    let d = PyDict::new(py);
    d.set_item("cells_done", p.cells_done)?;
    d.set_item("cells_total", p.cells_total)?;
    d.set_item("runs_done", p.runs_done)?;
    d.set_item("runs_total", p.runs_total)?;
    d.set_item("elapsed_s", p.elapsed_s)?;
    cb.call1((d,))?;
    Ok(())
}

/// Runs a sweep file (see the Python `sweep`).
#[pyfunction]
#[pyo3(signature = (path, runs = None, jobs = None, store = None, resume = false,
    keep_going = false, estimators = Vec::new(), progress = None, stop_after_cells = None))]
#[allow(clippy::too_many_arguments)]
pub fn sweep(
    py: Python<'_>,
    path: PathBuf,
    runs: Option<usize>,
    jobs: Option<usize>,
    store: Option<PathBuf>,
    resume: bool,
    keep_going: bool,
    estimators: Vec<Bound<'_, PyAny>>,
    progress: Option<Bound<'_, PyAny>>,
    stop_after_cells: Option<usize>,
) -> PyResult<SweepData> {
    let plan = sweepfile::load_sweep(&path, &LoadOptions { runs })
        .map_err(|e| errors::sweep_file(py, &e))?;
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if let (Some(s), false) = (&store, resume) {
        vdbench_sweep::clear_store(s).map_err(|e| errors::run(&e))?;
    }
    let grid = grid_of(py, &plan, &estimators)?;
    let exec = Exec {
        jobs,
        store,
        keep_going,
        stop_after_cells,
    };
    let start = std::time::Instant::now();
    let (result, stopped) = run_watched(py, &plan, &grid, &exec, progress.as_ref());
    let result = result.map_err(|e| engine_error(py, &plan.name, &e))?;
    if !keep_going {
        if let Some(f) = vdbench_sweep::failed::failures(&result).first() {
            return Err(errors::EstimatorError::new_err(format!(
                "sweep {}: a stored cell has a failed run: estimator {}, seed {}: {} \
                 (rerun with keep_going=True to tabulate failed runs)",
                plan.name, f.estimator, f.seed, f.message
            )));
        }
    }
    let interrupted = result.interrupted;
    let (done, total) = (result.cells.len(), result.cells_total);
    let name = plan.name.clone();
    let data = SweepData::new(plan, result, start.elapsed().as_secs_f64())?;
    if let Some(e) = stopped {
        if !e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) {
            return Err(e);
        }
    }
    if interrupted {
        let where_ = exec.store.as_ref().map_or_else(
            || " (no store: pass store= to resume)".to_string(),
            |s| format!(" (kept in {}; resume with resume=True)", s.display()),
        );
        let err = errors::SweepInterrupted::new_err(format!(
            "sweep {name} interrupted: {done} of {total} cells complete{where_}"
        ));
        err.value(py).setattr("partial", Py::new(py, data)?)?;
        return Err(err);
    }
    Ok(data)
}

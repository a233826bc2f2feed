//! `run`: one scenario, one seed, every estimator on the same streams —
//! `vdbench run` without the terminal: the same streamed pipeline
//! ([`vdbench_sweep::run_streamed`]), the same metrics.json text, the same
//! files from [`RunData::to_files`]; every sample is kept in memory for the
//! DataFrames.

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

use numpy::PyArray1;
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use vdbench_config::Scenario;
use vdbench_estimator::{CustomEstimator, EstimatorConfig};
use vdbench_sim::SimEvent;
use vdbench_sweep::files as output;
use vdbench_sweep::{RunSink, RunSpec};
use vdbench_types::{CascadeDiagnostics, Estimate, GnssFix, ImuSample, Trace, TruthSample};

use crate::errors;
use crate::pyest::{PyFactory, INTERRUPTED};
use crate::scenario::PyScenario;

/// The spec of a run: the scenario's estimators, or those of `items` in
/// their order — names (built-in, or declared in the file's
/// `[estimators.external]`, validated as `estimators.run`) and
/// `(name, factory, key)` tuples of Python estimators.
pub fn spec_of(
    py: Python<'_>,
    sc: &PyScenario,
    items: Option<&[Bound<'_, PyAny>]>,
) -> PyResult<(Scenario, RunSpec)> {
    let Some(items) = items else {
        let spec = sc.scenario.run_spec();
        return Ok((sc.scenario.clone(), spec));
    };
    let names: Vec<String> = items.iter().filter_map(|i| i.extract().ok()).collect();
    let scenario = if names.is_empty() {
        sc.scenario.clone()
    } else {
        sc.with_estimators(py, &names)?
    };
    let mut spec = scenario.run_spec();
    let mut named = scenario.estimators.iter();
    spec.estimators = Vec::with_capacity(items.len());
    for item in items {
        if item.extract::<String>().is_ok() {
            if let Some(c) = named.next() {
                spec.estimators.push(c.clone());
            }
            continue;
        }
        let t = item.downcast::<PyTuple>()?;
        let (name, factory, key): (String, Py<PyAny>, Option<String>) = t.extract()?;
        let f = PyFactory::new(py, name.clone(), factory, key, &scenario.name);
        spec.estimators
            .push(EstimatorConfig::Custom(CustomEstimator::new(name, f)));
    }
    Ok((scenario, spec))
}

/// Every sample of a run (what `vdbench run --plot` keeps).
#[derive(Default)]
struct Collect {
    truth: Vec<TruthSample>,
    gnss: Vec<GnssFix>,
    imu: Vec<ImuSample>,
    estimates: Vec<Trace>,
}

impl RunSink for Collect {
    fn on_event(&mut self, event: &SimEvent) {
        self.truth.push(event.truth);
        self.gnss.extend(event.gnss);
        self.imu.extend(event.imu);
    }

    fn on_estimate(&mut self, estimator: usize, e: &Estimate, diag: Option<&CascadeDiagnostics>) {
        if let Some(v) = self.estimates.get_mut(estimator) {
            v.push(e, diag);
        }
    }
}

/// A finished run: samples, metrics, floor (see the Python `RunResult`).
#[pyclass(module = "vdbench._vdbench", name = "RunData", frozen)]
pub struct RunData {
    scenario: String,
    seed: u64,
    names: Vec<String>,
    data: Collect,
    metrics_json: String,
    failures: Vec<(String, String)>,
    diverged: Vec<String>,
    counts: [usize; 3],
}

/// Columns named by a CSV header, as numpy arrays in a dict (in order).
fn columns<'py>(
    py: Python<'py>,
    header: &str,
    rows: usize,
    value: impl Fn(usize, usize) -> f64,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (j, name) in header.trim_end().split(',').enumerate() {
        let col: Vec<f64> = (0..rows).map(|i| value(i, j)).collect();
        d.set_item(name, PyArray1::from_vec(py, col))?;
    }
    Ok(d)
}

fn truth_values(t: &TruthSample) -> [f64; 9] {
    [
        t.t_s, t.x_m, t.y_m, t.psi_rad, t.u_mps, t.v_mps, t.r_radps, t.ax_mps2, t.ay_mps2,
    ]
}

/// Writes `text` to `path` atomically.
pub(crate) fn write(path: &Path, text: &str) -> PyResult<PathBuf> {
    vdbench_sweep::write_atomic(path, text.as_bytes()).map_err(|e| {
        errors::RunError::new_err(format!("writing {}: {}", path.display(), errors::chain(&e)))
    })?;
    Ok(path.to_path_buf())
}

impl RunData {
    /// A replay's first seed as a run: the reference at the IMU times as
    /// truth, the fused fixes, the IMU stream and every estimate.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn from_replay(
        log_name: String,
        seed: u64,
        truth: Vec<TruthSample>,
        gnss: Vec<GnssFix>,
        imu: Vec<ImuSample>,
        traces: Vec<(String, Trace)>,
        metrics_json: String,
        failures: Vec<(String, String)>,
    ) -> Self {
        let counts = [truth.len(), gnss.len(), imu.len()];
        let (names, estimates) = traces.into_iter().unzip();
        Self {
            scenario: log_name,
            seed,
            names,
            data: Collect {
                truth,
                gnss,
                imu,
                estimates,
            },
            metrics_json,
            failures,
            diverged: Vec::new(),
            counts,
        }
    }

    /// The truth track and the fixes (for `score(truth=result)`).
    pub(crate) fn streams(&self) -> (&[TruthSample], &[GnssFix]) {
        (&self.data.truth, &self.data.gnss)
    }
}

#[pymethods]
impl RunData {
    #[getter]
    pub(crate) fn scenario(&self) -> String {
        self.scenario.clone()
    }

    #[getter]
    pub(crate) fn seed(&self) -> u64 {
        self.seed
    }

    /// Output names of the estimators, in run order.
    #[getter]
    fn estimator_names(&self) -> Vec<String> {
        self.names.clone()
    }

    /// The text of metrics.json, exactly as `vdbench run` writes it.
    #[getter]
    fn metrics_json(&self) -> String {
        self.metrics_json.clone()
    }

    /// `(estimator, message)` of every failed estimator (`keep_going=True`).
    #[getter]
    fn failures(&self) -> Vec<(String, String)> {
        self.failures.clone()
    }

    /// One message per estimator whose state went non-finite.
    #[getter]
    fn diverged(&self) -> Vec<String> {
        self.diverged.clone()
    }

    /// Truth samples, GNSS fixes, IMU samples.
    #[getter]
    fn counts(&self) -> (usize, usize, usize) {
        (self.counts[0], self.counts[1], self.counts[2])
    }

    /// `truth`, `gnss` or `imu` as `{column: array}` in the CSV's columns.
    fn stream<'py>(&self, py: Python<'py>, which: &str) -> PyResult<Bound<'py, PyDict>> {
        let d = &self.data;
        match which {
            "truth" => columns(py, output::TRUTH_HEADER, d.truth.len(), |i, j| {
                truth_values(&d.truth[i])[j]
            }),
            "gnss" => columns(py, output::GNSS_HEADER, d.gnss.len(), |i, j| {
                let g = &d.gnss[i];
                [g.t_s, g.x_m, g.y_m][j]
            }),
            "imu" => columns(py, output::IMU_HEADER, d.imu.len(), |i, j| {
                let m = &d.imu[i];
                [m.t_s, m.psi_rad, m.r_radps, m.ax_mps2, m.ay_mps2][j]
            }),
            _ => Err(pyo3::exceptions::PyValueError::new_err(format!(
                "unknown stream {which:?}: truth, gnss or imu"
            ))),
        }
    }

    /// Estimator `name`'s estimates as `{column: array}`, the columns of
    /// `estimates/<name>.csv`.
    fn estimates<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyDict>> {
        let i = self.names.iter().position(|n| n == name).ok_or_else(|| {
            pyo3::exceptions::PyKeyError::new_err(format!(
                "no estimator {name:?} in this run; present: {}",
                self.names.join(", ")
            ))
        })?;
        let est = &self.data.estimates[i];
        let cascade = name == "cascade";
        let rows: Vec<[f64; 31]> = est
            .iter_diagnosed()
            .map(|(e, d)| output::estimate_values(e, d, cascade).0)
            .collect();
        columns(
            py,
            &output::estimates_header(cascade),
            rows.len(),
            |r, j| rows[r][j],
        )
    }

    /// Writes what `vdbench run --out DIR` writes (truth.csv, gnss.csv,
    /// imu.csv, truth.tum, estimates/<name>.csv and .tum, metrics.json;
    /// not meta.json, whose provenance names a command line). Returns the
    /// paths.
    fn to_files(&self, py: Python<'_>, dir: PathBuf) -> PyResult<Vec<PathBuf>> {
        py.allow_threads(|| {
            let est_dir = dir.join("estimates");
            std::fs::create_dir_all(&est_dir).map_err(|e| {
                errors::RunError::new_err(format!("creating {}: {e}", est_dir.display()))
            })?;
            let d = &self.data;
            let mut files = vec![
                write(&dir.join("truth.csv"), &output::truth_csv(&d.truth))?,
                write(&dir.join("gnss.csv"), &output::gnss_csv(&d.gnss))?,
                write(&dir.join("imu.csv"), &output::imu_csv(&d.imu))?,
                write(&dir.join("truth.tum"), &output::truth_tum(&d.truth))?,
            ];
            for (name, est) in self.names.iter().zip(&d.estimates) {
                let csv = output::estimates_csv(est, name == "cascade");
                files.push(write(&est_dir.join(format!("{name}.csv")), &csv)?);
                let tum = output::estimates_tum(est);
                files.push(write(&est_dir.join(format!("{name}.tum")), &tum)?);
            }
            files.push(write(&dir.join("metrics.json"), &self.metrics_json)?);
            Ok(files)
        })
    }
}

/// Runs `scenario` with `seed` (see the Python `run`).
#[pyfunction]
#[pyo3(signature = (scenario, seed = 1, estimators = None, keep_going = false))]
pub fn run(
    py: Python<'_>,
    scenario: &PyScenario,
    seed: u64,
    estimators: Option<Vec<Bound<'_, PyAny>>>,
    keep_going: bool,
) -> PyResult<RunData> {
    let (scenario, spec) = spec_of(py, scenario, estimators.as_deref())?;
    let names = vdbench_sweep::output_names(&spec);
    let mut data = Collect {
        estimates: vec![Trace::default(); names.len()],
        ..Collect::default()
    };
    INTERRUPTED.store(false, Ordering::SeqCst);
    let streamed = py.allow_threads(|| {
        // The true floor, as `vdbench run` computes it (beside the run;
        // long runs skip it).
        let compute = vdbench_sweep::floor::floor_applies(&scenario.sim);
        vdbench_sweep::floor::with_floor_beside(
            &spec.scenario,
            spec.metrics.warmup_s,
            compute,
            || {
                if keep_going {
                    vdbench_sweep::run_streamed_keep_going(&spec, seed, &mut data)
                } else {
                    vdbench_sweep::run_streamed(&spec, seed, &mut data)
                }
            },
        )
    });
    if INTERRUPTED.swap(false, Ordering::SeqCst) {
        return Err(PyKeyboardInterrupt::new_err("run interrupted"));
    }
    let (run, floor) = streamed;
    let run = run.map_err(|e| errors::pipeline(py, &e, Some(seed)))?;
    let crb = match floor {
        Some(Ok(f)) => vdbench_sweep::floor_report::crb_json(&f, &run.result.per_estimator),
        Some(Err(e)) => {
            return Err(errors::RunError::new_err(format!(
                "computing the floor of scenario {}: {}",
                scenario.name,
                errors::chain(&e)
            )))
        }
        None => serde_json::json!({ "skipped": vdbench_sweep::floor::floor_skipped() }),
    };
    // Every estimator's coverage and gaps, as `vdbench run` writes them.
    let coverage: Vec<(String, Option<vdbench_sweep::coverage::Coverage>)> = names
        .iter()
        .cloned()
        .zip(run.lanes.iter().map(|l| l.coverage.clone()))
        .collect();
    let metrics_json = vdbench_sweep::floor_report::with_block(
        &output::run_metrics_json(&scenario.name, seed, &run.result, &coverage),
        "crb",
        &crb,
    );
    Ok(RunData {
        scenario: scenario.name.clone(),
        seed,
        names,
        data,
        metrics_json,
        failures: run
            .result
            .failures
            .iter()
            .map(|f| (f.estimator.clone(), f.message.clone()))
            .collect(),
        diverged: run.diverged.iter().map(ToString::to_string).collect(),
        counts: run.counts,
    })
}

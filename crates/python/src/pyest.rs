//! Python estimators in-process, with the semantics of the line protocol
//! (docs/PROTOCOL.md) and its failure handling, but no process and no text.
//!
//! A factory (a class, or any callable) is called once per run with the
//! protocol's header as a dict; the object it returns has `columns` (the
//! estimate columns, as the process's first stdout line names them),
//! `on_gnss(t_s, x_m, y_m)` and `on_imu(t_s, psi_rad, r_radps, ax_mps2,
//! ay_mps2)`, which returns the row for that IMU sample (numbers in
//! `columns` order; `None` or `t_s` alone: no estimate yet), and optionally
//! `finish()`. Rows are checked by the code that checks a process's rows
//! ([`EstimateColumns::from_values`]): a non-finite state value, a wrong
//! field count, a row at another time, or an exception fails the run with
//! the estimator's name, the seed and the Python traceback
//! ([`Estimator::take_failure`]), exactly where a process's failure would.
//!
//! The GIL: every call into the estimator takes it, so the Python code of
//! all runs of a sweep executes one call at a time, while the built-in
//! estimators and the simulation of the same runs go on in parallel.

use std::sync::atomic::{AtomicBool, Ordering};

use pyo3::exceptions::{PyKeyboardInterrupt, PySystemExit};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use vdbench_estimator::{Estimator, EstimatorFactory, RunInfo, SensorNoise};
use vdbench_external::{EstimateColumns, Row};
use vdbench_types::{CascadeDiagnostics, Estimate, GnssFix, ImuSample};

/// The estimate time must equal the IMU sample's time within this \[s\]
/// (as for a process's rows).
const TIME_TOLERANCE_S: f64 = 1e-9;

/// Set when a Python estimator saw KeyboardInterrupt (Ctrl-C while its code
/// ran on the main thread): the caller raises it instead of reporting a
/// failed run.
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// A Python factory of estimators, one per run.
pub struct PyFactory {
    /// Output name.
    pub name: String,
    factory: Py<PyAny>,
    describe: String,
    /// Scenario name for the header when the run does not give one (as
    /// `vdbench_external::ExternalSpec::scenario`).
    scenario: String,
}

impl std::fmt::Debug for PyFactory {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "PyFactory({:?}, {})", self.name, self.describe)
    }
}

impl PyFactory {
    /// `factory` named `name`. Its description (for a sweep's resume key)
    /// is the factory's module and qualified name, and `key` when given (a
    /// version or parameters the user wants the key to cover).
    pub fn new(
        py: Python<'_>,
        name: String,
        factory: Py<PyAny>,
        key: Option<String>,
        scenario: &str,
    ) -> Self {
        let f = factory.bind(py);
        let attr = |a: &str| {
            f.getattr(a)
                .and_then(|v| v.extract::<String>())
                .unwrap_or_default()
        };
        let mut describe = format!("python {}.{}", attr("__module__"), attr("__qualname__"));
        if let Some(k) = key {
            describe.push_str(" key=");
            describe.push_str(&k);
        }
        Self {
            name,
            factory,
            describe,
            scenario: scenario.to_string(),
        }
    }
}

impl EstimatorFactory for PyFactory {
    fn build(&self, noise: &SensorNoise, run: &RunInfo) -> Box<dyn Estimator> {
        let mut run = run.clone();
        if run.scenario.is_empty() {
            run.scenario.clone_from(&self.scenario);
        }
        Box::new(Python::with_gil(|py| {
            PyEstimator::start(py, self, noise, &run)
        }))
    }

    fn describe(&self) -> String {
        self.describe.clone()
    }
}

/// The protocol header (`vdbench_external::protocol::header`) as a dict:
/// numbers as floats, the seed as an int or None, the rest as strings.
fn header_dict<'py>(
    py: Python<'py>,
    noise: &SensorNoise,
    run: &RunInfo,
) -> PyResult<Bound<'py, PyDict>> {
    let text = vdbench_external::protocol::header(noise, run);
    let d = PyDict::new(py);
    d.set_item("protocol", vdbench_external::PROTOCOL_VERSION)?;
    for line in text.lines().skip(1) {
        let Some((key, value)) = line.split_once('=') else {
            continue;
        };
        match key {
            "seed" => d.set_item(key, value.parse::<u64>().ok())?,
            "scenario" | "gnss_columns" | "imu_columns" => d.set_item(key, value)?,
            _ => match value.parse::<f64>() {
                Ok(v) => d.set_item(key, v)?,
                Err(_) => d.set_item(key, value)?,
            },
        }
    }
    Ok(d)
}

/// What a bound estimator object offers.
struct Bound3 {
    on_gnss: Py<PyAny>,
    on_imu: Py<PyAny>,
    finish: Option<Py<PyAny>>,
    columns: EstimateColumns,
}

/// One run's Python estimator.
struct PyEstimator {
    name: String,
    seed: Option<u64>,
    methods: Option<Bound3>,
    imu_count: usize,
    fix_since_imu: bool,
    failure: Option<String>,
    /// The diagnostics (`z_v_*` columns) of the latest row with an estimate.
    diag: Option<CascadeDiagnostics>,
}

/// What `call` raised, `at` where: "CALL raised TYPE: MESSAGE AT;
/// traceback:" and the Python traceback, one `  | ` line each.
fn raised(py: Python<'_>, call: &str, e: &PyErr, at: &str) -> String {
    if e.is_instance_of::<PyKeyboardInterrupt>(py) || e.is_instance_of::<PySystemExit>(py) {
        INTERRUPTED.store(true, Ordering::SeqCst);
    }
    let mut msg = format!("{call} raised {e} {at}");
    let formatted = py
        .import("traceback")
        .and_then(|tb| {
            tb.call_method1(
                "format_exception",
                (e.get_type(py), e.value(py), e.traceback(py)),
            )
        })
        .and_then(|lines| lines.extract::<Vec<String>>());
    if let Ok(lines) = formatted {
        msg.push_str("; traceback:");
        for line in lines.concat().trim_end().lines() {
            msg.push_str("\n  | ");
            msg.push_str(line);
        }
    }
    msg
}

impl PyEstimator {
    fn start(py: Python<'_>, f: &PyFactory, noise: &SensorNoise, run: &RunInfo) -> Self {
        let mut est = Self {
            name: f.name.clone(),
            seed: run.seed,
            methods: None,
            imu_count: 0,
            fix_since_imu: false,
            failure: None,
            diag: None,
        };
        match Self::bind(py, f, noise, run) {
            Ok(m) => est.methods = Some(m),
            Err(what) => est.fail(&what),
        }
        est
    }

    fn bind(
        py: Python<'_>,
        f: &PyFactory,
        noise: &SensorNoise,
        run: &RunInfo,
    ) -> Result<Bound3, String> {
        let header = header_dict(py, noise, run).map_err(|e| e.to_string())?;
        let obj = f
            .factory
            .bind(py)
            .call1((header,))
            .map_err(|e| raised(py, "creating the estimator", &e, "from its header"))?;
        let method = |name: &str| -> Result<Py<PyAny>, String> {
            obj.getattr(name)
                .map(Bound::unbind)
                .map_err(|_| format!("the estimator object has no method `{name}`"))
        };
        let columns = obj.getattr("columns").map_err(|_| {
            "the estimator object has no `columns` (the estimate columns)".to_string()
        })?;
        let header_line = if let Ok(s) = columns.downcast::<PyString>() {
            s.to_string()
        } else {
            columns
                .extract::<Vec<String>>()
                .map_err(|_| "`columns` must be a string or a sequence of strings".to_string())?
                .join(",")
        };
        let columns = EstimateColumns::parse(&header_line)
            .map_err(|e| format!("columns {header_line:?}: {e}"))?;
        Ok(Bound3 {
            on_gnss: method("on_gnss")?,
            on_imu: method("on_imu")?,
            finish: obj.getattr("finish").ok().map(Bound::unbind),
            columns,
        })
    }

    /// Records the first failure ("seed S: what") and stops the estimator.
    fn fail(&mut self, what: &str) {
        if self.failure.is_none() {
            let seed = self
                .seed
                .map_or_else(|| "no seed".to_string(), |s| format!("seed {s}"));
            self.failure = Some(format!("{seed}: {what}"));
        }
        self.methods = None;
    }

    /// The row `on_imu` returned for IMU sample `imu`, checked.
    fn row(&self, py: Python<'_>, m: &Bound3, imu: &ImuSample) -> Result<Option<Row>, String> {
        let k = self.imu_count;
        let at = || format!("IMU sample {k} (t = {} s)", imu.t_s);
        let answer = m
            .on_imu
            .bind(py)
            .call1((imu.t_s, imu.psi_rad, imu.r_radps, imu.ax_mps2, imu.ay_mps2))
            .map_err(|e| raised(py, "on_imu", &e, &format!("at {}", at())))?;
        if answer.is_none() {
            return Ok(None);
        }
        let values: Vec<f64> = answer.extract().map_err(|_| {
            format!(
                "on_imu at {} returned {}, not None or a sequence of numbers",
                at(),
                answer.repr().map_or_else(|_| "?".into(), |r| r.to_string())
            )
        })?;
        let Some((mut e, diag)) = m
            .columns
            .from_values(&values, true)
            .map_err(|err| format!("on_imu row for {}: {err}", at()))?
        else {
            return Ok(None);
        };
        if (e.t_s - imu.t_s).abs() > TIME_TOLERANCE_S {
            return Err(format!(
                "on_imu row for {}: t_s = {} (rows are at their IMU sample's time)",
                at(),
                e.t_s
            ));
        }
        e.t_s = imu.t_s;
        e.fresh_gnss |= self.fix_since_imu;
        Ok(Some((e, diag)))
    }
}

impl Estimator for PyEstimator {
    fn name(&self) -> &str {
        &self.name
    }

    fn on_gnss(&mut self, fix: &GnssFix) {
        let Some(m) = &self.methods else { return };
        self.fix_since_imu = true;
        let r = Python::with_gil(|py| {
            m.on_gnss
                .bind(py)
                .call1((fix.t_s, fix.x_m, fix.y_m))
                .map(|_| ())
                .map_err(|e| {
                    raised(
                        py,
                        "on_gnss",
                        &e,
                        &format!("at the fix at t = {} s", fix.t_s),
                    )
                })
        });
        if let Err(what) = r {
            self.fail(&what);
        }
    }

    fn on_imu(&mut self, imu: &ImuSample) -> Option<Estimate> {
        let m = self.methods.as_ref()?;
        let r = Python::with_gil(|py| self.row(py, m, imu));
        self.imu_count += 1;
        self.fix_since_imu = false;
        match r {
            Ok(Some((e, diag))) => {
                self.diag = diag;
                Some(e)
            }
            Ok(None) => None,
            Err(what) => {
                self.fail(&what);
                None
            }
        }
    }

    fn diagnostics(&self) -> Option<&CascadeDiagnostics> {
        self.diag.as_ref()
    }

    fn finish(&mut self) -> Vec<Estimate> {
        let Some(f) = self.methods.as_ref().and_then(|m| m.finish.as_ref()) else {
            return Vec::new();
        };
        let r = Python::with_gil(|py| {
            f.bind(py)
                .call0()
                .map(|_| ())
                .map_err(|e| raised(py, "finish", &e, "at the end of the streams"))
        });
        if let Err(what) = r {
            self.fail(&what);
        }
        Vec::new()
    }

    fn take_failure(&mut self) -> Option<String> {
        self.failure.take()
    }
}

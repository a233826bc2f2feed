//! `Scenario`: a checked scenario file, with the `--set` overrides it was
//! loaded with (so that `run(estimators=…)` can re-validate the choice of
//! estimators exactly as `vdbench run --estimators` does).

use pyo3::prelude::*;
use std::path::PathBuf;
use vdbench_config::{Scenario, SourceDoc};

use crate::errors;

/// A validated scenario (`vdbench_config::Scenario`).
#[pyclass(module = "vdbench._vdbench", name = "Scenario", frozen)]
pub struct PyScenario {
    pub(crate) src: SourceDoc,
    pub(crate) set: Vec<String>,
    pub(crate) scenario: Scenario,
}

impl PyScenario {
    fn new(py: Python<'_>, src: SourceDoc, set: Vec<String>) -> PyResult<Self> {
        let scenario = vdbench_config::load_scenario_with_overrides(&src, &set)
            .map_err(|e| errors::config(py, &e))?;
        Ok(Self { src, set, scenario })
    }

    /// The scenario with `estimators.run` set to `names` (validated like a
    /// key written in the file).
    pub(crate) fn with_estimators(&self, py: Python<'_>, names: &[String]) -> PyResult<Scenario> {
        let quoted: Vec<String> = names.iter().map(|n| format!("{n:?}")).collect();
        let mut set = self.set.clone();
        set.push(format!("estimators.run=[{}]", quoted.join(", ")));
        vdbench_config::load_scenario_with_overrides(&self.src, &set)
            .map_err(|e| errors::config(py, &e))
    }
}

#[pymethods]
impl PyScenario {
    /// Reads and validates a scenario file; `set` holds `KEY=VALUE`
    /// overrides as `vdbench run --set` takes them.
    #[staticmethod]
    #[pyo3(signature = (path, set = Vec::new()))]
    fn load(py: Python<'_>, path: PathBuf, set: Vec<String>) -> PyResult<Self> {
        let src = SourceDoc::read(&path).map_err(|e| errors::config(py, &e))?;
        Self::new(py, src, set)
    }

    /// Validates scenario TOML text; `file_name` names it in errors.
    #[staticmethod]
    #[pyo3(signature = (text, set = Vec::new(), file_name = "<string>".to_string()))]
    fn from_toml(
        py: Python<'_>,
        text: &str,
        set: Vec<String>,
        file_name: String,
    ) -> PyResult<Self> {
        let src = SourceDoc::parse(text, &file_name).map_err(|e| errors::config(py, &e))?;
        Self::new(py, src, set)
    }

    /// This scenario with more overrides (applied after the earlier ones).
    fn with_set(&self, py: Python<'_>, set: Vec<String>) -> PyResult<Self> {
        let mut all = self.set.clone();
        all.extend(set);
        Self::new(py, self.src.clone(), all)
    }

    #[getter]
    fn name(&self) -> String {
        self.scenario.name.clone()
    }

    #[getter]
    fn description(&self) -> String {
        self.scenario.description.clone()
    }

    #[getter]
    fn file(&self) -> String {
        self.src.file().to_string()
    }

    #[getter]
    fn set(&self) -> Vec<String> {
        self.set.clone()
    }

    #[getter]
    fn duration_s(&self) -> f64 {
        self.scenario.sim.sim.duration_s
    }

    /// The names of the estimators the file runs (`estimators.run`).
    #[getter]
    fn estimators(&self) -> Vec<String> {
        self.scenario
            .estimators
            .iter()
            .map(|e| e.name().to_string())
            .collect()
    }

    /// The scenario text as loaded (before the overrides).
    #[getter]
    fn text(&self) -> String {
        self.src.text().to_string()
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario({:?}, file={:?}, set={:?}, estimators={:?})",
            self.scenario.name,
            self.src.file(),
            self.set,
            self.estimators()
        )
    }
}

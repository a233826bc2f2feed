//! `score`: a finished trajectory against a truth, with the metrics of
//! `metrics.json` ([`vdbench_sweep::score_trajectory`], as `vdbench score`).
//! The trajectory is a file (TUM or an estimate CSV, read by
//! `vdbench_external::trajectory`) or columns of numbers (a DataFrame);
//! the truth a run directory or file, or a `RunResult` in memory.

use std::path::PathBuf;

use numpy::PyReadonlyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use vdbench_external::trajectory::{read_columns, read_estimates, read_truth};
use vdbench_external::EstimateColumns;
use vdbench_sweep::score::{score_trajectory_on_grid, Association, ScoreOptions};
use vdbench_sweep::MetricsConfig;
use vdbench_types::{GnssFix, Trace, TruthSample};

use crate::errors;
use crate::run::RunData;
use crate::scenario::PyScenario;

fn input(e: &dyn std::error::Error) -> PyErr {
    errors::InputError::new_err(errors::chain(e))
}

/// Estimates from `{column: array}` (estimate CSV column names), checked
/// row by row like a CSV's rows; also whether `fresh_gnss` was given.
fn estimates_of(cols: &Bound<'_, PyDict>) -> PyResult<(Trace, bool)> {
    let mut names = Vec::new();
    let mut arrays: Vec<Vec<f64>> = Vec::new();
    for (k, v) in cols.iter() {
        names.push(k.extract::<String>()?);
        let a: PyReadonlyArray1<'_, f64> = v.extract()?;
        arrays.push(a.as_slice()?.to_vec());
    }
    let columns = EstimateColumns::parse(&names.join(","))
        .map_err(|e| errors::InputError::new_err(format!("trajectory columns: {e}")))?;
    let n = arrays.first().map_or(0, Vec::len);
    let mut out = Trace::default();
    out.estimates.reserve(n);
    let mut row = vec![0.0; names.len()];
    for i in 0..n {
        for (r, a) in row.iter_mut().zip(&arrays) {
            *r = a[i];
        }
        // A CSV row may hold NaN states (a diverged filter is scored as NaN).
        if let Some((e, d)) = columns
            .from_values(&row, false)
            .map_err(|e| errors::InputError::new_err(format!("trajectory row {i}: {e}")))?
        {
            out.push(&e, d.as_ref());
        }
    }
    Ok((out, columns.has_fresh_gnss()))
}

/// Scores a trajectory; returns the text of `vdbench score --json`.
#[pyfunction]
#[pyo3(signature = (trajectory, truth, gnss = None, associate = "nearest", t_max_diff = 0.01,
    align = false, scenario = None, warmup_s = None, steady_state_window = None, name = None))]
#[allow(clippy::too_many_arguments)]
pub fn score(
    py: Python<'_>,
    trajectory: &Bound<'_, PyAny>,
    truth: &Bound<'_, PyAny>,
    gnss: Option<PathBuf>,
    associate: &str,
    t_max_diff: f64,
    align: bool,
    scenario: Option<&PyScenario>,
    warmup_s: Option<f64>,
    steady_state_window: Option<(f64, f64)>,
    name: Option<String>,
) -> PyResult<String> {
    let mut metrics = scenario.map_or_else(MetricsConfig::default, |s| s.scenario.metrics);
    if let Some(w) = warmup_s {
        metrics.warmup_s = w;
    }
    if let Some(w) = steady_state_window {
        metrics.steady_state_window_s = Some(w);
    }
    metrics.validate().map_err(|e| {
        pyo3::exceptions::PyValueError::new_err(format!("warmup_s / steady_state_window: {e}"))
    })?;
    let association = match associate {
        "nearest" => Association::Nearest {
            max_diff_s: t_max_diff,
        },
        "interpolate" => Association::Interpolate,
        other => {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "associate = {other:?}: nearest or interpolate"
            )))
        }
    };
    let (truth_s, mut gnss_s, truth_label, gnss_beside): (Vec<TruthSample>, Vec<GnssFix>, _, _) =
        if let Ok(run) = truth.downcast::<RunData>() {
            let r = run.get();
            let (t, g) = r.streams();
            (
                t.to_vec(),
                g.to_vec(),
                format!("run {} seed {}", r.scenario(), r.seed()),
                None,
            )
        } else {
            let path: PathBuf = truth.extract()?;
            let (t, beside) = read_truth(&path).map_err(|e| input(&e))?;
            (t, Vec::new(), path.display().to_string(), beside)
        };
    let gnss_path = gnss.or(gnss_beside);
    if let Some(p) = &gnss_path {
        gnss_s = read_columns(p, &["t_s", "x_m", "y_m"], 3)
            .map_err(|e| input(&e))?
            .into_iter()
            .map(|r| GnssFix::position(r[0], r[1], r[2]))
            .collect();
    }
    let (estimates, has_fresh, label) = if let Ok(d) = trajectory.downcast::<PyDict>() {
        let (e, f) = estimates_of(d)?;
        (e, f, "<columns>".to_string())
    } else {
        let path: PathBuf = trajectory.extract()?;
        let (e, f) = read_estimates(&path).map_err(|e| input(&e))?;
        (e, f, path.display().to_string())
    };
    let opts = ScoreOptions {
        association,
        align_se2: align,
        metrics,
        derive_fresh_gnss: !has_fresh,
    };
    let report = py
        .allow_threads(|| score_trajectory_on_grid(&truth_s, &gnss_s, &estimates, None, &opts))
        .map_err(|e| {
            errors::InputError::new_err(format!("scoring {label}: {}", errors::chain(&e)))
        })?;
    let name = name.unwrap_or_else(|| "trajectory".into());
    Ok(vdbench_sweep::score::report_json(
        &label,
        &truth_label,
        gnss_path.as_deref(),
        association,
        &name,
        &report,
    ))
}

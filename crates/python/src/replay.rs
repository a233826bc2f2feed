//! `replay`: a recorded log (a directory of CSV/UBX/NMEA files, or a ROS 2
//! bag) through the replay front end and the estimators, scored against
//! its reference — [`vdbench_study::replay::experiment`], what `vdbench
//! replay` runs. The options are the experiment's parameters
//! ([`ReplayParams`], defaults those of the CLI's flags) and the front-end
//! flags ([`FrontEndFlags`]); the result is a `RunData` of the first seed
//! (the reference at the IMU times as truth, the fused GNSS, the IMU
//! stream, every estimate), metrics.json as `vdbench replay` writes it but
//! for its per-estimator `coverage`.
//!
//! Not here (the CLI's own steps): `--config`'s `[replay]` table, the
//! calibration.toml / imu.yaml found beside the log, `--gnss-file`,
//! `--cut-start`, `--imu-every`, the bag's topic and mount flags, the
//! report, plots and the MCAP export.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use vdbench_config::replay_table::FrontEndFlags;
use vdbench_estimator::{CustomEstimator, EstimatorConfig};
use vdbench_replay::FrontEndOptions;
use vdbench_study::estimators::{default_estimator_params, resolve_estimators, NamedEstimator};
use vdbench_study::replay::{experiment, ReplayParams};
use vdbench_sweep::files as output;

use crate::errors;
use crate::pyest::PyFactory;
use crate::run::RunData;

/// The estimators of a replay: names (parameters from `config`'s scenario
/// file, else the defaults) and Python `(name, factory, key)` tuples.
fn estimators_of(
    py: Python<'_>,
    items: Option<&[Bound<'_, PyAny>]>,
    config: Option<PathBuf>,
) -> PyResult<Vec<NamedEstimator>> {
    let (base, file_run) = match &config {
        Some(path) => {
            let sc = vdbench_config::load_scenario(path).map_err(|e| errors::config(py, &e))?;
            (sc.estimator_params, Some(sc.file.estimators.run.clone()))
        }
        None => (default_estimator_params(), None),
    };
    let names: Vec<String> = match items {
        Some(items) => items.iter().filter_map(|i| i.extract().ok()).collect(),
        None => file_run.unwrap_or_else(|| {
            vdbench_config::estimators::ESTIMATOR_NAMES
                .iter()
                .map(|s| s.to_string())
                .collect()
        }),
    };
    let mut out = if names.is_empty() {
        Vec::new()
    } else {
        resolve_estimators(&names, &base)
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?
    };
    for item in items.unwrap_or(&[]) {
        if item.extract::<String>().is_ok() {
            continue;
        }
        let (name, factory, key): (String, Py<PyAny>, Option<String>) = item.extract()?;
        let f = PyFactory::new(py, name.clone(), factory, key, "replay");
        out.push(NamedEstimator {
            name: name.clone(),
            config: EstimatorConfig::Custom(CustomEstimator::new(name, f)),
        });
    }
    Ok(out)
}

/// The experiment's parameters from keyword options (the CLI's flag names
/// with `_` for `-`).
fn params_of(
    log: &std::path::Path,
    o: Option<&Bound<'_, PyDict>>,
    bag: &mut vdbench_rosbag::BagSelection,
) -> PyResult<ReplayParams> {
    let mut p = ReplayParams {
        log: log.to_path_buf(),
        ..ReplayParams::default()
    };
    let mut fe = FrontEndFlags::default();
    let mut origin: Option<Vec<f64>> = None;
    if let Some(o) = o {
        for (k, v) in o.iter() {
            let key: String = k.extract()?;
            let f = || v.extract::<f64>();
            match key.as_str() {
                "max_duration" => p.max_duration_s = Some(f()?),
                "gnss_sigma" => p.gnss_sigma_m = f()?,
                "gnss_rate" => p.gnss_rate_hz = f()?,
                "heading_sigma_deg" => p.heading_sigma_deg = f()?,
                "accel_sigma" => p.accel_sigma_mps2 = Some(f()?),
                "gyro_sigma_dps" => p.gyro_sigma_dps = Some(f()?),
                "warmup" => p.warmup_s = f()?,
                "jobs" => p.jobs = Some(v.extract()?),
                "oracle" => p.oracle = v.extract()?,
                "outage" => p.outages_s = v.extract()?,
                "gauss_markov" => p.gauss_markov = Some(v.extract()?),
                "static_max_speed" => fe.static_max_speed = Some(f()?),
                "static_window" => fe.static_window = Some(f()?),
                "static_search" => fe.static_search = Some(f()?),
                "static_max_accel_std" => fe.static_max_accel_std = Some(f()?),
                "static_max_gyro_std" => fe.static_max_gyro_std = Some(f()?),
                "moving_init_window" => fe.moving_init_window = Some(f()?),
                // A bag's topics (`--imu-topic` …) and a local reference's
                // frame (`--reference-origin LAT,LON,H[,YAW]`), as the CLI's.
                "imu_topic" => bag.imu_topic = Some(v.extract()?),
                "gnss_topic" => bag.gnss_topic = Some(v.extract()?),
                "reference_topic" => bag.reference_topic = Some(v.extract()?),
                "reference_origin" => origin = Some(v.extract()?),
                other => {
                    return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                        "replay() got an unknown option {other:?}; allowed: max_duration, \
                         gnss_sigma, gnss_rate, heading_sigma_deg, accel_sigma, gyro_sigma_dps, \
                         warmup, jobs, oracle, outage, gauss_markov, static_max_speed, \
                         static_window, static_search, static_max_accel_std, \
                         static_max_gyro_std, moving_init_window, imu_topic, gnss_topic, \
                         reference_topic, reference_origin"
                    )))
                }
            }
        }
    }
    let mut frontend = FrontEndOptions::default();
    fe.apply(&mut frontend);
    if let Some(o) = origin {
        // The library's one constructor (the CLI's --reference-origin too).
        frontend.reference_frame = vdbench_replay::ReferenceFrame::origin_from_degrees(&o)
            .map_err(|e| {
                pyo3::exceptions::PyValueError::new_err(format!("reference_origin: {e}"))
            })?;
    }
    p.frontend = frontend;
    vdbench_study::replay::validate(&p)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    Ok(p)
}

/// Replays `log` (see the Python `replay`).
#[pyfunction]
#[pyo3(signature = (log, seed = 1, seeds = None, estimators = None, config = None, **options))]
pub fn replay(
    py: Python<'_>,
    log: PathBuf,
    seed: u64,
    seeds: Option<u64>,
    estimators: Option<Vec<Bound<'_, PyAny>>>,
    config: Option<PathBuf>,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<RunData> {
    let mut bag = vdbench_rosbag::BagSelection::default();
    let params = params_of(&log, options, &mut bag)?;
    let named = estimators_of(py, estimators.as_deref(), config)?;
    let seeds: Vec<u64> = seeds.map_or_else(|| vec![seed], |n| (1..=n.max(1)).collect());
    let log_name = vdbench_study::replay::log_name(&log);
    let ex = py
        .allow_threads(|| {
            // The one way in of every log (the CLI's replay and tune too).
            let options = vdbench_study::replay::LogOptions {
                bag,
                ..Default::default()
            };
            let raw = vdbench_study::replay::open_log(&log, &options)?;
            experiment(&params, &raw, &named, &seeds)
        })
        .map_err(|e| errors::InputError::new_err(format!("{e:#}")))?;
    let run = &ex.runs[0];
    // As `vdbench replay` writes it: the failed estimators' traces left
    // out of the coverage, every other's coverage and gaps.
    let ok: Vec<(String, vdbench_types::Trace)> = run
        .traces
        .iter()
        .flatten()
        .filter(|(n, _)| !run.result.failed(n))
        .cloned()
        .collect();
    let coverage = vdbench_study::replay::coverage_of_traces(&ex, &ok, params.warmup_s);
    let metrics_json = output::run_metrics_json(&log_name, seeds[0], &run.result, &coverage);
    Ok(RunData::from_replay(
        log_name,
        seeds[0],
        ex.reference_at_imu.clone(),
        run.gnss.clone(),
        ex.first.imu.clone(),
        run.traces.clone().unwrap_or_default(),
        metrics_json,
        run.result
            .failures
            .iter()
            .map(|f| (f.estimator.clone(), f.message.clone()))
            .collect(),
    ))
}

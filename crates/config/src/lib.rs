//! Scenario and sweep files (SPEC §7): TOML in, checked library parameters
//! out, and every error positioned (file, line, column, key, value, allowed).
//! Used by the `vdbench` binary, and by Rust users who load the same files.
//!
//! * [`sweepfile`] — sweep files (`[sweep]`, axes, `--set`-style edits);
//! * [`replay_table`] — the `[replay]` table and `vdbench replay`'s
//!   front-end settings;
//! * [`schema`] — the file as written (serde structs, degrees, `deny_unknown_fields`);
//! * [`defaults`] — the one place every default is written down;
//! * [`estimators`] — the `[estimators]` table;
//! * [`source`], [`spans`] — positions, so that every error names file, line,
//!   column and key;
//! * [`overrides`] — dotted-path edits (`gnss.rate_hz = 2`) for `--set` and sweeps;
//! * [`validate`] — the config layer's own rules, and the mapping of the
//!   libraries' validation errors (simulator, metrics) back to file keys.
//!
//! Entry points: [`load_scenario`], [`load_scenario_str`],
//! [`load_scenario_source`], [`load_scenario_with_overrides`] and
//! [`load_scenario_doc`] (after [`apply_override`]), all returning a
//! validated [`Scenario`]. Rules are not repeated: the simulator's live in
//! `SimScenario::validate`, the metrics' in `MetricsConfig::validate`, the
//! estimators' in their `validate` methods; this layer only maps their
//! errors to positions and adds the rules no library owns.

pub mod calibration;
pub mod defaults;
pub mod error;
pub mod estimators;
pub mod external;
pub mod gate;
pub mod overrides;
pub mod replay_table;
pub mod schema;
pub mod source;
pub mod spans;
pub mod sweepfile;
pub mod tune;
pub mod validate;

pub use error::ConfigError;
pub use overrides::{apply_override, get_value, parse_override, scenario_paths};
pub use source::SourceDoc;

use schema::ScenarioFile;
use std::path::Path;
use toml_edit::DocumentMut;
use vdbench_estimator::registry::Registry;
use vdbench_estimator::{EstimatorConfig, SensorNoise};
use vdbench_sim::{ImuBiasParams, ImuParams, InitialState, SimScenario};
use vdbench_sweep::metrics::MetricsConfig;
use vdbench_sweep::pipeline::RunSpec;

/// A checked scenario: everything `run`, `sweep` and `reproduce` need, in
/// the libraries' own (SI, radian) parameter types.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Scenario name (a safe directory name).
    pub name: String,
    /// Free-text description.
    pub description: String,
    /// The simulator's parameters (validated by `SimScenario::validate`).
    pub sim: SimScenario,
    /// What the estimators believe about their sensors: the simulator's
    /// white-noise σ and nominal rates.
    pub noise: SensorNoise,
    /// Which part of a run is scored.
    pub metrics: MetricsConfig,
    /// The estimators to run, in `estimators.run` order.
    pub estimators: Vec<EstimatorConfig>,
    /// Every estimator's parameters, whether it runs or not (so that a
    /// command can pick estimators by name after loading).
    pub estimator_params: estimators::ResolvedEstimators,
    /// The file as written, after defaults (for `check` and for re-rendering).
    pub file: ScenarioFile,
}

impl Scenario {
    /// What one run of this scenario needs (the sweep pipeline's input).
    pub fn run_spec(&self) -> RunSpec {
        RunSpec {
            scenario: self.sim.clone(),
            estimators: self.estimators.clone(),
            noise: self.noise,
            metrics: self.metrics,
        }
    }
}

/// Reads, parses and validates the scenario file at `path`.
pub fn load_scenario(path: &Path) -> Result<Scenario, ConfigError> {
    load_scenario_source(&SourceDoc::read(path)?)
}

/// Parses and validates scenario `text`; `file_name` names it in errors.
pub fn load_scenario_str(text: &str, file_name: &str) -> Result<Scenario, ConfigError> {
    load_scenario_source(&SourceDoc::parse(text, file_name)?)
}

/// Validates an edited document (see [`apply_override`]). The document is
/// rendered and re-parsed so that errors still carry positions: `toml_edit`
/// preserves formatting, so lines and columns are those of the original
/// file except where an override changed or added a key. `file_name` should
/// say so, e.g. `"scenarios/straight.toml (with gnss.rate_hz = 2)"`.
pub fn load_scenario_doc(doc: &DocumentMut, file_name: &str) -> Result<Scenario, ConfigError> {
    load_scenario_str(&doc.to_string(), file_name)
}

/// Validates `src` after applying `KEY=VALUE` overrides (as `--set` gives
/// them; see [`parse_override`]) in order. Errors name the file as
/// `"FILE (with KEY=VALUE, …)"`; without overrides this is
/// [`load_scenario_source`].
pub fn load_scenario_with_overrides(
    src: &SourceDoc,
    assignments: &[String],
) -> Result<Scenario, ConfigError> {
    if assignments.is_empty() {
        return load_scenario_source(src);
    }
    let mut doc = src.to_mut();
    for a in assignments {
        let (path, value) = parse_override(a)?;
        apply_override(&mut doc, &path, value)?;
    }
    let label = format!("{} (with {})", src.file(), assignments.join(", "));
    load_scenario_doc(&doc, &label)
}

/// Validates a parsed scenario document.
pub fn load_scenario_source(src: &SourceDoc) -> Result<Scenario, ConfigError> {
    load_scenario_source_in(src, &Registry::builtin())
}

/// [`load_scenario_str`] with the estimators of `registry` (the built-in
/// ones and any extra entries, e.g. a test's own estimator).
pub fn load_scenario_str_in(
    text: &str,
    file_name: &str,
    registry: &Registry,
) -> Result<Scenario, ConfigError> {
    load_scenario_source_in(&SourceDoc::parse(text, file_name)?, registry)
}

/// [`load_scenario_source`] with the estimators of `registry`.
pub fn load_scenario_source_in(
    src: &SourceDoc,
    registry: &Registry,
) -> Result<Scenario, ConfigError> {
    let file: ScenarioFile = src.deserialize()?;
    // Order: the name, then the simulator's rules, then the rules that
    // relate other keys to a (by then valid) duration.
    validate::check_name(src, &file)?;
    let sim = to_sim(&file);
    sim.validate_for_scoring()
        .map_err(|e| validate::from_sim_error(src, &e))?;
    validate::check_metrics_window(src, &file)?;
    let metrics = MetricsConfig {
        warmup_s: file.metrics.warmup_s,
        steady_state_window_s: file
            .metrics
            .steady_state_window_s
            .as_ref()
            .map(|w| (w[0], w[1])),
    };
    metrics
        .validate()
        .map_err(|e| validate::from_metrics_error(src, &e))?;
    let noise = vdbench_sweep::pipeline::noise_of(&sim);
    let (estimator_params, estimators) =
        estimators::resolve(src, &file.estimators, &noise, &file.name, registry)?;
    validate::check_smoother_length(src, &sim, &estimators)?;
    crate::replay_table::check_table(src, &file.replay)?;
    Ok(Scenario {
        name: file.name.clone(),
        description: file.description.clone(),
        sim,
        noise,
        metrics,
        estimators,
        estimator_params,
        file,
    })
}

/// Converts the file's units (degrees) into the simulator's (radians); the
/// tables already in its units are its own structs. No checks here:
/// `SimScenario::validate` owns the simulator's rules.
fn to_sim(f: &ScenarioFile) -> SimScenario {
    let rad = f64::to_radians;
    SimScenario {
        vehicle: f.vehicle.clone(),
        forcing: f.forcing.clone(),
        initial: InitialState {
            x_m: f.initial.x_m,
            y_m: f.initial.y_m,
            psi_rad: rad(f.initial.psi_deg),
            u_mps: f.initial.u_mps,
            v_mps: f.initial.v_mps,
            r_radps: rad(f.initial.r_dps),
        },
        gnss: f.gnss.clone(),
        imu: ImuParams {
            rate_hz: f.imu.rate_hz,
            heading_sigma_rad: rad(f.imu.heading_sigma_deg),
            gyro_sigma_radps: rad(f.imu.gyro_sigma_dps),
            accel_sigma_mps2: f.imu.accel_sigma_mps2,
            bias: f.imu.bias.as_ref().map(|b| ImuBiasParams {
                accel_bias_mps2: [b.accel_x_mps2, b.accel_y_mps2],
                gyro_bias_radps: rad(b.gyro_dps),
                accel_bias_rw_mps2_per_sqrt_s: b.accel_rw_mps2_per_sqrt_s,
                gyro_bias_rw_radps_per_sqrt_s: rad(b.gyro_rw_dps_per_sqrt_s),
            }),
        },
        sim: f.sim.clone(),
    }
}

#[cfg(test)]
mod tests;

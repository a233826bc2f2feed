//! The package's exceptions. Every message is the one `vdbench` prints
//! after `error:` (an error and its causes joined by `: `, as anyhow's
//! `{:#}` does), so a notebook and the terminal say the same thing.

use pyo3::exceptions::{PyException, PyKeyboardInterrupt};
use pyo3::prelude::*;
use vdbench_config::sweepfile::SweepError;
use vdbench_config::ConfigError as Cfg;

pyo3::create_exception!(
    _vdbench,
    VdbenchError,
    PyException,
    "Base class of every error vdbench raises."
);
pyo3::create_exception!(
    _vdbench,
    ConfigError,
    VdbenchError,
    "A scenario or sweep file (or a `set` override) that cannot be used: \
     `file`, `line`, `column` and `key` say where."
);
pyo3::create_exception!(
    _vdbench,
    EstimatorError,
    VdbenchError,
    "An estimator failed its run (a Python estimator raised or answered a \
     bad row, an external process crashed): `estimator`, `seed`, message."
);
pyo3::create_exception!(
    _vdbench,
    RunError,
    VdbenchError,
    "A run, sweep or replay could not be carried out (non-finite truth, an \
     unusable resume store, a file that cannot be written)."
);
pyo3::create_exception!(
    _vdbench,
    InputError,
    VdbenchError,
    "A trajectory, truth or log file that cannot be read (its line and column)."
);
pyo3::create_exception!(
    _vdbench,
    SweepInterrupted,
    PyKeyboardInterrupt,
    "Ctrl-C stopped a sweep: `partial` holds the finished cells (also kept \
     in the resume store when one was given)."
);

/// `e` and its causes joined by `: ` (anyhow's `{:#}`).
pub fn chain(e: &dyn std::error::Error) -> String {
    let mut msg = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let text = s.to_string();
        // thiserror's `transparent` repeats the source's message.
        if !msg.ends_with(&text) {
            msg.push_str(": ");
            msg.push_str(&text);
        }
        source = s.source();
    }
    msg
}

/// Where a configuration error points: file, line, column, key.
fn position(e: &Cfg) -> (Option<String>, Option<usize>, Option<usize>) {
    match e {
        Cfg::Syntax {
            file, line, column, ..
        }
        | Cfg::UnknownKey {
            file, line, column, ..
        }
        | Cfg::MissingKey {
            file, line, column, ..
        }
        | Cfg::WrongType {
            file, line, column, ..
        }
        | Cfg::InvalidValue {
            file, line, column, ..
        } => (Some(file.clone()), Some(*line), Some(*column)),
        Cfg::Io { file, .. } => (Some(file.clone()), None, None),
        _ => (None, None, None),
    }
}

/// A [`ConfigError`] exception with its position as attributes.
fn config_exception(
    py: Python<'_>,
    message: String,
    at: (Option<String>, Option<usize>, Option<usize>),
    key: Option<String>,
) -> PyErr {
    let err = ConfigError::new_err(message);
    let value = err.value(py);
    let (file, line, column) = at;
    // Setting attributes on a fresh exception object cannot fail.
    let _ = value.setattr("file", file);
    let _ = value.setattr("line", line);
    let _ = value.setattr("column", column);
    let _ = value.setattr("key", key);
    err
}

/// A scenario error as a Python [`ConfigError`].
pub fn config(py: Python<'_>, e: &Cfg) -> PyErr {
    config_exception(py, chain(e), position(e), e.key().map(str::to_string))
}

/// A sweep-file error as a Python [`ConfigError`], positioned in the sweep
/// file (the scenario error behind it follows in the message).
pub fn sweep_file(py: Python<'_>, e: &SweepError) -> PyErr {
    match e {
        SweepError::Config(c) => config(py, c),
        SweepError::Base(b) => config_exception(
            py,
            chain(e),
            (Some(b.file.clone()), Some(b.line), Some(b.column)),
            Some("base".into()),
        ),
        SweepError::Cell(c) => config_exception(
            py,
            chain(e),
            (Some(c.file.clone()), Some(c.line), Some(c.column)),
            Some(c.key.clone()),
        ),
        _ => config_exception(py, chain(e), (None, None, None), None),
    }
}

/// A failed run: [`EstimatorError`] when an estimator failed it (with its
/// name and seed as attributes), else [`RunError`].
pub fn pipeline(py: Python<'_>, e: &vdbench_sweep::PipelineError, seed: Option<u64>) -> PyErr {
    use vdbench_sweep::PipelineError as P;
    match e {
        P::EstimatorFailed { estimator, .. } | P::Params { estimator, .. } => {
            let err = EstimatorError::new_err(chain(e));
            let _ = err.value(py).setattr("estimator", estimator.clone());
            let _ = err.value(py).setattr("seed", seed);
            err
        }
        _ => RunError::new_err(chain(e)),
    }
}

/// Any other error as a [`RunError`].
pub fn run(e: &dyn std::error::Error) -> PyErr {
    RunError::new_err(chain(e))
}

/// Registers the exception classes in the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("VdbenchError", py.get_type::<VdbenchError>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("EstimatorError", py.get_type::<EstimatorError>())?;
    m.add("RunError", py.get_type::<RunError>())?;
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("SweepInterrupted", py.get_type::<SweepInterrupted>())?;
    Ok(())
}

//! The `vdbench._vdbench` extension module: the Rust side of the `vdbench`
//! Python package (crates/python/python/vdbench wraps it in DataFrames).
//!
//! Every job calls the libraries the CLI calls — [`vdbench_config`] for
//! files, [`vdbench_sweep`] for runs, sweeps and scoring — and releases the
//! GIL while they work.

use pyo3::prelude::*;

mod errors;
mod pyest;
mod replay;
mod run;
mod scenario;
mod score;
mod sweep;

#[pymodule]
fn _vdbench(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<run::RunData>()?;
    m.add_class::<sweep::SweepData>()?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(score::score, m)?)?;
    m.add_function(wrap_pyfunction!(replay::replay, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

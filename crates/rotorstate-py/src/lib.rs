//! The native module of the Python package `rotorstate` (`rotorstate._rotorstate`): thin
//! bindings of the core library and its file formats, built by maturin (see the repository's
//! `pyproject.toml`). The Python package `python/rotorstate` re-exports and documents it; the
//! numerics stay in the Rust crates. Errors are raised as the `RotorstateError(ValueError)`
//! family with the command line's one-line messages.

mod campaign;
mod config;
mod errors;
mod lab;
mod spectral;
mod study;
mod table;
// Estimators, spillover and placement, identification (issue #14, part 2).
mod estimate;
mod ident;
mod modes;
mod placement;

use pyo3::prelude::*;

/// The native module: `Config`, `Table`, `blade_modes`, `simulate`, `read`, `write`, the Welch
/// functions and the exception classes.
#[pymodule]
fn _rotorstate(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<config::Config>()?;
    m.add_class::<table::Table>()?;
    m.add_function(wrap_pyfunction!(config::blade_modes, m)?)?;
    m.add_function(wrap_pyfunction!(table::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(table::read, m)?)?;
    m.add_function(wrap_pyfunction!(table::write, m)?)?;
    m.add_function(wrap_pyfunction!(spectral::welch, m)?)?;
    m.add_function(wrap_pyfunction!(spectral::csd, m)?)?;
    m.add_function(wrap_pyfunction!(spectral::coherence, m)?)?;
    // Estimators, spillover and placement, identification (issue #14, part 2).
    m.add_class::<estimate::InverseFilter>()?;
    m.add_class::<estimate::KinematicObserver>()?;
    m.add_class::<estimate::HarmonicEstimator>()?;
    m.add_function(wrap_pyfunction!(estimate::estimate, m)?)?;
    m.add_function(wrap_pyfunction!(placement::spillover, m)?)?;
    m.add_function(wrap_pyfunction!(placement::place_sensors, m)?)?;
    m.add_class::<ident::Model>()?;
    m.add_function(wrap_pyfunction!(ident::fit_poly, m)?)?;
    m.add_function(wrap_pyfunction!(ident::fit_parx, m)?)?;
    m.add_function(wrap_pyfunction!(ident::fit_periodic, m)?)?;
    // Campbell diagram, sensor sensitivity, frequency responses.
    m.add_function(wrap_pyfunction!(modes::campbell, m)?)?;
    m.add_function(wrap_pyfunction!(modes::sensitivity, m)?)?;
    m.add_function(wrap_pyfunction!(spectral::frf, m)?)?;
    // Campaigns: the Monte Carlo as a picklable spec, and the pickling of `Config` and `Table`.
    m.add_class::<campaign::MonteCarlo>()?;
    m.add_function(wrap_pyfunction!(campaign::config_state, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::config_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::table_state, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::table_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(study::study, m)?)?;
    // The laboratory's data path: telemetry, balance calibration, ElastoDyn import.
    m.add_function(wrap_pyfunction!(lab::daq_decode, m)?)?;
    m.add_function(wrap_pyfunction!(lab::daq_channels, m)?)?;
    m.add_function(wrap_pyfunction!(lab::calibrate_balance, m)?)?;
    m.add_function(wrap_pyfunction!(lab::import_elastodyn, m)?)?;
    m.add_function(wrap_pyfunction!(lab::modal_test, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

//! The blade's modes over rotor speed and what accelerometers see of them: what `rotorstate
//! campbell --json` (docs/model.md §1.3) and `rotorstate sensors --json` (§2, §3.1) compute and
//! report — the same library calls and the same JSON documents, as Python dicts
//! (`rotorstate.campbell` and `rotorstate.sensitivity` make their numeric lists numpy arrays).

use pyo3::prelude::*;
use rotorstate::blade::CampbellSpec;
use rotorstate::sensor::SensorArray;
use rotorstate_report::campbell::Operating;
use rotorstate_report::render;
use rotorstate_report::render::sensors::SensorsSummary;

use crate::config::{speed_arg, Config, Context};
use crate::errors::{error, raise, Kind, OrRaise};
use crate::estimate::{nominal, station_texts};
use crate::placement::loads;

/// The Campbell diagram of the configuration's blade (as `rotorstate campbell --json`): the
/// frequencies (Hz) of every mode at `points` rotor speeds from rest to `omega_max` (rad/s or
/// `"10 Hz"`; default 1.5 × `rotor.speed`), the crossings of the `1..per_rev` lines, and a
/// warning for each crossing within `margin` percent of the operating speed `rotor.speed`.
#[pyfunction]
#[pyo3(signature = (config, omega_max=None, points=100, per_rev=8, margin=10.0))]
pub(crate) fn campbell<'py>(
    py: Python<'py>,
    config: &Config,
    omega_max: Option<&Bound<'py, PyAny>>,
    points: usize,
    per_rev: u32,
    margin: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let setup = config.model_setup().or_raise()?;
    let top = match omega_max {
        Some(v) => speed_arg(v, "omega_max")?,
        None => 1.5 * setup.rotor.speed(),
    };
    if !(2..=10_000).contains(&points) {
        return Err(raise(
            Kind::Model,
            format!("points = {points} must be between 2 and 10000"),
        ));
    }
    rotorstate::numerics::check_harmonics("per_rev", per_rev as usize)
        .map_err(|e| error(Kind::Model, &e))?;
    if !(0.0..100.0).contains(&margin) {
        return Err(raise(
            Kind::Model,
            format!("margin = {margin} must be a percentage of the operating speed, at least 0 and below 100"),
        ));
    }
    let operating = Operating {
        speed: setup.rotor.speed(),
        margin: margin / 100.0,
    };
    let spec = CampbellSpec {
        top,
        points,
        per_rev,
    };
    let sweep = py.detach(|| spec.run(&setup.blade)).map_err(|e| {
        error(
            Kind::Model,
            &Context {
                what: "computing the Campbell diagram".into(),
                error: e,
            },
        )
    })?;
    loads(py, &render::campbell::json(&sweep, operating))
}

/// What accelerometers at `stations` (radius fractions or lengths with a unit; default the
/// configuration's `[sensors]`) see of the first `modes` modes (default: as many as the sensors
/// can separate) at rotor speed `omega` (default `rotor.speed`), as `rotorstate sensors --json`:
/// the characteristic frequencies Ω_j(x)/Ω, the non-dimensional sensitivity matrix (rows
/// `[r̄ dη_j/dr̄, η_j]` per sensor, accelerations over Ω²R) and its condition number, with
/// `dimensional` also the SI matrix.
#[pyfunction]
#[pyo3(signature = (config, stations=None, modes=None, omega=None, dimensional=false))]
pub(crate) fn sensitivity<'py>(
    py: Python<'py>,
    config: &Config,
    stations: Option<Vec<Bound<'py, PyAny>>>,
    modes: Option<usize>,
    omega: Option<&Bound<'py, PyAny>>,
    dimensional: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let (setup, omega, blade) = nominal(config, omega)?;
    let given = station_texts(stations)?;
    let x = setup
        .stations_or_configured(&given, "stations")
        .map_err(|e| error(Kind::Config, &e))?;
    let array = SensorArray::new(&blade, &x).map_err(|e| error(Kind::Model, &e))?;
    let k = array
        .report_modes(modes)
        .map_err(|e| error(Kind::Model, &e))?;
    let summary = SensorsSummary {
        report: &array.sensitivity_report(k),
        stations_m: &x,
        rotor_speed_rad_s: omega,
        radius_m: setup.rotor.radius(),
        hinge_offset_m: setup.rotor.hinge_offset(),
        blade_modes: blade.count(),
        dimensional,
    };
    loads(py, &summary.json())
}

//! Spillover analysis and sensor placement (docs/model.md §4), what `rotorstate spillover
//! --json` and `rotorstate place --json` compute and report: the same library calls, the same
//! JSON documents (turned into Python dicts; `rotorstate.estimators` makes their numeric lists
//! numpy arrays).

use pyo3::prelude::*;
use rotorstate::placement::{assess, place, ObjectiveKind, PlacementSpec};
use rotorstate::sensor::SensorArray;
use rotorstate::spillover::{spillover_report, SpilloverArrangement};
use rotorstate_report::render;

use crate::config::{Config, Context};
use crate::errors::{error, raise, Kind};
use crate::estimate::{named, nominal, station_texts};

/// A JSON document as a Python object.
pub(crate) fn loads<'py>(
    py: Python<'py>,
    value: &serde_json::Value,
) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?
        .call_method1("loads", (value.to_string(),))
}

/// The spillover of the blade's other modes into the estimate of the first `modes` (as
/// `rotorstate spillover --json`): `sensors` stations (radius fractions or lengths with a unit;
/// default the configuration's), `method` inverse or kinematic, harmonics 1..`harmonics`, at
/// rotor speed `omega` (default `rotor.speed`).
#[pyfunction]
#[pyo3(signature = (config, modes=1, sensors=None, method="inverse", harmonics=8, omega=None))]
pub(crate) fn spillover<'py>(
    py: Python<'py>,
    config: &Config,
    modes: usize,
    sensors: Option<Vec<Bound<'py, PyAny>>>,
    method: &str,
    harmonics: usize,
    omega: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (setup, _, blade) = nominal(config, omega)?;
    rotorstate::numerics::check_harmonics("harmonics", harmonics)
        .map_err(|e| error(Kind::Estimate, &e))?;
    let given = station_texts(sensors)?;
    let x =
        (setup.stations_or_configured(&given, "sensors")).map_err(|e| error(Kind::Config, &e))?;
    let arrangement: SpilloverArrangement = named("method", method)?;
    let array = SensorArray::new(&blade, &x).map_err(|e| error(Kind::Model, &e))?;
    let report = py
        .detach(|| spillover_report(&array, modes, arrangement, harmonics, None))
        .map_err(|e| {
            error(
                Kind::Estimate,
                &Context {
                    what: "spillover analysis".into(),
                    error: e,
                },
            )
        })?;
    loads(py, &render::spillover::json(&report))
}

/// The best `count` sensor stations (as `rotorstate place --json`): `objective` spillover,
/// condition or efi; `method` inverse or kinematic; `modes` (default: the sensors for the
/// inverse filter, half for the kinematic observer); `bounds` (low, high) radius fractions
/// (default: 0.1 or 0.02 R outboard of the blade root, whichever is further out, to 0.95);
/// `min_spacing` radius fraction; `fixed` stations (radius fractions); `candidates` (radius
/// fractions) or a grid of `grid` points; harmonics 1..`harmonics`; at most `max_evaluations`
/// objective evaluations. The search runs with the interpreter released.
#[pyfunction]
#[pyo3(signature = (config, count, modes=None, objective="spillover", method="inverse", bounds=None, min_spacing=0.05, fixed=None, candidates=None, grid=50, harmonics=8, max_evaluations=rotorstate::placement::DEFAULT_MAX_EVALUATIONS, omega=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn place_sensors<'py>(
    py: Python<'py>,
    config: &Config,
    count: usize,
    modes: Option<usize>,
    objective: &str,
    method: &str,
    bounds: Option<(f64, f64)>,
    min_spacing: f64,
    fixed: Option<Vec<f64>>,
    candidates: Option<Vec<f64>>,
    grid: usize,
    harmonics: usize,
    max_evaluations: u64,
    omega: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (setup, _, blade) = nominal(config, omega)?;
    let arrangement: SpilloverArrangement = named("method", method)?;
    let kind: ObjectiveKind = named("objective", objective)?;
    rotorstate::numerics::check_count("count", count, 1, usize::MAX)
        .map_err(|e| error(Kind::Estimate, &e))?;
    if kind == ObjectiveKind::Spillover {
        rotorstate::numerics::check_harmonics("harmonics", harmonics)
            .map_err(|e| error(Kind::Estimate, &e))?;
    }
    let k = modes.unwrap_or(arrangement.modes_for(count));
    let bounds = bounds.unwrap_or(((blade.root / blade.radius + 0.02).max(0.1), 0.95));
    let spec = PlacementSpec {
        bounds,
        min_spacing,
        fixed: fixed.unwrap_or_default(),
        candidates,
        grid,
        max_evaluations,
        ..PlacementSpec::new(count, k, arrangement, kind.objective(harmonics))
    };
    let report = py
        .detach(|| place(&blade, &spec))
        .map_err(|e| raise(Kind::Estimate, render::place::error_text(&e, &spec, modes)))?;
    let verdict = assess(&blade, &spec, &report, setup.simulation.rate);
    loads(py, &render::place::json(&spec, &report, &verdict))
}

//! `MonteCarlo`: the robustness Monte Carlo of the bittanti-lovera study
//! (`rotorstate::study::MonteCarloSpec`) as a picklable object, so that its runs can be spread
//! over processes or machines (`rotorstate.campaign` on Dask) and summarised into the same
//! numbers as the in-process run; and the pickling of `Config` and `Table` these need.

use std::collections::BTreeMap;
use std::path::PathBuf;

use numpy::{PyArray1, PyReadonlyArray1};

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use rotorstate::config::ConfigError;
use rotorstate::record::{Record, Series};
use rotorstate::study::{MonteCarloRun, MonteCarloSpec, Percentiles, StudyOptions};

use crate::config::{Config, Context};
use crate::errors::{error, raise, study_error, Kind, OrRaise};
use crate::table::Table;

/// Longest identification record a Monte Carlo run takes, s (an hour at the study's rates is
/// already gigabytes of samples per run).
const MAX_RECORD_S: f64 = 3600.0;

/// A Python integer as a count or seed in `0..=max`, or a `ConfigError` naming `field`
/// (`runs = -1 must be an integer from 0 to 10000`); a non-integer is a `TypeError`.
pub(crate) fn whole(value: &Bound<'_, PyAny>, field: &str, max: u64) -> PyResult<u64> {
    let v: i128 = value.extract().map_err(|_| {
        pyo3::exceptions::PyTypeError::new_err(format!(
            "{field} is an int, not {}",
            value
                .get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    })?;
    match u64::try_from(v) {
        Ok(u) if u <= max => Ok(u),
        _ => Err(rotorstate::config::field(
            field,
            v,
            format!("must be an integer from 0 to {max}"),
        ))
        .or_raise(),
    }
}

/// The robustness Monte Carlo of the bittanti-lovera study (docs/model.md §3.6): §VII's
/// identification experiment repeated over random noise (20 dB), station errors (σ = 0.01 R, the
/// same draw for both sensors) and shapes (approximate in half the runs), as `rotorstate study
/// --monte-carlo N` runs it. Run `i` depends only on the configuration, `record_s` and the seed
/// `seed·1000003 + i`, so `run_one(i)` anywhere gives the same row, and `summarise` of rows
/// from anywhere the same summary as `run`.
///
/// Picklable: it travels as its configuration, `record_s` and `seed`, and is rebuilt (and
/// checked) where it is unpickled.
#[pyclass(module = "rotorstate", name = "MonteCarlo", frozen)]
pub struct MonteCarlo {
    config: Config,
    record_s: f64,
    seed: u64,
    spec: MonteCarloSpec,
}

impl MonteCarlo {
    fn context(&self, what: String, e: rotorstate::study::StudyError) -> PyErr {
        let kind = study_error(&e);
        error(kind, &Context { what, error: e })
    }
}

/// A Monte Carlo run as a dict: `index`, `seed`, `station_error` (x/R), `approximate_shapes`,
/// `error_covariance` (rad²), `fpe` (rad²), `flap_rms_error` (rad).
fn run_dict<'py>(py: Python<'py>, r: &MonteCarloRun) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("index", r.index)?;
    d.set_item("seed", r.seed)?;
    d.set_item("station_error", r.station_error)?;
    d.set_item("approximate_shapes", r.approximate_shapes)?;
    d.set_item("error_covariance", r.error_covariance)?;
    d.set_item("fpe", r.fpe)?;
    d.set_item("flap_rms_error", r.flap_rms_error)?;
    Ok(d)
}

/// A row given to `summarise` back as a `MonteCarloRun` (every key of `run_dict`).
fn run_of(row: &Bound<'_, PyAny>, at: usize) -> PyResult<MonteCarloRun> {
    let get = |key: &str| -> PyResult<Bound<'_, PyAny>> {
        row.get_item(key).map_err(|_| {
            raise(
                Kind::Any,
                format!("Monte Carlo row {at} has no {key:?} (rows are the dicts run_one returns)"),
            )
        })
    };
    let bad = |key: &str| {
        raise(
            Kind::Any,
            format!("Monte Carlo row {at}: {key:?} is not a number of the right kind"),
        )
    };
    let f = |key: &str| get(key)?.extract::<f64>().map_err(|_| bad(key));
    Ok(MonteCarloRun {
        index: get("index")?.extract().map_err(|_| bad("index"))?,
        seed: get("seed")?.extract().map_err(|_| bad("seed"))?,
        station_error: f("station_error")?,
        approximate_shapes: get("approximate_shapes")?
            .extract()
            .map_err(|_| bad("approximate_shapes"))?,
        error_covariance: f("error_covariance")?,
        fpe: f("fpe")?,
        flap_rms_error: f("flap_rms_error")?,
    })
}

fn percentiles<'py>(py: Python<'py>, p: &Percentiles) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("p5", p.p5)?;
    d.set_item("p50", p.p50)?;
    d.set_item("p95", p.p95)?;
    Ok(d)
}

/// The summary of `rows` as a dict (the study's `robustness.monte_carlo` and the rows, sorted
/// by index).
fn summary<'py>(
    py: Python<'py>,
    spec: &MonteCarloSpec,
    mut rows: Vec<MonteCarloRun>,
) -> PyResult<Bound<'py, PyDict>> {
    rows.sort_by_key(|r| r.index);
    let m = spec.summarise(&rows);
    let d = PyDict::new(py);
    d.set_item("runs", m.runs)?;
    d.set_item("seed", m.seed)?;
    d.set_item("snr_db", m.snr_db)?;
    d.set_item("station_error_std", m.station_error_std)?;
    d.set_item("approximate_shape_fraction", m.approximate_shape_fraction)?;
    d.set_item("error_covariance", percentiles(py, &m.error_covariance)?)?;
    d.set_item("fpe", percentiles(py, &m.fpe)?)?;
    d.set_item("flap_rms_error", percentiles(py, &m.flap_rms_error)?)?;
    let list = PyList::empty(py);
    for r in &rows {
        list.append(run_dict(py, r)?)?;
    }
    d.set_item("rows", list)?;
    Ok(d)
}

#[pymethods]
impl MonteCarlo {
    /// The Monte Carlo of `config` (a bittanti-lovera-like configuration: a hinged blade with at
    /// least 3 modes, `simulation.rate` ≥ 350 Hz) with identification records of `record_s` s
    /// (the study's 40 s; `--quick` uses 12 s) and master seed `seed` (the study's `--seed`).
    /// Raises `ConfigError` for a bad `record_s` or seed, or a configuration the study cannot run.
    #[new]
    #[pyo3(signature = (config, record_s=40.0, seed=None))]
    fn new(
        config: &Config,
        record_s: f64,
        seed: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<MonteCarlo> {
        let seed = seed.map_or(Ok(1), |s| whole(s, "seed", u64::MAX))?;
        if !(record_s.is_finite() && record_s > 0.0 && record_s <= MAX_RECORD_S) {
            return Err(rotorstate::config::field(
                "record_s",
                record_s,
                format!("must be a duration in s above 0 and at most {MAX_RECORD_S}"),
            ))
            .or_raise();
        }
        let setup = config.setup_with(&[]).or_raise()?;
        let options = StudyOptions {
            seed,
            ident_s: record_s,
            ..StudyOptions::default()
        };
        let spec = MonteCarloSpec::new(&setup, &options).map_err(|e| {
            let what = format!("Monte Carlo of {}", config.source);
            error(study_error(&e), &Context { what, error: e })
        })?;
        Ok(MonteCarlo {
            config: config.clone(),
            record_s,
            seed,
            spec,
        })
    }

    /// Run `index` (0-based): a dict with `index`, `seed` (the run's: `seed·1000003 + index`),
    /// `station_error` (x/R, the draw for both sensors), `approximate_shapes` (bool),
    /// `error_covariance` (`Cov[ŷ − y]` of the ARX(4,2) model, rad²), `fpe` (rad²),
    /// `flap_rms_error` (of the estimated flap, rad). The interpreter is released during the run.
    fn run_one<'py>(
        &self,
        py: Python<'py>,
        index: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let i = whole(index, "index", usize::MAX as u64)? as usize;
        let row = py.detach(|| self.spec.run_one(i)).map_err(|e| {
            self.context(format!("Monte Carlo run {i} of {}", self.config.source), e)
        })?;
        run_dict(py, &row)
    }

    /// Runs `0..runs` in parallel on this machine (rayon, the interpreter released) and their
    /// summary, as `rotorstate study --monte-carlo runs` computes it: see `summarise`.
    /// `runs` is 0 to 10000 (a `ConfigError` otherwise).
    fn run<'py>(&self, py: Python<'py>, runs: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        let n = self.check_runs(runs)?;
        let rows = py
            .detach(|| self.spec.run_rows(n, &mut |_, _| {}))
            .map_err(|e| self.context(format!("Monte Carlo of {}", self.config.source), e))?;
        summary(py, &self.spec, rows)
    }

    /// The summary of finished runs (the dicts `run_one` returns, from any process, in any
    /// order): `runs`, `seed`, `snr_db` (dB), `station_error_std` (x/R),
    /// `approximate_shape_fraction`, `error_covariance` and `fpe` (rad²) and `flap_rms_error`
    /// (rad) as `{"p5", "p50", "p95"}` (linear-interpolated percentiles of the finite values),
    /// and `rows` (the runs, sorted by index).
    fn summarise<'py>(
        &self,
        py: Python<'py>,
        rows: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let mut runs = Vec::new();
        for (at, row) in rows.try_iter()?.enumerate() {
            runs.push(run_of(&row?, at)?);
        }
        summary(py, &self.spec, runs)
    }

    /// `runs` checked as `run` checks it (an int from 0 to 10000, else `ConfigError`), returned.
    fn check_runs(&self, runs: &Bound<'_, PyAny>) -> PyResult<usize> {
        let max = rotorstate::study::MAX_MONTE_CARLO;
        let n = whole(runs, "runs", max as u64)? as usize;
        let options = StudyOptions {
            monte_carlo: n,
            ..StudyOptions::default()
        };
        options
            .check()
            .map_err(|e: ConfigError| e.renamed(&[("monte_carlo", "runs")]))
            .or_raise()?;
        Ok(n)
    }

    /// The configuration.
    #[getter]
    fn config(&self) -> Config {
        self.config.clone()
    }

    /// Length of each run's identification record, s.
    #[getter]
    fn record_s(&self) -> f64 {
        self.record_s
    }

    /// Master seed; run `i` uses `seed·1000003 + i`.
    #[getter]
    fn seed(&self) -> u64 {
        self.spec.seed()
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let this = slf.get();
        let args = (this.config.clone(), this.record_s, this.seed).into_pyobject(py)?;
        (slf.get_type(), args).into_pyobject(py)
    }

    fn __repr__(&self) -> String {
        format!(
            "MonteCarlo({}, record_s={}, seed={})",
            self.config.source, self.record_s, self.seed
        )
    }
}

/// What a `Config` is pickled as: `(source, text, overrides, base)` (see `_config_from_state`).
#[pyfunction]
#[pyo3(name = "_config_state")]
pub(crate) fn config_state(config: &Config) -> (String, String, Vec<String>, PathBuf) {
    (
        config.source.clone(),
        config.text.clone(),
        config.overrides.clone(),
        config.base.clone(),
    )
}

/// A `Config` rebuilt from `_config_state`: the same source, text and overrides, parsed again
/// (a `ConfigError` if the text no longer parses, e.g. unpickled by another version).
#[pyfunction]
#[pyo3(name = "_config_from_state")]
pub(crate) fn config_from_state(
    source: String,
    text: String,
    overrides: Vec<String>,
    base: PathBuf,
) -> PyResult<Config> {
    let config = Config {
        source,
        text,
        overrides,
        base,
    };
    config.written().or_raise()?;
    Ok(config)
}

/// The pickled state of a `Table` (see `_table_from_state`): `(names, units, columns as float64
/// arrays, metadata)`, so that a task on a Dask worker can return one.
#[pyfunction]
#[pyo3(name = "_table_state")]
pub(crate) fn table_state<'py>(py: Python<'py>, table: &Table) -> PyResult<Bound<'py, PyTuple>> {
    let record = table.to_record()?;
    let names: Vec<&str> = record.series().iter().map(|s| s.name.as_str()).collect();
    let units: Vec<&str> = record.series().iter().map(|s| s.unit.as_str()).collect();
    let columns = PyList::empty(py);
    for s in record.series() {
        columns.append(PyArray1::from_slice(py, &s.values))?;
    }
    (names, units, columns, record.metadata.clone()).into_pyobject(py)
}

/// A `Table` rebuilt from `_table_state`.
#[pyfunction]
#[pyo3(name = "_table_from_state")]
pub(crate) fn table_from_state(
    names: Vec<String>,
    units: Vec<String>,
    columns: Vec<PyReadonlyArray1<'_, f64>>,
    metadata: BTreeMap<String, String>,
) -> PyResult<Table> {
    if names.len() != units.len() || names.len() != columns.len() {
        return Err(raise(
            Kind::Record,
            format!(
                "a pickled table has {} names, {} units and {} columns",
                names.len(),
                units.len(),
                columns.len()
            ),
        ));
    }
    let series = (names.into_iter().zip(units).zip(&columns))
        .map(|((name, unit), c)| Series {
            name,
            unit,
            values: c.as_array().to_vec(),
        })
        .collect();
    let mut record = Record::new(series).or_raise()?;
    record.metadata = metadata;
    Ok(Table::from_record(record))
}

//! The laboratory's data path seen from Python, each calling what its command calls: telemetry
//! (`daq decode`, `daq channels`: `rotorstate_io::decode`), the sting-balance calibration
//! (`calibrate balance`: `rotorstate::daq::calibrate`) and the import of an OpenFAST ElastoDyn
//! blade file (`import elastodyn`: `rotorstate_io::elastodyn`).

use std::path::{Path, PathBuf};

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rotorstate::daq::{ChannelMask, ChannelsSpec, SyncSettings};
use rotorstate_io::decode::{channels_file, decode_file, load_channel_map, load_frame_format};
use rotorstate_io::decode::{DecodeSpec, Recording};

use crate::config::Context;
use crate::errors::{error, raise, Kind};
use crate::table::Table;

fn daq<E: std::error::Error + 'static>(e: E) -> PyErr {
    error(Kind::Daq, &e)
}

/// `e` after `what`, as the command line shows a context.
fn daq_in<E: std::error::Error + 'static>(what: &Path, e: E) -> PyErr {
    let what = what.display().to_string();
    error(Kind::Daq, &Context { what, error: e })
}

/// A table written by the library to a private temporary Parquet file (the command's own
/// writer, with its metadata), read back as a Table.
fn through_parquet(
    run: impl FnOnce(&Path) -> PyResult<()>,
) -> PyResult<rotorstate::record::Record> {
    let dir = tempfile::Builder::new()
        .prefix(".rotorstate-py-")
        .tempdir()
        .map_err(|e| raise(Kind::Record, format!("creating a temporary directory: {e}")))?;
    let path = dir.path().join("out.parquet");
    run(&path)?;
    rotorstate_io::record::read_record(&path).map_err(|e| error(Kind::Record, &e))
}

/// Decode a raw PCM bit stream (docs/model.md §8.1) as `rotorstate daq decode --out` does, into a
/// Table: `time_s` (s, at `frame_rate`), `frame`, `ch{i}_v` per data word i (V), the decoding
/// summary in its metadata (`rotorstate.daq.summary`, `rotorstate.daq.lost_frames`).
/// `format`: `prdl` or a frame-format TOML file; the synchroniser's `max_sync_errors` (bits),
/// `check` (good syncs to lock) and `flywheel` (missed syncs tolerated); `frame_rate` frames/s.
#[pyfunction]
#[pyo3(signature = (path, format="prdl", max_sync_errors=1, check=2, flywheel=2, frame_rate=1000.0))]
pub(crate) fn daq_decode(
    py: Python<'_>,
    path: PathBuf,
    format: &str,
    max_sync_errors: u32,
    check: u32,
    flywheel: u32,
    frame_rate: f64,
) -> PyResult<Table> {
    let format = load_frame_format("format", format).map_err(daq)?;
    let settings = SyncSettings {
        max_sync_errors,
        check,
        flywheel,
    };
    let record = py.detach(|| {
        through_parquet(|out| {
            let spec = DecodeSpec {
                raw: &path,
                format,
                settings,
                frame_rate,
                out: Some(out),
            };
            spec.check().map_err(daq)?;
            decode_file(&spec, |_, _| {}).map_err(daq).map(|_| ())
        })
    })?;
    Ok(Table::from_record(record))
}

/// Extract the channels of a recording (docs/model.md §8.2, §8.3) as `rotorstate daq channels
/// --out` does, into a Table: `time_s` (s), `azimuth_rad` (from the 1/rev channel), and one
/// column per mapped channel in its engineering unit (`b{k}_acc{i}_mps2`, `b{k}_pitch_rad`, or
/// `{name}_{unit}`); a scan that lacks a word has NaN there. `format`: `tagged` (the buffer
/// card's 16-bit tagged words) or the frame format of a PCM bit stream (`prdl` or a TOML file);
/// `map`: `prdl` (default) or a channel-map TOML file; `rate`: each channel's sample rate, Hz;
/// `mask`: the channels the buffer card passed (`"2,3,7-17"`), tagged files only.
#[pyfunction]
#[pyo3(signature = (path, format="tagged", map=None, rate=1000.0, mask=None))]
pub(crate) fn daq_channels(
    py: Python<'_>,
    path: PathBuf,
    format: &str,
    map: Option<&str>,
    rate: f64,
    mask: Option<&str>,
) -> PyResult<Table> {
    let map = load_channel_map("map", map.unwrap_or("prdl")).map_err(daq)?;
    let mut spec = ChannelsSpec::new(map, rate);
    spec.check_rate().map_err(daq)?;
    spec.mask = mask
        .map(|m| ChannelMask::parse(m).map_err(|e| raise(Kind::Daq, format!("mask = {e}"))))
        .transpose()?;
    let frame = (format != "tagged")
        .then(|| load_frame_format("format", format))
        .transpose()
        .map_err(daq)?;
    if let (Some(_), Some(m)) = (&frame, mask) {
        return Err(raise(
            Kind::Daq,
            format!("mask = {m}: a PCM frame carries every channel; mask is for tagged-word files (format=\"tagged\")"),
        ));
    }
    if let Some(f) = &frame {
        ChannelsSpec::check_format(f)
            .map_err(|e| raise(Kind::Daq, format!("format {format}: {e}")))?;
    }
    let record = py.detach(|| {
        through_parquet(|out| {
            let recording = match &frame {
                Some(format) => Recording::Pcm {
                    format,
                    settings: SyncSettings::default(),
                },
                None => Recording::Tagged,
            };
            channels_file(&spec, &path, recording, Some(out), |_| {})
                .map_err(daq)
                .map(|_| ())
        })
    })?;
    Ok(Table::from_record(record))
}

/// The sting-balance calibration `y = H x` (docs/model.md §8.5) by least squares from the load
/// cases of `cases` (CSV: `case`, `zero`, loads `X L M Z Y N`, bridge voltages `v1`…`v6` in V),
/// as `rotorstate calibrate balance` computes it: a dict with `components`, `h` (6×6, load unit
/// per V), `standard_errors` (6×6), `residual_std` and `residual_rms` (per component, in the
/// loads' units), `samples`, `condition_number`, `cases`; with `apply` (a run CSV of `v1`…`v6`)
/// also `loads`, the run's loads (samples × 6), zeroed at row `zero_row` (from 1).
#[pyfunction]
#[pyo3(signature = (cases, apply=None, zero_row=1))]
pub(crate) fn calibrate_balance<'py>(
    py: Python<'py>,
    cases: PathBuf,
    apply: Option<PathBuf>,
    zero_row: usize,
) -> PyResult<Bound<'py, PyDict>> {
    use rotorstate_io::balance::{read_load_cases, read_run_voltages, BalanceFileError};
    let (cal, rms, n, loads) = py.detach(|| -> PyResult<_> {
        let cases_read = read_load_cases(&cases).map_err(|e| match e {
            BalanceFileError::Record(r) => error(Kind::Record, &r),
            other => daq(other),
        })?;
        let cal = rotorstate::daq::calibrate(&cases_read).map_err(|e| daq_in(&cases, e))?;
        let loads = match &apply {
            None => None,
            Some(run) => {
                let v = read_run_voltages(run).map_err(|e| error(Kind::Record, &e))?;
                let y = cal
                    .apply_run_zeroed_at(&v, zero_row)
                    .map_err(|e| error(Kind::Config, &e))?;
                Some(y)
            }
        };
        let rms = cal.residual_rms(&cases_read);
        Ok((cal, rms, cases_read.len(), loads))
    })?;
    let m6 = |f: &dyn Fn(usize, usize) -> f64| -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows: Vec<Vec<f64>> = (0..6).map(|i| (0..6).map(|j| f(i, j)).collect()).collect();
        PyArray2::from_vec2(py, &rows).map_err(|e| error(Kind::Daq, &e))
    };
    let d = PyDict::new(py);
    d.set_item("components", rotorstate::daq::BALANCE_COMPONENTS.to_vec())?;
    d.set_item("h", m6(&|i, j| cal.h[(i, j)])?)?;
    d.set_item("standard_errors", m6(&|i, j| cal.standard_errors[(i, j)])?)?;
    d.set_item("residual_std", PyArray1::from_slice(py, &cal.residual_std))?;
    d.set_item("residual_rms", PyArray1::from_slice(py, &rms))?;
    d.set_item("samples", cal.samples)?;
    d.set_item("condition_number", cal.condition_number)?;
    d.set_item("cases", n)?;
    match loads {
        None => d.set_item("loads", py.None())?,
        Some(y) => {
            let rows: Vec<Vec<f64>> = y.iter().map(|r| r.to_vec()).collect();
            let a = if rows.is_empty() {
                PyArray2::zeros(py, [0, 6], false)
            } else {
                PyArray2::from_vec2(py, &rows).map_err(|e| error(Kind::Daq, &e))?
            };
            d.set_item("loads", a)?;
        }
    }
    Ok(d)
}

/// An OpenFAST ElastoDyn blade file (every layout OpenFAST has shipped, checked as ElastoDyn's
/// `ValidateBladeData` does) as the `[blade]` section of a rotorstate configuration, the TOML
/// text `rotorstate import elastodyn` prints: distributed mass (×AdjBlMs, kg/m) and flap
/// stiffness (×AdjFlSt, N·m²) over the span, flap damping, and the BldFl1Sh/BldFl2Sh
/// coefficients as `[[blade.shape]]` entries (to complete with frequencies).
#[pyfunction]
pub(crate) fn import_elastodyn(py: Python<'_>, path: PathBuf) -> PyResult<String> {
    use rotorstate_io::elastodyn::{
        blade_section_toml, read_elastodyn_blade_file, ElastoDynFileError,
    };
    py.detach(|| read_elastodyn_blade_file(&path).map(|b| blade_section_toml(&b)))
        .map_err(|e| match e {
            ElastoDynFileError::Read(_) => error(Kind::Record, &e),
            _ => error(Kind::Config, &e),
        })
}

/// A duration given from Python as the command line's option text: a string as written
/// (`"50ms"`), a number in s.
fn duration_text(value: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(s) = value.cast::<pyo3::types::PyString>() {
        return Ok(s.to_str()?.to_string());
    }
    Ok(rotorstate::config::units::toml_float(
        value.extract::<f64>()?,
    ))
}

/// Impact-test processing (docs/model.md §7, §1.4) as `rotorstate modal-test --json` does it:
/// hits checked for double hits and overloads, averaged H1/H2 FRFs and coherence, natural
/// frequencies (Hz), damping ratios, mode shapes across the stations and their F-test polynomial
/// fits. `input`: the long-format CSV (`time_s`, `force_n`, `response_mps2`[, `station_xi`][,
/// `hit`]) or UFF 58 (`format` `"csv"`/`"uff"`, default by extension); `force_window` and
/// `exp_window` durations (s, or texts with a unit: `"50ms"`; the exponential window defaults to
/// a quarter of the record); `modes`; `critical_f` and `max_power` of the shape fits;
/// `double_hit_fraction` of the peak force; full scales N and m/s² (default: flat tops);
/// `max_frequency` Hz. Returns the command's JSON as a dict, with `blade_shape_toml`: the
/// `[[blade.shape]]` entries `--out` writes.
#[pyfunction]
#[pyo3(signature = (input, format=None, force_window=None, exp_window=None, modes=2, critical_f=rotorstate::blade::fit::THESIS_CRITICAL_F, max_power=8, double_hit_fraction=0.1, force_full_scale=None, response_full_scale=None, max_frequency=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn modal_test<'py>(
    py: Python<'py>,
    input: PathBuf,
    format: Option<&str>,
    force_window: Option<&Bound<'py, PyAny>>,
    exp_window: Option<&Bound<'py, PyAny>>,
    modes: usize,
    critical_f: f64,
    max_power: i32,
    double_hit_fraction: f64,
    force_full_scale: Option<f64>,
    response_full_scale: Option<f64>,
    max_frequency: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    use rotorstate::blade::FitOptions;
    use rotorstate::config::units::positive_duration;
    use rotorstate::modal_test::{
        blade_shape_toml, default_exp_window, process_impact_test, ImpactOptions,
    };
    use rotorstate_io::impact::{read_impact_file, ImpactFormat};
    use rotorstate_report::render::modal_test::{self as render, ImpactTest};
    let format = match format {
        None => None,
        Some("csv") => Some(ImpactFormat::Csv),
        Some("uff") => Some(ImpactFormat::Uff),
        Some(other) => {
            return Err(raise(
                Kind::Daq,
                format!("format = {other:?}: expected \"csv\" or \"uff\""),
            ))
        }
    };
    let force_window = match force_window {
        None => "0.05s".to_string(),
        Some(v) => duration_text(v)?,
    };
    let exp_window = exp_window.map(duration_text).transpose()?;
    let force_window =
        positive_duration(&force_window, "force_window").map_err(|e| error(Kind::Config, &e))?;
    let exp_window = exp_window
        .map(|t| positive_duration(&t, "exp_window"))
        .transpose()
        .map_err(|e| error(Kind::Config, &e))?;
    let text = py.detach(|| -> PyResult<String> {
        let records = read_impact_file(&input, format).map_err(|e| error(Kind::Record, &e))?;
        let options = ImpactOptions {
            force_window,
            exp_window: exp_window
                .unwrap_or_else(|| default_exp_window(&records.hits, records.sample_rate)),
            modes,
            double_hit_fraction,
            force_full_scale,
            response_full_scale,
            max_frequency,
            fit: FitOptions {
                critical_f,
                max_power,
                ..FitOptions::default()
            },
            ..ImpactOptions::new(records.sample_rate)
        };
        let result = process_impact_test(&records.hits, &options).map_err(|e| {
            let what = format!("processing {}", input.display());
            error(Kind::Daq, &Context { what, error: e })
        })?;
        let t = ImpactTest {
            result: &result,
            file: &input,
            sample_rate: records.sample_rate,
            exp_window: options.exp_window,
            written: &[],
        };
        let mut v = render::json(&t);
        v["blade_shape_toml"] = serde_json::Value::String(blade_shape_toml(&result));
        serde_json::to_string(&v).map_err(|e| error(Kind::Any, &e))
    })?;
    py.import("json")?.call_method1("loads", (text,))
}

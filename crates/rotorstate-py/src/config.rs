//! `Config`: a configuration (preset or TOML file) with its `--set` overrides, checked as the
//! command line checks it; and `blade_modes`, what `rotorstate blade` computes.

use std::path::PathBuf;

use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use rotorstate::config::units::{format_number, rotor_speed, toml_float};
use rotorstate::scenario::{blade_summary, merged_toml, preset_text, Config as Document, Setup};
use rotorstate_io::config::LoadError;

use crate::errors::{error, Kind, OrRaise};

/// A configuration: where it comes from (`preset NAME` or a file), its TOML text as read, and
/// the `key=value` overrides applied to it, in order (the command line's `--set`).
#[pyclass(module = "rotorstate", name = "Config")]
#[derive(Debug, Clone)]
pub struct Config {
    /// `preset NAME` or the file's path, as messages name the source.
    pub(crate) source: String,
    /// The TOML text as read.
    pub(crate) text: String,
    /// `key=value` overrides, applied in order.
    pub(crate) overrides: Vec<String>,
    /// The directory relative to which the configuration's own file names (pitch series) are
    /// read: the file's directory, or the working directory for a preset.
    pub(crate) base: PathBuf,
}

impl Config {
    /// The error of the configuration, named by its source as `rotorstate_io::config` names it.
    fn located(&self, error: rotorstate::config::ConfigError) -> LoadError {
        LoadError::Config {
            path: self.source.clone(),
            error,
        }
    }

    /// The configuration as written, with `overrides` (not checked).
    fn written_with(&self, overrides: &[String]) -> Result<Document, LoadError> {
        Document::from_toml_with_overrides(&self.text, overrides).map_err(|e| self.located(e))
    }

    /// The configuration as written, with the overrides (not checked).
    pub(crate) fn written(&self) -> Result<Document, LoadError> {
        self.written_with(&self.overrides)
    }

    /// The checked configuration after the overrides and `more` (as `load_setup`).
    pub(crate) fn setup_with(&self, more: &[String]) -> Result<Setup, LoadError> {
        let all: Vec<String> = self.overrides.iter().chain(more).cloned().collect();
        self.written_with(&all)?
            .check()
            .map_err(|e| self.located(e))
    }

    /// The checked rotor model alone (as `load_model_setup`): for the computations that use no
    /// sensors and run nothing (`blade`).
    pub(crate) fn model_setup(&self) -> Result<Setup, LoadError> {
        self.written()?
            .model_only()
            .check()
            .map_err(|e| self.located(e))
    }

    /// The TOML text after the overrides and `more` (`merged_text`): what travels with a table.
    pub(crate) fn merged_with(&self, more: &[String]) -> Result<String, LoadError> {
        let all: Vec<String> = self.overrides.iter().chain(more).cloned().collect();
        merged_toml(&self.text, &all).map_err(|e| self.located(e))
    }
}

/// A value given to `Config.set` as the text of a `--set key=value` override: a string as it is
/// (read as TOML, or as a string when it is not valid TOML, as on the command line), a number,
/// a bool, or a list of them as TOML.
fn value_text(value: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(s) = value.cast::<PyString>() {
        return Ok(s.to_str()?.to_string());
    }
    if value.is_instance_of::<PyBool>() {
        return Ok(if value.extract::<bool>()? {
            "true"
        } else {
            "false"
        }
        .into());
    }
    if value.is_instance_of::<PyInt>() {
        return Ok(value.extract::<i64>()?.to_string());
    }
    if value.is_instance_of::<PyFloat>() {
        return Ok(toml_float(value.extract::<f64>()?));
    }
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for item in value.try_iter()? {
            let item = item?;
            items.push(match item.cast::<PyString>() {
                Ok(s) => toml_string(s.to_str()?),
                Err(_) => value_text(&item)?,
            });
        }
        return Ok(format!("[{}]", items.join(", ")));
    }
    Err(PyTypeError::new_err(format!(
        "a configuration value is a str, int, float, bool or a list of them, not {}",
        value.get_type().name()?
    )))
}

/// `s` as a TOML basic string.
fn toml_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            c if c.is_control() => out.push_str(&format!("\\u{:04X}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[pymethods]
impl Config {
    /// An embedded configuration by name (`rotorstate preset list`): `bittanti-lovera`, `prdl`.
    #[staticmethod]
    fn preset(name: &str) -> PyResult<Config> {
        let source = format!("preset {name}");
        let text = preset_text(name)
            .map_err(|error| LoadError::Config {
                path: source.clone(),
                error,
            })
            .or_raise()?;
        let config = Config {
            source,
            text: text.to_string(),
            overrides: Vec::new(),
            base: PathBuf::new(),
        };
        config.written().or_raise()?;
        Ok(config)
    }

    /// A TOML configuration file, read once (special files refused, size bounded) and parsed;
    /// a wrong key or type is located in the file (`file:line:column: …`).
    #[staticmethod]
    fn from_toml(path: PathBuf) -> PyResult<Config> {
        let text = rotorstate_io::read_input_text(
            &path,
            rotorstate_io::input::TEXT_LIMIT,
            "a configuration",
        )
        .map_err(LoadError::from)
        .or_raise()?;
        let config = Config {
            source: path.display().to_string(),
            text,
            overrides: Vec::new(),
            base: path.parent().map(PathBuf::from).unwrap_or_default(),
        };
        config.written().or_raise()?;
        Ok(config)
    }

    /// Override one key, as the command line's `--set key=value` does: `set("rotor.speed",
    /// "8 Hz")`. The configuration is checked with the override and left unchanged when the
    /// check fails (a `ConfigError` with the command line's message). Returns the configuration.
    fn set<'py>(
        slf: Bound<'py, Self>,
        key: &str,
        value: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, Self>> {
        let o = format!("{}={}", key.trim(), value_text(value)?);
        let mut this = slf.borrow_mut();
        this.setup_with(std::slice::from_ref(&o)).or_raise()?;
        this.overrides.push(o);
        drop(this);
        Ok(slf)
    }

    /// Override several keys at once (`{"rotor.radius": "9 m", "rotor.hinge_offset": "0.4 m"}`),
    /// checked together, so that keys that depend on each other can change in one step.
    fn update<'py>(
        slf: Bound<'py, Self>,
        values: &Bound<'py, PyDict>,
    ) -> PyResult<Bound<'py, Self>> {
        let mut more = Vec::new();
        for (k, v) in values.iter() {
            let key: String = k.extract()?;
            more.push(format!("{}={}", key.trim(), value_text(&v)?));
        }
        let mut this = slf.borrow_mut();
        this.setup_with(&more).or_raise()?;
        this.overrides.extend(more);
        drop(this);
        Ok(slf)
    }

    /// Check the whole configuration as a run does (`simulate`); raises `ConfigError`.
    fn check(&self) -> PyResult<()> {
        self.setup_with(&[]).or_raise().map(|_| ())
    }

    /// The configuration's TOML text after the overrides: what a simulated table carries in its
    /// `rotorstate.config` metadata, and what `Config.from_toml` reads back.
    fn to_toml(&self) -> PyResult<String> {
        self.merged_with(&[]).or_raise()
    }

    /// Where the configuration comes from: `preset NAME` or the file's path.
    #[getter]
    fn source(&self) -> String {
        self.source.clone()
    }

    /// The overrides applied, in order, as `key=value` texts.
    #[getter]
    fn overrides(&self) -> Vec<String> {
        self.overrides.clone()
    }

    /// A configuration from what `__reduce__` saves (its source, text, overrides and base
    /// directory), for pickling: not checked again.
    #[staticmethod]
    fn _from_parts(source: String, text: String, overrides: Vec<String>, base: PathBuf) -> Config {
        Config {
            source,
            text,
            overrides,
            base,
        }
    }

    /// Pickle support (a configuration travels to worker processes): the constructor and its
    /// parts.
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (String, String, Vec<String>, PathBuf))> {
        let this = slf.borrow();
        let parts = (
            this.source.clone(),
            this.text.clone(),
            this.overrides.clone(),
            this.base.clone(),
        );
        Ok((slf.get_type().getattr("_from_parts")?, parts))
    }

    fn __repr__(&self) -> String {
        if self.overrides.is_empty() {
            return format!("Config({})", self.source);
        }
        let shown: Vec<String> = self.overrides.iter().map(|o| format!("{o:?}")).collect();
        format!("Config({}, overrides=[{}])", self.source, shown.join(", "))
    }
}

/// A rotor speed given from Python: a number in rad/s, or a text with a unit (`"8 Hz"`,
/// `"480 rpm"`), checked as the command line's `--omega`.
pub(crate) fn speed_arg(value: &Bound<'_, PyAny>, field: &str) -> PyResult<f64> {
    let text = if let Ok(s) = value.cast::<PyString>() {
        s.to_str()?.to_string()
    } else {
        toml_float(value.extract::<f64>()?)
    };
    rotor_speed(&text, field).or_raise()
}

/// An error with the context it happened in, shown as the command line shows an anyhow
/// context: `context: cause`.
#[derive(Debug)]
pub(crate) struct Context<E> {
    /// What was being done.
    pub(crate) what: String,
    /// The error.
    pub(crate) error: E,
}

impl<E> std::fmt::Display for Context<E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.what)
    }
}

impl<E: std::error::Error + 'static> std::error::Error for Context<E> {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.error)
    }
}

/// The blade's modes and design numbers at a rotor speed, as `rotorstate blade` computes them
/// (`scenario::blade_summary`), as a dict of floats and numpy arrays (see `rotorstate.BladeModes`
/// for the keys and units). `points` stations sample each shape from root to tip.
#[pyfunction]
#[pyo3(signature = (config, omega=None, points=101))]
pub(crate) fn blade_modes<'py>(
    py: Python<'py>,
    config: &Config,
    omega: Option<&Bound<'py, PyAny>>,
    points: usize,
) -> PyResult<Bound<'py, PyDict>> {
    if points < 2 {
        return Err(crate::errors::raise(
            Kind::Model,
            format!("points = {points} must be at least 2 (root and tip)"),
        ));
    }
    let setup = config.model_setup().or_raise()?;
    let (omega, key) = match omega {
        Some(v) => (speed_arg(v, "omega")?, "omega"),
        None => (setup.rotor.speed(), "rotor.speed"),
    };
    let s = py.detach(|| blade_summary(&setup, omega)).map_err(|e| {
        let what = format!(
            "computing blade modes at {key} = {} rad/s",
            format_number(omega)
        );
        error(Kind::Model, &Context { what, error: e })
    })?;
    let m = &s.modes;
    let n = m.count();
    let (root, radius) = (m.root, m.radius);
    let span: Vec<f64> = (0..points)
        .map(|i| root + (radius - root) * i as f64 / (points - 1) as f64)
        .collect();
    let shapes: Vec<Vec<f64>> = (m.modes.iter())
        .map(|mode| span.iter().map(|&r| mode.shape.value(r)).collect())
        .collect();
    let elastodyn: Vec<Vec<f64>> = (s.elastodyn.iter())
        .map(|c| c.map_or(vec![f64::NAN; 5], |c| c.to_vec()))
        .collect();
    let of = |f: &dyn Fn(usize) -> f64| PyArray1::from_vec(py, (0..n).map(f).collect());
    let two_pi = 2.0 * std::f64::consts::PI;
    let d = PyDict::new(py);
    d.set_item("rotor_speed", m.rotor_speed)?;
    d.set_item("radius", radius)?;
    d.set_item("root", root)?;
    d.set_item("frequency", of(&|j| m.modes[j].frequency))?;
    d.set_item("frequency_hz", of(&|j| m.modes[j].frequency / two_pi))?;
    d.set_item(
        "nonrotating_frequency",
        of(&|j| m.modes[j].nonrotating_frequency),
    )?;
    d.set_item("frequency_ratio", of(&|j| m.frequency_ratio(j)))?;
    d.set_item("southwell", of(&|j| m.modes[j].southwell))?;
    d.set_item("southwell_at_speed", of(&|j| m.southwell_at_speed(j)))?;
    d.set_item("generalised_mass", of(&|j| m.modes[j].generalised_mass))?;
    d.set_item("damping_ratio", of(&|j| m.modes[j].damping_ratio))?;
    d.set_item("span", PyArray1::from_vec(py, span))?;
    d.set_item(
        "shapes",
        PyArray2::from_vec2(py, &shapes).map_err(|e| error(Kind::Model, &e))?,
    )?;
    d.set_item(
        "elastodyn",
        PyArray2::from_vec2(py, &elastodyn).map_err(|e| error(Kind::Model, &e))?,
    )?;
    d.set_item("lock_number", s.design.lock_number)?;
    d.set_item("flap_inertia", s.design.flap_inertia)?;
    d.set_item("solidity", s.design.solidity)?;
    d.set_item("tip_speed", s.design.tip_speed)?;
    Ok(d)
}

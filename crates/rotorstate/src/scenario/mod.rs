//! The scenario: a whole configuration (docs/architecture.md, "Configuration → checked
//! parameters"), the layer above the simulator.
//!
//! A TOML document with sections `[rotor]`, `[air]`, `[blade]`, `[sensors]`, `[flight]`,
//! `[simulation]`, `[initial]`, `[[pitch]]` and `[measurement]` is parsed into [`Config`]
//! (unknown keys are refused), optionally modified by `key=value` overrides, and checked into a
//! [`Setup`] of parameters in SI. Every error names the field, the value and what was expected
//! ([`crate::config::ConfigError`]). Two configurations are embedded ([`PRESETS`],
//! docs/model.md §9). Each section is defined by the module it configures; this module only
//! gathers them, which is why it sits above every one of them.

use serde::Deserialize;

use crate::blade::design::lock_number;
use crate::blade::{Blade, BladeConfig, BladeError, DesignNumbers};
use crate::config::ConfigError;
use crate::rotor::PitchConfig;
use crate::rotor::{AirConfig, FlightConfig, FlightParams, RotorConfig, RotorParams};
use crate::sensor::SensorConfig;
use crate::sim::params::{
    check_simulation, InitialConfig, MeasurementConfig, SimulatedRotor, SimulationConfig,
};
use crate::sim::{SimulationInput, SimulationSpec};

pub mod summary;
pub use summary::{blade_summary, BladeSummary, FlightNumbers};

/// The embedded configurations: name, one-line description, TOML text (docs/model.md §9).
pub const PRESETS: &[(&str, &str, &str)] = &[
    (
        "bittanti-lovera",
        "5-bladed articulated rotor like Bittanti & Lovera's simulation: R = 8 m, e = 0.3 m, 4 modes",
        include_str!("../../presets/bittanti-lovera.toml"),
    ),
    (
        "prdl",
        "Princeton Rotorcraft Dynamics Laboratory 3-bladed hingeless Froude-scaled model rotor (thesis)",
        include_str!("../../presets/prdl.toml"),
    ),
];

fn preset_names() -> String {
    PRESETS.iter().map(|p| p.0).collect::<Vec<_>>().join(", ")
}

/// A whole configuration as written.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// `[rotor]`: geometry and speed.
    #[serde(default)]
    pub rotor: RotorConfig,
    /// `[air]`: density.
    #[serde(default)]
    pub air: AirConfig,
    /// `[blade]`: the blade modal model.
    #[serde(default)]
    pub blade: BladeConfig,
    /// `[sensors]`: accelerometer stations.
    #[serde(default)]
    pub sensors: SensorConfig,
    /// `[flight]`: flight condition.
    #[serde(default)]
    pub flight: FlightConfig,
    /// `[simulation]`: run length, rates, integrator, seed.
    #[serde(default)]
    pub simulation: SimulationConfig,
    /// `[initial]`: initial conditions of a run.
    #[serde(default)]
    pub initial: InitialConfig,
    /// `[[pitch]]`: individual and higher-harmonic pitch inputs.
    #[serde(default)]
    pub pitch: Vec<PitchConfig>,
    /// `[measurement]`: noise, anti-alias filter, resampling, ADC, sensor location error.
    #[serde(default)]
    pub measurement: MeasurementConfig,
    /// `[[channel]]`: the rig's channel map when it shares the file (a *rig file*,
    /// docs/model.md §8.3); read and checked by `daq channels --map`, not used by the model.
    #[serde(default)]
    pub channel: Vec<crate::daq::ChannelConfig>,
}

/// The checked parameters of a configuration, in SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Setup {
    /// Rotor geometry and speed.
    pub rotor: RotorParams,
    /// Air density `ρ`, kg/m³.
    pub air_density: f64,
    /// The blade.
    pub blade: Blade,
    /// Accelerometer stations, radii `x` from the rotation axis, m (may be empty).
    pub sensors: Vec<f64>,
    /// Flight condition.
    pub flight: FlightParams,
    /// What a simulation run needs besides (docs/model.md §5).
    pub simulation: SimulationSpec,
}

impl Setup {
    /// Sensor stations, radii in m: those `given` (radius fractions `x/R` or radii with a unit,
    /// checked on this rotor's blade and named as `field` in an error), else the configuration's
    /// `[sensors]` ([`crate::sensor::stations_or_configured`], docs/model.md §2).
    ///
    /// # Errors
    /// [`ConfigError`] naming `field` for a station off the blade, or when neither gives one.
    pub fn stations_or_configured(
        &self,
        given: &[String],
        field: &str,
    ) -> Result<Vec<f64>, ConfigError> {
        let (radius, root) = (self.rotor.radius(), self.rotor.hinge_offset());
        crate::sensor::stations_or_configured(given, field, &self.sensors, radius, root)
    }

    /// What the estimation pipeline needs of this rotor ([`crate::estimate::Rotor`]): the
    /// nominal blade `modes` at its speed, the configured stations, the blade count, the radius.
    pub fn estimation_rotor<'a>(
        &'a self,
        modes: &'a crate::blade::BladeModes,
    ) -> crate::estimate::Rotor<'a> {
        crate::estimate::Rotor {
            modes,
            stations: &self.sensors,
            blades: self.rotor.blades(),
            radius: self.rotor.radius(),
        }
    }
}

impl Config {
    /// How frequencies written as bare numbers were read (rad/s), one note per key
    /// (`pitch[i]` signals, `measurement.anti_alias`): `simulate` prints them, so a multisine
    /// at `[1, 2, 3, 4]` meant as Hz or /rev does not pass silently (docs/model.md §10).
    pub fn unit_notes(&self) -> Vec<String> {
        let mut notes: Vec<String> = (self.pitch.iter().enumerate())
            .filter_map(|(i, p)| p.bare_frequency_note(i + 1))
            .collect();
        if let Some(f) = self
            .measurement
            .anti_alias
            .as_ref()
            .filter(|f| f.is_bare_number())
        {
            notes.push(format!(
                "measurement.anti_alias: {} read as rad/s (a bare number); write \"25 Hz\" or \"8/rev\" to say which",
                crate::config::units::format_number(f.rad_s(0.0))
            ));
        }
        notes
    }

    /// The rotor model alone: this configuration with the sections of a run — `[sensors]`,
    /// `[simulation]`, `[initial]`, `[[pitch]]`, `[measurement]`, `[[channel]]` — left at their
    /// defaults, for the commands that use only the rotor, air, blade and flight (`blade`,
    /// `campbell`): a sensor off the blade or a bad sample rate is not theirs to refuse.
    pub fn model_only(&self) -> Config {
        Config {
            rotor: self.rotor.clone(),
            air: self.air.clone(),
            blade: self.blade.clone(),
            flight: self.flight.clone(),
            ..Config::default()
        }
    }

    /// Parse a TOML document.
    pub fn from_toml(text: &str) -> Result<Config, ConfigError> {
        Self::from_toml_with_overrides(text, &[])
    }

    /// Parse a TOML document and apply `key=value` overrides (`rotor.speed="8 Hz"`) before
    /// checking types. A value is read as TOML (`8`, `"8 Hz"`, `[0.1, 0.9]`), or as a string
    /// when it is not valid TOML (`8 Hz`).
    pub fn from_toml_with_overrides(
        text: &str,
        overrides: &[String],
    ) -> Result<Config, ConfigError> {
        let mut table = parse_table(text)?;
        for o in overrides {
            apply_override(&mut table, o)?;
        }
        // `[[pitch]]` entries are read apart so that an error can name the entry (`pitch[2]`);
        // anything else under `pitch` is left to serde's message.
        let pitch = take_pitch_tables(&mut table);
        let value = toml::Value::Table(table);
        let mut config = Config::deserialize(value).map_err(|e| type_error(text, overrides, &e))?;
        config.pitch = pitch
            .into_iter()
            .enumerate()
            .map(|(i, entry)| PitchConfig::from_table(&format!("pitch[{}]", i + 1), entry))
            .collect::<Result<_, _>>()?;
        Ok(config)
    }

    /// An embedded configuration by name (see [`PRESETS`]).
    pub fn preset(name: &str) -> Result<Config, ConfigError> {
        Self::preset_with_overrides(name, &[])
    }

    /// An embedded configuration with overrides.
    pub fn preset_with_overrides(name: &str, overrides: &[String]) -> Result<Config, ConfigError> {
        Self::from_toml_with_overrides(preset_text(name)?, overrides)
    }

    /// Check every section and the fields that depend on each other.
    pub fn check(&self) -> Result<Setup, ConfigError> {
        let rotor = self.rotor.check()?;
        let air_density = self.air.check()?;
        let blade = self.blade.check(rotor.radius(), rotor.hinge_offset())?;
        let sensors = self.sensors.check(rotor.radius(), rotor.hinge_offset())?;
        let flight = self.flight.check()?;
        let simulation = check_simulation(
            &self.simulation,
            &self.initial,
            &self.pitch,
            &self.measurement,
            SimulatedRotor {
                blades: rotor.blades(),
                modes: blade.mode_count(),
                sensors: sensors.len(),
                speed: rotor.speed(),
            },
        )?;
        Ok(Setup {
            simulation,
            rotor,
            air_density,
            blade,
            sensors,
            flight,
        })
    }
}

impl<'a> From<&'a Setup> for SimulationInput<'a> {
    /// What the simulator reads of a checked configuration.
    fn from(setup: &'a Setup) -> Self {
        SimulationInput {
            rotor: &setup.rotor,
            air_density: setup.air_density,
            blade: &setup.blade,
            sensors: &setup.sensors,
            flight: &setup.flight,
            spec: &setup.simulation,
        }
    }
}

impl DesignNumbers {
    /// Design numbers of a checked configuration at `setup.rotor.speed()` (docs/model.md §1.5);
    /// the frequency ratios come from [`crate::blade::Blade::modes_at`]. Defined here rather
    /// than in `blade` because it reads the rotor as well as the blade.
    ///
    /// # Errors
    /// As [`crate::blade::Blade::modes_at`].
    pub fn from_setup(setup: &Setup) -> Result<DesignNumbers, BladeError> {
        let rotor = &setup.rotor;
        let omega = rotor.speed();
        let modes = setup.blade.modes_at(omega)?;
        let flap_inertia = setup.blade.flap_inertia();
        Ok(DesignNumbers {
            lock_number: lock_number(
                setup.air_density,
                rotor.lift_slope(),
                rotor.chord(),
                rotor.radius(),
                flap_inertia,
            ),
            flap_inertia,
            solidity: rotor.solidity(),
            rotor_speed: omega,
            tip_speed: omega * rotor.radius(),
            frequency_ratios: (0..modes.count())
                .map(|j| modes.frequency_ratio(j))
                .collect(),
            air_density: setup.air_density,
            radius: rotor.radius(),
        })
    }
}

/// The TOML text of a configuration after `key=value` overrides, so that a run can be repeated
/// from its output file alone (the simulator stores it with the data).
pub fn merged_toml(text: &str, overrides: &[String]) -> Result<String, ConfigError> {
    let mut table = parse_table(text)?;
    for o in overrides {
        apply_override(&mut table, o)?;
    }
    toml::to_string(&table).map_err(|e| ConfigError::Parse(e.to_string()))
}

/// The entries of `pitch` when it is an array of tables, taken out of `table`; none otherwise.
fn take_pitch_tables(table: &mut toml::Table) -> Vec<toml::Table> {
    let entries: Option<Vec<toml::Table>> = table
        .get("pitch")
        .and_then(|v| v.as_array())
        .and_then(|a| a.iter().map(|e| e.as_table().cloned()).collect());
    if entries.is_some() {
        table.remove("pitch");
    }
    entries.unwrap_or_default()
}

/// Line and column (from 1, the column in characters) of byte `offset` of `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut end = offset.min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let before = &text[..end];
    let line = before.matches('\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[start..].chars().count() + 1)
}

/// A TOML error as one line: where it is in `text` (when the parser says), and its message.
fn located(text: &str, e: &toml::de::Error, message: String) -> ConfigError {
    let message = message.replace('\n', " ");
    match e.span() {
        Some(span) => {
            let (line, column) = line_column(text, span.start);
            ConfigError::Toml {
                line,
                column,
                message,
            }
        }
        None => ConfigError::Parse(message),
    }
}

/// Parse TOML text into a table; a syntax error is located in the text and quotes the line it
/// is on (so that the key or section is named), or the word the parser pointed at when the line
/// is long.
fn parse_table(text: &str) -> Result<toml::Table, ConfigError> {
    text.parse::<toml::Table>().map_err(|e| {
        let one_line = |t: &&str| !t.trim().is_empty() && !t.contains('\n');
        let line = e.span().and_then(|s| {
            let start = text[..s.start.min(text.len())]
                .rfind('\n')
                .map_or(0, |i| i + 1);
            let end = text[start..].find('\n').map_or(text.len(), |i| start + i);
            text.get(start..end)
        });
        let word = e.span().and_then(|s| text.get(s));
        let message = match (
            line.filter(|t| one_line(t) && t.len() <= 80),
            word.filter(|t| one_line(t) && t.len() <= 40),
        ) {
            (Some(l), _) => format!("{} in `{}`", e.message().trim_end(), l.trim()),
            (None, Some(w)) => format!("{}: `{}`", e.message(), w.trim()),
            (None, None) => e.message().to_string(),
        };
        located(text, &e, message)
    })
}

/// A key of the wrong type, or unknown, found when reading the parsed (and overridden) table:
/// `section.key: what was expected`, located in the file when the file itself has the error,
/// blamed on the `--set` override otherwise.
fn type_error(text: &str, overrides: &[String], e: &toml::de::Error) -> ConfigError {
    // The deserializer of a parsed table ends its message with "in `section.key`".
    let full = e.to_string();
    let (msg, key) = match full.trim_end().rsplit_once("\nin `") {
        Some((msg, key)) => (msg.trim_end(), Some(key.trim_end_matches('`'))),
        None => (full.trim_end(), None),
    };
    let message = match key {
        Some(key) => format!("{key}: {msg}"),
        None => msg.to_string(),
    };
    // The same error read from the text itself carries its place in the file.
    if let Err(direct) = toml::from_str::<Config>(text) {
        if direct.message() == msg && direct.span().is_some() {
            return located(text, &direct, message);
        }
    }
    let overridden = overrides.iter().find(|o| {
        let k = o.split_once('=').map_or(o.as_str(), |(k, _)| k).trim();
        key.is_some_and(|key| k == key || k.starts_with(&format!("{key}.")))
    });
    match overridden {
        Some(o) => ConfigError::Override {
            text: o.clone(),
            reason: msg.replace('\n', " "),
        },
        None => ConfigError::Parse(message.replace('\n', " ")),
    }
}

/// The TOML text of an embedded configuration.
pub fn preset_text(name: &str) -> Result<&'static str, ConfigError> {
    PRESETS
        .iter()
        .find(|p| p.0 == name)
        .map(|p| p.2)
        .ok_or_else(|| ConfigError::UnknownPreset {
            name: name.to_string(),
            presets: preset_names(),
        })
}

fn apply_override(table: &mut toml::Table, text: &str) -> Result<(), ConfigError> {
    let bad = |reason: &str| ConfigError::Override {
        text: text.to_string(),
        reason: reason.to_string(),
    };
    let (key, value) = text
        .split_once('=')
        .ok_or_else(|| bad("expected key=value, e.g. rotor.speed=\"8 Hz\""))?;
    let key = key.trim();
    let value = value.trim();
    let parts: Vec<&str> = key.split('.').collect();
    if parts.len() < 2 || parts.iter().any(|p| p.is_empty()) {
        return Err(bad("the key must be section.field, e.g. rotor.speed"));
    }
    let parsed: toml::Value = match format!("v = {value}").parse::<toml::Table>() {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or(toml::Value::String(value.to_string())),
        Err(_) => toml::Value::String(value.trim_matches('"').to_string()),
    };
    let mut node = table;
    for p in &parts[..parts.len() - 1] {
        let entry = node
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        node = entry
            .as_table_mut()
            .ok_or_else(|| bad(&format!("`{p}` is not a section")))?;
    }
    node.insert(parts[parts.len() - 1].to_string(), parsed);
    Ok(())
}

#[cfg(test)]
mod tests;

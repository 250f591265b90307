//! The foundation of configuration reading (docs/architecture.md, "Layers and data flow"): the
//! error every configuration section reports ([`ConfigError`], built with [`field`]) and
//! quantities with units ([`units`], docs/model.md §10). Every module's section uses these; the
//! whole configuration document, its presets and `--set` overrides are the scenario, a layer
//! above the simulator (`crate::scenario`).

pub mod units;

use thiserror::Error;

/// A configuration that cannot be used: names the field, the value and what was expected.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ConfigError {
    /// A field has a value outside its allowed range.
    #[error("{field} = {value} {expected}")]
    Field {
        /// Dotted key (`rotor.hinge_offset`).
        field: String,
        /// The value as written.
        value: String,
        /// What was expected (`must be smaller than rotor.radius = 8.0 m`).
        expected: String,
    },
    /// The text is not valid TOML, or a key is unknown or of the wrong type (where no place in
    /// the text is known).
    #[error("{0}")]
    Parse(String),
    /// The text is not valid TOML, or a key is unknown or of the wrong type, at a place in the
    /// text. One line: the place, the key when known, and what was expected.
    #[error("line {line}, column {column}: {message}")]
    Toml {
        /// Line, from 1.
        line: usize,
        /// Column in characters, from 1.
        column: usize,
        /// `rotor.blades: invalid type: string "four", expected u32`.
        message: String,
    },
    /// An override is not of the form `key=value`, or names an unknown key.
    #[error("--set {text}: {reason}")]
    Override {
        /// The override as given.
        text: String,
        /// What is wrong.
        reason: String,
    },
    /// No embedded configuration of that name.
    #[error("no preset named \"{name}\": the presets are {presets}")]
    UnknownPreset {
        /// The name asked for.
        name: String,
        /// The names that exist, comma-separated.
        presets: String,
    },
}

/// A [`ConfigError::Field`] for `field = value` with what was expected. A value that is a
/// number written out at length (an `f64` of 1e300 prints 301 digits) is shortened to
/// [`units::format_number`]'s form.
pub fn field(
    field: &str,
    value: impl std::fmt::Display,
    expected: impl Into<String>,
) -> ConfigError {
    ConfigError::Field {
        field: field.to_string(),
        value: short_number(value.to_string()),
        expected: expected.into(),
    }
}

/// `text` as written, unless it is a number longer than 16 characters: then in
/// [`units::format_number`]'s form.
fn short_number(text: String) -> String {
    match text.parse::<f64>() {
        Ok(x) if text.len() > 16 => units::format_number(x),
        _ => text,
    }
}

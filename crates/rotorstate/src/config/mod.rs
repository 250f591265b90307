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

impl ConfigError {
    /// The error with the field of a [`ConfigError::Field`] renamed by the first pair
    /// `(from, to)` whose `from` it is (a library key given to the user as an option:
    /// `("sync.check", "--check")`); other errors, and fields not listed, are given back as
    /// they are.
    pub fn renamed(self, names: &[(&str, &str)]) -> ConfigError {
        match self {
            ConfigError::Field {
                field,
                value,
                expected,
            } => ConfigError::Field {
                field: (names.iter().find(|(from, _)| *from == field))
                    .map_or(field, |(_, to)| to.to_string()),
                value,
                expected,
            },
            other => other,
        }
    }
}

/// The value of the choice named `text` (exactly) among `choices` of `(name, value)`, or an
/// error listing the names: `expected hann or boxcar`, `expected psd, csd, frf or coherence`.
/// The one parser behind the `FromStr` of the library's named choices (window, detrend,
/// scaling, spectral quantity, error metric, spillover arrangement), so that a command line,
/// a configuration or a script reads them alike.
pub fn choice<T: Copy>(text: &str, choices: &[(&str, T)]) -> Result<T, ConfigError> {
    if let Some(&(_, value)) = choices.iter().find(|(name, _)| *name == text) {
        return Ok(value);
    }
    let names: Vec<&str> = choices.iter().map(|c| c.0).collect();
    let list = match names.split_last() {
        Some((last, [])) => last.to_string(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        None => "nothing".to_string(),
    };
    Err(ConfigError::Parse(format!("expected {list}")))
}

/// `text` as written, unless it is a number longer than 16 characters: then in
/// [`units::format_number`]'s form.
fn short_number(text: String) -> String {
    match text.parse::<f64>() {
        Ok(x) if text.len() > 16 => units::format_number(x),
        _ => text,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn choice_finds_a_name_and_lists_the_names_otherwise() {
        let two = [("hann", 1), ("boxcar", 2)];
        assert_eq!(choice("boxcar", &two), Ok(2));
        let e = choice("hamming", &two).unwrap_err();
        assert_eq!(e.to_string(), "expected hann or boxcar");
        let four = [("psd", 1), ("csd", 2), ("frf", 3), ("coherence", 4)];
        let e = choice("PSD", &four).unwrap_err();
        assert_eq!(e.to_string(), "expected psd, csd, frf or coherence");
        assert_eq!(choice("a", &[("a", 0)]), Ok(0));
        assert_eq!(
            choice("b", &[("a", 0)]).unwrap_err().to_string(),
            "expected a"
        );
    }

    #[test]
    fn renamed_changes_only_a_listed_field() {
        let e = field("sync.check", 0, "must be between 1 and 64 frames");
        let names = [("sync.flywheel", "--flywheel"), ("sync.check", "--check")];
        assert_eq!(
            e.clone().renamed(&names).to_string(),
            "--check = 0 must be between 1 and 64 frames"
        );
        assert_eq!(e.clone().renamed(&[("sync.x", "--x")]), e);
        let parse = ConfigError::Parse("sync.check".into());
        assert_eq!(parse.clone().renamed(&names), parse);
    }
}

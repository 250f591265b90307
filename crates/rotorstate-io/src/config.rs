//! Loading configurations from files or presets, with `--set` overrides.

use std::path::Path;

use rotorstate::config::{Config, ConfigError};
use thiserror::Error;

/// A configuration that could not be loaded.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum LoadError {
    /// The file could not be read, or is not a regular file, or is too large.
    #[error(transparent)]
    Read(#[from] crate::input::InputError),
    /// The configuration is wrong: `file:line:column: message` when the place is known,
    /// `file: message` otherwise.
    #[error("{}", located(path, error))]
    Config {
        /// The file or `preset NAME`.
        path: String,
        /// What is wrong.
        error: ConfigError,
    },
}

fn located(path: &str, error: &ConfigError) -> String {
    match error {
        ConfigError::Toml {
            line,
            column,
            message,
        } => format!("{path}:{line}:{column}: {message}"),
        other => format!("{path}: {other}"),
    }
}

/// Where a configuration comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum Source<'a> {
    /// An embedded preset by name.
    Preset(&'a str),
    /// A TOML file.
    File(&'a Path),
}

/// Load and parse a configuration, applying `key=value` overrides (not yet checked).
pub fn load(source: Source<'_>, overrides: &[String]) -> Result<Config, LoadError> {
    match source {
        Source::Preset(name) => {
            Config::preset_with_overrides(name, overrides).map_err(|error| LoadError::Config {
                path: format!("preset {name}"),
                error,
            })
        }
        Source::File(path) => {
            let text =
                crate::input::read_input_text(path, crate::input::TEXT_LIMIT, "a configuration")?;
            Config::from_toml_with_overrides(&text, overrides).map_err(|error| LoadError::Config {
                path: path.display().to_string(),
                error,
            })
        }
    }
}

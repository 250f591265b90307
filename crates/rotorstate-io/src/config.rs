//! Loading configurations from files or presets, with `--set` overrides.

use std::path::Path;

use rotorstate::config::{Config, ConfigError};
use thiserror::Error;

/// A configuration that could not be loaded.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum LoadError {
    /// The file could not be read.
    #[error("cannot read configuration {path}: {error}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        error: std::io::Error,
    },
    /// The configuration is wrong.
    #[error("{path}: {error}")]
    Config {
        /// The file or `preset NAME`.
        path: String,
        /// What is wrong.
        error: ConfigError,
    },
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
            let text = std::fs::read_to_string(path).map_err(|error| LoadError::Read {
                path: path.display().to_string(),
                error,
            })?;
            Config::from_toml_with_overrides(&text, overrides).map_err(|error| LoadError::Config {
                path: path.display().to_string(),
                error,
            })
        }
    }
}

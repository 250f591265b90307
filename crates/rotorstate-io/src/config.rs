//! Loading configurations from files or presets, with `--set` overrides.

use std::path::Path;

use rotorstate::config::{Config, ConfigError};
use thiserror::Error;

/// A configuration that could not be loaded.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum LoadError {
    /// The file could not be read.
    #[error("cannot read configuration {path}: {source}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The configuration is wrong.
    #[error("{path}: {source}")]
    Config {
        /// The file or `preset NAME`.
        path: String,
        /// What is wrong.
        source: ConfigError,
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
            Config::preset_with_overrides(name, overrides).map_err(|source| LoadError::Config {
                path: format!("preset {name}"),
                source,
            })
        }
        Source::File(path) => {
            let text = std::fs::read_to_string(path).map_err(|source| LoadError::Read {
                path: path.display().to_string(),
                source,
            })?;
            Config::from_toml_with_overrides(&text, overrides).map_err(|source| LoadError::Config {
                path: path.display().to_string(),
                source,
            })
        }
    }
}

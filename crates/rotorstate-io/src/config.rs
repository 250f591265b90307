//! Loading configurations from files or presets, with `--set` overrides.

use std::path::Path;

use rotorstate::config::ConfigError;
use rotorstate::scenario::{Config, Setup};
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

impl<'a> Source<'a> {
    /// The source a command line names: the file `config` when given, else the preset
    /// `preset`, else `default_preset`.
    pub fn given(
        config: Option<&'a Path>,
        preset: Option<&'a str>,
        default_preset: &'a str,
    ) -> Self {
        match config {
            Some(path) => Source::File(path),
            None => Source::Preset(preset.unwrap_or(default_preset)),
        }
    }

    /// How messages name the source: `preset NAME`, or the file's path.
    pub fn name(&self) -> String {
        match self {
            Source::Preset(name) => format!("preset {name}"),
            Source::File(path) => path.display().to_string(),
        }
    }
}

/// Load a configuration as [`load`] does and check it ([`Config::check`]): the [`Setup`] a run
/// uses, or an error naming the source (`preset NAME: rotor.radius = …`).
pub fn load_setup(source: Source<'_>, overrides: &[String]) -> Result<Setup, LoadError> {
    let path = source.name();
    load(source, overrides)?
        .check()
        .map_err(|error| LoadError::Config { path, error })
}

/// [`load_setup`] of the rotor model alone ([`Config::model_only`]): the sections of a run are
/// neither used nor checked.
pub fn load_model_setup(source: Source<'_>, overrides: &[String]) -> Result<Setup, LoadError> {
    let path = source.name();
    load(source, overrides)?
        .model_only()
        .check()
        .map_err(|error| LoadError::Config { path, error })
}

/// Load and parse a configuration, applying `key=value` overrides (not yet checked).
pub fn load(source: Source<'_>, overrides: &[String]) -> Result<Config, LoadError> {
    match source {
        Source::Preset(name) => {
            Config::preset_with_overrides(name, overrides).map_err(|error| LoadError::Config {
                path: source.name(),
                error,
            })
        }
        Source::File(path) => {
            let text =
                crate::input::read_input_text(path, crate::input::TEXT_LIMIT, "a configuration")?;
            Config::from_toml_with_overrides(&text, overrides).map_err(|error| LoadError::Config {
                path: source.name(),
                error,
            })
        }
    }
}

/// Where a configuration comes from (`preset NAME` or the file's path) and its TOML text after
/// the `key=value` overrides — what travels with simulated data and reports. The file is read
/// as [`load`] reads it (special files refused, size bounded) and errors are located the same
/// way (`file:line:column: …`).
pub fn merged_text(
    source: Source<'_>,
    overrides: &[String],
) -> Result<(String, String), LoadError> {
    let name = source.name();
    let text = match source {
        Source::Preset(preset) => rotorstate::scenario::preset_text(preset)
            .map_err(|error| LoadError::Config {
                path: name.clone(),
                error,
            })?
            .to_string(),
        Source::File(path) => {
            crate::input::read_input_text(path, crate::input::TEXT_LIMIT, "a configuration")?
        }
    };
    let merged =
        rotorstate::scenario::merged_toml(&text, overrides).map_err(|error| LoadError::Config {
            path: name.clone(),
            error,
        })?;
    Ok((name, merged))
}

/// The configuration as [`load`] reads it, and its TOML text after the overrides
/// ([`merged_text`]): what a run uses and what travels with its output.
pub fn load_with_text(
    source: Source<'_>,
    overrides: &[String],
) -> Result<(Config, String), LoadError> {
    let (_, merged) = merged_text(source.clone(), overrides)?;
    Ok((load(source, overrides)?, merged))
}

/// The configuration embedded in a record (the TOML `text` of its
/// [`rotorstate::record::META_CONFIG`] metadata) with the overrides, and its text after them;
/// errors are named `the configuration embedded in the input`.
pub fn embedded(text: &str, overrides: &[String]) -> Result<(Config, String), LoadError> {
    let path = "the configuration embedded in the input";
    let error = |error| LoadError::Config {
        path: path.to_string(),
        error,
    };
    let merged = rotorstate::scenario::merged_toml(text, overrides).map_err(error)?;
    Ok((Config::from_toml(&merged).map_err(error)?, merged))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_configuration_comes_with_its_text_after_the_overrides() {
        let set = ["rotor.speed=30.0".to_string()];
        let source = Source::Preset("bittanti-lovera");
        let (config, text) = load_with_text(source.clone(), &set).unwrap();
        assert_eq!(config, load(source.clone(), &set).unwrap());
        assert_eq!(text, merged_text(source, &set).unwrap().1);
        assert_eq!(
            config.check().unwrap().rotor.speed().to_bits(),
            30f64.to_bits()
        );
        let (again, same) = embedded(&text, &[]).unwrap();
        assert_eq!((again, same), (config, text.clone()));
        let (slower, _) = embedded(&text, &["rotor.speed=20.0".to_string()]).unwrap();
        assert_eq!(
            slower.check().unwrap().rotor.speed().to_bits(),
            20f64.to_bits()
        );
        let e = embedded("[rotor\n", &[]).unwrap_err().to_string();
        assert!(
            e.starts_with("the configuration embedded in the input:1:"),
            "{e}"
        );
    }

    #[test]
    fn a_setup_that_fails_its_check_is_named_by_its_source() {
        let bad = ["rotor.hinge_offset=100".to_string()];
        let e = load_setup(Source::Preset("bittanti-lovera"), &bad).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("preset bittanti-lovera: rotor.hinge_offset = 100"),
            "{e}"
        );
        let ok = load_setup(Source::Preset("bittanti-lovera"), &[]).unwrap();
        let direct = Config::preset_with_overrides("bittanti-lovera", &[])
            .unwrap()
            .check();
        assert_eq!(Ok(ok), direct);
        assert_eq!(Source::File(Path::new("a/b.toml")).name(), "a/b.toml");
        assert_eq!(Source::Preset("prdl").name(), "preset prdl");
        let file = Path::new("r.toml");
        assert_eq!(
            Source::given(Some(file), Some("prdl"), "x"),
            Source::File(file)
        );
        assert_eq!(
            Source::given(None, Some("prdl"), "x"),
            Source::Preset("prdl")
        );
        assert_eq!(Source::given(None, None, "x"), Source::Preset("x"));
    }

    #[test]
    fn errors_name_the_file_line_and_column_on_one_line() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("run.toml");
        std::fs::write(&p, "[rotor]\nblades = \"three\"\n").unwrap();
        let e = load(Source::File(&p), &[]).unwrap_err().to_string();
        assert_eq!(
            e,
            format!(
                "{}:2:10: rotor.blades: invalid type: string \"three\", expected usize",
                p.display()
            )
        );
        std::fs::write(&p, "[rotor\nblades = 3\n").unwrap();
        for e in [
            load(Source::File(&p), &[]).unwrap_err().to_string(),
            merged_text(Source::File(&p), &[]).unwrap_err().to_string(),
        ] {
            assert_eq!(
                e,
                format!(
                    "{}:1:7: unclosed table, expected `]` in `[rotor`",
                    p.display()
                )
            );
        }
        let e = merged_text(Source::File(Path::new("/dev/zero")), &[])
            .unwrap_err()
            .to_string();
        assert_eq!(e, "/dev/zero is a character device, not a regular file");
    }
}

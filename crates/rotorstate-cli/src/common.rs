//! What every subcommand shares: configuration arguments, JSON output, error printing.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use rotorstate::config::units::format_number;
use rotorstate::scenario::{Config, Setup};
use rotorstate_io::config::{load, Source};

/// `--preset NAME | --config FILE [--set key=value]...`
#[derive(Args, Debug, Clone)]
pub struct ConfigArgs {
    /// An embedded configuration (see `rotorstate preset list`).
    #[arg(long, conflicts_with = "config", default_value = None)]
    pub preset: Option<String>,
    /// A TOML configuration file.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override a configuration key, e.g. --set rotor.speed="8 Hz" (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
}

impl ConfigArgs {
    /// The configuration file, if one was given (an input of the run).
    pub fn file(&self) -> Option<&Path> {
        self.config.as_deref()
    }

    /// Where the configuration comes from: the file, else the preset (`default_preset` when
    /// none is named).
    fn source<'a>(&'a self, default_preset: &'a str) -> Source<'a> {
        match (&self.config, &self.preset) {
            (Some(path), _) => Source::File(path),
            (None, name) => Source::Preset(name.as_deref().unwrap_or(default_preset)),
        }
    }

    /// The configuration as written (with overrides), defaulting to `default_preset`.
    pub fn load(&self, default_preset: &str) -> Result<Config> {
        Ok(load(self.source(default_preset), &self.overrides)?)
    }

    /// Where the configuration comes from (`preset NAME` or the file) and its TOML text after the
    /// overrides — what travels with simulated data and reports.
    pub fn merged_text(&self, default_preset: &str) -> Result<(String, String)> {
        let source = self.source(default_preset);
        Ok(rotorstate_io::config::merged_text(source, &self.overrides)?)
    }

    /// The checked configuration.
    pub fn setup(&self, default_preset: &str) -> Result<Setup> {
        let name = match self.source(default_preset) {
            Source::File(path) => path.display().to_string(),
            Source::Preset(name) => format!("preset {name}"),
        };
        self.load(default_preset)?.check().with_context(|| name)
    }
}

/// `--omega SPEED`: evaluate at another rotor speed.
#[derive(Args, Debug, Clone)]
pub struct SpeedArg {
    /// Rotor speed, e.g. "8 Hz", "480 rpm", 27 (rad/s) (default: rotor.speed).
    #[arg(long)]
    pub omega: Option<String>,
}

impl SpeedArg {
    /// The speed given, or `default` (rad/s).
    pub fn or(&self, default: f64) -> Result<f64> {
        match &self.omega {
            Some(t) => parse_speed(t, "--omega"),
            None => Ok(default),
        }
    }

    /// Where the speed `omega` (rad/s) came from, for the context of an error computed at it:
    /// `--omega = 27 rad/s` or `rotor.speed = 27 rad/s`.
    pub fn source(&self, omega: f64) -> String {
        let key = if self.omega.is_some() {
            "--omega"
        } else {
            "rotor.speed"
        };
        format!("{key} = {} rad/s", format_number(omega))
    }
}

/// Print a value as pretty JSON on stdout.
pub fn print_json<T: serde::Serialize>(value: &T) -> Result<()> {
    println!("{}", serde_json::to_string_pretty(value)?);
    Ok(())
}

/// Print an error and its causes on one line to stderr
/// ([`rotorstate_report::render::one_line`]).
pub fn report_error(e: &anyhow::Error) {
    eprintln!("error: {}", rotorstate_report::render::one_line(e.as_ref()));
}

/// Refuse, before any work, a run whose output files would overwrite one of its input files or
/// each other (by file identity; a table's sidecar `<file>.json` counts with it).
pub fn guard_outputs(inputs: &[Option<&Path>], outputs: &[Option<&Path>]) -> Result<()> {
    let inputs: Vec<&Path> = inputs.iter().flatten().copied().collect();
    let outputs: Vec<&Path> = outputs.iter().flatten().copied().collect();
    rotorstate_io::atomic::check_outputs(&inputs, &outputs)?;
    Ok(())
}

/// Parse a rotor speed given on the command line (`"8 Hz"`, `"480 rpm"`, `27` rad/s).
pub fn parse_speed(text: &str, option: &str) -> Result<f64> {
    let q = rotorstate::config::units::Rate::parse(text)
        .map_err(|e| anyhow::anyhow!("{option} {e}"))?;
    if !(q.value() > 0.0 && q.value().is_finite()) {
        anyhow::bail!("{option} = {} must be a rotor speed > 0", text.trim());
    }
    Ok(q.value())
}

/// `value` of `option` when it is finite, > 0 and at most `max` (in `unit`), or an error
/// naming the option, the value and the range.
pub fn positive_at_most(value: f64, option: &str, unit: &str, max: f64) -> Result<f64> {
    if !(value > 0.0 && value <= max) {
        anyhow::bail!(
            "{option} = {} {unit} must be > 0 and at most {} {unit}",
            format_number(value),
            format_number(max)
        );
    }
    Ok(value)
}

/// A progress bar of `len` steps drawn by the indicatif `template`, or a hidden one when
/// `visible` is false or stderr is not a terminal.
pub fn progress_bar(template: &str, len: u64, visible: bool) -> ProgressBar {
    if !visible || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(len);
    let style = ProgressStyle::with_template(template).expect("static template");
    b.set_style(style.progress_chars("=> "));
    b
}

/// A progress bar over the bytes of a file, shown only when the file is large enough for the
/// wait to be felt (64 MiB).
pub fn byte_progress(what: &str, total: u64) -> ProgressBar {
    let template = format!(
        "{{spinner}} {what} [{{bar:40}}] {{bytes}}/{{total_bytes}} {{bytes_per_sec}} eta {{eta}}"
    );
    progress_bar(&template, total, total >= 64 << 20)
}

/// Write a text file atomically (temporary name, then rename).
pub fn write_text(path: &std::path::Path, text: &str) -> Result<()> {
    rotorstate_io::write_atomically::<std::io::Error>(path, |w| w.write_all(text.as_bytes()))
        .with_context(|| format!("writing {}", path.display()))
}

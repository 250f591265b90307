//! What every subcommand shares: configuration arguments, JSON output, error printing.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use rotorstate::blade::BladeModes;
use rotorstate::config::units::{format_number, positive_at_most, rotor_speed};
use rotorstate::estimate::{
    AlphaSpec, Arrangement, ErrorMetric, EstimatorSpec, Method, MethodKind, ObserverGains,
};
use rotorstate::record::{Record, META_CONFIG};
use rotorstate::scenario::{Config, Setup};
use rotorstate_io::config::{load_setup, load_with_text, Source};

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
        Source::given(self.file(), self.preset.as_deref(), default_preset)
    }

    /// Where the configuration comes from (`preset NAME` or the file) and its TOML text after the
    /// overrides — what travels with simulated data and reports.
    pub fn merged_text(&self, default_preset: &str) -> Result<(String, String)> {
        let source = self.source(default_preset);
        Ok(rotorstate_io::config::merged_text(source, &self.overrides)?)
    }

    /// The configuration named by `--preset` or `--config`, else the one embedded in the
    /// `record` read from `file` ([`META_CONFIG`]), with the overrides; and its TOML text after
    /// them (what travels with an output made from the record).
    pub fn or_embedded(&self, record: &Record, file: &Path) -> Result<(Config, String)> {
        if self.preset.is_some() || self.config.is_some() {
            return Ok(load_with_text(self.source(""), &self.overrides)?);
        }
        let text = record.metadata.get(META_CONFIG).with_context(|| {
            format!(
                "{} carries no configuration; give --preset or --config for the nominal blade",
                file.display()
            )
        })?;
        Ok(rotorstate_io::config::embedded(text, &self.overrides)?)
    }

    /// The checked configuration ([`rotorstate_io::config::load_setup`]).
    pub fn setup(&self, default_preset: &str) -> Result<Setup> {
        Ok(load_setup(self.source(default_preset), &self.overrides)?)
    }

    /// The checked rotor model alone ([`rotorstate_io::config::load_model_setup`]): for the
    /// commands that use no sensors and run nothing.
    pub fn model_setup(&self, default_preset: &str) -> Result<Setup> {
        Ok(rotorstate_io::config::load_model_setup(
            self.source(default_preset),
            &self.overrides,
        )?)
    }

    /// The configuration as written, with the overrides (not checked: [`Self::setup`] checks).
    pub fn written(&self, default_preset: &str) -> Result<Config> {
        Ok(rotorstate_io::config::load(
            self.source(default_preset),
            &self.overrides,
        )?)
    }
}

/// The inverse filter's design rule, shared by `design-filter` and `estimate`:
/// `--error-bound E [--metric M] | --alpha A`, at harmonics `--harmonics H`.
#[derive(Args, Debug, Clone)]
pub struct DesignRuleArgs {
    /// Approximation-error bound E of the design rule: the largest α with error ≤ E at every
    /// harmonic 1..H (inverse filter).
    #[arg(long, default_value_t = 0.05, conflicts_with = "alpha")]
    pub error_bound: f64,
    /// The error the bound applies to: magnitude (the paper's ε = |1 − |g||) or complex
    /// (|F D_K − I| = |g − 1|, phase included).
    #[arg(long, default_value = "magnitude")]
    pub metric: ErrorMetric,
    /// A given degree of stability α instead, per rev (α/Ω) — the value `design-filter` prints.
    #[arg(long)]
    pub alpha: Option<f64>,
    /// Harmonics 1..H at which the error is bounded and reported (and of the harmonic
    /// estimator).
    #[arg(long, default_value_t = 8)]
    pub harmonics: usize,
}

/// Largest degree of stability α/Ω accepted by `--alpha`, per rev: a filter pole a thousand
/// times faster than the rotor is far beyond any useful design.
const MAX_ALPHA_PER_REV: f64 = 1e3;

impl DesignRuleArgs {
    /// The estimator `method` of `modes` modes from the `sensors` (numbered from 1; empty: the
    /// first ones) with this design rule at the rotor `speed` (rad/s): what `estimate` and
    /// `serve` design (the kinematic observer with the thesis's gains, the harmonic estimator
    /// in the inverse arrangement).
    pub fn estimator_spec(
        &self,
        method: MethodKind,
        modes: usize,
        sensors: &[usize],
        speed: f64,
    ) -> Result<EstimatorSpec> {
        let method = match method {
            MethodKind::Inverse => Method::Inverse {
                alpha: self.alpha(speed)?,
            },
            MethodKind::Kinematic => Method::Kinematic {
                gains: ObserverGains::thesis(),
            },
            MethodKind::Harmonic => Method::Harmonic {
                arrangement: Arrangement::Inverse,
            },
        };
        Ok(EstimatorSpec {
            method,
            modes,
            sensors: sensors.to_vec(),
            harmonics: self.harmonics,
        })
    }

    /// α given (`--alpha` per rev times the rotor `speed`, rad/s) or by the error bound.
    pub fn alpha(&self, speed: f64) -> Result<AlphaSpec> {
        Ok(match self.alpha {
            Some(per_rev) => AlphaSpec::Given(
                positive_at_most(per_rev, "--alpha", "per rev", MAX_ALPHA_PER_REV)? * speed,
            ),
            None => AlphaSpec::ErrorBound {
                bound: self.error_bound,
                metric: self.metric,
            },
        })
    }
}

/// The configuration (`default_preset` when none is named), the rotor speed (rad/s) and the
/// blade's modes at that speed.
pub fn nominal(
    config: &ConfigArgs,
    speed: &SpeedArg,
    default_preset: &str,
) -> Result<(Setup, f64, BladeModes)> {
    let setup = config.setup(default_preset)?;
    let omega = speed.or(setup.rotor.speed())?;
    let modes = setup
        .blade
        .modes_at(omega)
        .with_context(|| format!("computing blade modes at {}", speed.source(omega)))?;
    Ok((setup, omega, modes))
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
            Some(t) => Ok(rotor_speed(t, "--omega")?),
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

/// Sensor stations as a command is given them (`--sensors`): radius fractions `x/R` or radii
/// with a unit — or one `place --json` output file (`*.json`), whose best stations are taken
/// (docs/model.md §4.4), so a placement feeds the design and the simulation as written.
pub fn stations_arg(given: &[String], option: &str) -> Result<Vec<String>> {
    let [file] = given else {
        return Ok(given.to_vec());
    };
    if !file.ends_with(".json") {
        return Ok(given.to_vec());
    }
    let text = read_text_option(Path::new(file), option, "a place --json output")?;
    let placed: serde_json::Value = serde_json::from_str(&text).with_context(|| {
        format!("{option} {file}: not JSON (expected the output of place --json)")
    })?;
    let stations = placed["best"]["stations"].as_array().with_context(|| {
        format!("{option} {file}: no best.stations (expected the output of place --json)")
    })?;
    stations
        .iter()
        .map(|x| x.as_f64().map(|x| format!("{x}")))
        .collect::<Option<Vec<String>>>()
        .with_context(|| format!("{option} {file}: best.stations must be radius fractions"))
}

/// A small text file given to `option` (a JSON design or placement): a regular file of at
/// most [`rotorstate_io::input::TEXT_LIMIT`] bytes of UTF-8, refused otherwise before it is
/// read (a FIFO would hang the command, `/dev/zero` exhaust its memory).
pub fn read_text_option(path: &Path, option: &str, what: &'static str) -> Result<String> {
    rotorstate_io::read_input_text(path, rotorstate_io::input::TEXT_LIMIT, what)
        .with_context(|| option.to_string())
}

/// The help of every command's `--json`.
pub const JSON_HELP: &str = "Print the result as JSON instead of text.";

/// Print the command's result: `as_json()` as pretty JSON when `json` (`--json`) is set, else
/// `as_text()` as it is.
pub fn print_either<J: serde::Serialize>(
    json: bool,
    as_json: impl FnOnce() -> J,
    as_text: impl FnOnce() -> String,
) -> Result<()> {
    match json {
        true => println!("{}", serde_json::to_string_pretty(&as_json())?),
        false => print!("{}", as_text()),
    }
    Ok(())
}

/// `Wrote PATH` on a line of its own when a file was written, else nothing.
pub fn wrote(path: Option<&Path>) -> String {
    path.map(|p| format!("Wrote {}\n", p.display()))
        .unwrap_or_default()
}

/// Print an error and its causes on one line to stderr
/// ([`rotorstate_report::render::one_line`]).
pub fn report_error(e: &anyhow::Error) {
    eprintln!("error: {}", rotorstate_report::render::one_line(e.as_ref()));
}

/// Refuse, before any work, a run whose output files would overwrite one of its input files or
/// each other (by file identity; a table's sidecar `<file>.json` counts with it).
pub use rotorstate_io::atomic::check_given_outputs as guard_outputs;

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
pub use rotorstate_io::atomic::write_text;

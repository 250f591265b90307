//! Blade pitch: pilot controls through the swashplate plus individual and higher-harmonic inputs
//! `θ_k^ind(t)` (docs/model.md §5), configured by `[[pitch]]` entries.
//!
//! The pitch of blade `k` at the rotation axis (twist excluded) is
//! `θ_k = u_0 + u_1c cos ψ_k + u_1s sin ψ_k + Σ θ_k^ind`, where `(u_0, u_1c, u_1s)` are the pilot
//! controls `(θ_0, θ_1c, θ_1s)` plus every input whose `target` is a swashplate channel
//! (`collective`, `cyclic_cos`, `cyclic_sin`; HHC), and `θ_k^ind` the inputs with
//! `target = "blades"` (IBC), applied to the blades listed in `blades` (all by default).
//!
//! Signals `s(t)`, zero before `start` (`τ = t − start`):
//! - `harmonic`: `A cos(n ψ_arg + φ)` with `ψ_arg = ψ_k` for blade inputs (n/rev in the rotating
//!   frame) and `ψ` (reference azimuth) for swashplate inputs.
//! - `multisine`: `A Σ_{m=1..M} cos(ω_m τ + φ_m)` with Schroeder's low-crest-factor phases
//!   `φ_m = −π m (m − 1)/M` (Schroeder 1970) — the multiharmonic identification input.
//! - `step`: `A`.
//! - `chirp`: `A sin(ω_0 τ + (ω_1 − ω_0) τ²/(2T))` for `0 ≤ τ ≤ T`, zero after (linear sweep).
//! - `prbs`: `±A`, a new pseudo-random sign every `period`, from a seeded counter-based generator
//!   (SplitMix64 of `seed` and the bit index; not a maximal-length LFSR sequence).
//! - `file`: a time series read from a CSV file by `rotorstate-io` (`time_s` plus one column
//!   `pitch_rad`, or `b{k}_pitch_rad` per blade for `target = "blades"`), sampled at the output
//!   rate with one row per output sample, linear in between.

use std::f64::consts::PI;
use std::sync::Arc;

use serde::{Deserialize, Deserializer};

use super::RotorError;
use crate::config::units::{Angle, Frequency, Time};
use crate::config::{field, ConfigError};

/// One `[[pitch]]` entry as written (docs/model.md §5): where the input acts, when it starts and
/// its signal. Each kind of signal has exactly the keys it uses and `blades` belongs to
/// `target = "blades"` only, so a key of another kind, or a blade list on a swashplate input,
/// is refused where the entry is read ([`PitchConfig::from_table`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PitchConfig {
    /// `target` (with `blades`): where the input acts, `collective` by default.
    pub target: TargetConfig,
    /// `start`: start time, s (default 0).
    pub start: Option<Time>,
    /// `kind` and its keys.
    pub signal: SignalConfig,
}

/// `target` of a `[[pitch]]` entry as written.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
enum TargetName {
    /// Added to `θ_0` (the default).
    #[default]
    Collective,
    /// Added to `θ_1c`.
    CyclicCos,
    /// Added to `θ_1s`.
    CyclicSin,
    /// Added to the pitch of individual blades.
    Blades,
}

/// Where a `[[pitch]]` input acts, as written.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum TargetConfig {
    /// `target = "collective"` (the default).
    #[default]
    Collective,
    /// `target = "cyclic_cos"`.
    CyclicCos,
    /// `target = "cyclic_sin"`.
    CyclicSin,
    /// `target = "blades"` with `blades` (from 1; all blades when omitted).
    Blades(Option<Vec<usize>>),
}

/// The `kind` of a `[[pitch]]` signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
enum SignalKind {
    /// [`HarmonicConfig`].
    Harmonic,
    /// [`MultisineConfig`].
    Multisine,
    /// [`StepConfig`].
    Step,
    /// [`ChirpConfig`].
    Chirp,
    /// [`PrbsConfig`].
    Prbs,
    /// [`FileConfig`].
    File,
}

/// A `[[pitch]]` signal as written: `kind` and the keys of that kind (docs/model.md §5).
#[derive(Debug, Clone, PartialEq)]
pub enum SignalConfig {
    /// `kind = "harmonic"`.
    Harmonic(HarmonicConfig),
    /// `kind = "multisine"`.
    Multisine(MultisineConfig),
    /// `kind = "step"`.
    Step(StepConfig),
    /// `kind = "chirp"`.
    Chirp(ChirpConfig),
    /// `kind = "prbs"`.
    Prbs(PrbsConfig),
    /// `kind = "file"`.
    File(FileConfig),
}

/// `kind = "harmonic"`: `A cos(n ψ_arg + φ)`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HarmonicConfig {
    /// Amplitude `A` (rad, or `"0.5 deg"`).
    pub amplitude: Angle,
    /// Harmonic number `n` per rev (may be fractional).
    pub per_rev: f64,
    /// Phase `φ` (default 0).
    pub phase: Option<Angle>,
}

/// `kind = "multisine"`: `A Σ cos(ω_m τ + φ_m)` with Schroeder's phases.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MultisineConfig {
    /// Amplitude of each component.
    pub amplitude: Angle,
    /// Component frequencies: `"2/rev"`, `"1.5 Hz"`, or a number in rad/s.
    pub frequencies: Vec<Frequency>,
}

/// `kind = "step"`: `A` from `start`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepConfig {
    /// Amplitude `A`.
    pub amplitude: Angle,
}

/// `kind = "chirp"`: a linear sweep from `from` to `to` over `duration`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChirpConfig {
    /// Amplitude `A`.
    pub amplitude: Angle,
    /// Start frequency (`"0.5/rev"`, `"2 Hz"`, or rad/s).
    pub from: Frequency,
    /// End frequency, likewise.
    pub to: Frequency,
    /// Sweep duration `T`.
    pub duration: Time,
}

/// `kind = "prbs"`: `±A`, a new pseudo-random sign every `period`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrbsConfig {
    /// Amplitude `A`.
    pub amplitude: Angle,
    /// Clock period.
    pub period: Time,
    /// Seed (default `simulation.seed` plus the entry's number).
    pub seed: Option<u64>,
}

/// `kind = "file"`: a time series read from a CSV file (by `rotorstate-io`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileConfig {
    /// CSV file path.
    pub path: String,
}

/// Where a pitch input acts.
#[derive(Debug, Clone, PartialEq)]
pub enum PitchTarget {
    /// Added to `θ_0`.
    Collective,
    /// Added to `θ_1c`.
    CyclicCos,
    /// Added to `θ_1s`.
    CyclicSin,
    /// Added to the pitch of these blades (indices from 0).
    Blades(Vec<usize>),
}

/// A pitch time series from a file: samples at a fixed rate from `t = 0`, one column (all target
/// blades) or one per blade.
#[derive(Debug, Clone, PartialEq)]
pub struct PitchSeries {
    /// Sample rate, Hz.
    pub rate: f64,
    /// Columns of pitch values, rad: one, or one per blade (blade 1 first).
    pub columns: Vec<Vec<f64>>,
}

impl PitchSeries {
    /// Value of column `col` at time `t` (s), linear between samples, held beyond the ends.
    pub fn at(&self, col: usize, t: f64) -> f64 {
        let v = &self.columns[col];
        let x = t * self.rate;
        if x <= 0.0 {
            return v[0];
        }
        let i = x.floor() as usize;
        if i + 1 >= v.len() {
            return v[v.len() - 1];
        }
        let f = x - i as f64;
        v[i] + f * (v[i + 1] - v[i])
    }
}

/// The signal of a pitch input.
#[derive(Debug, Clone, PartialEq)]
pub enum PitchSignal {
    /// `A cos(n ψ_arg + φ)`.
    Harmonic {
        /// Amplitude, rad.
        amplitude: f64,
        /// Harmonic per rev.
        per_rev: f64,
        /// Phase, rad.
        phase: f64,
    },
    /// `A Σ cos(ω_m τ + φ_m)`, Schroeder phases.
    Multisine {
        /// Amplitude of each component, rad.
        amplitude: f64,
        /// Frequencies `ω_m`, rad/s.
        frequencies: Vec<f64>,
        /// Phases `φ_m`, rad.
        phases: Vec<f64>,
    },
    /// `A` from `start`.
    Step {
        /// Amplitude, rad.
        amplitude: f64,
    },
    /// Linear sweep.
    Chirp {
        /// Amplitude, rad.
        amplitude: f64,
        /// Start frequency, rad/s.
        from: f64,
        /// End frequency, rad/s.
        to: f64,
        /// Sweep duration, s.
        duration: f64,
    },
    /// Pseudo-random binary sequence `±A`.
    Prbs {
        /// Amplitude, rad.
        amplitude: f64,
        /// Clock period, s.
        period: f64,
        /// Seed.
        seed: u64,
    },
    /// A time series from a file (loaded by the caller).
    File {
        /// The path as configured.
        path: String,
        /// The data, once attached.
        data: Option<Arc<PitchSeries>>,
    },
}

/// Schroeder's phases `φ_m = −π m (m − 1)/M`, m = 1..M, for a flat multisine of `count`
/// components with a low crest factor.
pub fn schroeder_phases(count: usize) -> Vec<f64> {
    let m = count as f64;
    (1..=count)
        .map(|k| -PI * k as f64 * (k as f64 - 1.0) / m)
        .collect()
}

/// SplitMix64: a counter-based 64-bit mix (Steele, Lea & Flood 2014).
fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl PitchSignal {
    /// The signal at time since start `tau` (s, ≥ 0), with `psi_arg` the azimuth it follows
    /// (harmonics) and `col` the file column to read. Rad.
    fn value(&self, tau: f64, psi_arg: f64, col: usize) -> f64 {
        match self {
            PitchSignal::Harmonic {
                amplitude,
                per_rev,
                phase,
            } => amplitude * (per_rev * psi_arg + phase).cos(),
            PitchSignal::Multisine {
                amplitude,
                frequencies,
                phases,
            } => {
                amplitude
                    * frequencies
                        .iter()
                        .zip(phases)
                        .map(|(w, p)| (w * tau + p).cos())
                        .sum::<f64>()
            }
            PitchSignal::Step { amplitude } => *amplitude,
            PitchSignal::Chirp {
                amplitude,
                from,
                to,
                duration,
            } => {
                if tau > *duration {
                    0.0
                } else {
                    amplitude * (from * tau + (to - from) * tau * tau / (2.0 * duration)).sin()
                }
            }
            PitchSignal::Prbs {
                amplitude,
                period,
                seed,
            } => {
                let index = (tau / period).floor() as u64;
                let bit = splitmix64(seed ^ splitmix64(index)) >> 63;
                if bit == 1 {
                    *amplitude
                } else {
                    -amplitude
                }
            }
            PitchSignal::File { data, .. } => data.as_ref().map(|d| d.at(col, tau)).unwrap_or(0.0),
        }
    }
}

/// A checked pitch input.
#[derive(Debug, Clone, PartialEq)]
pub struct PitchInput {
    /// The signal.
    pub signal: PitchSignal,
    /// Where it acts.
    pub target: PitchTarget,
    /// Start time, s.
    pub start: f64,
}

impl<'de> Deserialize<'de> for PitchConfig {
    /// Read through [`PitchConfig::from_table`], with the entry named `pitch` (the scenario
    /// loader numbers the entries, `pitch[2]`).
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let table = toml::Table::deserialize(d)?;
        PitchConfig::from_table("pitch", table).map_err(serde::de::Error::custom)
    }
}

impl PitchConfig {
    /// Read the table of one `[[pitch]]` entry named `entry` (`pitch[2]`) in messages: `kind`,
    /// `target` and `blades`, `start`, then the keys of the kind, each by serde. An error names
    /// `entry.key`, the value and what was expected, in one line.
    pub fn from_table(entry: &str, mut table: toml::Table) -> Result<PitchConfig, ConfigError> {
        let key = |k: &str| format!("{entry}.{k}");
        let kind: SignalKind = match table.remove("kind") {
            None => return Err(field(&key("kind"), "(missing)", format!("must be {KINDS}"))),
            Some(v) => v
                .clone()
                .try_into()
                .map_err(|_| field(&key("kind"), &v, format!("must be {KINDS}")))?,
        };
        let start = match table.remove("start") {
            None => None,
            Some(v) => Some(Time::deserialize(v).map_err(|e| value_error(&key("start"), &e))?),
        };
        let blades = match table.remove("blades") {
            None => None,
            Some(v) => {
                Some(Vec::<usize>::deserialize(v).map_err(|e| value_error(&key("blades"), &e))?)
            }
        };
        let target = match table.remove("target") {
            None => TargetName::Collective,
            Some(v) => v.clone().try_into().map_err(|_| {
                field(
                    &key("target"),
                    &v,
                    "must be \"collective\", \"cyclic_cos\", \"cyclic_sin\" or \"blades\"",
                )
            })?,
        };
        let target = match (target, blades) {
            (TargetName::Blades, blades) => TargetConfig::Blades(blades),
            (_, Some(b)) => {
                return Err(field(
                    &key("blades"),
                    format!("{b:?}"),
                    "is only used with target = \"blades\"",
                ))
            }
            (TargetName::Collective, None) => TargetConfig::Collective,
            (TargetName::CyclicCos, None) => TargetConfig::CyclicCos,
            (TargetName::CyclicSin, None) => TargetConfig::CyclicSin,
        };
        let rest = toml::Value::Table(table);
        let signal = match kind {
            SignalKind::Harmonic => SignalConfig::Harmonic(keys_of(entry, "harmonic", rest)?),
            SignalKind::Multisine => SignalConfig::Multisine(keys_of(entry, "multisine", rest)?),
            SignalKind::Step => SignalConfig::Step(keys_of(entry, "step", rest)?),
            SignalKind::Chirp => SignalConfig::Chirp(keys_of(entry, "chirp", rest)?),
            SignalKind::Prbs => SignalConfig::Prbs(keys_of(entry, "prbs", rest)?),
            SignalKind::File => SignalConfig::File(keys_of(entry, "file", rest)?),
        };
        Ok(PitchConfig {
            target,
            start,
            signal,
        })
    }

    /// Check entry `index` (from 1) of `[[pitch]]` for a rotor of `blades` blades turning at
    /// `rotor_speed` rad/s (which `"n/rev"` frequencies multiply): the values (the keys are
    /// settled by [`PitchConfig::from_table`]); `default_seed` seeds a PRBS without its own seed.
    pub fn check(
        &self,
        index: usize,
        blades: usize,
        rotor_speed: f64,
        default_seed: u64,
    ) -> Result<PitchInput, ConfigError> {
        let name = |f: &str| format!("pitch[{index}].{f}");
        let target = match &self.target {
            TargetConfig::Collective => PitchTarget::Collective,
            TargetConfig::CyclicCos => PitchTarget::CyclicCos,
            TargetConfig::CyclicSin => PitchTarget::CyclicSin,
            TargetConfig::Blades(None) => PitchTarget::Blades((0..blades).collect()),
            TargetConfig::Blades(Some(list)) => {
                if list.iter().any(|k| !(1..=blades).contains(k)) {
                    return Err(field(
                        &name("blades"),
                        format!("{list:?}"),
                        format!("must list blades between 1 and rotor.blades = {blades}"),
                    ));
                }
                PitchTarget::Blades(list.iter().map(|k| k - 1).collect())
            }
        };
        let start = match &self.start {
            None => 0.0,
            Some(t) if t.value().is_finite() && t.value() >= 0.0 => t.value(),
            Some(t) => return Err(field(&name("start"), t.written(), "must be ≥ 0 s")),
        };
        if matches!(self.signal, SignalConfig::File(_)) && start > 0.0 {
            return Err(field(
                &name("start"),
                start,
                "must be 0 for a file input (the file starts at t = 0)",
            ));
        }
        let seed = default_seed.wrapping_add(index as u64);
        Ok(PitchInput {
            signal: self.signal.check(&name, rotor_speed, seed)?,
            target,
            start,
        })
    }
}

impl PitchConfig {
    /// A note for entry `index` (from 1) when a frequency of its signal is written as a bare
    /// number: legal (rad/s), but easily meant as Hz or /rev, so the caller says how it was read.
    pub fn bare_frequency_note(&self, index: usize) -> Option<String> {
        let (key, values): (&str, Vec<&Frequency>) = match &self.signal {
            SignalConfig::Multisine(m) => ("frequencies", m.frequencies.iter().collect()),
            SignalConfig::Chirp(c) => ("from, to", vec![&c.from, &c.to]),
            _ => return None,
        };
        let bare: Vec<String> = values
            .iter()
            .filter(|f| f.is_bare_number())
            .map(|f| crate::config::units::format_number(f.rad_s(0.0)))
            .collect();
        (!bare.is_empty()).then(|| {
            format!(
                "pitch[{index}].{key}: [{}] read as rad/s (bare numbers); write \"2 Hz\" or \"2/rev\" to say which",
                bare.join(", ")
            )
        })
    }
}

impl SignalConfig {
    /// The checked signal; `name` makes a key's full name, `rotor_speed` (rad/s) resolves
    /// `"n/rev"` frequencies, `default_seed` seeds a PRBS without its own seed.
    fn check(
        &self,
        name: &dyn Fn(&str) -> String,
        rotor_speed: f64,
        default_seed: u64,
    ) -> Result<PitchSignal, ConfigError> {
        let amplitude = |a: &Angle| -> Result<f64, ConfigError> {
            if a.value().is_finite() && a.value().abs() <= PI / 4.0 {
                Ok(a.value())
            } else {
                Err(field(
                    &name("amplitude"),
                    a.written(),
                    "must be within ±45 deg",
                ))
            }
        };
        let positive = |v: f64, written: &str, key: &str, expected: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(field(&name(key), written, expected))
            }
        };
        Ok(match self {
            SignalConfig::Harmonic(h) => {
                if !(0.0..=100.0).contains(&h.per_rev) {
                    return Err(field(&name("per_rev"), h.per_rev, "must be in [0, 100]"));
                }
                PitchSignal::Harmonic {
                    amplitude: amplitude(&h.amplitude)?,
                    per_rev: h.per_rev,
                    phase: h.phase.as_ref().map_or(0.0, |p| p.value()),
                }
            }
            SignalConfig::Multisine(m) => {
                if m.frequencies.is_empty() {
                    return Err(field(
                        &name("frequencies"),
                        "[]",
                        "must list at least one frequency",
                    ));
                }
                let frequencies = m
                    .frequencies
                    .iter()
                    .enumerate()
                    .map(|(i, w)| {
                        let key = format!("frequencies[{}]", i + 1);
                        positive(w.rad_s(rotor_speed), w.written(), &key, "must be > 0")
                    })
                    .collect::<Result<Vec<f64>, _>>()?;
                PitchSignal::Multisine {
                    amplitude: amplitude(&m.amplitude)?,
                    phases: schroeder_phases(frequencies.len()),
                    frequencies,
                }
            }
            SignalConfig::Step(s) => PitchSignal::Step {
                amplitude: amplitude(&s.amplitude)?,
            },
            SignalConfig::Chirp(c) => PitchSignal::Chirp {
                amplitude: amplitude(&c.amplitude)?,
                from: positive(
                    c.from.rad_s(rotor_speed),
                    c.from.written(),
                    "from",
                    "must be > 0",
                )?,
                to: positive(c.to.rad_s(rotor_speed), c.to.written(), "to", "must be > 0")?,
                duration: positive(
                    c.duration.value(),
                    c.duration.written(),
                    "duration",
                    "must be > 0 s",
                )?,
            },
            SignalConfig::Prbs(p) => PitchSignal::Prbs {
                amplitude: amplitude(&p.amplitude)?,
                period: positive(
                    p.period.value(),
                    p.period.written(),
                    "period",
                    "must be > 0 s",
                )?,
                seed: p.seed.unwrap_or(default_seed),
            },
            SignalConfig::File(f) => PitchSignal::File {
                path: f.path.clone(),
                data: None,
            },
        })
    }
}

const KINDS: &str = "\"harmonic\", \"multisine\", \"step\", \"chirp\", \"prbs\" or \"file\"";

/// The keys of `kind` in `rest` (the entry without `kind`, `target`, `blades`, `start`), read by
/// serde: a missing key, a key the kind does not use, or a value of the wrong type or unit, named
/// as `entry.key`.
fn keys_of<T: serde::de::DeserializeOwned>(
    entry: &str,
    kind: &str,
    rest: toml::Value,
) -> Result<T, ConfigError> {
    T::deserialize(rest).map_err(|e| {
        let message = e.message().trim_end().to_string();
        let quoted: Vec<&str> = message.split('`').skip(1).step_by(2).collect();
        if let Some(k) = message
            .strip_prefix("missing field `")
            .and_then(|m| m.split('`').next())
        {
            field(
                &format!("{entry}.{k}"),
                "(missing)",
                format!("must be given for kind = \"{kind}\""),
            )
        } else if message.starts_with("unknown field `") {
            field(
                &format!("{entry}.{}", quoted[0]),
                "(given)",
                format!(
                    "is not used by kind = \"{kind}\" (it uses {})",
                    quoted[1..].join(", ")
                ),
            )
        } else {
            let k = type_error_key(&e).map_or(String::new(), |k| format!(".{k}"));
            ConfigError::Parse(format!("{entry}{k}: {}", message.replace('\n', " ")))
        }
    })
}

/// A value of the wrong type or unit at `key`, in one line, as the other sections' type errors
/// read (`key: what was expected`; the message quotes the value).
fn value_error(key: &str, e: &toml::de::Error) -> ConfigError {
    ConfigError::Parse(format!(
        "{key}: {}",
        e.message().trim_end().replace('\n', " ")
    ))
}

/// The key (`amplitude`, `frequencies[2]`) a toml error about a value points at: the
/// deserializer of a parsed table ends its text with "in `key`".
fn type_error_key(e: &toml::de::Error) -> Option<String> {
    let full = e.to_string();
    full.trim_end()
        .rsplit_once("\nin `")
        .map(|(_, k)| k.trim_end_matches('`').to_string())
}

/// Pilot controls and pitch inputs: everything that sets blade pitch during a run.
#[derive(Debug, Clone, PartialEq)]
pub struct PitchSchedule {
    blades: usize,
    controls: [f64; 3],
    inputs: Vec<PitchInput>,
    /// `(sin, cos)` of the blade offsets `2πk/b`.
    offsets: Vec<(f64, f64)>,
}

impl PitchSchedule {
    /// A schedule for `blades` blades with pilot controls `(θ_0, θ_1c, θ_1s)` (rad) and inputs.
    pub fn new(blades: usize, controls: [f64; 3], inputs: Vec<PitchInput>) -> Self {
        PitchSchedule {
            blades,
            controls,
            inputs,
            offsets: (0..blades)
                .map(|k| crate::record::blade_azimuth(0.0, k + 1, blades).sin_cos())
                .collect(),
        }
    }

    /// The pilot controls `(θ_0, θ_1c, θ_1s)`, rad.
    pub fn controls(&self) -> [f64; 3] {
        self.controls
    }

    /// The same schedule with other pilot controls (trim).
    pub fn with_controls(&self, controls: [f64; 3]) -> Self {
        PitchSchedule {
            controls,
            ..self.clone()
        }
    }

    /// The same pilot controls without any input (the steady flight condition).
    pub fn controls_only(&self) -> Self {
        PitchSchedule::new(self.blades, self.controls, Vec::new())
    }

    /// The inputs.
    pub fn inputs(&self) -> &[PitchInput] {
        &self.inputs
    }

    /// Attach the data of input `i`'s file (from 0), checked against an output grid of `samples`
    /// samples at `rate` Hz: the file must have exactly one row per output sample at that rate
    /// (`file_rate` Hz, `series.columns` of `file_rows` rows), one column for a swashplate target
    /// or a `b{k}` column per blade for `target = "blades"`.
    pub fn attach_series(
        &mut self,
        i: usize,
        series: PitchSeries,
        rate: f64,
        samples: usize,
    ) -> Result<(), RotorError> {
        let blades = self.blades;
        let input = &mut self.inputs[i];
        let path = match &input.signal {
            PitchSignal::File { path, .. } => path.clone(),
            _ => panic!("pitch input {} does not read a file", i + 1),
        };
        let bad = |reason: String| RotorError::PitchFile {
            input: i + 1,
            path: path.clone(),
            reason,
        };
        if ((series.rate - rate) / rate).abs() > 1e-6 {
            return Err(bad(format!(
                "sampled at {} Hz, but the simulation writes {} samples per second: resample the file to the output rate",
                fmt_g(series.rate),
                fmt_g(rate)
            )));
        }
        let rows = series.columns.first().map(|c| c.len()).unwrap_or(0);
        if rows != samples {
            return Err(bad(format!(
                "has {rows} rows, but the run needs {samples} (one per output sample from t = 0 to the end)"
            )));
        }
        let want = match input.target {
            PitchTarget::Blades(_) => [1, blades],
            _ => [1, 1],
        };
        if !want.contains(&series.columns.len()) {
            return Err(bad(format!(
                "has {} pitch columns; expected {}",
                series.columns.len(),
                if want[1] == 1 {
                    "1 (pitch_rad)".to_string()
                } else {
                    format!("1 (pitch_rad) or {blades} (b1_pitch_rad … b{blades}_pitch_rad)")
                }
            )));
        }
        if let Some(v) = series
            .columns
            .iter()
            .flatten()
            .find(|v| !v.is_finite() || v.abs() > PI / 2.0)
        {
            return Err(bad(format!(
                "contains the pitch value {v} rad; values must be finite and within ±90 deg"
            )));
        }
        input.signal = PitchSignal::File {
            path,
            data: Some(Arc::new(series)),
        };
        Ok(())
    }

    /// Check that every file input has its data.
    pub fn check_loaded(&self) -> Result<(), RotorError> {
        for (i, input) in self.inputs.iter().enumerate() {
            if let PitchSignal::File { path, data: None } = &input.signal {
                return Err(RotorError::PitchFileNotLoaded {
                    input: i + 1,
                    path: path.clone(),
                });
            }
        }
        Ok(())
    }

    /// Blade pitch at the rotation axis (rad, twist excluded) at time `t` (s) with the reference
    /// blade at azimuth `psi` (rad), into `out` (one per blade).
    ///
    /// # Panics
    /// If `out` does not have one entry per blade.
    #[track_caller]
    #[inline]
    pub fn pitch(&self, t: f64, psi: f64, out: &mut [f64]) {
        assert_eq!(out.len(), self.blades, "one pitch per blade");
        let mut u = self.controls;
        out.iter_mut().for_each(|o| *o = 0.0);
        for input in &self.inputs {
            let tau = t - input.start;
            if tau < 0.0 {
                continue;
            }
            match &input.target {
                PitchTarget::Collective => u[0] += input.signal.value(tau, psi, 0),
                PitchTarget::CyclicCos => u[1] += input.signal.value(tau, psi, 0),
                PitchTarget::CyclicSin => u[2] += input.signal.value(tau, psi, 0),
                PitchTarget::Blades(list) => {
                    let per_blade = matches!(&input.signal, PitchSignal::File { data: Some(d), .. } if d.columns.len() > 1);
                    for &k in list {
                        let psi_k = crate::record::blade_azimuth(psi, k + 1, self.blades);
                        let col = if per_blade { k } else { 0 };
                        out[k] += input.signal.value(tau, psi_k, col);
                    }
                }
            }
        }
        let (s0, c0) = psi.sin_cos();
        for (o, &(so, co)) in out.iter_mut().zip(&self.offsets) {
            let (s, c) = (s0 * co + c0 * so, c0 * co - s0 * so);
            *o += u[0] + u[1] * c + u[2] * s;
        }
    }
}

/// A number in its shortest round-trip form.
fn fmt_g(v: f64) -> String {
    format!("{v}")
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Rotor speed the test entries are checked at, rad/s.
    const OMEGA: f64 = 40.0;

    fn input(text: &str) -> Result<PitchInput, ConfigError> {
        let table: toml::Table = text.parse().unwrap();
        PitchConfig::from_table("pitch[1]", table)?.check(1, 3, OMEGA, 7)
    }

    fn entry(text: &str) -> PitchConfig {
        PitchConfig::from_table("pitch[1]", text.parse().unwrap()).unwrap()
    }

    #[test]
    fn frequencies_per_rev_are_multiples_of_the_rotor_speed_and_bare_numbers_are_noted() {
        let multi = input("kind = \"multisine\"\namplitude = 0.01\nfrequencies = [\"1/rev\", \"2 /rev\", \"0.5 per rev\", \"2 Hz\", 3]").unwrap();
        let PitchSignal::Multisine { frequencies, .. } = multi.signal else {
            panic!("not a multisine")
        };
        let tau = std::f64::consts::TAU;
        assert_eq!(
            frequencies,
            [OMEGA, 2.0 * OMEGA, 0.5 * OMEGA, 2.0 * tau, 3.0]
        );
        let chirp = input(
            "kind = \"chirp\"\namplitude = 0.01\nfrom = \"0.5/rev\"\nto = \"4/rev\"\nduration = 2",
        )
        .unwrap();
        assert!(
            matches!(chirp.signal, PitchSignal::Chirp { from, to, .. } if from == 0.5 * OMEGA && to == 4.0 * OMEGA)
        );
        let note = |t: &str| entry(t).bare_frequency_note(1);
        assert_eq!(
            note("kind = \"multisine\"\namplitude = 0.01\nfrequencies = [1, \"2/rev\", 3.5]").unwrap(),
            "pitch[1].frequencies: [1, 3.5] read as rad/s (bare numbers); write \"2 Hz\" or \"2/rev\" to say which"
        );
        assert_eq!(
            note("kind = \"multisine\"\namplitude = 0.01\nfrequencies = [\"1/rev\", \"1 rad/s\"]"),
            None
        );
        assert_eq!(
            input("kind = \"multisine\"\namplitude = 0.01\nfrequencies = [\"-1/rev\"]").unwrap_err().to_string(),
            "pitch[1].frequencies: \"-1/rev\" is not a frequency per rev: expected a number above 0 and at most 1000 before /rev, e.g. \"2/rev\""
        );
    }

    #[test]
    fn schroeder_phases_keep_the_crest_factor_low() {
        // 16 equal cosines: in phase the crest factor is sqrt(2·16) ≈ 5.66; Schroeder's phases
        // bring it near the single sine's sqrt(2) (below 2 is the usual figure).
        let m = 16;
        let ph = schroeder_phases(m);
        let (mut peak, mut power) = (0.0f64, 0.0);
        let n = 4096;
        for i in 0..n {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            let s: f64 = (1..=m)
                .zip(&ph)
                .map(|(k, p)| (k as f64 * t + p).cos())
                .sum();
            peak = peak.max(s.abs());
            power += s * s / n as f64;
        }
        let crest = peak / power.sqrt();
        assert!(crest < 2.0, "crest factor {crest}");
        assert_relative_eq!(power, m as f64 / 2.0, max_relative = 1e-9);
    }

    #[test]
    fn swashplate_and_blade_inputs_add_to_the_controls() {
        let step = input("kind = \"step\"\namplitude = 0.01\nstart = 1.0").unwrap();
        let ibc = input("kind = \"harmonic\"\ntarget = \"blades\"\nblades = [2]\namplitude = 0.02\nper_rev = 2.0").unwrap();
        let s = PitchSchedule::new(3, [0.1, 0.0, 0.05], vec![step, ibc]);
        let mut th = [0.0; 3];
        let psi = 0.4;
        s.pitch(2.0, psi, &mut th);
        for k in 0..3 {
            let psi_k = psi + std::f64::consts::TAU * k as f64 / 3.0;
            let ibc = if k == 1 {
                0.02 * (2.0 * psi_k).cos()
            } else {
                0.0
            };
            assert_relative_eq!(th[k], 0.11 + 0.05 * psi_k.sin() + ibc, epsilon = 1e-15);
        }
        s.pitch(0.5, psi, &mut th);
        assert_relative_eq!(th[0], 0.1 + 0.05 * psi.sin(), epsilon = 1e-15);
    }

    #[test]
    fn prbs_is_binary_seeded_and_balanced() {
        let p = input("kind = \"prbs\"\namplitude = 0.01\nperiod = 0.1\nseed = 3").unwrap();
        let q = input("kind = \"prbs\"\namplitude = 0.01\nperiod = 0.1\nseed = 4").unwrap();
        let (mut sum, mut diff) = (0.0, 0);
        for i in 0..10000 {
            let t = 0.1 * i as f64 + 0.05;
            let v = p.signal.value(t, 0.0, 0);
            assert_relative_eq!(v.abs(), 0.01);
            sum += v;
            if (v - q.signal.value(t, 0.0, 0)).abs() > 0.0 {
                diff += 1;
            }
            // Constant within a clock period.
            assert_relative_eq!(v, p.signal.value(t + 0.04, 0.0, 0));
        }
        assert!((sum / 0.01).abs() < 300.0, "unbalanced: {sum}");
        assert!((4000..6000).contains(&diff));
    }

    #[test]
    fn bad_pitch_entries_name_the_field() {
        assert_eq!(
            input("kind = \"sine\"").unwrap_err().to_string(),
            "pitch[1].kind = \"sine\" must be \"harmonic\", \"multisine\", \"step\", \"chirp\", \"prbs\" or \"file\""
        );
        assert_eq!(
            input("kind = \"step\"\namplitude = 0.1\nper_rev = 2.0")
                .unwrap_err()
                .to_string(),
            "pitch[1].per_rev = (given) is not used by kind = \"step\" (it uses amplitude)"
        );
        assert_eq!(
            input("kind = \"harmonic\"\ntarget = \"blades\"\nblades = [4]\namplitude = 0.1\nper_rev = 2.0")
                .unwrap_err()
                .to_string(),
            "pitch[1].blades = [4] must list blades between 1 and rotor.blades = 3"
        );
        let cases = [
            (
                "amplitude = 0.1",
                "pitch[1].kind = (missing) must be \"harmonic\", \"multisine\", \"step\", \"chirp\", \"prbs\" or \"file\"",
            ),
            (
                "kind = \"harmonic\"\namplitude = 0.1",
                "pitch[1].per_rev = (missing) must be given for kind = \"harmonic\"",
            ),
            (
                "kind = \"chirp\"\namplitude = 0.1\nfrom = \"1 Hz\"\nto = \"2 Hz\"\nduration = 2\nperiod = 0.1",
                "pitch[1].period = (given) is not used by kind = \"chirp\" (it uses amplitude, from, to, duration)",
            ),
            (
                "kind = \"step\"\namplitude = 0.1\nblades = [1]",
                "pitch[1].blades = [1] is only used with target = \"blades\"",
            ),
            (
                "kind = \"step\"\namplitude = 0.1\ntarget = \"hub\"",
                "pitch[1].target = \"hub\" must be \"collective\", \"cyclic_cos\", \"cyclic_sin\" or \"blades\"",
            ),
            (
                "kind = \"harmonic\"\namplitude = 0.1\nper_rev = \"two\"",
                "pitch[1].per_rev: invalid type: string \"two\", expected f64",
            ),
            (
                "kind = \"step\"\namplitude = \"3 m\"",
                "pitch[1].amplitude: \"3 m\" is not an angle: expected a number in rad or a string such as \"0.14 rad\", \"8 deg\"",
            ),
            (
                "kind = \"multisine\"\namplitude = 0.1\nfrequencies = [\"1 Hz\", -2.0]",
                "pitch[1].frequencies[2] = -2 rad/s must be > 0",
            ),
            (
                "kind = \"file\"\npath = \"p.csv\"\nstart = 1.0",
                "pitch[1].start = 1 must be 0 for a file input (the file starts at t = 0)",
            ),
            (
                "kind = \"step\"\namplitude = \"50 deg\"",
                "pitch[1].amplitude = \"50 deg\" must be within ±45 deg",
            ),
        ];
        for (text, want) in cases {
            assert_eq!(input(text).unwrap_err().to_string(), want, "{text}");
        }
    }

    /// Every kind read into the value it stands for, units converted by hand (1 Hz = 2π rad/s,
    /// 1 deg = π/180 rad), defaults as documented in docs/model.md §5.
    #[test]
    fn each_kind_reads_the_values_written() {
        let deg = PI / 180.0;
        let tau = 2.0 * PI;
        let harmonic = input("kind = \"harmonic\"\ntarget = \"blades\"\namplitude = \"0.5 deg\"\nper_rev = 2.5\nphase = \"90 deg\"\nstart = \"500 ms\"").unwrap();
        assert_eq!(harmonic.target, PitchTarget::Blades(vec![0, 1, 2]));
        assert_relative_eq!(harmonic.start, 0.5);
        let PitchSignal::Harmonic {
            amplitude,
            per_rev,
            phase,
        } = harmonic.signal
        else {
            panic!("not a harmonic: {harmonic:?}")
        };
        assert_relative_eq!(amplitude, 0.5 * deg);
        assert_relative_eq!(per_rev, 2.5);
        assert_relative_eq!(phase, 90.0 * deg);
        let chirp = input("kind = \"chirp\"\ntarget = \"cyclic_sin\"\namplitude = 0.01\nfrom = \"1 Hz\"\nto = 20.0\nduration = \"2 s\"").unwrap();
        assert_eq!(chirp.target, PitchTarget::CyclicSin);
        assert_eq!(
            chirp.signal,
            PitchSignal::Chirp {
                amplitude: 0.01,
                from: tau,
                to: 20.0,
                duration: 2.0
            }
        );
        let prbs = input("kind = \"prbs\"\namplitude = 0.01\nperiod = 0.1").unwrap();
        // Entry 1 with simulation seed 7: seed 7 + 1.
        assert_eq!(
            prbs.signal,
            PitchSignal::Prbs {
                amplitude: 0.01,
                period: 0.1,
                seed: 8
            }
        );
        assert_eq!(prbs.target, PitchTarget::Collective);
        let multi = input("kind = \"multisine\"\ntarget = \"cyclic_cos\"\namplitude = 0.01\nfrequencies = [\"1 Hz\", 3.0]").unwrap();
        assert_eq!(multi.target, PitchTarget::CyclicCos);
        assert_eq!(
            multi.signal,
            PitchSignal::Multisine {
                amplitude: 0.01,
                frequencies: vec![tau, 3.0],
                phases: schroeder_phases(2)
            }
        );
        let file = input("kind = \"file\"\ntarget = \"blades\"\nblades = [3, 1]\npath = \"p.csv\"")
            .unwrap();
        assert_eq!(file.target, PitchTarget::Blades(vec![2, 0]));
        assert_eq!(
            file.signal,
            PitchSignal::File {
                path: "p.csv".into(),
                data: None
            }
        );
    }

    #[test]
    fn a_pitch_file_must_match_the_output_grid() {
        let f = input("kind = \"file\"\npath = \"p.csv\"").unwrap();
        let mut s = PitchSchedule::new(3, [0.0; 3], vec![f]);
        assert!(s.check_loaded().is_err());
        let series = |rate: f64, n: usize| PitchSeries {
            rate,
            columns: vec![vec![0.01; n]],
        };
        assert_eq!(
            s.attach_series(0, series(500.0, 2001), 1000.0, 2001).unwrap_err().to_string(),
            "pitch[1].path = \"p.csv\": sampled at 500 Hz, but the simulation writes 1000 samples per second: resample the file to the output rate"
        );
        assert_eq!(
            s.attach_series(0, series(1000.0, 1999), 1000.0, 2001).unwrap_err().to_string(),
            "pitch[1].path = \"p.csv\": has 1999 rows, but the run needs 2001 (one per output sample from t = 0 to the end)"
        );
        s.attach_series(0, series(1000.0, 2001), 1000.0, 2001)
            .unwrap();
        s.check_loaded().unwrap();
        let mut th = [0.0; 3];
        s.pitch(0.3, 0.0, &mut th);
        assert_relative_eq!(th[2], 0.01);
    }
}

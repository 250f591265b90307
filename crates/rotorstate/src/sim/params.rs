//! The `[simulation]`, `[initial]` and `[measurement]` configuration sections (and the
//! `[[pitch]]` list of [`crate::rotor::pitch`]) and their checked form, [`SimulationSpec`].
//!
//! ```toml
//! [simulation]
//! duration = "20 s"      # > 0
//! rate = 1000            # output samples per second, Hz, > 0
//! integrator = "rk4"     # or "heun"
//! # substeps = 2         # integration steps per record sample; chosen automatically when omitted
//! seed = 7               # noise and PRBS seed
//!
//! [initial]
//! from = "periodic"      # start on the periodic response to the pilot controls, or "rest"
//! q = [0.02, 0.0]        # added to the start: per mode (every blade), or [[...], ...] per blade
//! qd = [0.0, 0.0]        # 1/s, likewise
//! azimuth = "0 deg"      # of the reference blade at t = 0
//!
//! [measurement]
//! snr_db = 20            # additive white noise, 10 log10(E[s²]/E[n²]) per channel over the record
//! anti_alias = "25 Hz"   # Butterworth low-pass cut-off (-3 dB); or "8/rev"; a number is rad/s
//! filter_order = 4
//! record_rate = 1000     # Hz: accelerations are recorded (and filtered) at this rate, then
//!                        # resampled to simulation.rate (default: simulation.rate)
//! adc_bits = 10          # quantisation ...
//! full_scale = 5.0       # ... over ±full_scale V
//! gain = 0.05            # V per m/s²
//! station_error = [0.0, 0.01, 0.0, -0.02]  # m, true minus nominal radius, per sensor
//! ```

use serde::Deserialize;

use super::integrator::Integrator;
use crate::config::units::{Angle, Frequency, Length, Time};
use crate::config::{field, ConfigError};
use crate::rotor::{PitchConfig, PitchInput};

/// Default run length, s.
pub const DEFAULT_DURATION: f64 = 10.0;
/// Default output rate, Hz.
pub const DEFAULT_RATE: f64 = 1000.0;
/// Longest run, s (24 h).
pub const MAX_DURATION: f64 = 86_400.0;
/// Highest output or record rate, Hz.
pub const MAX_RATE: f64 = 1.0e6;

/// The `[simulation]` section.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SimulationConfig {
    /// Run length (`"20 s"`), default 10 s.
    pub duration: Option<Time>,
    /// Output samples per second, Hz (default 1000).
    pub rate: Option<f64>,
    /// `"rk4"` (default) or `"heun"`.
    pub integrator: Option<Integrator>,
    /// Integration steps per record sample (default: the fewest that keep `ω h ≤ 0.3` for the
    /// fastest mode).
    pub substeps: Option<usize>,
    /// Seed of the noise and of PRBS inputs without their own (default 0).
    pub seed: Option<u64>,
}

/// The `[initial]` section.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct InitialConfig {
    /// `"periodic"` (default: the steady periodic response to the pilot controls) or `"rest"`.
    pub from: Option<InitialStart>,
    /// Modal coordinates added to the start: a list per mode (every blade) or a list of lists.
    pub q: Option<toml::Value>,
    /// Modal rates added to the start (1/s), same forms.
    pub qd: Option<toml::Value>,
    /// Azimuth of the reference blade at `t = 0` (default 0).
    pub azimuth: Option<Angle>,
}

/// Where a run starts (`initial.from`, docs/model.md §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InitialStart {
    /// On the steady periodic response to the pilot controls (the default).
    #[default]
    Periodic,
    /// At rest, `q = q̇ = 0`.
    Rest,
}

/// The `[measurement]` section.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct MeasurementConfig {
    /// Signal-to-noise ratio, dB; no noise when omitted.
    pub snr_db: Option<f64>,
    /// Anti-alias low-pass cut-off (`"25 Hz"`); none when omitted.
    pub anti_alias: Option<Frequency>,
    /// Butterworth order (default 4).
    pub filter_order: Option<usize>,
    /// Record rate before resampling, Hz (default `simulation.rate`).
    pub record_rate: Option<f64>,
    /// ADC resolution, bits; no quantisation when omitted.
    pub adc_bits: Option<u32>,
    /// ADC full scale: codes span `±full_scale` V (default 5).
    pub full_scale: Option<f64>,
    /// Sensor gain, V per m/s² (required with `adc_bits`).
    pub gain: Option<f64>,
    /// True minus nominal sensor radius, m (or `"1 cm"`), one per sensor.
    pub station_error: Option<Vec<Length>>,
}

/// How the run starts.
#[derive(Debug, Clone, PartialEq)]
pub struct InitialSpec {
    /// Start on the periodic response (else at rest, `q = q̇ = 0`).
    pub periodic: bool,
    /// Offsets of `q`, blade-major (`b·N`), units of `q`.
    pub q: Vec<f64>,
    /// Offsets of `q̇`, 1/s.
    pub qd: Vec<f64>,
    /// Reference azimuth at `t = 0`, rad.
    pub azimuth: f64,
}

/// The ADC: `bits` over `±full_scale` V with a sensor gain in V/(m/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdcSpec {
    /// Resolution, bits.
    pub bits: u32,
    /// Full scale, V (codes span `±full_scale`).
    pub full_scale: f64,
    /// Gain, V per m/s².
    pub gain: f64,
}

/// The checked measurement chain.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MeasurementSpec {
    /// SNR, dB, when noise is added.
    pub snr_db: Option<f64>,
    /// Anti-alias filter `(cut-off Hz, order)`.
    pub anti_alias: Option<(f64, usize)>,
    /// Record rate, Hz (`None`: the output rate).
    pub record_rate: Option<f64>,
    /// Quantisation and saturation.
    pub adc: Option<AdcSpec>,
    /// True minus nominal radius per sensor, m (empty: none).
    pub station_error: Vec<f64>,
}

/// Everything a run needs beyond the rotor, blade, sensors and flight condition.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationSpec {
    /// Run length, s.
    pub duration: f64,
    /// Output rate, Hz.
    pub rate: f64,
    /// Integration method.
    pub integrator: Integrator,
    /// Steps per record sample, when fixed by the user.
    pub substeps: Option<usize>,
    /// Seed.
    pub seed: u64,
    /// Initial condition.
    pub initial: InitialSpec,
    /// Pitch inputs.
    pub pitch: Vec<PitchInput>,
    /// Measurement chain.
    pub measurement: MeasurementSpec,
}

impl SimulationSpec {
    /// Number of output samples: one at `t = 0` and one every `1/rate` up to the duration.
    pub fn samples(&self) -> usize {
        (self.duration * self.rate + 1e-9).floor() as usize + 1
    }
}

fn per_blade(
    value: &Option<toml::Value>,
    name: &str,
    blades: usize,
    modes: usize,
) -> Result<Vec<f64>, ConfigError> {
    let expected = format!(
        "must be a list of {modes} numbers (one per mode, for every blade) or {blades} such lists (one per blade)"
    );
    let nums = |v: &toml::Value| -> Option<Vec<f64>> {
        v.as_array()?
            .iter()
            .map(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64)))
            .collect::<Option<Vec<f64>>>()
            .filter(|v| v.len() == modes && v.iter().all(|x| x.is_finite()))
    };
    match value {
        None => Ok(vec![0.0; blades * modes]),
        Some(v) => {
            if let Some(one) = nums(v) {
                return Ok((0..blades).flat_map(|_| one.clone()).collect());
            }
            let rows = v
                .as_array()
                .filter(|a| a.len() == blades)
                .and_then(|a| a.iter().map(nums).collect::<Option<Vec<_>>>());
            rows.map(|r| r.into_iter().flatten().collect())
                .ok_or_else(|| field(name, v, expected))
        }
    }
}

fn sample_rate(v: Option<f64>, name: &str, default: f64) -> Result<f64, ConfigError> {
    let r = v.unwrap_or(default);
    if !(r > 0.0 && r <= MAX_RATE) {
        return Err(field(
            name,
            r,
            format!("must be > 0 samples per second (Hz) and at most {MAX_RATE}"),
        ));
    }
    Ok(r)
}

/// What the simulation sections are checked against: the rotor they simulate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulatedRotor {
    /// Number of blades b.
    pub blades: usize,
    /// Modes per blade N.
    pub modes: usize,
    /// Accelerometers per blade.
    pub sensors: usize,
    /// Rotor speed Ω, rad/s (`"n/rev"` frequencies are multiples of it).
    pub speed: f64,
}

/// Check the simulation sections (`[simulation]`, `[initial]`, `[[pitch]]`, `[measurement]`;
/// docs/model.md §10) for `rotor`.
pub fn check_simulation(
    sim: &SimulationConfig,
    initial: &InitialConfig,
    pitch: &[PitchConfig],
    measurement: &MeasurementConfig,
    rotor: SimulatedRotor,
) -> Result<SimulationSpec, ConfigError> {
    let SimulatedRotor {
        blades,
        modes,
        speed: rotor_speed,
        ..
    } = rotor;
    let duration = match &sim.duration {
        None => DEFAULT_DURATION,
        Some(d) if d.value() > 0.0 && d.value() <= MAX_DURATION => d.value(),
        Some(d) => {
            return Err(field(
                "simulation.duration",
                d.written(),
                format!("must be > 0 and at most {MAX_DURATION} s"),
            ))
        }
    };
    let rate = sample_rate(sim.rate, "simulation.rate", DEFAULT_RATE)?;
    let integrator = sim.integrator.unwrap_or_default();
    if let Some(s) = sim.substeps {
        if !(1..=10_000).contains(&s) {
            return Err(field(
                "simulation.substeps",
                s,
                "must be between 1 and 10000",
            ));
        }
    }
    let seed = sim.seed.unwrap_or(0);
    let initial = InitialSpec {
        periodic: initial.from.unwrap_or_default() == InitialStart::Periodic,
        q: per_blade(&initial.q, "initial.q", blades, modes)?,
        qd: per_blade(&initial.qd, "initial.qd", blades, modes)?,
        azimuth: initial.azimuth.as_ref().map(|a| a.value()).unwrap_or(0.0),
    };
    if !initial.azimuth.is_finite() {
        return Err(field("initial.azimuth", initial.azimuth, "must be finite"));
    }
    let pitch = pitch
        .iter()
        .enumerate()
        .map(|(i, p)| p.check(i + 1, blades, rotor_speed, seed))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(SimulationSpec {
        duration,
        rate,
        integrator,
        substeps: sim.substeps,
        seed,
        initial,
        pitch,
        measurement: check_measurement(measurement, rate, rotor)?,
    })
}

/// Check `[measurement]` for a record at `rate` Hz of `rotor`.
fn check_measurement(
    measurement: &MeasurementConfig,
    rate: f64,
    rotor: SimulatedRotor,
) -> Result<MeasurementSpec, ConfigError> {
    let snr_db = match measurement.snr_db {
        None => None,
        Some(s) if s.is_finite() && (-40.0..=200.0).contains(&s) => Some(s),
        Some(s) => {
            return Err(field(
                "measurement.snr_db",
                s,
                "must be a finite number of dB between -40 and 200 (omit it for no noise)",
            ))
        }
    };
    let record_rate = match measurement.record_rate {
        None => None,
        Some(r) => {
            let r = sample_rate(Some(r), "measurement.record_rate", r)?;
            if r < rate * (1.0 - 1e-12) {
                return Err(field(
                    "measurement.record_rate",
                    r,
                    format!("must be at least simulation.rate = {rate} Hz (the record is resampled down to it)"),
                ));
            }
            Some(r)
        }
    };
    let anti_alias = check_anti_alias(measurement, record_rate.unwrap_or(rate), rotor.speed)?;
    let adc = check_adc(measurement)?;
    let sensors = rotor.sensors;
    let station_error = match &measurement.station_error {
        None => Vec::new(),
        Some(v) => {
            if v.len() != sensors {
                return Err(field(
                    "measurement.station_error",
                    format!("{} values", v.len()),
                    format!("must have one value per sensor ({sensors})"),
                ));
            }
            v.iter().map(|l| l.value()).collect()
        }
    };
    Ok(MeasurementSpec {
        snr_db,
        anti_alias,
        record_rate,
        adc,
        station_error,
    })
}

/// The anti-alias filter (cut-off Hz, order) of `[measurement]` for a record at `record_rate`
/// Hz, `"n/rev"` cut-offs at rotor speed `rotor_speed` rad/s.
fn check_anti_alias(
    measurement: &MeasurementConfig,
    record_rate: f64,
    rotor_speed: f64,
) -> Result<Option<(f64, usize)>, ConfigError> {
    Ok(match &measurement.anti_alias {
        None => {
            if let Some(o) = measurement.filter_order {
                return Err(field(
                    "measurement.filter_order",
                    o,
                    "needs measurement.anti_alias (the cut-off)",
                ));
            }
            None
        }
        Some(w) => {
            let fc = w.rad_s(rotor_speed) / std::f64::consts::TAU;
            let nyquist = 0.5 * record_rate;
            if !(fc > 0.0 && fc < nyquist) {
                return Err(field(
                    "measurement.anti_alias",
                    w.written(),
                    format!("must be above 0 and below the Nyquist frequency of the record, {nyquist} Hz"),
                ));
            }
            let order = measurement.filter_order.unwrap_or(4);
            if !(1..=12).contains(&order) {
                return Err(field(
                    "measurement.filter_order",
                    order,
                    "must be between 1 and 12",
                ));
            }
            Some((fc, order))
        }
    })
}

/// The converter of `[measurement]` (quantisation), when `adc_bits` is given.
fn check_adc(measurement: &MeasurementConfig) -> Result<Option<AdcSpec>, ConfigError> {
    Ok(match measurement.adc_bits {
        None => {
            for (k, given) in [
                ("full_scale", measurement.full_scale.is_some()),
                ("gain", measurement.gain.is_some()),
            ] {
                if given {
                    return Err(field(
                        &format!("measurement.{k}"),
                        "(given)",
                        "needs measurement.adc_bits (quantisation)",
                    ));
                }
            }
            None
        }
        Some(bits) => {
            if !(1..=32).contains(&bits) {
                return Err(field(
                    "measurement.adc_bits",
                    bits,
                    "must be between 1 and 32",
                ));
            }
            let full_scale = measurement.full_scale.unwrap_or(5.0);
            if !(full_scale > 0.0 && full_scale.is_finite()) {
                return Err(field("measurement.full_scale", full_scale, "must be > 0 V"));
            }
            let gain = measurement.gain.ok_or_else(|| {
                field(
                    "measurement.gain",
                    "(missing)",
                    "must be given with measurement.adc_bits, in V per m/s²",
                )
            })?;
            if !(gain > 0.0 && gain.is_finite()) {
                return Err(field("measurement.gain", gain, "must be > 0 V per m/s²"));
            }
            Some(AdcSpec {
                bits,
                full_scale,
                gain,
            })
        }
    })
}

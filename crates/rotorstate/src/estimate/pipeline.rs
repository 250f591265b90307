//! The estimation pipeline a user runs (docs/model.md §3, §3.4): a typed [`EstimatorSpec`]
//! (inverse | kinematic | harmonic with their options) designed on the nominal blade, run on a
//! [`Record`] one blade at a time with each blade's own azimuth, returning the estimates as a
//! Record (with a validity flag per blade), the error tables against the true states when the
//! record holds them, and each blade's stream diagnostics.

use num_complex::Complex64;
use thiserror::Error;

use crate::blade::BladeModes;
use crate::estimate::{
    estimate_batch, fit_harmonics, AlphaSpec, Arrangement, EstimateError, Estimator,
    HarmonicEstimatorSpec, InverseFilterSpec, KinematicObserverSpec, ObserverGains,
    StreamDiagnostics,
};
use crate::record::{blade_azimuth, Column, Derivative, Record, RecordError, Series};
use crate::spectral::steady_revolutions;

/// Which estimator, with the options of its design (docs/model.md §3.1–§3.3).
#[derive(Debug, Clone)]
pub enum Method {
    /// The inverse-model filter, one sensor per mode; α by the design rule or given.
    Inverse {
        /// How α is chosen.
        alpha: AlphaSpec,
    },
    /// The kinematic observer, two sensors per mode.
    Kinematic {
        /// Observer gains.
        gains: ObserverGains,
    },
    /// The harmonic estimator of the periodic steady state.
    Harmonic {
        /// Inverse (K sensors) or kinematic (2K sensors) arrangement.
        arrangement: Arrangement,
    },
}

/// An estimator by name, as a command line or a script chooses it: `inverse`, `kinematic` or
/// `harmonic` ([`Method::name`]; docs/model.md §3.1–§3.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MethodKind {
    /// `inverse`: [`Method::Inverse`].
    Inverse,
    /// `kinematic`: [`Method::Kinematic`].
    Kinematic,
    /// `harmonic`: [`Method::Harmonic`].
    Harmonic,
}

/// `inverse`, `kinematic` or `harmonic` ([`crate::config::choice`]).
impl std::str::FromStr for MethodKind {
    type Err = crate::config::ConfigError;
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let named = [
            ("inverse", MethodKind::Inverse),
            ("kinematic", MethodKind::Kinematic),
            ("harmonic", MethodKind::Harmonic),
        ];
        crate::config::choice(text, &named)
    }
}

impl Method {
    /// The name used on the command line and in metadata.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Inverse { .. } => "inverse",
            Method::Kinematic { .. } => "kinematic",
            Method::Harmonic { .. } => "harmonic",
        }
    }

    /// Sensors needed for `modes` modes.
    pub fn sensors_for(&self, modes: usize) -> usize {
        match self {
            Method::Inverse { .. } => modes,
            Method::Kinematic { .. } => 2 * modes,
            Method::Harmonic { arrangement } => match arrangement {
                Arrangement::Inverse => modes,
                Arrangement::Kinematic => 2 * modes,
            },
        }
    }
}

/// An estimator to design and run on a record.
#[derive(Debug, Clone)]
pub struct EstimatorSpec {
    /// Which estimator.
    pub method: Method,
    /// Modes K to estimate.
    pub modes: usize,
    /// Which of the configuration's sensors to use, numbered from 1; empty: the first K (or 2K).
    pub sensors: Vec<usize>,
    /// Harmonics 1..H of the design, the harmonic estimator and the error tables.
    pub harmonics: usize,
}

/// What the pipeline needs of the rotor: the nominal modes at the operating speed, the
/// configured sensor stations (m from the axis), the blade count and the radius (m).
#[derive(Debug, Clone, Copy)]
pub struct Rotor<'a> {
    /// Nominal blade modes at the rotor speed.
    pub modes: &'a BladeModes,
    /// Every configured accelerometer station, m from the rotation axis.
    pub stations: &'a [f64],
    /// Blades b.
    pub blades: usize,
    /// Rotor radius R, m.
    pub radius: f64,
}

/// Why the pipeline could not run.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PipelineError {
    /// A sensor number outside the configuration.
    #[error("sensor {sensor}: the configuration has sensors 1..{available}")]
    Sensor {
        /// The number asked for.
        sensor: usize,
        /// Sensors configured.
        available: usize,
    },
    /// More modes than the nominal blade has (or none).
    #[error("modes = {modes}, but the nominal blade has {available} modes (give 1..{available})")]
    Modes {
        /// Modes asked.
        modes: usize,
        /// Modes of the nominal blade.
        available: usize,
    },
    /// Too few sensors for the modes asked.
    #[error(
        "the {method} estimator of {modes} mode(s) needs {needed} sensors; {given} are used \
         (the configuration has {available})"
    )]
    TooFewSensors {
        /// The method.
        method: &'static str,
        /// Modes asked.
        modes: usize,
        /// Sensors needed.
        needed: usize,
        /// Sensors used.
        given: usize,
        /// Sensors configured.
        available: usize,
    },
    /// The azimuth is not one per sample.
    #[error("the azimuth has {found} samples but the record has {expected}")]
    AzimuthLength {
        /// Azimuth samples.
        found: usize,
        /// Record rows.
        expected: usize,
    },
    /// The design failed.
    #[error(transparent)]
    Design(#[from] EstimateError),
    /// The record is too short for the estimators' transients and a steady window.
    #[error(transparent)]
    ShortRecord(#[from] crate::numerics::ShortRecord),
    /// A column is missing or the record is malformed.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// The azimuth could not be tracked from a 1/rev pulse channel.
    #[error("azimuth from the 1/rev pulses of {column}: {source}")]
    Pulses {
        /// The pulse channel.
        column: String,
        /// Why (non-finite samples, fewer than two pulses).
        source: crate::spectral::SpectralError,
    },
}

/// The reference blade's azimuth ψ (rad) at each sample of `record`: its `azimuth_rad` column,
/// or with `pulses` the track of that 1/rev pulse channel sampled at `fs` Hz, crossing
/// `threshold` (default halfway between its extremes) at ψ = 0
/// ([`crate::spectral::azimuth_from_pulses`], docs/model.md §7.2).
///
/// # Errors
/// [`PipelineError::Record`] for a missing column, [`PipelineError::Pulses`] when the pulses
/// give no azimuth.
pub fn record_azimuth(
    record: &Record,
    pulses: Option<&str>,
    threshold: Option<f64>,
    fs: f64,
) -> Result<Vec<f64>, PipelineError> {
    let Some(c) = pulses else {
        return Ok(record.column(&Column::Azimuth.name())?.to_vec());
    };
    crate::spectral::azimuth_from_pulses(record.column(c)?, fs, threshold).map_err(|source| {
        PipelineError::Pulses {
            column: c.to_string(),
            source,
        }
    })
}

/// The error of one blade's mode against the true state, over the steady window.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ModeError {
    /// Blade k (from 1).
    pub blade: usize,
    /// Mode j (from 1).
    pub mode: usize,
    /// RMS of q̂ − q (dimensionless).
    pub rms_error: f64,
    /// RMS of the velocity error, 1/s.
    pub rms_velocity_error: f64,
    /// RMS of q.
    pub rms_truth: f64,
    /// Complex harmonic errors at 1..H /rev (q̂_n − q_n, dimensionless).
    pub harmonic_errors: Vec<HarmonicErrorRow>,
}

/// The harmonic error at one harmonic.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct HarmonicErrorRow {
    /// Harmonic n (per rev).
    pub harmonic: usize,
    /// Real part of the error.
    pub re: f64,
    /// Imaginary part of the error.
    pub im: f64,
    /// Magnitude of the error.
    pub abs: f64,
    /// Magnitude of the true harmonic.
    pub truth_abs: f64,
}

/// The result of [`EstimatorSpec::run`].
#[derive(Debug, Clone)]
pub struct EstimateRun {
    /// `time_s` (when the input has it), `azimuth_rad`, then per blade `b{k}_q{j}_est`,
    /// `b{k}_qd{j}_est` and `b{k}_valid`.
    pub record: Record,
    /// Sensors used (from 1).
    pub sensors: Vec<usize>,
    /// Their stations, m from the axis.
    pub stations: Vec<f64>,
    /// Errors against the record's true states (empty when it holds none).
    pub errors: Vec<ModeError>,
    /// Each blade's stream diagnostics (bad samples, resets).
    pub diagnostics: Vec<StreamDiagnostics>,
    /// The samples over which the errors are evaluated: whole revolutions of the second half.
    pub error_window: std::ops::Range<usize>,
    /// The inverse filter's degree of stability α, rad/s (`None` for the other methods).
    pub alpha: Option<f64>,
}

/// A designed estimator, ready to step.
pub struct Designed {
    /// The estimator.
    pub estimator: Box<dyn Estimator + Send>,
    /// The inverse filter's α, rad/s.
    pub alpha: Option<f64>,
}

impl std::fmt::Debug for Designed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Designed")
            .field("modes", &self.estimator.modes())
            .field("sensors", &self.estimator.sensors())
            .field("alpha", &self.alpha)
            .finish()
    }
}

impl EstimatorSpec {
    /// The sensors used, numbered from 1, checked against the configuration.
    pub fn sensors_used(&self, available: usize) -> Result<Vec<usize>, PipelineError> {
        let needed = self.method.sensors_for(self.modes);
        let sensors: Vec<usize> = if self.sensors.is_empty() {
            (1..=needed.min(available)).collect()
        } else {
            self.sensors.clone()
        };
        if let Some(&bad) = sensors.iter().find(|&&i| i == 0 || i > available) {
            return Err(PipelineError::Sensor {
                sensor: bad,
                available,
            });
        }
        if sensors.len() < needed {
            return Err(PipelineError::TooFewSensors {
                method: self.method.name(),
                modes: self.modes,
                needed,
                given: sensors.len(),
                available,
            });
        }
        Ok(sensors)
    }

    /// The modes asked must be among the nominal blade's.
    fn check_modes(&self, modes: &BladeModes) -> Result<(), PipelineError> {
        if self.modes == 0 || self.modes > modes.count() {
            return Err(PipelineError::Modes {
                modes: self.modes,
                available: modes.count(),
            });
        }
        Ok(())
    }

    /// Design the estimator on the nominal modes for the given stations (m) at `fs` Hz.
    pub fn design(
        &self,
        modes: &BladeModes,
        stations: Vec<f64>,
        fs: f64,
    ) -> Result<Designed, PipelineError> {
        let (k, h) = (self.modes, self.harmonics);
        self.check_modes(modes)?;
        Ok(match &self.method {
            Method::Inverse { alpha } => {
                let filter = InverseFilterSpec::new(k, stations, *alpha, h, fs).design(modes)?;
                Designed {
                    alpha: Some(filter.alpha()),
                    estimator: Box::new(filter),
                }
            }
            Method::Kinematic { gains } => Designed {
                estimator: Box::new(
                    KinematicObserverSpec::new(k, stations, gains.clone(), h, fs).design(modes)?,
                ),
                alpha: None,
            },
            Method::Harmonic { arrangement } => Designed {
                estimator: Box::new(
                    HarmonicEstimatorSpec::new(k, stations, *arrangement, h, fs).design(modes)?,
                ),
                alpha: None,
            },
        })
    }

    /// Run on every blade of `record` (accelerations `b{k}_acc{i}_mps2` at `fs` Hz), the
    /// reference blade's azimuth `azimuth` (rad, one per row) shifted to each blade by
    /// [`blade_azimuth`].
    pub fn run(
        &self,
        rotor: Rotor<'_>,
        record: &Record,
        azimuth: &[f64],
        fs: f64,
    ) -> Result<EstimateRun, PipelineError> {
        let n = record.rows();
        if azimuth.len() != n {
            return Err(PipelineError::AzimuthLength {
                found: azimuth.len(),
                expected: n,
            });
        }
        self.check_modes(rotor.modes)?;
        crate::numerics::check_revolutions(azimuth, "estimating modal states")?;
        let sensors = self.sensors_used(rotor.stations.len())?;
        let stations: Vec<f64> = sensors.iter().map(|&i| rotor.stations[i - 1]).collect();
        let Designed {
            mut estimator,
            alpha,
        } = self.design(rotor.modes, stations.clone(), fs)?;
        let mut out = Vec::new();
        if let Some(t) = record.get(&Column::Time.name()) {
            out.push(Series::new(Column::Time.name(), t.to_vec()));
        }
        out.push(Series::new(Column::Azimuth.name(), azimuth.to_vec()));
        let window = steady_revolutions(azimuth);
        let mut errors = Vec::new();
        let mut diagnostics = Vec::new();
        for blade in 1..=rotor.blades {
            let channels: Vec<&[f64]> = sensors
                .iter()
                .map(|&sensor| record.quantity(Column::Acceleration { blade, sensor }))
                .collect::<Result<_, _>>()?;
            let psi: Vec<f64> = azimuth
                .iter()
                .map(|&p| blade_azimuth(p, blade, rotor.blades))
                .collect();
            estimator.reset();
            let est = estimate_batch(estimator.as_mut(), &channels, &psi);
            for (j, (q, qd)) in est.position.iter().zip(&est.velocity).enumerate() {
                let mode = j + 1;
                for (derivative, values) in [(Derivative::Position, q), (Derivative::Velocity, qd)]
                {
                    let column = Column::Estimate {
                        blade,
                        mode,
                        derivative,
                    };
                    out.push(Series::new(column.name(), values.clone()));
                }
                if let Some(e) = self.mode_error(record, blade, mode, (q, qd), &psi, window.clone())
                {
                    errors.push(e);
                }
            }
            let valid = est.valid.iter().map(|&v| f64::from(u8::from(v))).collect();
            out.push(Series::new(Column::Valid { blade }.name(), valid));
            diagnostics.push(est.diagnostics);
        }
        Ok(EstimateRun {
            record: Record::new(out)?,
            sensors,
            stations,
            errors,
            diagnostics,
            error_window: window,
            alpha,
        })
    }

    /// The error of one mode against the record's truth, when it holds `b{k}_q{j}` and
    /// `b{k}_qd{j}`.
    fn mode_error(
        &self,
        record: &Record,
        blade: usize,
        mode: usize,
        (q, qd): (&[f64], &[f64]),
        psi: &[f64],
        window: std::ops::Range<usize>,
    ) -> Option<ModeError> {
        let truth = |derivative| {
            record.get(
                &Column::Modal {
                    blade,
                    mode,
                    derivative,
                }
                .name(),
            )
        };
        let (t, td) = (truth(Derivative::Position)?, truth(Derivative::Velocity)?);
        let w = window;
        if w.is_empty() {
            return None;
        }
        let rms = |e: &[f64], t: &[f64]| {
            let (e, t) = (&e[w.clone()], &t[w.clone()]);
            (e.iter().zip(t).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / e.len() as f64).sqrt()
        };
        let zeros = vec![0.0; t.len()];
        let h = self.harmonics;
        let h_est = fit_harmonics(&q[w.clone()], &psi[w.clone()], h);
        let h_true = fit_harmonics(&t[w.clone()], &psi[w.clone()], h);
        let harmonic_errors = (1..=h)
            .map(|n| {
                let e: Complex64 = h_est[n] - h_true[n];
                HarmonicErrorRow {
                    harmonic: n,
                    re: e.re,
                    im: e.im,
                    abs: e.norm(),
                    truth_abs: h_true[n].norm(),
                }
            })
            .collect();
        Some(ModeError {
            blade,
            mode,
            rms_error: rms(q, t),
            rms_velocity_error: rms(qd, td),
            rms_truth: rms(&zeros, t),
            harmonic_errors,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::PeriodicMotion;

    #[test]
    fn a_method_kind_is_read_by_the_name_its_method_carries() {
        let methods = [
            (
                MethodKind::Inverse,
                Method::Inverse {
                    alpha: AlphaSpec::Given(1.0),
                },
            ),
            (
                MethodKind::Kinematic,
                Method::Kinematic {
                    gains: ObserverGains::thesis(),
                },
            ),
            (
                MethodKind::Harmonic,
                Method::Harmonic {
                    arrangement: Arrangement::Inverse,
                },
            ),
        ];
        for (kind, method) in methods {
            assert_eq!(method.name().parse::<MethodKind>(), Ok(kind));
        }
        let e = "magic".parse::<MethodKind>().unwrap_err().to_string();
        assert_eq!(e, "expected inverse, kinematic or harmonic");
        use crate::estimate::ErrorMetric;
        for m in [ErrorMetric::Magnitude, ErrorMetric::Complex] {
            assert_eq!(m.name().parse::<ErrorMetric>(), Ok(m));
        }
        let e = "fuzzy".parse::<ErrorMetric>().unwrap_err().to_string();
        assert_eq!(e, "expected magnitude or complex");
    }
    use crate::record::Series;
    use crate::sensor::SensorArray;
    use crate::testing::{bl_blade, harmonics};

    /// Three blades in exact periodic motion, blade k's motion the reference blade's delayed by
    /// 2π(k − 1)/3 in azimuth, accelerations from the true sensor array: the harmonic estimator
    /// reproduces each blade's true q over the steady window (its library test holds 1e-6 on
    /// exact periodic motion), which it can do only if every blade gets its own azimuth.
    #[test]
    fn azimuth_from_the_column_or_from_pulses() {
        // One pulse per 10 samples at 100 Hz: 10 rev/s, so ψ advances 2π/10 per sample from 0
        // at each pulse (the rule of docs/model.md §7.2 applied by hand).
        let n = 40;
        let pulses: Vec<f64> = (0..n)
            .map(|k| if k % 10 == 0 { 1.0 } else { 0.0 })
            .collect();
        let column: Vec<f64> = (0..n).map(|k| 0.1 * k as f64).collect();
        let mut record = Record::default();
        record.push(Series::new("pulse", pulses)).unwrap();
        record
            .push(Series::new(Column::Azimuth.name(), column.clone()))
            .unwrap();
        assert_eq!(record_azimuth(&record, None, None, 100.0).unwrap(), column);
        let psi = record_azimuth(&record, Some("pulse"), None, 100.0).unwrap();
        let step = 2.0 * std::f64::consts::PI / 10.0;
        for k in 10..30 {
            assert!(
                (psi[k + 1] - psi[k] - step).abs() < 1e-9,
                "sample {k}: {psi:?}"
            );
        }
        let missing = record_azimuth(&record, Some("nope"), None, 100.0).unwrap_err();
        assert!(matches!(missing, PipelineError::Record(_)), "{missing}");
    }

    #[test]
    fn every_blade_is_estimated_with_its_own_azimuth() {
        let modes = bl_blade(1);
        let stations = [4.0, 6.0];
        let array = SensorArray::new(&modes, &stations[..1]).unwrap();
        let (fs, n, blades) = (500.0, 1500, 3);
        let motion = |blade: usize| PeriodicMotion {
            rotor_speed: 27.0,
            azimuth0: blade_azimuth(0.4, blade, blades),
            harmonics: harmonics(1, 3),
        };
        let reference = motion(1).sample(&array, fs, n);
        let mut series = vec![Series::new(
            "time_s",
            (0..n).map(|k| k as f64 / fs).collect(),
        )];
        for blade in 1..=blades {
            let rec = motion(blade).sample(&array, fs, n);
            let name = |c: Column| c.name();
            series.push(Series::new(
                name(Column::Acceleration { blade, sensor: 1 }),
                rec.channels[0].clone(),
            ));
            for (derivative, v) in [
                (Derivative::Position, &rec.position[0]),
                (Derivative::Velocity, &rec.velocity[0]),
            ] {
                series.push(Series::new(
                    name(Column::Modal {
                        blade,
                        mode: 1,
                        derivative,
                    }),
                    v.clone(),
                ));
            }
        }
        let record = Record::new(series).unwrap();
        let spec = EstimatorSpec {
            method: Method::Harmonic {
                arrangement: Arrangement::Inverse,
            },
            modes: 1,
            sensors: vec![],
            harmonics: 3,
        };
        let rotor = Rotor {
            modes: &modes,
            stations: &stations,
            blades,
            radius: 8.0,
        };
        let run = spec.run(rotor, &record, &reference.azimuth, fs).unwrap();
        assert_eq!(run.sensors, vec![1]);
        assert_eq!(run.errors.len(), blades);
        for e in &run.errors {
            assert!(
                e.rms_error < 1e-6 * e.rms_truth,
                "blade {}: {} against {}",
                e.blade,
                e.rms_error,
                e.rms_truth
            );
        }
        let names: Vec<&str> = run.record.names().collect();
        assert_eq!(
            names,
            [
                "time_s",
                "azimuth_rad",
                "b1_q1_est",
                "b1_qd1_est",
                "b1_valid",
                "b2_q1_est",
                "b2_qd1_est",
                "b2_valid",
                "b3_q1_est",
                "b3_qd1_est",
                "b3_valid"
            ]
        );
        // Invalid while the first revolution is gathered, valid after.
        let valid = run.record.column("b2_valid").unwrap();
        assert!((valid[0]).abs() < 0.5 && (valid[n - 1] - 1.0).abs() < 0.5);
    }

    #[test]
    fn sensor_choices_are_checked_against_the_configuration() {
        let spec = |method, modes, sensors: Vec<usize>| EstimatorSpec {
            method,
            modes,
            sensors,
            harmonics: 4,
        };
        let kin = || Method::Kinematic {
            gains: ObserverGains::thesis(),
        };
        let e = spec(kin(), 2, vec![]).sensors_used(3).unwrap_err();
        assert_eq!(
            e.to_string(),
            "the kinematic estimator of 2 mode(s) needs 4 sensors; 3 are used (the configuration has 3)"
        );
        let e = spec(kin(), 1, vec![1, 5]).sensors_used(4).unwrap_err();
        assert_eq!(
            e.to_string(),
            "sensor 5: the configuration has sensors 1..4"
        );
        assert_eq!(spec(kin(), 1, vec![]).sensors_used(4).unwrap(), vec![1, 2]);
    }
}

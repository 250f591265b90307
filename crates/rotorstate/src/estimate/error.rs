//! Errors of the estimator designs.

use thiserror::Error;

use crate::lti::LtiError;
use crate::sensor::SensorError;

/// An estimator that cannot be designed as specified.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum EstimateError {
    /// The sensor set is unusable (off the blade, too few, singular sensitivity matrix).
    #[error(transparent)]
    Sensor(#[from] SensorError),
    /// A discretisation failed.
    #[error(transparent)]
    Lti(#[from] LtiError),
    /// A count (harmonics) outside its range.
    #[error(transparent)]
    Count(#[from] crate::numerics::CountError),
    /// A specification field out of range.
    #[error("{field} = {value} {expected}")]
    Field {
        /// The field, as the user would name it.
        field: &'static str,
        /// The value given.
        value: String,
        /// What is allowed.
        expected: String,
    },
    /// The inverse-model filter needs exactly one sensor per mode.
    #[error("the inverse-model filter uses one sensor per mode: {modes} modes need exactly {modes} sensors, but {given} were given")]
    SensorsPerMode {
        /// Modes to estimate.
        modes: usize,
        /// Sensors given.
        given: usize,
    },
    /// The mode-shape matrix `R η_j(x_i)` of the sensors is singular, so `det D_K(s)` loses its
    /// leading term (two sensors at one station, a sensor at a node of a mode).
    #[error("the mode-shape matrix η_j(x_i) of the sensors at {stations} is singular (condition number {condition_number:.3e}): two sensors at one station, or a sensor at a node of a mode?")]
    SingularShapes {
        /// Stations as radius fractions.
        stations: String,
        /// Condition number of `[η_j(x_i)]` (may be infinite).
        condition_number: f64,
    },
    /// The sensor matrix at a harmonic cannot be inverted (a characteristic frequency on a harmonic).
    #[error("the sensor matrix D_K(jnΩ) at harmonic n = {harmonic} of the sensors at {stations} is singular (condition number {condition_number:.3e}): a characteristic frequency of the sensors sits on the harmonic")]
    SingularAtHarmonic {
        /// Harmonic number.
        harmonic: usize,
        /// Stations as radius fractions.
        stations: String,
        /// Condition number (may be infinite).
        condition_number: f64,
    },
    /// The error bound cannot be met by any `α > 0`.
    #[error("the error bound E = {bound} cannot be met at harmonics 1..{harmonics}: even as α → 0 the {metric} error reaches {reachable:.6} at harmonic {harmonic}; a bound E ≥ {reachable:.6} is reachable")]
    UnreachableBound {
        /// The bound asked for.
        bound: f64,
        /// Harmonics considered.
        harmonics: usize,
        /// The metric.
        metric: &'static str,
        /// The smallest bound that can be met (the error as `α → 0`).
        reachable: f64,
        /// Where it is reached.
        harmonic: usize,
    },
    /// A sample rate too low for the filter (see [`crate::estimate::InverseFilterSpec`]).
    #[error("sample rate {sample_rate} Hz is too low for {what}: its fastest frequency, {fastest}, is {frequency_hz:.4} Hz and at least {samples_per_period} samples per period are needed, i.e. a sample rate of at least {required:.4} Hz")]
    SampleRateTooLow {
        /// The rate given, Hz.
        sample_rate: f64,
        /// The rate needed, Hz.
        required: f64,
        /// The fastest frequency (pole magnitude or highest harmonic), Hz.
        frequency_hz: f64,
        /// What that frequency is: `the highest harmonic H = 8`, `the magnitude |s| of the
        /// fastest observer pole`, …
        fastest: String,
        /// The rule's samples per period.
        samples_per_period: f64,
        /// What needs it.
        what: &'static str,
    },
}

/// What the fastest frequency of a sample-rate rule is: the magnitude of the fastest pole of
/// the `what` (`observer`, `filter`) when `pole`, else the highest harmonic `h`.
pub(crate) fn fastest_name(pole: bool, what: &str, h: usize) -> String {
    if pole {
        format!("the magnitude |s| of the fastest {what} pole")
    } else {
        format!("the highest harmonic H = {h}")
    }
}

//! Errors of the accelerometer model.

use thiserror::Error;

/// A sensor set that cannot be used.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SensorError {
    /// No sensors were given.
    #[error("no sensor stations: give them with --at or [sensors] stations")]
    NoSensors,
    /// A station off the blade.
    #[error("sensor {index} at x = {station:.4} m ({fraction:.4} R) is off the blade: stations must lie between the root at {root:.4} m and the tip at {radius:.4} m")]
    OffBlade {
        /// Sensor number (from 1).
        index: usize,
        /// Radius, m.
        station: f64,
        /// `x/R`.
        fraction: f64,
        /// Blade root `e`, m.
        root: f64,
        /// Rotor radius `R`, m.
        radius: f64,
    },
    /// More modes requested than the blade model has.
    #[error("{requested} modes requested but the blade model has {available}")]
    TooFewModes {
        /// Modes requested.
        requested: usize,
        /// Modes available.
        available: usize,
    },
    /// Fewer sensors than the method needs.
    #[error("{method} needs at least {needed} sensors for {modes} modes, but {given} were given")]
    TooFewSensors {
        /// The method.
        method: &'static str,
        /// Sensors needed.
        needed: usize,
        /// Modes to estimate.
        modes: usize,
        /// Sensors given.
        given: usize,
    },
    /// The sensor set cannot separate the modes (two sensors at one station, a sensor at a node).
    #[error("the modal sensitivity matrix of the sensors at {stations} is singular (condition number {condition_number:.3e}): two sensors at one station, or a sensor at a node of a mode?")]
    Singular {
        /// Stations as radius fractions, for the message.
        stations: String,
        /// Non-dimensional condition number (may be infinite).
        condition_number: f64,
    },
}

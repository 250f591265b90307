//! Errors of the accelerometer model.

use thiserror::Error;

/// A sensor set that cannot be used.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SensorError {
    /// No sensors were given.
    #[error("no sensor stations: give them with --at or [sensors] stations")]
    NoSensors,
}

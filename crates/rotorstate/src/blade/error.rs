//! Errors of the blade modal model.

use thiserror::Error;

/// A blade description that cannot produce modes, or a request the blade cannot answer.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum BladeError {
    /// The blade has fewer modes than requested.
    #[error("the blade has {available} modes but {requested} were requested")]
    TooFewModes {
        /// Modes available.
        available: usize,
        /// Modes requested.
        requested: usize,
    },
    /// A rotor speed that is negative or not finite.
    #[error("rotor speed = {value} rad/s must be finite and ≥ 0")]
    BadSpeed {
        /// The speed given, rad/s.
        value: f64,
    },
    /// The eigenvalue solver did not converge or the stiffness is not positive definite.
    #[error("blade modes could not be computed: {reason}")]
    Eigen {
        /// What went wrong.
        reason: String,
    },
    /// A rotating frequency given at a speed implies a negative non-rotating frequency squared.
    #[error("blade.shape[{mode}]: rotating frequency {frequency_hz} Hz at {speed_hz} Hz rotor speed is below √K·Ω with Southwell K = {southwell}; the non-rotating frequency would be imaginary")]
    ImaginaryFrequency {
        /// Mode number (from 1).
        mode: usize,
        /// Rotating frequency given, Hz.
        frequency_hz: f64,
        /// Rotor speed, Hz.
        speed_hz: f64,
        /// Southwell coefficient used.
        southwell: f64,
    },
    /// A computation that needs a structural blade (tables of `m` and `EI`) was asked of a modal one.
    #[error("{what} needs a structural blade (blade.mass_per_length and blade.flap_stiffness), but this blade is described by its mode shapes ([[blade.shape]])")]
    NotStructural {
        /// What was asked.
        what: &'static str,
    },
    /// A polynomial fit that cannot be made.
    #[error("shape fit: {reason}")]
    Fit {
        /// What is wrong with the data.
        reason: String,
    },
}

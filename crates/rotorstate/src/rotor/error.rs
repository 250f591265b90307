//! Errors of the rotor module.

use thiserror::Error;

/// A rotor computation or input that cannot be used.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum RotorError {
    /// Momentum theory has no inflow for this thrust.
    #[error("inflow from momentum theory at C_T = {thrust_coefficient:.6}: {reason}")]
    Inflow {
        /// Thrust coefficient `C_T`.
        thrust_coefficient: f64,
        /// What went wrong.
        reason: String,
    },
    /// A pitch time series from a file that does not fit the run.
    #[error("pitch[{input}].path = \"{path}\": {reason}")]
    PitchFile {
        /// Input number (from 1).
        input: usize,
        /// The file.
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// A pitch input reads a file that was not loaded.
    #[error("pitch[{input}].path = \"{path}\": the file was not loaded (the caller must read it with rotorstate-io and attach it)")]
    PitchFileNotLoaded {
        /// Input number (from 1).
        input: usize,
        /// The file.
        path: String,
    },
}

//! Errors of impact-test processing.

use thiserror::Error;

/// What is wrong with an impact test's records or options.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ModalTestError {
    /// No record was given.
    #[error("no hits: an impact test needs at least one force and response record")]
    NoHits,
    /// A record's length does not match.
    #[error("hit {hit} at ξ = {station}: {reason}")]
    Record {
        /// Hit number, from 1 in input order.
        hit: usize,
        /// Its station.
        station: f64,
        /// What is wrong.
        reason: String,
    },
    /// A station is outside `[0, 1]`.
    #[error("hit {hit}: station ξ = {station} is outside [0, 1]")]
    Station {
        /// Hit number, from 1 in input order.
        hit: usize,
        /// The station given.
        station: f64,
    },
    /// An option is out of range.
    #[error("{field} = {value} {expected}")]
    Option {
        /// The option's name.
        field: &'static str,
        /// The value given.
        value: String,
        /// The allowed range.
        expected: String,
    },
    /// Too little usable data to find modes or shapes.
    #[error("{0}")]
    Insufficient(String),
    /// The spectral plumbing refused the records.
    #[error(transparent)]
    Spectral(#[from] crate::spectral::SpectralError),
    /// A shape could not be fitted.
    #[error(transparent)]
    Fit(#[from] crate::blade::BladeError),
}

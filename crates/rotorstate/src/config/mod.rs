//! Configuration files: TOML sections parsed into `*Config` structs, checked into parameters.

pub mod units;

use thiserror::Error;

/// A configuration that cannot be used: names the field, the value and what was expected.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ConfigError {
    /// A field has a value outside its allowed range.
    #[error("{field} = {value} {expected}")]
    Field {
        /// Dotted key (`rotor.hinge_offset`).
        field: String,
        /// The value as written.
        value: String,
        /// What was expected (`must be smaller than rotor.radius = 8.0 m`).
        expected: String,
    },
}

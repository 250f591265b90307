//! Errors of the lab data path (docs/model.md §8).

use thiserror::Error;

use crate::config::ConfigError;

/// Telemetry, tagged-word or calibration data that cannot be used. Configuration mistakes (a
/// frame format, a channel map) are [`ConfigError::Field`]s naming the field, the value and what
/// was expected, wrapped in [`DaqError::Config`].
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum DaqError {
    /// A frame format or channel map is wrong.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A tagged-word record has an odd number of bytes: its last 16-bit word is cut.
    #[error("tagged-word record of {bytes} bytes is truncated: 16-bit words need an even number of bytes (the last word has only 1 of its 2 bytes)")]
    OddLength {
        /// Length of the record, bytes.
        bytes: usize,
    },
    /// A channel asked for is not enabled in the record (its DIP switch is off).
    #[error("channel {channel} is not enabled in this record: the enabled channels are {enabled}")]
    ChannelNotEnabled {
        /// The channel identifier asked for.
        channel: u8,
        /// The enabled channels, for the message (`2, 3, 7-15`).
        enabled: String,
    },
    /// A channel identifier outside the 6-bit range.
    #[error("channel {channel} does not exist: identifiers are 6 bits, 0 to 63")]
    NoSuchChannel {
        /// The identifier given.
        channel: u32,
    },
    /// A signal too short or too flat to analyse (ramp, position pulses).
    #[error("{signal}: {reason}")]
    Signal {
        /// Which signal (`channel 3 (ramp)`).
        signal: String,
        /// What is wrong with it.
        reason: String,
    },
    /// Calibration data that cannot give a calibration matrix.
    #[error("balance calibration: {0}")]
    Calibration(String),
}

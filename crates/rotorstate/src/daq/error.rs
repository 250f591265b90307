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
    /// Tagged words of which most do not form complete scans of the enabled channels
    /// (docs/model.md §8.2): random bytes, the wrong mask, or a recording mostly lost.
    #[error("{census}: not a tagged-word recording of these channels, or mostly lost; give the right --mask or file")]
    NotScans {
        /// The census: the share of words in complete scans, scans incomplete, words of other
        /// channels.
        census: String,
    },
    /// A ramp channel that never resets: less than one revolution recorded, so the ramp's span
    /// — what tells a reset from telemetry lost across it (docs/model.md §8.4) — is unknown.
    #[error("the ramp channel never resets in the {scans} scans: less than one revolution recorded, too short to check for lost telemetry (a whole ramp cycle is needed)")]
    RampCycle {
        /// Scans in the record.
        scans: u64,
    },
    /// A load case of a calibration table without its zero reading.
    #[error("case {case} has no zero reading (a row with zero = 1)")]
    NoZeroReading {
        /// The case number.
        case: i64,
    },
    /// Calibration data that cannot give a calibration matrix.
    #[error("balance calibration: {0}")]
    Calibration(String),
}

//! The crate's error type, gathering each module's own error enum.

use thiserror::Error as ThisError;

/// Any error the core library reports. Each module has its own enum with variants naming what
/// is wrong; this one gathers them for callers that handle them alike.
#[derive(Debug, ThisError)]
#[non_exhaustive]
pub enum Error {
    /// A configuration file or override is wrong.
    #[error(transparent)]
    Config(#[from] crate::config::ConfigError),
    /// The blade description cannot produce modes.
    #[error(transparent)]
    Blade(#[from] crate::blade::BladeError),
    /// The sensor set is unusable.
    #[error(transparent)]
    Sensor(#[from] crate::sensor::SensorError),
    /// Telemetry, tagged words, a channel map or calibration data are unusable.
    #[error(transparent)]
    Daq(#[from] crate::daq::DaqError),
}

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
    /// A polynomial or filter is wrong.
    #[error(transparent)]
    Lti(#[from] crate::lti::LtiError),
    /// A spectral specification or its data is wrong.
    #[error(transparent)]
    Spectral(#[from] crate::spectral::SpectralError),
    /// An identification problem or its data is wrong.
    #[error(transparent)]
    Ident(#[from] crate::ident::IdentError),
    /// Rotor inflow or pitch input problem.
    #[error(transparent)]
    Rotor(#[from] crate::rotor::RotorError),
    /// The simulation cannot be built or run.
    #[error(transparent)]
    Sim(#[from] crate::sim::SimError),
    /// An estimator cannot be designed.
    #[error(transparent)]
    Estimate(#[from] crate::estimate::EstimateError),
    /// A spillover analysis cannot be done.
    #[error(transparent)]
    Spillover(#[from] crate::spillover::SpilloverError),
    /// A placement search cannot be done.
    #[error(transparent)]
    Placement(#[from] crate::placement::PlacementError),
    /// Telemetry, tagged words, a channel map or calibration data are unusable.
    #[error(transparent)]
    Daq(#[from] crate::daq::DaqError),
    /// An impact test's records or options are unusable.
    #[error(transparent)]
    ModalTest(#[from] crate::modal_test::ModalTestError),
}

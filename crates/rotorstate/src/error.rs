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
    /// An LTI construction failed.
    #[error(transparent)]
    Lti(#[from] crate::lti::LtiError),
    /// An estimator cannot be designed.
    #[error(transparent)]
    Estimate(#[from] crate::estimate::EstimateError),
    /// A spillover analysis cannot be done.
    #[error(transparent)]
    Spillover(#[from] crate::spillover::SpilloverError),
    /// A placement search cannot be done.
    #[error(transparent)]
    Placement(#[from] crate::placement::PlacementError),
}

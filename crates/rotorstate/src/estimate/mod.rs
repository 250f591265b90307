//! State estimators (docs/model.md §3): the inverse-model filter, the kinematic observer and the
//! harmonic estimator, all behind one streaming [`Estimator`] trait with a documented bad-sample
//! policy, plus batch helpers and the robustness evaluation (paper §VIII).

mod design_file;
mod error;
mod harmonic;
mod inverse;
mod kinematic;
mod motion;
mod pipeline;
mod robustness;
mod stream;

pub use design_file::FilterDesign;
pub use error::EstimateError;
pub use harmonic::{
    Arrangement, AzimuthSource, ComplexValue, HarmonicAnalysis, HarmonicEstimator,
    HarmonicEstimatorSpec,
};
pub use inverse::{
    phase_warning, AlphaSpec, ChannelSections, ErrorMetric, HarmonicError, InverseFilter,
    InverseFilterReport, InverseFilterSpec, PoleReport, PHASE_WARNING_ERROR,
};
pub use kinematic::{KinematicObserver, KinematicObserverSpec, KinematicReport, ObserverGains};
pub use motion::{PeriodicMotion, SampledMotion};
pub use pipeline::{
    record_azimuth, Designed, EstimateRun, EstimatorSpec, HarmonicErrorRow, Method, MethodKind,
    ModeError, PipelineError, Rotor,
};
pub use robustness::{evaluate, fit_harmonics, ErrorStats, RobustnessReport};
pub use stream::{
    estimate_batch, BadSamplePolicy, BatchEstimate, Estimator, ModalEstimate, StreamDiagnostics,
};

#[cfg(test)]
mod tests;
#[cfg(test)]
pub(crate) use tests::fit as tests_support_fit;

//! Linear time-invariant systems: continuous and discrete state space, discretisation (exact
//! zero- and first-order hold by the matrix exponential, bilinear with pre-warping), second-order
//! sections with a streaming direct-form-II-transposed runner, and the small real-polynomial
//! arithmetic the estimator designs need.
//!
//! (Polynomial root finding and `lfilter` live in `lti::poly`, written on another branch; nothing
//! here needs roots of a polynomial except the numerator of a section cascade, which is found as
//! the eigenvalues of the companion matrix.)

mod discretise;
mod error;
mod sos;
mod ss;
mod tf;

pub use discretise::{discretise, Discretisation};
pub use error::LtiError;
pub use sos::{Section, SectionRunner, Sos};
pub(crate) use ss::dot;
pub use ss::{DiscreteStateSpace, StateSpace, StateSpaceRunner};
pub use tf::RealPoly;
pub(crate) use tf::{poly_adjugate as tf_adjugate, poly_det as tf_det};

//! Linear time-invariant systems (docs/model.md §3.2, §6): polynomials in the backward shift `q⁻¹`
//! with their roots, stability reflection and direct-form filtering (`poly`); continuous and
//! discrete state space, discretisation (exact zero- and first-order hold by the matrix
//! exponential, bilinear with pre-warping), second-order sections with a streaming
//! direct-form-II-transposed runner, and the small real-polynomial arithmetic in `s` that the
//! estimator designs need (`tf`).
//!
//! Polynomials in `q⁻¹` are stored as coefficient slices `[p_0, p_1, …, p_n]` meaning
//! `P(q⁻¹) = p_0 + p_1 q⁻¹ + … + p_n q⁻ⁿ`. The roots of `P` as a polynomial in `z = q` are
//! the roots of `p_0 zⁿ + p_1 zⁿ⁻¹ + … + p_n`, so the same slice serves both readings; a
//! polynomial is *stable* when all those roots lie strictly inside the unit circle.

pub mod butterworth;
mod discretise;
mod error;
pub mod poly;
mod sos;
mod ss;
mod tf;

pub use butterworth::{Biquad, Butterworth, FilterState};
pub use discretise::{discretise, Discretisation};
pub use error::LtiError;
pub use poly::{
    filter, filter_continue, filter_into, poly_eval_backward, poly_from_roots, poly_mul,
    poly_roots, reflect_unstable_roots,
};
pub use sos::{Section, SectionRunner, Sos};
pub(crate) use ss::dot;
pub use ss::{DiscreteStateSpace, StateSpace, StateSpaceRunner};
pub use tf::RealPoly;
pub(crate) use tf::{poly_adjugate as tf_adjugate, poly_det as tf_det};

//! Linear time-invariant helpers: polynomials in the backward shift `q⁻¹`, their roots,
//! stability reflection and direct-form filtering (MODEL.md §6).
//!
//! Polynomials are stored as coefficient slices `[p_0, p_1, …, p_n]` meaning
//! `P(q⁻¹) = p_0 + p_1 q⁻¹ + … + p_n q⁻ⁿ`. The roots of `P` as a polynomial in `z = q` are
//! the roots of `p_0 zⁿ + p_1 zⁿ⁻¹ + … + p_n`, so the same slice serves both readings; a
//! polynomial is *stable* when all those roots lie strictly inside the unit circle.

mod error;
pub mod poly;

pub use error::LtiError;
pub use poly::{
    filter, filter_into, poly_eval_backward, poly_from_roots, poly_mul, poly_roots,
    reflect_unstable_roots,
};

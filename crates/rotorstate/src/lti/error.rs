//! Errors of the LTI helpers.

use thiserror::Error;

/// What is wrong with a polynomial or filter given to [`crate::lti`].
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum LtiError {
    /// The leading coefficient of a polynomial (or the filter's `a[0]`) is zero or not finite.
    #[error("{name}[0] = {value} must be finite and non-zero")]
    LeadingCoefficient {
        /// Which polynomial (`a`, `f`, …).
        name: String,
        /// The value found.
        value: f64,
    },
    /// A coefficient is NaN or infinite.
    #[error("{name}[{index}] = {value} must be finite")]
    NotFinite {
        /// Which polynomial.
        name: String,
        /// Index of the coefficient.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// The eigenvalue iteration of the companion matrix did not converge.
    #[error("the roots of a polynomial of degree {degree} did not converge")]
    RootsDidNotConverge {
        /// Degree of the polynomial.
        degree: usize,
    },
}

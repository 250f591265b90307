//! Errors of the LTI toolbox: polynomials, filters, state space, sections.

use thiserror::Error;

/// An LTI construction or transformation that cannot be done.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum LtiError {
    /// The matrices of a state-space model do not fit together.
    #[error("state-space dimensions do not agree: A is {a_rows}×{a_cols}, B is {b_rows}×{b_cols}, C is {c_rows}×{c_cols}, D is {d_rows}×{d_cols}")]
    Dimensions {
        /// Rows of A.
        a_rows: usize,
        /// Columns of A.
        a_cols: usize,
        /// Rows of B.
        b_rows: usize,
        /// Columns of B.
        b_cols: usize,
        /// Rows of C.
        c_rows: usize,
        /// Columns of C.
        c_cols: usize,
        /// Rows of D.
        d_rows: usize,
        /// Columns of D.
        d_cols: usize,
    },
    /// A sample time that is not a positive finite number.
    #[error("sample time {value} s must be positive and finite")]
    BadSampleTime {
        /// The value given, s.
        value: f64,
    },
    /// The bilinear transform needs `I − A T/2` invertible.
    #[error("the bilinear transform is singular at this sample time: A has an eigenvalue at 2/T = {pole:.6e} rad/s")]
    BilinearSingular {
        /// `2/T`, rad/s.
        pole: f64,
    },
    /// A pre-warping frequency at or above the Nyquist frequency.
    #[error("pre-warping frequency {frequency:.6e} rad/s must be positive and below the Nyquist frequency π/T = {nyquist:.6e} rad/s")]
    BadPrewarp {
        /// The frequency given, rad/s.
        frequency: f64,
        /// `π/T`, rad/s.
        nyquist: f64,
    },
    /// A section with a zero leading denominator coefficient.
    #[error("second-order section {index} has a0 = 0 and cannot be normalised")]
    ZeroLeadingCoefficient {
        /// Section number (from 1).
        index: usize,
    },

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

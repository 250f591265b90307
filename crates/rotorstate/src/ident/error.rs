//! Errors of the identification module.

use thiserror::Error;

/// What is wrong with an identification problem or its data. Messages name the field or
/// channel, the value and what was expected.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum IdentError {
    /// A field (order, delay, sample time, forgetting factor, …) is out of range.
    #[error("{field} = {value} {expected}")]
    Field {
        /// Field name (`na`, `nb[0]`, `ts`, `lambda`, …).
        field: String,
        /// The value given.
        value: String,
        /// What was expected.
        expected: String,
    },
    /// A sample is NaN or infinite.
    #[error("{channel}[{index}] = {value} is not finite")]
    NotFinite {
        /// Channel name.
        channel: String,
        /// Sample index.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// A channel's length differs from the first output's.
    #[error("channel `{channel}` has {len} samples, expected {expected} like the first output")]
    LengthMismatch {
        /// Channel name.
        channel: String,
        /// Its length.
        len: usize,
        /// The length expected.
        expected: usize,
    },
    /// A number of channels does not match what the model needs.
    #[error("{what}: got {got}, expected {expected}")]
    Channels {
        /// What was counted (`outputs`, `inputs`, `orders nb for inputs`).
        what: String,
        /// How many were given.
        got: usize,
        /// How many were expected.
        expected: String,
    },
    /// Fewer regression rows than parameters.
    #[error("{rows} regression rows for {params} parameters: need more samples than parameters (give a longer record or lower orders)")]
    TooFewSamples {
        /// Rows available after the initial lags.
        rows: usize,
        /// Parameters to estimate.
        params: usize,
    },
    /// An input channel is constant, so it is not persistently exciting of any order.
    #[error("input `{channel}` is constant ({value}): not persistently exciting, the parameters of its B polynomial cannot be identified")]
    ConstantInput {
        /// Channel name.
        channel: String,
        /// Its constant value.
        value: f64,
    },
    /// The regressors are (numerically) collinear: the R factor is too badly conditioned.
    #[error("the regressors are not persistently exciting: the column-scaled R factor has condition number {condition:.3e}, above the limit {limit:.1e} (an input too smooth or too narrow-band for the orders asked, or collinear inputs)")]
    NotPersistentlyExciting {
        /// 2-norm condition number of the column-scaled R factor.
        condition: f64,
        /// The limit.
        limit: f64,
    },
    /// A channel's sum of squares exceeds [`crate::ident::MAX_SUM_SQUARES`]: the products of
    /// the regression (Gram entries, the R factor, the loss) would overflow `f64`.
    #[error("channel `{channel}`: its sum of squares {sum_squares:e} (largest |value| {max:e}) is above {limit:e}, so the regression products would overflow f64; express it in a larger unit")]
    Overflow {
        /// Channel name.
        channel: String,
        /// `Σ x²` (may be infinite).
        sum_squares: f64,
        /// Largest `|x|`.
        max: f64,
        /// The limit.
        limit: f64,
    },
    /// The least-squares factor holds a non-finite entry (overflow in the regression).
    #[error("the least-squares factor R holds a non-finite entry: the regression overflowed f64 (data or filtered signals too large; rescale the data)")]
    NotFiniteFactor,
    /// The record is too short for periodic coefficients.
    #[error(transparent)]
    ShortRecord(#[from] crate::numerics::ShortRecord),
    /// A column asked for is not in the record (the message names it and the columns present).
    #[error("{0}")]
    Record(String),
    /// An LTI helper failed (roots, filtering).
    #[error(transparent)]
    Lti(#[from] crate::lti::LtiError),
    /// A spectral helper failed (azimuth resampling).
    #[error(transparent)]
    Spectral(#[from] crate::spectral::SpectralError),
}

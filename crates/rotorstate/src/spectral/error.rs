//! Errors of the spectral module.

use thiserror::Error;

/// What is wrong with a spectral specification or its data.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SpectralError {
    /// A specification field is out of range.
    #[error("{field} = {value} {expected}")]
    Field {
        /// Field name (`nperseg`, `noverlap`, `fs`, …).
        field: &'static str,
        /// The value given.
        value: String,
        /// What was expected.
        expected: String,
    },
    /// The record is shorter than one segment.
    #[error("{channel} has {len} samples, fewer than one segment of nperseg = {nperseg}")]
    SegmentLongerThanData {
        /// Channel name (`x`, `y`, `u`).
        channel: &'static str,
        /// Number of samples.
        len: usize,
        /// Segment length asked for.
        nperseg: usize,
    },
    /// An average that needs two segments or more (the coherence) over a record holding fewer.
    #[error("the coherence needs at least 2 segments, but {len} samples hold {segments} of nperseg = {nperseg} (a single segment's coherence is 1 whatever the data)")]
    TooFewSegments {
        /// Segments in the record.
        segments: usize,
        /// Samples in the record.
        len: usize,
        /// Segment length, samples.
        nperseg: usize,
    },
    /// Two channels that must have equal lengths do not.
    #[error("{first} has {len_first} samples but {second} has {len_second}")]
    LengthMismatch {
        /// First channel name.
        first: &'static str,
        /// Its length.
        len_first: usize,
        /// Second channel name.
        second: &'static str,
        /// Its length.
        len_second: usize,
    },
    /// A sample is NaN or infinite; it is not propagated into the spectrum.
    #[error("{channel}[{index}] = {value} is not finite")]
    NotFinite {
        /// Channel name.
        channel: &'static str,
        /// Sample index.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// A channel has no power left after detrending (every segment constant): the ratios that
    /// divide by its spectrum (H1, H2, coherence) are undefined.
    #[error("{role} channel {channel} has zero power (every segment is constant after detrending): H1, H2 and the coherence are undefined")]
    ZeroPower {
        /// Channel name (`u`, `y`, `x`).
        channel: &'static str,
        /// Its role (`input`, `output`).
        role: &'static str,
    },
    /// A spectrum of this channel falls outside the range of normal `f64` numbers (it is
    /// computed on the data scaled by a power of two, then scaled back).
    #[error("the spectrum of {channel} is outside the range of f64 (its largest |value| is {max:e}): express the data in another unit")]
    OutOfRange {
        /// Channel name.
        channel: &'static str,
        /// Largest absolute sample value.
        max: f64,
    },
    /// Too few 1/rev pulses or not strictly increasing pulse times.
    #[error("pulse times: {0}")]
    Pulses(String),
    /// A column of a record holds a NaN or infinite sample.
    #[error(
        "column {column} has {value} at row {row}: fill or cut the record first (a lost frame?)"
    )]
    NotFiniteColumn {
        /// The column.
        column: String,
        /// Row, from 0.
        row: usize,
        /// The value found.
        value: f64,
    },
    /// The record cannot be used (no uniform `time_s`, columns of different lengths).
    #[error(transparent)]
    Record(crate::record::RecordError),
    /// The azimuth record does not cover a single whole revolution.
    #[error(
        "azimuth spans {span_rad} rad, less than one whole revolution between multiples of 2π"
    )]
    NoWholeRevolution {
        /// `ψ_last − ψ_first` in rad.
        span_rad: f64,
    },
}

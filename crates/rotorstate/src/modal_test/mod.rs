//! Impact-test processing and mode-shape extraction (docs/model.md §7, thesis §3.3.2; fits by §1.4).
//!
//! **Test layout: roving hammer, fixed accelerometer.** Each record is one hammer hit at an
//! impact station `ξ` (span fraction, docs/model.md §0) with the force `F(t)` in N and the response
//! `y(t)` of one accelerometer that stays at the same place for the whole test, in m/s². By
//! reciprocity the same processing serves a roving accelerometer with a fixed hammer point; the
//! station is then the accelerometer's. Either way the FRF at station `i` is proportional to
//! `η_r(ξ_i) η_r(ξ_ref)` near mode `r`, so the shape across stations is the mode shape up to a
//! factor, removed by normalising to `η = 1` at the largest-`ξ` station.
//!
//! Per hit ([`process_impact_test`]):
//! 1. **Checks.** Double hit: after the first force pulse has fallen below half the
//!    detection level, a second pulse rises above `double_hit_fraction · max|F|`. Overload:
//!    a sample at or beyond the channel's full scale, or, without a full scale, a flat top of
//!    three or more consecutive samples at the record's largest magnitude (clipping). Flagged
//!    hits are reported and left out of the average.
//! 2. **Windows.** The force window ([`crate::spectral::Window::Force`]) keeps the samples from
//!    the record start to `force_window` seconds after the pulse onset (first sample above 5% of
//!    `max|F|`) and zeroes the rest; the exponential window
//!    ([`crate::spectral::Window::Exponential`]) `exp(−t/τ)`, `τ = exp_window` s from the record
//!    start, multiplies the response. It adds `1/τ` (1/s) to every mode's decay rate, which is
//!    subtracted from the damping estimate.
//! 3. **Spectra.** The windowed records, zero-padded by `padding`, go through a single-segment
//!    boxcar [`crate::spectral::WelchSpec`] (no detrend); the per-hit spectra are summed over the
//!    usable hits of a station, giving `H1 = ΣF*Y/ΣF*F`, `H2 = ΣY*Y/ΣY*F` and the coherence.
//!
//! Then natural frequencies are the `modes` largest resonances of `Σ_i |H1_i(f)|` over the
//! stations — local maxima from which the sum falls to half power (`1/√2` of the peak) on both
//! sides before rising above the peak again; ripples of noise and leakage are not modes, and
//! asking for more modes than there are resonances is an error — refined by a parabola through the three bins around each maximum; the damping
//! ratio is the half-power bandwidth of that sum less the exponential window's share. The shape
//! of mode `r` is `Im H1_i(f_r)` (the quadrature response; its sign is the sign of the phase,
//! `+90°` or `−90°`), interpolated linearly between bins at the refined `f_r`, normalised to the
//! largest-`ξ` station, and fitted by [`crate::blade::fit_shape`] with the F-test.

mod error;
mod model;
#[cfg(test)]
mod tests;

pub use error::ModalTestError;
pub use model::{
    blade_shape_toml, default_exp_window, process_impact_test, HitCheck, HitRecord, ImpactOptions,
    ModalTestResult, StationFrf, TestMode,
};

//! Spectra, FRFs and azimuth-synchronous harmonics (docs/model.md §7).
//!
//! Conventions follow `scipy.signal`: Welch averaging of windowed, detrended segments, one-sided
//! spectra with the factor 2 on every bin but DC (and Nyquist for an even segment length),
//! `density` scaling `1/(fs Σw²)` in unit²/Hz or `spectrum` scaling `1/(Σw)²` in unit², and
//! `csd(x, y) = conj(X)·Y`, so that `H1 = G_uy/G_uu` is `Y/U` with the `e^{jωt}` sign
//! convention: a pure delay `τ` has phase `−ωτ`.

mod azimuth;
mod error;
mod names;
mod quantity;
mod resample;
mod revolution;
mod welch;
mod window;

pub use azimuth::{
    azimuth_from_pulses, harmonics_per_revolution, pulse_times, resample_uniform_azimuth,
    steady_revolutions, unwrap_azimuth, AzimuthResampled, AzimuthTrack, SampledAzimuth,
};
pub use error::SpectralError;
pub use quantity::{excited_lines, peaks, Quantity, SpectrumColumn};
pub(crate) use resample::lagrange3;
pub use resample::{
    ResampleReport, ResampleSpec, Resampled, DEFAULT_CUTOFF_FRACTION, DEFAULT_ORDER, MAX_ORDER,
};
pub use revolution::{RevolutionFit, RevolutionHarmonics, MAX_HARMONICS};
pub use welch::{CrossSpectra, Detrend, Scaling, WelchPlan, WelchSpec};
pub use window::Window;

/// Return the index and value of the first non-finite sample of `x`, if any.
pub(crate) fn first_non_finite(x: &[f64]) -> Option<(usize, f64)> {
    x.iter()
        .enumerate()
        .find(|(_, v)| !v.is_finite())
        .map(|(i, &v)| (i, v))
}

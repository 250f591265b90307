//! Welch averaged periodograms: PSD, CSD, FRF estimates and coherence (docs/model.md §7).

use super::{first_non_finite, SpectralError, Window};
use num_complex::Complex64;
use realfft::{RealFftPlanner, RealToComplex};
use std::fmt;
use std::sync::Arc;

/// Longest segment [`WelchSpec::plan`] accepts, samples (2²⁴ ≈ 16.8 M: a plan holds five buffers
/// of that length, about 0.7 GB; use [`WelchSpec::plan_for`] to bound it by the record instead).
pub const MAX_NPERSEG: usize = 1 << 24;

/// Detrending of each segment before windowing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Detrend {
    /// Subtract the segment mean (`detrend='constant'`, scipy's default).
    Constant,
    /// Leave the segment as it is (`detrend=False`).
    None,
}

/// Normalisation of the one-sided spectrum.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scaling {
    /// Power spectral density, `scale = 1/(fs Σ w²)`, unit²/Hz.
    Density,
    /// Power spectrum, `scale = 1/(Σ w)²`, unit² (a sinusoid of amplitude `A` on a bin gives
    /// `A²/2`).
    Spectrum,
}

/// A Welch estimate, as `scipy.signal.welch/csd/coherence(x, fs, window, nperseg, noverlap,
/// nfft=nperseg, detrend, return_onesided=True, scaling, average='mean')`.
///
/// Segments start every `nperseg − noverlap` samples; the `K = (N − noverlap) / step` whole
/// segments are used and a trailing partial segment is dropped (scipy's `padded=False`).
#[derive(Debug, Clone, PartialEq)]
pub struct WelchSpec {
    /// Sampling frequency `fs` in Hz (> 0).
    pub fs: f64,
    /// Segment length in samples (≥ 1); also the FFT length.
    pub nperseg: usize,
    /// Overlap in samples (< `nperseg`); `None` means `nperseg / 2` (scipy's default).
    pub noverlap: Option<usize>,
    /// Data window.
    pub window: Window,
    /// Segment detrending.
    pub detrend: Detrend,
    /// Density or spectrum scaling.
    pub scaling: Scaling,
}

impl WelchSpec {
    /// scipy's defaults: Hann window, 50% overlap, constant detrend, density scaling.
    pub fn new(fs: f64, nperseg: usize) -> Self {
        WelchSpec {
            fs,
            nperseg,
            noverlap: None,
            window: Window::Hann,
            detrend: Detrend::Constant,
            scaling: Scaling::Density,
        }
    }

    /// Check the specification against a record of `len` samples before anything is allocated,
    /// then build the plan: a segment longer than the record is refused, whatever its size.
    ///
    /// # Errors
    /// [`SpectralError::SegmentLongerThanData`] (channel `record`) when `nperseg > len`, then as
    /// [`WelchSpec::plan`].
    pub fn plan_for(&self, len: usize) -> Result<WelchPlan, SpectralError> {
        if self.nperseg > len {
            return Err(SpectralError::SegmentLongerThanData {
                channel: "the record",
                len,
                nperseg: self.nperseg,
            });
        }
        self.plan()
    }

    /// Check the specification and build the plan (window, FFT plan, scratch buffers).
    ///
    /// # Errors
    /// [`SpectralError::Field`] for `fs ≤ 0`, `nperseg = 0` or above [`MAX_NPERSEG`],
    /// `noverlap ≥ nperseg`, or a window whose sums vanish.
    pub fn plan(&self) -> Result<WelchPlan, SpectralError> {
        if !(self.fs.is_finite() && self.fs > 0.0) {
            return Err(SpectralError::Field {
                field: "fs",
                value: format!("{} Hz", self.fs),
                expected: "must be finite and positive".into(),
            });
        }
        // A segment of one sample has only the DC bin, and detrending empties it: no spectrum.
        if self.nperseg < 2 {
            return Err(SpectralError::Field {
                field: "nperseg",
                value: self.nperseg.to_string(),
                expected: "must be at least 2 (one sample has only the DC bin)".into(),
            });
        }
        if self.nperseg > MAX_NPERSEG {
            return Err(SpectralError::Field {
                field: "nperseg",
                value: self.nperseg.to_string(),
                expected: format!("must be at most {MAX_NPERSEG} samples"),
            });
        }
        let noverlap = self.noverlap.unwrap_or(self.nperseg / 2);
        if noverlap >= self.nperseg {
            return Err(SpectralError::Field {
                field: "noverlap",
                value: noverlap.to_string(),
                expected: format!("must be smaller than nperseg = {}", self.nperseg),
            });
        }
        if let Window::Exponential { tau } = self.window {
            if !(tau.is_finite() && tau > 0.0) {
                return Err(SpectralError::Field {
                    field: "window.tau",
                    value: tau.to_string(),
                    expected: "must be finite and positive (samples)".into(),
                });
            }
        }
        let window = self.window.coefficients(self.nperseg);
        let s1: f64 = window.iter().sum();
        let s2: f64 = window.iter().map(|w| w * w).sum();
        if s2 <= 0.0 || s1.abs() <= 0.0 {
            return Err(SpectralError::Field {
                field: "window",
                value: format!("{:?}", self.window),
                expected: format!("must have non-zero sum over nperseg = {}", self.nperseg),
            });
        }
        let scale = match self.scaling {
            Scaling::Density => 1.0 / (self.fs * s2),
            Scaling::Spectrum => 1.0 / (s1 * s1),
        };
        let n = self.nperseg;
        let nfreq = n / 2 + 1;
        let bin_scale = (0..nfreq)
            .map(|k| {
                let twice = k > 0 && !(n % 2 == 0 && k == n / 2);
                if twice {
                    2.0 * scale
                } else {
                    scale
                }
            })
            .collect();
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
        let scratch = fft.make_scratch_vec();
        Ok(WelchPlan {
            spec: self.clone(),
            noverlap,
            window,
            bin_scale,
            fft,
            buf: vec![0.0; n],
            spec_x: vec![Complex64::new(0.0, 0.0); nfreq],
            spec_y: vec![Complex64::new(0.0, 0.0); nfreq],
            scratch,
        })
    }
}

/// A checked [`WelchSpec`] with its window, per-bin scale and cached real FFT plan. Reuse it for
/// many records of any length; it allocates only the returned spectra.
pub struct WelchPlan {
    spec: WelchSpec,
    noverlap: usize,
    window: Vec<f64>,
    bin_scale: Vec<f64>,
    fft: Arc<dyn RealToComplex<f64>>,
    buf: Vec<f64>,
    spec_x: Vec<Complex64>,
    spec_y: Vec<Complex64>,
    scratch: Vec<Complex64>,
}

impl fmt::Debug for WelchPlan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("WelchPlan")
            .field("spec", &self.spec)
            .field("noverlap", &self.noverlap)
            .finish_non_exhaustive()
    }
}

/// Auto- and cross-spectra of an input `u` and output `y` on the same frequencies, from which
/// the FRF estimates and coherence follow.
#[derive(Debug, Clone, PartialEq)]
pub struct CrossSpectra {
    /// Frequencies `k fs / nperseg`, `k = 0..=nperseg/2`, in Hz.
    pub frequencies: Vec<f64>,
    /// `G_uu` (unit_u²/Hz or unit_u²).
    pub guu: Vec<f64>,
    /// `G_yy`.
    pub gyy: Vec<f64>,
    /// `G_uy = ⟨conj(U)·Y⟩` (scipy's `csd(u, y)`).
    pub guy: Vec<Complex64>,
    /// Number of averaged segments.
    pub segments: usize,
}

impl CrossSpectra {
    /// `H1 = G_uy / G_uu` (unit_y/unit_u): unbiased by output noise.
    pub fn h1(&self) -> Vec<Complex64> {
        self.guy.iter().zip(&self.guu).map(|(g, p)| g / p).collect()
    }

    /// `H2 = G_yy / G_yu` with `G_yu = conj(G_uy)`: unbiased by input noise.
    pub fn h2(&self) -> Vec<Complex64> {
        self.guy
            .iter()
            .zip(&self.gyy)
            .map(|(g, p)| Complex64::new(*p, 0.0) / g.conj())
            .collect()
    }

    /// Magnitude-squared coherence `|G_uy|² / (G_uu G_yy)`, in [0, 1].
    pub fn coherence(&self) -> Vec<f64> {
        self.guy
            .iter()
            .zip(self.guu.iter().zip(&self.gyy))
            // (|G|/G_uu)(|G|/G_yy): no intermediate |G|² to overflow or underflow.
            .map(|(g, (pu, py))| (g.norm() / pu) * (g.norm() / py))
            .collect()
    }
}

impl WelchPlan {
    /// The specification this plan was built from.
    pub fn spec(&self) -> &WelchSpec {
        &self.spec
    }

    /// The one-sided frequencies `k fs / nperseg`, `k = 0..=nperseg/2`, in Hz.
    pub fn frequencies(&self) -> Vec<f64> {
        let n = self.spec.nperseg as f64;
        (0..self.bin_scale.len())
            .map(|k| k as f64 * self.spec.fs / n)
            .collect()
    }

    /// The overlap in samples: the specification's, or `nperseg / 2` when it gives none.
    pub fn noverlap(&self) -> usize {
        self.noverlap
    }

    /// Number of segments for a record of `len` samples.
    pub fn segments(&self, len: usize) -> usize {
        let step = self.spec.nperseg - self.noverlap;
        if len < self.spec.nperseg {
            0
        } else {
            (len - self.noverlap) / step
        }
    }

    fn check(&self, name: &'static str, x: &[f64]) -> Result<(), SpectralError> {
        if x.len() < self.spec.nperseg {
            return Err(SpectralError::SegmentLongerThanData {
                channel: name,
                len: x.len(),
                nperseg: self.spec.nperseg,
            });
        }
        if let Some((index, value)) = first_non_finite(x) {
            return Err(SpectralError::NotFinite {
                channel: name,
                index,
                value,
            });
        }
        Ok(())
    }

    fn check_pair(
        &self,
        nx: &'static str,
        x: &[f64],
        ny: &'static str,
        y: &[f64],
    ) -> Result<(), SpectralError> {
        if x.len() != y.len() {
            return Err(SpectralError::LengthMismatch {
                first: nx,
                len_first: x.len(),
                second: ny,
                len_second: y.len(),
            });
        }
        self.check(nx, x)?;
        self.check(ny, y)
    }

    /// Detrend, window and transform `scale · seg` into the x (or y) spectrum buffer.
    fn transform(&mut self, seg: &[f64], into_y: bool, scale: f64) {
        for (b, v) in self.buf.iter_mut().zip(seg) {
            *b = scale * v;
        }
        if self.spec.detrend == Detrend::Constant {
            let mean = self.buf.iter().sum::<f64>() / self.buf.len() as f64;
            self.buf.iter_mut().for_each(|v| *v -= mean);
        }
        for (b, w) in self.buf.iter_mut().zip(&self.window) {
            *b *= w;
        }
        let out = if into_y {
            &mut self.spec_y
        } else {
            &mut self.spec_x
        };
        self.fft
            .process_with_scratch(&mut self.buf, out, &mut self.scratch)
            .expect("buffer lengths fixed at plan time");
    }

    fn starts(&self, len: usize) -> impl Iterator<Item = usize> {
        let step = self.spec.nperseg - self.noverlap;
        (0..self.segments(len)).map(move |k| k * step)
    }

    /// One-sided PSD `P_xx` of `x`, as `scipy.signal.welch` (unit²/Hz or unit²).
    ///
    /// The segments are transformed scaled by a power of two (exact) that brings the largest
    /// sample near 1, so no intermediate overflows; the result is scaled back.
    ///
    /// # Errors
    /// [`SpectralError::SegmentLongerThanData`], [`SpectralError::NotFinite`],
    /// [`SpectralError::OutOfRange`] when the PSD itself exceeds the range of `f64`.
    pub fn psd(&mut self, x: &[f64]) -> Result<Vec<f64>, SpectralError> {
        self.check("x", x)?;
        let n = self.spec.nperseg;
        let (sx, inv) = power_of_two_scale(x);
        let mut acc = vec![0.0; self.bin_scale.len()];
        let starts: Vec<usize> = self.starts(x.len()).collect();
        for &s in &starts {
            self.transform(&x[s..s + n], false, sx);
            for (a, z) in acc.iter_mut().zip(&self.spec_x) {
                *a += z.norm_sqr();
            }
        }
        let k = starts.len() as f64;
        let mut peak = 0.0f64;
        for (a, s) in acc.iter_mut().zip(&self.bin_scale) {
            let scaled = *a * s / k;
            peak = peak.max(scaled);
            *a = scaled * inv * inv;
        }
        if out_of_range(peak, inv) || acc.iter().any(|v| !v.is_finite()) {
            return Err(SpectralError::OutOfRange {
                channel: "x",
                max: max_abs(x),
            });
        }
        Ok(acc)
    }

    /// One-sided cross spectral density `P_xy = ⟨conj(X)·Y⟩`, as `scipy.signal.csd(x, y)`.
    ///
    /// # Errors
    /// As [`WelchPlan::psd`], plus [`SpectralError::LengthMismatch`].
    pub fn csd(&mut self, x: &[f64], y: &[f64]) -> Result<Vec<Complex64>, SpectralError> {
        Ok(self.cross_spectra_named("x", x, "y", y, false)?.guy)
    }

    /// Coherence `|P_xy|²/(P_xx P_yy)`, as `scipy.signal.coherence(x, y)`.
    ///
    /// # Errors
    /// As [`WelchPlan::csd`], plus [`SpectralError::ZeroPower`] when `x` or `y` has no power
    /// (the coherence is 0/0 at every bin), and [`SpectralError::TooFewSegments`] when the record
    /// holds a single segment (its coherence is 1 at every bin whatever the data).
    pub fn coherence(&mut self, x: &[f64], y: &[f64]) -> Result<Vec<f64>, SpectralError> {
        let s = self.cross_spectra_named("x", x, "y", y, true)?;
        // One segment gives |G_xy|² = G_xx G_yy exactly: a coherence of 1 whatever the data.
        if s.segments < 2 {
            return Err(SpectralError::TooFewSegments {
                segments: s.segments,
                len: x.len(),
                nperseg: self.spec.nperseg,
            });
        }
        Ok(s.coherence())
    }

    /// `G_uu`, `G_yy` and `G_uy` in one pass (two FFTs per segment), for H1, H2 and coherence.
    ///
    /// # Errors
    /// As [`WelchPlan::csd`], naming the channels `u` and `y`, plus [`SpectralError::ZeroPower`]
    /// when the input `u` or the output `y` has no power (H1 or H2 and the coherence are 0/0).
    pub fn cross_spectra(&mut self, u: &[f64], y: &[f64]) -> Result<CrossSpectra, SpectralError> {
        self.cross_spectra_named("u", u, "y", y, true)
    }

    /// [`WelchPlan::cross_spectra`] without the zero-power check, for callers that sum the
    /// spectra of several records before dividing (an impact test's hits): the ratios of the
    /// sums are theirs to guard.
    ///
    /// # Errors
    /// As [`WelchPlan::csd`], naming the channels `u` and `y`.
    pub fn cross_spectra_to_sum(
        &mut self,
        u: &[f64],
        y: &[f64],
    ) -> Result<CrossSpectra, SpectralError> {
        self.cross_spectra_named("u", u, "y", y, false)
    }

    fn cross_spectra_named(
        &mut self,
        nu: &'static str,
        u: &[f64],
        ny: &'static str,
        y: &[f64],
        need_power: bool,
    ) -> Result<CrossSpectra, SpectralError> {
        self.check_pair(nu, u, ny, y)?;
        let n = self.spec.nperseg;
        let m = self.bin_scale.len();
        // Scaled by powers of two (exact) so that no product overflows; scaled back below.
        let ((su, inv_u), (sy, inv_y)) = (power_of_two_scale(u), power_of_two_scale(y));
        let mut guu = vec![0.0; m];
        let mut gyy = vec![0.0; m];
        let mut guy = vec![Complex64::new(0.0, 0.0); m];
        let starts: Vec<usize> = self.starts(u.len()).collect();
        for &s in &starts {
            self.transform(&u[s..s + n], false, su);
            self.transform(&y[s..s + n], true, sy);
            for k in 0..m {
                let (a, b) = (self.spec_x[k], self.spec_y[k]);
                guu[k] += a.norm_sqr();
                gyy[k] += b.norm_sqr();
                guy[k] += a.conj() * b;
            }
        }
        if need_power {
            for (name, role, g) in [(nu, "input", &guu), (ny, "output", &gyy)] {
                if g.iter().all(|&v| v <= 0.0) {
                    return Err(SpectralError::ZeroPower {
                        channel: name,
                        role,
                    });
                }
            }
        }
        let kseg = starts.len() as f64;
        let (mut peak_u, mut peak_y) = (0.0f64, 0.0f64);
        for k in 0..m {
            let s = self.bin_scale[k] / kseg;
            peak_u = peak_u.max(guu[k] * s);
            peak_y = peak_y.max(gyy[k] * s);
            guu[k] = guu[k] * s * inv_u * inv_u;
            gyy[k] = gyy[k] * s * inv_y * inv_y;
            guy[k] = guy[k] * s * inv_u * inv_y;
        }
        let finite = |g: &[f64]| g.iter().all(|v| v.is_finite());
        if out_of_range(peak_u, inv_u) || !finite(&guu) {
            return Err(SpectralError::OutOfRange {
                channel: nu,
                max: max_abs(u),
            });
        }
        let cross_finite = guy.iter().all(|v| v.re.is_finite() && v.im.is_finite());
        if out_of_range(peak_y, inv_y) || !finite(&gyy) || !cross_finite {
            return Err(SpectralError::OutOfRange {
                channel: ny,
                max: max_abs(y),
            });
        }
        Ok(CrossSpectra {
            frequencies: self.frequencies(),
            guu,
            gyy,
            guy,
            segments: starts.len(),
        })
    }
}

/// Whether the strongest bin `peak` (of the scaled data) leaves the range of normal `f64`s when
/// scaled back by `inv²` (overflow, or underflow of a spectrum that had power).
fn out_of_range(peak: f64, inv: f64) -> bool {
    let value = peak * inv * inv;
    !value.is_finite() || (peak >= f64::MIN_POSITIVE && value < f64::MIN_POSITIVE)
}

/// Largest `|x_i|`.
fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// A power of two `s` with `s · max|x|` in `[1, 2)` (exact scaling; 1 for an all-zero record)
/// and its inverse, so spectra of data near the ends of the `f64` range are computed without
/// intermediate overflow or underflow.
fn power_of_two_scale(x: &[f64]) -> (f64, f64) {
    let m = max_abs(x);
    if !(m > 0.0 && m.is_finite()) {
        return (1.0, 1.0);
    }
    let e = m.log2().floor().clamp(-1000.0, 1000.0) as i32;
    (2f64.powi(-e), 2f64.powi(e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// `A sin(2π k0 n / N)`, a sinusoid on bin `k0` of an `N`-sample segment.
    fn on_bin(a: f64, k0: usize, n: usize, len: usize) -> Vec<f64> {
        (0..len)
            .map(|i| a * (std::f64::consts::TAU * (k0 * i) as f64 / n as f64).sin())
            .collect()
    }

    fn boxcar_spectrum(n: usize) -> WelchSpec {
        WelchSpec {
            noverlap: Some(0),
            window: Window::Boxcar,
            detrend: Detrend::None,
            scaling: Scaling::Spectrum,
            ..WelchSpec::new(1.0, n)
        }
    }

    #[test]
    fn a_segment_longer_than_the_record_is_refused_before_allocating() {
        // usize::MAX used to abort on "capacity overflow" in the window allocation.
        let spec = WelchSpec::new(100.0, usize::MAX);
        assert_eq!(
            spec.plan_for(4096).unwrap_err(),
            SpectralError::SegmentLongerThanData {
                channel: "the record",
                len: 4096,
                nperseg: usize::MAX
            }
        );
        let err = WelchSpec::new(100.0, 5_000_000_000).plan().unwrap_err();
        assert!(
            err.to_string()
                .contains("nperseg = 5000000000 must be at most"),
            "{err}"
        );
        assert!(WelchSpec::new(100.0, 4096).plan_for(4096).is_ok());
    }

    #[test]
    fn psd_of_values_near_the_top_of_the_f64_range_is_exact() {
        // Spectrum scaling, boxcar, a sinusoid of amplitude A on bin k0: P(k0) = A²/2 exactly
        // (docs/model.md §7). With A = 1e154 the unscaled FFT bins (~N A/2 = 3.2e155) square to
        // 1e311: inf before the data were scaled, A²/2 = 5e307 now.
        let (n, k0, a) = (64, 5, 1e154);
        let mut plan = boxcar_spectrum(n).plan().unwrap();
        let p = plan.psd(&on_bin(a, k0, n, 4 * n)).unwrap();
        assert_relative_eq!(p[k0], a * a / 2.0, max_relative = 1e-12);
        let s = plan
            .cross_spectra(&on_bin(a, k0, n, 4 * n), &on_bin(1.0, k0, n, 4 * n))
            .unwrap();
        // y = u / A: H1 = 1/A at the bin, coherence 1.
        assert_relative_eq!(s.h1()[k0].re, 1.0 / a, max_relative = 1e-12);
        assert_relative_eq!(s.coherence()[k0], 1.0, max_relative = 1e-12);
    }

    #[test]
    fn a_spectrum_beyond_the_f64_range_is_an_error_not_inf_or_zero() {
        let n = 64;
        let mut plan = boxcar_spectrum(n).plan().unwrap();
        // A²/2 = 5e-321 is below the normal range: an error, not a silent 0 or subnormal.
        assert!(matches!(
            plan.psd(&on_bin(1e-160, 5, n, 4 * n)),
            Err(SpectralError::OutOfRange { channel: "x", .. })
        ));
        let x = on_bin(1e200, 5, n, 4 * n);
        assert!(matches!(
            plan.psd(&x),
            Err(SpectralError::OutOfRange { channel: "x", .. })
        ));
        assert!(matches!(
            plan.cross_spectra(&on_bin(1.0, 5, n, 4 * n), &x),
            Err(SpectralError::OutOfRange { channel: "y", .. })
        ));
    }

    #[test]
    fn tiny_values_keep_their_coherence() {
        // Coherence is scale-free: y = 3u gives 1 at every bin with power, for u ~ 1e-100 too
        // (|G_uy|² ~ 1e-400 underflowed to 0 before, giving coherence 0).
        let n = 64;
        let mut plan = WelchSpec::new(1.0, n).plan().unwrap();
        let u: Vec<f64> = (0..8 * n)
            .map(|i| 1e-100 * ((i * i % 17) as f64 - 8.0))
            .collect();
        let y: Vec<f64> = u.iter().map(|v| 3.0 * v).collect();
        let c = plan.coherence(&u, &y).unwrap();
        for v in &c[1..] {
            assert_relative_eq!(*v, 1.0, max_relative = 1e-9);
        }
    }

    #[test]
    fn zero_power_input_or_output_is_an_error_not_nan() {
        let n = 32;
        let mut plan = WelchSpec::new(10.0, n).plan().unwrap();
        let zero = vec![0.0; 4 * n];
        let constant = vec![2.5; 4 * n]; // zero after constant detrending
        let x = on_bin(1.0, 3, n, 4 * n);
        assert_eq!(
            plan.cross_spectra(&zero, &x).unwrap_err(),
            SpectralError::ZeroPower {
                channel: "u",
                role: "input"
            }
        );
        assert_eq!(
            plan.cross_spectra(&constant, &x).unwrap_err(),
            SpectralError::ZeroPower {
                channel: "u",
                role: "input"
            }
        );
        assert_eq!(
            plan.coherence(&x, &zero).unwrap_err(),
            SpectralError::ZeroPower {
                channel: "y",
                role: "output"
            }
        );
        // The CSD of a zero channel is zero, a meaningful answer.
        assert!(plan.csd(&zero, &x).unwrap().iter().all(|g| g.norm() == 0.0));
    }
}

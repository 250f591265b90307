//! Welch averaged periodograms: PSD, CSD, FRF estimates and coherence (MODEL.md §7).

use super::{first_non_finite, SpectralError, Window};
use num_complex::Complex64;
use realfft::{RealFftPlanner, RealToComplex};
use std::fmt;
use std::sync::Arc;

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

    /// Check the specification and build the plan (window, FFT plan, scratch buffers).
    ///
    /// # Errors
    /// [`SpectralError::Field`] for `fs ≤ 0`, `nperseg = 0`, `noverlap ≥ nperseg`, or a
    /// window whose sums vanish.
    pub fn plan(&self) -> Result<WelchPlan, SpectralError> {
        if !(self.fs.is_finite() && self.fs > 0.0) {
            return Err(SpectralError::Field {
                field: "fs",
                value: format!("{} Hz", self.fs),
                expected: "must be finite and positive".into(),
            });
        }
        if self.nperseg == 0 {
            return Err(SpectralError::Field {
                field: "nperseg",
                value: "0".into(),
                expected: "must be at least 1".into(),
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
            .map(|(g, (pu, py))| g.norm_sqr() / pu / py)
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

    fn transform(&mut self, seg: &[f64], into_y: bool) {
        self.buf.copy_from_slice(seg);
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
    /// # Errors
    /// [`SpectralError::SegmentLongerThanData`], [`SpectralError::NotFinite`].
    pub fn psd(&mut self, x: &[f64]) -> Result<Vec<f64>, SpectralError> {
        self.check("x", x)?;
        let n = self.spec.nperseg;
        let mut acc = vec![0.0; self.bin_scale.len()];
        let starts: Vec<usize> = self.starts(x.len()).collect();
        for &s in &starts {
            self.transform(&x[s..s + n], false);
            for (a, z) in acc.iter_mut().zip(&self.spec_x) {
                *a += z.norm_sqr();
            }
        }
        let k = starts.len() as f64;
        for (a, s) in acc.iter_mut().zip(&self.bin_scale) {
            *a *= s / k;
        }
        Ok(acc)
    }

    /// One-sided cross spectral density `P_xy = ⟨conj(X)·Y⟩`, as `scipy.signal.csd(x, y)`.
    ///
    /// # Errors
    /// As [`WelchPlan::psd`], plus [`SpectralError::LengthMismatch`].
    pub fn csd(&mut self, x: &[f64], y: &[f64]) -> Result<Vec<Complex64>, SpectralError> {
        Ok(self.cross_spectra_named("x", x, "y", y)?.guy)
    }

    /// Coherence `|P_xy|²/(P_xx P_yy)`, as `scipy.signal.coherence(x, y)`.
    ///
    /// # Errors
    /// As [`WelchPlan::csd`].
    pub fn coherence(&mut self, x: &[f64], y: &[f64]) -> Result<Vec<f64>, SpectralError> {
        Ok(self.cross_spectra_named("x", x, "y", y)?.coherence())
    }

    /// `G_uu`, `G_yy` and `G_uy` in one pass (two FFTs per segment), for H1, H2 and coherence.
    ///
    /// # Errors
    /// As [`WelchPlan::csd`], naming the channels `u` and `y`.
    pub fn cross_spectra(&mut self, u: &[f64], y: &[f64]) -> Result<CrossSpectra, SpectralError> {
        self.cross_spectra_named("u", u, "y", y)
    }

    fn cross_spectra_named(
        &mut self,
        nu: &'static str,
        u: &[f64],
        ny: &'static str,
        y: &[f64],
    ) -> Result<CrossSpectra, SpectralError> {
        self.check_pair(nu, u, ny, y)?;
        let n = self.spec.nperseg;
        let m = self.bin_scale.len();
        let mut guu = vec![0.0; m];
        let mut gyy = vec![0.0; m];
        let mut guy = vec![Complex64::new(0.0, 0.0); m];
        let starts: Vec<usize> = self.starts(u.len()).collect();
        for &s in &starts {
            self.transform(&u[s..s + n], false);
            self.transform(&y[s..s + n], true);
            for k in 0..m {
                let (a, b) = (self.spec_x[k], self.spec_y[k]);
                guu[k] += a.norm_sqr();
                gyy[k] += b.norm_sqr();
                guy[k] += a.conj() * b;
            }
        }
        let kseg = starts.len() as f64;
        for k in 0..m {
            let s = self.bin_scale[k] / kseg;
            guu[k] *= s;
            gyy[k] *= s;
            guy[k] *= s;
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

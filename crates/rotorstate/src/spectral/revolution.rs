//! Per-revolution harmonics, streaming (docs/model.md §7.2.2): the
//! modal positions `q_k(ψ)` of a blade accumulated sample by sample over each revolution, and at
//! each completed revolution the harmonics `n = 0..H` per rev of every mode.
//!
//! **Method: a least-squares harmonic projection, recursive.** Within revolution `r`
//! (`2πr ≤ ψ < 2π(r+1)`, ψ unwrapped, from a [`PulseTracker`](crate::daq::PulseTracker) or
//! given) each sample adds its regressors `φ(ψ) = [1, cos ψ, sin ψ, …, cos Hψ, sin Hψ]` to the
//! normal equations `A = Σ φφᵀ`, `B_k = Σ φ q_k`; when the first sample of the next revolution
//! arrives, `A x_k = B_k` is solved (Cholesky, in preallocated storage) for
//! `x_k = [x_0, x_1c, x_1s, …]` and the harmonics are given in the crate's convention
//! (`spectral::harmonics_per_revolution`, docs/model.md §7.2):
//! `q(ψ) = a_0 + Σ_{n≥1} Re(a_n e^{jnψ})`, `a_0 = x_0`, `a_n = x_nc − j x_ns`, amplitude `|a_n|`
//! (modal units; `|a_0|` for n = 0). It is exact, for any spacing of the samples in ψ (a
//! varying speed), when `q` holds harmonics up to `H` only; with samples uniform in ψ, `N` per
//! revolution and `H < N/2`, it equals the DFT `a_n = (2/N) Σ q_m e^{−jnψ_m}` whatever `q`
//! holds (the DFT basis is orthogonal on such a grid) — the same as the core's harmonic
//! estimator (docs/model.md §3.3) applied to modal positions instead of accelerations.
//!
//! **Which revolutions count.** A revolution is fitted when it is *covered*: its first sample
//! lies within 1.5 times its largest step between samples of its start `2πr` (its end is
//! within one step of its last sample, since the next sample is past it; the first, partial
//! revolution of a stream and one begun after a gap are discarded and counted), and it holds
//! at least `2H + 1` samples with a positive definite `A`. A sample with a NaN azimuth (a
//! tracker not locked) breaks the revolution in progress (discarded; the rest of it is then
//! a partial revolution, discarded too); a sample with a NaN position is skipped (its
//! azimuth still counts toward coverage). A step
//! backwards of ψ (a tracker's correction at a pulse) keeps the sample in the revolution in
//! progress.
//!
//! Cost per sample: `(2H+1)(H+1) + (2H+1)K` multiply-adds; per revolution a Cholesky of order
//! `2H+1`. Nothing allocated after construction.

use std::f64::consts::TAU;

use num_complex::Complex64;

use super::SpectralError;

/// Largest number of harmonics per rev.
pub const MAX_HARMONICS: usize = 64;

/// The harmonics of one completed revolution, for every mode.
#[derive(Debug, Clone, PartialEq)]
pub struct RevolutionFit {
    revolution: i64,
    samples: usize,
    modes: usize,
    harmonics: usize,
    coefficients: Vec<Complex64>,
    amplitude: Vec<f64>,
}

impl RevolutionFit {
    /// Revolution number `r` (`2πr ≤ ψ < 2π(r+1)`).
    pub fn revolution(&self) -> i64 {
        self.revolution
    }

    /// Samples fitted.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// Harmonics `0..=H` per rev: `H + 1` values per mode.
    pub fn harmonics(&self) -> usize {
        self.harmonics
    }

    /// Modes.
    pub fn modes(&self) -> usize {
        self.modes
    }

    /// `a_0, …, a_H` of mode `k` (crate convention, module docs), modal units.
    ///
    /// # Panics
    /// If `k ≥ modes`.
    #[track_caller]
    pub fn coefficients(&self, k: usize) -> &[Complex64] {
        let h = self.harmonics + 1;
        &self.coefficients[k * h..(k + 1) * h]
    }

    /// `|a_0|, …, |a_H|` of mode `k`, modal units.
    ///
    /// # Panics
    /// If `k ≥ modes`.
    #[track_caller]
    pub fn amplitude(&self, k: usize) -> &[f64] {
        let h = self.harmonics + 1;
        &self.amplitude[k * h..(k + 1) * h]
    }
}

/// The streaming accumulator. See the module documentation.
#[derive(Debug, Clone)]
pub struct RevolutionHarmonics {
    modes: usize,
    harmonics: usize,
    /// Regressors per sample, `2H + 1`.
    p: usize,
    phi: Vec<f64>,
    /// `A`, `p × p` row-major (upper triangle used), and its factor.
    a: Vec<f64>,
    l: Vec<f64>,
    /// `B`, `K × p` (one row per mode), then the solution.
    b: Vec<f64>,
    /// Revolution in progress, `None` when broken or before the first sample.
    current: Option<i64>,
    first_psi: f64,
    last_psi: f64,
    max_step: f64,
    fitted_samples: usize,
    fit: RevolutionFit,
    fitted: u64,
    discarded: u64,
    skipped: u64,
}

impl RevolutionHarmonics {
    /// An accumulator for `modes` modes and harmonics `0..=harmonics` per rev.
    ///
    /// # Errors
    /// [`SpectralError::Field`] for no mode or more than [`MAX_HARMONICS`] harmonics.
    pub fn new(modes: usize, harmonics: usize) -> Result<Self, SpectralError> {
        if modes == 0 {
            return Err(SpectralError::Field {
                field: "modes",
                value: "0".into(),
                expected: "must be at least 1".into(),
            });
        }
        if harmonics > MAX_HARMONICS {
            return Err(SpectralError::Field {
                field: "harmonics",
                value: harmonics.to_string(),
                expected: format!("must be at most {MAX_HARMONICS} per rev"),
            });
        }
        let p = 2 * harmonics + 1;
        let h = harmonics + 1;
        Ok(RevolutionHarmonics {
            modes,
            harmonics,
            p,
            phi: vec![0.0; p],
            a: vec![0.0; p * p],
            l: vec![0.0; p * p],
            b: vec![0.0; modes * p],
            current: None,
            first_psi: f64::NAN,
            last_psi: f64::NAN,
            max_step: 0.0,
            fitted_samples: 0,
            fit: RevolutionFit {
                revolution: 0,
                samples: 0,
                modes,
                harmonics,
                coefficients: vec![Complex64::new(0.0, 0.0); modes * h],
                amplitude: vec![0.0; modes * h],
            },
            fitted: 0,
            discarded: 0,
            skipped: 0,
        })
    }

    /// Revolutions fitted so far.
    pub fn fitted(&self) -> u64 {
        self.fitted
    }

    /// Revolutions discarded: not covered, too few samples, or broken by a NaN azimuth.
    pub fn discarded(&self) -> u64 {
        self.discarded
    }

    /// Samples skipped for a NaN position.
    pub fn skipped(&self) -> u64 {
        self.skipped
    }

    /// The last fit (all zero before the first).
    pub fn last(&self) -> &RevolutionFit {
        &self.fit
    }

    /// Take the next sample: azimuth `psi` (rad, unwrapped) and the `modes` positions `q`.
    /// Returns the fit of the revolution this sample closes, if it was fitted.
    ///
    /// # Panics
    /// If `q.len() != modes`.
    #[track_caller]
    pub fn push(&mut self, psi: f64, q: &[f64]) -> Option<&RevolutionFit> {
        assert_eq!(q.len(), self.modes, "one position per mode");
        if !psi.is_finite() {
            if self.current.take().is_some() {
                self.discarded += 1;
            }
            return None;
        }
        let r = (psi / TAU).floor() as i64;
        let mut closed = false;
        match self.current {
            Some(c) if r > c => closed = self.close(c, psi),
            Some(_) => {}
            None => {}
        }
        if self.current.is_none_or(|c| r > c) {
            self.start(r, psi);
        }
        let c = self.current.expect("a revolution in progress");
        self.max_step = self.max_step.max(psi - self.last_psi);
        self.last_psi = psi;
        if q.iter().all(|v| v.is_finite()) {
            self.accumulate(psi - TAU * c as f64, q);
        } else {
            self.skipped += 1;
        }
        closed.then_some(&self.fit)
    }

    fn start(&mut self, r: i64, psi: f64) {
        self.current = Some(r);
        self.first_psi = psi;
        self.last_psi = psi;
        self.max_step = 0.0;
        self.fitted_samples = 0;
        self.a.fill(0.0);
        self.b.fill(0.0);
    }

    /// Add one sample at `theta = ψ − 2πr`.
    fn accumulate(&mut self, theta: f64, q: &[f64]) {
        let z = Complex64::from_polar(1.0, theta);
        let mut zn = Complex64::new(1.0, 0.0);
        self.phi[0] = 1.0;
        for n in 1..=self.harmonics {
            zn *= z;
            self.phi[2 * n - 1] = zn.re;
            self.phi[2 * n] = zn.im;
        }
        let p = self.p;
        for i in 0..p {
            let fi = self.phi[i];
            for j in i..p {
                self.a[i * p + j] += fi * self.phi[j];
            }
        }
        for (k, &qk) in q.iter().enumerate() {
            for (bi, fi) in self.b[k * p..(k + 1) * p].iter_mut().zip(&self.phi) {
                *bi += fi * qk;
            }
        }
        self.fitted_samples += 1;
    }

    /// Close revolution `c` at the first sample `next_psi` of a later one; true if fitted.
    fn close(&mut self, c: i64, next_psi: f64) -> bool {
        let step = self.max_step.max(next_psi - self.last_psi);
        // The end is within one step of the last sample (the next one is past it); the start
        // must be within 1.5 steps of the first.
        let lead = self.first_psi - TAU * c as f64;
        let covered = step > 0.0 && lead <= 1.5 * step && next_psi < TAU * (c as f64 + 2.0);
        if !(covered && self.fitted_samples >= self.p && self.solve()) {
            self.discarded += 1;
            return false;
        }
        let h = self.harmonics + 1;
        for k in 0..self.modes {
            let x = &self.b[k * self.p..(k + 1) * self.p];
            for n in 0..h {
                let a = if n == 0 {
                    Complex64::new(x[0], 0.0)
                } else {
                    Complex64::new(x[2 * n - 1], -x[2 * n])
                };
                self.fit.coefficients[k * h + n] = a;
                self.fit.amplitude[k * h + n] = a.norm();
            }
        }
        self.fit.revolution = c;
        self.fit.samples = self.fitted_samples;
        self.fitted += 1;
        true
    }

    /// Cholesky `A = LLᵀ` and `B_k ← A⁻¹ B_k`; false when `A` is not positive definite to
    /// working precision (a pivot below `p · ε` of its diagonal).
    fn solve(&mut self) -> bool {
        let p = self.p;
        let (a, l) = (&self.a, &mut self.l);
        for j in 0..p {
            let mut d = a[j * p + j];
            for m in 0..j {
                d -= l[j * p + m] * l[j * p + m];
            }
            if d <= p as f64 * f64::EPSILON * a[j * p + j] || d <= 0.0 {
                return false;
            }
            let d = d.sqrt();
            l[j * p + j] = d;
            for i in j + 1..p {
                let mut s = a[j * p + i];
                for m in 0..j {
                    s -= l[i * p + m] * l[j * p + m];
                }
                l[i * p + j] = s / d;
            }
        }
        for k in 0..self.modes {
            let x = &mut self.b[k * p..(k + 1) * p];
            for i in 0..p {
                let mut s = x[i];
                for m in 0..i {
                    s -= l[i * p + m] * x[m];
                }
                x[i] = s / l[i * p + i];
            }
            for i in (0..p).rev() {
                let mut s = x[i];
                for m in i + 1..p {
                    s -= l[m * p + i] * x[m];
                }
                x[i] = s / l[i * p + i];
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    //! Against analytic harmonics, the DFT by `realfft` on a uniform revolution, and the core's
    //! batch `harmonics_per_revolution`.

    use super::*;
    use realfft::RealFftPlanner;

    /// Two modes with known harmonics: `q_k(ψ) = a_0 + Σ Re(a_n e^{jnψ})`.
    fn truth() -> [Vec<Complex64>; 2] {
        let c = Complex64::new;
        [
            vec![
                c(0.3, 0.0),
                c(1.0, -0.5),
                c(0.0, 0.25),
                c(-0.1, 0.0),
                c(0.02, 0.03),
            ],
            vec![
                c(-0.05, 0.0),
                c(0.0, 0.0),
                c(0.4, 0.1),
                c(0.0, -0.07),
                c(0.0, 0.0),
            ],
        ]
    }

    fn q_at(a: &[Complex64], psi: f64) -> f64 {
        a[0].re
            + (1..a.len())
                .map(|n| (a[n] * Complex64::from_polar(1.0, n as f64 * psi)).re)
                .sum::<f64>()
    }

    /// Run `psi(t)` at 1 kHz for `n` samples; every fit.
    fn run(
        n: usize,
        h: usize,
        psi: impl Fn(f64) -> f64,
    ) -> (RevolutionHarmonics, Vec<RevolutionFit>) {
        let t = truth();
        let mut acc = RevolutionHarmonics::new(2, h).unwrap();
        let mut fits = Vec::new();
        for k in 0..n {
            let p = psi(k as f64 / 1000.0);
            let q = [q_at(&t[0], p), q_at(&t[1], p)];
            if let Some(f) = acc.push(p, &q) {
                fits.push(f.clone());
            }
        }
        (acc, fits)
    }

    /// The least-squares fit is exact for harmonics up to H: what remains is rounding,
    /// `cond(A) ε` times the signal, with `cond(A)` ≈ 2 for ≥ 50 well-spread samples.
    fn assert_exact(fits: &[RevolutionFit], tol: f64) {
        let t = truth();
        for f in fits {
            for (k, a) in t.iter().enumerate() {
                for (n, (got, want)) in f.coefficients(k).iter().zip(a).enumerate() {
                    assert!(
                        (got - want).norm() < tol,
                        "rev {} mode {k} n {n}: {got} vs {want}",
                        f.revolution()
                    );
                    assert!((f.amplitude(k)[n] - want.norm()).abs() < tol);
                }
            }
        }
    }

    #[test]
    fn known_harmonics_at_a_constant_speed_come_back_to_rounding() {
        // 7.3 Hz: 137 samples a revolution, not an integer; the first revolution is partial.
        let (acc, fits) = run(3000, 4, |t| 0.4 + TAU * 7.3 * t);
        assert_eq!(acc.discarded(), 1);
        assert_eq!(fits.len(), 20);
        assert_eq!(fits[0].revolution(), 1);
        assert!(fits.iter().all(|f| (136..=138).contains(&f.samples())));
        assert_exact(&fits, 1e-12);
    }

    #[test]
    fn a_slowly_varying_speed_changes_nothing_the_fit_does_not_need_uniform_samples() {
        // 5 Hz to 9 Hz in 4 s: 200 to 111 samples a revolution, none uniform in ψ over it.
        let (_, fits) = run(4000, 4, |t| 0.2 + TAU * (5.0 * t + 0.5 * t * t));
        assert!(fits.len() >= 25);
        assert_exact(&fits, 1e-12);
        // More harmonics than the signal holds: the extra ones are 0.
        let (_, fits) = run(2000, 8, |t| 0.2 + TAU * (5.0 * t + 0.5 * t * t));
        for f in &fits {
            assert!(f.amplitude(0)[5..].iter().all(|a| *a < 1e-12));
        }
    }

    #[test]
    fn a_uniform_revolution_gives_the_dft_of_realfft_and_of_the_batch_harmonics() {
        // N = 64 samples per revolution at ψ_m = 2π(r + (m + 1/2)/N), q holding harmonics up
        // to 4 and one at 9 per rev (above H = 6, below N/2): the fit equals the DFT
        // a_n = (2/N) Σ q_m e^{−jnψ_m} = (2/N) e^{−jnπ/N} X[n].
        let n = 64;
        let h = 6;
        let extra = Complex64::new(0.2, 0.1);
        let q =
            |psi: f64| q_at(&truth()[0], psi) + (extra * Complex64::from_polar(1.0, 9.0 * psi)).re;
        let mut acc = RevolutionHarmonics::new(1, h).unwrap();
        let psi = |i: usize| TAU * ((i / n) as f64 + ((i % n) as f64 + 0.5) / n as f64);
        let mut fit = None;
        for i in 0..3 * n + 1 {
            if let Some(f) = acc.push(psi(i), &[q(psi(i))]) {
                if f.revolution() == 1 {
                    fit = Some(f.clone());
                }
            }
        }
        // Revolution 0 starts half a sample after 0: covered, fitted too.
        assert_eq!(acc.fitted(), 3);
        let fit = fit.unwrap();
        let mut x: Vec<f64> = (n..2 * n).map(|i| q(psi(i))).collect();
        let mut spectrum = vec![Complex64::new(0.0, 0.0); n / 2 + 1];
        RealFftPlanner::<f64>::new()
            .plan_fft_forward(n)
            .process(&mut x, &mut spectrum)
            .unwrap();
        for k in 0..=h {
            let scale = if k == 0 {
                1.0 / n as f64
            } else {
                2.0 / n as f64
            };
            let dft = spectrum[k]
                * scale
                * Complex64::from_polar(1.0, -(k as f64) * TAU / (2 * n) as f64);
            let got = fit.coefficients(0)[k];
            assert!((got - dft).norm() < 1e-13, "n = {k}: {got} vs {dft}");
        }
        // And the core's batch `harmonics_per_revolution` of the same samples, which puts
        // sample m at 2πm/N: its a_n times e^{−jnπ/N} for the half-sample offset.
        let resampled = crate::spectral::AzimuthResampled {
            samples_per_rev: n,
            first_revolution: 1,
            values: (n..2 * n).map(|i| q(psi(i))).collect(),
        };
        let batch = crate::spectral::harmonics_per_revolution(&resampled, h).unwrap();
        for k in 0..=h {
            let b = batch[0][k] * Complex64::from_polar(1.0, -(k as f64) * TAU / (2 * n) as f64);
            assert!((fit.coefficients(0)[k] - b).norm() < 1e-13, "n = {k}");
        }
    }

    #[test]
    fn with_the_live_tracker_under_a_ramp_the_amplitudes_stay_within_the_azimuth_error_bound() {
        // ψ = 0.2 + Ω₀t + at²/2 from 6 Hz, a = 0.6 rad/s², 6 s; the 1/rev pulse a sawtooth of ψ
        // (threshold 0.5 V: pulses at ψ = 2π(i + 1/2)). The tracker's azimuth is off by at
        // most aT² (docs of `daq::pulse_azimuth`, T ≤ 1/6 s), so each sample of q by at most
        // D = Σ n|a_n| · aT², and a least-squares coefficient over a revolution of ~150
        // near-uniform samples by at most 2D (the DFT weight 2/N over N samples, times the
        // conditioning of A, ≈ 1). Amplitudes do not depend on where ψ = 0 is.
        use crate::daq::{PulseTracker, PulseTrackerSpec, TrackState};
        let (w0, acc_rad) = (TAU * 6.0, 0.6);
        let psi_true = |t: f64| 0.2 + w0 * t + 0.5 * acc_rad * t * t;
        let mut tracker = PulseTracker::new(PulseTrackerSpec::new(1000.0, 0.5)).unwrap();
        let mut acc = RevolutionHarmonics::new(2, 4).unwrap();
        let t = truth();
        let mut fits = Vec::new();
        for k in 0..6000 {
            let p = psi_true(k as f64 / 1000.0);
            let live = tracker.push((p / TAU).rem_euclid(1.0));
            let q = [q_at(&t[0], p), q_at(&t[1], p)];
            let psi = if live.state == TrackState::NotLocked {
                f64::NAN
            } else {
                live.psi_rad
            };
            if let Some(f) = acc.push(psi, &q) {
                fits.push(f.clone());
            }
        }
        assert!(fits.len() >= 35, "{}", fits.len());
        let at2 = acc_rad / 36.0;
        for (k, a) in t.iter().enumerate() {
            let d: f64 = a
                .iter()
                .enumerate()
                .map(|(n, c)| n as f64 * c.norm())
                .sum::<f64>()
                * at2;
            for f in &fits {
                for (n, want) in a.iter().enumerate() {
                    let got = f.amplitude(k)[n];
                    assert!(
                        (got - want.norm()).abs() <= 2.0 * d,
                        "mode {k} n {n}: {got} vs {}",
                        want.norm()
                    );
                }
            }
        }
    }

    #[test]
    fn a_nan_azimuth_breaks_the_revolution_and_nan_positions_are_skipped() {
        let mut acc = RevolutionHarmonics::new(1, 2).unwrap();
        let mut fits = 0;
        for k in 0..1000 {
            let psi = 0.1 + TAU * 5.0 * k as f64 / 1000.0;
            let psi = if k == 450 { f64::NAN } else { psi };
            let q = if k % 50 == 7 { f64::NAN } else { psi.cos() };
            fits += usize::from(acc.push(psi, &[q]).is_some());
        }
        // Revolutions 0 (partial) and 2 (broken at sample 450, then its rest partial)
        // discarded; 1, 3 and 4 fitted.
        assert_eq!((fits, acc.discarded()), (3, 3));
        assert_eq!(acc.skipped(), 20);
        assert!((acc.last().amplitude(0)[1] - 1.0).abs() < 1e-12);
        assert!(RevolutionHarmonics::new(0, 2).is_err());
        assert!(RevolutionHarmonics::new(1, MAX_HARMONICS + 1).is_err());
    }
}

//! The harmonic estimator (docs/model.md §3.3, the paper's "direct FFT" of Table 1): in periodic
//! steady state, harmonics `n = 0..H` of every sensor over each whole revolution, then
//! - inverse arrangement (K or more sensors): `q_n = D_K(jnΩ)⁺ a_n` (the inverse with K sensors,
//!   least squares with more);
//! - kinematic arrangement (2K or more sensors): `[q_n, q̈_n] = M⁺ a_n`, the positions taken
//!   from the `q` rows (the same pseudo-inverse at every harmonic, since `M` does not depend on
//!   frequency; `q̈_n` is not forced to equal `−n²Ω² q_n`).
//!
//! Harmonics use the crate convention `x(ψ) = Re Σ_n x_n e^{jnψ}` ([`super::PeriodicMotion`]).
//! They are fitted by least squares to the samples of each revolution `ψ ∈ [2πr, 2π(r+1))`
//! (regressors `1, cos ψ, sin ψ, …, cos Hψ, sin Hψ`), which is exact for any sampling when the
//! signal holds harmonics up to `H` only (and equals the DFT when the samples are uniform in `ψ`
//! with an integer number per revolution). The normal equations are accumulated sample by
//! sample and solved (Cholesky, preallocated) when a revolution completes; the first, partial
//! revolution is discarded.
//!
//! Azimuth: from the data (the `azimuth` of each step, wrapped or not — unwrapped here by
//! adding `2π` at every backward jump of more than `π`), or from a given speed,
//! `ψ_k = ψ_0 + Ω k/fs` (only the first sample's azimuth is used).
//!
//! Streaming output: the motion reconstructed from the harmonics of the last complete
//! revolution, evaluated at the current azimuth, `q(ψ) = Re Σ q_n e^{jnψ}`,
//! `q̇ = Re Σ jnΩ q_n e^{jnψ}` — invalid until the first revolution completes.

use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::Serialize;

use super::stream::{
    BadSamplePolicy, Estimator, Guarded, ModalEstimate, SampleGuard, StreamDiagnostics,
};
use super::EstimateError;
use crate::blade::BladeModes;
use crate::sensor::{SensorArray, SensorError};

/// Which sensor model the harmonic estimator inverts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Arrangement {
    /// `q_n = D_K(jnΩ)⁺ a_n` (one or more sensors per mode).
    Inverse,
    /// `[q_n, q̈_n] = M⁺ a_n` (two or more sensors per mode).
    Kinematic,
}

/// Where the azimuth comes from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum AzimuthSource {
    /// The azimuth passed to each step (an azimuth column).
    Measured,
    /// `ψ_k = ψ_0 + Ω k / fs` at the model's rotor speed.
    Speed,
}

/// Specification of a harmonic estimator.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HarmonicEstimatorSpec {
    /// Modes `K`.
    pub modes: usize,
    /// Sensor radii, m.
    pub stations: Vec<f64>,
    /// Sensor model inverted.
    pub arrangement: Arrangement,
    /// Highest harmonic `H`.
    pub harmonics: usize,
    /// Sample rate, Hz: at least `2H + 2` samples per revolution are required.
    pub sample_rate: f64,
    /// Azimuth source.
    pub azimuth: AzimuthSource,
    /// Bad-sample policy.
    pub policy: BadSamplePolicy,
}

impl HarmonicEstimatorSpec {
    /// A specification with measured azimuth and the default policy.
    pub fn new(
        modes: usize,
        stations: Vec<f64>,
        arrangement: Arrangement,
        harmonics: usize,
        sample_rate: f64,
    ) -> Self {
        HarmonicEstimatorSpec {
            modes,
            stations,
            arrangement,
            harmonics,
            sample_rate,
            azimuth: AzimuthSource::Measured,
            policy: BadSamplePolicy::default(),
        }
    }

    /// Design on the (nominal) blade.
    pub fn design(&self, nominal: &BladeModes) -> Result<HarmonicEstimator, EstimateError> {
        let k = self.modes;
        if k == 0 || k > nominal.count() {
            return Err(EstimateError::Field {
                field: "modes",
                value: k.to_string(),
                expected: format!(
                    "must be between 1 and the {} modes of the blade model",
                    nominal.count()
                ),
            });
        }
        let array = SensorArray::new(nominal, &self.stations)?;
        let omega = array.rotor_speed();
        let h = crate::numerics::check_harmonics("harmonics", self.harmonics)?;
        let required = (2 * h + 2) as f64 * omega / std::f64::consts::TAU;
        if !(self.sample_rate >= required) {
            return Err(EstimateError::SampleRateTooLow {
                sample_rate: self.sample_rate,
                required,
                frequency_hz: h as f64 * omega / std::f64::consts::TAU,
                fastest: super::error::fastest_name(false, "", h),
                samples_per_period: (2 * h + 2) as f64 / h.max(1) as f64,
                what: "the harmonic estimator",
            });
        }
        let m = array.sensor_count();
        let solvers: Vec<DMatrix<Complex64>> = match self.arrangement {
            Arrangement::Inverse => {
                if m < k {
                    return Err(SensorError::TooFewSensors {
                        method: "the harmonic estimator (inverse arrangement)",
                        needed: k,
                        modes: k,
                        given: m,
                    }
                    .into());
                }
                (0..=h)
                    .map(|n| {
                        let d =
                            array.polynomial_matrix(Complex64::new(0.0, n as f64 * omega), 0..k);
                        let singular = |cond: f64| EstimateError::SingularAtHarmonic {
                            harmonic: n,
                            stations: array.stations_text(),
                            condition_number: cond,
                        };
                        let svd = crate::numerics::bounded_svd(&d, true, true)
                            .ok_or_else(|| singular(f64::NAN))?;
                        let sv = &svd.singular_values;
                        let cond = sv.max() / sv.min();
                        if !(cond < 1e10) {
                            return Err(singular(cond));
                        }
                        Ok(svd.pseudo_inverse(0.0).expect("U and V computed"))
                    })
                    .collect::<Result<_, _>>()?
            }
            Arrangement::Kinematic => {
                array.check_kinematic(k)?;
                let pinv = array
                    .sensitivity_matrix(k)
                    .svd(true, true)
                    .pseudo_inverse(0.0)
                    .expect("U and V computed");
                let rows = DMatrix::from_fn(k, m, |j, i| Complex64::new(pinv[(2 * j, i)], 0.0));
                vec![rows; h + 1]
            }
        };
        let p = 2 * h + 1;
        let mut solve = Vec::with_capacity((h + 1) * k * m);
        for s in &solvers {
            for j in 0..k {
                for i in 0..m {
                    solve.push(s[(j, i)]);
                }
            }
        }
        Ok(HarmonicEstimator {
            k,
            m,
            h,
            omega,
            source: self.azimuth,
            sample_rate: self.sample_rate,
            arrangement: self.arrangement,
            solve,
            gram: vec![0.0; p * p],
            rhs: vec![0.0; p * m],
            chol: vec![0.0; p * p],
            coef: vec![0.0; p * m],
            phi: vec![0.0; p],
            a_n: vec![Complex64::new(0.0, 0.0); m],
            last: vec![Complex64::new(0.0, 0.0); k * (h + 1)],
            sum: vec![Complex64::new(0.0, 0.0); k * (h + 1)],
            count: 0,
            have: false,
            revolutions: 0,
            rev: i64::MIN,
            complete: false,
            raw_prev: f64::NAN,
            psi: 0.0,
            psi0: 0.0,
            k_since: 0,
            guard: SampleGuard::new(self.policy, m, 0),
        })
    }
}

/// Harmonics found over a record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HarmonicAnalysis {
    /// Complete revolutions used.
    pub revolutions: u64,
    /// `harmonics[j][n]`: mean over the revolutions of `q_{j,n}` (`re`, `im`).
    pub harmonics: Vec<Vec<ComplexValue>>,
}

/// A complex number for reports.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ComplexValue {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl From<Complex64> for ComplexValue {
    fn from(c: Complex64) -> Self {
        ComplexValue { re: c.re, im: c.im }
    }
}

/// A designed harmonic estimator (implements [`Estimator`]).
#[derive(Debug, Clone)]
pub struct HarmonicEstimator {
    k: usize,
    m: usize,
    h: usize,
    omega: f64,
    source: AzimuthSource,
    sample_rate: f64,
    arrangement: Arrangement,
    /// `solve[(n·K + j)·m + i]`: the per-harmonic pseudo-inverse.
    solve: Vec<Complex64>,
    gram: Vec<f64>,
    rhs: Vec<f64>,
    chol: Vec<f64>,
    coef: Vec<f64>,
    phi: Vec<f64>,
    a_n: Vec<Complex64>,
    last: Vec<Complex64>,
    sum: Vec<Complex64>,
    count: usize,
    have: bool,
    revolutions: u64,
    rev: i64,
    complete: bool,
    raw_prev: f64,
    psi: f64,
    psi0: f64,
    k_since: u64,
    guard: SampleGuard,
}

impl HarmonicEstimator {
    /// The arrangement.
    pub fn arrangement(&self) -> Arrangement {
        self.arrangement
    }
    /// Highest harmonic `H`.
    pub fn harmonics(&self) -> usize {
        self.h
    }
    /// `q_{j,n}` of the last complete revolution (`None` before the first).
    pub fn last_harmonic(&self, j: usize, n: usize) -> Option<Complex64> {
        self.have.then(|| self.last[j * (self.h + 1) + n])
    }
    /// Mean of `q_{j,n}` over the complete revolutions since the last reset.
    pub fn mean_harmonic(&self, j: usize, n: usize) -> Option<Complex64> {
        (self.revolutions > 0).then(|| self.sum[j * (self.h + 1) + n] / self.revolutions as f64)
    }
    /// Complete revolutions since the last reset.
    pub fn revolutions(&self) -> u64 {
        self.revolutions
    }
    /// Estimate a record by streaming and return the mean harmonics over its whole revolutions
    /// (continuing from the current state).
    pub fn analyse(&mut self, channels: &[&[f64]], azimuth: &[f64]) -> HarmonicAnalysis {
        super::estimate_batch(self, channels, azimuth);
        HarmonicAnalysis {
            revolutions: self.revolutions,
            harmonics: (0..self.k)
                .map(|j| {
                    (0..=self.h)
                        .map(|n| self.mean_harmonic(j, n).unwrap_or_default().into())
                        .collect()
                })
                .collect(),
        }
    }

    fn clear_revolution(&mut self) {
        self.gram.fill(0.0);
        self.rhs.fill(0.0);
        self.count = 0;
    }

    fn clear(&mut self) {
        self.clear_revolution();
        self.have = false;
        self.revolutions = 0;
        self.sum.fill(Complex64::new(0.0, 0.0));
        self.rev = i64::MIN;
        self.complete = false;
        self.raw_prev = f64::NAN;
        self.k_since = 0;
    }

    /// Solve the normal equations of the finished revolution and update the harmonics.
    fn finish_revolution(&mut self) {
        let p = 2 * self.h + 1;
        let m = self.m;
        // Cholesky of the (symmetric) Gram matrix, lower triangle in `chol`.
        for i in 0..p {
            for j in 0..=i {
                let mut s = self.gram[i * p + j];
                for l in 0..j {
                    s -= self.chol[i * p + l] * self.chol[j * p + l];
                }
                if i == j {
                    if s <= 0.0 {
                        return; // degenerate revolution (too few distinct azimuths): skip it
                    }
                    self.chol[i * p + i] = s.sqrt();
                } else {
                    self.chol[i * p + j] = s / self.chol[j * p + j];
                }
            }
        }
        for c in 0..m {
            for i in 0..p {
                let mut s = self.rhs[i * m + c];
                for l in 0..i {
                    s -= self.chol[i * p + l] * self.coef[l * m + c];
                }
                self.coef[i * m + c] = s / self.chol[i * p + i];
            }
            for i in (0..p).rev() {
                let mut s = self.coef[i * m + c];
                for l in i + 1..p {
                    s -= self.chol[l * p + i] * self.coef[l * m + c];
                }
                self.coef[i * m + c] = s / self.chol[i * p + i];
            }
        }
        let (k, h) = (self.k, self.h);
        for n in 0..=h {
            for i in 0..m {
                self.a_n[i] = if n == 0 {
                    Complex64::new(self.coef[i], 0.0)
                } else {
                    Complex64::new(self.coef[(2 * n - 1) * m + i], -self.coef[2 * n * m + i])
                };
            }
            for j in 0..k {
                let row = &self.solve[(n * k + j) * m..(n * k + j + 1) * m];
                let q: Complex64 = row.iter().zip(&self.a_n).map(|(s, a)| s * a).sum();
                self.last[j * (h + 1) + n] = q;
                self.sum[j * (h + 1) + n] += q;
            }
        }
        self.have = true;
        self.revolutions += 1;
    }

    fn azimuth(&mut self, raw: f64) -> f64 {
        match self.source {
            AzimuthSource::Measured => {
                if self.raw_prev.is_nan() {
                    self.psi = raw;
                } else {
                    let tau = std::f64::consts::TAU;
                    let mut d = (raw - self.raw_prev).rem_euclid(tau);
                    if d > std::f64::consts::PI {
                        d -= tau;
                    }
                    self.psi += d;
                }
                self.raw_prev = raw;
                self.psi
            }
            AzimuthSource::Speed => {
                if self.k_since == 0 {
                    self.psi0 = raw;
                }
                let psi = self.psi0 + self.omega * self.k_since as f64 / self.sample_rate;
                self.k_since += 1;
                psi
            }
        }
    }

    fn accumulate(&mut self, psi: f64) {
        let rev = (psi / std::f64::consts::TAU).floor() as i64;
        if rev != self.rev {
            if self.complete && rev == self.rev + 1 && self.count > 2 * self.h + 1 {
                self.finish_revolution();
            }
            // A revolution counts only when entered at its start (not the first, partial one).
            self.complete = self.rev != i64::MIN && rev == self.rev + 1;
            self.rev = rev;
            self.clear_revolution();
        }
        let p = 2 * self.h + 1;
        let (c1, s1) = (psi.cos(), psi.sin());
        self.phi[0] = 1.0;
        let (mut c, mut s) = (1.0, 0.0);
        for n in 1..=self.h {
            let (cn, sn) = (c * c1 - s * s1, s * c1 + c * s1);
            c = cn;
            s = sn;
            self.phi[2 * n - 1] = c;
            self.phi[2 * n] = s;
        }
        for i in 0..p {
            let pi = self.phi[i];
            for j in 0..=i {
                self.gram[i * p + j] += pi * self.phi[j];
            }
            for (c, a) in self.guard.clean.iter().enumerate() {
                self.rhs[i * self.m + c] += pi * a;
            }
        }
        self.count += 1;
    }
}

impl Estimator for HarmonicEstimator {
    fn modes(&self) -> usize {
        self.k
    }
    fn sensors(&self) -> usize {
        self.m
    }
    #[track_caller]
    fn step(&mut self, accelerations: &[f64], azimuth: f64, out: &mut ModalEstimate) {
        self.guarded_step(accelerations, azimuth, out);
    }
    fn reset(&mut self) {
        self.guarded_reset();
    }
    fn diagnostics(&self) -> &StreamDiagnostics {
        &self.guard.diagnostics
    }
}

impl Guarded for HarmonicEstimator {
    fn guard_mut(&mut self) -> &mut SampleGuard {
        &mut self.guard
    }
    fn advance(&mut self, azimuth: f64, _out: &mut ModalEstimate) {
        let psi = self.azimuth(azimuth);
        self.accumulate(psi);
    }
    fn clear_filter(&mut self) {
        self.clear();
    }
    /// The running fit, extrapolated to the current azimuth, whatever the guard did; zeros
    /// (and invalid) before the first complete revolution, so that an output reused across a
    /// reset shows nothing of the fit before it.
    fn finish(&mut self, out: &mut ModalEstimate, valid: bool) -> bool {
        if !self.have {
            out.position.fill(0.0);
            out.velocity.fill(0.0);
        } else {
            let h = self.h;
            let psi = self.psi_now();
            let e1 = Complex64::new(psi.cos(), psi.sin());
            for j in 0..self.k {
                let (mut q, mut qd) = (0.0, 0.0);
                let mut en = Complex64::new(1.0, 0.0);
                for n in 0..=h {
                    let e = self.last[j * (h + 1) + n] * en;
                    q += e.re;
                    qd += -(n as f64) * self.omega * e.im;
                    en *= e1;
                }
                out.position[j] = q;
                out.velocity[j] = qd;
            }
        }
        valid && self.have
    }
}

impl HarmonicEstimator {
    fn psi_now(&self) -> f64 {
        match self.source {
            AzimuthSource::Measured => self.psi,
            AzimuthSource::Speed => {
                self.psi0 + self.omega * (self.k_since.saturating_sub(1)) as f64 / self.sample_rate
            }
        }
    }
}

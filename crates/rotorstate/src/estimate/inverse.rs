//! The inverse-model filter of Bittanti & Lovera (docs/model.md §3.2): K sensors estimate K modes
//! through a stable approximant of `D_K(s)⁻¹`.
//!
//! **Design.** With `D_K(s) = A2 s² + A0` (`A2 = [R η_j(x_i)]`, `A0 = [R x_i Ω² η_j'(x_i)]`),
//! `det D_K(s) = det(A2) Π_k (s² − λ_k)` where `λ_k` are the eigenvalues of `−A2⁻¹ A0` (the
//! generalised eigenproblem; no polynomial root finding). Each pair of roots `±√λ_k = ±(σ_k + jω_k)`
//! is moved to `−max(σ_k, α) ± jω_k`, giving `d_α(s) = det(A2) Π_k f_k(s)` with
//! `f_k(s) = (s + m_k)² + ω_k²`, `m_k = max(σ_k, α)`, and the filter
//! `F(s, α) = adj D_K(s) / d_α(s)`.
//!
//! **Errors at the harmonics.** Since `adj(D) D = det(D) I`, `F D_K = g(s) I` with the scalar
//! `g = det D_K / d_α`: the approximation error is the same for every mode, and for any K
//! - the complex error is `‖F(jnΩ, α) D_K(jnΩ) − I‖₂ = |g(jnΩ) − 1|`;
//! - the magnitude error, the paper's `ε(α, n) = (|D(jnΩ, α)| − |D(jnΩ, 0)|)/|D(jnΩ, α)|`
//!   written for K = 1, is for any K `ε(α, n) = (|d_α(jnΩ)| − |det D_K(jnΩ)|)/|d_α(jnΩ)| =
//!   1 − |g(jnΩ)|` — for K = 1 exactly the paper's, since there `d_α = D(s, α)`. It ignores the
//!   phase error (it is zero for a reflected off-axis root pair, whose complex error is not).
//!
//! **Design rule.** The largest `α` with `|ε(α, n)| ≤ E` for every `n = 1..H`, by bisection
//! (`|d_α(jω)|` grows with every `m_k`, so the magnitude error is monotone in `α` and the
//! bisection finds the largest `α`; with the complex metric it finds the first crossing).
//!
//! **Realisation** (in the non-dimensional time `ψ = Ωt`, well scaled). For every sensor `i`, a
//! cascade of the K quadratic factors: `f_1 w_1 = a_i/Ω²`, `f_2 w_2 = w_1`, …; the states
//! `(w_m, w_m')` span the polynomials `Π_{l>m} f_l` and `s Π_{l>m} f_l` over `Π f`, so every
//! numerator `adj D_K[j,i]` (degree ≤ 2K − 2) and `s adj D_K[j,i]` (≤ 2K − 1) is an exact linear
//! combination of them (back-substitution from the highest power). 2K² states in all (the
//! McMillan degree), no feedthrough (`sF` is strictly proper), modal velocity for free.
//! Discretised exactly with the first-order hold by default (see [`crate::lti::discretise`]).
//! The discrete response at the harmonics is compared with the continuous one in the report.
//!
//! **Sample-rate rule.** The sample rate must give at least `min_samples_per_period` (default
//! 8) samples per period of the fastest frequency of interest, `max(H Ω, max_k |p_k|)` with `p_k`
//! the filter poles: below that the discrete filter is a poor copy of the analog one (and the
//! highest harmonic is near Nyquist). Fewer is an error.

use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::Serialize;

use super::stream::{
    BadSamplePolicy, Estimator, Guarded, ModalEstimate, SampleGuard, StreamDiagnostics,
};
use super::EstimateError;
use crate::blade::BladeModes;
use crate::lti::{discretise, DiscreteStateSpace, Discretisation, RealPoly, Sos, StateSpace};
use crate::sensor::{condition_number, SensorArray};

/// How `α` is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum AlphaSpec {
    /// A given degree of stability `α`, rad/s.
    Given(f64),
    /// The design rule: the largest `α` whose error stays within `bound` at harmonics `1..H`.
    ErrorBound {
        /// The bound `E`, in `(0, 1)`.
        bound: f64,
        /// Which error the bound applies to.
        metric: ErrorMetric,
    },
}

/// The approximation error a bound applies to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum ErrorMetric {
    /// The paper's `|ε(α, n)| = |1 − |g(jnΩ)||`.
    Magnitude,
    /// `‖F D_K − I‖₂ = |g(jnΩ) − 1|`.
    Complex,
}

impl ErrorMetric {
    /// The name used on the command line and in metadata: `magnitude` or `complex`.
    pub fn name(self) -> &'static str {
        match self {
            ErrorMetric::Magnitude => "magnitude",
            ErrorMetric::Complex => "complex",
        }
    }
}

/// `magnitude` or `complex` ([`ErrorMetric::name`]); anything else is refused with the names
/// ([`crate::config::choice`]).
impl std::str::FromStr for ErrorMetric {
    type Err = crate::config::ConfigError;
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let all = [ErrorMetric::Magnitude, ErrorMetric::Complex];
        crate::config::choice(text, &all.map(|m| (m.name(), m)))
    }
}

/// Specification of an inverse-model filter: plain data, designed by
/// [`InverseFilterSpec::design`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InverseFilterSpec {
    /// Modes to estimate, `K ≥ 1` (the first K modes of the blade).
    pub modes: usize,
    /// Sensor radii `x_i`, m (exactly K).
    pub stations: Vec<f64>,
    /// `α` given or from an error bound.
    pub alpha: AlphaSpec,
    /// Harmonics `1..H` at which errors are reported (and bounded).
    pub harmonics: usize,
    /// Sample rate, Hz.
    pub sample_rate: f64,
    /// Discretisation of the analog filter.
    pub discretisation: Discretisation,
    /// Samples per period of the fastest frequency of interest required (see the module docs).
    pub min_samples_per_period: f64,
    /// Bad-sample policy of the streaming filter.
    pub policy: BadSamplePolicy,
}

impl InverseFilterSpec {
    /// A specification with the defaults: first-order hold, 8 samples per period, default policy.
    pub fn new(
        modes: usize,
        stations: Vec<f64>,
        alpha: AlphaSpec,
        harmonics: usize,
        sample_rate: f64,
    ) -> Self {
        InverseFilterSpec {
            modes,
            stations,
            alpha,
            harmonics,
            sample_rate,
            discretisation: Discretisation::FirstOrderHold,
            min_samples_per_period: 8.0,
            policy: BadSamplePolicy::default(),
        }
    }

    /// Design the filter on the (nominal) blade `nominal`.
    pub fn design(&self, nominal: &BladeModes) -> Result<InverseFilter, EstimateError> {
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
        if self.stations.len() != k {
            return Err(EstimateError::SensorsPerMode {
                modes: k,
                given: self.stations.len(),
            });
        }
        crate::numerics::check_harmonics("harmonics", self.harmonics)?;
        if !(self.sample_rate > 0.0 && self.sample_rate.is_finite()) {
            return Err(EstimateError::Field {
                field: "sample_rate",
                value: format!("{} Hz", self.sample_rate),
                expected: "must be positive and finite".into(),
            });
        }
        let array = SensorArray::new(nominal, &self.stations)?;
        let omega = array.rotor_speed();
        let model = SensorModel::new(&array, k)?;
        let alpha_bar = match self.alpha {
            AlphaSpec::Given(a) => {
                if !(a > 0.0 && a.is_finite()) {
                    return Err(EstimateError::Field {
                        field: "alpha",
                        value: format!("{a} rad/s"),
                        expected: "must be positive and finite".into(),
                    });
                }
                a / omega
            }
            AlphaSpec::ErrorBound { bound, metric } => {
                if !(bound > 0.0 && bound < 1.0) {
                    return Err(EstimateError::Field {
                        field: "error_bound",
                        value: bound.to_string(),
                        expected: "must be in (0, 1)".into(),
                    });
                }
                model.design_alpha(bound, metric, self.harmonics)?
            }
        };
        InverseFilter::build(self, array, model, alpha_bar)
    }
}

/// The continuous sensor model in `ψ` time: `D̄(s̄) = A2 s̄² + A0/Ω²`, its determinant's roots.
#[derive(Debug, Clone)]
pub(crate) struct SensorModel {
    k: usize,
    omega: f64,
    /// `A2` (m).
    a2: DMatrix<f64>,
    /// `A0/Ω²` (m).
    a0: DMatrix<f64>,
    /// `λ̄_k`: `s̄²` at the roots of `det D̄`.
    lambda: Vec<Complex64>,
    /// `σ_k, ω_k ≥ 0`: `√λ̄_k = σ + jω` (principal root), per rev.
    roots: Vec<(f64, f64)>,
    det_a2: f64,
}

impl SensorModel {
    pub(crate) fn new(array: &SensorArray, k: usize) -> Result<Self, EstimateError> {
        let omega = array.rotor_speed();
        let a2 = array.inertial().view((0, 0), (k, k)).into_owned();
        let a0 = array.centrifugal().view((0, 0), (k, k)).into_owned() / (omega * omega);
        let shapes = &a2 / array.radius();
        let cond = condition_number(&shapes);
        if !(cond < 1e10) {
            return Err(EstimateError::SingularShapes {
                stations: array.stations_text(),
                condition_number: cond,
            });
        }
        let inv = a2
            .clone()
            .try_inverse()
            .ok_or(EstimateError::SingularShapes {
                stations: array.stations_text(),
                condition_number: f64::INFINITY,
            })?;
        let m = -(&inv * &a0);
        // Bounded Schur iteration (nalgebra's `complex_eigenvalues` iterates without limit and
        // never returns on a NaN).
        let lambda: Vec<Complex64> = nalgebra::linalg::Schur::try_new(m, f64::EPSILON, 10_000)
            .ok_or(EstimateError::SingularShapes {
                stations: array.stations_text(),
                condition_number: f64::INFINITY,
            })?
            .complex_eigenvalues()
            .iter()
            .copied()
            .collect();
        let roots = lambda
            .iter()
            .map(|l| {
                let r = l.sqrt();
                (r.re.abs(), r.im.abs())
            })
            .collect();
        Ok(SensorModel {
            k,
            omega,
            det_a2: a2.determinant(),
            a2,
            a0,
            lambda,
            roots,
        })
    }

    /// `(m_k, ω_k)` of the moved roots for `ᾱ` (per rev).
    fn factors(&self, alpha_bar: f64) -> Vec<(f64, f64)> {
        self.roots
            .iter()
            .map(|&(s, w)| (s.max(alpha_bar), w))
            .collect()
    }

    /// `g(jn) = det D̄(jn)/d̄_α(jn) = Π (−n² − λ_k)/f_k(jn)` at harmonic `n` (per rev frequency `n`).
    fn g(&self, alpha_bar: f64, n: f64) -> Complex64 {
        let s = Complex64::new(0.0, n);
        self.lambda
            .iter()
            .zip(self.factors(alpha_bar))
            .map(|(l, (m, w))| (s * s - l) / ((s + m) * (s + m) + w * w))
            .product()
    }

    /// `(magnitude error ε (signed, the paper's), complex error)` at harmonic `n`.
    fn errors(&self, alpha_bar: f64, n: usize) -> (f64, f64) {
        let g = self.g(alpha_bar, n as f64);
        (1.0 - g.norm(), (g - 1.0).norm())
    }

    fn worst(&self, alpha_bar: f64, metric: ErrorMetric, harmonics: usize) -> (f64, usize) {
        (1..=harmonics)
            .map(|n| {
                let (e, c) = self.errors(alpha_bar, n);
                (
                    match metric {
                        ErrorMetric::Magnitude => e.abs(),
                        ErrorMetric::Complex => c,
                    },
                    n,
                )
            })
            .fold((f64::NEG_INFINITY, 0), |a, b| if b.0 > a.0 { b } else { a })
    }

    /// The design rule (module docs): largest `ᾱ` (per rev) with the worst error `≤ bound`.
    fn design_alpha(
        &self,
        bound: f64,
        metric: ErrorMetric,
        harmonics: usize,
    ) -> Result<f64, EstimateError> {
        let tiny = 1e-9;
        let (e0, n0) = self.worst(tiny, metric, harmonics);
        if e0.is_nan() || e0 > bound {
            return Err(EstimateError::UnreachableBound {
                bound,
                harmonics,
                metric: metric.name(),
                reachable: if e0.is_nan() { 1.0 } else { e0 },
                harmonic: n0,
            });
        }
        let (mut lo, mut hi) = (tiny, 1e-3);
        while self.worst(hi, metric, harmonics).0 <= bound {
            lo = hi;
            hi *= 2.0;
            if hi > 1e6 {
                return Ok(lo);
            }
        }
        while hi - lo > 1e-13 * hi {
            let mid = 0.5 * (lo + hi);
            if self.worst(mid, metric, harmonics).0 <= bound {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok(lo)
    }

    /// `D̄(s̄)` entries as polynomials in `s̄`.
    fn poly_matrix(&self) -> Vec<Vec<RealPoly>> {
        (0..self.k)
            .map(|i| {
                (0..self.k)
                    .map(|j| RealPoly::new(vec![self.a0[(i, j)], 0.0, self.a2[(i, j)]]))
                    .collect()
            })
            .collect()
    }
}

/// A complex pole or root, rad/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PoleReport {
    /// Real part, rad/s.
    pub re: f64,
    /// Imaginary part, rad/s.
    pub im: f64,
}

/// Errors at one harmonic.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HarmonicError {
    /// Harmonic number `n` (frequency `nΩ`).
    pub harmonic: usize,
    /// The paper's `ε(α, n) = 1 − |g(jnΩ)|` (signed).
    pub magnitude_error: f64,
    /// `‖F(jnΩ, α) D_K(jnΩ) − I‖₂` of the analog filter.
    pub complex_error: f64,
    /// `‖F_d(e^{jnΩT}) D_K(jnΩ) − I‖₂` of the digital filter actually run.
    pub discrete_complex_error: f64,
    /// Discretisation error `‖F_d(e^{jnΩT}) − F(jnΩ)‖₂ / ‖F(jnΩ)‖₂` (positions).
    pub discretisation_error: f64,
}

/// Sections of one channel `sensor → output` of the digital filter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChannelSections {
    /// `"q1"` (position of mode 1) or `"qd1"` (velocity of mode 1, 1/s), …
    pub output: String,
    /// Sensor number (from 1).
    pub sensor: usize,
    /// The cascade (scipy layout rows `[b0, b1, b2, 1, a1, a2]`; input m/s²).
    pub sections: Sos,
}

/// What the design produced (serialisable for the CLI's `design-filter --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InverseFilterReport {
    /// Modes estimated.
    pub modes: usize,
    /// Stations, radius fractions `x/R`.
    pub stations: Vec<f64>,
    /// Rotor speed `Ω`, rad/s.
    pub rotor_speed: f64,
    /// Achieved `α`, rad/s.
    pub alpha: f64,
    /// `α/Ω`, per rev.
    pub alpha_per_rev: f64,
    /// The bound asked for, if any.
    pub error_bound: Option<f64>,
    /// Roots of `det D_K(s)`, rad/s (2K).
    pub det_roots: Vec<PoleReport>,
    /// Filter poles (roots of `d_α`), rad/s (2K).
    pub poles: Vec<PoleReport>,
    /// Errors at harmonics `1..H`.
    pub errors: Vec<HarmonicError>,
    /// Sample rate, Hz.
    pub sample_rate: f64,
    /// Discretisation used.
    pub discretisation: Discretisation,
    /// Condition number of the mode-shape matrix `[η_j(x_i)]`.
    pub condition_number: f64,
    /// The digital filter as second-order sections, one cascade per output and sensor.
    pub sections: Vec<ChannelSections>,
    /// Doubts a reader must see (one sentence each): a magnitude bound met while the complex
    /// error, which includes the phase, stays large ([`phase_warning`]).
    pub warnings: Vec<String>,
}

/// The complex error above which a design by the magnitude metric is doubted: the larger of
/// this and twice the bound (a phase error of about 6° alone gives 0.1).
pub const PHASE_WARNING_ERROR: f64 = 0.1;

/// A warning when the design rule bounded the magnitude error `ε` (which ignores the phase) and
/// the digital filter's complex error `‖F_d D_K − I‖` exceeds `max(2E, 0.1)` at some harmonic
/// (docs/model.md §3.2): the estimate's error there is the complex one. Names the worst
/// harmonic, its complex error and the phase of `g`.
pub fn phase_warning(report: &InverseFilterReport, metric: ErrorMetric) -> Option<String> {
    let bound = report.error_bound?;
    if metric != ErrorMetric::Magnitude {
        return None;
    }
    let worst = (report.errors.iter()).max_by(|a, b| {
        a.discrete_complex_error
            .total_cmp(&b.discrete_complex_error)
    })?;
    let limit = (2.0 * bound).max(PHASE_WARNING_ERROR);
    (worst.discrete_complex_error > limit).then(|| {
        format!(
            "the magnitude error is within {bound} at every harmonic, but the complex error \
             |F D_K − I| (phase included) reaches {:.3} at {}/rev: the estimate is off by that \
             fraction there; bound the complex error (--metric complex) or choose other \
             stations (place)",
            worst.discrete_complex_error, worst.harmonic
        )
    })
}

/// A designed inverse-model filter, ready to stream (implements [`Estimator`]).
#[derive(Debug, Clone)]
pub struct InverseFilter {
    report: InverseFilterReport,
    model: SensorModel,
    alpha_bar: f64,
    continuous: StateSpace,
    discrete: DiscreteStateSpace,
    // Runner: per-sensor blocks of n = 2K states.
    k: usize,
    n: usize,
    /// Per sensor block `i`, row-major `(2n) × (n + 1)`: rows `[C'_i | D'_i]` (outputs) then
    /// `[Φ | g]` (next state), acting on `[x_i, u_i]`.
    w: Vec<f64>,
    x: Vec<f64>,
    z: Vec<f64>,
    y: Vec<f64>,
    guard: SampleGuard,
}

fn matrix_norm(m: &DMatrix<Complex64>) -> f64 {
    crate::numerics::bounded_svd(m, false, false).map_or(f64::NAN, |svd| svd.singular_values.max())
}

impl InverseFilter {
    fn build(
        spec: &InverseFilterSpec,
        array: SensorArray,
        model: SensorModel,
        alpha_bar: f64,
    ) -> Result<Self, EstimateError> {
        let k = model.k;
        let n = 2 * k;
        let omega = model.omega;
        let factors = model.factors(alpha_bar);
        // Sample-rate rule.
        let pole = factors
            .iter()
            .map(|(m, w)| (m * m + w * w).sqrt())
            .fold(0.0, f64::max);
        let fastest = pole.max(spec.harmonics as f64) * omega;
        let required = spec.min_samples_per_period * fastest / std::f64::consts::TAU;
        if spec.sample_rate < required {
            let is_pole = pole >= spec.harmonics as f64;
            return Err(EstimateError::SampleRateTooLow {
                sample_rate: spec.sample_rate,
                required,
                frequency_hz: fastest / std::f64::consts::TAU,
                fastest: super::error::fastest_name(is_pole, "filter", spec.harmonics),
                samples_per_period: spec.min_samples_per_period,
                what: "the inverse-model filter",
            });
        }
        // Cascade block in ψ: states (w_1, w_1', …, w_K, w_K').
        let mut a_blk = DMatrix::zeros(n, n);
        for (m, &(mk, wk)) in factors.iter().enumerate() {
            a_blk[(2 * m, 2 * m + 1)] = 1.0;
            a_blk[(2 * m + 1, 2 * m)] = -(mk * mk + wk * wk);
            a_blk[(2 * m + 1, 2 * m + 1)] = -2.0 * mk;
            if m > 0 {
                a_blk[(2 * m + 1, 2 * (m - 1))] = 1.0;
            }
        }
        let mut b_blk = DMatrix::zeros(n, 1);
        b_blk[(1, 0)] = 1.0 / (omega * omega);
        // Basis polynomials: basis[2m] = Π_{l>m} f_l, basis[2m+1] = s̄ Π_{l>m} f_l.
        let fpoly: Vec<RealPoly> = factors
            .iter()
            .map(|&(mk, wk)| RealPoly::quadratic(2.0 * mk, mk * mk + wk * wk))
            .collect();
        let mut basis = vec![RealPoly::zero(); n];
        let mut prod = RealPoly::constant(1.0);
        for m in (0..k).rev() {
            basis[2 * m] = prod.clone();
            basis[2 * m + 1] = prod.shift();
            prod = prod.mul(&fpoly[m]);
        }
        let decompose = |p: &RealPoly| -> Vec<f64> {
            let mut rest = p.clone();
            let mut coef = vec![0.0; n];
            for d in (0..n).rev() {
                let idx = if d % 2 == 0 {
                    2 * (k - 1 - d / 2)
                } else {
                    2 * (k - 1 - (d - 1) / 2) + 1
                };
                let c = rest.coefficient(d);
                coef[idx] = c;
                rest = rest.add(&basis[idx].scale(-c));
            }
            coef
        };
        let adj = crate::lti::tf_adjugate(&model.poly_matrix());
        // Continuous MIMO model (outputs q_1..q_K, q̇_1..q̇_K in 1/s; time ψ).
        let mut c_full = DMatrix::zeros(n, k * n);
        for j in 0..k {
            for i in 0..k {
                let num = adj[j][i].scale(1.0 / model.det_a2);
                let cpos = decompose(&num);
                let cvel = decompose(&num.shift());
                for s in 0..n {
                    c_full[(j, i * n + s)] = cpos[s];
                    c_full[(k + j, i * n + s)] = cvel[s] * omega;
                }
            }
        }
        let mut a_full = DMatrix::zeros(k * n, k * n);
        let mut b_full = DMatrix::zeros(k * n, k);
        for i in 0..k {
            a_full.view_mut((i * n, i * n), (n, n)).copy_from(&a_blk);
            b_full.view_mut((i * n, i), (n, 1)).copy_from(&b_blk);
        }
        let continuous = StateSpace::new(a_full, b_full, c_full.clone(), DMatrix::zeros(n, k))?;
        // Discretise one block with C = I, in ψ (sample step Ω/fs).
        let h = omega / spec.sample_rate;
        let method = match spec.discretisation {
            Discretisation::Bilinear { prewarp } => Discretisation::Bilinear {
                prewarp: prewarp.map(|w| w / omega),
            },
            other => other,
        };
        let blk = StateSpace::new(a_blk, b_blk, DMatrix::identity(n, n), DMatrix::zeros(n, 1))?;
        let dblk = discretise(&blk, h, method)?;
        let mut a_d = DMatrix::zeros(k * n, k * n);
        let mut b_d = DMatrix::zeros(k * n, k);
        let mut c_d = DMatrix::zeros(n, k * n);
        let mut d_d = DMatrix::zeros(n, k);
        for i in 0..k {
            a_d.view_mut((i * n, i * n), (n, n)).copy_from(&dblk.a);
            b_d.view_mut((i * n, i), (n, 1)).copy_from(&dblk.b);
            let ci = c_full.view((0, i * n), (n, n)).into_owned();
            c_d.view_mut((0, i * n), (n, n)).copy_from(&(&ci * &dblk.c));
            d_d.view_mut((0, i), (n, 1)).copy_from(&(&ci * &dblk.d));
        }
        let discrete = DiscreteStateSpace::new(a_d, b_d, c_d, d_d, 1.0 / spec.sample_rate)?;
        // Runner arrays.
        let flat = |m: &DMatrix<f64>| -> Vec<f64> {
            (0..m.nrows())
                .flat_map(|i| (0..m.ncols()).map(move |j| (i, j)))
                .map(|(i, j)| m[(i, j)])
                .collect()
        };
        let mut w = Vec::with_capacity(k * 2 * n * (n + 1));
        for i in 0..k {
            let ci = flat(&discrete.c.view((0, i * n), (n, n)).into_owned());
            for r in 0..n {
                w.extend_from_slice(&ci[r * n..(r + 1) * n]);
                w.push(discrete.d[(r, i)]);
            }
            let phi = flat(&dblk.a);
            for r in 0..n {
                w.extend_from_slice(&phi[r * n..(r + 1) * n]);
                w.push(dblk.b[(r, 0)]);
            }
        }
        // Poles and sections.
        let poles: Vec<PoleReport> = factors
            .iter()
            .flat_map(|&(m, w)| {
                [
                    PoleReport {
                        re: -m * omega,
                        im: w * omega,
                    },
                    PoleReport {
                        re: -m * omega,
                        im: -w * omega,
                    },
                ]
            })
            .collect();
        // `s = ±√λ_k` of every eigenvalue: a complex λ comes with its conjugate, whose roots
        // are the conjugates of λ's, so the 2K roots are listed once each.
        let det_roots: Vec<PoleReport> = model
            .lambda
            .iter()
            .flat_map(|l| {
                let r = l.sqrt() * omega;
                [r, -r].map(|s| PoleReport { re: s.re, im: s.im })
            })
            .collect();
        let pairs: Vec<(Complex64, Complex64)> = factors
            .iter()
            .map(|&(m, w)| {
                let p = Complex64::new(-m, w) * h;
                (p.exp(), p.conj().exp())
            })
            .collect();
        let mut sections = Vec::new();
        for out in 0..n {
            for i in 0..k {
                let siso = DiscreteStateSpace::new(
                    dblk.a.clone(),
                    dblk.b.clone(),
                    discrete.c.view((out, i * n), (1, n)).into_owned(),
                    DMatrix::from_element(1, 1, discrete.d[(out, i)]),
                    1.0 / spec.sample_rate,
                )?;
                let name = if out < k {
                    format!("q{}", out + 1)
                } else {
                    format!("qd{}", out - k + 1)
                };
                sections.push(ChannelSections {
                    output: name,
                    sensor: i + 1,
                    sections: Sos::from_state_space(&siso, 0, 0, &pairs),
                });
            }
        }
        let default_settle = (5.0
            / (factors.iter().map(|f| f.0).fold(f64::INFINITY, f64::min) * omega)
            * spec.sample_rate)
            .ceil() as usize;
        let mut filter = InverseFilter {
            report: InverseFilterReport {
                modes: k,
                stations: array
                    .stations()
                    .iter()
                    .map(|x| x / array.radius())
                    .collect(),
                rotor_speed: omega,
                alpha: alpha_bar * omega,
                alpha_per_rev: alpha_bar,
                error_bound: match spec.alpha {
                    AlphaSpec::ErrorBound { bound, .. } => Some(bound),
                    AlphaSpec::Given(_) => None,
                },
                det_roots,
                poles,
                errors: Vec::new(),
                sample_rate: spec.sample_rate,
                discretisation: spec.discretisation,
                condition_number: condition_number(&(&model.a2 / array.radius())),
                sections,
                warnings: Vec::new(),
            },
            model,
            alpha_bar,
            continuous,
            discrete,
            k,
            n,
            w,
            x: vec![0.0; k * n],
            z: vec![0.0; n + 1],
            y: vec![0.0; n],
            guard: SampleGuard::new(spec.policy, k, default_settle),
        };
        filter.report.errors = (1..=spec.harmonics)
            .map(|h| filter.harmonic_error(&array, h))
            .collect();
        if let AlphaSpec::ErrorBound { metric, .. } = spec.alpha {
            filter
                .report
                .warnings
                .extend(phase_warning(&filter.report, metric));
        }
        Ok(filter)
    }

    fn harmonic_error(&self, array: &SensorArray, n: usize) -> HarmonicError {
        let (magnitude_error, complex_error) = self.model.errors(self.alpha_bar, n);
        let k = self.k;
        let w = n as f64 * self.model.omega;
        let dk = array.polynomial_matrix(Complex64::new(0.0, w), 0..k);
        let fd = self.discrete_response(w).rows(0, k).into_owned();
        let fc = self.continuous_response(w).rows(0, k).into_owned();
        let eye = DMatrix::<Complex64>::identity(k, k);
        HarmonicError {
            harmonic: n,
            magnitude_error,
            complex_error,
            discrete_complex_error: matrix_norm(&(&fd * &dk - eye)),
            discretisation_error: matrix_norm(&(&fd - &fc)) / matrix_norm(&fc),
        }
    }

    /// The design report.
    pub fn report(&self) -> &InverseFilterReport {
        &self.report
    }
    /// `α`, rad/s.
    pub fn alpha(&self) -> f64 {
        self.report.alpha
    }
    /// The analog filter as a state space in time `ψ = Ωt` (inputs m/s², outputs
    /// `[q_1..q_K, q̇_1..q̇_K]` with `q̇` in 1/s).
    pub fn continuous(&self) -> &StateSpace {
        &self.continuous
    }
    /// The digital filter (sample time `1/fs` in s; same inputs and outputs).
    pub fn discrete(&self) -> &DiscreteStateSpace {
        &self.discrete
    }
    /// Analog response `[F(jω); jω F(jω)]` (2K × K) at `ω` rad/s.
    pub fn continuous_response(&self, omega: f64) -> DMatrix<Complex64> {
        self.continuous
            .frequency_response(Complex64::new(0.0, omega / self.model.omega))
    }
    /// Digital response at `ω` rad/s, `z = e^{jω/fs}`.
    pub fn discrete_response(&self, omega: f64) -> DMatrix<Complex64> {
        self.discrete.frequency_response(omega)
    }
    /// Magnitude and complex approximation errors `(ε(α, n), ‖F D_K − I‖)` at harmonic `n` for
    /// another `α` (rad/s) on the same sensors — to check the design rule.
    pub fn errors_at_alpha(&self, alpha: f64, n: usize) -> (f64, f64) {
        self.model.errors(alpha / self.model.omega, n)
    }
    /// `det D_K(s)` as a polynomial in `s` (rad/s), SI coefficients, computed by cofactors — an
    /// independent check of the eigenvalue roots.
    pub fn det_polynomial(&self) -> RealPoly {
        let w2 = self.model.omega * self.model.omega;
        let k = self.k;
        let m: Vec<Vec<RealPoly>> = (0..k)
            .map(|i| {
                (0..k)
                    .map(|j| {
                        RealPoly::new(vec![self.model.a0[(i, j)] * w2, 0.0, self.model.a2[(i, j)]])
                    })
                    .collect()
            })
            .collect();
        crate::lti::tf_det(&m)
    }
    /// Default settling time after a reset: five times the slowest time constant `1/min m_k`.
    pub fn default_settle_samples(&self) -> usize {
        self.guard_settle()
    }
    fn guard_settle(&self) -> usize {
        let m = self
            .model
            .factors(self.alpha_bar)
            .iter()
            .map(|f| f.0)
            .fold(f64::INFINITY, f64::min);
        (5.0 / (m * self.model.omega) * self.report.sample_rate).ceil() as usize
    }

    #[inline]
    fn run(&mut self, out: &mut ModalEstimate) {
        let (k, n) = (self.k, self.n);
        let cols = n + 1;
        self.y.fill(0.0);
        for i in 0..k {
            let x = &mut self.x[i * n..(i + 1) * n];
            self.z[..n].copy_from_slice(x);
            self.z[n] = self.guard.clean[i];
            let wb = &self.w[i * 2 * n * cols..(i + 1) * 2 * n * cols];
            let (wy, wx) = wb.split_at(n * cols);
            for (y, row) in self.y.iter_mut().zip(wy.chunks_exact(cols)) {
                *y += crate::lti::dot(row, &self.z);
            }
            for (xr, row) in x.iter_mut().zip(wx.chunks_exact(cols)) {
                *xr = crate::lti::dot(row, &self.z);
            }
        }
        out.position.copy_from_slice(&self.y[..k]);
        out.velocity.copy_from_slice(&self.y[k..]);
    }
}

impl Estimator for InverseFilter {
    fn modes(&self) -> usize {
        self.k
    }
    fn sensors(&self) -> usize {
        self.k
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

impl Guarded for InverseFilter {
    fn guard_mut(&mut self) -> &mut SampleGuard {
        &mut self.guard
    }
    fn advance(&mut self, _azimuth: f64, out: &mut ModalEstimate) {
        self.run(out);
    }
    fn clear_filter(&mut self) {
        self.x.fill(0.0);
    }
}

//! One report for every identified model (docs/model.md §6): ARX, Box–Jenkins, OE, ARMAX, PARX
//! and the periodic flap/bending coefficients all come back as an [`IdentReport`] — named
//! parameters with their standard errors where the estimator gives them, fit figures, the
//! poles in Hz (per revolution when the rotor speed is known) with their damping ratios,
//! stability, and the warnings a reader must see before believing the model.

use std::f64::consts::{PI, TAU};

use nalgebra::DMatrix;
use num_complex::Complex64;

use super::fit::{Family, SearchReport};
use super::{ParxFit, PeriodicFit, PolyModel, Validation};

/// One estimated parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Its name (`a1`, `b1_2`, `f1`; PARX `a1[c0]`, `a1[cos1]`, `b1[p3]`; periodic
    /// `mode1.M_k[cos1]`).
    pub name: String,
    /// Its value (the unit of the coefficient it is, docs/model.md §6).
    pub value: f64,
    /// Standard error `√diag(covariance)`, where the estimator gives a covariance (least
    /// squares and prediction error); `None` for the recursive periodic regression.
    pub std_error: Option<f64>,
}

/// A pole of the identified dynamics, with its frequency and damping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pole {
    /// The pole in the z-plane, for the discrete-time models; `None` for the periodic
    /// coefficients (a continuous-time model in azimuth).
    pub z: Option<Complex64>,
    /// The pole in the s-plane, rad/s: `s = ln(z)/Ts` for a discrete pole (the principal
    /// logarithm: frequencies up to Nyquist); `s = Ω s_ψ` for a root `s_ψ` in azimuth.
    pub s: Complex64,
    /// Natural frequency `|s|/2π`, Hz (infinite for a pole at `z = 0`).
    pub frequency_hz: f64,
    /// Natural frequency over the rotor frequency, per rev; `None` without a rotor speed.
    pub per_rev: Option<f64>,
    /// Damping ratio `ζ = −Re(s)/|s|` (negative: growing); `None` for a pole at `s = 0`.
    pub damping_ratio: Option<f64>,
}

impl Pole {
    /// A pole `s` (rad/s) of a continuous-time model, with the rotor speed `omega` (rad/s) when
    /// known.
    pub fn continuous(s: Complex64, omega: Option<f64>) -> Pole {
        let wn = s.norm();
        Pole {
            z: None,
            s,
            frequency_hz: wn / TAU,
            per_rev: omega.map(|w| wn / w),
            damping_ratio: (wn > 0.0).then(|| -s.re / wn),
        }
    }

    /// A pole `z` of a discrete-time model of sample time `ts` (s).
    pub fn discrete(z: Complex64, ts: f64, omega: Option<f64>) -> Pole {
        if z.norm() == 0.0 {
            // A pole at the origin (a pure delay): infinitely fast, not oscillating.
            return Pole {
                z: Some(z),
                s: Complex64::new(f64::NEG_INFINITY, 0.0),
                frequency_hz: f64::INFINITY,
                per_rev: omega.map(|_| f64::INFINITY),
                damping_ratio: Some(1.0),
            };
        }
        Pole {
            z: Some(z),
            ..Pole::continuous(z.ln() / ts, omega)
        }
    }
}

/// The figures of a fit (docs/model.md §6.1). The periodic regression's figures are those of
/// its equation error `q̈/Ω² − φᵀθ` over the record, all modes stacked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitFigures {
    /// Loss `V = (1/N) Σ ε²` (output unit²).
    pub loss: f64,
    /// `FPE = V (1 + d/N)/(1 − d/N)`.
    pub fpe: f64,
    /// `AIC = N ln V + 2d`.
    pub aic: f64,
    /// Samples (regression rows) `N`.
    pub samples: usize,
    /// Free parameters `d`.
    pub parameters: usize,
    /// One-step prediction fit, % (the periodic regression: the fit of `q̈/Ω²` from the
    /// measured states).
    pub fit_one_step_percent: f64,
    /// Simulation fit (inputs only), %; `None` for the periodic regression.
    pub fit_simulation_percent: Option<f64>,
    /// Condition number of the least-squares factor; `None` for the recursive regression.
    pub condition_number: Option<f64>,
}

/// The rotor seen by a periodic model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorFigures {
    /// Mean rotor speed Ω over the record, rad/s.
    pub speed_rad_s: f64,
    /// Revolutions the record spans.
    pub revolutions: f64,
}

/// The fitted model itself, by family.
#[derive(Debug, Clone, PartialEq)]
pub enum FittedModel {
    /// ARX, BJ, OE, ARMAX.
    Poly {
        /// The polynomials.
        model: PolyModel,
        /// The prediction-error search, for BJ, OE, ARMAX.
        search: Option<SearchReport>,
    },
    /// Periodic ARX.
    Parx(ParxFit),
    /// The periodic flap/bending coefficients of one blade.
    Periodic {
        /// The blade (from 1).
        blade: usize,
        /// The coefficients and their time histories.
        fit: PeriodicFit,
    },
}

/// What identification returns for every family (docs/model.md §6).
#[derive(Debug, Clone, PartialEq)]
pub struct IdentReport {
    /// The family fitted.
    pub family: Family,
    /// Output column(s).
    pub outputs: Vec<String>,
    /// Input column(s).
    pub inputs: Vec<String>,
    /// Sample time, s.
    pub sample_time_s: f64,
    /// Parameters in estimator order.
    pub parameters: Vec<Parameter>,
    /// Loss, FPE, AIC, fits.
    pub figures: FitFigures,
    /// Residual tests, poles and zeros of the polynomial models (docs/model.md §6.5).
    pub validation: Option<Validation>,
    /// Poles of the input-to-output dynamics: of `B/(A F)` (every input) for the polynomial
    /// models, of the azimuth-averaged `A` for PARX, of the constant terms of `M_k`, `M_c` for
    /// the periodic coefficients.
    pub poles: Vec<Pole>,
    /// Largest pole magnitude per sample: `|z|` of the polynomial models; `|μ|^(1/N)` of the
    /// largest Floquet multiplier μ over a revolution of `N` samples for PARX; `|μ|` per
    /// revolution for the periodic coefficients. 1 or more: unstable.
    pub largest_pole: f64,
    /// Whether the model is stable (time-invariant models: every pole inside the unit circle;
    /// periodic models: every Floquet multiplier over a revolution).
    pub stable: bool,
    /// Rotor speed and revolutions, for PARX and the periodic coefficients.
    pub rotor: Option<RotorFigures>,
    /// Doubts a reader must see (one sentence each, without a `warning:` prefix).
    pub warnings: Vec<String>,
    /// The model's output simulated from the inputs alone over the record (the same samples
    /// as the output column, in its unit: a removed output mean is added back), for the
    /// polynomial models and PARX; `None` for the periodic coefficients.
    pub simulation: Option<Vec<f64>>,
    /// The means removed before the fit ([`IdentSpec::remove_means`](super::IdentSpec)):
    /// the output's, then each input's, in their units; empty when none were removed.
    pub removed_means: Vec<f64>,
    /// The model.
    pub model: FittedModel,
}

/// Parameters named `names` with values `values` and the standard errors of `covariance`.
pub(crate) fn parameters_with_errors(
    names: &[String],
    values: &[f64],
    covariance: &DMatrix<f64>,
) -> Vec<Parameter> {
    names
        .iter()
        .zip(values)
        .enumerate()
        .map(|(i, (n, &v))| Parameter {
            name: n.clone(),
            value: v,
            std_error: (i < covariance.nrows()).then(|| covariance[(i, i)].sqrt()),
        })
        .collect()
}

/// The values of a polynomial model's parameters in the order of
/// [`super::FitReport::parameter_names`] (`a…, b_i…, c…, d…, f_i…`).
pub(crate) fn poly_values(model: &PolyModel) -> Vec<f64> {
    let mut v: Vec<f64> = model.a[1..].to_vec();
    for b in &model.b {
        v.extend_from_slice(b);
    }
    v.extend_from_slice(&model.c[1..]);
    v.extend_from_slice(&model.d[1..]);
    for f in &model.f {
        v.extend_from_slice(&f[1..]);
    }
    v
}

/// Eigenvalues of a square real matrix.
pub(crate) fn eigenvalues(m: DMatrix<f64>) -> Vec<Complex64> {
    if m.nrows() == 0 {
        return Vec::new();
    }
    m.complex_eigenvalues().iter().copied().collect()
}

/// The companion matrix of `y(t) = −Σ_k a_k y(t−k)`, state `[y(t−1), …, y(t−na)]`.
pub(crate) fn companion(a: &[f64]) -> DMatrix<f64> {
    let n = a.len();
    let mut c = DMatrix::zeros(n, n);
    for (k, &ak) in a.iter().enumerate() {
        c[(0, k)] = -ak;
    }
    for k in 1..n {
        c[(k, k - 1)] = 1.0;
    }
    c
}

/// The state matrix of `x' = A(ψ) x`, `x = [q, q']` (′ = d/dψ), of the periodic coefficients
/// `q'' = −M_k(ψ) q − M_c(ψ) q'` at azimuth `psi` (docs/model.md §6.4).
pub(crate) fn periodic_state_matrix(fit: &PeriodicFit, coupled: bool, psi: f64) -> DMatrix<f64> {
    let m = fit.coefficients.len();
    let mut a = DMatrix::zeros(2 * m, 2 * m);
    for j in 0..m {
        a[(j, m + j)] = 1.0;
        let c = &fit.coefficients[j];
        let modes: Vec<usize> = if coupled { (0..m).collect() } else { vec![j] };
        for (slot, &i) in modes.iter().enumerate() {
            a[(m + j, i)] = -c.stiffness[slot].eval(psi);
            a[(m + j, m + i)] = -c.damping[slot].eval(psi);
        }
    }
    a
}

/// Floquet multipliers over one revolution of `x' = A(ψ) x` (classical Runge–Kutta, `steps`
/// steps over 2π).
pub(crate) fn floquet_multipliers(a: impl Fn(f64) -> DMatrix<f64>, steps: usize) -> Vec<Complex64> {
    let n = a(0.0).nrows();
    let h = TAU / steps as f64;
    let mut phi = DMatrix::<f64>::identity(n, n);
    for k in 0..steps {
        let psi = k as f64 * h;
        let (a0, a1, a2) = (a(psi), a(psi + 0.5 * h), a(psi + h));
        let k1 = &a0 * &phi;
        let k2 = &a1 * (&phi + &k1 * (0.5 * h));
        let k3 = &a1 * (&phi + &k2 * (0.5 * h));
        let k4 = &a2 * (&phi + &k3 * h);
        phi += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    eigenvalues(phi)
}

/// The largest magnitude of a set of roots (0 for none).
pub(crate) fn largest(roots: &[Complex64]) -> f64 {
    roots.iter().map(|r| r.norm()).fold(0.0, f64::max)
}

/// Samples per revolution at rotor speed `omega` (rad/s) and sample time `ts` (s), at least 1.
pub(crate) fn samples_per_revolution(omega: f64, ts: f64) -> usize {
    ((2.0 * PI / (omega * ts)).round() as usize).max(1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn a_discrete_pole_maps_to_the_analytic_frequency_and_damping() {
        // A continuous pole pair of 2 Hz natural frequency and ζ = 0.05 sampled at 100 Hz:
        // z = exp(s Ts), and back.
        let (wn, zeta, ts) = (TAU * 2.0, 0.05, 0.01);
        let s = Complex64::new(-zeta * wn, wn * (1.0f64 - zeta * zeta).sqrt());
        let p = Pole::discrete((s * ts).exp(), ts, Some(TAU * 0.5));
        assert_relative_eq!(p.frequency_hz, 2.0, epsilon = 1e-12);
        assert_relative_eq!(p.damping_ratio.unwrap(), zeta, epsilon = 1e-12);
        assert_relative_eq!(p.per_rev.unwrap(), 4.0, epsilon = 1e-12);
    }

    #[test]
    fn floquet_multipliers_of_a_constant_system_are_its_exponentials() {
        // x' = −0.1 x over 2π: μ = exp(−0.2π).
        let mu = floquet_multipliers(|_| DMatrix::from_element(1, 1, -0.1), 200);
        assert_relative_eq!(mu[0].re, (-0.2 * PI).exp(), epsilon = 1e-10);
    }
}

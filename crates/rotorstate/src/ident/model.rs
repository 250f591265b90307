//! The general single-output polynomial model and its fit report (docs/model.md §6.1–6.2).

use super::IdentError;
use crate::lti::{filter, filter_continue, poly_eval_backward, poly_mul, poly_roots};
use nalgebra::DMatrix;
use num_complex::Complex64;
use std::f64::consts::PI;

/// `A(q) y(t) = Σ_i [B_i(q)/F_i(q)] u_i(t) + [C(q)/D(q)] e(t)` with polynomials in `q⁻¹`:
/// `A = 1 + a_1 q⁻¹ + …`, `B_i = q^{−nk_i}(b_{i,1} + b_{i,2} q⁻¹ + …)`, `C, D, F_i` monic.
/// ARX has `C = D = F = 1`, ARMAX `D = F = 1`, OE `A = C = D = 1`, Box–Jenkins `A = 1`.
///
/// Two uses, never to be confused:
/// - **prediction** ([`PolyModel::predict`]) uses past *measured outputs*: the k-step-ahead
///   predictor `ŷ(t|t−k)`; its one-step version is what the estimators minimise.
/// - **simulation** ([`PolyModel::simulate`]) uses the inputs only, `y_s = Σ B_i/(A F_i) u_i`,
///   the `k → ∞` limit of prediction.
///
/// All filters start from rest (zero initial conditions).
#[derive(Debug, Clone, PartialEq)]
pub struct PolyModel {
    /// `[1, a_1, …, a_na]`.
    pub a: Vec<f64>,
    /// Per input, `[b_1, …, b_nb]` (the coefficients of `q^{−nk}, …, q^{−nk−nb+1}`).
    pub b: Vec<Vec<f64>>,
    /// Per input, the delay `nk_i` in samples.
    pub nk: Vec<usize>,
    /// `[1, c_1, …, c_nc]`.
    pub c: Vec<f64>,
    /// `[1, d_1, …, d_nd]`.
    pub d: Vec<f64>,
    /// Per input, `[1, f_1, …, f_nf]`.
    pub f: Vec<Vec<f64>>,
    /// Sample time in s.
    pub ts: f64,
}

impl PolyModel {
    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.b.len()
    }

    /// Number of free parameters `d = na + Σnb + nc + nd + Σnf`.
    pub fn n_params(&self) -> usize {
        (self.a.len() - 1)
            + self.b.iter().map(Vec::len).sum::<usize>()
            + (self.c.len() - 1)
            + (self.d.len() - 1)
            + self.f.iter().map(|f| f.len() - 1).sum::<usize>()
    }

    /// `B_i` as a full polynomial in `q⁻¹`, `[0; nk_i] ++ b_i`.
    pub fn b_full(&self, i: usize) -> Vec<f64> {
        let mut p = vec![0.0; self.nk[i]];
        p.extend_from_slice(&self.b[i]);
        if p.is_empty() {
            p.push(0.0);
        }
        p
    }

    fn check_inputs(&self, u: &[&[f64]], n: usize) -> Result<(), IdentError> {
        if u.len() != self.n_inputs() {
            return Err(IdentError::Channels {
                what: "inputs".into(),
                got: u.len(),
                expected: self.n_inputs().to_string(),
            });
        }
        for (i, ui) in u.iter().enumerate() {
            if ui.len() != n {
                return Err(IdentError::LengthMismatch {
                    channel: format!("u{}", i + 1),
                    len: ui.len(),
                    expected: n,
                });
            }
        }
        Ok(())
    }

    /// Noise-free simulated output `y_s(t) = Σ_i B_i/(A F_i) u_i(t)` from rest.
    ///
    /// # Errors
    /// [`IdentError::Channels`] or [`IdentError::LengthMismatch`] for the wrong inputs.
    pub fn simulate(&self, u: &[&[f64]]) -> Result<Vec<f64>, IdentError> {
        let n = u.first().map_or(0, |x| x.len());
        self.check_inputs(u, n)?;
        let mut y = vec![0.0; n];
        for (i, ui) in u.iter().enumerate() {
            let den = poly_mul(&self.a, &self.f[i]);
            let yi = filter(&self.b_full(i), &den, ui)?;
            y.iter_mut().zip(&yi).for_each(|(a, b)| *a += b);
        }
        Ok(y)
    }

    /// The simulation fit `fit_percent(y, simulate(u), from)` computed piece by piece, without
    /// storing the simulated output (each input's filter carries its state from one piece to
    /// the next): the same figure, to the last bit, in a few kilobytes of memory.
    ///
    /// # Errors
    /// As [`PolyModel::simulate`], and [`IdentError::LengthMismatch`] when `y` and `u` differ.
    pub fn simulation_fit_percent(
        &self,
        y: &[f64],
        u: &[&[f64]],
        from: usize,
    ) -> Result<f64, IdentError> {
        const PIECE: usize = 4096;
        self.check_inputs(u, y.len())?;
        let nums: Vec<Vec<f64>> = (0..u.len()).map(|i| self.b_full(i)).collect();
        let dens: Vec<Vec<f64>> = (0..u.len())
            .map(|i| poly_mul(&self.a, &self.f[i]))
            .collect();
        let mut states: Vec<Vec<f64>> = nums
            .iter()
            .zip(&dens)
            .map(|(b, a)| vec![0.0; b.len().max(a.len())])
            .collect();
        let from = from.min(y.len());
        let (mut simulated, mut part) = (vec![0.0; PIECE], vec![0.0; PIECE]);
        let mut num = 0.0;
        for start in (0..y.len()).step_by(PIECE) {
            let end = (start + PIECE).min(y.len());
            let (sim, part) = (&mut simulated[..end - start], &mut part[..end - start]);
            sim.fill(0.0);
            for (i, ui) in u.iter().enumerate() {
                filter_continue(&nums[i], &dens[i], &ui[start..end], part, &mut states[i])?;
                sim.iter_mut().zip(part.iter()).for_each(|(a, b)| *a += b);
            }
            let first = start.max(from).min(end);
            // one running sum in sample order, as `fit_percent` adds them
            for (a, b) in y[first..end].iter().zip(&sim[first - start..]) {
                num += (a - b).powi(2);
            }
        }
        Ok(percent_of_deviation(num, &y[from..]))
    }

    /// One-step prediction errors `ε(t) = (D/C)(A y − Σ_i (B_i/F_i) u_i)` from rest.
    ///
    /// # Errors
    /// As [`PolyModel::simulate`].
    pub fn residuals(&self, y: &[f64], u: &[&[f64]]) -> Result<Vec<f64>, IdentError> {
        self.check_inputs(u, y.len())?;
        let mut v = filter(&self.a, &[1.0], y)?;
        for (i, ui) in u.iter().enumerate() {
            let w = filter(&self.b_full(i), &self.f[i], ui)?;
            v.iter_mut().zip(&w).for_each(|(a, b)| *a -= b);
        }
        Ok(filter(&self.d, &self.c, &v)?)
    }

    /// First `k` impulse-response coefficients `h_0 = 1, h_1, …` of the noise model
    /// `H = C/(A D)`.
    pub fn noise_impulse(&self, k: usize) -> Result<Vec<f64>, IdentError> {
        let mut imp = vec![0.0; k];
        if k > 0 {
            imp[0] = 1.0;
        }
        Ok(filter(&self.c, &poly_mul(&self.a, &self.d), &imp)?)
    }

    /// k-step-ahead prediction `ŷ(t|t−k)` (`k ≥ 1`) using outputs up to `t − k` and inputs up
    /// to `t`: `ŷ_k = y − H̄_k ε`, where `ε` are the one-step errors and
    /// `H̄_k = Σ_{i<k} h_i q⁻ⁱ` truncates the noise model's impulse response. `k = 1` is the
    /// one-step predictor `y − ε`; `k → ∞` tends to [`PolyModel::simulate`].
    ///
    /// # Errors
    /// [`IdentError::Field`] for `k = 0`, else as [`PolyModel::simulate`].
    pub fn predict(&self, y: &[f64], u: &[&[f64]], k: usize) -> Result<Vec<f64>, IdentError> {
        if k == 0 {
            return Err(IdentError::Field {
                field: "horizon".into(),
                value: "0".into(),
                expected: "must be at least 1 sample".into(),
            });
        }
        let eps = self.residuals(y, u)?;
        let hk = self.noise_impulse(k)?;
        let e_k = filter(&hk, &[1.0], &eps)?;
        Ok(y.iter().zip(&e_k).map(|(a, b)| a - b).collect())
    }

    /// Poles of the path from input `i`: roots of `A·F_i` in `z`.
    ///
    /// # Errors
    /// [`IdentError::Lti`] if the root finder fails.
    pub fn poles(&self, i: usize) -> Result<Vec<Complex64>, IdentError> {
        Ok(poly_roots(&poly_mul(&self.a, &self.f[i]))?)
    }

    /// Zeros of the path from input `i`: roots in `z` of `b_{i,1} z^{nb−1} + … + b_{i,nb}`
    /// (the delay's zeros at the origin are not listed).
    ///
    /// # Errors
    /// [`IdentError::Lti`] if the root finder fails.
    pub fn zeros(&self, i: usize) -> Result<Vec<Complex64>, IdentError> {
        let b = &self.b[i];
        let start = b.iter().position(|&v| v != 0.0).unwrap_or(b.len());
        if start + 1 >= b.len() {
            return Ok(Vec::new());
        }
        Ok(poly_roots(&b[start..])?)
    }

    /// Poles of the noise model `C/(A D)`: roots of `A·D`.
    ///
    /// # Errors
    /// [`IdentError::Lti`].
    pub fn noise_poles(&self) -> Result<Vec<Complex64>, IdentError> {
        Ok(poly_roots(&poly_mul(&self.a, &self.d))?)
    }

    /// Zeros of the noise model: roots of `C`.
    ///
    /// # Errors
    /// [`IdentError::Lti`].
    pub fn noise_zeros(&self) -> Result<Vec<Complex64>, IdentError> {
        Ok(poly_roots(&self.c)?)
    }

    /// Frequency response of input `i`'s path, `G_i(e^{jωT}) = B_i/(A F_i)` at `q⁻¹ = e^{−jωT}`,
    /// `ω = 2πf`, for frequencies `f` in Hz (compare with a spectral H1 estimate).
    pub fn frequency_response(&self, i: usize, freqs_hz: &[f64]) -> Vec<Complex64> {
        let bf = self.b_full(i);
        let den = poly_mul(&self.a, &self.f[i]);
        freqs_hz
            .iter()
            .map(|&f| {
                let w = Complex64::from_polar(1.0, -2.0 * PI * f * self.ts);
                poly_eval_backward(&bf, w) / poly_eval_backward(&den, w)
            })
            .collect()
    }
}

/// What every estimated model reports (docs/model.md §6.1).
#[derive(Debug, Clone, PartialEq)]
pub struct FitReport {
    /// Loss `V = (1/N) Σ ε²` over the `N` samples used (output unit²).
    pub loss: f64,
    /// Akaike's final prediction error `FPE = V (1 + d/N)/(1 − d/N)`.
    pub fpe: f64,
    /// Akaike's information criterion `AIC = N ln V + 2d`.
    pub aic: f64,
    /// Samples (regression rows) used, `N`.
    pub n_samples: usize,
    /// Free parameters, `d`.
    pub n_params: usize,
    /// Parameter covariance `V (JᵀJ)⁻¹` (for ARX `J = Φ`), in the order of
    /// [`FitReport::parameter_names`].
    pub covariance: DMatrix<f64>,
    /// Parameter names (`a1`, `b1_1`, `c1`, `d1`, `f1_1`, …) in parameter order.
    pub parameter_names: Vec<String>,
    /// One-step prediction fit `100(1 − ‖y − ŷ(t|t−1)‖/‖y − ȳ‖)` in %.
    pub fit_one_step_percent: f64,
    /// Simulation fit `100(1 − ‖y − y_s‖/‖y − ȳ‖)` in %, same samples (`None` from a
    /// streaming accumulation, which does not keep the record).
    pub fit_simulation_percent: Option<f64>,
    /// Condition number of the column-scaled R factor of the (final) regression.
    pub condition_number: f64,
}

impl FitReport {
    /// Standard deviations `√diag(covariance)`.
    pub fn std_errors(&self) -> Vec<f64> {
        (0..self.n_params)
            .map(|i| self.covariance[(i, i)].sqrt())
            .collect()
    }
}

/// `FPE = V (1 + d/N)/(1 − d/N)`.
pub(crate) fn fpe(loss: f64, d: usize, n: usize) -> f64 {
    let r = d as f64 / n as f64;
    loss * (1.0 + r) / (1.0 - r)
}

/// `AIC = N ln V + 2d`.
pub(crate) fn aic(loss: f64, d: usize, n: usize) -> f64 {
    n as f64 * loss.ln() + 2.0 * d as f64
}

/// `100(1 − ‖y − ŷ‖/‖y − ȳ‖)` over `y[from..]`.
pub fn fit_percent(y: &[f64], yhat: &[f64], from: usize) -> f64 {
    let y = &y[from.min(y.len())..];
    let yhat = &yhat[from.min(yhat.len())..];
    let num: f64 = y.iter().zip(yhat).map(|(a, b)| (a - b).powi(2)).sum();
    percent_of_deviation(num, y)
}

/// `100(1 − √(num / ‖y − ȳ‖²))`: the fit of an error of sum of squares `num` on `y`.
fn percent_of_deviation(num: f64, y: &[f64]) -> f64 {
    let mean = y.iter().sum::<f64>() / y.len().max(1) as f64;
    let den: f64 = y.iter().map(|a| (a - mean).powi(2)).sum();
    100.0 * (1.0 - (num / den).sqrt())
}

/// Names of the parameters of a model structure, in estimator order
/// `a…, b_i…, c…, d…, f_i…`.
pub(crate) fn parameter_names(
    na: usize,
    nb: &[usize],
    nc: usize,
    nd: usize,
    nf: &[usize],
) -> Vec<String> {
    let mut v: Vec<String> = (1..=na).map(|k| format!("a{k}")).collect();
    let multi = nb.len() > 1;
    let tag = |i: usize| {
        if multi {
            format!("_{}", i + 1)
        } else {
            String::new()
        }
    };
    for (i, &n) in nb.iter().enumerate() {
        v.extend((1..=n).map(|k| format!("b{k}{}", tag(i))));
    }
    v.extend((1..=nc).map(|k| format!("c{k}")));
    v.extend((1..=nd).map(|k| format!("d{k}")));
    for (i, &n) in nf.iter().enumerate() {
        v.extend((1..=n).map(|k| format!("f{k}{}", tag(i))));
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The piecewise simulation fit is the whole simulation's fit to the last bit, for two
    /// inputs with different delays and denominators and a length that is not a whole number
    /// of pieces (the figure `identify` reports must not depend on how it was computed).
    #[test]
    fn simulation_fit_percent_is_fit_percent_of_simulate() {
        let model = PolyModel {
            a: vec![1.0, -1.2, 0.5],
            b: vec![vec![0.3, 0.1], vec![-0.2]],
            nk: vec![1, 3],
            c: vec![1.0],
            d: vec![1.0],
            f: vec![vec![1.0], vec![1.0, -0.4]],
            ts: 0.01,
        };
        let n = 3 * 4096 + 517;
        let u1: Vec<f64> = (0..n).map(|k| ((k * 7919) % 23) as f64 - 11.0).collect();
        let u2: Vec<f64> = (0..n).map(|k| (0.013 * k as f64).sin()).collect();
        let u = [u1.as_slice(), u2.as_slice()];
        let ys = model.simulate(&u).unwrap();
        let y: Vec<f64> = ys
            .iter()
            .enumerate()
            .map(|(k, v)| v + 0.3 * (((k * 104729) % 17) as f64 - 8.0))
            .collect();
        for from in [0, 3, 5000] {
            let whole = fit_percent(&y, &ys, from);
            let pieces = model.simulation_fit_percent(&y, &u, from).unwrap();
            assert_eq!(whole.to_bits(), pieces.to_bits(), "from {from}");
        }
        assert!(model.simulation_fit_percent(&y[..10], &u, 0).is_err());
    }
}

//! Periodic ARX (docs/model.md §6.3): ARX whose coefficients are periodic in azimuth, either one set
//! per phase of an integer number `P` of samples per revolution, or each coefficient a Fourier
//! series in `ψ`. Both by streaming QR least squares; FPE for order and harmonic-count
//! selection; resampling to whole samples per revolution from the azimuth.
//!
//! `y(t) = −Σ_k a_k(ψ_t) y(t−k) + Σ_i Σ_k b_{i,k}(ψ_t) u_i(t−nk_i−k+1) + e(t)`.

use super::arx::ArxOrders;
use super::model::{aic, fpe};
use super::qr::{QrAccumulator, CONDITION_LIMIT};
use super::{IdentError, IoData};
use crate::spectral::resample_uniform_azimuth;
use nalgebra::DMatrix;
use std::f64::consts::PI;

/// How the coefficients depend on azimuth.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParxForm {
    /// One coefficient set per phase `p = t mod P` (`P` samples per revolution, sample `t = 0`
    /// at phase 0). `d = P (na + Σnb)` parameters.
    PerPhase {
        /// Samples per revolution `P`.
        period: usize,
    },
    /// Each coefficient `c(ψ) = c_0 + Σ_{h=1..H} (c_hc cos hψ + c_hs sin hψ)`, using the
    /// azimuth of every sample. `d = (2H + 1)(na + Σnb)` parameters.
    Fourier {
        /// Harmonics `H`.
        harmonics: usize,
    },
}

/// An estimated periodic ARX model.
#[derive(Debug, Clone, PartialEq)]
pub struct ParxFit {
    /// Orders.
    pub orders: ArxOrders,
    /// Form.
    pub form: ParxForm,
    /// Coefficients `[a_1, …, a_na, b_{1,1}, …]` per phase (`PerPhase`: `P` rows) or per
    /// Fourier term (`Fourier`: rows `c_0, c_1c, c_1s, …, c_Hs`).
    pub coefficients: Vec<Vec<f64>>,
    /// Sample time in s.
    pub ts: f64,
    /// Loss `V = (1/N)Σε²` over all rows of all phases.
    pub loss: f64,
    /// `FPE = V (1 + d/N)/(1 − d/N)`.
    pub fpe: f64,
    /// `AIC = N ln V + 2d`.
    pub aic: f64,
    /// Regression rows `N`.
    pub n_samples: usize,
    /// Parameters `d`.
    pub n_params: usize,
    /// Parameter covariance `V (ΦᵀΦ)⁻¹` (block diagonal for `PerPhase`), parameters ordered
    /// row by row of [`ParxFit::coefficients`].
    pub covariance: DMatrix<f64>,
    /// Largest condition number of the (per-phase) R factors.
    pub condition_number: f64,
}

fn basis(h: usize, psi: f64, out: &mut [f64]) {
    out[0] = 1.0;
    for k in 1..=h {
        let (s, c) = (k as f64 * psi).sin_cos();
        out[2 * k - 1] = c;
        out[2 * k] = s;
    }
}

fn arx_row(o: &ArxOrders, y: &[f64], u: &[&[f64]], t: usize, row: &mut [f64]) {
    let mut j = 0;
    for k in 1..=o.na {
        row[j] = -y[t - k];
        j += 1;
    }
    for (i, ui) in u.iter().enumerate() {
        for k in 0..o.nb[i] {
            row[j] = ui[t - o.nk[i] - k];
            j += 1;
        }
    }
}

impl ParxFit {
    /// Coefficients `[a_1, …, b_{1,1}, …]` in force at sample `t` of azimuth `psi` (rad).
    pub fn coefficients_at(&self, t: usize, psi: f64) -> Vec<f64> {
        match self.form {
            ParxForm::PerPhase { period } => self.coefficients[t % period].clone(),
            ParxForm::Fourier { harmonics } => {
                let mut b = vec![0.0; 2 * harmonics + 1];
                basis(harmonics, psi, &mut b);
                let d = self.coefficients[0].len();
                (0..d)
                    .map(|j| {
                        b.iter()
                            .zip(&self.coefficients)
                            .map(|(bk, c)| bk * c[j])
                            .sum()
                    })
                    .collect()
            }
        }
    }

    /// One-step prediction `ŷ(t|t−1)` for `t ≥ max_lag` (earlier samples are returned as
    /// measured). `psi` is the azimuth of each sample (unused for `PerPhase`).
    pub fn predict(&self, y: &[f64], u: &[&[f64]], psi: &[f64]) -> Vec<f64> {
        let lag = self.orders.max_lag();
        let mut row = vec![0.0; self.orders.n_params()];
        (0..y.len())
            .map(|t| {
                if t < lag {
                    return y[t];
                }
                arx_row(&self.orders, y, u, t, &mut row);
                let c = self.coefficients_at(t, psi.get(t).copied().unwrap_or(0.0));
                row.iter().zip(&c).map(|(a, b)| a * b).sum()
            })
            .collect()
    }

    /// Noise-free simulation from rest, using only the inputs.
    pub fn simulate(&self, u: &[&[f64]], psi: &[f64]) -> Vec<f64> {
        let n = u.first().map_or(psi.len(), |x| x.len());
        let lag = self.orders.max_lag();
        let mut ys = vec![0.0; n];
        let mut row = vec![0.0; self.orders.n_params()];
        for t in lag..n {
            arx_row(&self.orders, &ys, u, t, &mut row);
            let c = self.coefficients_at(t, psi.get(t).copied().unwrap_or(0.0));
            ys[t] = row.iter().zip(&c).map(|(a, b)| a * b).sum();
        }
        ys
    }
}

/// Largest period `P` of the per-phase form, samples per revolution: one coefficient set per
/// phase, so `P` sets of QR accumulators.
pub const MAX_PARX_PERIOD: usize = 100_000;

/// Estimate a periodic ARX model. `psi` (rad) is the azimuth of every sample, needed for
/// [`ParxForm::Fourier`] (for `PerPhase` pass an empty slice or any values).
///
/// # Errors
/// As [`super::arx`], plus [`IdentError::LengthMismatch`] for `psi`, [`IdentError::Field`] for
/// `P = 0` or `H > 50`, [`IdentError::TooFewSamples`] per phase.
pub fn parx(
    data: &IoData,
    psi: &[f64],
    orders: &ArxOrders,
    form: ParxForm,
) -> Result<ParxFit, IdentError> {
    data.require_single_output()?;
    orders.check(data.n_inputs(), Some(data.len()))?;
    data.require_nonconstant_inputs()?;
    let n = data.len();
    let lag = orders.max_lag();
    let d0 = orders.n_params();
    let y = data.y(0);
    let u = data.inputs();
    let mut row = vec![0.0; d0];
    match form {
        ParxForm::PerPhase { period } => {
            if period == 0 || period > MAX_PARX_PERIOD {
                return Err(IdentError::Field {
                    field: "per-phase period".into(),
                    value: period.to_string(),
                    expected: format!(
                        "must be between 1 and {MAX_PARX_PERIOD} samples per revolution"
                    ),
                });
            }
            let mut accs = vec![QrAccumulator::new(d0); period];
            let mut full = vec![0.0; d0 + 1];
            for t in lag..n {
                arx_row(orders, y, &u, t, &mut row);
                full[..d0].copy_from_slice(&row);
                full[d0] = y[t];
                accs[t % period].add_row(&mut full);
            }
            let sols = accs
                .iter()
                .map(|a| a.solve(CONDITION_LIMIT))
                .collect::<Result<Vec<_>, _>>()?;
            let rows: usize = sols.iter().map(|s| s.rows).sum();
            let rss: f64 = sols.iter().map(|s| s.rss).sum();
            let d = d0 * period;
            let loss = rss / rows as f64;
            let mut cov = DMatrix::zeros(d, d);
            for (p, s) in sols.iter().enumerate() {
                cov.view_mut((p * d0, p * d0), (d0, d0))
                    .copy_from(&(&s.inv_gram * loss));
            }
            Ok(ParxFit {
                orders: orders.clone(),
                form,
                coefficients: sols.iter().map(|s| s.theta.clone()).collect(),
                ts: data.ts(),
                loss,
                fpe: fpe(loss, d, rows),
                aic: aic(loss, d, rows),
                n_samples: rows,
                n_params: d,
                covariance: cov,
                condition_number: sols.iter().map(|s| s.condition).fold(0.0, f64::max),
            })
        }
        ParxForm::Fourier { harmonics } => {
            if harmonics > 50 {
                return Err(IdentError::Field {
                    field: "harmonics".into(),
                    value: harmonics.to_string(),
                    expected: "is absurd: must be at most 50".into(),
                });
            }
            if psi.len() != n {
                return Err(IdentError::LengthMismatch {
                    channel: "psi".into(),
                    len: psi.len(),
                    expected: n,
                });
            }
            if let Some(index) = psi.iter().position(|v| !v.is_finite()) {
                return Err(IdentError::NotFinite {
                    channel: "psi".into(),
                    index,
                    value: psi[index],
                });
            }
            let nb = 2 * harmonics + 1;
            let d = d0 * nb;
            if n - lag <= d {
                return Err(IdentError::TooFewSamples {
                    rows: n - lag,
                    params: d,
                });
            }
            let mut acc = QrAccumulator::new(d);
            let mut full = vec![0.0; d + 1];
            let mut b = vec![0.0; nb];
            for t in lag..n {
                arx_row(orders, y, &u, t, &mut row);
                basis(harmonics, psi[t], &mut b);
                // parameter order: for each Fourier term k, all ARX coefficients
                for k in 0..nb {
                    for j in 0..d0 {
                        full[k * d0 + j] = b[k] * row[j];
                    }
                }
                full[d] = y[t];
                acc.add_row(&mut full);
            }
            let s = acc.solve(CONDITION_LIMIT)?;
            let loss = s.rss / s.rows as f64;
            Ok(ParxFit {
                orders: orders.clone(),
                form,
                coefficients: s.theta.chunks(d0).map(|c| c.to_vec()).collect(),
                ts: data.ts(),
                loss,
                fpe: fpe(loss, d, s.rows),
                aic: aic(loss, d, s.rows),
                n_samples: s.rows,
                n_params: d,
                covariance: s.inv_gram * loss,
                condition_number: s.condition,
            })
        }
    }
}

/// One row of a PARX structure search.
#[derive(Debug, Clone, PartialEq)]
pub struct ParxOrderRow {
    /// Order of `A`.
    pub na: usize,
    /// Order of `B`.
    pub nb: usize,
    /// Delay.
    pub nk: usize,
    /// Harmonics `H`.
    pub harmonics: usize,
    /// Parameters.
    pub n_params: usize,
    /// Loss.
    pub loss: f64,
    /// FPE.
    pub fpe: f64,
}

/// Fourier-form PARX over a grid of `(na, nb, H)` at delay `nk` (SISO), for selection by FPE;
/// structures with too few rows are skipped.
///
/// # Errors
/// As [`parx`].
pub fn parx_order_search(
    data: &IoData,
    psi: &[f64],
    na: std::ops::RangeInclusive<usize>,
    nb: std::ops::RangeInclusive<usize>,
    nk: usize,
    harmonics: std::ops::RangeInclusive<usize>,
) -> Result<Vec<ParxOrderRow>, IdentError> {
    let mut out = Vec::new();
    for a in na {
        for b in nb.clone() {
            for h in harmonics.clone() {
                let o = ArxOrders::siso(a, b, nk);
                match parx(data, psi, &o, ParxForm::Fourier { harmonics: h }) {
                    Ok(f) => out.push(ParxOrderRow {
                        na: a,
                        nb: b,
                        nk,
                        harmonics: h,
                        n_params: f.n_params,
                        loss: f.loss,
                        fpe: f.fpe,
                    }),
                    Err(IdentError::TooFewSamples { .. }) => continue,
                    Err(e) => return Err(e),
                }
            }
        }
    }
    Ok(out)
}

/// Resample every channel of `data`, known at unwrapped azimuths `psi` (rad, one per sample),
/// to `P` samples per revolution (linear interpolation in `ψ`, whole revolutions only; see
/// [`crate::spectral::resample_uniform_azimuth`]). Returns the new data — whose sample time is
/// the mean duration of a new sample, `ts · (N − 1)/(ψ_N − ψ_1) · 2π/P` — and the azimuth of
/// its samples; new sample 0 sits at phase 0, as [`ParxForm::PerPhase`] expects.
///
/// # Errors
/// [`IdentError::Spectral`] from the resampler, [`IdentError::Channels`].
pub fn resample_to_azimuth(
    data: &IoData,
    psi: &[f64],
    period: usize,
) -> Result<(IoData, Vec<f64>), IdentError> {
    let mut ys = Vec::new();
    let mut us = Vec::new();
    let mut grid = Vec::new();
    for i in 0..data.n_outputs() {
        let r = resample_uniform_azimuth(data.y(i), psi, period)?;
        grid = r.azimuths();
        ys.push(r.values);
    }
    for i in 0..data.n_inputs() {
        us.push(resample_uniform_azimuth(data.u(i), psi, period)?.values);
    }
    let span = psi[psi.len() - 1] - psi[0];
    let ts = data.ts() * (psi.len() - 1) as f64 / span * 2.0 * PI / period as f64;
    let out = IoData::new(ys, us, ts, data.y_names().to_vec(), data.u_names().to_vec())?;
    Ok((out, grid))
}

//! Model validation as numbers (docs/model.md §6.5): residual whiteness, residual–input
//! independence with 99% bands, simulation fit, poles and zeros.

use super::model::{fit_percent, PolyModel};
use super::{IdentError, IoData};
use num_complex::Complex64;

/// The 99% two-sided band factor of the standard normal, `z = 2.58`: under the null hypothesis
/// a normalised correlation estimate lies within `±2.58/√N` with probability 0.99.
pub const BAND_99: f64 = 2.58;

/// Normalised correlation estimates at a set of lags with their 99% band.
#[derive(Debug, Clone, PartialEq)]
pub struct CorrelationTest {
    /// Lags `k` in samples.
    pub lags: Vec<i64>,
    /// `r(k)`, dimensionless (1 at lag 0 for an autocorrelation).
    pub values: Vec<f64>,
    /// The band half-width `2.58/√N`.
    pub band: f64,
    /// Lags (excluding lag 0 of an autocorrelation) with `|r(k)|` outside the band.
    pub outside: usize,
    /// Samples used, `N`.
    pub n: usize,
}

fn centred(x: &[f64]) -> Vec<f64> {
    let m = x.iter().sum::<f64>() / x.len() as f64;
    x.iter().map(|v| v - m).collect()
}

fn check(name: &str, x: &[f64], max_lag: usize) -> Result<(), IdentError> {
    if let Some(index) = x.iter().position(|v| !v.is_finite()) {
        return Err(IdentError::NotFinite {
            channel: name.into(),
            index,
            value: x[index],
        });
    }
    if max_lag == 0 || max_lag >= x.len() {
        return Err(IdentError::Field {
            field: "max_lag".into(),
            value: max_lag.to_string(),
            expected: format!(
                "must be between 1 and N − 1 = {}",
                x.len().saturating_sub(1)
            ),
        });
    }
    Ok(())
}

/// Residual autocorrelation `r(k) = Σ_t ε̃(t)ε̃(t+k) / Σ_t ε̃(t)²`, `k = 0..=M`, of the
/// mean-removed residuals `ε̃`, with the band `±2.58/√N` (white residuals: 99% of lags inside).
///
/// # Errors
/// [`IdentError::NotFinite`], [`IdentError::Field`] for `M = 0` or `M ≥ N`.
pub fn residual_autocorrelation(e: &[f64], max_lag: usize) -> Result<CorrelationTest, IdentError> {
    check("residual", e, max_lag)?;
    let x = centred(e);
    let n = x.len();
    let r0: f64 = x.iter().map(|v| v * v).sum();
    let values: Vec<f64> = (0..=max_lag)
        .map(|k| {
            x[..n - k]
                .iter()
                .zip(&x[k..])
                .map(|(a, b)| a * b)
                .sum::<f64>()
                / r0
        })
        .collect();
    let band = BAND_99 / (n as f64).sqrt();
    let outside = values[1..].iter().filter(|v| v.abs() > band).count();
    Ok(CorrelationTest {
        lags: (0..=max_lag as i64).collect(),
        values,
        band,
        outside,
        n,
    })
}

/// Residual–input cross-correlation `r_εu(k) = Σ_t ε̃(t+k) ũ(t) / √(Σε̃² Σũ²)`,
/// `k = −M..=M` (mean-removed). Positive lags test whether past inputs are left in the
/// residuals; negative lags reveal feedback.
///
/// # Errors
/// As [`residual_autocorrelation`], plus [`IdentError::LengthMismatch`].
pub fn residual_input_correlation(
    e: &[f64],
    u: &[f64],
    max_lag: usize,
) -> Result<CorrelationTest, IdentError> {
    check("residual", e, max_lag)?;
    check("u", u, max_lag)?;
    if e.len() != u.len() {
        return Err(IdentError::LengthMismatch {
            channel: "u".into(),
            len: u.len(),
            expected: e.len(),
        });
    }
    let (x, w) = (centred(e), centred(u));
    let n = x.len();
    let norm = (x.iter().map(|v| v * v).sum::<f64>() * w.iter().map(|v| v * v).sum::<f64>()).sqrt();
    let m = max_lag as i64;
    let lags: Vec<i64> = (-m..=m).collect();
    let values: Vec<f64> = lags
        .iter()
        .map(|&k| {
            let s: f64 = if k >= 0 {
                let k = k as usize;
                x[k..].iter().zip(&w[..n - k]).map(|(a, b)| a * b).sum()
            } else {
                let k = (-k) as usize;
                x[..n - k].iter().zip(&w[k..]).map(|(a, b)| a * b).sum()
            };
            s / norm
        })
        .collect();
    let band = BAND_99 / (n as f64).sqrt();
    let outside = values.iter().filter(|v| v.abs() > band).count();
    Ok(CorrelationTest {
        lags,
        values,
        band,
        outside,
        n,
    })
}

/// Everything [`validate`] reports.
#[derive(Debug, Clone, PartialEq)]
pub struct Validation {
    /// Whiteness of the one-step residuals.
    pub autocorrelation: CorrelationTest,
    /// Per input, residual–input cross-correlation.
    pub cross_correlation: Vec<CorrelationTest>,
    /// One-step prediction fit (%) on these data.
    pub fit_one_step_percent: f64,
    /// Simulation fit (%) on these data.
    pub fit_simulation_percent: f64,
    /// Per input, poles (roots of `A F_i`) in `z`.
    pub poles: Vec<Vec<Complex64>>,
    /// Per input, zeros (roots of `B_i` without the delay).
    pub zeros: Vec<Vec<Complex64>>,
    /// Noise-model poles (roots of `A D`) and zeros (roots of `C`).
    pub noise_poles: Vec<Complex64>,
    /// Noise-model zeros.
    pub noise_zeros: Vec<Complex64>,
}

/// Validate `model` on `data` (ideally not the estimation data): residual tests up to
/// `max_lag`, fits, poles and zeros. Compare [`PolyModel::frequency_response`] with a spectral
/// H1 estimate ([`crate::spectral::CrossSpectra::h1`]) for the frequency-domain check.
///
/// # Errors
/// [`IdentError::Channels`], [`IdentError::Field`], [`IdentError::Lti`].
pub fn validate(
    model: &PolyModel,
    data: &IoData,
    max_lag: usize,
) -> Result<Validation, IdentError> {
    data.require_single_output()?;
    let u = data.inputs();
    let y = data.y(0);
    let e = model.residuals(y, &u)?;
    let yhat: Vec<f64> = y.iter().zip(&e).map(|(a, b)| a - b).collect();
    let ys = model.simulate(&u)?;
    Ok(Validation {
        autocorrelation: residual_autocorrelation(&e, max_lag)?,
        cross_correlation: u
            .iter()
            .map(|ui| residual_input_correlation(&e, ui, max_lag))
            .collect::<Result<_, _>>()?,
        fit_one_step_percent: fit_percent(y, &yhat, 0),
        fit_simulation_percent: fit_percent(y, &ys, 0),
        poles: (0..model.n_inputs())
            .map(|i| model.poles(i))
            .collect::<Result<_, _>>()?,
        zeros: (0..model.n_inputs())
            .map(|i| model.zeros(i))
            .collect::<Result<_, _>>()?,
        noise_poles: model.noise_poles()?,
        noise_zeros: model.noise_zeros()?,
    })
}

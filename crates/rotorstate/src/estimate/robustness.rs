//! Robustness (paper §VIII): an estimator designed on a nominal blade — approximate mode shapes
//! (e.g. low-order polynomial fits), or sensor stations that differ from the true ones — run on
//! accelerations of the true blade, and its errors compared with those of the same estimator
//! designed on the truth.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use serde::Serialize;

use super::{estimate_batch, ComplexValue, Estimator, PeriodicMotion};
use crate::sensor::SensorArray;

/// Least-squares fit of harmonics `0..=h` (`x(ψ) = Re Σ x_n e^{jnψ}`) to samples at azimuths
/// `azimuth` (SVD solve of the regression on `1, cos ψ, sin ψ, …`): the batch oracle used to
/// read steady-state harmonics off an estimate.
///
/// # Panics
/// If the lengths differ.
#[track_caller]
pub fn fit_harmonics(signal: &[f64], azimuth: &[f64], h: usize) -> Vec<Complex64> {
    assert_eq!(signal.len(), azimuth.len(), "one azimuth per sample");
    let p = 2 * h + 1;
    let x = DMatrix::from_fn(signal.len(), p, |k, c| {
        let psi = azimuth[k];
        if c == 0 {
            1.0
        } else if c % 2 == 1 {
            (c.div_ceil(2) as f64 * psi).cos()
        } else {
            ((c / 2) as f64 * psi).sin()
        }
    });
    let y = DVector::from_column_slice(signal);
    let beta = x
        .svd(true, true)
        .solve(&y, 1e-14)
        .expect("U and V computed");
    (0..=h)
        .map(|n| {
            if n == 0 {
                Complex64::new(beta[0], 0.0)
            } else {
                Complex64::new(beta[2 * n - 1], -beta[2 * n])
            }
        })
        .collect()
}

/// Errors of an estimator on a known periodic motion.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ErrorStats {
    /// RMS of `q̂_j − q_j` per mode over the evaluation window.
    pub rms: Vec<f64>,
    /// RMS of `q̇̂_j − q̇_j` per mode, 1/s.
    pub rms_velocity: Vec<f64>,
    /// `q̂_{j,n} − q_{j,n}` per mode and harmonic `n = 0..=H`.
    pub harmonic_errors: Vec<Vec<ComplexValue>>,
    /// Samples in the evaluation window.
    pub samples: usize,
}

/// Run `est` on `motion` sampled at `sample_rate` through the true sensors `true_array`:
/// `settle` samples of transient are discarded, then `revolutions` whole revolutions evaluated.
pub fn evaluate<E: Estimator + ?Sized>(
    est: &mut E,
    true_array: &SensorArray,
    motion: &PeriodicMotion,
    sample_rate: f64,
    settle: usize,
    revolutions: usize,
    harmonics: usize,
) -> ErrorStats {
    let per_rev = sample_rate * std::f64::consts::TAU / motion.rotor_speed;
    let window = (revolutions as f64 * per_rev).round() as usize;
    let rec = motion.sample(true_array, sample_rate, settle + window);
    let out = estimate_batch(est, &rec.channel_slices(), &rec.azimuth);
    let k = est.modes();
    let rms = |a: &[f64], b: &[f64]| {
        (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
    };
    let w = settle..settle + window;
    ErrorStats {
        rms: (0..k)
            .map(|j| rms(&out.position[j][w.clone()], &rec.position[j][w.clone()]))
            .collect(),
        rms_velocity: (0..k)
            .map(|j| rms(&out.velocity[j][w.clone()], &rec.velocity[j][w.clone()]))
            .collect(),
        harmonic_errors: (0..k)
            .map(|j| {
                let got = fit_harmonics(
                    &out.position[j][w.clone()],
                    &rec.azimuth[w.clone()],
                    harmonics,
                );
                got.iter()
                    .enumerate()
                    .map(|(n, g)| {
                        (g - motion.harmonics[j].get(n).copied().unwrap_or_default()).into()
                    })
                    .collect()
            })
            .collect(),
        samples: window,
    }
}

/// The same estimator designed on the nominal and on the true blade, run on the truth.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobustnessReport {
    /// Designed on the nominal blade.
    pub nominal: ErrorStats,
    /// Designed on the true blade (spillover and approximation only).
    pub reference: ErrorStats,
    /// `nominal.rms / reference.rms` per mode (the degradation).
    pub rms_ratio: Vec<f64>,
}

impl RobustnessReport {
    /// Compare two evaluations.
    pub fn new(nominal: ErrorStats, reference: ErrorStats) -> Self {
        let rms_ratio = nominal
            .rms
            .iter()
            .zip(&reference.rms)
            .map(|(a, b)| a / b)
            .collect();
        RobustnessReport {
            nominal,
            reference,
            rms_ratio,
        }
    }
}

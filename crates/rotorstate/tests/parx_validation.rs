//! Periodic ARX on a known periodic system, and validation numbers (residual tests, model
//! frequency response against a spectral H1 estimate).

use approx::assert_relative_eq;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rotorstate::ident::*;
use rotorstate::lti::filter;
use rotorstate::spectral::WelchSpec;
use std::f64::consts::PI;

#[path = "../src/testing/zip_eq.rs"]
mod zip_eq;
use zip_eq::zip_eq;

fn gauss(n: usize, seed: u64) -> Vec<f64> {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| r.sample(StandardNormal)).collect()
}

// a1(ψ) = −1.2 + 0.2 cos ψ, a2 = 0.5, b1(ψ) = 1 + 0.3 sin ψ  (nk = 1)
fn coeffs(psi: f64) -> [f64; 3] {
    [-1.2 + 0.2 * psi.cos(), 0.5, 1.0 + 0.3 * psi.sin()]
}

fn periodic_data(n: usize, period: usize, sigma: f64) -> (IoData, Vec<f64>) {
    let u = gauss(n, 1);
    let e = gauss(n, 2);
    let psi: Vec<f64> = (0..n)
        .map(|t| 2.0 * PI * t as f64 / period as f64)
        .collect();
    let mut y = vec![0.0; n];
    for t in 2..n {
        let c = coeffs(psi[t]);
        y[t] = -c[0] * y[t - 1] - c[1] * y[t - 2] + c[2] * u[t - 1] + sigma * e[t];
    }
    (IoData::siso(y, u, 0.001).unwrap(), psi)
}

#[test]
fn parx_both_forms_recover_noise_free_periodic_system() {
    let period = 16;
    let (data, psi) = periodic_data(4000, period, 0.0);
    let o = ArxOrders::siso(2, 1, 1);
    let f = parx(&data, &psi, &o, ParxForm::Fourier { harmonics: 1 }).unwrap();
    // rows: c0, c1c, c1s; columns a1, a2, b1
    let expected = [[-1.2, 0.5, 1.0], [0.2, 0.0, 0.0], [0.0, 0.0, 0.3]];
    for (r, e) in zip_eq(&f.coefficients, &expected) {
        for (x, t) in zip_eq(r, e) {
            assert!((x - t).abs() < 1e-9, "{x} vs {t}");
        }
    }
    let p = parx(&data, &psi, &o, ParxForm::PerPhase { period }).unwrap();
    for (ph, c) in p.coefficients.iter().enumerate() {
        let t = coeffs(2.0 * PI * ph as f64 / period as f64);
        for (x, e) in zip_eq(c, &t) {
            assert!((x - e).abs() < 1e-9, "phase {ph}: {x} vs {e}");
        }
    }
    assert_eq!(p.n_params, 3 * period);
    // simulation of the exact model reproduces the data
    let ys = f.simulate(&[data.u(0)], &psi);
    assert!(fit_percent(data.y(0), &ys, 0) > 99.9999);
}

#[test]
fn fpe_selects_the_true_harmonic_count() {
    let (data, psi) = periodic_data(6000, 16, 0.1);
    let table = parx_order_search(&data, &psi, 2..=2, 1..=1, 1, 0..=3).unwrap();
    let best = table.iter().min_by(|a, b| a.fpe.total_cmp(&b.fpe)).unwrap();
    assert_eq!(best.harmonics, 1, "{table:?}");
}

#[test]
fn resampling_to_whole_samples_per_revolution() {
    // samples uniform in time while the rotor speeds up slightly: ψ = 2π(5t + 0.5t²)
    let n = 3000;
    let ts = 1e-3;
    let psi: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 * ts;
            2.0 * PI * (5.0 * t + 0.5 * t * t) + 0.3
        })
        .collect();
    let y: Vec<f64> = psi.iter().map(|p| p.cos()).collect();
    let u: Vec<f64> = psi.iter().map(|p| (2.0 * p).sin()).collect();
    let data = IoData::siso(y, u, ts).unwrap();
    let (r, grid) = resample_to_azimuth(&data, &psi, 32).unwrap();
    assert_eq!(r.len() % 32, 0);
    assert_relative_eq!(
        grid[0] / (2.0 * PI),
        (grid[0] / (2.0 * PI)).round(),
        epsilon = 1e-12
    );
    for (k, g) in grid.iter().enumerate() {
        assert!((r.y(0)[k] - g.cos()).abs() < 2e-3);
        assert!((r.u(0)[k] - (2.0 * g).sin()).abs() < 5e-3);
    }
}

#[test]
fn residual_tests_and_frequency_response_against_h1() {
    // ARMAX-free simple case: OE system y = B/F u + e with white e
    let n = 20_000;
    let u = gauss(n, 3);
    let b = [0.0, 0.5, 0.3];
    let fpoly = [1.0, -1.2, 0.6];
    let y: Vec<f64> = filter(&b, &fpoly, &u)
        .unwrap()
        .iter()
        .zip(gauss(n, 4))
        .map(|(a, e)| a + 0.1 * e)
        .collect();
    let data = IoData::siso(y.clone(), u.clone(), 0.01).unwrap();
    let fit = oe(&data, 2, 2, 1).unwrap();
    let v = validate(&fit.model, &data, 25).unwrap();
    assert!(v.autocorrelation.outside <= 2, "{:?}", v.autocorrelation);
    assert!(v.cross_correlation[0].outside <= 3);
    assert_relative_eq!(
        v.autocorrelation.band,
        2.58 / (n as f64).sqrt(),
        max_relative = 1e-12
    );
    assert_eq!(v.poles[0].len(), 2);
    for p in &v.poles[0] {
        assert_relative_eq!(p.norm(), 0.6f64.sqrt(), max_relative = 0.01);
    }
    // a wrong model (ARX(1,1)) leaves correlated residuals
    let bad = arx(&data, &ArxOrders::siso(1, 1, 1)).unwrap();
    let vb = validate(&bad.model, &data, 25).unwrap();
    assert!(vb.autocorrelation.outside > 10);
    // model FRF against Welch H1 (100 Hz sampling)
    let mut plan = WelchSpec::new(100.0, 256).plan().unwrap();
    let cs = plan.cross_spectra(&u, &y).unwrap();
    let h1 = cs.h1();
    let coh = cs.coherence();
    let g = fit.model.frequency_response(0, &cs.frequencies);
    for k in 1..cs.frequencies.len() - 1 {
        // random error of H1 (Bendat & Piersol): sd |ΔH|/|H| ≈ √((1 − γ²)/(2 K γ²)); allow
        // 4 sd plus 1 % for window bias
        let sd = ((1.0 - coh[k]) / (2.0 * cs.segments as f64 * coh[k])).sqrt();
        let rel = (h1[k] - g[k]).norm() / g[k].norm();
        assert!(
            rel < 4.0 * sd + 0.01,
            "{} Hz: H1 {} vs model {} (sd {sd})",
            cs.frequencies[k],
            h1[k],
            g[k]
        );
    }
}

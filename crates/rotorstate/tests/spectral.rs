//! Spectral module against scipy.signal references (tests/data/spectral_refs.json, made by
//! peers/make_spectral_refs.py — the versions are in the file) and analytic answers.

use approx::assert_relative_eq;
use num_complex::Complex64;
use proptest::prelude::*;
use rotorstate::spectral::*;
use serde_json::Value;
use std::f64::consts::PI;

#[path = "../src/testing/zip_eq.rs"]
mod zip_eq;
use zip_eq::zip_eq;

const REFS: &str = include_str!("data/spectral_refs.json");

fn vecf(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Relative 1e-12; entries below 1e-3 of the vector's largest magnitude (like Im P_xy at DC,
/// zero in theory) are held to 1e-15 of that magnitude instead.
fn close(a: &[f64], b: &[f64], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        let tol = 1e-12 * y.abs().max(scale * 1e-3).max(1e-300) + 1e-12 * scale * 1e-3;
        assert!((x - y).abs() <= tol, "{what}[{i}]: {x} vs scipy {y}");
    }
}

#[test]
fn welch_csd_coherence_equal_scipy() {
    let refs: Value = serde_json::from_str(REFS).unwrap();
    let fs = refs["fs"].as_f64().unwrap();
    let x = vecf(&refs["x"]);
    let y = vecf(&refs["y"]);
    let cases = refs["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 4);
    for c in cases {
        let name = c["name"].as_str().unwrap();
        let nperseg = c["nperseg"].as_u64().unwrap() as usize;
        let window = match &c["window"] {
            Value::String(s) if s == "hann" => Window::Hann,
            Value::String(s) if s == "boxcar" => Window::Boxcar,
            Value::Array(a) => Window::Exponential {
                tau: a[2].as_f64().unwrap(),
            },
            w => panic!("window {w}"),
        };
        let spec = WelchSpec {
            fs,
            nperseg,
            noverlap: c["noverlap"].as_u64().map(|v| v as usize),
            window,
            detrend: if c["detrend"] == "constant" {
                Detrend::Constant
            } else {
                Detrend::None
            },
            scaling: if c["scaling"] == "density" {
                Scaling::Density
            } else {
                Scaling::Spectrum
            },
        };
        let mut plan = spec.plan().unwrap();
        close(&plan.frequencies(), &vecf(&c["f"]), &format!("{name} f"));
        close(
            &plan.psd(&x).unwrap(),
            &vecf(&c["pxx"]),
            &format!("{name} pxx"),
        );
        close(
            &plan.psd(&y).unwrap(),
            &vecf(&c["pyy"]),
            &format!("{name} pyy"),
        );
        let pxy = plan.csd(&x, &y).unwrap();
        let re: Vec<f64> = pxy.iter().map(|z| z.re).collect();
        let im: Vec<f64> = pxy.iter().map(|z| z.im).collect();
        let mut both_ref = vecf(&c["pxy_re"]);
        both_ref.extend(vecf(&c["pxy_im"]));
        let mut both = re;
        both.extend(im);
        close(&both, &both_ref, &format!("{name} pxy"));
        // scipy's coherence uses the default (density) scaling; coherence is scale-free
        close(
            &plan.coherence(&x, &y).unwrap(),
            &vecf(&c["cxy"]),
            &format!("{name} cxy"),
        );
    }
}

#[test]
fn h1_of_a_delay_has_phase_minus_omega_tau() {
    // y(t) = x(t − D): H(f) = e^{−j 2π f D / fs}. A conjugated CSD would give +ωτ.
    let fs = 1000.0;
    let d = 3usize;
    let n = 200_000;
    let mut state = 12345u64;
    let x: Vec<f64> = (0..n)
        .map(|_| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        })
        .collect();
    let y: Vec<f64> = (0..n)
        .map(|t| if t >= d { x[t - d] } else { 0.0 })
        .collect();
    let mut plan = WelchSpec::new(fs, 512).plan().unwrap();
    let cs = plan.cross_spectra(&x, &y).unwrap();
    let h1 = cs.h1();
    let h2 = cs.h2();
    let coh = cs.coherence();
    for (k, f) in cs.frequencies.iter().enumerate().skip(1) {
        if *f > 0.4 * fs {
            break;
        }
        let expected = Complex64::from_polar(1.0, -2.0 * PI * f * d as f64 / fs);
        let err = (h1[k] / expected).arg();
        assert!(err.abs() < 0.01, "phase error {err} at {f} Hz");
        assert_relative_eq!(h1[k].norm(), 1.0, max_relative = 0.02);
        assert_relative_eq!(h2[k].norm(), 1.0, max_relative = 0.02);
        assert!(coh[k] > 0.98 && coh[k] <= 1.0 + 1e-12);
    }
    // a sign check that would catch the conjugate: at 100 Hz, phase ≈ −0.6π·... < 0
    let k100 = cs.frequencies.iter().position(|&f| f >= 100.0).unwrap();
    assert!(h1[k100].im < 0.0);
}

#[test]
fn bad_input_errors_are_named() {
    let mut plan = WelchSpec::new(100.0, 64).plan().unwrap();
    let e = plan.psd(&[0.0; 10]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "x has 10 samples, fewer than one segment of nperseg = 64"
    );
    let mut x = vec![1.0; 100];
    x[42] = f64::NAN;
    assert_eq!(
        plan.psd(&x).unwrap_err().to_string(),
        "x[42] = NaN is not finite"
    );
    assert_eq!(
        plan.cross_spectra(&[1.0; 100], &x).unwrap_err().to_string(),
        "y[42] = NaN is not finite"
    );
    assert_eq!(
        plan.csd(&[1.0; 100], &[1.0; 99]).unwrap_err().to_string(),
        "x has 100 samples but y has 99"
    );
    let spec = WelchSpec {
        noverlap: Some(64),
        ..WelchSpec::new(100.0, 64)
    };
    assert_eq!(
        spec.plan().unwrap_err().to_string(),
        "noverlap = 64 must be smaller than nperseg = 64"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]
    /// Parseval: with a boxcar window, no overlap or detrend, density scaling,
    /// Σ P_k Δf = mean of x² over the samples covered by the segments.
    #[test]
    fn welch_parseval(seed in 0u64..1000, nperseg in 3usize..80, extra in 0usize..50) {
        let n = nperseg * 3 + extra;
        let mut s = seed.wrapping_add(99);
        let x: Vec<f64> = (0..n).map(|_| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 3.0
        }).collect();
        let spec = WelchSpec { noverlap: Some(0), window: Window::Boxcar, detrend: Detrend::None,
            ..WelchSpec::new(50.0, nperseg) };
        let mut plan = spec.plan().unwrap();
        let p = plan.psd(&x).unwrap();
        let df = 50.0 / nperseg as f64;
        let total: f64 = p.iter().sum::<f64>() * df;
        let k = plan.segments(n);
        let ms = x[..k * nperseg].iter().map(|v| v * v).sum::<f64>() / (k * nperseg) as f64;
        prop_assert!((total - ms).abs() <= 1e-12 * ms);
        let c = plan.coherence(&x, &x.iter().rev().copied().collect::<Vec<_>>()).unwrap();
        prop_assert!(c.iter().all(|&v| (-1e-12..=1.0 + 1e-12).contains(&v)));
    }
}

/// A 1/rev signal whose rising edge is linear over ±4 samples around each pulse time, so the
/// interpolated crossing is exact.
fn pulse_signal(times: &[f64], fs: f64, n: usize) -> Vec<f64> {
    let w = 8.0 / fs;
    (0..n)
        .map(|k| {
            let t = k as f64 / fs;
            times
                .iter()
                .map(|&ti| {
                    ((t - ti) / w + 0.5).clamp(0.0, 1.0) * if t < ti + w { 1.0 } else { 0.0 }
                })
                .fold(0.0, f64::max)
        })
        .collect()
}

#[test]
fn azimuth_from_pulses_with_varying_speed() {
    let fs = 2000.0;
    // revolution periods 0.10, 0.11, 0.09, 0.105 s
    let mut times = vec![0.0123];
    for p in [0.10, 0.11, 0.09, 0.105] {
        times.push(times.last().unwrap() + p);
    }
    let n = (0.5 * fs) as usize;
    let s = pulse_signal(&times, fs, n);
    let found = pulse_times(&s, fs, 0.5).unwrap();
    assert_eq!(found.len(), times.len());
    for (a, b) in zip_eq(&found, &times) {
        assert_relative_eq!(a, b, epsilon = 1e-12);
    }
    let track = AzimuthTrack::from_pulses(found, 0.25).unwrap();
    for (w, p) in zip_eq(track.rotor_speed(), [0.10, 0.11, 0.09, 0.105]) {
        assert_relative_eq!(*w, 2.0 * PI / p, max_relative = 1e-10);
    }
    // halfway through the third revolution
    let t = times[2] + 0.045;
    assert_relative_eq!(
        track.azimuth(t).unwrap(),
        0.25 + 2.0 * PI * 2.5,
        epsilon = 1e-9
    );
    assert!(track.azimuth(0.0).is_none());
    let sampled = track.sample(fs, 0.0, n);
    assert_eq!(sampled.first, (0.0123 * fs).ceil() as usize);
    assert!(sampled.psi.windows(2).all(|w| w[1] > w[0]));
    assert_eq!(
        AzimuthTrack::from_pulses(vec![1.0], 0.0)
            .unwrap_err()
            .to_string(),
        "pulse times: 1 pulse(s) found, at least 2 are needed for one revolution"
    );
}

fn test_signal(psi: f64) -> f64 {
    1.5 + 2.0 * psi.cos() - 0.5 * psi.sin() + 0.3 * (3.0 * psi).cos() + 0.7 * (2.0 * psi).sin()
}

#[test]
fn harmonics_convention_on_exact_grid() {
    // x(ψ) = a0 + Σ Re(a_n e^{jnψ}): a1 = 2 + 0.5j, a2 = −0.7j, a3 = 0.3
    let n = 32;
    let psi: Vec<f64> = (0..3 * n + 1)
        .map(|m| 2.0 * PI * m as f64 / n as f64)
        .collect();
    let x: Vec<f64> = psi.iter().map(|&p| test_signal(p)).collect();
    let rs = resample_uniform_azimuth(&x, &psi, n).unwrap();
    assert_eq!(rs.revolutions(), 3);
    let h = harmonics_per_revolution(&rs, 4).unwrap();
    let expected = [
        Complex64::new(1.5, 0.0),
        Complex64::new(2.0, 0.5),
        Complex64::new(0.0, -0.7),
        Complex64::new(0.3, 0.0),
        Complex64::new(0.0, 0.0),
    ];
    for rev in &h {
        for (a, e) in zip_eq(rev, &expected) {
            assert!((a - e).norm() < 1e-13, "{a} vs {e}");
        }
        // reconstruct at an arbitrary azimuth
        let p = 1.234f64;
        let rec = rev[0].re
            + (1..5)
                .map(|k| (rev[k] * Complex64::from_polar(1.0, k as f64 * p)).re)
                .sum::<f64>();
        assert_relative_eq!(rec, test_signal(p), epsilon = 1e-12);
    }
    assert_eq!(
        harmonics_per_revolution(&rs, 16).unwrap_err().to_string(),
        "harmonics = 16 must be below samples_per_rev / 2 = 16"
    );
}

#[test]
fn harmonics_from_time_samples_at_varying_speed() {
    // ψ(t) = Ω t + 0.3 sin(2πt): non-uniform in azimuth, dense sampling
    let fs = 5000.0;
    let omega = 2.0 * PI * 10.0;
    let psi: Vec<f64> = (0..5000)
        .map(|k| {
            let t = k as f64 / fs;
            omega * t + 0.3 * (2.0 * PI * t).sin() + 0.1
        })
        .collect();
    let x: Vec<f64> = psi.iter().map(|&p| test_signal(p)).collect();
    let rs = resample_uniform_azimuth(&x, &psi, 128).unwrap();
    assert_eq!(rs.first_revolution, 1);
    let h = harmonics_per_revolution(&rs, 3).unwrap();
    for rev in &h {
        assert!((rev[1] - Complex64::new(2.0, 0.5)).norm() < 2e-3);
        assert!((rev[2] - Complex64::new(0.0, -0.7)).norm() < 2e-3);
        assert!((rev[3] - Complex64::new(0.3, 0.0)).norm() < 2e-3);
    }
}

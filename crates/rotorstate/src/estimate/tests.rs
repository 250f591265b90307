//! Tests of the estimators against analytic truth (periodic modal motion with accelerations from
//! the true sensor array, MODEL.md §2), published numbers and closed forms.

use approx::assert_relative_eq;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use super::*;
use crate::sensor::SensorArray;
use crate::testing::{bl_blade, harmonics};

/// Least-squares fit of harmonics `0..=h` of `signal` against `azimuth` (SVD solve): the
/// independent oracle used to read steady-state harmonics off a filter's output.
pub(crate) fn fit(signal: &[f64], azimuth: &[f64], h: usize) -> Vec<Complex64> {
    let p = 2 * h + 1;
    let x = DMatrix::from_fn(signal.len(), p, |k, c| {
        let psi = azimuth[k];
        if c == 0 {
            1.0
        } else if c % 2 == 1 {
            (((c + 1) / 2) as f64 * psi).cos()
        } else {
            ((c / 2) as f64 * psi).sin()
        }
    });
    let y = DVector::from_column_slice(signal);
    let beta = x.svd(true, true).solve(&y, 1e-14).unwrap();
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

/// Streaming sample by sample, one batch call, and batch calls on three uneven chunks agree.
pub(crate) fn assert_stream_batch_chunked<E: Estimator + Clone>(est: &E, rec: &SampledMotion) {
    let len = rec.azimuth.len();
    let mut a = est.clone();
    let mut out = ModalEstimate::new(a.modes());
    let mut sample = vec![0.0; a.sensors()];
    let mut streamed = Vec::new();
    for t in 0..len {
        for (s, c) in sample.iter_mut().zip(&rec.channels) {
            *s = c[t];
        }
        a.step(&sample, rec.azimuth[t], &mut out);
        streamed.push(out.clone());
    }
    let mut b = est.clone();
    let whole = estimate_batch(&mut b, &rec.channel_slices(), &rec.azimuth);
    let mut c = est.clone();
    let cuts = [0, len / 7, len / 2 + 3, len];
    let mut pos = vec![Vec::new(); a.modes()];
    for w in cuts.windows(2) {
        let chans: Vec<&[f64]> = rec.channels.iter().map(|ch| &ch[w[0]..w[1]]).collect();
        let part = estimate_batch(&mut c, &chans, &rec.azimuth[w[0]..w[1]]);
        for (p, q) in pos.iter_mut().zip(part.position) {
            p.extend(q);
        }
    }
    for t in 0..len {
        for j in 0..a.modes() {
            assert_relative_eq!(
                streamed[t].position[j],
                whole.position[j][t],
                epsilon = 1e-15,
                max_relative = 1e-12
            );
            assert_relative_eq!(
                streamed[t].velocity[j],
                whole.velocity[j][t],
                epsilon = 1e-15,
                max_relative = 1e-12
            );
            assert_relative_eq!(
                pos[j][t],
                whole.position[j][t],
                epsilon = 1e-15,
                max_relative = 1e-12
            );
        }
        assert_eq!(streamed[t].valid, whole.valid[t]);
    }
    assert_eq!(whole.diagnostics.samples, len as u64);
}

fn motion(n_modes: usize, h: usize) -> PeriodicMotion {
    PeriodicMotion {
        rotor_speed: 27.0,
        azimuth0: 0.4,
        harmonics: harmonics(n_modes, h),
    }
}

#[test]
fn inverse_filter_k1_is_the_papers_closed_form() {
    // MODEL.md §3.2, K = 1: F = 1/(R η(x)((s+α)² + Ω_1(x)²)), Ω_1² = Ω² x/(x − e); poles
    // −α ± jΩ_1; ε(α, n) = (|D(jnΩ,α)| − |D(jnΩ,0)|)/|D(jnΩ,α)|.
    let blade = bl_blade(1);
    let (x, e, r, w) = (0.8, 0.3, 8.0, 27.0);
    let alpha = 3.0;
    let spec = InverseFilterSpec::new(1, vec![x], AlphaSpec::Given(alpha), 6, 2000.0);
    let f = spec.design(&blade).unwrap();
    let w1 = w * (x / (x - e)).sqrt();
    let rep = f.report();
    assert_relative_eq!(rep.poles[0].re, -alpha, max_relative = 1e-12);
    assert_relative_eq!(rep.poles[0].im.abs(), w1, max_relative = 1e-10);
    let eta = (x - e) / r;
    for err in &rep.errors {
        let s = Complex64::new(0.0, err.harmonic as f64 * w);
        let d_alpha = r * eta * ((s + alpha) * (s + alpha) + w1 * w1);
        let d_zero = r * eta * (s * s + w1 * w1);
        let eps = (d_alpha.norm() - d_zero.norm()) / d_alpha.norm();
        assert_relative_eq!(err.magnitude_error, eps, max_relative = 1e-9);
        assert_relative_eq!(
            err.complex_error,
            (d_zero / d_alpha - 1.0).norm(),
            max_relative = 1e-9
        );
        // The analog response itself: F(jnΩ) = 1/D(jnΩ, α).
        let fc = f.continuous_response(err.harmonic as f64 * w)[(0, 0)];
        assert_relative_eq!(
            fc.re,
            (1.0 / d_alpha).re,
            max_relative = 1e-9,
            epsilon = 1e-14
        );
        assert_relative_eq!(
            fc.im,
            (1.0 / d_alpha).im,
            max_relative = 1e-9,
            epsilon = 1e-14
        );
        // Velocity output jω F.
        let fv = f.continuous_response(err.harmonic as f64 * w)[(1, 0)];
        assert_relative_eq!(
            (fv - s / d_alpha).norm(),
            0.0,
            epsilon = 1e-9 * (s / d_alpha).norm()
        );
    }
}

#[test]
fn det_roots_from_the_eigenproblem_are_roots_of_the_cofactor_determinant() {
    let blade = bl_blade(3);
    let r = blade.radius;
    let spec = InverseFilterSpec::new(
        3,
        vec![0.2 * r, 0.55 * r, 0.95 * r],
        AlphaSpec::Given(2.0),
        4,
        4000.0,
    );
    let f = spec.design(&blade).unwrap();
    let det = f.det_polynomial();
    assert_eq!(det.degree(), Some(6));
    let scale = det
        .coefficients()
        .iter()
        .enumerate()
        .map(|(k, c)| c.abs() * 27f64.powi(k as i32))
        .fold(0.0, f64::max);
    for p in &f.report().det_roots {
        let v = det.eval(Complex64::new(p.re, p.im));
        assert!(v.norm() < 1e-9 * scale, "det D_K at root {p:?} = {v}");
    }
}

#[test]
fn design_rule_bound_holds_at_alpha_star_and_breaks_just_above() {
    let blade = bl_blade(2);
    let r = blade.radius;
    for (stations, bound) in [(vec![0.1 * r], 0.05), (vec![0.3 * r, 0.9 * r], 0.02)] {
        let k = stations.len();
        let spec = InverseFilterSpec::new(
            k,
            stations,
            AlphaSpec::ErrorBound {
                bound,
                metric: ErrorMetric::Magnitude,
            },
            8,
            5000.0,
        );
        let f = spec.design(&blade).unwrap();
        let a = f.alpha();
        let worst = |alpha: f64| {
            (1..=8)
                .map(|n| f.errors_at_alpha(alpha, n).0.abs())
                .fold(0.0, f64::max)
        };
        assert!(worst(a) <= bound, "bound broken at α* = {a}");
        assert!(
            worst(a * (1.0 + 1e-6)) > bound,
            "bound still holds above α* = {a}"
        );
        assert!(f
            .report()
            .errors
            .iter()
            .all(|e| e.magnitude_error.abs() <= bound));
    }
}

#[test]
fn unreachable_bound_names_the_reachable_one() {
    // Ω_1(x)² = Ω² x/(x − e) = (2Ω)² at x = 4e/3 = 0.4 m: the characteristic frequency sits on
    // the second harmonic, where the error is 1 for every α > 0.
    let blade = bl_blade(1);
    let spec = InverseFilterSpec::new(
        1,
        vec![0.4],
        AlphaSpec::ErrorBound {
            bound: 0.1,
            metric: ErrorMetric::Magnitude,
        },
        4,
        2000.0,
    );
    let err = spec.design(&blade).unwrap_err();
    assert_eq!(
        err.to_string(),
        "the error bound E = 0.1 cannot be met at harmonics 1..4: even as α → 0 the magnitude error reaches 1.000000 at harmonic 2; a bound E ≥ 1.000000 is reachable"
    );
}

#[test]
fn inverse_filter_steady_state_error_is_the_predicted_one() {
    // No spillover (N = K = 2), no noise: drive the digital filter with analytic accelerations of
    // harmonics 0..4 and compare the steady-state error at each harmonic with the predicted
    // (F_d(e^{jnΩT}) D_K(jnΩ) − I) q_n — the analog F D_K − I plus the discretisation.
    let blade = bl_blade(2);
    let r = blade.radius;
    let stations = vec![0.35 * r, 0.9 * r];
    let fs = 27.0 / std::f64::consts::TAU * 96.0; // 96 samples per rev
    let spec = InverseFilterSpec::new(
        2,
        stations.clone(),
        AlphaSpec::ErrorBound {
            bound: 0.1,
            metric: ErrorMetric::Magnitude,
        },
        4,
        fs,
    );
    let f = spec.design(&blade).unwrap();
    let array = SensorArray::new(&blade, &stations).unwrap();
    let h = 4;
    let m = motion(2, h);
    let settle = 40.0 / f.alpha(); // s: e^{−40} of the transient left
    let revs = 6;
    let per_rev = 96;
    let start = (settle * fs).ceil() as usize;
    let total = start + revs * per_rev;
    let rec = m.sample(&array, fs, total);
    let mut est = f.clone();
    let out = estimate_batch(&mut est, &rec.channel_slices(), &rec.azimuth);
    let mut checked = 0;
    for j in 0..2 {
        let got = fit(&out.position[j][start..], &rec.azimuth[start..], h);
        for n in 0..=h {
            let w = n as f64 * 27.0;
            let dk = array.polynomial_matrix(Complex64::new(0.0, w), 0..2);
            let fd = f.discrete_response(w);
            let q: Vec<Complex64> = (0..2).map(|i| m.harmonics[i][n]).collect();
            let mut predicted = -q[j];
            for i in 0..2 {
                for l in 0..2 {
                    predicted += fd[(j, i)] * dk[(i, l)] * q[l];
                }
            }
            let error = got[n] - m.harmonics[j][n];
            assert!(
                (error - predicted).norm() <= 0.01 * predicted.norm(),
                "mode {j} harmonic {n}: error {error}, predicted {predicted}"
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 10);
    // The reported discretisation error is small at 96 samples per rev and grows with n.
    let errs = &f.report().errors;
    assert!(errs[0].discretisation_error < errs[3].discretisation_error);
    assert!(errs[3].discretisation_error < 0.02, "{:?}", errs[3]);
}

#[test]
fn inverse_filter_sections_reproduce_the_state_space_filter() {
    let blade = bl_blade(2);
    let r = blade.radius;
    let stations = vec![0.3 * r, 0.85 * r];
    let spec = InverseFilterSpec::new(2, stations.clone(), AlphaSpec::Given(5.0), 4, 1000.0);
    let f = spec.design(&blade).unwrap();
    let array = SensorArray::new(&blade, &stations).unwrap();
    let rec = motion(2, 3).sample(&array, 1000.0, 3000);
    let mut est = f.clone();
    let out = estimate_batch(&mut est, &rec.channel_slices(), &rec.azimuth);
    let secs = &f.report().sections;
    assert_eq!(secs.len(), 8);
    for (o, name) in ["q1", "q2", "qd1", "qd2"].iter().enumerate() {
        let mut sum = vec![0.0; 3000];
        for cs in secs.iter().filter(|c| c.output == *name) {
            let mut y = vec![0.0; 3000];
            cs.sections
                .runner()
                .run(&rec.channels[cs.sensor - 1], &mut y);
            sum.iter_mut().zip(&y).for_each(|(s, v)| *s += v);
        }
        let reference = if o < 2 {
            &out.position[o]
        } else {
            &out.velocity[o - 2]
        };
        let scale = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (a, b) in sum.iter().zip(reference) {
            assert!((a - b).abs() <= 1e-8 * scale, "{name}: {a} vs {b}");
        }
    }
}

#[test]
fn inverse_filter_streaming_batch_chunked_agree() {
    let blade = bl_blade(3);
    let r = blade.radius;
    let stations = vec![0.3 * r, 0.9 * r];
    let array = SensorArray::new(&blade, &stations).unwrap();
    let f = InverseFilterSpec::new(2, stations, AlphaSpec::Given(4.0), 4, 800.0)
        .design(&blade)
        .unwrap();
    let rec = motion(3, 4).sample(&array, 800.0, 1500);
    assert_stream_batch_chunked(&f, &rec);
}

#[test]
fn inverse_filter_bad_input_errors() {
    let blade = bl_blade(2);
    let r = blade.radius;
    // Two sensors at one station.
    let err = InverseFilterSpec::new(2, vec![0.5 * r, 0.5 * r], AlphaSpec::Given(1.0), 4, 1000.0)
        .design(&blade)
        .unwrap_err();
    assert_eq!(err.to_string(), "the mode-shape matrix η_j(x_i) of the sensors at [0.500, 0.500] R is singular (condition number inf): two sensors at one station, or a sensor at a node of a mode?");
    // A sensor at the node of the bending mode, estimating that mode alone: η_2 = −1.5ξ + 2.5ξ³
    // vanishes at ξ = √0.6.
    let bending = crate::blade::BladeModes {
        modes: vec![blade.modes[1].clone()],
        ..blade.clone()
    };
    let node = 0.3 + 0.6f64.sqrt() * 7.7;
    let err = InverseFilterSpec::new(1, vec![node], AlphaSpec::Given(1.0), 4, 1000.0)
        .design(&bending)
        .unwrap_err();
    assert!(
        matches!(err, EstimateError::SingularShapes { condition_number, .. } if condition_number.is_infinite() || condition_number > 1e10),
        "{err}"
    );
    // Fewer sensors than modes.
    let err = InverseFilterSpec::new(2, vec![0.5 * r], AlphaSpec::Given(1.0), 4, 1000.0)
        .design(&blade)
        .unwrap_err();
    assert_eq!(err.to_string(), "the inverse-model filter uses one sensor per mode: 2 modes need exactly 2 sensors, but 1 were given");
    // Sample rate too low: 8 harmonics of 27 rad/s need 8 × 8 × 27/2π = 275.0 Hz at least.
    let err = InverseFilterSpec::new(1, vec![0.8], AlphaSpec::Given(1.0), 8, 200.0)
        .design(&blade)
        .unwrap_err();
    assert_eq!(err.to_string(), "sample rate 200 Hz is too low for the inverse-model filter: the fastest frequency of interest is 34.3775 Hz and at least 8 samples per period are needed, i.e. a sample rate of at least 275.0197 Hz");
}

#[test]
fn nan_samples_are_held_flagged_and_reset_after_too_many() {
    let blade = bl_blade(1);
    let array = SensorArray::new(&blade, &[2.0]).unwrap();
    let mut spec = InverseFilterSpec::new(1, vec![2.0], AlphaSpec::Given(10.0), 4, 1000.0);
    spec.policy = BadSamplePolicy {
        saturation: Some(1e4),
        max_consecutive_bad: 3,
        settle_samples: Some(5),
        max_azimuth_step: None,
    };
    let f = spec.design(&blade).unwrap();
    let rec = motion(1, 2).sample(&array, 1000.0, 200);
    let mut chan = rec.channels[0].clone();
    // 100: one NaN (held); 120..=122: three bad (held, one saturated); 150..=154: five bad (reset at the 4th).
    chan[100] = f64::NAN;
    chan[120] = f64::INFINITY;
    chan[121] = 2e4;
    chan[122] = f64::NAN;
    for v in &mut chan[150..155] {
        *v = f64::NAN;
    }
    let mut clean = f.clone();
    let reference = estimate_batch(&mut clean, &rec.channel_slices(), &rec.azimuth);
    let mut est = f.clone();
    let out = estimate_batch(&mut est, &[&chan], &rec.azimuth);
    let d = out.diagnostics;
    assert_eq!(
        (
            d.flagged_samples,
            d.non_finite_values,
            d.saturated_values,
            d.held_samples,
            d.resets
        ),
        (9, 8, 1, 7, 1)
    );
    // Held: the filter saw the previous sample's value, never a NaN.
    assert!(out.position[0].iter().all(|v| v.is_finite()));
    assert!(out.flagged[100] && !out.flagged[101]);
    assert!(out.valid[100]);
    // Start-up: the first 5 samples are invalid (settling); 153 resets, 154 skipped, then
    // 5 settling samples 155..=159.
    assert!(out.valid[..5].iter().all(|v| !v) && out.valid[5]);
    assert!(out.valid[152] && !out.valid[153] && !out.valid[159] && out.valid[160]);
    assert_eq!(d.invalid_samples, 5 + 2 + 5);
    // Before the first bad sample the runs agree exactly.
    for k in 0..100 {
        assert_relative_eq!(out.position[0][k], reference.position[0][k], epsilon = 0.0);
    }
}

//! Tests of the estimators against analytic truth (periodic modal motion with accelerations from
//! the true sensor array, docs/model.md §2), published numbers and closed forms.

use approx::assert_relative_eq;
use num_complex::Complex64;

use super::*;
use crate::sensor::SensorArray;
use crate::testing::{bl_blade, harmonics, zip_eq};

/// The batch harmonic oracle (SVD least squares), shared with the spillover tests.
pub(crate) fn fit(signal: &[f64], azimuth: &[f64], h: usize) -> Vec<Complex64> {
    fit_harmonics(signal, azimuth, h)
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
    // docs/model.md §3.2, K = 1: F = 1/(R η(x)((s+α)² + Ω_1(x)²)), Ω_1² = Ω² x/(x − e); poles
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
    // Each listed root is a root of det D_K computed by cofactors, and the 2K listed are
    // distinct, so they are all of its 2K roots — off-axis ones with their conjugates (the
    // hingeless 1 m rotor at 1200 rpm with sensors at 0.5 R and 0.9 R has λ complex).
    let hingeless = hingeless_modes();
    let mut off_axis = 0;
    for stations in [vec![0.2, 0.55, 0.95], vec![0.3, 0.7], vec![0.5, 0.9]] {
        let k = stations.len();
        let blade = if stations == [0.5, 0.9] {
            hingeless.clone()
        } else {
            bl_blade(k)
        };
        let r = blade.radius;
        let x = stations.iter().map(|s| s * r).collect();
        let spec = InverseFilterSpec::new(k, x, AlphaSpec::Given(2.0), 4, 4000.0);
        let f = spec.design(&blade).unwrap();
        let det = f.det_polynomial();
        assert_eq!(det.degree(), Some(2 * k));
        let scale = det
            .coefficients()
            .iter()
            .enumerate()
            .map(|(k, c)| c.abs() * 27f64.powi(k as i32))
            .fold(0.0, f64::max);
        let roots: Vec<Complex64> = (f.report().det_roots.iter())
            .map(|p| Complex64::new(p.re, p.im))
            .collect();
        assert_eq!(roots.len(), 2 * k);
        for (i, p) in roots.iter().enumerate() {
            let v = det.eval(*p);
            assert!(v.norm() < 1e-9 * scale, "det D_K at root {p} = {v}");
            for q in &roots[i + 1..] {
                assert!(
                    (p - q).norm() > 1e-6 * p.norm(),
                    "{p} listed twice: {roots:?}"
                );
            }
            off_axis += usize::from(p.re.abs() > 1e-9 * p.norm() && p.im.abs() > 1e-9 * p.norm());
        }
    }
    assert_eq!(off_axis, 4, "the hingeless pair's four off-axis roots");
}

/// The hingeless 1 m rotor at 1200 rpm of the root test above.
fn hingeless_modes() -> crate::blade::BladeModes {
    let setup = crate::scenario::Config::from_toml(
        "[rotor]\nblades = 4\nradius = 1.0\nhinge_offset = 0.1\nroot_cutout = 0.1\n\
         chord = 0.08\nlift_slope = 5.73\ntwist = \"-8 deg\"\nspeed = \"1200 rpm\"\n\
         [blade]\nroot = \"cantilever\"\nmodes = 3\nmass_per_length = 0.8\n\
         flap_stiffness = 60.0\ndamping_ratio = 0.01\nelements = 40\n\
         [sensors]\nstations = [0.5, 0.9]\n",
    )
    .unwrap()
    .check()
    .unwrap();
    setup.blade.modes_at(setup.rotor.speed()).unwrap()
}

#[test]
fn a_magnitude_bound_met_with_a_large_complex_error_is_doubted() {
    // The hingeless pair 0.5 R, 0.9 R has det D_K roots off the axis, in the right half plane:
    // moving them to −α changes the phase of g = det D_K / d_α though not its magnitude, so
    // the magnitude rule is met while |F D_K − I| stays near |2 sin(φ/2)| of that phase.
    let modes = hingeless_modes();
    let bound = ErrorMetric::Magnitude;
    let spec = InverseFilterSpec::new(
        2,
        vec![0.5, 0.9],
        AlphaSpec::ErrorBound {
            bound: 0.05,
            metric: bound,
        },
        8,
        5000.0,
    );
    let f = spec.design(&modes).unwrap();
    let r = f.report();
    assert!(r
        .errors
        .iter()
        .all(|e| e.magnitude_error.abs() <= 0.05 + 1e-9));
    let worst = r
        .errors
        .iter()
        .map(|e| e.discrete_complex_error)
        .fold(0.0, f64::max);
    assert!(worst > 0.5, "{worst}");
    assert_eq!(r.warnings.len(), 1, "{:?}", r.warnings);
    assert!(
        r.warnings[0].contains("--metric complex"),
        "{}",
        r.warnings[0]
    );
    // A design whose complex errors are small is not doubted: one sensor at 0.8 R of the
    // articulated blade (its det D_K roots lie on the imaginary axis).
    let blade = bl_blade(1);
    let at = 0.8 * blade.radius;
    let spec = InverseFilterSpec::new(
        1,
        vec![at],
        AlphaSpec::ErrorBound {
            bound: 0.05,
            metric: bound,
        },
        8,
        4000.0,
    );
    let f = spec.design(&blade).unwrap();
    let worst = (f.report().errors.iter())
        .map(|e| e.discrete_complex_error)
        .fold(0.0, f64::max);
    assert_eq!(f.report().warnings.is_empty(), worst <= 0.1, "{worst}");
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
        for (a, b) in zip_eq(&sum, reference) {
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
    assert_eq!(err.to_string(), "sample rate 200 Hz is too low for the inverse-model filter: its fastest frequency, the highest harmonic H = 8, is 34.3775 Hz and at least 8 samples per period are needed, i.e. a sample rate of at least 275.0197 Hz");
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

#[test]
fn kalman_gains_solve_the_riccati_equation_of_the_double_integrator() {
    // Independent oracle: integrate Ṗ = AP + PAᵀ + G Q Gᵀ − P Cᵀ C P / Rv to steady state
    // (A = [[0, 1], [0, 0]], G = [0, 1]ᵀ, C = [1, 0]); the Kalman gain is L = P Cᵀ / Rv.
    let (q, rv) = (4.0e3, 2.0e-2);
    let mut p = [[1.0, 0.0], [0.0, 1.0]];
    let dt = 1e-5;
    for _ in 0..400_000 {
        let (p11, p12, p22) = (p[0][0], p[0][1], p[1][1]);
        let d11 = 2.0 * p12 - p11 * p11 / rv;
        let d12 = p22 - p11 * p12 / rv;
        let d22 = q - p12 * p12 / rv;
        p = [
            [p11 + dt * d11, p12 + dt * d12],
            [p12 + dt * d12, p22 + dt * d22],
        ];
    }
    let (l1, l2) = ObserverGains::kalman(q, rv);
    assert_relative_eq!(l1, p[0][0] / rv, max_relative = 1e-6);
    assert_relative_eq!(l2, p[0][1] / rv, max_relative = 1e-6);
}

#[test]
fn kinematic_observer_on_a_rigid_blade_converges_to_the_truth() {
    let blade = bl_blade(1);
    let r = blade.radius;
    let stations = vec![0.3 * r, 0.9 * r];
    let array = SensorArray::new(&blade, &stations).unwrap();
    let fs = 1000.0;
    let obs =
        KinematicObserverSpec::new(1, stations, ObserverGains::PerRev(vec![(3.0, 4.0)]), 4, fs)
            .design(&blade)
            .unwrap();
    // Thesis gains (3, 4) per rev: observer poles s̄² + 3s̄ + 4 = 0, |s̄| = 2 (bandwidth 2/rev).
    assert_relative_eq!(obs.gains()[0].0, 3.0 * 27.0, max_relative = 1e-14);
    assert_relative_eq!(obs.gains()[0].1, 4.0 * 27.0 * 27.0, max_relative = 1e-14);
    let m = motion(1, 4);
    let settle = 2000; // 8.6 revs: e^{−1.5 ψ} ≈ e^{−81} of the start-up transient left
    let total = settle + 10 * 233;
    let rec = m.sample(&array, fs, total);
    let mut est = obs.clone();
    let out = estimate_batch(&mut est, &rec.channel_slices(), &rec.azimuth);
    let amp = rec.position[0].iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let worst = (settle..total)
        .map(|t| (out.position[0][t] - rec.position[0][t]).abs())
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-3 * amp,
        "worst error {worst} against amplitude {amp}"
    );
    // More precisely: the steady state is the digital observer's response to the exact
    // (q_m, q̈_m) = (q, q̈) at every harmonic.
    let got = fit(&out.position[0][settle..], &rec.azimuth[settle..], 4);
    for (n, g) in got.iter().enumerate() {
        let w = n as f64 * 27.0;
        let d = obs.discrete_response(0, w);
        let predicted = (d[0] - d[1] * w * w) * m.harmonics[0][n];
        assert!(
            (g - predicted).norm() <= 1e-7 * m.harmonics[0][n].norm(),
            "harmonic {n}: {g} vs {predicted}"
        );
    }
}

#[test]
fn kinematic_observer_flexible_blade_least_squares_and_streaming_agree() {
    // Two modes from five sensors (least squares), thesis gains; streaming = batch = chunked.
    let blade = bl_blade(2);
    let r = blade.radius;
    let stations: Vec<f64> = [0.2, 0.4, 0.6, 0.8, 0.95].iter().map(|f| f * r).collect();
    let array = SensorArray::new(&blade, &stations).unwrap();
    let obs = KinematicObserverSpec::new(2, stations, ObserverGains::thesis(), 4, 6000.0)
        .design(&blade)
        .unwrap();
    let rec = motion(2, 4).sample(&array, 6000.0, 2500);
    assert_stream_batch_chunked(&obs, &rec);
    // With no spillover M⁺ a recovers (q, q̈) exactly at every sample.
    let mut est = obs.clone();
    let mut out = ModalEstimate::new(2);
    let a: Vec<f64> = rec.channels.iter().map(|c| c[1234]).collect();
    est.step(&a, rec.azimuth[1234], &mut out);
    let (mut q, mut qd, mut qdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    motion(2, 4).state(1234.0 / 6000.0, &mut q, &mut qd, &mut qdd);
    for j in 0..2 {
        assert_relative_eq!(est.measured()[2 * j], q[j], max_relative = 1e-9);
        assert_relative_eq!(est.measured()[2 * j + 1], qdd[j], max_relative = 1e-9);
    }
}

#[test]
fn kinematic_observer_bad_sensor_sets() {
    let blade = bl_blade(2);
    let r = blade.radius;
    let gains = ObserverGains::thesis();
    let err = KinematicObserverSpec::new(1, vec![0.5 * r, 0.5 * r], gains.clone(), 4, 1000.0)
        .design(&blade)
        .unwrap_err();
    assert_eq!(err.to_string(), "the modal sensitivity matrix of the sensors at [0.500, 0.500] R is singular (condition number inf): two sensors at one station, or a sensor at a node of a mode?");
    let err =
        KinematicObserverSpec::new(2, vec![0.5 * r, 0.7 * r, 0.9 * r], gains.clone(), 4, 1000.0)
            .design(&blade)
            .unwrap_err();
    assert_eq!(
        err.to_string(),
        "the kinematic observer needs at least 4 sensors for 2 modes, but 3 were given"
    );
    // Mode 2 gains (30, 10) per rev: s̄² + 30 s̄ + 10 has real poles s̄ = −15 ± √215 =
    // −0.34, −29.66 /rev; the fast one sets the rate: 8 × 29.66 × 27/2π = 1019.6 Hz needed.
    let err = KinematicObserverSpec::new(
        2,
        vec![0.2 * r, 0.5 * r, 0.7 * r, 0.9 * r],
        gains,
        4,
        1000.0,
    )
    .design(&blade)
    .unwrap_err();
    assert!(
        matches!(err, EstimateError::SampleRateTooLow { required, .. } if (required - 8.0 * (15.0 + 215f64.sqrt()) * 27.0 / std::f64::consts::TAU).abs() < 1e-6),
        "{err}"
    );
    // The message says what the fastest frequency is: here the observer's pole, not a harmonic.
    assert!(
        err.to_string()
            .contains("its fastest frequency, the magnitude |s| of the fastest observer pole, is"),
        "{err}"
    );
}

fn harmonic_estimates(est: &mut HarmonicEstimator, rec: &SampledMotion) -> HarmonicAnalysis {
    est.analyse(&rec.channel_slices(), &rec.azimuth)
}

#[test]
fn harmonic_estimator_recovers_harmonics_without_spillover() {
    // N = K, no noise: both arrangements recover every harmonic to 1e-9 (relative to the
    // largest), with the azimuth from the data (wrapped to [0, 2π)) or from the speed, and at a
    // sample rate that is not an integer number of samples per revolution.
    let blade = bl_blade(2);
    let r = blade.radius;
    let h = 4;
    let fs = 1000.0;
    let m = motion(2, h);
    for (arr, stations) in [
        (Arrangement::Inverse, vec![0.3 * r, 0.9 * r]),
        (
            Arrangement::Kinematic,
            vec![0.2 * r, 0.45 * r, 0.7 * r, 0.95 * r],
        ),
    ] {
        let array = SensorArray::new(&blade, &stations).unwrap();
        let mut rec = m.sample(&array, fs, 2400);
        for source in [AzimuthSource::Measured, AzimuthSource::Speed] {
            let mut spec = HarmonicEstimatorSpec::new(2, stations.clone(), arr, h, fs);
            spec.azimuth = source;
            let mut est = spec.design(&blade).unwrap();
            if source == AzimuthSource::Measured {
                rec.azimuth
                    .iter_mut()
                    .for_each(|p| *p = p.rem_euclid(std::f64::consts::TAU));
            }
            let res = harmonic_estimates(&mut est, &rec);
            assert_eq!(res.revolutions, 9);
            for j in 0..2 {
                for n in 0..=h {
                    let got = res.harmonics[j][n];
                    let want = m.harmonics[j][n];
                    assert!(
                        (Complex64::new(got.re, got.im) - want).norm() < 1e-9 * 0.05,
                        "{arr:?} {source:?} mode {j} n {n}: {got:?} vs {want}"
                    );
                }
            }
        }
        let est = HarmonicEstimatorSpec::new(2, stations.clone(), arr, h, fs)
            .design(&blade)
            .unwrap();
        assert_stream_batch_chunked(&est, &m.sample(&array, fs, 1500));
    }
}

#[test]
fn harmonic_estimator_streams_the_last_revolution() {
    let blade = bl_blade(1);
    let array = SensorArray::new(&blade, &[4.0]).unwrap();
    let m = motion(1, 3);
    let rec = m.sample(&array, 500.0, 800);
    let mut est = HarmonicEstimatorSpec::new(1, vec![4.0], Arrangement::Inverse, 3, 500.0)
        .design(&blade)
        .unwrap();
    let out = estimate_batch(&mut est, &rec.channel_slices(), &rec.azimuth);
    // ψ0 = 0.4: the first full revolution starts at ψ = 2π (k = 137) and ends at 4π (k = 253).
    let first = out.valid.iter().position(|v| *v).unwrap();
    assert_eq!(
        first,
        ((2.0 * std::f64::consts::TAU - 0.4) / 27.0 * 500.0).ceil() as usize
    );
    for k in first..800 {
        assert_relative_eq!(out.position[0][k], rec.position[0][k], epsilon = 1e-10);
        assert_relative_eq!(out.velocity[0][k], rec.velocity[0][k], epsilon = 1e-8);
    }
}

/// After a reset the harmonic estimator has no fit until a complete revolution has passed: an
/// output reused across the reset is zeroed (and invalid), not left holding the old fit.
#[test]
fn harmonic_estimator_output_is_zero_after_reset_until_a_revolution() {
    let blade = bl_blade(1);
    let array = SensorArray::new(&blade, &[4.0]).unwrap();
    let rec = motion(1, 3).sample(&array, 500.0, 400);
    let mut est = HarmonicEstimatorSpec::new(1, vec![4.0], Arrangement::Inverse, 3, 500.0)
        .design(&blade)
        .unwrap();
    let mut out = ModalEstimate::new(1);
    let row = |k: usize| [rec.channel_slices()[0][k]];
    for k in 0..400 {
        est.step(&row(k), rec.azimuth[k], &mut out);
    }
    assert!(out.valid && out.position[0] != 0.0);
    est.reset();
    est.step(&row(0), rec.azimuth[0], &mut out);
    assert!(!out.valid);
    assert_eq!((out.position[0], out.velocity[0]), (0.0, 0.0));
}

#[test]
fn harmonic_estimator_bias_is_the_spillover_matrix_times_the_spillover_harmonics() {
    // N = 4 > K = 2: the error of the harmonic estimator equals T(jnΩ) q_S,n to 1e-6 relative.
    use crate::spillover::{bias, inverse_spillover_matrix, kinematic_spillover_matrix};
    let blade = bl_blade(4);
    let r = blade.radius;
    let h = 4;
    let m = motion(4, h);
    for (arr, stations) in [
        (Arrangement::Inverse, vec![0.3 * r, 0.8 * r]),
        (
            Arrangement::Kinematic,
            vec![0.2 * r, 0.45 * r, 0.7 * r, 0.95 * r],
        ),
    ] {
        let array = SensorArray::new(&blade, &stations).unwrap();
        let rec = m.sample(&array, 1000.0, 2400);
        let mut est = HarmonicEstimatorSpec::new(2, stations.clone(), arr, h, 1000.0)
            .design(&blade.truncated(2).unwrap())
            .unwrap();
        let res = harmonic_estimates(&mut est, &rec);
        for n in 0..=h {
            let t = match arr {
                Arrangement::Inverse => inverse_spillover_matrix(&array, 2, n).unwrap(),
                Arrangement::Kinematic => kinematic_spillover_matrix(&array, 2, n).unwrap(),
            };
            let qs: Vec<Complex64> = (2..4).map(|s| m.harmonics[s][n]).collect();
            let b = bias(&t, &qs);
            for j in 0..2 {
                let got = Complex64::new(res.harmonics[j][n].re, res.harmonics[j][n].im)
                    - m.harmonics[j][n];
                assert!(
                    (got - b[j]).norm() <= 1e-6 * b[j].norm(),
                    "{arr:?} n {n} mode {j}: bias {got} vs T q_S {}",
                    b[j]
                );
            }
        }
    }
}

/// `x η_j'(x) − η_j(x)`: the 1/rev accelerometer response of mode `j` at radius `x` over
/// `R Ω²` (docs/model.md §2 at `s = jΩ`: `R η (−Ω² + Ω_j(x)²) = R Ω² (x η' − η)`), dimensionless.
fn one_per_rev_gain(shape: &crate::blade::ModeShape, x: f64) -> f64 {
    x * shape.slope(x) - shape.value(x)
}

#[test]
fn table_1_one_sensor_bias_on_a_simulated_rotor_is_the_closed_form_spillover() {
    // docs/model.md §3.3, paper Table 1: first-harmonic flapping from one sensor (K = 1, harmonic
    // inversion of the 1/rev acceleration) at 10% R and 90% R. The paper prints true
    // 0.6951 − 0.0234i, root 0.6904 + 0.0379i, tip 0.6717 − 2.3106i, but not its rotor nor its
    // bending amplitudes, so the table's numbers cannot be reproduced; what can be checked
    // independently is (1) the bias law behind the table on a real simulation, and (2) the
    // shape of the paper's numbers.
    //
    // (1) With K = 1 the estimate is β̂₁ = a₁ / D₁(jΩ) and a₁ = Σ_j D_j(jΩ) q_{j,1}, so the bias is
    // Σ_{s≥2} [g_s(x)/g_1(x)] q_{s,1} with g_j(x) = x η_j'(x) − η_j(x) (hand-derived from docs/model.md
    // §2; for a rigid flap g_1 = e/R: the 1/rev flapping is seen through the hinge offset only).
    // The simulator (strip aerodynamics, all 4 modes coupled, μ = 0.2, periodic start) supplies the
    // true harmonics q_{j,1} of every mode and the accelerometer signals; the harmonic estimator
    // runs on the time histories. Nothing here is fitted to the paper.
    use crate::scenario::Config;
    use crate::sim::{MeasurementSpec, MemorySink, Simulation};
    use crate::spillover::inverse_spillover_matrix;
    let mut setup = Config::preset("bittanti-lovera").unwrap().check().unwrap();
    let r = setup.rotor.radius();
    let omega = setup.rotor.speed();
    let stations = [0.1 * r, 0.9 * r];
    setup.flight.advance_ratio = 0.2;
    setup.sensors = stations.to_vec();
    setup.simulation.duration = 2.0;
    setup.simulation.rate = 1000.0;
    setup.simulation.pitch.clear();
    setup.simulation.measurement = MeasurementSpec::default();
    setup.simulation.initial.periodic = true;
    let n_states = setup.rotor.blades() * setup.blade.mode_count();
    setup.simulation.initial.q = vec![0.0; n_states];
    setup.simulation.initial.qd = vec![0.0; n_states];
    let mut sim = Simulation::new(&setup).unwrap();
    let mut sink = MemorySink::new(sim.columns());
    sim.run(&mut sink, &mut |_| {}).unwrap();
    let psi = sink.column("azimuth_rad").unwrap();
    let modes = setup.blade.modes_at(omega).unwrap();
    let n_modes = modes.count();
    assert_eq!(n_modes, 4);
    let q1: Vec<Complex64> = (1..=n_modes)
        .map(|j| fit(&sink.column(&format!("b1_q{j}")).unwrap(), &psi, 8)[1])
        .collect();
    let flap = modes.truncated(1).unwrap();
    let mut errors = Vec::new();
    for (i, &x) in stations.iter().enumerate() {
        let acc = sink.column(&format!("b1_acc{}_mps2", i + 1)).unwrap();
        let mut est = HarmonicEstimatorSpec::new(1, vec![x], Arrangement::Inverse, 3, 1000.0)
            .design(&flap)
            .unwrap();
        let h = est.analyse(&[&acc], &psi).harmonics[0][1];
        let error = Complex64::new(h.re, h.im) - q1[0];
        let g1 = one_per_rev_gain(&modes.modes[0].shape, x);
        let gains: Vec<f64> = (1..n_modes)
            .map(|s| one_per_rev_gain(&modes.modes[s].shape, x) / g1)
            .collect();
        // The library's spillover matrix is the same closed form.
        let array = SensorArray::new(&modes, &[x]).unwrap();
        let t = inverse_spillover_matrix(&array, 1, 1).unwrap();
        assert_eq!(t.ncols(), gains.len());
        for (s, g) in gains.iter().enumerate() {
            assert!(
                (t[(0, s)] - g).norm() <= 1e-9 * g.abs(),
                "x = {x}: T[{s}] = {} vs closed form {g}",
                t[(0, s)]
            );
        }
        let predicted: Complex64 = (1..n_modes).map(|s| gains[s - 1] * q1[s]).sum();
        eprintln!(
            "Table 1 at x/R = {:.1}: truth {:.5}, estimate {:.5}, error {error:.3e}, closed-form bias {predicted:.3e}, gains {gains:.3?}",
            x / r,
            q1[0],
            Complex64::new(h.re, h.im)
        );
        // Observed 2e-6 (root) and 2e-7 (tip) of the bias; the truth's harmonic fit over a
        // record of 8.6 revolutions (not whole ones) is what is left. With a 3-harmonic fit
        // the leakage of the higher harmonics gives 3e-5.
        assert!(
            (error - predicted).norm() <= 1e-5 * predicted.norm(),
            "x = {x}: error {error} vs closed-form bias {predicted}"
        );
        errors.push(error);
    }
    // (2) The paper's numbers: its tip/root error ratio is −37.1 + 3.2i, real and negative to
    // within 5°: the two biases are in opposite phase, as real 1/rev gains of opposite sign give
    // (undamped bending modes; here the first bending gain is −2.0 at 10% R and +69 at 90% R).
    // The ratio depends on the shapes and stations, not on the flight condition's amplitudes,
    // so a rotor of the same kind (articulated, uniform blade, small offset) must come close;
    // the paper's rotor is not given, so it is checked to a factor 1.5 in size and 10° in phase.
    // (Measured: −32.5 + 1.1i.)
    let paper = (Complex64::new(0.6717, -2.3106) - Complex64::new(0.6951, -0.0234))
        / (Complex64::new(0.6904, 0.0379) - Complex64::new(0.6951, -0.0234));
    assert!((paper.norm() - 37.2).abs() < 0.1, "{paper}");
    assert!((paper.arg().abs() - std::f64::consts::PI).abs() < 5f64.to_radians());
    let ours = errors[1] / errors[0];
    eprintln!("tip/root error ratio: simulated {ours:.2}, paper {paper:.2}");
    let size = ours.norm() / paper.norm();
    assert!((1.0 / 1.5..1.5).contains(&size), "{ours} vs paper {paper}");
    assert!(
        (ours.arg() - paper.arg()).abs() < 10f64.to_radians()
            || (ours.arg() - paper.arg()).abs() > 350f64.to_radians(),
        "{ours} vs paper {paper}"
    );
}

/// The blade with each bending shape replaced by its least-squares fit with powers ξ, ξ² on 41
/// points (the paper's "low-order polynomial fits"; the true shapes are odd polynomials up to
/// ξ³, ξ⁵), rescaled to η(R) = 1.
fn fitted_blade(truth: &crate::blade::BladeModes) -> crate::blade::BladeModes {
    use crate::blade::{ModeShape, ShapeCurve};
    let mut b = truth.clone();
    for m in b.modes.iter_mut().skip(1) {
        let xi: Vec<f64> = (0..41).map(|i| i as f64 / 40.0).collect();
        let a = nalgebra::DMatrix::from_fn(41, 2, |i, p| xi[i].powi(p as i32 + 1));
        let y = nalgebra::DVector::from_iterator(41, xi.iter().map(|x| m.shape.eval_span(*x)[0]));
        let c = a.svd(true, true).solve(&y, 1e-14).unwrap();
        let tip: f64 = c.iter().sum();
        m.shape = ModeShape::new(
            ShapeCurve::Polynomial {
                powers: vec![1, 2],
                coefficients: c.iter().map(|v| v / tip).collect(),
            },
            truth.root,
            truth.radius,
        );
    }
    b
}

#[test]
fn robustness_of_the_inverse_filter_to_shape_fits_and_station_errors() {
    // K = 2 (rigid flap + first bending, whose shape the fit changes), N = 3 true modes.
    use crate::spillover::filter_spillover_matrix;
    let truth = bl_blade(3);
    let r = truth.radius;
    let xs = [0.25 * r, 0.85 * r];
    let array = SensorArray::new(&truth, &xs).unwrap();
    let fs = 27.0 / std::f64::consts::TAU * 128.0;
    let spec = |d: f64| {
        InverseFilterSpec::new(
            2,
            vec![xs[0] + d, xs[1] + d],
            AlphaSpec::Given(0.4 * 27.0),
            4,
            fs,
        )
    };
    let m = motion(3, 4);
    let settle = 128 * 30;
    let reference_filter = spec(0.0).design(&truth).unwrap();
    let reference = evaluate(&mut reference_filter.clone(), &array, &m, fs, settle, 4, 4);
    let fitted = fitted_blade(&truth);
    for (name, nominal_filter) in [
        ("shape fit", spec(0.0).design(&fitted).unwrap()),
        ("stations +0.02R", spec(0.02 * r).design(&truth).unwrap()),
        ("stations +0.01R", spec(0.01 * r).design(&truth).unwrap()),
    ] {
        let nominal = evaluate(&mut nominal_filter.clone(), &array, &m, fs, settle, 4, 4);
        // The nominal filter's steady-state error is predicted by its own response on the true
        // sensors: (F_d D_true,K − I) q_K + F_d D_true,S q_S.
        for n in 1..=4 {
            let w = n as f64 * 27.0;
            let dk = array.polynomial_matrix(Complex64::new(0.0, w), 0..2);
            let fd = nominal_filter.discrete_response(w).rows(0, 2).into_owned();
            let t = filter_spillover_matrix(&nominal_filter, &array, n, true);
            let qk = nalgebra::DVector::from_iterator(2, (0..2).map(|j| m.harmonics[j][n]));
            let qs = nalgebra::DVector::from_element(1, m.harmonics[2][n]);
            let predicted =
                (&fd * &dk - nalgebra::DMatrix::<Complex64>::identity(2, 2)) * &qk + &t * &qs;
            for j in 0..2 {
                let got = Complex64::new(
                    nominal.harmonic_errors[j][n].re,
                    nominal.harmonic_errors[j][n].im,
                );
                assert!(
                    (got - predicted[j]).norm() <= 1e-3 * predicted[j].norm(),
                    "{name} n {n} mode {j}: {got} vs {}",
                    predicted[j]
                );
            }
        }
        let rep = RobustnessReport::new(nominal, reference.clone());
        eprintln!(
            "robustness, {name}: RMS q1 {:.4e} (true-designed {:.4e}, ratio {:.3}), q2 {:.4e} ({:.4e}, ratio {:.3})",
            rep.nominal.rms[0], rep.reference.rms[0], rep.rms_ratio[0], rep.nominal.rms[1], rep.reference.rms[1], rep.rms_ratio[1]
        );
        assert!(
            rep.rms_ratio.iter().all(|v| v.is_finite())
                && rep.rms_ratio.iter().any(|v| (v - 1.0).abs() > 1e-3),
            "{name}: no change at all?"
        );
    }
}

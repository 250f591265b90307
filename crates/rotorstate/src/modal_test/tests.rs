//! Impact tests on synthetic hits of a known 2-mode cantilever beam (docs/model.md §7).

use super::*;
use crate::blade::FitOptions;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use std::f64::consts::PI;

const FS: f64 = 512.0;
const N: usize = 8192; // 16 s
const PULSE: f64 = 0.01; // half-sine duration, s
const ZETA: f64 = 0.02;
const FREQ: [f64; 2] = [2.34, 15.62];
const STATIONS: [f64; 8] = [0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875, 1.0];

/// Thesis (prdl preset) polynomials, powers 2..5, scaled to η(1) = 1.
fn thesis_shape(mode: usize, xi: f64) -> f64 {
    let c: [[f64; 4]; 2] = [
        [0.0335, 3.925, -4.914, 1.903],
        [-11.878, 16.261, 2.934, -6.360],
    ];
    let eval = |x: f64| -> f64 {
        c[mode]
            .iter()
            .enumerate()
            .map(|(k, ck)| ck * x.powi(k as i32 + 2))
            .sum()
    };
    eval(xi) / eval(1.0)
}

/// Analytic uniform-cantilever shapes, scaled to η(1) = 1.
fn cantilever_shape(mode: usize, xi: f64) -> f64 {
    let bl: f64 = [1.875_104_068_711_961, 4.694_091_132_974_175][mode];
    let sigma = (bl.cosh() + f64::cos(bl)) / (bl.sinh() + f64::sin(bl));
    let phi = |x: f64| {
        let b = bl * x;
        b.cosh() - b.cos() - sigma * (b.sinh() - b.sin())
    };
    phi(xi) / phi(1.0)
}

/// Modal displacement and velocity of `q̈ + 2ζω q̇ + ω² q = F(t)` for a half-sine pulse
/// `a sin(π (t − t0)/PULSE)` on `[t0, t0 + PULSE]`: Duhamel's integral by Simpson's rule while
/// the pulse lasts, the exact free response after it.
fn modal_state(omega: f64, t0: f64, amp: f64, t: f64) -> (f64, f64) {
    let sig = ZETA * omega;
    let wd = omega * (1.0 - ZETA * ZETA).sqrt();
    let force = |s: f64| amp * (PI * s / PULSE).sin();
    let duhamel = |tau_end: f64| -> (f64, f64) {
        let m = 200;
        let h = tau_end / m as f64;
        let (mut q, mut v) = (0.0, 0.0);
        for i in 0..=m {
            let s = i as f64 * h;
            let w = if i == 0 || i == m {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let tau = tau_end - s;
            let e = (-sig * tau).exp();
            q += w * force(s) * e * (wd * tau).sin() / wd;
            v += w * force(s) * e * ((wd * tau).cos() - sig / wd * (wd * tau).sin());
        }
        (q * h / 3.0, v * h / 3.0)
    };
    let tau = t - t0;
    if tau <= 0.0 {
        (0.0, 0.0)
    } else if tau <= PULSE {
        duhamel(tau)
    } else {
        let (q0, v0) = duhamel(PULSE);
        let d = tau - PULSE;
        let e = (-sig * d).exp();
        let b = (v0 + sig * q0) / wd;
        let q = e * (q0 * (wd * d).cos() + b * (wd * d).sin());
        let v = e
            * ((-sig) * (q0 * (wd * d).cos() + b * (wd * d).sin())
                + (-q0 * wd * (wd * d).sin() + b * wd * (wd * d).cos()));
        (q, v)
    }
}

/// One hit at `xi` with pulses `(t0, amplitude)`, accelerometer at the tip (η_ref = 1), unit
/// modal masses; seeded Gaussian noise of `noise` times each channel's peak.
fn hit(
    xi: f64,
    shape: fn(usize, f64) -> f64,
    pulses: &[(f64, f64)],
    noise: f64,
    seed: u64,
) -> HitRecord {
    let mut force = vec![0.0; N];
    let mut response = vec![0.0; N];
    for i in 0..N {
        let t = i as f64 / FS;
        for &(t0, amp) in pulses {
            let tau = t - t0;
            let f = if (0.0..=PULSE).contains(&tau) {
                amp * (PI * tau / PULSE).sin()
            } else {
                0.0
            };
            force[i] += f;
            for r in 0..2 {
                let omega = 2.0 * PI * FREQ[r];
                let (q, v) = modal_state(omega, t0, amp, t);
                let qdd = f - 2.0 * ZETA * omega * v - omega * omega * q;
                response[i] += shape(r, 1.0) * shape(r, xi) * qdd;
            }
        }
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let unit = Normal::new(0.0, 1.0).unwrap();
    let (pf, pr) = (peak(&force), peak(&response));
    for i in 0..N {
        force[i] += noise * pf * unit.sample(&mut rng);
        response[i] += noise * pr * unit.sample(&mut rng);
    }
    HitRecord {
        station: xi,
        label: 0,
        force,
        response,
    }
}

fn peak(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

fn mac(a: &[f64], b: &[f64]) -> f64 {
    let ab: f64 = crate::testing::zip_eq(a, b).map(|(x, y)| x * y).sum();
    let aa: f64 = a.iter().map(|x| x * x).sum();
    let bb: f64 = b.iter().map(|x| x * x).sum();
    ab * ab / (aa * bb)
}

fn options() -> ImpactOptions {
    ImpactOptions {
        exp_window: 4.0,
        ..ImpactOptions::new(FS)
    }
}

/// Three hits per station, the second hit at station 4 a double hit and the third at station 6
/// clipped at 60% of its peak response.
fn beam_test(shape: fn(usize, f64) -> f64) -> Vec<HitRecord> {
    let mut hits = Vec::new();
    for (s, &xi) in STATIONS.iter().enumerate() {
        for k in 0..3 {
            let amp = [80.0, 100.0, 120.0][k];
            let seed = 100 * s as u64 + k as u64;
            let mut h = if s == 3 && k == 1 {
                hit(xi, shape, &[(0.05, amp), (0.16, 0.5 * amp)], 0.003, seed)
            } else {
                hit(xi, shape, &[(0.05, amp)], 0.003, seed)
            };
            if s == 5 && k == 2 {
                let clip = 0.6 * peak(&h.response);
                for v in &mut h.response {
                    *v = v.clamp(-clip, clip);
                }
            }
            h.label = k + 1;
            hits.push(h);
        }
    }
    hits
}

/// The thesis's F-test (§3.4, docs/model.md §1.4) recomputed independently of `fit_shape`: least
/// squares on powers `ξ², …, ξ^p` by SVD, `V_n` the residual sum of squares with `n`
/// coefficients, `F = ((V_{n−1} − V_n)/V_n)(N − n)/1`; the order rises while `F ≥ 4.7`. (The
/// thesis writes `n_i = order + 1`, the parameter count of a full polynomial; its fits have no
/// constant or linear term, so the count of fitted coefficients is the `n` of the F
/// distribution. With the literal `order + 1`, `N − n` is 2 smaller and every F is smaller.)
fn assert_f_test_follows_the_thesis(eta: &[f64], fit: &crate::blade::ShapeFit) {
    let n_points = STATIONS.len();
    assert_eq!(eta.len(), n_points);
    let rss = |n: usize| -> f64 {
        let a = nalgebra::DMatrix::from_fn(n_points, n, |i, p| STATIONS[i].powi(p as i32 + 2));
        let y = nalgebra::DVector::from_column_slice(eta);
        let c = a.clone().svd(true, true).solve(&y, 1e-14).unwrap();
        (&a * c - y).norm_squared()
    };
    let mut expected_order = None;
    for (k, step) in fit.table.iter().enumerate() {
        let n = k + 1;
        assert_eq!(step.coefficients, n);
        let v = rss(n);
        assert!(
            (step.residual_sum_squares - v).abs() <= 1e-9 * v.max(1e-30),
            "n = {n}: V {} vs {v}",
            step.residual_sum_squares
        );
        if n > 1 {
            let f = (rss(n - 1) - v) / v * (n_points - n) as f64;
            let got = step.f_statistic.unwrap();
            assert!((got - f).abs() <= 1e-6 * f.abs(), "n = {n}: F {got} vs {f}");
            if f < crate::blade::fit::THESIS_CRITICAL_F && expected_order.is_none() {
                expected_order = Some(n as i32); // the order of n − 1 coefficients: 2 + n − 2
            }
        }
    }
    // Stopped at the first F below 4.7, keeping the previous order; else the highest tried.
    let expected = expected_order.unwrap_or(fit.table.len() as i32 + 1);
    assert_eq!(fit.order, expected, "{:?}", fit.table);
}

#[test]
fn thesis_polynomial_beam_frequencies_shapes_checks_and_f_test() {
    let hits = beam_test(thesis_shape);
    let result = process_impact_test(&hits, &options()).unwrap();
    // Checks: exactly the double hit and the clipped hit are flagged and left out.
    let flagged: Vec<(usize, String)> = result
        .hits
        .iter()
        .filter_map(|c| c.reason().map(|r| (c.hit, r)))
        .collect();
    assert_eq!(flagged.len(), 2, "{flagged:?}");
    assert_eq!(flagged[0].0, 11);
    assert!(
        flagged[0].1.starts_with("double hit (second pulse at 0.16"),
        "{flagged:?}"
    );
    assert_eq!(flagged[1].0, 18);
    assert!(
        flagged[1].1.starts_with("overload on response"),
        "{flagged:?}"
    );
    let used: Vec<usize> = result.stations.iter().map(|s| s.hits_used).collect();
    assert_eq!(used, [3, 3, 3, 2, 3, 2, 3, 3]);
    assert_eq!(result.modes.len(), 2);
    for (r, m) in result.modes.iter().enumerate() {
        let err = (m.frequency - FREQ[r]).abs() / FREQ[r];
        assert!(
            err < 0.005,
            "mode {}: {} Hz, error {err}",
            r + 1,
            m.frequency
        );
        let truth: Vec<f64> = STATIONS.iter().map(|&x| thesis_shape(r, x)).collect();
        let mac_value = mac(&m.shape, &truth);
        assert!(mac_value > 0.99, "mode {}: MAC {mac_value}", r + 1);
        assert!((m.shape[7] - 1.0).abs() < 1e-12);
        // The true shapes are the thesis's 5th-order polynomials and the F-test picks 5 on
        // both exact shapes, and on mode 2's measured shape (the thesis's order). Mode 1's
        // measured shape stops at 2: see `regression_pin_mode_1_measured_shape_stops_at_order_2`.
        // Here: the F statistics and the stopping rule against an independent computation of
        // the thesis's formula.
        let exact = crate::blade::fit_shape(&STATIONS, &truth, &Default::default()).unwrap();
        assert_eq!(exact.order, 5, "{:?}", exact.table);
        assert_f_test_follows_the_thesis(&m.shape, &m.fit);
        if r == 1 {
            assert_eq!(m.fit.order, 5, "mode 2: {:?}", m.fit.table);
        }
        let fitted: Vec<f64> = STATIONS.iter().map(|&x| m.fit.eval(x)).collect();
        assert!(mac(&fitted, &truth) > 0.99);
        let z = m.damping_ratio.unwrap();
        assert!((z - ZETA).abs() < 0.005, "mode {}: damping {z}", r + 1);
    }
}

/// REGRESSION PIN, not a reference: no independent value exists for what the thesis's F-test
/// gives on these synthetic measurements. The thesis fitted order 5 to its own measured mode 1;
/// here, at 8 stations, the exact thesis shape's ξ³ step has F = 4.713 against the critical 4.7,
/// so a shape error of 0.3% (mode 2's residual and the noise) makes it F ≈ 4.57 (4.67 before the
/// pre-trigger offsets were removed, which takes the noise's pre-trigger mean out too) and the
/// test stops at order 2. The F-test itself is checked against the thesis's formula in
/// `thesis_polynomial_beam_frequencies_shapes_checks_and_f_test`; this pins the outcome so that a
/// change in the processing chain (shape extraction, noise, stations) shows up, and checks that
/// the order-2 fit still matches the true shape.
#[test]
fn regression_pin_mode_1_measured_shape_stops_at_order_2() {
    let hits = beam_test(thesis_shape);
    let result = process_impact_test(&hits, &options()).unwrap();
    let m = &result.modes[0];
    let steps: Vec<f64> = m.fit.table.iter().filter_map(|s| s.f_statistic).collect();
    assert!(
        (4.52..4.62).contains(&steps[0]),
        "ξ³ step F = {} (pinned ≈ 4.57)",
        steps[0]
    );
    assert_eq!(m.fit.order, 2, "{:?}", m.fit.table);
    let truth: Vec<f64> = STATIONS.iter().map(|&x| thesis_shape(0, x)).collect();
    let fitted: Vec<f64> = STATIONS.iter().map(|&x| m.fit.eval(x)).collect();
    assert!(mac(&fitted, &truth) > 0.99);
}

#[test]
fn analytic_cantilever_shapes_mac() {
    let hits: Vec<HitRecord> = STATIONS
        .iter()
        .enumerate()
        .map(|(s, &xi)| hit(xi, cantilever_shape, &[(0.05, 100.0)], 0.003, 7 + s as u64))
        .collect();
    let result = process_impact_test(&hits, &options()).unwrap();
    for (r, m) in result.modes.iter().enumerate() {
        assert!(
            (m.frequency - FREQ[r]).abs() / FREQ[r] < 0.005,
            "{}",
            m.frequency
        );
        let truth: Vec<f64> = STATIONS.iter().map(|&x| cantilever_shape(r, x)).collect();
        assert!(mac(&m.shape, &truth) > 0.99);
        let fitted: Vec<f64> = STATIONS.iter().map(|&x| m.fit.eval(x)).collect();
        assert!(mac(&fitted, &truth) > 0.99);
        // Mode 2 of a cantilever changes sign along the span (node near ξ = 0.78).
        if r == 1 {
            assert!(m.shape[4] < 0.0 && m.shape[7] > 0.0);
        }
    }
}

#[test]
fn blade_shape_toml_is_a_modal_blade_configuration() {
    let hits: Vec<HitRecord> = STATIONS
        .iter()
        .enumerate()
        .map(|(s, &xi)| hit(xi, thesis_shape, &[(0.05, 100.0)], 0.003, 40 + s as u64))
        .collect();
    let result = process_impact_test(&hits, &options()).unwrap();
    let shapes = blade_shape_toml(&result);
    // Replace the prdl preset's shapes by ours.
    let preset = crate::scenario::preset_text("prdl").unwrap();
    let start = preset.find("[[blade.shape]]").unwrap();
    let end = preset.find("[sensors]").unwrap();
    let text = format!("{}{}\n{}", &preset[..start], shapes, &preset[end..]);
    let setup = crate::scenario::Config::from_toml(&text)
        .unwrap()
        .check()
        .unwrap();
    let modes = setup.blade.modes_at(0.0).unwrap();
    for r in 0..2 {
        let f = modes.modes[r].nonrotating_frequency / (2.0 * PI);
        assert!((f - result.modes[r].frequency).abs() < 1e-3, "{f}");
        let tip = modes.modes[r].shape.eval_span(1.0)[0];
        let fitted_tip = result.modes[r].fit.eval(1.0);
        assert!((tip - fitted_tip).abs() < 1e-5, "{tip} vs {fitted_tip}");
    }
}

#[test]
fn bad_input_has_exact_messages() {
    // Records of 5 samples: a force window of 2 samples fits in them.
    let o = ImpactOptions {
        force_window: 2.0 / FS,
        ..options()
    };
    let good = |xi: f64| HitRecord {
        station: xi,
        label: 1,
        force: vec![0.0, 1.0, 0.0, 0.0, 0.0],
        response: vec![0.0; 5],
    };
    let msg = |hits: &[HitRecord]| process_impact_test(hits, &o).unwrap_err().to_string();
    assert_eq!(
        msg(&[]),
        "no hits: an impact test needs at least one force and response record"
    );
    let mut short = good(0.5);
    short.response.pop();
    assert_eq!(
        msg(&[short]),
        "hit 1 at ξ = 0.5: force has 5 samples but response has 4: they must be sampled together"
    );
    let mut other = good(0.75);
    other.force.push(0.0);
    other.response.push(0.0);
    assert_eq!(
        msg(&[good(0.5), other]),
        "hit 2 at ξ = 0.75: 6 samples but hit 1 has 5: every record must have the same length"
    );
    let mut nan = good(0.5);
    nan.response[2] = f64::NAN;
    assert_eq!(
        msg(&[nan]),
        "hit 1 at ξ = 0.5: response sample 3 is NaN: records must be finite"
    );
    assert_eq!(
        msg(&[good(0.5), good(1.2)]),
        "hit 2: station ξ = 1.2 is outside [0, 1]"
    );
    assert_eq!(
        msg(&[good(0.5), good(0.75)]),
        "2 impact station(s): at least 3 are needed to fit mode shapes"
    );
    let bad = ImpactOptions {
        exp_window: 0.0,
        ..o
    };
    assert_eq!(
        process_impact_test(&[good(0.5)], &bad)
            .unwrap_err()
            .to_string(),
        "exp_window = 0 s must be finite and positive"
    );
    let message = |bad: ImpactOptions| {
        process_impact_test(&[good(0.5), good(0.75), good(1.0)], &bad)
            .unwrap_err()
            .to_string()
    };
    // 5 samples at 512 Hz are 0.009765625 s.
    assert_eq!(
        message(ImpactOptions {
            force_window: 1e300,
            ..o
        }),
        "force_window = 1e300 s must be shorter than the record (0.009765625 s, 5 samples)"
    );
    for f in [f64::NAN, 0.0, -1.0] {
        assert_eq!(
            message(ImpactOptions {
                max_frequency: Some(f),
                ..o
            }),
            format!("max_frequency = {f} Hz must be finite and above min_frequency = 0 Hz")
        );
    }
    // The shape fit's own limit, MAX_POWER = 12.
    assert_eq!(
        message(ImpactOptions {
            fit: FitOptions {
                max_power: 13,
                ..o.fit
            },
            ..o
        }),
        "shape fit: max_power = 13 must be between first_power = 2 and 12"
    );
}

#[test]
fn full_scale_overload_and_single_pulse_checks() {
    let mut h = hit(0.5, thesis_shape, &[(0.05, 100.0)], 0.003, 3);
    let peak_response = peak(&h.response);
    let mut hits = vec![h.clone()];
    h.station = 0.75;
    hits.push(h.clone());
    h.station = 1.0;
    hits.push(h);
    let o = ImpactOptions {
        response_full_scale: Some(0.9 * peak_response),
        ..options()
    };
    let err = process_impact_test(&hits, &o).unwrap_err().to_string();
    assert_eq!(
        err,
        "station ξ = 0.5 has no usable hit (every hit there was flagged)"
    );
    // Above the peak nothing is flagged; a single pulse is never a double hit.
    let o = ImpactOptions {
        response_full_scale: Some(1.01 * peak_response),
        force_full_scale: Some(1000.0),
        ..options()
    };
    let result = process_impact_test(&hits, &o).unwrap();
    assert!(result.hits.iter().all(|c| c.used()), "{:?}", result.hits);
}

#[test]
fn asking_for_more_modes_than_resonances_is_an_error_not_noise_peaks() {
    // The thesis beam has two modes in band (the first test above finds them); noise ripples
    // used to fill a request for fifty with 48 "modes".
    let hits = beam_test(thesis_shape);
    let o = ImpactOptions {
        modes: 50,
        ..options()
    };
    let err = process_impact_test(&hits, &o).unwrap_err().to_string();
    assert!(err.contains("modes = 50 asked for"), "{err}");
    // The old criterion (any local maximum) had far more than 50 candidates here.
    let maxima: usize = err
        .split("(of ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap();
    assert!(maxima >= 50, "{err}");
    // "modes = 50 asked for, but N resonance(s) …"
    let resonances: usize = err
        .split("but ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap();
    assert!((2..50).contains(&resonances), "{err}");
}

/// 2000 samples at 1 kHz are 2 s: τ = 0.5 s, a quarter of the record; no hits give the
/// smallest positive τ.
#[test]
fn default_exp_window_is_a_quarter_of_the_record() {
    let hit = HitRecord {
        station: 1.0,
        label: 1,
        force: vec![0.0; 2000],
        response: vec![0.0; 2000],
    };
    approx::assert_relative_eq!(default_exp_window(&[hit], 1000.0), 0.5);
    assert_eq!(
        default_exp_window(&[], 1000.0).to_bits(),
        f64::MIN_POSITIVE.to_bits()
    );
}

/// A sensor's DC level is a pre-trigger offset, not a response: with 52.9 added to every
/// response and 1.5 N to every force, the frequencies, damping and shapes are those of the
/// offset-free test (both remove the same pre-trigger means, which differ by exactly the
/// offsets), the offsets are reported, and H1 at 0 Hz is that of the offset-free test: near the
/// accelerance's physical 0 (an accelerometer that starts and ends at rest has no DC response;
/// the exponential window leaves about 1 % of the peak), where the offset alone would make it
/// 52.9 Σ w_exp / F(0), thousands of times the peak.
#[test]
fn a_pre_trigger_offset_is_removed_before_the_spectra() {
    let clean = beam_test(thesis_shape);
    let offset: Vec<HitRecord> = clean
        .iter()
        .map(|h| HitRecord {
            force: h.force.iter().map(|f| f + 1.5).collect(),
            response: h.response.iter().map(|y| y + 52.9).collect(),
            ..h.clone()
        })
        .collect();
    let a = process_impact_test(&clean, &options()).unwrap();
    let b = process_impact_test(&offset, &options()).unwrap();
    for (ma, mb) in crate::testing::zip_eq(&a.modes, &b.modes) {
        assert!((ma.frequency - mb.frequency).abs() < 1e-9 * ma.frequency);
        for (sa, sb) in ma.shape.iter().zip(&mb.shape) {
            assert!((sa - sb).abs() < 1e-9, "{sa} against {sb}");
        }
    }
    let used = b.hits.iter().find(|c| c.used()).unwrap();
    assert!(
        (used.response_offset - 52.9).abs() < 0.1,
        "{}",
        used.response_offset
    );
    assert!(
        (used.force_offset - 1.5).abs() < 0.1,
        "{}",
        used.force_offset
    );
    for (sa, sb) in crate::testing::zip_eq(&a.stations, &b.stations) {
        let peak = sa.h1.iter().map(|h| h.norm()).fold(0.0, f64::max);
        assert!(
            (sb.h1[0] - sa.h1[0]).norm() < 1e-9 * peak,
            "ξ = {}",
            sb.station
        );
        assert!(
            sa.h1[0].norm() < 0.03 * peak,
            "ξ = {}: |H1(0)| = {}, peak {peak}",
            sa.station,
            sa.h1[0].norm()
        );
    }
}

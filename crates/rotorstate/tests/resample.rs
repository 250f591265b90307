//! Resampling a record (`spectral::ResampleSpec`, docs/model.md §7.6) against scipy.signal —
//! `sosfiltfilt(butter(...), padtype=None)` then 3-point Lagrange interpolation
//! (tests/data/resample_refs.json, made by peers/make_resample_refs.py) — and against the
//! analytic response of the zero-phase filter, `|H(e^{jωT})|²` with no phase.

use std::f64::consts::{PI, TAU};

use approx::assert_relative_eq;
use rotorstate::lti::Butterworth;
use rotorstate::record::{Record, Series};
use rotorstate::spectral::{ResampleSpec, SpectralError};
use serde_json::Value;

const REFS: &str = include_str!("data/resample_refs.json");

fn record(fs: f64, columns: Vec<(&str, Vec<f64>)>) -> Record {
    let n = columns[0].1.len();
    let mut series = vec![Series::new(
        "time_s",
        (0..n).map(|i| i as f64 / fs).collect(),
    )];
    series.extend(columns.into_iter().map(|(name, v)| Series::new(name, v)));
    Record::new(series).unwrap()
}

#[test]
fn a_resampled_signal_equals_scipy_sosfiltfilt_then_lagrange() {
    let refs: Value = serde_json::from_str(REFS).unwrap();
    for c in refs["cases"].as_array().unwrap() {
        let fs = c["fs"].as_f64().unwrap();
        let x: Vec<f64> = serde_json::from_value(c["x"].clone()).unwrap();
        let want: Vec<f64> = serde_json::from_value(c["y"].clone()).unwrap();
        let spec = ResampleSpec {
            rate_hz: c["rate"].as_f64().unwrap(),
            cutoff_hz: c["cutoff"].as_f64(),
            order: c["order"].as_u64().unwrap() as usize,
        };
        let out = spec.run(&record(fs, vec![("x", x)])).unwrap();
        let got = out.record.column("x").unwrap();
        assert_eq!(got.len(), want.len(), "rows of case {spec:?}");
        assert_eq!(out.report.rows_out, want.len());
        // Two recursive passes of a few thousand samples in double precision: rounding of the
        // order of 1e-13 of the unit amplitude.
        for (i, (g, w)) in got.iter().zip(&want).enumerate() {
            assert!((g - w).abs() < 1e-10, "{spec:?} row {i}: {g} vs scipy {w}");
        }
        let t = out.record.column("time_s").unwrap();
        for (m, v) in t.iter().enumerate() {
            assert_relative_eq!(*v, m as f64 / spec.rate_hz, epsilon = 1e-12);
        }
    }
}

#[test]
fn a_tone_keeps_the_zero_phase_gain_and_the_azimuth_and_flags_are_carried() {
    // 500 Hz → 175 Hz, default filter (order 4 at 70 Hz). A 12 Hz tone comes out as
    // |H(12 Hz)|² sin(2π 12 t) with no lag; the interpolation's error bound is
    // h³ max|x'''| / (9√3) = (2π·12/500)³ / 15.6 ≈ 2e-4 of the amplitude (h one input sample).
    // The ends are left out: each pass starts settled on a constant, not on the tone.
    let (fs, f, n) = (500.0, 12.0, 3001);
    let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
    let tone: Vec<f64> = t.iter().map(|t| (TAU * f * t).sin()).collect();
    let speed = 27.0;
    let psi: Vec<f64> = t
        .iter()
        .map(|t| (speed * t + 0.3).rem_euclid(TAU))
        .collect();
    let valid: Vec<f64> = (0..n).map(|i| if i < 1000 { 0.0 } else { 1.0 }).collect();
    let r = record(
        fs,
        vec![
            ("b1_q1_est", tone),
            ("azimuth_rad", psi),
            ("b1_valid", valid),
        ],
    );
    let out = ResampleSpec::new(175.0).run(&r).unwrap();
    let gain = Butterworth::lowpass(4, 70.0, fs).magnitude(f).powi(2);
    let bound = (TAU * f / fs).powi(3) / (9.0 * 3f64.sqrt());
    let time = out.record.column("time_s").unwrap();
    let y = out.record.column("b1_q1_est").unwrap();
    for (tm, v) in time.iter().zip(y) {
        if (1.0..5.0).contains(tm) {
            let want = gain * (TAU * f * tm).sin();
            assert!((v - want).abs() <= bound, "t = {tm}: {v} vs {want}");
        }
    }
    // The azimuth is linear in time: the interpolation is exact, and it stays in [0, 2π).
    let psi = out.record.column("azimuth_rad").unwrap();
    for (tm, p) in time.iter().zip(psi) {
        let want = (speed * tm + 0.3).rem_euclid(TAU);
        let d = (p - want).rem_euclid(TAU);
        assert!(d.min(TAU - d) < 1e-9, "t = {tm}: {p} vs {want}");
        assert!((0.0..TAU).contains(p));
    }
    // The flag is held: 0 before row 1000 of the input (t = 2 s), 1 from it.
    let valid = out.record.column("b1_valid").unwrap();
    for (tm, v) in time.iter().zip(valid) {
        let want = if *tm < 2.0 - 1e-9 { 0.0 } else { 1.0 };
        assert_relative_eq!(*v, want, epsilon = 0.0);
    }
    assert_eq!(out.report.unfiltered, ["azimuth_rad"]);
    assert_eq!(out.report.held, ["b1_valid"]);
    // The zero-phase filter's attenuation at the new Nyquist frequency (87.5 Hz), from the
    // analytic Butterworth magnitude 1/(1 + (tan(πf/fs)/tan(πfc/fs))^8) per pass, squared.
    let ratio = (PI * 87.5 / fs).tan() / (PI * 70.0 / fs).tan();
    let db = 20.0 * (1.0 + ratio.powi(8)).log10();
    assert_relative_eq!(out.report.nyquist_attenuation_db, db, max_relative = 1e-9);
}

#[test]
fn bad_requests_and_lost_samples_are_refused_by_name() {
    let fs = 500.0;
    let mut x: Vec<f64> = (0..1000).map(|i| (i as f64 * 0.1).sin()).collect();
    let r = record(fs, vec![("x", x.clone())]);
    let message = |spec: ResampleSpec, r: &Record| spec.run(r).unwrap_err().to_string();
    assert!(message(ResampleSpec::new(500.0), &r).starts_with("rate = 500"));
    assert!(message(ResampleSpec::new(-1.0), &r).starts_with("rate = -1"));
    let order = ResampleSpec {
        order: 0,
        ..ResampleSpec::new(100.0)
    };
    assert!(message(order, &r).starts_with("order = 0"));
    let cutoff = ResampleSpec {
        cutoff_hz: Some(300.0),
        ..ResampleSpec::new(100.0)
    };
    assert!(message(cutoff, &r).contains("Nyquist frequency 250 Hz"));
    x[400] = f64::NAN;
    let lost = record(fs, vec![("x", x)]);
    match ResampleSpec::new(100.0).run(&lost) {
        Err(SpectralError::NotFiniteColumn { column, row, .. }) => {
            assert_eq!((column.as_str(), row), ("x", 400));
        }
        other => panic!("{other:?}"),
    }
}

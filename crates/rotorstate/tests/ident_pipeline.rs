//! The identification pipeline (`IdentSpec` fitted to a `Record`, one `IdentReport` for every
//! family) against independent references: numpy.linalg.lstsq (tests/data/arx_refs.json, made
//! by peers/make_arx_refs.py), the analytic poles of known models, the analytic Floquet
//! multiplier of a periodic first-order system and the analytic flap frequency and damping of
//! the rigid flap in hover (docs/model.md §6.4).

use std::f64::consts::TAU;

use approx::assert_relative_eq;
use rotorstate::ident::*;
use rotorstate::record::{Record, Series};
use serde_json::Value;

#[path = "../src/testing/zip_eq.rs"]
mod zip_eq;
use zip_eq::zip_eq;

const REFS: &str = include_str!("data/arx_refs.json");

fn vecf(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn spec(model: IdentModel, ts: f64) -> IdentSpec {
    IdentSpec {
        model,
        sample_time_s: Some(ts),
        rotor_speed_rad_s: None,
        remove_means: false,
    }
}

fn signals(y: &str, u: &[&str]) -> Signals {
    Signals {
        output: y.into(),
        inputs: u.iter().map(|s| s.to_string()).collect(),
    }
}

/// A deterministic, non-periodic input.
fn input(n: usize) -> Vec<f64> {
    (0..n)
        .map(|t| ((t * t) as f64 * 0.37).sin() + 0.5 * (t as f64 * 0.91).cos())
        .collect()
}

#[test]
fn arx_through_a_record_equals_numpy_lstsq_with_named_parameters() {
    let refs: Value = serde_json::from_str(REFS).unwrap();
    for c in refs["cases"].as_array().unwrap() {
        let u: Vec<Vec<f64>> = c["u"].as_array().unwrap().iter().map(vecf).collect();
        let nb: Vec<u64> = c["nb"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap())
            .collect();
        let nk: Vec<u64> = c["nk"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap())
            .collect();
        // The CLI's orders give one nb, nk for every input: only those cases.
        if nb.iter().any(|&b| b != nb[0]) || nk.iter().any(|&k| k != nk[0]) {
            continue;
        }
        let mut series = vec![Series::new("y", vecf(&c["y"]))];
        let names: Vec<String> = (1..=u.len()).map(|i| format!("u{i}")).collect();
        for (n, v) in zip_eq(&names, u) {
            series.push(Series::new(n.clone(), v));
        }
        let record = Record::new(series).unwrap();
        let orders = [c["na"].as_i64().unwrap(), nb[0] as i64, nk[0] as i64];
        let inputs: Vec<&str> = names.iter().map(String::as_str).collect();
        let model = IdentModel::poly(
            Family::Arx,
            &orders,
            signals("y", &inputs),
            PemOptions::default(),
        )
        .unwrap();
        let r = spec(model, 1.0 / 175.0).fit(&record).unwrap();
        let theta = vecf(&c["theta"]);
        for (p, want) in zip_eq(&r.parameters, &theta) {
            assert_relative_eq!(p.value, *want, max_relative = 1e-10, epsilon = 1e-12);
            assert!(p.std_error.unwrap() > 0.0, "{}", p.name);
        }
        assert_eq!(r.parameters[0].name, "a1");
        let n = r.figures.samples as f64;
        assert_relative_eq!(
            r.figures.loss * n,
            c["rss"].as_f64().unwrap(),
            max_relative = 1e-9
        );
    }
}

#[test]
fn poles_of_a_known_second_order_model_are_its_analytic_ones() {
    // y(t) = 1.5 y(t−1) − 0.7 y(t−2) + u(t−1) + 0.5 u(t−2), noise free, Ts = 0.01 s: poles
    // z = 0.75 ± j√(0.7 − 0.75²); s = ln z / Ts, f = |s|/2π, ζ = −Re s/|s|.
    let (n, ts) = (600, 0.01);
    let u = input(n);
    let mut y = vec![0.0; n];
    for t in 2..n {
        y[t] = 1.5 * y[t - 1] - 0.7 * y[t - 2] + u[t - 1] + 0.5 * u[t - 2];
    }
    let record = Record::new(vec![Series::new("y", y), Series::new("u", u)]).unwrap();
    let model = IdentModel::poly(
        Family::Arx,
        &[2, 2, 1],
        signals("y", &["u"]),
        PemOptions::default(),
    )
    .unwrap();
    let mut s = spec(model, ts);
    s.rotor_speed_rad_s = Some(TAU * 2.0);
    let r = s.fit(&record).unwrap();
    let z = num_complex::Complex64::new(0.75, (0.7f64 - 0.5625).sqrt());
    let sp = z.ln() / ts;
    let (f, zeta) = (sp.norm() / TAU, -sp.re / sp.norm());
    assert_eq!(r.poles.len(), 2);
    for p in &r.poles {
        assert_relative_eq!(p.z.unwrap().re, 0.75, epsilon = 1e-9);
        assert_relative_eq!(p.frequency_hz, f, max_relative = 1e-8);
        assert_relative_eq!(p.damping_ratio.unwrap(), zeta, max_relative = 1e-8);
        assert_relative_eq!(p.per_rev.unwrap(), f / 2.0, max_relative = 1e-8);
    }
    assert_relative_eq!(r.largest_pole, 0.7f64.sqrt(), epsilon = 1e-9);
    assert!(r.stable && r.warnings.is_empty());
    let names: Vec<&str> = r.parameters.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["a1", "a2", "b1", "b2"]);
    for (p, want) in zip_eq(&r.parameters, [-1.5, 0.7, 1.0, 0.5]) {
        assert_relative_eq!(p.value, want, epsilon = 1e-9);
    }
}

#[test]
fn removing_the_means_fits_the_motion_about_an_operating_point_exactly() {
    // The model of the test above in periodic steady state under a two-tone input of whole
    // periods over the record, its output sitting on an offset of 50 (several times its standard deviation) that the model cannot hold
    // (a rotor's coning under gravity): the data's means are exactly the offset and 0, so
    // with them removed the data obey the model without error and ARX finds it to rounding.
    let (n, ts) = (400, 0.01);
    let tone = |t: usize| {
        let w = TAU * t as f64 / n as f64;
        (5.0 * w).sin() + 0.5 * (17.0 * w).cos()
    };
    let total = 20 * n;
    let u: Vec<f64> = (0..total).map(tone).collect();
    let mut y = vec![0.0; total];
    for t in 2..total {
        y[t] = 1.5 * y[t - 1] - 0.7 * y[t - 2] + u[t - 1] + 0.5 * u[t - 2];
    }
    let offset: Vec<f64> = y[total - n..].iter().map(|v| v + 50.0).collect();
    let record = Record::new(vec![
        Series::new("y", offset),
        Series::new("u", u[total - n..].to_vec()),
    ])
    .unwrap();
    let model = || {
        IdentModel::poly(
            Family::Arx,
            &[2, 2, 1],
            signals("y", &["u"]),
            PemOptions::default(),
        )
        .unwrap()
    };
    let mut s = spec(model(), ts);
    s.remove_means = true;
    let r = s.fit(&record).unwrap();
    for (p, want) in zip_eq(&r.parameters, [-1.5, 0.7, 1.0, 0.5]) {
        assert_relative_eq!(p.value, want, epsilon = 1e-8);
    }
    assert_relative_eq!(r.removed_means[0], 50.0, epsilon = 1e-9);
    assert!(r.removed_means[1].abs() < 1e-12, "{:?}", r.removed_means);
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    // The simulated output is in the record's unit, the offset added back: once its start
    // from rest has decayed (|z| = 0.84 per sample, below 1e-15 after 200), it is the data.
    let sim = r.simulation.as_ref().unwrap();
    let data = record.column("y").unwrap();
    for (got, want) in zip_eq(&sim[n / 2..], &data[n / 2..]) {
        assert_relative_eq!(*got, *want, epsilon = 1e-8);
    }
    // Without: the offset is fitted, and the report says so.
    let r = spec(model(), ts).fit(&record).unwrap();
    let a1 = r.parameters[0].value;
    assert!((a1 + 1.5).abs() > 1e-2, "a1 = {a1}");
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("--detrend") && w.contains("output y")),
        "{:?}",
        r.warnings
    );
}

#[test]
fn an_unstable_model_is_flagged_and_said_so() {
    // y(t) = 1.05 y(t−1) + u(t−1): the pole 1.05 lies outside the unit circle.
    let n = 120;
    let u = input(n);
    let mut y = vec![0.0; n];
    for t in 1..n {
        y[t] = 1.05 * y[t - 1] + u[t - 1];
    }
    let record = Record::new(vec![Series::new("y", y), Series::new("u", u)]).unwrap();
    let model = IdentModel::poly(
        Family::Arx,
        &[1, 1, 1],
        signals("y", &["u"]),
        PemOptions::default(),
    )
    .unwrap();
    let r = spec(model, 0.01).fit(&record).unwrap();
    assert!(!r.stable);
    assert_relative_eq!(r.largest_pole, 1.05, epsilon = 1e-9);
    assert!(r.poles[0].damping_ratio.unwrap() < 0.0);
    assert!(
        r.warnings[0].starts_with("the identified ARX model is unstable"),
        "{:?}",
        r.warnings
    );
}

/// A first-order PARX record `y(t) = (0.5 − 0.2 cos ψ_t) y(t−1) + u(t−1)`, `samples_per_rev`
/// samples a revolution, `revs` revolutions.
fn parx_record(samples_per_rev: usize, revs: f64) -> (Record, f64) {
    let ts = 0.001;
    let n = (samples_per_rev as f64 * revs) as usize;
    let omega = TAU / (samples_per_rev as f64 * ts);
    let psi: Vec<f64> = (0..n)
        .map(|t| (omega * t as f64 * ts).rem_euclid(TAU))
        .collect();
    let u = input(n);
    let mut y = vec![0.0; n];
    for t in 1..n {
        y[t] = (0.5 - 0.2 * psi[t].cos()) * y[t - 1] + u[t - 1];
    }
    let record = Record::new(vec![
        Series::new("azimuth_rad", psi),
        Series::new("y", y),
        Series::new("u", u),
    ])
    .unwrap();
    (record, ts)
}

fn parx_spec(ts: f64) -> IdentSpec {
    let model = IdentModel::parx(
        &[1, 1, 1],
        ParxForm::Fourier { harmonics: 1 },
        signals("y", &["u"]),
        AzimuthSource::default(),
    )
    .unwrap();
    spec(model, ts)
}

#[test]
fn parx_stability_is_the_analytic_floquet_multiplier() {
    // Over a revolution the multiplier is Π (0.5 − 0.2 cos ψ_t); per sample its N-th root tends
    // to the geometric mean exp((1/2π)∫ ln(a − b cos ψ) dψ) = (a + √(a² − b²))/2, a = 0.5,
    // b = 0.2. The azimuth-averaged model has the pole 0.5.
    let (record, ts) = parx_record(100, 20.0);
    let r = parx_spec(ts).fit(&record).unwrap();
    let geometric = (0.5 + (0.25f64 - 0.04).sqrt()) / 2.0;
    assert_relative_eq!(r.largest_pole, geometric, max_relative = 1e-6);
    assert!(r.stable);
    assert_relative_eq!(r.poles[0].z.unwrap().re, 0.5, epsilon = 1e-8);
    let rotor = r.rotor.unwrap();
    assert_relative_eq!(rotor.speed_rad_s, TAU * 10.0, max_relative = 1e-9);
    assert_relative_eq!(rotor.revolutions, 20.0, max_relative = 0.01);
    // The pole's frequency per rev: |ln 0.5|/Ts over Ω.
    assert_relative_eq!(
        r.poles[0].per_rev.unwrap(),
        0.5f64.ln().abs() / ts / (TAU * 10.0),
        max_relative = 1e-6
    );
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    let names: Vec<&str> = r.parameters.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(
        names,
        ["a1[c0]", "b1[c0]", "a1[cos1]", "b1[cos1]", "a1[sin1]", "b1[sin1]"]
    );
    assert_relative_eq!(r.parameters[2].value, 0.2, epsilon = 1e-8);
}

#[test]
fn parx_on_too_few_revolutions_warns_naming_them() {
    let (record, ts) = parx_record(100, 1.5);
    let r = parx_spec(ts).fit(&record).unwrap();
    assert_eq!(r.warnings.len(), 1, "{:?}", r.warnings);
    assert!(
        r.warnings[0].starts_with("the record spans 1.49 revolutions, fewer than 2"),
        "{}",
        r.warnings[0]
    );
}

#[test]
fn rigid_flap_in_hover_has_the_analytic_frequency_and_damping() {
    // q'' + (γ/8) q' + ν² q = (γ/8) θ in azimuth (docs/model.md §6.4): the poles per rev are
    // ν and the damping ratio γ/(16ν); constant coefficients, so the Floquet multiplier is
    // exp(−(γ/16)·2π) per revolution.
    let (nu, gamma) = (1.12f64, 8.0f64);
    let (omega, ts, n) = (TAU * 4.0, 1.0 / 400.0, 4000);
    let (mut q, mut qd) = (0.0f64, 0.0f64);
    let mut cols: [Vec<f64>; 6] = Default::default();
    for t in 0..n {
        let time = t as f64 * ts;
        let psi = omega * time;
        let theta = 0.05 + 0.02 * (1.7 * psi).sin() + 0.01 * (0.37 * psi * psi / 50.0).cos();
        // q̈/Ω² = −ν² q − (γ/8) q̇/Ω + (γ/8) θ, exactly at every sample.
        let qdd = omega * omega * (-nu * nu * q - gamma / 8.0 * qd / omega + gamma / 8.0 * theta);
        for (c, v) in cols
            .iter_mut()
            .zip([time, psi.rem_euclid(TAU), q, qd, qdd, theta])
        {
            c.push(v);
        }
        // Semi-implicit Euler in time (any trajectory will do: q̈ is exact for the samples).
        qd += qdd * ts;
        q += qd * ts;
    }
    let names = [
        "time_s",
        "azimuth_rad",
        "b1_q1",
        "b1_qd1",
        "b1_qdd1",
        "b1_pitch_rad",
    ];
    let record = Record::new(
        zip_eq(names, cols)
            .map(|(n, v)| Series::new(n, v))
            .collect(),
    )
    .unwrap();
    let model = IdentModel::Periodic(PeriodicBlade {
        spec: PeriodicSpec {
            n_modes: 1,
            harmonics: 1,
            coupled: false,
            with_constant: true,
            lambda: 1.0,
            p0: 1e6,
        },
        blade: 1,
        blades: None,
        suffix: String::new(),
        azimuth: AzimuthSource::default(),
    });
    let r = IdentSpec {
        model,
        sample_time_s: None,
        rotor_speed_rad_s: None,
        remove_means: false,
    }
    .fit(&record)
    .unwrap();
    assert_eq!(r.poles.len(), 2);
    for p in &r.poles {
        assert_relative_eq!(p.per_rev.unwrap(), nu, max_relative = 1e-5);
        assert_relative_eq!(
            p.damping_ratio.unwrap(),
            gamma / (16.0 * nu),
            max_relative = 1e-5
        );
        assert_relative_eq!(p.frequency_hz, nu * 4.0, max_relative = 1e-5);
    }
    assert_relative_eq!(
        r.largest_pole,
        (-gamma / 16.0 * TAU).exp(),
        max_relative = 1e-4
    );
    assert!(r.stable && r.warnings.is_empty());
    assert_eq!(r.parameters[0].name, "mode1.M_k[c0]");
    // Within the bias of the recursive estimate's prior P₀ = 10⁶ I (about 2e-6 here).
    assert_relative_eq!(r.parameters[0].value, nu * nu, max_relative = 1e-5);
    assert!(r.parameters.iter().all(|p| p.std_error.is_none()));
    assert!(r.figures.fit_one_step_percent > 99.9);
}

//! Box–Jenkins, output error and ARMAX on data from known systems (seeded): recovery, errors
//! consistent with the reported covariance, BJ beating ARX on FPE under coloured noise.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rotorstate::ident::*;
use rotorstate::lti::{filter, poly_mul, poly_roots};

#[path = "../src/testing/zip_eq.rs"]
mod zip_eq;
use zip_eq::zip_eq;

fn gauss(n: usize, seed: u64) -> Vec<f64> {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| r.sample(StandardNormal)).collect()
}

/// The known BJ system of the paper's orders nb 2, nc 2, nd 4, nf 4, nk 1.
struct Bj {
    b: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
    f: Vec<f64>,
}

fn bj_system() -> Bj {
    Bj {
        b: vec![0.0, 1.0, 0.5],
        c: vec![1.0, 0.5, 0.2],
        d: poly_mul(&[1.0, -1.2, 0.6], &[1.0, 0.3, 0.4]),
        f: poly_mul(&[1.0, -1.5, 0.7], &[1.0, -0.4, 0.3]),
    }
}

fn bj_data(s: &Bj, n: usize, seed: u64, sigma: f64) -> IoData {
    let u = gauss(n, seed);
    let e: Vec<f64> = gauss(n, seed + 1000).iter().map(|v| sigma * v).collect();
    let y: Vec<f64> = filter(&s.b, &s.f, &u)
        .unwrap()
        .iter()
        .zip(filter(&s.c, &s.d, &e).unwrap())
        .map(|(a, b)| a + b)
        .collect();
    IoData::siso(y, u, 1.0 / 175.0).unwrap()
}

fn truth_vector(s: &Bj) -> Vec<f64> {
    let mut v = s.b[1..].to_vec();
    v.extend_from_slice(&s.c[1..]);
    v.extend_from_slice(&s.d[1..]);
    v.extend_from_slice(&s.f[1..]);
    v
}

fn estimate_vector(m: &PolyModel) -> Vec<f64> {
    let mut v = m.b[0].clone();
    v.extend_from_slice(&m.c[1..]);
    v.extend_from_slice(&m.d[1..]);
    v.extend_from_slice(&m.f[0][1..]);
    v
}

#[test]
fn bj_errors_are_consistent_with_reported_covariance() {
    let s = bj_system();
    let truth = truth_vector(&s);
    let mut sum_z2 = 0.0;
    let mut count = 0;
    for seed in 0..8 {
        let data = bj_data(&s, 4000, seed, 0.5);
        let fit = bj(&data, 2, 2, 4, 4, 1).unwrap();
        assert_ne!(fit.convergence, Convergence::MaxIterations);
        eprintln!(
            "seed {seed}: {} iterations, {:?}, loss {:.5} (initial {:.5})",
            fit.iterations, fit.convergence, fit.report.loss, fit.initial_loss
        );
        assert!(fit.report.loss <= fit.initial_loss);
        let est = estimate_vector(&fit.model);
        let sd = fit.report.std_errors();
        for i in 0..truth.len() {
            let z = (est[i] - truth[i]) / sd[i];
            sum_z2 += z * z;
            count += 1;
        }
        // the noise model and the predictor are stable
        for r in poly_roots(&fit.model.c)
            .unwrap()
            .into_iter()
            .chain(poly_roots(&fit.model.d).unwrap())
            .chain(poly_roots(&fit.model.f[0]).unwrap())
        {
            assert!(r.norm() < 1.0);
        }
        // BJ beats ARX(4,2) on FPE: the noise is coloured
        let a = arx(&data, &ArxOrders::siso(4, 2, 1)).unwrap();
        assert!(
            fit.report.fpe < a.report.fpe,
            "BJ FPE {} vs ARX {}",
            fit.report.fpe,
            a.report.fpe
        );
    }
    let ms = sum_z2 / count as f64;
    eprintln!("mean square normalised error over {count} estimates: {ms:.3}");
    // 96 normalised errors: mean square ≈ 1 (χ²₉₆/96 has sd ≈ 0.14); loose bounds
    assert!(
        (0.4..2.0).contains(&ms),
        "mean square normalised error {ms}"
    );
}

#[test]
fn oe_recovers_known_system() {
    let n = 3000;
    let u = gauss(n, 5);
    let b = [0.0, 0.8, 0.4];
    let f = [1.0, -1.3, 0.6];
    let y: Vec<f64> = filter(&b, &f, &u)
        .unwrap()
        .iter()
        .zip(gauss(n, 6))
        .map(|(a, e)| a + 0.05 * e)
        .collect();
    let fit = oe(&IoData::siso(y, u, 0.01).unwrap(), 2, 2, 1).unwrap();
    let est = [
        fit.model.b[0][0],
        fit.model.b[0][1],
        fit.model.f[0][1],
        fit.model.f[0][2],
    ];
    let sd = fit.report.std_errors();
    for (i, (e, t)) in zip_eq(&est, [0.8, 0.4, -1.3, 0.6]).enumerate() {
        assert!(
            (e - t).abs() < 4.0 * sd[i] && (e - t).abs() < 0.01,
            "{i}: {e} vs {t} (sd {})",
            sd[i]
        );
    }
    assert!(fit.report.fit_simulation_percent.unwrap() > 95.0);
}

#[test]
fn armax_recovers_known_system() {
    let n = 5000;
    let u = gauss(n, 8);
    let e = gauss(n, 9);
    let a = [1.0, -1.5, 0.7];
    let b = [0.0, 1.0, 0.5];
    let c = [1.0, -0.3, 0.2];
    let y: Vec<f64> = filter(&b, &a, &u)
        .unwrap()
        .iter()
        .zip(filter(&c, &a, &e).unwrap())
        .map(|(p, q)| p + 0.3 * q)
        .collect();
    let fit = armax(&IoData::siso(y, u, 0.01).unwrap(), 2, 2, 2, 1).unwrap();
    let m = &fit.model;
    let est = [m.a[1], m.a[2], m.b[0][0], m.b[0][1], m.c[1], m.c[2]];
    let sd = fit.report.std_errors();
    for (i, (x, t)) in zip_eq(&est, [-1.5, 0.7, 1.0, 0.5, -0.3, 0.2]).enumerate() {
        assert!(
            (x - t).abs() < 4.5 * sd[i],
            "{}: {x} vs {t} (sd {})",
            fit.report.parameter_names[i],
            sd[i]
        );
    }
    assert_eq!(
        fit.report.parameter_names,
        ["a1", "a2", "b1", "b2", "c1", "c2"]
    );
}

#[test]
fn pem_rejects_bad_structures() {
    let s = bj_system();
    let data = bj_data(&s, 200, 1, 0.1);
    let e = pem(
        &data,
        PemOrders {
            na: 2,
            nb: 2,
            nc: 0,
            nd: 1,
            nf: 0,
            nk: 1,
        },
        PemOptions::default(),
    )
    .unwrap_err();
    assert_eq!(e.to_string(), "na = 2 must be 0 when nd = 1 or nf = 0 are used (Box–Jenkins/OE have na = 0; ARMAX has nd = nf = 0)");
    assert_eq!(
        bj(&data, 2, 2, 4, 400, 1).unwrap_err().to_string(),
        "nf = 400 is absurd: prediction-error orders and delays must be at most 100"
    );
    let short = bj_data(&s, 20, 1, 0.1);
    assert_eq!(bj(&short, 2, 2, 4, 4, 1).unwrap_err().to_string(), "16 regression rows for 12 parameters: need more samples than parameters (give a longer record or lower orders)");
}

#[test]
fn k_step_prediction_spans_one_step_to_simulation() {
    let s = bj_system();
    let data = bj_data(&s, 2000, 3, 0.5);
    let model = PolyModel {
        a: vec![1.0],
        b: vec![s.b[1..].to_vec()],
        nk: vec![1],
        c: s.c.clone(),
        d: s.d.clone(),
        f: vec![s.f.clone()],
        ts: data.ts(),
    };
    let u = [data.u(0)];
    let y = data.y(0);
    let e = model.residuals(y, &u).unwrap();
    let p1 = model.predict(y, &u, 1).unwrap();
    for t in 0..y.len() {
        assert!((p1[t] - (y[t] - e[t])).abs() < 1e-12);
    }
    let ys = model.simulate(&u).unwrap();
    let pinf = model.predict(y, &u, 400).unwrap();
    for t in 0..y.len() {
        assert!(
            (pinf[t] - ys[t]).abs() < 1e-8,
            "t = {t}: {} vs {}",
            pinf[t],
            ys[t]
        );
    }
    // prediction error variance grows with the horizon towards the simulation error's
    let mse = |p: &[f64]| zip_eq(y, p).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / y.len() as f64;
    let p5 = model.predict(y, &u, 5).unwrap();
    assert!(mse(&p1) < mse(&p5) && mse(&p5) < mse(&ys));
    assert_eq!(
        model.predict(y, &u, 0).unwrap_err().to_string(),
        "horizon = 0 must be at least 1 sample"
    );
}

#[test]
fn transient_samples_keep_a_record_cut_from_mid_response_from_biasing_the_fit() {
    // Noise-free output error data cut from the middle of the response: the true model's
    // prediction errors from zero initial conditions are the free response of F, which has
    // decayed below 1e-14 after 250 samples (poles |z| ≤ 0.84). Leaving those samples out of
    // the criterion makes the truth the exact optimum; fitting them biases the estimate.
    let s = bj_system();
    let u = gauss(4000, 11);
    let y = filter(&s.b, &s.f, &u).unwrap();
    let data = IoData::siso(y[1000..].to_vec(), u[1000..].to_vec(), 1.0 / 175.0).unwrap();
    let mut truth = s.b[1..].to_vec();
    truth.extend_from_slice(&s.f[1..]);
    let est = |skip: usize| {
        let options = PemOptions {
            transient_samples: skip,
            ..PemOptions::default()
        };
        let fit = pem(&data, PemOrders::oe(2, 4, 1), options).unwrap();
        let mut v = fit.model.b[0].clone();
        v.extend_from_slice(&fit.model.f[0][1..]);
        let err = zip_eq(&v, &truth)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        (err, fit.report)
    };
    let (err_skip, report) = est(250);
    let (err_all, _) = est(0);
    assert!(err_skip < 1e-7, "with the transient left out: {err_skip:e}");
    assert!(err_all > 100.0 * err_skip, "{err_all:e} vs {err_skip:e}");
    assert_eq!(report.n_samples, 3000 - 250);
    assert!(report.loss < 1e-20, "{}", report.loss);
    // More than the record can spare is a clear error naming the field.
    let bad = PemOptions {
        transient_samples: 2990,
        ..PemOptions::default()
    };
    let e = pem(&data, PemOrders::oe(2, 4, 1), bad).unwrap_err();
    assert!(e.to_string().contains("transient_samples"), "{e}");
}

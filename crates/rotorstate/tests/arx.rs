//! ARX against numpy.linalg.lstsq (tests/data/arx_refs.json, made by peers/make_arx_refs.py,
//! versions in the file) and exact recovery of noise-free systems.

use approx::assert_relative_eq;
use rotorstate::ident::*;
use rotorstate::lti::filter;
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

fn vecu(v: &Value) -> Vec<usize> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap() as usize)
        .collect()
}

fn theta_of(fit: &ArxFit) -> Vec<f64> {
    let mut t = fit.model.a[1..].to_vec();
    for b in &fit.model.b {
        t.extend_from_slice(b);
    }
    t
}

#[test]
fn arx_equals_numpy_lstsq() {
    let refs: Value = serde_json::from_str(REFS).unwrap();
    for c in refs["cases"].as_array().unwrap() {
        let y = vecf(&c["y"]);
        let u: Vec<Vec<f64>> = c["u"].as_array().unwrap().iter().map(vecf).collect();
        let orders = ArxOrders {
            na: c["na"].as_u64().unwrap() as usize,
            nb: vecu(&c["nb"]),
            nk: vecu(&c["nk"]),
        };
        let data = IoData::miso(y, u, 1.0 / 175.0).unwrap();
        let fit = arx(&data, &orders).unwrap();
        let expected = vecf(&c["theta"]);
        for (a, b) in zip_eq(&theta_of(&fit), &expected) {
            assert_relative_eq!(a, b, max_relative = 1e-10, epsilon = 1e-12);
        }
        let rss = c["rss"].as_f64().unwrap();
        let n = fit.report.n_samples as f64;
        assert_relative_eq!(fit.report.loss * n, rss, max_relative = 1e-9);
        let d = fit.report.n_params as f64;
        assert_relative_eq!(
            fit.report.fpe,
            fit.report.loss * (1.0 + d / n) / (1.0 - d / n),
            max_relative = 1e-14
        );
    }
}

fn prbs(n: usize, mut s: u32) -> Vec<f64> {
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 17;
            s ^= s << 5;
            if s & 1 == 1 {
                1.0
            } else {
                -1.0
            }
        })
        .collect()
}

#[test]
fn noise_free_siso_and_miso_recovered_exactly() {
    let n = 400;
    let u1 = prbs(n, 1);
    let u2: Vec<f64> = prbs(n, 77)
        .iter()
        .enumerate()
        .map(|(k, v)| v + (k as f64 * 0.37).sin())
        .collect();
    let a = [1.0, -1.5, 0.7, -0.1, 0.05];
    let b1 = [0.0, 1.0, 0.5];
    let y = filter(&b1, &a, &u1).unwrap();
    let fit = arx(
        &IoData::siso(y, u1.clone(), 0.01).unwrap(),
        &ArxOrders::siso(4, 2, 1),
    )
    .unwrap();
    for (x, e) in zip_eq(&theta_of(&fit), [-1.5, 0.7, -0.1, 0.05, 1.0, 0.5]) {
        assert_relative_eq!(*x, e, epsilon = 1e-10);
    }
    assert!(fit.report.fit_simulation_percent.unwrap() > 99.999_999);
    // MISO: A = 1 − 0.9q⁻¹ + 0.2q⁻², B1 = q⁻¹(0.8 − 0.3q⁻¹), B2 = q⁻²(0.4 + 0.2q⁻¹ + 0.1q⁻²)
    let a = [1.0, -0.9, 0.2];
    let y: Vec<f64> = filter(&[0.0, 0.8, -0.3], &a, &u1)
        .unwrap()
        .iter()
        .zip(filter(&[0.0, 0.0, 0.4, 0.2, 0.1], &a, &u2).unwrap())
        .map(|(p, q)| p + q)
        .collect();
    let orders = ArxOrders {
        na: 2,
        nb: vec![2, 3],
        nk: vec![1, 2],
    };
    let fit = arx(&IoData::miso(y, vec![u1, u2], 0.01).unwrap(), &orders).unwrap();
    for (x, e) in zip_eq(&theta_of(&fit), [-0.9, 0.2, 0.8, -0.3, 0.4, 0.2, 0.1]) {
        assert_relative_eq!(*x, e, epsilon = 1e-10);
    }
    assert_eq!(
        fit.report.parameter_names,
        ["a1", "a2", "b1_1", "b2_1", "b1_2", "b2_2", "b3_2"]
    );
}

#[test]
fn streaming_in_chunks_equals_batch() {
    let u = prbs(1000, 5);
    let e = prbs(1000, 9);
    let y: Vec<f64> = filter(&[0.0, 1.0], &[1.0, -0.8], &u)
        .unwrap()
        .iter()
        .zip(&e)
        .map(|(a, b)| a + 0.1 * b)
        .collect();
    let orders = ArxOrders::siso(2, 2, 1);
    let batch = arx(&IoData::siso(y.clone(), u.clone(), 1.0).unwrap(), &orders).unwrap();
    let mut acc = ArxAccumulator::new(orders).unwrap();
    for (yc, uc) in zip_eq(y.chunks(37), u.chunks(37)) {
        acc.push_block(yc, &[uc]);
    }
    let s = acc.finish().unwrap();
    // The batch fit solves the normal equations by Cholesky with one refinement step (its
    // Gram fast path; the column-scaled regressors here have condition number 25), the
    // streaming one rotates the rows in by QR: the same solution to rounding, ~κ·ε ≈ 1e-14.
    for (p, q) in zip_eq(&theta_of(&s), &theta_of(&batch)) {
        assert_relative_eq!(*p, *q, max_relative = 1e-12);
    }
    assert_eq!(s.model.nk, batch.model.nk);
    assert_relative_eq!(
        s.report.fit_one_step_percent,
        batch.report.fit_one_step_percent,
        max_relative = 1e-12
    );
    // one-step fit from the sums equals the fit of the one-step predictor
    let yhat = batch.model.predict(&y, &[&u], 1).unwrap();
    assert_relative_eq!(
        fit_percent(&y, &yhat, 2),
        batch.report.fit_one_step_percent,
        max_relative = 1e-10
    );
}

#[test]
fn order_search_prefers_true_structure() {
    let n = 3000;
    let u = prbs(n, 3);
    let e: Vec<f64> = prbs(n, 11).iter().map(|v| 0.05 * v).collect();
    let y: Vec<f64> = filter(&[0.0, 0.0, 1.0, 0.5], &[1.0, -1.2, 0.5], &u)
        .unwrap()
        .iter()
        .zip(filter(&[1.0], &[1.0, -1.2, 0.5], &e).unwrap())
        .map(|(a, b)| a + b)
        .collect();
    let data = IoData::siso(y, u, 1.0).unwrap();
    let table = arx_order_search(&data, None, 1..=4, 1..=3, 1..=3).unwrap();
    assert_eq!(table.len(), 36);
    let best = select_order(&table, OrderCriterion::Fpe).unwrap();
    assert_eq!(best.nk, 2);
    assert!(best.na >= 2 && best.nb >= 2, "{best:?}");
}

#[test]
fn bad_input_gives_clear_errors() {
    let u = prbs(100, 1);
    let y = filter(&[0.0, 1.0], &[1.0, -0.5], &u).unwrap();
    let data = IoData::siso(y.clone(), u.clone(), 0.01).unwrap();
    // fewer samples than parameters
    let short = IoData::siso(y[..8].to_vec(), u[..8].to_vec(), 0.01).unwrap();
    assert_eq!(
        arx(&short, &ArxOrders::siso(4, 2, 1)).unwrap_err().to_string(),
        "4 regression rows for 6 parameters: need more samples than parameters (give a longer record or lower orders)"
    );
    // constant input
    let c = IoData::siso(y.clone(), vec![2.5; 100], 0.01).unwrap();
    assert_eq!(
        arx(&c, &ArxOrders::siso(2, 2, 1)).unwrap_err().to_string(),
        "input `u` is constant (2.5): not persistently exciting, the parameters of its B polynomial cannot be identified"
    );
    // the streaming accumulator has no record to scan: a constant input is caught by the
    // conditioning of the R factor instead
    let mut acc = ArxAccumulator::new(ArxOrders::siso(2, 2, 1)).unwrap();
    acc.push_block(&y, &[&[2.5; 100]]);
    let e = acc.finish().unwrap_err();
    assert!(
        matches!(e, IdentError::NotPersistentlyExciting { .. }),
        "{e}"
    );
    // a single sinusoid is persistently exciting of order 2 only: FIR with nb = 3 is singular
    let s: Vec<f64> = (0..200).map(|k| (0.3 * k as f64).sin()).collect();
    let ys = filter(&[0.0, 1.0, 0.5], &[1.0], &s).unwrap();
    let e = arx(
        &IoData::siso(ys, s, 1.0).unwrap(),
        &ArxOrders::siso(0, 3, 1),
    )
    .unwrap_err();
    assert!(
        matches!(e, IdentError::NotPersistentlyExciting { .. }),
        "{e}"
    );
    assert!(e.to_string().starts_with("the regressors are not persistently exciting: the column-scaled R factor has condition number"));
    // NaN
    let mut yn = y.clone();
    yn[17] = f64::NAN;
    assert_eq!(
        IoData::siso(yn, u.clone(), 0.01).unwrap_err().to_string(),
        "y[17] = NaN is not finite"
    );
    // absurd and negative orders, wrong number of orders
    assert_eq!(
        arx(&data, &ArxOrders::siso(5000, 2, 1))
            .unwrap_err()
            .to_string(),
        "na = 5000 is absurd: orders and delays must be at most 1000"
    );
    assert_eq!(
        ArxOrders::from_signed(2, &[-1], &[1])
            .unwrap_err()
            .to_string(),
        "nb[0] = -1 must be a non-negative integer"
    );
    assert_eq!(
        arx(
            &data,
            &ArxOrders {
                na: 2,
                nb: vec![1, 1],
                nk: vec![1, 1]
            }
        )
        .unwrap_err()
        .to_string(),
        "orders nb/nk (one per input): got 2, expected 1"
    );
    assert_eq!(
        IoData::siso(y, u[..99].to_vec(), 0.01)
            .unwrap_err()
            .to_string(),
        "channel `u` has 99 samples, expected 100 like the first output"
    );
}

/// Nearly collinear inputs (the second a copy of the first with a 1e-6 perturbation): the Gram
/// matrix's condition bound is far above 10⁴, so the batch fit rotates the rows in by QR, as
/// the accumulator fed the whole record in one block does — the two agree to the last bit,
/// which the Cholesky path would not give.
#[test]
fn ill_conditioned_regressors_are_solved_by_qr() {
    let u1 = prbs(2000, 5);
    let jitter = prbs(2000, 11);
    let u2: Vec<f64> = zip_eq(&u1, &jitter).map(|(a, b)| a + 1e-6 * b).collect();
    let e = prbs(2000, 9);
    let y: Vec<f64> = filter(&[0.0, 1.0], &[1.0, -0.8], &u1)
        .unwrap()
        .iter()
        .zip(&e)
        .map(|(a, b)| a + 0.1 * b)
        .collect();
    let orders = ArxOrders {
        na: 1,
        nb: vec![1, 1],
        nk: vec![1, 1],
    };
    let batch = arx(
        &IoData::miso(y.clone(), vec![u1.clone(), u2.clone()], 1.0).unwrap(),
        &orders,
    )
    .unwrap();
    assert!(
        batch.report.condition_number > 1e4,
        "{}",
        batch.report.condition_number
    );
    let mut acc = ArxAccumulator::new(orders).unwrap();
    acc.push_block(&y, &[&u1, &u2]);
    let s = acc.finish().unwrap();
    assert_eq!(s.model, batch.model);
}

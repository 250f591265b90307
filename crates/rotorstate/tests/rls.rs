//! Recursive least squares (UDUᵀ and covariance forms) and the periodic-coefficient regression
//! against batch least squares and docs/model.md §5's closed-form rigid-flap coefficients.

use approx::assert_relative_eq;
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rotorstate::ident::qr::QrAccumulator;
use rotorstate::ident::*;

#[path = "../src/testing/zip_eq.rs"]
mod zip_eq;
use zip_eq::zip_eq;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    /// With λ = 1 and prior P0 = p0·I, RLS solves min Σ(y − φᵀθ)² + |θ|²/p0 exactly; batch QR
    /// with the prior rows √(1/p0)·eᵢ solves the same problem.
    #[test]
    fn rls_with_unit_forgetting_equals_batch(seed in 0u64..10_000, n in 1usize..6, rows in 10usize..200) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let p0 = 1e6;
        let mut udu = UduRls::new(n, 1.0, p0).unwrap();
        let mut cov = CovarianceRls::new(n, 1.0, p0).unwrap();
        let mut qr = QrAccumulator::new(n);
        let mut row = vec![0.0; n + 1];
        for i in 0..n {
            row.iter_mut().for_each(|v| *v = 0.0);
            row[i] = (1.0 / p0).sqrt();
            qr.add_row(&mut row);
        }
        let truth: Vec<f64> = (0..n).map(|i| i as f64 - 1.5).collect();
        for _ in 0..rows {
            let phi: Vec<f64> = (0..n).map(|_| rng.sample::<f64, _>(StandardNormal)).collect();
            let y = zip_eq(&phi, &truth).map(|(a, b)| a * b).sum::<f64>() + 0.1 * rng.sample::<f64, _>(StandardNormal);
            udu.update(&phi, y).unwrap();
            cov.update(&phi, y).unwrap();
            row[..n].copy_from_slice(&phi);
            row[n] = y;
            qr.add_row(&mut row);
        }
        let batch = qr.solve(1e12).unwrap();
        for i in 0..n {
            prop_assert!((udu.theta()[i] - batch.theta[i]).abs() <= 1e-9 * (1.0 + batch.theta[i].abs()));
            prop_assert!((cov.theta()[i] - batch.theta[i]).abs() <= 1e-9 * (1.0 + batch.theta[i].abs()));
        }
    }
}

/// With forgetting λ < 1 and prior P0 = p0·I, RLS minimises
/// `Σ_t λ^{N−t} (y_t − φ_tᵀθ)² + λ^N |θ|²/p0` (Ljung, *System Identification*, §11.2); batch QR of
/// the rows scaled by `√λ^{N−t}` and the prior rows `√(λ^N/p0)·eᵢ` solves the same problem. Both
/// recursive forms, on well-conditioned regressors over 2000 updates (memory ≈ 50 samples).
#[test]
fn rls_with_forgetting_equals_exponentially_weighted_batch_least_squares() {
    let (n, rows, lambda, p0) = (4usize, 2000usize, 0.98f64, 1e3);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut udu = UduRls::new(n, lambda, p0).unwrap();
    let mut cov = CovarianceRls::new(n, lambda, p0).unwrap();
    let mut data = Vec::new();
    for t in 0..rows {
        // A slowly drifting truth, so that forgetting matters.
        let truth: Vec<f64> = (0..n).map(|i| i as f64 - 1.5 + 1e-3 * t as f64).collect();
        let phi: Vec<f64> = (0..n)
            .map(|_| rng.sample::<f64, _>(StandardNormal))
            .collect();
        let y = zip_eq(&phi, &truth).map(|(a, b)| a * b).sum::<f64>()
            + 0.1 * rng.sample::<f64, _>(StandardNormal);
        udu.update(&phi, y).unwrap();
        cov.update(&phi, y).unwrap();
        data.push((phi, y));
    }
    let mut qr = QrAccumulator::new(n);
    let mut row = vec![0.0; n + 1];
    let prior = (lambda.powi(rows as i32) / p0).sqrt();
    for i in 0..n {
        row.iter_mut().for_each(|v| *v = 0.0);
        row[i] = prior;
        qr.add_row(&mut row);
    }
    for (t, (phi, y)) in data.iter().enumerate() {
        let w = lambda.powi((rows - 1 - t) as i32).sqrt();
        for (r, p) in zip_eq(&mut row[..n], phi) {
            *r = w * p;
        }
        row[n] = w * y;
        qr.add_row(&mut row);
    }
    let batch = qr.solve(1e12).unwrap();
    assert_eq!(batch.theta.len(), n);
    for (name, theta) in [("UDU", udu.theta()), ("covariance", cov.theta())] {
        for (got, want) in zip_eq(theta, &batch.theta) {
            assert!(
                (got - want).abs() <= 1e-9 * (1.0 + want.abs()),
                "{name}: {got} vs batch {want}"
            );
        }
    }
    // The covariance form's P stays symmetric positive definite on such data.
    assert!(min_eigenvalue_sym(&cov.covariance()) > 0.0);
}

/// Ill-conditioned regressors `φ = [1, 1 + 10⁻⁸x, z]` (x, z standard normal) with forgetting
/// λ = 0.99: the true covariance has condition number ~10¹⁶. The UDUᵀ form keeps `D > 0` — so
/// `P = UDUᵀ` is positive definite by construction, whatever the rounding — and keeps predicting
/// the output to the noise level. (The textbook covariance update is run alongside and its loss
/// of positive definiteness reported, not asserted.)
fn udu_versus_covariance(updates: usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let lambda = 0.99;
    let p0 = 1e4;
    let mut udu = UduRls::new(3, lambda, p0).unwrap();
    let mut cov = CovarianceRls::new(3, lambda, p0).unwrap();
    let truth = [0.5, -0.25, 2.0];
    let noise = 1e-3;
    let mut textbook_lost_at = None;
    let mut sq = 0.0;
    let mut count = 0usize;
    for t in 0..updates {
        let x: f64 = rng.sample(StandardNormal);
        let z: f64 = rng.sample(StandardNormal);
        let phi = [1.0, 1.0 + 1e-8 * x, z];
        let y = zip_eq(&phi, &truth).map(|(a, b)| a * b).sum::<f64>()
            + noise * rng.sample::<f64, _>(StandardNormal);
        let e = udu.update(&phi, y).unwrap();
        if t >= updates / 2 {
            sq += e * e;
            count += 1;
        }
        if textbook_lost_at.is_none() {
            cov.update(&phi, y).unwrap();
        }
        if t % 500 == 499 {
            assert!(
                udu.d_factor().iter().all(|&d| d > 0.0 && d.is_finite()),
                "D lost positivity at {t}"
            );
            let m = min_eigenvalue_sym(&cov.covariance());
            if textbook_lost_at.is_none() && (m.is_nan() || m <= 0.0) {
                textbook_lost_at = Some(t);
            }
        }
    }
    // The textbook form is not required to fail here (what rounding does to it is no property
    // of the estimator); it is reported. Measured: its P loses positive definiteness after a few
    // thousand updates, which is the limit its documentation states.
    match textbook_lost_at {
        Some(t) => eprintln!("covariance form: P lost positive definiteness by update {t}"),
        None => eprintln!("covariance form: P stayed positive definite"),
    }
    // a-priori errors of the UDU form stay at the noise level (λ = 0.99: ~100-sample memory)
    let rms = (sq / count as f64).sqrt();
    assert!(rms < 1.2 * noise, "a-priori rms error {rms}");
}

#[test]
fn udu_stays_positive_definite_where_covariance_form_fails() {
    udu_versus_covariance(200_000);
}

/// The same with 10⁷ updates (a few seconds at opt-level 1):
/// `cargo test -p rotorstate --test rls -- --ignored`.
#[test]
#[ignore]
fn udu_stays_positive_definite_over_ten_million_updates() {
    udu_versus_covariance(10_000_000);
}

/// docs/model.md §5 rigid flap (e = 0) in ψ: β'' + M_c(ψ)β' + M_k(ψ)β = M_θ(ψ)θ + C(ψ).
struct Flap {
    gamma: f64,
    nu2: f64,
    mu: f64,
    lambda: f64,
}

impl Flap {
    fn mc(&self, p: f64) -> f64 {
        self.gamma / 8.0 * (1.0 + 4.0 / 3.0 * self.mu * p.sin())
    }
    fn mk(&self, p: f64) -> f64 {
        self.nu2
            + self.gamma / 8.0 * (4.0 / 3.0 * self.mu * p.cos() + self.mu.powi(2) * (2.0 * p).sin())
    }
    fn mth(&self, p: f64) -> f64 {
        self.gamma / 8.0
            * (1.0 + 8.0 / 3.0 * self.mu * p.sin() + 2.0 * self.mu.powi(2) * p.sin().powi(2))
    }
    fn c(&self, p: f64) -> f64 {
        -self.gamma / 8.0 * (4.0 / 3.0 * self.lambda + 2.0 * self.lambda * self.mu * p.sin())
    }
    fn accel(&self, p: f64, b: f64, bd: f64, th: f64) -> f64 {
        -self.mc(p) * bd - self.mk(p) * b + self.mth(p) * th + self.c(p)
    }
}

fn pitch(p: f64) -> f64 {
    // collective + multiharmonic perturbation at frequencies incommensurate with 1/rev
    0.1 + 0.02 * (0.37 * p).sin()
        + 0.015 * (1.73 * p + 0.4).sin()
        + 0.012 * (2.91 * p + 1.0).sin()
        + 0.01 * (0.83 * p + 2.0).sin()
        + 0.008 * (4.3 * p).sin()
}

#[test]
fn periodic_regression_recovers_rigid_flap_coefficients() {
    let f = Flap {
        gamma: 8.0,
        nu2: 1.0,
        mu: 0.3,
        lambda: 0.05,
    };
    let g8 = f.gamma / 8.0;
    let omega = 40.0; // rad/s: the regression normalises q̇ by Ω and q̈ by Ω²
    let per_rev = 64;
    let revs = 60;
    let h = 2.0 * std::f64::consts::PI / per_rev as f64;
    let n = per_rev * revs;
    let (mut b, mut bd) = (0.0f64, 0.0f64);
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let (mut psi, mut q, mut qd, mut qdd, mut th) = (vec![], vec![], vec![], vec![], vec![]);
    for k in 0..n + 10 * per_rev {
        let p = k as f64 * h;
        if k >= 10 * per_rev {
            // measured states in time: q̇ = Ωβ', q̈ = Ω²β'' (+ 0.5 % noise on the acceleration)
            psi.push(p);
            q.push(b);
            qd.push(omega * bd);
            let acc = f.accel(p, b, bd, pitch(p));
            qdd.push(omega * omega * (acc + 0.005 * 0.05 * rng.sample::<f64, _>(StandardNormal)));
            th.push(pitch(p));
        }
        // RK4 step in ψ
        let d = |p: f64, b: f64, bd: f64| (bd, f.accel(p, b, bd, pitch(p)));
        let (k1b, k1d) = d(p, b, bd);
        let (k2b, k2d) = d(p + h / 2.0, b + h / 2.0 * k1b, bd + h / 2.0 * k1d);
        let (k3b, k3d) = d(p + h / 2.0, b + h / 2.0 * k2b, bd + h / 2.0 * k2d);
        let (k4b, k4d) = d(p + h, b + h * k3b, bd + h * k3d);
        b += h / 6.0 * (k1b + 2.0 * k2b + 2.0 * k3b + k4b);
        bd += h / 6.0 * (k1d + 2.0 * k2d + 2.0 * k3d + k4d);
    }
    let om = vec![omega; psi.len()];
    let spec = PeriodicSpec {
        n_modes: 1,
        harmonics: 2,
        coupled: false,
        with_constant: true,
        lambda: 1.0,
        p0: 1e6,
    };
    let fit = fit_periodic(
        spec,
        PeriodicSamples {
            psi: &psi,
            omega: &om,
            q: &[&q],
            qdot: &[&qd],
            qddot: &[&qdd],
            theta: &th,
        },
    )
    .unwrap();
    let c = &fit.coefficients[0];
    let mu = f.mu;
    // closed form (sin²ψ = (1 − cos 2ψ)/2): [c0, 1c, 1s, 2c, 2s]
    let mk = [f.nu2, g8 * 4.0 / 3.0 * mu, 0.0, 0.0, g8 * mu * mu];
    let mc = [g8, 0.0, g8 * 4.0 / 3.0 * mu, 0.0, 0.0];
    let mth = [
        g8 * (1.0 + mu * mu),
        0.0,
        g8 * 8.0 / 3.0 * mu,
        -g8 * mu * mu,
        0.0,
    ];
    let cf = [
        -g8 * 4.0 / 3.0 * f.lambda,
        0.0,
        -g8 * 2.0 * f.lambda * mu,
        0.0,
        0.0,
    ];
    let flat = |x: &FourierCoefficient| [x.constant, x.cos[0], x.sin[0], x.cos[1], x.sin[1]];
    for (name, est, exact) in [
        ("M_k", flat(&c.stiffness[0]), mk),
        ("M_c", flat(&c.damping[0]), mc),
        ("M_theta", flat(&c.pitch), mth),
        ("C", flat(c.forcing.as_ref().unwrap()), cf),
    ] {
        for i in 0..5 {
            // 2 % of the closed-form value; zero entries within 2 % of the constant part
            let tol = 0.02
                * if exact[i].abs() > 0.0 {
                    exact[i].abs()
                } else {
                    exact[0].abs()
                };
            assert!(
                (est[i] - exact[i]).abs() <= tol,
                "{name}[{i}] = {} vs closed form {}",
                est[i],
                exact[i]
            );
        }
    }
    // time history: last samples follow the closed form along ψ
    let last = fit.history[0].last().unwrap();
    let p = *psi.last().unwrap();
    assert_relative_eq!(last[0], f.mk(p), max_relative = 0.02);
    assert_relative_eq!(last[2], f.mth(p), max_relative = 0.02);
}

#[test]
fn rls_rejects_bad_samples_and_settings() {
    assert_eq!(
        UduRls::new(3, 1.5, 1.0).unwrap_err().to_string(),
        "lambda = 1.5 must be in (0, 1] (forgetting factor)"
    );
    let mut r = UduRls::new(2, 1.0, 1.0).unwrap();
    assert_eq!(
        r.update(&[1.0, f64::NAN], 0.0).unwrap_err().to_string(),
        "phi[1] = NaN is not finite"
    );
    assert_eq!(r.updates(), 0);
}

#[test]
fn coupled_two_mode_regression_recovers_cross_terms() {
    // flap (ν² = 1) and first bending (ν² = 7.5) coupled through stiffness and damping, in ψ
    let k = [[1.0, 0.2], [0.3, 7.5]];
    let c = [[1.0, 0.1], [0.05, 0.3]];
    let m = [1.0, 0.4];
    let f0 = [-0.1, 0.02];
    let acc = |q: [f64; 2], qd: [f64; 2], th: f64| {
        let mut a = [0.0; 2];
        for j in 0..2 {
            a[j] = -k[j][0] * q[0] - k[j][1] * q[1] - c[j][0] * qd[0] - c[j][1] * qd[1]
                + m[j] * th
                + f0[j];
        }
        a
    };
    let omega = 35.0;
    let h = 2.0 * std::f64::consts::PI / 64.0;
    let (mut q, mut qd) = ([0.0f64; 2], [0.0f64; 2]);
    let mut s: Vec<Vec<f64>> = vec![Vec::new(); 8];
    for n in 0..64 * 40 {
        let p = n as f64 * h;
        let th = pitch(p);
        let a = acc(q, qd, th);
        s[0].push(p);
        for j in 0..2 {
            s[1 + j].push(q[j]);
            s[3 + j].push(omega * qd[j]);
            s[5 + j].push(omega * omega * a[j]);
        }
        s[7].push(th);
        // RK4 in ψ on (q, q')
        let d = |p: f64, q: [f64; 2], qd: [f64; 2]| (qd, acc(q, qd, pitch(p)));
        let add = |x: [f64; 2], y: [f64; 2], s: f64| [x[0] + s * y[0], x[1] + s * y[1]];
        let (k1q, k1d) = d(p, q, qd);
        let (k2q, k2d) = d(p + h / 2.0, add(q, k1q, h / 2.0), add(qd, k1d, h / 2.0));
        let (k3q, k3d) = d(p + h / 2.0, add(q, k2q, h / 2.0), add(qd, k2d, h / 2.0));
        let (k4q, k4d) = d(p + h, add(q, k3q, h), add(qd, k3d, h));
        for j in 0..2 {
            q[j] += h / 6.0 * (k1q[j] + 2.0 * k2q[j] + 2.0 * k3q[j] + k4q[j]);
            qd[j] += h / 6.0 * (k1d[j] + 2.0 * k2d[j] + 2.0 * k3d[j] + k4d[j]);
        }
    }
    let om = vec![omega; s[0].len()];
    let spec = PeriodicSpec {
        n_modes: 2,
        harmonics: 1,
        coupled: true,
        with_constant: true,
        lambda: 1.0,
        p0: 1e8,
    };
    let fit = fit_periodic(
        spec,
        PeriodicSamples {
            psi: &s[0],
            omega: &om,
            q: &[&s[1], &s[2]],
            qdot: &[&s[3], &s[4]],
            qddot: &[&s[5], &s[6]],
            theta: &s[7],
        },
    )
    .unwrap();
    for j in 0..2 {
        let mc = &fit.coefficients[j];
        for i in 0..2 {
            assert!(
                (mc.stiffness[i].constant - k[j][i]).abs() < 1e-5,
                "k{j}{i} = {}",
                mc.stiffness[i].constant
            );
            assert!(
                (mc.damping[i].constant - c[j][i]).abs() < 1e-5,
                "c{j}{i} = {}",
                mc.damping[i].constant
            );
            assert!(mc.stiffness[i].cos[0].abs() < 1e-5 && mc.damping[i].sin[0].abs() < 1e-5);
        }
        assert!((mc.pitch.constant - m[j]).abs() < 1e-5);
        assert!((mc.forcing.as_ref().unwrap().constant - f0[j]).abs() < 1e-5);
    }
}

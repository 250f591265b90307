//! Balance calibration against synthetic load cases made from a known H.

use approx::assert_relative_eq;
use nalgebra::Matrix6;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal, Uniform};

use crate::daq::*;

/// A balance matrix shaped like the thesis's (dominant diagonal, small couplings).
fn true_h() -> Matrix6<f64> {
    Matrix6::from_row_slice(&[
        31.0, 0.33, 0.13, -0.21, 2.8, 5.7, //
        0.02, 12.2, 0.26, 1.29, 5.6, 1.3, //
        -2.35, 0.78, 30.8, -4.68, -3.59, -2.3, //
        0.19, 0.04, 0.13, 10.8, -2.35, -4.2, //
        -0.26, 0.09, 2.42, -3.71, 14.0, 3.7, //
        -3.2, 5.1, 1.0, -1.1, -3.5, 11.5,
    ])
}

/// Six single-component load cases of 21 levels each, plus `extra` combined-load samples in a
/// seventh case; recorded loads carry noise of std `sigma`. Zero readings are random offsets.
fn cases(h: &Matrix6<f64>, sigma: f64, extra: usize, rng: &mut ChaCha8Rng) -> Vec<LoadCase> {
    let hinv = h.try_inverse().unwrap();
    let noise = Normal::new(0.0, sigma.max(1e-300)).unwrap();
    let offset = Uniform::new(-0.2, 0.2).unwrap();
    let make = |loads: Vec<[f64; 6]>, rng: &mut ChaCha8Rng| {
        let x0: [f64; 6] = std::array::from_fn(|_| offset.sample(rng));
        let mut c = LoadCase {
            zero_loads: [0.0; 6],
            zero_voltages: x0,
            loads: Vec::new(),
            voltages: Vec::new(),
        };
        for y in loads {
            let x = hinv * nalgebra::Vector6::from_row_slice(&y);
            c.voltages.push(std::array::from_fn(|i| x0[i] + x[i]));
            c.loads.push(std::array::from_fn(|i| {
                y[i] + if sigma > 0.0 { noise.sample(rng) } else { 0.0 }
            }));
        }
        c
    };
    let mut out = Vec::new();
    for comp in 0..6 {
        let loads = (0..21)
            .map(|k| {
                let mut y = [0.0; 6];
                y[comp] = 10.0 * (k as f64 - 10.0);
                y
            })
            .collect();
        out.push(make(loads, rng));
    }
    if extra > 0 {
        let u = Uniform::new(-100.0, 100.0).unwrap();
        let loads = (0..extra)
            .map(|_| std::array::from_fn(|_| u.sample(rng)))
            .collect();
        out.push(make(loads, rng));
    }
    out
}

#[test]
fn noise_free_cases_give_h_exactly() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let c = calibrate(&cases(&true_h(), 0.0, 0, &mut rng)).unwrap();
    assert_relative_eq!(c.h, true_h(), max_relative = 1e-10, epsilon = 1e-10);
    assert_eq!(c.samples, 126);
    assert!(c.residual_std.iter().all(|&s| s < 1e-9));
}

#[test]
fn noisy_cases_recover_h_within_the_reported_covariance() {
    let sigma = 0.5;
    let h = true_h();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let c = calibrate(&cases(&h, sigma, 0, &mut rng)).unwrap();
    // Each entry's error over its reported standard error is ~N(0, 1); 36 of them.
    let z = (c.h - h).component_div(&c.standard_errors);
    let chi2: f64 = z.iter().map(|v| v * v).sum();
    assert!(z.amax() < 4.5, "largest |z| = {}", z.amax());
    assert!((10.0..75.0).contains(&chi2), "chi2 = {chi2} for 36 entries");
    // The residual standard deviations estimate the noise (120 degrees of freedom).
    for s in c.residual_std {
        assert_relative_eq!(s, sigma, max_relative = 0.25);
    }
    // Monte Carlo: the spread of the estimates matches the covariance reported.
    let reps = 300;
    let mut sum = Matrix6::zeros();
    let mut sum2 = Matrix6::zeros();
    let mut se = Matrix6::zeros();
    for _ in 0..reps {
        let c = calibrate(&cases(&h, sigma, 0, &mut rng)).unwrap();
        let d = c.h - h;
        sum += d;
        sum2 += d.component_mul(&d);
        se += c.standard_errors;
    }
    let n = f64::from(reps);
    let mean = sum / n;
    let sd = (sum2 / n - mean.component_mul(&mean)).map(f64::sqrt);
    let se = se / n;
    for (a, b) in crate::testing::zip_eq(sd.iter(), se.iter()) {
        assert_relative_eq!(*a, *b, max_relative = 0.2);
    }
    // The mean error is within 4 standard errors of the mean.
    assert!((mean.component_div(&se) * n.sqrt()).amax() < 4.5);
}

#[test]
fn applying_h_to_a_run_gives_the_loads() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let cs = cases(&true_h(), 0.0, 5, &mut rng);
    let c = calibrate(&cs).unwrap();
    let last = cs.last().unwrap();
    let y = c.apply_run(&last.voltages, &last.zero_voltages);
    for (a, b) in crate::testing::zip_eq(&y, &last.loads) {
        for i in 0..6 {
            assert_relative_eq!(a[i], b[i], epsilon = 1e-8);
        }
    }
    assert!(c.residuals(&cs).iter().flatten().all(|r| r.abs() < 1e-8));
}

#[test]
fn a_run_zeroed_at_a_row_is_the_run_applied_with_that_row_as_zero() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let cs = cases(&true_h(), 0.0, 5, &mut rng);
    let c = calibrate(&cs).unwrap();
    let run = &cs.last().unwrap().voltages;
    let y = c.apply_run_zeroed_at(run, 2).unwrap();
    // Row 2 is its own zero: no load; every row as by hand, y = H (x − x₂).
    assert!(y[1].iter().all(|v| v.abs() < 1e-12));
    for (x, yi) in crate::testing::zip_eq(run, &y) {
        for i in 0..6 {
            let by_hand: f64 = (0..6).map(|j| c.h[(i, j)] * (x[j] - run[1][j])).sum();
            assert_relative_eq!(yi[i], by_hand, epsilon = 1e-9);
        }
    }
    for bad in [0, run.len() + 1, usize::MAX] {
        let e = c.apply_run_zeroed_at(run, bad).unwrap_err().to_string();
        let rows = run.len();
        assert_eq!(
            e,
            format!("zero_row = {bad} must be between 1 and the run's {rows} rows")
        );
    }
}

/// Cases 1–5 with channel N off (its recorded voltage set to 0), and a last case with it on.
fn partial_cases(h: &Matrix6<f64>, sigma: f64, combined: bool) -> (Vec<LoadCase>, Vec<LoadCase>) {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut all = cases(h, sigma, if combined { 40 } else { 0 }, &mut rng);
    let last = if combined {
        all.pop().unwrap()
    } else {
        all.remove(5)
    };
    let mut first: Vec<LoadCase> = all.into_iter().take(5).collect();
    for c in &mut first {
        for x in &mut c.voltages {
            x[5] = 0.0;
        }
        c.zero_voltages[5] = 0.0;
    }
    (first, vec![last])
}

#[test]
fn the_missing_channel_procedure_reproduces_h_when_the_channel_is_redundant() {
    // The missing voltage does not enter the other five loads (A = 0): the thesis's procedure
    // is then exact, given a last load set that moves all six voltages.
    let mut h = true_h();
    for i in 0..5 {
        h[(i, 5)] = 0.0;
    }
    let (first, last) = partial_cases(&h, 0.0, true);
    let p = calibrate_with_missing_channel(&first, &last, 5).unwrap();
    assert_eq!(p.step1_rank, 6);
    assert_relative_eq!(p.h, h, max_relative = 1e-9, epsilon = 1e-9);
    // With noise it agrees with the full calibration of the same loads within their errors.
    let (first, last) = partial_cases(&h, 0.5, true);
    let p = calibrate_with_missing_channel(&first, &last, 5).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let full = calibrate(&cases(&h, 0.5, 40, &mut rng)).unwrap();
    let z = (p.h - full.h).component_div(&full.standard_errors);
    assert!(
        z.amax() < 8.0,
        "largest difference {} standard errors",
        z.amax()
    );
    for s in p.residual_rms {
        assert_relative_eq!(s, 0.5, max_relative = 0.3);
    }
}

#[test]
fn with_yaw_coupling_step_2_returns_the_schur_complement() {
    // A ≠ 0: the first five cases, with the yaw voltage unseen, give H5 − A C⁻¹ B, not H5.
    let h = true_h();
    let (first, last) = partial_cases(&h, 0.0, true);
    let p = calibrate_with_missing_channel(&first, &last, 5).unwrap();
    let h5 = h.fixed_view::<5, 5>(0, 0).into_owned();
    let a = h.fixed_view::<5, 1>(0, 5).into_owned();
    let b = h.fixed_view::<1, 5>(5, 0).into_owned();
    let schur = h5 - a * b / h[(5, 5)];
    assert_relative_eq!(
        p.h.fixed_view::<5, 5>(0, 0).into_owned(),
        schur,
        max_relative = 1e-9,
        epsilon = 1e-9
    );
    // B and C come from the last set alone and are right.
    assert_relative_eq!(
        p.h.row(5).into_owned(),
        h.row(5).into_owned(),
        max_relative = 1e-9
    );
}

#[test]
fn a_pure_yaw_last_set_leaves_step_1_rank_deficient() {
    let (first, last) = partial_cases(&true_h(), 0.0, false);
    let p = calibrate_with_missing_channel(&first, &last, 5).unwrap();
    assert_eq!(p.step1_rank, 1);
}

#[test]
fn unusable_calibration_data_is_refused() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let cs = cases(&true_h(), 0.0, 0, &mut rng);
    // Five cases, one component never loaded: the sixth singular value is zero.
    let e = calibrate(&cs[..5]).unwrap_err().to_string();
    assert!(
        e.starts_with(
            "balance calibration: the voltages span only 5 of 6 directions (singular values "
        ) && e.ends_with(", 0.000e0): every component must be loaded on its own in some case"),
        "{e}"
    );
    let mut bad = cs[0].clone();
    bad.loads.pop();
    assert_eq!(
        calibrate(&[bad]).unwrap_err().to_string(),
        "balance calibration: load case 1 has 20 load samples but 21 voltage samples"
    );
    assert_eq!(
        calibrate_with_missing_channel(&cs, &cs, 6)
            .unwrap_err()
            .to_string(),
        "balance calibration: missing channel 6 does not exist: channels are 0..=5 (X L M Z Y N)"
    );
}

/// A table typed by hand: case 2 listed first, then case 1 interleaved; each case's zero
/// reading is the mean of its zero rows, the other rows are its samples; a case with no zero
/// row is refused with its number.
#[test]
fn load_cases_gather_rows_by_case_in_order_of_appearance() {
    let case = [2.0, 2.0, 1.0, 2.0, 1.0];
    let zero = [1.0, 0.0, 1.0, 1.0, 0.0];
    let x = [0.0, 10.0, 0.0, 2.0, 20.0];
    let v = [1.0, 3.0, 0.5, 2.0, 4.5];
    let none = [0.0; 5];
    let loads = [&x[..], &none, &none, &none, &none, &none];
    let volts = [&v[..], &none, &none, &none, &none, &none];
    let cases = load_cases(&case, &zero, loads, volts).unwrap();
    assert_eq!(cases.len(), 2);
    assert_eq!(cases[0].zero_loads[0].to_bits(), 1f64.to_bits()); // (0 + 2) / 2
    assert_eq!(cases[0].zero_voltages[0].to_bits(), 1.5f64.to_bits()); // (1 + 2) / 2
    assert_eq!(cases[0].loads, vec![[10.0, 0.0, 0.0, 0.0, 0.0, 0.0]]);
    assert_eq!(cases[1].voltages, vec![[4.5, 0.0, 0.0, 0.0, 0.0, 0.0]]);
    let zero = [1.0, 0.0, 0.0, 1.0, 0.0];
    let e = load_cases(&case, &zero, loads, volts).unwrap_err();
    assert_eq!(e, DaqError::NoZeroReading { case: 1 });
}

/// The RMS of residuals of a calibration from exact data is zero; with one case perturbed by a
/// known load offset `d` on one sample of `n`, the RMS of that component is `d/√n` once H is
/// held fixed (residuals computed against the exact H).
#[test]
fn residual_rms_is_the_root_mean_square_of_the_residuals() {
    let h = true_h();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut cs = cases(&h, 0.0, 0, &mut rng);
    let cal = calibrate(&cs).unwrap();
    assert!(cal.residual_rms(&cs).iter().all(|&r| r < 1e-9));
    let exact = BalanceCalibration { h, ..cal };
    let n: usize = cs.iter().map(|c| c.loads.len()).sum();
    cs[0].loads[0][2] += 3.0;
    let rms = exact.residual_rms(&cs);
    assert_relative_eq!(rms[2], 3.0 / (n as f64).sqrt(), max_relative = 1e-9);
}

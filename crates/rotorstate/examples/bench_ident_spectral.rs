//! Times the identification and spectral work that `peers/bench_ident_spectral.py` runs in
//! numpy/scipy, on the same deterministic data (an LCG both sides implement), and prints one
//! JSON object with median times (s) and accuracies. Run:
//! `cargo run --release -p rotorstate --example bench_ident_spectral`.

use rotorstate::ident::*;
use rotorstate::lti::poly_mul;
use rotorstate::spectral::WelchSpec;
use std::time::Instant;

#[path = "../benches/shared/data.rs"]
mod data;
use data::*;

fn median<F: FnMut()>(reps: usize, mut f: F) -> f64 {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[reps / 2]
}

fn main() {
    let (y, u) = bj_data(1_000_000);
    let orders = ArxOrders::siso(4, 2, 1);
    let mut theta = Vec::new();
    let t_arx = median(7, || {
        let mut acc = ArxAccumulator::new(orders.clone()).unwrap();
        acc.push_block(&y, &[&u]);
        let fit = acc.finish().unwrap();
        theta = fit.model.a[1..].to_vec();
        theta.extend_from_slice(&fit.model.b[0]);
    });
    let mut plan = WelchSpec::new(175.0, 1024).plan().unwrap();
    let t_welch = median(7, || {
        std::hint::black_box(plan.psd(&y).unwrap());
    });
    let t_csd = median(7, || {
        std::hint::black_box(plan.csd(&u, &y).unwrap());
    });
    let t_coh = median(7, || {
        std::hint::black_box(plan.coherence(&u, &y).unwrap());
    });
    let (yb, ub) = bj_data(10_000);
    let data = IoData::siso(yb, ub, 1.0 / 175.0).unwrap();
    // one warm-up fit, then the median of 7 — as the Python side times scipy
    let mut bjfit = Some(bj(&data, 2, 2, 4, 4, 1).unwrap());
    let t_bj = median(7, || {
        bjfit = Some(bj(&data, 2, 2, 4, 4, 1).unwrap());
    });
    let bjfit = bjfit.unwrap();
    let truth_f = poly_mul(&[1.0, -1.5, 0.7], &[1.0, -0.4, 0.3]);
    let truth_d = poly_mul(&[1.0, -1.2, 0.6], &[1.0, 0.3, 0.4]);
    let mut truth = vec![1.0, 0.5, 0.5, 0.2];
    truth.extend_from_slice(&truth_d[1..]);
    truth.extend_from_slice(&truth_f[1..]);
    let m = &bjfit.model;
    let mut est = m.b[0].clone();
    est.extend_from_slice(&m.c[1..]);
    est.extend_from_slice(&m.d[1..]);
    est.extend_from_slice(&m.f[0][1..]);
    let err = est
        .iter()
        .zip(&truth)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt();
    // RLS updates per second, n = 6 (ARX(4,2)) and n = 20
    let mut rates = Vec::new();
    for n in [6usize, 20] {
        let phi = lcg(n * 1000, 7);
        let ys = lcg(1000, 8);
        let mut r = UduRls::new(n, 0.999, 1e3).unwrap();
        let reps = 200;
        let t = median(5, || {
            for _ in 0..reps {
                for k in 0..1000 {
                    r.update(&phi[k * n..(k + 1) * n], ys[k]).unwrap();
                }
            }
        });
        rates.push((n, 1000.0 * reps as f64 / t));
    }
    println!(
        "{{\"arx_4_2_1e6_s\": {t_arx:.6e}, \"arx_theta\": {theta:?}, \"welch_1e6_s\": {t_welch:.6e}, \"csd_1e6_s\": {t_csd:.6e}, \"coherence_1e6_s\": {t_coh:.6e}, \"bj_1e4_s\": {t_bj:.6e}, \"bj_loss\": {:e}, \"bj_param_error\": {err:e}, \"bj_theta\": {est:?}, \"bj_iterations\": {}, \"udu_rls_updates_per_s\": {{\"6\": {:.4e}, \"20\": {:.4e}}}}}",
        bjfit.report.loss, bjfit.iterations, rates[0].1, rates[1].1
    );
}

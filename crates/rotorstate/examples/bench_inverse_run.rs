//! The Rust side of `peers/bench_python.py`'s estimator rows: the inverse-model filter of the
//! bittanti-lovera preset (K = 2, stations 0.3 R and 0.8 R, α = 5 rad/s, H = 4, 20 kHz — the
//! configuration the Python script designs) streamed over 10⁶ samples by `Estimator::step`,
//! storing q and q̇ per sample as `InverseFilter.run` does, and by `estimate_batch`; and the
//! work `rotorstate.identify.arx` / `.bj` do once the arrays are copied in: `IoData::new` and
//! `ModelSpec::fit_one_step` (ARX(4,2,1) on 10⁶ samples: the least squares, covariance and
//! one-step fit, the simulation fit left for when it is read; BJ(2,2,4,4,1) on 10⁴, whole) on the records of `bench_ident_spectral`. Prints one
//! JSON object: median seconds of 7 runs and ns per sample. Run:
//! `cargo run --release -p rotorstate --example bench_inverse_run` (or `--profile
//! python-release`, the profile the Python package is built in).

use rotorstate::estimate::{
    estimate_batch, AlphaSpec, Estimator, InverseFilterSpec, ModalEstimate,
};
use rotorstate::ident::{Family, IoData, ModelSpec, PemOptions};
use rotorstate::scenario::{preset_text, Config};
use std::hint::black_box;
use std::time::Instant;

#[path = "../benches/shared/data.rs"]
mod data;

/// `ModelSpec::fit_one_step` of `family` with `orders` on `y`, `u` (the data checked and owned as the Python
/// binding makes them), median of 7.
fn fit_time(family: Family, orders: &[i64], y: &[f64], u: &[f64]) -> f64 {
    let spec = ModelSpec::from_orders(family, orders, 1, PemOptions::default()).expect("orders");
    median(7, || {
        let d = IoData::new(
            vec![y.to_vec()],
            vec![u.to_vec()],
            1.0,
            vec!["y".into()],
            vec!["u".into()],
        )
        .expect("data");
        // what the binding runs: the least squares alone for ARX (its simulation fit is made
        // when read), the whole prediction-error fit for BJ
        black_box(spec.fit_one_step(&d).expect("fit"));
    })
}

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
    let text = preset_text("bittanti-lovera").expect("preset");
    let setup = Config::from_toml_with_overrides(text, &[])
        .and_then(|c| c.check())
        .expect("configuration");
    let modes = setup.blade.modes_at(setup.rotor.speed()).expect("modes");
    let x = setup
        .stations_or_configured(&["0.3".into(), "0.8".into()], "sensors")
        .expect("stations");
    let mut f = InverseFilterSpec::new(2, x, AlphaSpec::Given(5.0), 4, 20_000.0)
        .design(&modes)
        .expect("design");
    let n = 1_000_000usize;
    // The same kind of data as the script (any finite data costs the same arithmetic).
    let acc: Vec<f64> = (0..2 * n).map(|i| (0.001 * i as f64).sin()).collect();
    let psi: Vec<f64> = (0..n).map(|t| 0.01 * t as f64).collect();
    let mut out = ModalEstimate::new(2);
    let run = median(7, || {
        f.reset();
        let (mut q, mut qd) = (Vec::with_capacity(2 * n), Vec::with_capacity(2 * n));
        let mut valid = Vec::with_capacity(n);
        for (row, &p) in acc.chunks_exact(2).zip(&psi) {
            f.step(row, p, &mut out);
            q.extend_from_slice(&out.position);
            qd.extend_from_slice(&out.velocity);
            valid.push(out.valid);
        }
        black_box((q, qd, valid));
    });
    let channels: Vec<Vec<f64>> = (0..2)
        .map(|c| acc.iter().skip(c).step_by(2).copied().collect())
        .collect();
    let refs: Vec<&[f64]> = channels.iter().map(Vec::as_slice).collect();
    let batch = median(7, || {
        f.reset();
        black_box(estimate_batch(&mut f, &refs, &psi));
    });
    let (y, u) = data::bj_data(1_000_000);
    let arx = fit_time(Family::Arx, &[4, 2, 1], &y, &u);
    let (y, u) = data::bj_data(10_000);
    let bj = fit_time(Family::BoxJenkins, &[2, 2, 4, 4, 1], &y, &u);
    println!(
        "{{\"step_loop_1e6_s\": {run:e}, \"step_ns\": {:.3}, \"estimate_batch_1e6_s\": {batch:e}, \
         \"arx_fit_1e6_s\": {arx:e}, \"bj_fit_1e4_s\": {bj:e}}}",
        run / n as f64 * 1e9
    );
}

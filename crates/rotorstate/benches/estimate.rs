//! Estimator benchmarks (BENCHMARKS.md): streaming cost per sample for K = 1, 2, 4; batch
//! throughput of second-order sections on 8 channels × 1,000,000 samples (compare with
//! `peers/sosfilt_bench.py`); placement evaluations per second and 4 sensors among 100 stations.
//! Everything is designed and allocated outside the timed loops.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rotorstate::blade::{BladeModes, Mode, ModeShape, ShapeCurve};
use rotorstate::estimate::{
    AlphaSpec, Arrangement, Estimator, HarmonicEstimatorSpec, InverseFilterSpec,
    KinematicObserverSpec, ModalEstimate, ObserverGains,
};
use rotorstate::lti::{Section, Sos};
use rotorstate::placement::{place, Objective, PlacementSpec};
use rotorstate::spillover::SpilloverArrangement;

/// Rigid flap + `n − 1` odd-polynomial bending shapes on the bittanti-lovera geometry.
fn blade(n: usize) -> BladeModes {
    let (r, e, omega) = (8.0, 0.3, 27.0);
    let modes = (0..n)
        .map(|j| Mode {
            shape: if j == 0 {
                ModeShape::rigid_flap(e, r)
            } else {
                // Distinct shapes ξ^(2j+1) − c ξ with η(1) = 1.
                let p = 2 * j as i32 + 1;
                ModeShape::new(
                    ShapeCurve::Polynomial {
                        powers: vec![1, p],
                        coefficients: vec![-(j as f64) * 0.8, 1.0 + j as f64 * 0.8],
                    },
                    e,
                    r,
                )
            },
            frequency: omega * (1.0 + 2.5 * j as f64),
            nonrotating_frequency: 0.0,
            southwell: 1.0,
            generalised_mass: 1.0,
            damping_ratio: 0.0,
        })
        .collect();
    BladeModes {
        rotor_speed: omega,
        radius: r,
        root: e,
        modes,
    }
}

fn stations(k: usize) -> Vec<f64> {
    (0..k)
        .map(|i| 8.0 * (0.15 + 0.8 * (i as f64 + 0.5) / k as f64))
        .collect()
}

fn streaming(c: &mut Criterion) {
    let fs = 2000.0;
    let b = blade(5);
    let mut g = c.benchmark_group("stream_per_sample");
    let samples: Vec<Vec<f64>> = (0..1024)
        .map(|t| (0..8).map(|i| (0.01 * t as f64 + i as f64).sin()).collect())
        .collect();
    for k in [1usize, 2, 4] {
        let f = InverseFilterSpec::new(k, stations(k), AlphaSpec::Given(5.0), 4, 20_000.0)
            .design(&b)
            .unwrap();
        run(&mut g, "inverse", k, f, &samples);
        let gains = ObserverGains::PerRev(vec![(3.0, 4.0); k]);
        let o = KinematicObserverSpec::new(k, stations(2 * k), gains, 4, fs)
            .design(&b)
            .unwrap();
        run(&mut g, "kinematic", k, o, &samples);
        let h = HarmonicEstimatorSpec::new(k, stations(k), Arrangement::Inverse, 4, fs)
            .design(&b)
            .unwrap();
        run(&mut g, "harmonic", k, h, &samples);
    }
    g.finish();
}

fn run<E: Estimator>(
    g: &mut criterion::BenchmarkGroup<criterion::measurement::WallTime>,
    name: &str,
    k: usize,
    mut est: E,
    samples: &[Vec<f64>],
) {
    let m = est.sensors();
    let mut out = ModalEstimate::new(k);
    g.bench_with_input(BenchmarkId::new(name, k), &k, |bch, _| {
        let mut t = 0usize;
        bch.iter(|| {
            let s = &samples[t & 1023][..m];
            est.step(black_box(s), t as f64 * 0.01, &mut out);
            t += 1;
            black_box(out.position[0])
        })
    });
}

/// The sections shared with `peers/sosfilt_bench.py`: section s (0..4) has poles at radius
/// 0.99 − 0.01 s and angle 0.05 (s + 1) rad, numerator [1, 0.5, 0.25].
pub fn bench_sections() -> Sos {
    Sos {
        sections: (0..4)
            .map(|s| {
                let (rho, th) = (0.99 - 0.01 * s as f64, 0.05 * (s as f64 + 1.0));
                Section {
                    b: [1.0, 0.5, 0.25],
                    a: [1.0, -2.0 * rho * th.cos(), rho * rho],
                }
            })
            .collect(),
    }
}

fn sos_batch(c: &mut Criterion) {
    let n = 1_000_000;
    let sos = bench_sections();
    // x[c][k] = sin(0.001 (c+1) k) + 0.5 cos(0.0037 k + c), as in the peer script.
    let x: Vec<Vec<f64>> = (0..8)
        .map(|ch| {
            (0..n)
                .map(|k| {
                    (0.001 * (ch as f64 + 1.0) * k as f64).sin()
                        + 0.5 * (0.0037 * k as f64 + ch as f64).cos()
                })
                .collect()
        })
        .collect();
    let mut y = vec![vec![0.0; n]; 8];
    let mut g = c.benchmark_group("sos_batch_8x1e6");
    g.sample_size(10);
    g.bench_function("rotorstate", |b| {
        b.iter(|| {
            let ins: Vec<&[f64]> = x.iter().map(|v| v.as_slice()).collect();
            let mut outs: Vec<&mut [f64]> = y.iter_mut().map(|v| v.as_mut_slice()).collect();
            sos.filter_channels(&ins, &mut outs);
        })
    });
    g.bench_function("rotorstate_one_channel_at_a_time", |b| {
        b.iter(|| {
            for (xi, yi) in x.iter().zip(y.iter_mut()) {
                sos.runner().run(xi, yi);
            }
        })
    });
    g.finish();
    // Checksum for the peer script (sum of the first channel's output).
    let s: f64 = y[0].iter().sum();
    eprintln!("sos_batch checksum channel 0: {s:.12e}");
}

fn placement(c: &mut Criterion) {
    let b = blade(4);
    let mut g = c.benchmark_group("placement");
    g.sample_size(10);
    let mut spec = PlacementSpec::new(
        4,
        2,
        SpilloverArrangement::Inverse,
        Objective::Spillover {
            harmonics: 4,
            weights: Vec::new(),
            amplitudes: None,
        },
    );
    spec.grid = 100;
    spec.bounds = (0.1, 1.0);
    spec.min_spacing = 0.0;
    spec.refine = false;
    let rep = place(&b, &spec).unwrap();
    eprintln!(
        "placement 4 of 100: {} evaluations, best {:?}",
        rep.evaluations, rep.best
    );
    g.bench_function("4_of_100_spillover_K2", |bch| {
        bch.iter(|| black_box(place(&b, &spec).unwrap().evaluations))
    });
    g.finish();
}

criterion_group!(benches, streaming, sos_batch, placement);
criterion_main!(benches);

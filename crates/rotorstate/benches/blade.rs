//! Blade FEM benchmarks (BENCHMARKS.md): modes of the `bittanti-lovera` blade (uniform,
//! hinged) with 50, 100 and 200 elements, 6 modes, and a 100-point Campbell sweep.
//!
//! `cargo bench -p rotorstate --bench blade -- --warm-up-time 1 --measurement-time 3`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rotorstate::blade::{campbell, Blade, FemModel};
use rotorstate::scenario::Config;

fn blade(elements: usize, modes: usize) -> (Blade, f64) {
    let setup = Config::preset_with_overrides(
        "bittanti-lovera",
        &[
            format!("blade.elements={elements}"),
            format!("blade.modes={modes}"),
        ],
    )
    .and_then(|c| c.check())
    .expect("preset");
    let omega = setup.rotor.speed();
    (setup.blade, omega)
}

fn fem_modes(c: &mut Criterion) {
    let mut group = c.benchmark_group("fem_modes_6");
    for elements in [50, 100, 200] {
        let (b, omega) = blade(elements, 6);
        let fem = FemModel::new(&b).expect("model");
        // The eigen-solve on an assembled plan: what a speed sweep pays per speed.
        group.bench_with_input(BenchmarkId::new("solve", elements), &fem, |bench, fem| {
            bench.iter(|| fem.eigenpairs(black_box(omega), 6).expect("solve"))
        });
        // Everything from the checked blade: assembly, the non-rotating solve (Southwell
        // coefficients), the rotating solve and the normalised shapes.
        group.bench_with_input(BenchmarkId::new("from_blade", elements), &b, |bench, b| {
            bench.iter(|| b.modes_at(black_box(omega)).expect("modes"))
        });
    }
    group.finish();
}

fn campbell_sweep(c: &mut Criterion) {
    let (b, omega) = blade(50, 4);
    let speeds: Vec<f64> = (0..100).map(|k| 1.5 * omega * k as f64 / 99.0).collect();
    c.bench_function("campbell_100_speeds_50_elements_4_modes", |bench| {
        bench.iter(|| campbell(&b, black_box(&speeds)).expect("campbell"))
    });
}

criterion_group!(benches, fem_modes, campbell_sweep);
criterion_main!(benches);

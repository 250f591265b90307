//! Spectral benchmarks: Welch PSD, CSD and coherence on 10⁶ samples (Hann, nperseg 1024, 50%
//! overlap). `cargo bench -p rotorstate --bench spectral`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rotorstate::spectral::WelchSpec;
use std::hint::black_box;

#[path = "shared/data.rs"]
mod data;
use data::*;

fn welch_bench(c: &mut Criterion) {
    let n = 1_000_000;
    let x = lcg(n, 1);
    let y = lcg(n, 2);
    let mut plan = WelchSpec::new(175.0, 1024).plan().unwrap();
    let mut g = c.benchmark_group("welch_1e6");
    g.sample_size(20);
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("psd", |b| b.iter(|| black_box(plan.psd(&x).unwrap())));
    g.bench_function("csd", |b| b.iter(|| black_box(plan.csd(&x, &y).unwrap())));
    g.bench_function("coherence", |b| {
        b.iter(|| black_box(plan.coherence(&x, &y).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, welch_bench);
criterion_main!(benches);

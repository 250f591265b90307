//! Identification benchmarks: ARX(4,2) streaming QR on 10⁶ samples, Box–Jenkins (2,2,4,4) on
//! 10⁴ samples, UDUᵀ and covariance RLS updates. `cargo bench -p rotorstate --bench ident`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rotorstate::ident::*;
use std::hint::black_box;

#[path = "shared/data.rs"]
mod data;
use data::*;

fn arx_bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("arx_4_2");
    g.sample_size(10);
    for n in [10_000usize, 1_000_000] {
        let (y, u) = bj_data(n);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                let mut acc = ArxAccumulator::new(ArxOrders::siso(4, 2, 1)).unwrap();
                acc.push_block(&y, &[&u]);
                black_box(acc.finish().unwrap())
            })
        });
    }
    g.finish();
}

fn bj_bench(c: &mut Criterion) {
    let (y, u) = bj_data(10_000);
    let data = IoData::siso(y, u, 1.0 / 175.0).unwrap();
    let mut g = c.benchmark_group("bj_2_2_4_4");
    g.sample_size(10);
    g.bench_function("10000", |b| {
        b.iter(|| black_box(bj(&data, 2, 2, 4, 4, 1).unwrap()))
    });
    g.finish();
}

fn rls_bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("rls_update");
    for n in [6usize, 20] {
        let phi = lcg(n * 1000, 7);
        let ys = lcg(1000, 8);
        g.throughput(Throughput::Elements(1000));
        g.bench_with_input(BenchmarkId::new("udu", n), &n, |b, &n| {
            let mut r = UduRls::new(n, 0.999, 1e3).unwrap();
            b.iter(|| {
                for k in 0..1000 {
                    black_box(r.update(&phi[k * n..(k + 1) * n], ys[k]).unwrap());
                }
            })
        });
        g.bench_with_input(BenchmarkId::new("covariance", n), &n, |b, &n| {
            let mut r = CovarianceRls::new(n, 0.999, 1e3).unwrap();
            b.iter(|| {
                for k in 0..1000 {
                    black_box(r.update(&phi[k * n..(k + 1) * n], ys[k]).unwrap());
                }
            })
        });
    }
    g.finish();
}

criterion_group!(benches, arx_bench, bj_bench, rls_bench);
criterion_main!(benches);

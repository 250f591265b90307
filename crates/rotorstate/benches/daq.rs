//! Telemetry decoding throughput in MB/s of raw stream (BENCHMARKS.md), beside a
//! memory-bandwidth reference over the same buffer: a copy and a sum of u64 words.
//!
//! `cargo bench -p rotorstate --bench daq`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rotorstate::daq::{BitWriter, Frame, FrameFormat, FrameSynchronizer, SyncSettings};

/// `frames` PRDL frames of random data; with `damage`, one frame in 100 gets a corrupted sync,
/// one in 250 a bit slip and one in 1000 a 3-frame dropout.
fn stream(frames: usize, damage: bool) -> Vec<u8> {
    let format = FrameFormat::prdl();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut w = BitWriter::new();
    for k in 0..frames {
        let mut f: Vec<u32> = format.frame_with_data(
            &(0..format.data_words())
                .map(|_| rng.random::<u32>() & 0x3FF)
                .collect::<Vec<_>>(),
        );
        if damage && k % 1000 == 500 {
            for _ in 0..3 * 46 {
                w.push(0, 10);
            }
            continue;
        }
        if damage && k % 100 == 50 {
            f[0] ^= 0x155;
        }
        format.encode_frame(&f, &mut w);
        if damage && k % 250 == 125 {
            w.push_bit(true);
        }
    }
    w.into_bytes()
}

fn decode(c: &mut Criterion) {
    let mut g = c.benchmark_group("daq_decode");
    let frames = 100_000; // 5.75 MB of raw stream
    for damage in [false, true] {
        let bytes = stream(frames, damage);
        g.throughput(Throughput::Bytes(bytes.len() as u64));
        let name = if damage { "damaged" } else { "clean" };
        for chunk in [4096usize, 1 << 20] {
            g.bench_with_input(BenchmarkId::new(name, chunk), &bytes, |b, bytes| {
                b.iter(|| {
                    let mut sync =
                        FrameSynchronizer::new(FrameFormat::prdl(), SyncSettings::default())
                            .unwrap();
                    let mut acc = 0u64;
                    let mut sink = |f: &Frame<'_>| acc = acc.wrapping_add(u64::from(f.words[5]));
                    for c in bytes.chunks(chunk) {
                        sync.feed(c, &mut sink);
                    }
                    black_box(acc);
                    black_box(sync.finish())
                })
            });
        }
    }
    let bytes = stream(frames, false);
    g.bench_with_input(
        BenchmarkId::new("memcpy", bytes.len()),
        &bytes,
        |b, bytes| {
            let mut dst = vec![0u8; bytes.len()];
            b.iter(|| {
                dst.copy_from_slice(black_box(bytes));
                black_box(&dst);
            })
        },
    );
    g.bench_with_input(
        BenchmarkId::new("sum_u64", bytes.len()),
        &bytes,
        |b, bytes| {
            b.iter(|| {
                let s: u64 = black_box(bytes)
                    .chunks_exact(8)
                    .map(|c| u64::from_le_bytes(c.try_into().unwrap()))
                    .fold(0u64, |a, x| a.wrapping_add(x));
                black_box(s)
            })
        },
    );
    g.finish();
}

criterion_group!(benches, decode);
criterion_main!(benches);

//! The engine against the core's own batch run (`estimate_batch` on a freshly designed
//! estimator, blade by blade): the same estimates bit for bit from the start, and after a
//! sequence gap the estimates of a fresh estimator started at the first scan after it (the
//! documented reset policy); late, duplicate and malformed datagrams change nothing.

use rotorstate::estimate::{estimate_batch, AlphaSpec, ErrorMetric, EstimatorSpec, Method};
use rotorstate::record::blade_azimuth;
use rotorstate_io::config::{load_setup, Source};
use rotorstate_live::layout::{decode_control, encode_scan, ScanHeader};
use rotorstate_live::stats::Stats;
use rotorstate_live::{Engine, Outcome};

const FS: f64 = 1000.0;
const B: usize = 5;
const S: usize = 4;

fn scan(k: u64) -> (ScanHeader, Vec<f64>) {
    let t = k as f64 / FS;
    let acc = (0..B * S)
        .map(|i| (27.0 * t * (1 + i % 3) as f64 + 0.3 * i as f64).sin() * (1.0 + i as f64))
        .collect();
    let head = ScanHeader {
        seq: k,
        time: t,
        azimuth: (27.0 * t).rem_euclid(std::f64::consts::TAU),
    };
    (head, acc)
}

fn spec() -> EstimatorSpec {
    EstimatorSpec {
        method: Method::Inverse {
            alpha: AlphaSpec::ErrorBound {
                bound: 0.05,
                metric: ErrorMetric::Magnitude,
            },
        },
        modes: 3,
        sensors: vec![1, 2, 4],
        harmonics: 8,
    }
}

/// The core's batch estimates of blade `b` (from 0) over scans `seqs`, by a fresh estimator.
fn batch(b: usize, seqs: &[u64]) -> rotorstate::estimate::BatchEstimate {
    let setup = load_setup(Source::Preset("bittanti-lovera"), &[]).unwrap();
    let modes = setup.blade.modes_at(setup.rotor.speed()).unwrap();
    let stations: Vec<f64> = [1, 2, 4].iter().map(|&i| setup.sensors[i - 1]).collect();
    let mut est = spec().design(&modes, stations, FS).unwrap().estimator;
    let scans: Vec<_> = seqs.iter().map(|&k| scan(k)).collect();
    let channels: Vec<Vec<f64>> = [0, 1, 3]
        .iter()
        .map(|&i| scans.iter().map(|(_, a)| a[b * S + i]).collect())
        .collect();
    let refs: Vec<&[f64]> = channels.iter().map(Vec::as_slice).collect();
    let psi: Vec<f64> = scans
        .iter()
        .map(|(h, _)| blade_azimuth(h.azimuth, b + 1, B))
        .collect();
    estimate_batch(est.as_mut(), &refs, &psi)
}

#[test]
fn the_engine_steps_as_the_core_batch_does_and_resets_after_a_gap() {
    let setup = load_setup(Source::Preset("bittanti-lovera"), &[]).unwrap();
    let modes = setup.blade.modes_at(setup.rotor.speed()).unwrap();
    let mut engine = Engine::design(&spec(), setup.estimation_rotor(&modes), FS).unwrap();
    let stats = Stats::default();
    let before: Vec<u64> = (0..400).collect();
    let after: Vec<u64> = (450..900).collect();
    let mut buf = Vec::new();
    let mut out = Vec::new();
    for &k in before.iter().chain(&after) {
        let (h, a) = scan(k);
        encode_scan(&mut buf, &h, B, S, &a);
        if let Outcome::Estimated(_) = engine.process(&buf, &stats) {
            out.push(decode_control(engine.control()).unwrap());
        }
        // Noise between the scans: late, duplicate, garbage — all dropped.
        if k == 500 {
            let (h, a) = scan(499);
            encode_scan(&mut buf, &h, B, S, &a);
            assert!(matches!(engine.process(&buf, &stats), Outcome::Dropped(_)));
            assert!(matches!(
                engine.process(&[1, 2, 3], &stats),
                Outcome::Malformed(_)
            ));
            let (h, a) = scan(300);
            encode_scan(&mut buf, &h, B, S, &a);
            assert!(matches!(engine.process(&buf, &stats), Outcome::Dropped(_)));
        }
    }
    assert_eq!(out.len(), before.len() + after.len());
    let g = |c: &std::sync::atomic::AtomicU64| Stats::get(c);
    assert_eq!((g(&stats.lost), g(&stats.resets)), (50, 1));
    assert_eq!(
        (g(&stats.duplicate), g(&stats.late), g(&stats.malformed)),
        (1, 1, 1)
    );
    for b in 0..B {
        for (segment, offset) in [(&before, 0), (&after, before.len())] {
            let want = batch(b, segment);
            for (i, c) in out[offset..offset + segment.len()].iter().enumerate() {
                for j in 0..3 {
                    assert_eq!(c.position[b][j].to_bits(), want.position[j][i].to_bits());
                    assert_eq!(c.velocity[b][j].to_bits(), want.velocity[j][i].to_bits());
                }
                assert_eq!(c.valid[b], want.valid[i], "blade {b} scan {}", c.seq);
            }
        }
    }
    // Settling again after the reset: invalid at the first scan after the gap (the filter's
    // transient, several hundred scans at this α, is the core's settle count).
    assert!(!out[before.len()].valid[0]);
}

/// Counts the allocations of the threads that ask for it.
struct Counting;

static ALLOCATIONS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

thread_local! {
    static COUNT_HERE: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

// SAFETY: forwards every call to the system allocator unchanged; only counts.
unsafe impl std::alloc::GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        if COUNT_HERE.with(std::cell::Cell::get) {
            ALLOCATIONS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
        // SAFETY: the caller's contract is the system allocator's.
        unsafe { std::alloc::System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        // SAFETY: as above.
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn processing_a_scan_allocates_nothing() {
    let setup = load_setup(Source::Preset("bittanti-lovera"), &[]).unwrap();
    let modes = setup.blade.modes_at(setup.rotor.speed()).unwrap();
    let mut engine = Engine::design(&spec(), setup.estimation_rotor(&modes), FS).unwrap();
    let stats = Stats::default();
    // Every datagram encoded beforehand: in order, a gap (a reset), a duplicate, garbage.
    let mut datagrams: Vec<Vec<u8>> = (0..2000u64)
        .filter(|k| !(1000..1010).contains(k))
        .map(|k| {
            let (h, a) = scan(k);
            let mut buf = Vec::new();
            encode_scan(&mut buf, &h, B, S, &a);
            buf
        })
        .collect();
    datagrams.insert(1500, datagrams[1499].clone());
    datagrams.insert(1600, vec![0xAB; 57]);
    COUNT_HERE.with(|c| c.set(true));
    for d in &datagrams {
        std::hint::black_box(engine.process(d, &stats));
        std::hint::black_box(engine.control());
    }
    COUNT_HERE.with(|c| c.set(false));
    assert_eq!(ALLOCATIONS.load(std::sync::atomic::Ordering::Relaxed), 0);
    // The counter counts: one vector, one allocation.
    COUNT_HERE.with(|c| c.set(true));
    std::hint::black_box(Vec::<u8>::with_capacity(8));
    COUNT_HERE.with(|c| c.set(false));
    assert_eq!(ALLOCATIONS.load(std::sync::atomic::Ordering::Relaxed), 1);
    assert_eq!(Stats::get(&stats.resets), 1);
    assert_eq!(Stats::get(&stats.duplicate), 1);
    assert_eq!(Stats::get(&stats.malformed), 1);
}

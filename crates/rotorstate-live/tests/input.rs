//! Pulse-channel scans (docs/live.md, "Pulse-channel scans") against the core run offline: the
//! core's `PulseTracker` over the same pulse samples gives the azimuth, and a freshly designed
//! estimator per blade (`estimate_batch`) on that azimuth from the first locked sample gives the
//! estimates the engine must send, bit for bit; before the lock every blade is invalid (NaN);
//! after a sequence gap the tracker and the estimators start again. The rotor speed is checked
//! against the true one of the generated azimuth.

use std::f64::consts::TAU;

use rotorstate::daq::{PulseTracker, PulseTrackerSpec, TrackState};
use rotorstate::estimate::{estimate_batch, AlphaSpec, ErrorMetric, EstimatorSpec, Method};
use rotorstate::record::blade_azimuth;
use rotorstate_io::config::{load_setup, Source};
use rotorstate_live::engine::DEFAULT_PULSE_THRESHOLD_V;
use rotorstate_live::layout::{
    decode_control, encode_scan, set_scan_flags, ScanHeader, FLAG_PULSE,
};
use rotorstate_live::stats::Stats;
use rotorstate_live::{Engine, Outcome};

const FS: f64 = 1000.0;
const B: usize = 5;
const S: usize = 4;
/// The true rotor speed, rad/s, and the azimuth at t = 0, rad.
const OMEGA: f64 = 27.0;
const PSI0: f64 = 0.4;
/// The pulse rises linearly from 0 to 5 V over this much azimuth after each 2π, rad (about 18
/// samples), so the linear interpolation of the threshold crossing is exact up to rounding;
/// it stays at 5 V up to `WIDTH` rad and is 0 V elsewhere.
const RAMP: f64 = 0.5;
const WIDTH: f64 = 1.0;

fn true_psi(k: u64) -> f64 {
    OMEGA * (k as f64 / FS) + PSI0
}

/// The 1/rev pulse level of scan `k`, V, from the true azimuth.
fn pulse_level(k: u64) -> f64 {
    let w = true_psi(k).rem_euclid(TAU);
    if w < WIDTH {
        5.0 * (w / RAMP).min(1.0)
    } else {
        0.0
    }
}

fn accelerations(k: u64) -> Vec<f64> {
    let t = k as f64 / FS;
    (0..B * S)
        .map(|i| (OMEGA * t * (1 + i % 3) as f64 + 0.3 * i as f64).sin() * (1.0 + i as f64))
        .collect()
}

/// Scan `k` as a pulse-channel datagram.
fn pulse_scan(k: u64, buf: &mut Vec<u8>) {
    let head = ScanHeader {
        seq: k,
        time: k as f64 / FS,
        azimuth: pulse_level(k),
    };
    encode_scan(buf, &head, B, S, &accelerations(k));
    set_scan_flags(buf, FLAG_PULSE);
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

fn engine() -> Engine {
    let setup = load_setup(Source::Preset("bittanti-lovera"), &[]).unwrap();
    let modes = setup.blade.modes_at(setup.rotor.speed()).unwrap();
    Engine::design(&spec(), setup.estimation_rotor(&modes), FS).unwrap()
}

/// The offline chain over scans `seqs` (one stream): the core tracker over their pulse
/// levels, then from its first locked sample a fresh estimator per blade on its azimuth.
/// Returns that first locked index (into `seqs`), the tracker's ψ per scan and, per blade, the
/// batch estimate from the lock on.
fn offline(seqs: &[u64]) -> (usize, Vec<f64>, Vec<rotorstate::estimate::BatchEstimate>) {
    let mut tracker =
        PulseTracker::new(PulseTrackerSpec::new(FS, DEFAULT_PULSE_THRESHOLD_V)).unwrap();
    let samples: Vec<_> = seqs.iter().map(|&k| tracker.push(pulse_level(k))).collect();
    let lock = samples
        .iter()
        .position(|s| s.state != TrackState::NotLocked)
        .expect("the tracker locks");
    assert!(samples[lock..]
        .iter()
        .all(|s| s.state == TrackState::Locked));
    let psi: Vec<f64> = samples.iter().map(|s| s.psi_rad).collect();
    let setup = load_setup(Source::Preset("bittanti-lovera"), &[]).unwrap();
    let modes = setup.blade.modes_at(setup.rotor.speed()).unwrap();
    let stations: Vec<f64> = [1, 2, 4].iter().map(|&i| setup.sensors[i - 1]).collect();
    let batches = (0..B)
        .map(|b| {
            let mut est = spec()
                .design(&modes, stations.clone(), FS)
                .unwrap()
                .estimator;
            let acc: Vec<Vec<f64>> = seqs[lock..].iter().map(|&k| accelerations(k)).collect();
            let channels: Vec<Vec<f64>> = [0, 1, 3]
                .iter()
                .map(|&i| acc.iter().map(|a| a[b * S + i]).collect())
                .collect();
            let refs: Vec<&[f64]> = channels.iter().map(Vec::as_slice).collect();
            let psi_b: Vec<f64> = psi[lock..]
                .iter()
                .map(|&p| blade_azimuth(p, b + 1, B))
                .collect();
            estimate_batch(est.as_mut(), &refs, &psi_b)
        })
        .collect();
    (lock, psi, batches)
}

#[test]
fn pulse_scans_estimate_as_the_core_tracker_and_estimator_offline_and_restart_after_a_gap() {
    let mut engine = engine();
    let stats = Stats::default();
    let before: Vec<u64> = (0..2500).collect();
    let after: Vec<u64> = (2600..5500).collect();
    let mut buf = Vec::new();
    let mut out = Vec::new();
    for &k in before.iter().chain(&after) {
        pulse_scan(k, &mut buf);
        assert!(matches!(
            engine.process(&buf, &stats),
            Outcome::Estimated(_)
        ));
        out.push(decode_control(engine.control()).unwrap());
    }
    let g = |c: &std::sync::atomic::AtomicU64| Stats::get(c);
    assert_eq!(
        (g(&stats.lost), g(&stats.resets), g(&stats.malformed)),
        (100, 1, 0)
    );
    for (segment, offset) in [(&before, 0), (&after, before.len())] {
        let mut valid = 0;
        let (lock, psi, want) = offline(segment);
        // Two pulses are needed: the first at ψ = 2π − 0.4 + RAMP/2, the second a period later.
        assert!(lock > 233 && lock < 2 * 233 + 30, "locked at scan {lock}");
        let got = &out[offset..offset + segment.len()];
        for c in &got[..lock] {
            assert!(
                c.valid.iter().all(|v| !v),
                "invalid before the lock, scan {}",
                c.seq
            );
            assert!(c.position.iter().flatten().all(|x| x.is_nan()));
            assert!(c.azimuth.is_nan() && c.rotor_speed.is_nan());
        }
        // The tracker's first pulse is at a true azimuth 2πm + RAMP/2: ψ_tracker = ψ − that.
        let first_pulse = ((true_psi(segment[0]) - RAMP / 2.0) / TAU).ceil() * TAU + RAMP / 2.0;
        for (i, c) in got.iter().enumerate().skip(lock) {
            assert_eq!(c.azimuth.to_bits(), psi[i].to_bits());
            assert!((c.azimuth - (true_psi(c.seq) - first_pulse)).abs() < 1e-9);
            // The crossing of the linear ramp is interpolated exactly: only rounding remains.
            assert!(
                (c.rotor_speed - OMEGA).abs() < 1e-9 * OMEGA,
                "rotor speed {} at scan {}",
                c.rotor_speed,
                c.seq
            );
            for (b, w) in want.iter().enumerate() {
                for j in 0..3 {
                    assert_eq!(
                        c.position[b][j].to_bits(),
                        w.position[j][i - lock].to_bits()
                    );
                    assert_eq!(
                        c.velocity[b][j].to_bits(),
                        w.velocity[j][i - lock].to_bits()
                    );
                }
                assert_eq!(c.valid[b], w.valid[i - lock], "blade {b} scan {}", c.seq);
                valid += usize::from(c.valid[b]);
            }
        }
        // The estimators settle (about 2000 scans at this α) within each segment: the
        // comparison covers valid estimates too.
        assert!(
            valid > 100,
            "{valid} valid estimates from scan {}",
            segment[0]
        );
    }
}

#[test]
fn a_bad_threshold_is_refused_and_a_mode_switch_restarts() {
    // A threshold the core refuses leaves the engine as it was (the default tracker).
    let mut engine = engine();
    assert!(engine.set_pulse_threshold(f64::NAN).is_err());
    assert!(engine.pulse_tracker().is_some());
    let stats = Stats::default();
    let mut buf = Vec::new();
    pulse_scan(0, &mut buf);
    assert!(matches!(
        engine.process(&buf, &stats),
        Outcome::Estimated(_)
    ));
    // An azimuth scan in a pulse stream: the stream starts again (one reset).
    let head = ScanHeader {
        seq: 1,
        time: 1.0 / FS,
        azimuth: true_psi(1),
    };
    encode_scan(&mut buf, &head, B, S, &accelerations(1));
    assert!(matches!(
        engine.process(&buf, &stats),
        Outcome::Estimated(_)
    ));
    assert_eq!(Stats::get(&stats.resets), 1);
    // Another bit than the pulse flag: malformed.
    set_scan_flags(&mut buf, 2);
    assert!(matches!(
        engine.process(&buf, &stats),
        Outcome::Malformed(_)
    ));
    assert_eq!(Stats::get(&stats.malformed), 1);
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
fn processing_a_pulse_scan_allocates_nothing() {
    let mut engine = engine();
    let stats = Stats::default();
    // Unlocked, locked, a gap (tracker and estimators reset), relocked.
    let datagrams: Vec<Vec<u8>> = (0..5000u64)
        .filter(|k| !(2500..2510).contains(k))
        .map(|k| {
            let mut buf = Vec::new();
            pulse_scan(k, &mut buf);
            buf
        })
        .collect();
    COUNT_HERE.with(|c| c.set(true));
    for d in &datagrams {
        std::hint::black_box(engine.process(d, &stats));
        std::hint::black_box(engine.control());
    }
    COUNT_HERE.with(|c| c.set(false));
    assert_eq!(ALLOCATIONS.load(std::sync::atomic::Ordering::Relaxed), 0);
    assert_eq!(Stats::get(&stats.resets), 1);
    assert!(decode_control(engine.control())
        .unwrap()
        .valid
        .iter()
        .all(|&v| v));
}

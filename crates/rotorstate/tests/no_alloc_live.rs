//! The live pieces allocate nothing per sample (docs/model.md §7.2.1, §7.2.2, §8.6): a counting global allocator
//! around the `ScanDecoder` (PCM and tagged words, chunks of every size up to two frames), the
//! `PulseTracker` and `RevolutionHarmonics` after their first revolutions. One test in this
//! binary, so no other thread allocates meanwhile.

use std::alloc::{GlobalAlloc, Layout, System};
use std::f64::consts::TAU;
use std::sync::atomic::{AtomicUsize, Ordering};

use rotorstate::daq::{
    recording_bytes, ChannelMap, ChannelsSpec, FrameFormat, PulseTracker, PulseTrackerSpec,
    RecordingKind, Scan, ScanDecoder, SyncSettings,
};
use rotorstate::record::{Record, Series};
use rotorstate::spectral::RevolutionHarmonics;

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

const MAP: &str = r#"
[[channel]]
id = 2
name = "one_per_rev"
role = "one-per-rev"
[[channel]]
id = 10
name = "accel_root"
role = "blade-acceleration"
unit = "m/s^2"
gain = 20.0
blade = 1
sensor = 1
"#;

fn record(rows: usize) -> Record {
    let t: Vec<f64> = (0..rows).map(|i| i as f64 / 200.0).collect();
    let psi = t.iter().map(|t| 0.3 + 10.3 * t).collect();
    let acc = t.iter().map(|t| 40.0 * (7.0 * t).sin()).collect();
    Record::new(vec![
        Series::new("time_s", t),
        Series::new("azimuth_rad", psi),
        Series::new("b1_acc1_mps2", acc),
    ])
    .unwrap()
}

/// Allocations while `bytes[from..]` is fed in chunks cycling through 1..=117 bytes.
fn feed_from(decoder: &mut ScanDecoder, bytes: &[u8], from: usize) -> (usize, u64) {
    let mut scans = 0u64;
    let mut sum = 0.0;
    let mut count = |s: &Scan<'_>| {
        scans += 1;
        sum += s.values[1];
    };
    decoder.feed(&bytes[..from], &mut count);
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    let (mut at, mut n) = (from, 1);
    while at < bytes.len() {
        let end = (at + n).min(bytes.len());
        decoder.feed(&bytes[at..end], &mut count);
        at = end;
        n = n % 117 + 1;
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert!(sum.is_finite());
    (after - before, scans)
}

#[test]
fn the_live_decoder_tracker_and_harmonics_allocate_nothing_per_sample() {
    let map = ChannelMap::from_toml(MAP).unwrap();
    let spec = ChannelsSpec::new(map.clone(), 200.0);
    let format = FrameFormat::prdl();
    let rec = record(4000);
    for kind in [RecordingKind::Pcm, RecordingKind::Tagged] {
        let (bytes, _) = recording_bytes(&rec, &map, kind, &format).unwrap();
        let mut decoder = match kind {
            RecordingKind::Pcm => ScanDecoder::pcm(&spec, &format, SyncSettings::default()),
            RecordingKind::Tagged => ScanDecoder::tagged(&spec),
        }
        .unwrap();
        // Warm up over the first 200 scans (the PCM lock is recorded there).
        let (allocations, scans) = feed_from(&mut decoder, &bytes, bytes.len() / 20);
        assert!(scans >= 3999, "{kind:?}: {scans}");
        assert_eq!(allocations, 0, "{kind:?}");
    }

    let mut tracker = PulseTracker::new(PulseTrackerSpec::new(1000.0, 0.5)).unwrap();
    let mut harmonics = RevolutionHarmonics::new(4, 8).unwrap();
    let mut fits = 0;
    let mut before = 0;
    for k in 0..20_000 {
        if k == 1000 {
            before = ALLOCATIONS.load(Ordering::SeqCst);
        }
        let t = k as f64 / 1000.0;
        let psi = 0.2 + TAU * (6.0 * t + 0.05 * t * t);
        let s = tracker.push((psi / TAU).rem_euclid(1.0));
        let q = [psi.sin(), (2.0 * psi).cos(), 0.1, (3.0 * psi).sin()];
        fits += usize::from(harmonics.push(s.psi_rad, &q).is_some());
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert!(fits > 100, "{fits}");
    assert_eq!(after - before, 0);
}

//! The live decoder against the batch channels pipeline on recordings synthesised from a known
//! record (`daq::recording_bytes`, what `daq synthesise` writes): the scans must equal the
//! batch rows bit for bit, whatever the chunk boundaries; with the live azimuth tracker fed the
//! pulse channel, the azimuth equals the batch one between pulses to the bound the quantised
//! pulses allow.

use std::f64::consts::TAU;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::daq::*;
use crate::record::{Record, Series};

const MAP: &str = r#"
[[channel]]
id = 2
name = "one_per_rev"
role = "one-per-rev"
[[channel]]
id = 3
name = "ramp"
role = "ramp"
[[channel]]
id = 7
name = "pitch"
role = "blade-pitch"
unit = "rad"
gain = 0.01
blade = 1
[[channel]]
id = 10
name = "accel_root"
role = "blade-acceleration"
unit = "m/s^2"
gain = 20.0
offset = 1.5
blade = 1
sensor = 1
"#;

const ROWS: usize = 450;

/// 3.7 revolutions at 200 samples a second, ψ = 0.3 + 10.3 t.
fn record() -> Record {
    let t: Vec<f64> = (0..ROWS).map(|i| i as f64 / 200.0).collect();
    let psi = t.iter().map(|t| 0.3 + 10.3 * t).collect();
    let acc = t.iter().map(|t| 40.0 * (7.0 * t).sin()).collect();
    let pitch = t.iter().map(|t| 0.02 * (3.0 * t).cos()).collect();
    Record::new(vec![
        Series::new("time_s", t),
        Series::new("azimuth_rad", psi),
        Series::new("b1_pitch_rad", pitch),
        Series::new("b1_acc1_mps2", acc),
    ])
    .unwrap()
}

fn spec() -> ChannelsSpec {
    ChannelsSpec::new(ChannelMap::from_toml(MAP).unwrap(), 200.0)
}

/// A scan kept: index, time, values, pulse volts, complete.
type Kept = (u64, f64, Vec<f64>, f64, bool);

/// Decode `bytes` cut into chunks of the lengths `cuts` gives (cycled).
fn decode(
    mut decoder: ScanDecoder,
    bytes: &[u8],
    cuts: &mut dyn FnMut() -> usize,
) -> (Vec<Kept>, StreamCounts) {
    let mut out = Vec::new();
    let mut at = 0;
    while at < bytes.len() {
        let n = cuts().clamp(1, bytes.len() - at);
        decoder.feed(&bytes[at..at + n], &mut |s: &Scan<'_>| {
            out.push((s.index, s.time_s, s.values.to_vec(), s.pulse_v, s.complete));
        });
        at += n;
    }
    (out, decoder.counts().clone())
}

/// The live scans equal the batch record's rows (columns after time and azimuth), bit for
/// bit, NaN for NaN.
fn assert_same(live: &[Kept], batch: &Record, what: &str) {
    assert_eq!(live.len(), batch.rows(), "{what}: rows");
    let time = batch.column("time_s").unwrap();
    let cols: Vec<&[f64]> = batch.series()[2..].iter().map(|s| &s.values[..]).collect();
    for (k, (index, t, values, _, _)) in live.iter().enumerate() {
        assert_eq!(*index, k as u64, "{what}");
        assert_eq!(t.to_bits(), time[k].to_bits(), "{what}: time of row {k}");
        for (j, v) in values.iter().enumerate() {
            assert_eq!(
                v.to_bits(),
                cols[j][k].to_bits(),
                "{what}: row {k} column {j}"
            );
        }
    }
}

fn chunkings(whole: usize) -> Vec<(String, Box<dyn FnMut() -> usize>)> {
    let mut c: Vec<(String, Box<dyn FnMut() -> usize>)> = Vec::new();
    for n in 1..=2 * whole + 1 {
        c.push((format!("chunks of {n} bytes"), Box::new(move || n)));
    }
    for seed in 0..8u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        c.push((
            format!("random cuts, seed {seed}"),
            Box::new(move || rng.random_range(1..=3 * whole)),
        ));
    }
    c
}

#[test]
fn pcm_scans_equal_the_batch_rows_for_every_chunking() {
    let format = FrameFormat::prdl();
    let (bytes, _) = recording_bytes(&record(), &spec().map, RecordingKind::Pcm, &format).unwrap();
    let (batch, _, _) = channels_of_pcm(&spec(), &format, SyncSettings::default(), &bytes).unwrap();
    // A frame is 46 × 10 bits = 57.5 bytes.
    for (what, mut cuts) in chunkings(58) {
        let decoder = ScanDecoder::pcm(&spec(), &format, SyncSettings::default()).unwrap();
        let (live, counts) = decode(decoder, &bytes, &mut cuts);
        assert_same(&live, &batch, &what);
        // The last frame has no sync after it (docs/model.md §8.1): 449 of 450.
        assert_eq!(
            (counts.frames, counts.scans, counts.locks),
            (449, 449, 1),
            "{what}"
        );
        assert_eq!(counts.bytes, bytes.len() as u64);
    }
}

#[test]
fn tagged_scans_equal_the_batch_rows_for_every_chunking() {
    let format = FrameFormat::prdl();
    let (bytes, _) =
        recording_bytes(&record(), &spec().map, RecordingKind::Tagged, &format).unwrap();
    let words = words_from_le_bytes(&bytes).unwrap();
    let (batch, _) = channels_of_words(&spec(), &words).unwrap();
    // A scan is 4 words, 8 bytes.
    for (what, mut cuts) in chunkings(8) {
        let (live, counts) = decode(ScanDecoder::tagged(&spec()).unwrap(), &bytes, &mut cuts);
        assert_same(&live, &batch, &what);
        assert_eq!((counts.scans, counts.incomplete_scans), (450, 0), "{what}");
    }
}

#[test]
fn lost_frames_and_missing_words_come_out_as_the_batch_nan_and_are_counted() {
    // PCM: frames 100..=104 sent as zeros; 99 (no sync after it) to 104 are lost.
    let format = FrameFormat::prdl();
    let mut w = BitWriter::new();
    synthesise_frames(&record(), &spec().map, 44, 1, |k, data| {
        let frame = format.frame_with_data(data);
        let frame = if (100..105).contains(&k) {
            vec![0; 46]
        } else {
            frame
        };
        format.encode_frame(&frame, &mut w);
    })
    .unwrap();
    let bytes = w.into_bytes();
    let (batch, _, summary) =
        channels_of_pcm(&spec(), &format, SyncSettings::default(), &bytes).unwrap();
    // Five frames without sync exhaust the flywheel: the synchroniser resynchronises.
    assert!(
        summary.lock_losses >= 1 && summary.lock_count >= 2,
        "{summary:?}"
    );
    for (what, mut cuts) in chunkings(58).into_iter().step_by(7) {
        let decoder = ScanDecoder::pcm(&spec(), &format, SyncSettings::default()).unwrap();
        let (live, counts) = decode(decoder, &bytes, &mut cuts);
        assert_same(&live, &batch, &what);
        assert_eq!(counts.lost_frames, 6, "{what}");
        assert_eq!(counts.incomplete_scans, 6, "{what}");
        assert_eq!(counts.missing_words, 6 * 44, "{what}");
        assert_eq!(
            (counts.locks, counts.lock_losses),
            (summary.lock_count, summary.lock_losses),
            "{what}"
        );
        assert!(live[99..105].iter().all(|s| !s.4));
    }
    // Tagged words: the accelerometer word of scans 50 and 51 and the pitch word of scan 300
    // lost (the card passes the rest).
    let card = BufferCard {
        mask: spec().map.mask(),
        divide: 1,
        first_channel: 1,
    };
    let (words, _) = tagged_recording(&record(), &spec().map, &card, 44).unwrap();
    let drop = [50 * 4 + 3, 51 * 4 + 3, 300 * 4 + 2];
    let cut: Vec<u16> = (0..words.len())
        .filter(|i| !drop.contains(i))
        .map(|i| words[i])
        .collect();
    let (batch, _) = channels_of_words(&spec(), &cut).unwrap();
    let bytes = words_to_le_bytes(&cut);
    for (what, mut cuts) in chunkings(8).into_iter().step_by(3) {
        let (live, c) = decode(ScanDecoder::tagged(&spec()).unwrap(), &bytes, &mut cuts);
        // The batch pipeline delivers the last scan at the end of the record; live, it is
        // complete when its last word arrives: no scan is held back here.
        assert_same(&live, &batch, &what);
        assert_eq!((c.incomplete_scans, c.missing_words), (3, 3), "{what}");
        assert_eq!(live.iter().filter(|s| !s.4).count(), 3, "{what}");
    }
}

#[test]
fn garbage_bytes_never_panic_and_are_counted_as_bad_words() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let junk: Vec<u8> = (0..20_000).map(|_| rng.random()).collect();
    let format = FrameFormat::prdl();
    let mut pcm = ScanDecoder::pcm(&spec(), &format, SyncSettings::default()).unwrap();
    let mut tagged = ScanDecoder::tagged(&spec()).unwrap();
    let mut scans = 0;
    for chunk in junk.chunks(333) {
        pcm.feed(chunk, &mut |_| scans += 1);
        tagged.feed(chunk, &mut |_| {});
    }
    // Random bits hold no two syncs a frame apart with a third after them: nothing locks.
    assert_eq!(pcm.counts().frames, 0);
    assert_eq!(scans, 0);
    // 60 of 64 channels are not enabled: most of the 10 000 random words are bad words.
    let c = tagged.counts();
    assert!(c.unexpected_words > 9000, "{c:?}");
    // A bad spec is refused with the field named.
    let bad = ChannelsSpec::new(ChannelMap::from_toml(MAP).unwrap(), 0.0);
    assert!(ScanDecoder::tagged(&bad)
        .unwrap_err()
        .to_string()
        .contains("rate"));
}

#[test]
fn the_live_tracker_on_decoded_scans_gives_the_batch_azimuth_between_pulses() {
    let format = FrameFormat::prdl();
    let (bytes, _) = recording_bytes(&record(), &spec().map, RecordingKind::Pcm, &format).unwrap();
    let (batch, report, _) =
        channels_of_pcm(&spec(), &format, SyncSettings::default(), &bytes).unwrap();
    assert_eq!(report.pulses, Some(3));
    // The batch threshold: halfway between the channel's lowest and highest code (0 V and
    // the pulse's 400 codes above it).
    let threshold =
        PulseTrackerSpec::halfway(code_to_volts(512), code_to_volts(512 + PULSE_CODES as u16));
    let mut tracker = PulseTracker::new(PulseTrackerSpec::new(200.0, threshold)).unwrap();
    let mut live = Vec::new();
    let mut decoder = ScanDecoder::pcm(&spec(), &format, SyncSettings::default()).unwrap();
    for chunk in bytes.chunks(97) {
        decoder.feed(chunk, &mut |s: &Scan<'_>| {
            live.push(tracker.push(s.pulse_v))
        });
    }
    let az = batch.column("azimuth_rad").unwrap();
    let second = live
        .iter()
        .position(|s| s.state == TrackState::Locked)
        .unwrap();
    let third = live.iter().rposition(|s| s.pulse).unwrap();
    assert!(third > second + 100);
    // The same pulse times (the same detector on the same volts); only the period differs:
    // each pulse time is off by at most 1.3e-5 s (half a code over the 199-code rise,
    // docs/model.md §8.3), so the live period by 2.6e-5 s of 0.61 s and, over a revolution,
    // ψ by 2π · 2 · 2.6e-5/0.61 = 5.4e-4 rad at most.
    for k in second..=third {
        let d = (live[k].psi_rad - az[k]).abs();
        assert!(d < 5.4e-4, "row {k}: {} vs {}", live[k].psi_rad, az[k]);
        assert!((live[k].speed_rad_s - 10.3).abs() < 1e-3 * 10.3);
    }
    // Against the truth: ψ_true − 2π (the first pulse is the passage through 2π).
    let truth = record();
    let psi = truth.column("azimuth_rad").unwrap();
    for k in second..live.len() {
        assert!((live[k].psi_rad - (psi[k] - TAU)).abs() < 1e-3, "row {k}");
    }
}

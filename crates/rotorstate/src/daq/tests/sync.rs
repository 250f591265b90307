//! Frame synchroniser tests: synthetic telemetry with damage injected at known places; the
//! oracle is the bookkeeping of the damage itself (where each original frame ends up and
//! whether its sync is still within tolerance), independent of the synchroniser.

use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::config::ConfigError;
use crate::daq::*;

/// Telemetry as a vector of bits, with each original frame's start tracked through the damage.
struct Telemetry {
    bits: Vec<bool>,
    /// Words of each original frame.
    frames: Vec<Vec<u32>>,
    /// Start of each original frame in `bits` (after damage).
    starts: Vec<usize>,
    /// Frames a slip touched: their position or content is uncertain.
    slipped: Vec<bool>,
    /// Frames any damage touched.
    touched: Vec<bool>,
}

fn bits_of(bytes: &[u8], n: usize) -> Vec<bool> {
    (0..n)
        .map(|i| (bytes[i / 8] >> (7 - i % 8)) & 1 == 1)
        .collect()
}

fn to_bytes(bits: &[bool]) -> Vec<u8> {
    let mut w = BitWriter::new();
    for &b in bits {
        w.push_bit(b);
    }
    w.into_bytes()
}

impl Telemetry {
    fn new(format: &FrameFormat, n: usize, leading: usize, rng: &mut ChaCha8Rng) -> Self {
        let mut w = BitWriter::new();
        for _ in 0..leading {
            w.push_bit(rng.random());
        }
        let mut frames = Vec::new();
        let mut starts = Vec::new();
        for _ in 0..n {
            starts.push(w.len_bits() as usize);
            let data: Vec<u32> = (0..format.data_words())
                .map(|_| rng.random::<u32>() & format.word_mask())
                .collect();
            let f = format.frame_with_data(&data);
            format.encode_frame(&f, &mut w);
            frames.push(f);
        }
        let len = w.len_bits() as usize;
        let bits = bits_of(&w.into_bytes(), len);
        Telemetry {
            bits,
            frames,
            starts,
            slipped: vec![false; n],
            touched: vec![false; n],
        }
    }
    /// The original frame that bit `p` (of the damaged stream) belongs to.
    fn frame_at(&self, p: usize, frame_bits: usize) -> Option<usize> {
        self.starts
            .iter()
            .rposition(|&s| s <= p)
            .filter(|&k| p < self.starts[k] + frame_bits)
    }
    fn invert(&mut self, p: usize, count: usize, frame_bits: usize) {
        for q in p..p + count {
            self.bits[q] = !self.bits[q];
            if let Some(k) = self.frame_at(q, frame_bits) {
                self.touched[k] = true;
            }
        }
    }
    fn zero(&mut self, p: usize, count: usize, frame_bits: usize) {
        for q in p..p + count {
            self.bits[q] = false;
            if let Some(k) = self.frame_at(q, frame_bits) {
                self.touched[k] = true;
            }
        }
    }
    /// Insert a bit before `p`, or delete bit `p`.
    fn slip(&mut self, p: usize, insert: bool, bit: bool, frame_bits: usize) {
        for q in [p.saturating_sub(1), p] {
            if let Some(k) = self.frame_at(q, frame_bits) {
                self.touched[k] = true;
                self.slipped[k] = true;
            }
        }
        if insert {
            self.bits.insert(p, bit);
        } else {
            self.bits.remove(p);
        }
        for s in self.starts.iter_mut() {
            if *s > p || (insert && *s == p) {
                if insert {
                    *s += 1;
                } else {
                    *s -= 1;
                }
            }
        }
    }
    fn sync_errors(&self, k: usize, format: &FrameFormat) -> u32 {
        let l = format.pattern_bits() as usize;
        let s = self.starts[k];
        (0..l)
            .filter(|&i| {
                let expected = (format.pattern() >> (l - 1 - i)) & 1 == 1;
                self.bits.get(s + i).copied().unwrap_or(!expected) != expected
            })
            .count() as u32
    }
}

fn check_recovery(t: &Telemetry, format: &FrameFormat, settings: SyncSettings, chunk: usize) {
    let f = format.frame_bits() as usize;
    let bytes = to_bytes(&t.bits);
    let mut sync = FrameSynchronizer::new(format.clone(), settings).unwrap();
    let mut got = FrameCollector::new();
    for c in bytes.chunks(chunk) {
        sync.feed(c, &mut got);
    }
    let summary = sync.finish();
    let n = t.frames.len();
    let mut emitted = vec![None; n];
    for i in 0..got.len() {
        let idx = got.index[i] as usize;
        assert!(idx < n, "frame index {idx} beyond the {n} frames sent");
        assert!(emitted[idx].is_none(), "frame index {idx} emitted twice");
        emitted[idx] = Some(i);
    }
    for (k, &slot) in emitted.iter().enumerate() {
        let must_emit = !t.slipped[k] && t.sync_errors(k, format) <= settings.max_sync_errors;
        let must_lose = !t.slipped[k] && t.sync_errors(k, format) > settings.max_sync_errors;
        if must_emit {
            let i = slot.unwrap_or_else(|| panic!("frame {k} (sync intact) was lost"));
            assert_eq!(
                got.bit_position[i], t.starts[k] as u64,
                "frame {k} position"
            );
            if !t.touched[k] {
                assert_eq!(got.frame(i), &t.frames[k][..], "frame {k} words");
            }
        }
        if must_lose {
            assert!(
                emitted[k].is_none(),
                "frame {k} (sync destroyed) was emitted"
            );
        }
    }
    let first = got.index[0];
    let last = *got.index.last().unwrap();
    assert_eq!(first, 0);
    assert_eq!(last as usize, n - 1);
    let expected_lost = n as u64 - got.len() as u64;
    assert_eq!(summary.lost_frames, expected_lost, "lost-frame count");
    assert_eq!(
        summary.lost.iter().map(|s| s.count).sum::<u64>(),
        expected_lost
    );
    for span in &summary.lost {
        for k in span.first_index..span.first_index + span.count {
            assert!(
                emitted[k as usize].is_none(),
                "frame {k} reported lost but emitted"
            );
        }
    }
    assert_eq!(summary.frames, got.len() as u64);
    let l = u64::from(format.pattern_bits());
    for lock in &summary.locks {
        assert!(
            lock.locked_at_bit - lock.candidate_bit_position
                == u64::from(settings.check) * f as u64 + l,
            "lock declared {} bits after its candidate, more than check = {} frames",
            lock.locked_at_bit - lock.candidate_bit_position,
            settings.check
        );
        assert!(
            emitted[lock.frame_index as usize].is_some(),
            "the candidate frame of a lock was not emitted"
        );
    }
}

#[derive(Debug, Clone, Copy)]
enum Damage {
    /// Invert `count` bits at an offset into the frame.
    Invert { offset: usize, count: usize },
    /// Invert more than the tolerance inside the sync pattern.
    CorruptSync,
    /// Insert (true) or delete a bit at an offset into the frame.
    Slip { offset: usize, insert: bool },
    /// Zero `frames` whole frame periods and a bit more, from an offset.
    Gap { offset: usize, frames: usize },
}

fn damage_strategy() -> impl Strategy<Value = Damage> {
    prop_oneof![
        (0usize..460, 1usize..12).prop_map(|(offset, count)| Damage::Invert { offset, count }),
        Just(Damage::CorruptSync),
        (0usize..460, any::<bool>()).prop_map(|(offset, insert)| Damage::Slip { offset, insert }),
        (0usize..460, 1usize..4).prop_map(|(offset, frames)| Damage::Gap { offset, frames }),
    ]
}

fn apply(t: &mut Telemetry, format: &FrameFormat, settings: SyncSettings, k: usize, d: Damage) {
    let f = format.frame_bits() as usize;
    let s = t.starts[k];
    match d {
        Damage::Invert { offset, count } => t.invert(s + offset, count.min(f - offset), f),
        Damage::CorruptSync => {
            let l = format.pattern_bits() as usize;
            let n = settings.max_sync_errors as usize + 1;
            for i in 0..n {
                t.invert(s + (i * 7) % l, 1, f);
            }
        }
        Damage::Slip { offset, insert } => t.slip(s + offset, insert, true, f),
        Damage::Gap { offset, frames } => t.zero(s + offset, frames * f + 3, f),
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 256,
        rng_algorithm: proptest::test_runner::RngAlgorithm::ChaCha,
        ..ProptestConfig::default()
    })]

    /// Damage at known places: every frame outside the damage is recovered exactly, with its
    /// index; frames whose sync was destroyed are lost and counted exactly; every lock is
    /// declared `check` frames after its candidate, and the candidate is emitted.
    #[test]
    fn recovers_every_frame_outside_the_damage(
        seed in any::<u64>(),
        tol in 0u32..3,
        check in 1u32..4,
        flywheel in 0u32..4,
        leading in 0usize..900,
        damages in proptest::collection::vec((damage_strategy(), 0usize..3), 1..6),
        chunk in 1usize..300,
    ) {
        let format = FrameFormat::prdl();
        let settings = SyncSettings { max_sync_errors: tol, check, flywheel };
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let spacing = (check + flywheel) as usize + 8;
        // Damage within the first `check` frames would stop the first lock from being confirmed
        // (those frames are lost by design), so the first damage comes one spacing in.
        let n = (damages.len() + 2) * spacing;
        let mut t = Telemetry::new(&format, n, leading, &mut rng);
        // Apply from the last to the first so that earlier frame starts stay put.
        let places: Vec<usize> = (0..damages.len()).map(|i| (i + 1) * spacing).collect();
        for (i, &(d, extra)) in damages.iter().enumerate().rev() {
            apply(&mut t, &format, settings, places[i] + extra, d);
        }
        check_recovery(&t, &format, settings, chunk);
    }
}

fn prdl_stream(n: usize, seed: u64) -> Telemetry {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    Telemetry::new(&FrameFormat::prdl(), n, 0, &mut rng)
}

#[test]
fn a_clean_stream_decodes_whole_in_any_chunking() {
    let format = FrameFormat::prdl();
    let t = prdl_stream(200, 1);
    let bytes = to_bytes(&t.bits);
    for chunk in [1, 7, 57, 58, 1000, bytes.len()] {
        let mut sync = FrameSynchronizer::new(format.clone(), SyncSettings::default()).unwrap();
        let mut got = FrameCollector::new();
        for c in bytes.chunks(chunk) {
            sync.feed(c, &mut got);
        }
        let s = sync.finish();
        assert_eq!(got.len(), 200);
        assert_eq!(s.lost_frames, 0);
        assert_eq!(s.locks.len(), 1);
        assert_eq!(s.leading_bits, Some(0));
        // 200 frames of 460 bits = 92000 bits = 11500 bytes exactly.
        assert_eq!(s.trailing_bits, 0);
        for k in 0..200 {
            assert_eq!(got.frame(k), &t.frames[k][..]);
            assert_eq!(got.index[k], k as u64);
        }
    }
}

#[test]
fn a_bit_slip_costs_no_frame_with_an_intact_sync() {
    let format = FrameFormat::prdl();
    let settings = SyncSettings::default();
    let mut t = prdl_stream(40, 2);
    // Insert a bit in the data of frame 10: frame 10 is damaged, all the others come back.
    let p = t.starts[10] + 200;
    t.slip(p, true, true, 460);
    let (got, s) = decode_all(&format, settings, &to_bytes(&t.bits)).unwrap();
    assert_eq!(s.lost_frames, 0);
    assert_eq!(got.len(), 40);
    assert_eq!(s.lock_losses, 1);
    assert_eq!(s.locks.len(), 2);
    assert_eq!(s.locks[1].frame_index, 11);
    assert_eq!(s.locks[1].candidate_bit_position, 11 * 460 + 1);
    for k in (0..40).filter(|&k| k != 10) {
        assert_eq!(got.frame(k), &t.frames[k][..], "frame {k}");
    }
}

#[test]
fn a_corrupted_sync_is_flywheeled_or_searched_past() {
    let format = FrameFormat::prdl();
    for flywheel in [0, 2] {
        let settings = SyncSettings {
            flywheel,
            ..SyncSettings::default()
        };
        let mut t = prdl_stream(30, 3);
        let s0 = t.starts[12];
        t.invert(s0, 4, 460);
        let (got, s) = decode_all(&format, settings, &to_bytes(&t.bits)).unwrap();
        assert_eq!(s.lost_frames, 1);
        assert_eq!(
            s.lost,
            vec![LostSpan {
                first_index: 12,
                count: 1,
                bit_position: 12 * 460
            }]
        );
        assert_eq!(got.len(), 29);
        assert_eq!(s.lock_losses, u64::from(flywheel == 0));
    }
}

#[test]
fn a_dropout_of_five_frames_loses_exactly_five() {
    let format = FrameFormat::prdl();
    let mut t = prdl_stream(40, 4);
    let s0 = t.starts[20];
    t.zero(s0, 5 * 460, 460);
    let (got, s) = decode_all(&format, SyncSettings::default(), &to_bytes(&t.bits)).unwrap();
    assert_eq!(s.lost_frames, 5);
    assert_eq!(
        s.lost,
        vec![LostSpan {
            first_index: 20,
            count: 5,
            bit_position: 20 * 460
        }]
    );
    assert_eq!(got.index[20], 25);
    assert_eq!(got.frame(20), &t.frames[25][..]);
}

#[test]
fn a_stream_ending_in_a_dropout_counts_the_trailing_frames_as_lost() {
    let format = FrameFormat::prdl();
    let mut t = prdl_stream(20, 5);
    let s0 = t.starts[17];
    t.zero(s0, 3 * 460, 460);
    let (got, s) = decode_all(&format, SyncSettings::default(), &to_bytes(&t.bits)).unwrap();
    assert_eq!(got.len(), 17);
    assert_eq!(s.lost_frames, 3);
    assert_eq!(s.trailing_bits, 3 * 460);
}

#[test]
fn lsb_first_words_and_16_bit_words_round_trip() {
    let format = FrameFormat::new(16, 8, &[0xEB90, 0x146F], BitOrder::LsbFirst).unwrap();
    let mut w = BitWriter::new();
    let mut frames = Vec::new();
    for k in 0..50u32 {
        let data: Vec<u32> = (0..6).map(|i| (k * 7919 + i * 104_729) & 0xFFFF).collect();
        let f = format.frame_with_data(&data);
        format.encode_frame(&f, &mut w);
        frames.push(f);
    }
    let (got, s) = decode_all(&format, SyncSettings::default(), &w.into_bytes()).unwrap();
    assert_eq!(s.lost_frames, 0);
    assert_eq!(got.len(), 50);
    for (k, f) in frames.iter().enumerate() {
        assert_eq!(got.frame(k), &f[..]);
    }
    // On the wire, the first word goes LSB first: 0xEB90 reversed is 0x09D7.
    assert_eq!(format.pattern() >> 16, 0x09D7);
}

#[test]
fn the_prdl_pattern_agrees_poorly_with_its_own_shifts() {
    // Over the overlap of the pattern with a copy shifted by s bits, the fraction of agreeing
    // bits stays at or below 80% (a good frame-sync pattern has low aperiodic autocorrelation).
    let format = FrameFormat::prdl();
    let l = format.pattern_bits();
    assert_eq!(format.pattern(), 0xFE6B2);
    let p = format.pattern();
    for s in 1..l - 4 {
        let overlap = l - s;
        let a = p >> s; // first l-s bits
        let b = p & ((1 << overlap) - 1); // last l-s bits
        let agree = overlap - (a ^ b).count_ones();
        assert!(
            f64::from(agree) <= 0.8 * f64::from(overlap),
            "shift {s}: {agree} of {overlap} agree"
        );
    }
}

fn field_err(e: ConfigError) -> String {
    e.to_string()
}

#[test]
fn impossible_frame_formats_are_refused_with_the_field_named() {
    let e = |w, n, s: &[u32]| field_err(FrameFormat::new(w, n, s, BitOrder::MsbFirst).unwrap_err());
    assert_eq!(
        e(10, 46, &[]),
        "frame.sync = [] must hold at least one synchronisation word"
    );
    assert_eq!(
        e(10, 46, &[0x3F9, 0x4B2]),
        "frame.sync[2] = 0x4b2 is wider than frame.word_bits = 10: a sync word must be below 0x400"
    );
    assert_eq!(
        e(10, 2, &[0x3F9, 0x2B2]),
        "frame.sync = [0x3f9, 0x2b2] has 2 words but a frame has only frame.words_per_frame = 2: the sync pattern cannot be longer than the frame and must leave room for data"
    );
    assert_eq!(
        e(10, 46, &[0, 0]),
        "frame.sync = [0x0, 0x0] is all zeros: a stuck line or a dropout looks like that, so it cannot mark a frame"
    );
    assert_eq!(
        e(4, 46, &[0xF, 0xF]),
        "frame.sync = [0xf, 0xf] is all ones: a stuck line or a dropout looks like that, so it cannot mark a frame"
    );
    assert_eq!(
        e(0, 46, &[1]),
        "frame.word_bits = 0 must be between 1 and 32 bits"
    );
    assert_eq!(
        e(10, 0, &[1]),
        "frame.words_per_frame = 0 must be between 2 and 8192 (sync words included)"
    );
    assert_eq!(
        e(24, 46, &[0xFAF320, 0x1, 0x2]),
        "frame.sync = [0xfaf320, 0x1, 0x2] is 72 bits long (3 words of 24 bits): at most 64 bits are supported"
    );
    let s = SyncSettings {
        max_sync_errors: 5,
        ..SyncSettings::default()
    };
    assert_eq!(
        field_err(FrameSynchronizer::new(FrameFormat::prdl(), s).unwrap_err()),
        "sync.max_sync_errors = 5 must be below a quarter of the 20-bit sync pattern (at most 4), or random data passes for sync"
    );
}

#[test]
fn a_frame_format_reads_from_toml() {
    let c: FrameFormatConfig = toml::from_str(
        "word_bits = 10\nwords_per_frame = 46\nsync = [0x3F9, 0x2B2]\nbit_order = \"msb-first\"\n",
    )
    .unwrap();
    assert_eq!(c.check().unwrap(), FrameFormat::prdl());
    let bad = toml::from_str::<FrameFormatConfig>("word_bits = 10\nwords = 46\nsync = [1]\n");
    assert!(bad
        .unwrap_err()
        .to_string()
        .contains("unknown field `words`"));
}

#[test]
fn pure_noise_yields_no_frame() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let noise: Vec<u8> = (0..20_000).map(|_| rng.random()).collect();
    let (got, s) = decode_all(&FrameFormat::prdl(), SyncSettings::default(), &noise).unwrap();
    assert_eq!(got.len(), 0);
    assert_eq!(s.leading_bits, None);
    assert!(
        s.rejected_candidates > 0,
        "noise should offer false candidates"
    );
}

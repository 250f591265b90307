//! Frame synchroniser tests: synthetic telemetry with damage injected at known places; the
//! oracle is the bookkeeping of the damage itself (where each bit of the damaged stream came
//! from, where each original frame ends up and whether its syncs are still within tolerance),
//! independent of the synchroniser.

use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::config::ConfigError;
use crate::daq::*;

/// Where a bit of the damaged stream came from: (original frame, bit offset in it), or `None`
/// for a bit that was never part of a frame (leading noise, an inserted bit or burst).
type Origin = Option<(usize, usize)>;

/// Telemetry as a vector of bits, with each original frame's start tracked through the damage.
struct Telemetry {
    bits: Vec<bool>,
    origin: Vec<Origin>,
    /// Words of each original frame.
    frames: Vec<Vec<u32>>,
    /// Start of each original frame in `bits` (after damage).
    starts: Vec<usize>,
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

/// `n` random bits before the first frame, none of which passes for a sync (within the largest
/// tolerance) a whole number of frame periods before it: CHECK would confirm such a false sync
/// with the true ones after it, and no synchroniser can tell that noise frame from frame 0 —
/// the oracle's "frame `k` is index `k`" would not hold (the case behind the proptest seed
/// `10158928902931502012`: a noise frame at bit 232, 460 bits before frame 0).
fn leading_noise(format: &FrameFormat, n: usize, rng: &mut ChaCha8Rng) -> Vec<bool> {
    let mut bits: Vec<bool> = (0..n).map(|_| rng.random()).collect();
    let (l, fb) = (format.pattern_bits() as usize, format.frame_bits() as usize);
    let widest = (format.pattern_bits() - 1) / 4;
    for m in 1..=n / fb {
        let at = n - m * fb;
        let errors = (0..l)
            .filter(|&i| bits[at + i] != ((format.pattern() >> (l - 1 - i)) & 1 == 1))
            .count() as u32;
        if errors <= widest {
            for b in &mut bits[at..at + l] {
                *b = !*b;
            }
        }
    }
    bits
}

impl Telemetry {
    fn new(format: &FrameFormat, n: usize, leading: usize, rng: &mut ChaCha8Rng) -> Self {
        let mut w = BitWriter::new();
        for b in leading_noise(format, leading, rng) {
            w.push_bit(b);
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
        let fb = format.frame_bits() as usize;
        let origin = (0..len)
            .map(|p| (p >= leading).then(|| ((p - leading) / fb, (p - leading) % fb)))
            .collect();
        Telemetry {
            bits,
            origin,
            frames,
            starts,
            touched: vec![false; n],
        }
    }
    fn touch(&mut self, p: usize) {
        if let Some(Some((k, _))) = self.origin.get(p) {
            self.touched[*k] = true;
        }
    }
    fn invert(&mut self, p: usize, count: usize) {
        for q in p..(p + count).min(self.bits.len()) {
            self.bits[q] = !self.bits[q];
            self.touch(q);
        }
    }
    /// Overwrite bits with `fill` (a dropout: all zeros) or with noise (garbage).
    fn overwrite(&mut self, p: usize, count: usize, mut fill: impl FnMut() -> bool) {
        for q in p..(p + count).min(self.bits.len()) {
            self.bits[q] = fill();
            self.touch(q);
        }
    }
    /// Insert `new` bits before `p`, or delete `count` bits from `p` (a slip).
    fn splice(&mut self, p: usize, delete: usize, new: &[bool]) {
        for q in [p.saturating_sub(1), p, p + delete] {
            self.touch(q);
        }
        self.bits.splice(p..p + delete, new.iter().copied());
        self.origin
            .splice(p..p + delete, std::iter::repeat_n(None, new.len()));
        // A frame starting after the change moves with it; one whose first bit was deleted now
        // starts at the next bit left (and has lost its framing).
        for s in self.starts.iter_mut() {
            if *s >= p + delete {
                *s = *s + new.len() - delete;
            } else if *s >= p {
                *s = p + new.len();
            }
        }
    }
    /// Bits of the sync pattern that differ at bit `s` of the damaged stream (bits beyond the
    /// end count as wrong).
    fn sync_errors_at(&self, s: usize, format: &FrameFormat) -> u32 {
        let l = format.pattern_bits() as usize;
        (0..l)
            .filter(|&i| {
                let expected = (format.pattern() >> (l - 1 - i)) & 1 == 1;
                self.bits.get(s + i).copied().unwrap_or(!expected) != expected
            })
            .count() as u32
    }
    /// The words at bit `s` of the damaged stream, read by the simplest loop there is.
    fn words_at(&self, s: usize, format: &FrameFormat) -> Vec<u32> {
        let wb = format.word_bits() as usize;
        (0..format.words_per_frame())
            .map(|w| {
                let v = (0..wb).fold(0u32, |v, b| (v << 1) | u32::from(self.bits[s + w * wb + b]));
                match format.bit_order() {
                    BitOrder::MsbFirst => v,
                    BitOrder::LsbFirst => v.reverse_bits() >> (32 - wb),
                }
            })
            .collect()
    }
    /// Whether frame `k` lies whole and in order at its start: every bit of it came from frame
    /// `k` at its own offset (no bit inserted or deleted inside).
    fn intact_framing(&self, k: usize, fb: usize) -> bool {
        let s = self.starts[k];
        s != usize::MAX
            && s + fb <= self.bits.len()
            && (0..fb).all(|i| self.origin[s + i] == Some((k, i)))
    }
}

/// Decode the damaged stream in chunks and check it against the damage bookkeeping:
///
/// - every delivered frame is an original frame `k`, delivered once with index `k`, every data
///   bit read from the place it was sent (no slip inside the frame), its following sync within
///   tolerance, and its words are the bits there (the original words where no bit was
///   inverted);
/// - every frame whose framing is intact, whose own sync and following sync (one frame period
///   later) are within tolerance, and which no damage touched, is delivered, exactly;
/// - no frame without a following sync within tolerance at one frame period is delivered;
/// - `lost_frames` is exactly the frames sent and not delivered (ground truth `n − delivered`),
///   the spans cover exactly the missing indices.
fn check_recovery(t: &Telemetry, format: &FrameFormat, settings: SyncSettings, chunk: usize) {
    let fb = format.frame_bits() as usize;
    let tol = settings.max_sync_errors;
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
        let k = got.index[i] as usize;
        assert!(k < n, "frame index {k} beyond the {n} frames sent");
        assert!(emitted[k].is_none(), "frame index {k} emitted twice");
        emitted[k] = Some(i);
        // A slip inside the sync pattern may leave a frame whose sync still matches one bit
        // off: what must hold is that every data bit is read from its own place.
        let p = got.bit_position[i] as usize;
        let l = format.pattern_bits() as usize;
        // One exception, which no synchroniser can see: damage (a burst of noise inserted in
        // the frame) that itself reads as a sync within tolerance exactly one frame period after
        // the frame's start. Then the frame must be delivered at its own start.
        let forged_following = t.sync_errors_at(p + fb, format) <= tol
            && !(0..l).all(|j| t.origin.get(p + fb + j) == Some(&Some((k + 1, j))));
        assert!(
            (l..fb).all(|j| t.origin.get(p + j) == Some(&Some((k, j))))
                || (forged_following && p == t.starts[k]),
            "frame {k} delivered across a slip (at bit {p}, sent at {})",
            t.starts[k]
        );
        assert!(
            t.sync_errors_at(p + fb, format) <= tol,
            "frame {k} delivered without its following sync"
        );
        assert_eq!(got.frame(i), &t.words_at(p, format)[..], "frame {k} words");
        if !t.touched[k] && !forged_following {
            assert_eq!(got.frame(i), &t.frames[k][..], "frame {k} words");
        }
    }
    for k in 0..n {
        let must_emit = !t.touched[k]
            && t.intact_framing(k, fb)
            && t.sync_errors_at(t.starts[k], format) <= tol
            && t.sync_errors_at(t.starts[k] + fb, format) <= tol;
        if must_emit {
            assert!(
                emitted[k].is_some(),
                "frame {k} (intact, confirmed) was lost"
            );
        }
    }
    // The last frame has no following sync: never delivered.
    assert!(emitted[n - 1].is_none());
    assert_eq!(got.index[0], 0);
    let expected_lost = n as u64 - got.len() as u64;
    assert_eq!(summary.lost_frames, expected_lost, "lost-frame count");
    let mut reported = vec![false; n];
    for span in &summary.lost {
        for k in span.first_index..span.first_index + span.count {
            assert!(
                emitted[k as usize].is_none(),
                "frame {k} reported lost but emitted"
            );
            reported[k as usize] = true;
        }
    }
    for k in 0..n {
        assert!(
            emitted[k].is_some() != reported[k],
            "frame {k} neither delivered nor reported lost"
        );
    }
    assert_eq!(summary.frames, got.len() as u64);
    let l = u64::from(format.pattern_bits());
    for lock in &summary.locks {
        assert!(
            lock.locked_at_bit - lock.candidate_bit_position
                == u64::from(settings.check) * fb as u64 + l,
            "lock declared {} bits after its candidate, more than check = {} frames",
            lock.locked_at_bit - lock.candidate_bit_position,
            settings.check
        );
    }
}

#[derive(Debug, Clone, Copy)]
enum Damage {
    /// Invert `count` bits at an offset into the frame.
    Invert { offset: usize, count: usize },
    /// Invert more than the tolerance inside the sync pattern.
    CorruptSync,
    /// Insert (true) or delete 1 to 3 bits at an offset into the frame.
    Slip {
        offset: usize,
        insert: bool,
        bits: usize,
    },
    /// Insert a burst of 4 to 99 random bits (well under half a frame) at an offset.
    Burst { offset: usize, bits: usize },
    /// Zero `frames` whole frame periods and a bit more, from an offset (a dropout).
    Gap { offset: usize, frames: usize },
    /// Overwrite 1 to 1999 bits with noise, from an offset (garbage).
    Garbage { offset: usize, bits: usize },
}

fn damage_strategy() -> impl Strategy<Value = Damage> {
    prop_oneof![
        (0usize..460, 1usize..12).prop_map(|(offset, count)| Damage::Invert { offset, count }),
        Just(Damage::CorruptSync),
        (0usize..460, any::<bool>(), 1usize..4).prop_map(|(offset, insert, bits)| Damage::Slip {
            offset,
            insert,
            bits
        }),
        (0usize..460, 4usize..100).prop_map(|(offset, bits)| Damage::Burst { offset, bits }),
        (0usize..460, 1usize..4).prop_map(|(offset, frames)| Damage::Gap { offset, frames }),
        (0usize..460, 1usize..2000).prop_map(|(offset, bits)| Damage::Garbage { offset, bits }),
    ]
}

fn apply(
    t: &mut Telemetry,
    format: &FrameFormat,
    settings: SyncSettings,
    k: usize,
    d: Damage,
    rng: &mut ChaCha8Rng,
) {
    let f = format.frame_bits() as usize;
    let s = t.starts[k];
    match d {
        Damage::Invert { offset, count } => t.invert(s + offset, count.min(f - offset)),
        Damage::CorruptSync => {
            let l = format.pattern_bits() as usize;
            let n = settings.max_sync_errors as usize + 1;
            for i in 0..n {
                t.invert(s + (i * 7) % l, 1);
            }
        }
        Damage::Slip {
            offset,
            insert,
            bits,
        } => {
            if insert {
                t.splice(s + offset, 0, &vec![true; bits]);
            } else {
                t.splice(s + offset, bits, &[]);
            }
        }
        Damage::Burst { offset, bits } => {
            let noise: Vec<bool> = (0..bits).map(|_| rng.random()).collect();
            t.splice(s + offset, 0, &noise);
        }
        Damage::Gap { offset, frames } => t.overwrite(s + offset, frames * f + 3, || false),
        Damage::Garbage { offset, bits } => t.overwrite(s + offset, bits, || rng.random()),
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 256,
        rng_algorithm: proptest::test_runner::RngAlgorithm::ChaCha,
        ..ProptestConfig::default()
    })]

    /// Damage at known places (inverted bits, destroyed syncs, slips, bursts, dropouts,
    /// garbage): see `check_recovery` for what is asserted against the damage bookkeeping.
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
        // Garbage spans up to 5 frames; after the damage the synchroniser needs `check` clean
        // frames to lock again.
        let spacing = (check + flywheel) as usize + 14;
        // Damage within the first `check` frames would stop the first lock from being confirmed
        // (those frames are lost by design), so the first damage comes one spacing in.
        let n = (damages.len() + 2) * spacing;
        let mut t = Telemetry::new(&format, n, leading, &mut rng);
        // Apply from the last to the first so that earlier frame starts stay put.
        let places: Vec<usize> = (0..damages.len()).map(|i| (i + 1) * spacing).collect();
        for (i, &(d, extra)) in damages.iter().enumerate().rev() {
            apply(&mut t, &format, settings, places[i] + extra, d, &mut rng);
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
        // The last frame has no sync after it to confirm it: 199 delivered, 1 lost.
        assert_eq!(got.len(), 199);
        assert_eq!(s.lost_frames, 1);
        assert_eq!(
            s.lost,
            vec![LostSpan {
                first_index: 199,
                count: 1,
                bit_position: 199 * 460
            }]
        );
        assert_eq!(s.locks.len(), 1);
        assert_eq!(s.leading_bits, Some(0));
        // 200 frames of 460 bits = 92000 bits = 11500 bytes exactly: the last frame is left.
        assert_eq!(s.trailing_bits, 460);
        for k in 0..199 {
            assert_eq!(got.frame(k), &t.frames[k][..]);
            assert_eq!(got.index[k], k as u64);
        }
    }
}

/// The case: two bit slips inside frames. Before, both slipped frames were delivered
/// (their words read off the wrong grid) and 0 frames reported lost; now exactly the two
/// slipped frames (and the unconfirmed last one) are lost, every other frame is delivered.
#[test]
fn a_bit_slip_loses_exactly_the_slipped_frame() {
    let format = FrameFormat::prdl();
    let settings = SyncSettings::default();
    let mut t = prdl_stream(40, 2);
    // A deleted bit in frame 25's data and an inserted bit in frame 10's (later one first).
    t.splice(t.starts[25] + 300, 1, &[]);
    t.splice(t.starts[10] + 200, 0, &[true]);
    let (got, s) = decode_all(&format, settings, &to_bytes(&t.bits)).unwrap();
    assert_eq!(s.lost_frames, 3);
    let lost: Vec<(u64, u64)> = s.lost.iter().map(|l| (l.first_index, l.count)).collect();
    assert_eq!(lost, vec![(10, 1), (25, 1), (39, 1)]);
    assert_eq!(got.len(), 37);
    assert_eq!(s.lock_losses, 2);
    assert_eq!(s.locks.len(), 3);
    assert_eq!(s.locks[1].frame_index, 11);
    assert_eq!(s.locks[1].candidate_bit_position, 11 * 460 + 1);
    assert_eq!(s.locks[2].candidate_bit_position, 26 * 460);
    let want: Vec<usize> = (0..39).filter(|&k| k != 10 && k != 25).collect();
    assert_eq!(
        got.index,
        want.iter().map(|&k| k as u64).collect::<Vec<_>>()
    );
    for (i, &k) in want.iter().enumerate() {
        assert_eq!(got.frame(i), &t.frames[k][..], "frame {k}");
    }
}

/// The defect behind a failure of `recovers_every_frame_outside_the_damage` (frame 39
/// delivered at bit 18124, one frame period before where frame 39 was sent): after a burst
/// inserted in frame 20, LOCK reads the old grid, where frame 21's data happens to hold the
/// sync words exactly at frame 22's old place. Before, SEARCH resumed after that false sync
/// (intact frame 21 skipped, lost) and counted from it with at least one period more, so that
/// every later frame was indexed one too high. Now it resumes after the last confirmed sync:
/// only the burst's frame 20 and the unconfirmed last frame are lost. The oracle is the
/// stream's construction (frame `k` sent with index `k`) and `check_recovery`'s bookkeeping.
#[test]
fn data_matching_the_sync_on_the_old_grid_after_a_burst_costs_no_intact_frame() {
    let format = FrameFormat::prdl();
    let mut t = prdl_stream(40, 6);
    let fb = format.frame_bits() as usize;
    let l = format.pattern_bits() as usize;
    // Frame 21's words 42 and 43 (bits 420..440) are the two sync words: legitimate data.
    let s21 = t.starts[21];
    for i in 0..l {
        t.bits[s21 + 420 + i] = (format.pattern() >> (l - 1 - i)) & 1 == 1;
    }
    t.frames[21][42] = 0x3F9;
    t.frames[21][43] = 0x2B2;
    let old_grid_22 = t.starts[20] + 2 * fb;
    // A burst of 40 noise bits inside frame 20's data shifts frame 21 by 40 bits: its bits
    // 420..440 now lie where frame 22 was to start.
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let noise: Vec<bool> = (0..40).map(|_| rng.random()).collect();
    t.splice(t.starts[20] + 300, 0, &noise);
    assert_eq!(t.sync_errors_at(old_grid_22, &format), 0);
    let settings = SyncSettings::default();
    let (got, s) = decode_all(&format, settings, &to_bytes(&t.bits)).unwrap();
    let want: Vec<u64> = (0..39).filter(|&k| k != 20).collect();
    assert_eq!(got.index, want);
    for (i, &k) in want.iter().enumerate() {
        assert_eq!(got.frame(i), &t.frames[k as usize][..], "frame {k}");
    }
    let lost: Vec<(u64, u64)> = s.lost.iter().map(|l| (l.first_index, l.count)).collect();
    assert_eq!(lost, vec![(20, 1), (39, 1)]);
    for chunk in [1, 13, 1000] {
        check_recovery(&t, &format, settings, chunk);
    }
}

/// The other half of that failure: after the same burst, the slipped frame 20's own data holds
/// the sync words (its words 4 and 5), exactly one frame period before frame 21's true sync.
/// CHECK confirms that false candidate with the true syncs after it; it lies in the slot of frame
/// 20, whose sync was already found: its frame (20's bits off their grid) must not be delivered.
/// Before, it was delivered as frame 20 — or, counted with one period more, as frame 21, and
/// every later frame one too high (the recorded failure: "frame 39 delivered at bit 18124,
/// sent at 18584").
#[test]
fn noise_matching_the_sync_one_period_before_a_true_one_is_not_a_frame() {
    let format = FrameFormat::prdl();
    let mut t = prdl_stream(40, 8);
    let fb = format.frame_bits() as usize;
    let l = format.pattern_bits() as usize;
    let s20 = t.starts[20];
    for i in 0..l {
        t.bits[s20 + 40 + i] = (format.pattern() >> (l - 1 - i)) & 1 == 1;
    }
    t.frames[20][4] = 0x3F9;
    t.frames[20][5] = 0x2B2;
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let noise: Vec<bool> = (0..40).map(|_| rng.random()).collect();
    t.splice(s20 + 300, 0, &noise);
    assert_eq!(t.sync_errors_at(t.starts[21] - fb, &format), 0);
    let settings = SyncSettings::default();
    let (got, s) = decode_all(&format, settings, &to_bytes(&t.bits)).unwrap();
    let want: Vec<u64> = (0..39).filter(|&k| k != 20).collect();
    assert_eq!(got.index, want);
    for (i, &k) in want.iter().enumerate() {
        assert_eq!(got.frame(i), &t.frames[k as usize][..], "frame {k}");
    }
    let lost: Vec<(u64, u64)> = s.lost.iter().map(|l| (l.first_index, l.count)).collect();
    assert_eq!(lost, vec![(20, 1), (39, 1)]);
    for chunk in [1, 13, 1000] {
        check_recovery(&t, &format, settings, chunk);
    }
}

/// `check = 0` would lock on a lone match of the pattern; a tolerance of `u32::MAX` is refused
/// without overflowing (it used to panic: multiply overflow).
#[test]
fn check_zero_and_a_huge_tolerance_are_refused() {
    let e =
        |s: SyncSettings| field_err(FrameSynchronizer::new(FrameFormat::prdl(), s).unwrap_err());
    assert_eq!(
        e(SyncSettings { check: 0, ..SyncSettings::default() }),
        "sync.check = 0 must be between 1 and 64 frames: a candidate sync must be confirmed one frame later before the frame grid is taken from it"
    );
    assert!(e(SyncSettings {
        max_sync_errors: u32::MAX,
        ..SyncSettings::default()
    })
    .starts_with(
        "sync.max_sync_errors = 4294967295 must be below a quarter of the 20-bit sync pattern"
    ));
}

/// A destroyed sync loses its own frame and the one before it, whose confirmation it was (a
/// damaged sync cannot be told from a slip before it).
#[test]
fn a_corrupted_sync_loses_its_frame_and_the_one_before() {
    let format = FrameFormat::prdl();
    for flywheel in [0, 2] {
        let settings = SyncSettings {
            flywheel,
            ..SyncSettings::default()
        };
        let mut t = prdl_stream(30, 3);
        let s0 = t.starts[12];
        t.invert(s0, 4);
        let (got, s) = decode_all(&format, settings, &to_bytes(&t.bits)).unwrap();
        assert_eq!(s.lost_frames, 3);
        assert_eq!(
            s.lost,
            vec![
                LostSpan {
                    first_index: 11,
                    count: 2,
                    bit_position: 11 * 460
                },
                LostSpan {
                    first_index: 29,
                    count: 1,
                    bit_position: 29 * 460
                }
            ]
        );
        assert_eq!(got.len(), 27);
        assert_eq!(s.lock_losses, u64::from(flywheel == 0));
    }
}

#[test]
fn a_dropout_of_five_frames_loses_those_and_the_one_before() {
    let format = FrameFormat::prdl();
    let mut t = prdl_stream(40, 4);
    let s0 = t.starts[20];
    t.overwrite(s0, 5 * 460, || false);
    let (got, s) = decode_all(&format, SyncSettings::default(), &to_bytes(&t.bits)).unwrap();
    assert_eq!(s.lost_frames, 7);
    assert_eq!(
        s.lost[0],
        LostSpan {
            first_index: 19,
            count: 6,
            bit_position: 19 * 460
        }
    );
    assert_eq!(got.index[19], 25);
    assert_eq!(got.frame(19), &t.frames[25][..]);
}

#[test]
fn a_stream_ending_in_a_dropout_counts_the_trailing_frames_as_lost() {
    let format = FrameFormat::prdl();
    let mut t = prdl_stream(20, 5);
    let s0 = t.starts[17];
    t.overwrite(s0, 3 * 460, || false);
    let (got, s) = decode_all(&format, SyncSettings::default(), &to_bytes(&t.bits)).unwrap();
    // Frames 0..=15 delivered; 16 (its following sync is in the dropout) and 17..=19 lost.
    assert_eq!(got.len(), 16);
    assert_eq!(s.lost_frames, 4);
    assert_eq!(s.trailing_bits, 4 * 460);
}

#[test]
fn a_tolerance_that_lets_a_slip_pass_for_sync_is_refused() {
    // 0xFF00 differs from its one-bit shift in a single bit of the overlap.
    let format = FrameFormat::new(8, 10, &[0xFF, 0x00], BitOrder::MsbFirst).unwrap();
    let s = SyncSettings {
        max_sync_errors: 1,
        ..SyncSettings::default()
    };
    assert_eq!(
        FrameSynchronizer::new(format.clone(), s).unwrap_err().to_string(),
        "sync.max_sync_errors = 1 must be below 1: the sync pattern differs from itself shifted by 1 bit(s) in only 1 bits, so a 1-bit slip would pass for sync"
    );
    let exact = SyncSettings {
        max_sync_errors: 0,
        ..SyncSettings::default()
    };
    assert!(FrameSynchronizer::new(format, exact).is_ok());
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
    // The last frame has no following sync: unconfirmed, lost.
    assert_eq!(s.lost_frames, 1);
    assert_eq!(got.len(), 49);
    for (k, f) in frames.iter().take(49).enumerate() {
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

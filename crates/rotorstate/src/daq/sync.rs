//! Bit-stream frame synchroniser (MODEL.md §8): the SEARCH / CHECK / LOCK decommutator.
//!
//! - **SEARCH** slides over the stream one bit at a time and compares the last
//!   [`FrameFormat::pattern_bits`] bits with the frame-sync pattern; a window differing in at most
//!   [`SyncSettings::max_sync_errors`] bits is a *candidate*.
//! - **CHECK** requires [`SyncSettings::check`] further syncs at exactly one frame period apart.
//!   A miss rejects the candidate and SEARCH resumes one bit after it.
//! - **LOCK** reads a frame per frame period and checks its sync. A miss is tolerated for up to
//!   [`SyncSettings::flywheel`] consecutive frames (*flywheel*); one more and the synchroniser
//!   drops back to SEARCH.
//!
//! **No good frame is lost after lock is regained.** The synchroniser keeps the bits since the
//! last good sync. On losing lock it searches again from one bit after that sync, so a bit slip
//! (an inserted or deleted bit) costs no frame whose sync is intact; on reaching LOCK it emits the
//! frames it verified during CHECK, starting with the candidate.
//!
//! **Frame indices and lost frames.** The first frame found is index 0. A frame found after a
//! loss of lock gets the index of the last good frame plus the number of frame periods between
//! them, rounded (bit slips shift frames by a few bits, far less than half a frame). Frames
//! whose sync failed, on the flywheel or during SEARCH, are *lost*: they are counted, and each
//! run of them is reported as a [`LostSpan`] with its first index and bit position; time is
//! `index / frame rate`. A frame whose sync was accepted is emitted even if its data words are
//! damaged: PCM frames carry no checksum.
//!
//! **Streaming.** [`FrameSynchronizer::feed`] takes chunks of any size; frames go to a
//! [`FrameSink`] (a closure, or [`FrameCollector`]) as soon as all their bits have arrived, as a
//! borrowed slice of one scratch buffer: nothing is allocated per frame.
//!
//! The raw stream is packed most significant bit first (see [`super::format`]).

use crate::config::ConfigError;

use super::format::{wire_word, BitOrder, FrameFormat};

/// Settings of the synchroniser's state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SyncSettings {
    /// Bits of the sync pattern allowed to differ for a sync to count as found.
    pub max_sync_errors: u32,
    /// Consecutive good syncs, one frame period apart, that CHECK requires after a candidate
    /// before declaring LOCK (0: lock on the candidate).
    pub check: u32,
    /// Consecutive missed syncs LOCK tolerates before dropping back to SEARCH.
    pub flywheel: u32,
}

impl Default for SyncSettings {
    /// One bit error allowed, check 2, flywheel 2: a common decommutator setting.
    fn default() -> Self {
        SyncSettings {
            max_sync_errors: 1,
            check: 2,
            flywheel: 2,
        }
    }
}

/// Largest [`SyncSettings::check`] and [`SyncSettings::flywheel`]: both fix how many frames of
/// bits the synchroniser keeps.
pub const MAX_CHECK_OR_FLYWHEEL: u32 = 64;

impl SyncSettings {
    /// Check the settings against a frame format.
    ///
    /// The allowed sync errors must stay below a quarter of the pattern length: beyond that,
    /// random data matches the pattern too often to search with.
    pub fn check_for(&self, format: &FrameFormat) -> Result<(), ConfigError> {
        let l = format.pattern_bits();
        if self.max_sync_errors * 4 >= l {
            return Err(ConfigError::Field {
                field: "sync.max_sync_errors".into(),
                value: self.max_sync_errors.to_string(),
                expected: format!(
                    "must be below a quarter of the {l}-bit sync pattern (at most {}), or random data passes for sync",
                    (l - 1) / 4
                ),
            });
        }
        for (name, v) in [("sync.check", self.check), ("sync.flywheel", self.flywheel)] {
            if v > MAX_CHECK_OR_FLYWHEEL {
                return Err(ConfigError::Field {
                    field: name.into(),
                    value: v.to_string(),
                    expected: format!("must be at most {MAX_CHECK_OR_FLYWHEEL} frames"),
                });
            }
        }
        Ok(())
    }
}

/// State of the synchroniser.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SyncState {
    /// Looking for the sync pattern at every bit offset.
    Search,
    /// A candidate found; verifying syncs one frame period apart.
    Check,
    /// Locked; reading a frame per frame period.
    Lock,
}

/// One decoded frame, lent to a [`FrameSink`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Frame<'a> {
    /// Frame index: 0 for the first frame found, then one per frame period (lost ones included).
    pub index: u64,
    /// Bit position of the frame's first bit in the stream (bit 7 of byte 0 is position 0).
    pub bit_position: u64,
    /// Bits of the sync pattern that differed (≤ [`SyncSettings::max_sync_errors`]).
    pub sync_errors: u32,
    /// All words of the frame, sync words first, as values (bit order undone).
    pub words: &'a [u32],
    sync_words: usize,
}

impl<'a> Frame<'a> {
    /// The data words (after the sync words).
    pub fn data(&self) -> &'a [u32] {
        &self.words[self.sync_words..]
    }
}

/// A run of consecutive lost frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LostSpan {
    /// Index of the first lost frame.
    pub first_index: u64,
    /// Number of lost frames.
    pub count: u64,
    /// Where the first lost frame should have begun, bits from the start of the stream (on the
    /// grid of the last good frame before it).
    pub bit_position: u64,
}

/// A LOCK reached.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LockEvent {
    /// Index of the first frame of the new lock (the candidate).
    pub frame_index: u64,
    /// Bit position of the candidate frame.
    pub candidate_bit_position: u64,
    /// Bit position at which LOCK was declared: the end of the last sync pattern CHECK verified.
    pub locked_at_bit: u64,
}

/// What the synchroniser found, for the summary a user sees.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct SyncSummary {
    /// Bits fed.
    pub bits: u64,
    /// Frames emitted.
    pub frames: u64,
    /// Frames lost (sum of [`Self::lost`]).
    pub lost_frames: u64,
    /// Every run of lost frames, in order.
    pub lost: Vec<LostSpan>,
    /// Every LOCK reached, in order.
    pub locks: Vec<LockEvent>,
    /// Times LOCK was lost (flywheel exhausted).
    pub lock_losses: u64,
    /// Candidates rejected during CHECK (false syncs in the data, or damage).
    pub rejected_candidates: u64,
    /// Bit errors in the syncs of emitted frames, summed.
    pub sync_bit_errors: u64,
    /// Bits before the first frame found (`None` if none was found).
    pub leading_bits: Option<u64>,
    /// Bits after the end of the last emitted frame, set by [`FrameSynchronizer::finish`].
    pub trailing_bits: u64,
}

/// Where frames go.
pub trait FrameSink {
    /// A frame was decoded. The slice is only lent: copy what you keep.
    fn frame(&mut self, frame: &Frame<'_>);
}

impl<F: FnMut(&Frame<'_>)> FrameSink for F {
    fn frame(&mut self, frame: &Frame<'_>) {
        self(frame)
    }
}

/// A [`FrameSink`] that keeps every frame: words in one flat vector, `words_per_frame` per frame.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct FrameCollector {
    /// Words of all frames, sync words included.
    pub words: Vec<u32>,
    /// Frame index of each frame.
    pub index: Vec<u64>,
    /// Bit position of each frame.
    pub bit_position: Vec<u64>,
    words_per_frame: usize,
}

impl FrameCollector {
    /// An empty collector.
    pub fn new() -> Self {
        Self::default()
    }
    /// Number of frames kept.
    pub fn len(&self) -> usize {
        self.index.len()
    }
    /// Whether no frame was kept.
    pub fn is_empty(&self) -> bool {
        self.index.is_empty()
    }
    /// The words of frame `i` (counting kept frames, not frame indices).
    ///
    /// # Panics
    /// If `i >= len()`.
    #[track_caller]
    pub fn frame(&self, i: usize) -> &[u32] {
        &self.words[i * self.words_per_frame..(i + 1) * self.words_per_frame]
    }
}

impl FrameSink for FrameCollector {
    fn frame(&mut self, frame: &Frame<'_>) {
        self.words_per_frame = frame.words.len();
        self.words.extend_from_slice(frame.words);
        self.index.push(frame.index);
        self.bit_position.push(frame.bit_position);
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    Search {
        pos: u64,
    },
    Check {
        candidate: u64,
        verified: u32,
    },
    Lock {
        next_pos: u64,
        next_index: u64,
        misses: u32,
    },
}

/// The streaming frame synchroniser. See the module documentation.
#[derive(Debug, Clone)]
pub struct FrameSynchronizer {
    format: FrameFormat,
    settings: SyncSettings,
    /// Bytes kept, from absolute bit `base_bit` on.
    buf: Vec<u8>,
    base_bit: u64,
    state: State,
    /// Index and bit position of the last emitted frame.
    last_good: Option<(u64, u64)>,
    scratch: Vec<u32>,
    summary: SyncSummary,
}

/// Read `n` (1..=64) bits at bit `pos` of `buf`, first bit most significant. The caller
/// guarantees `pos + n ≤ 8·buf.len()`.
#[inline(always)]
fn read_bits(buf: &[u8], pos: u64, n: u32) -> u64 {
    let byte = (pos >> 3) as usize;
    let off = (pos & 7) as u32;
    if let Some(b) = buf.get(byte..byte + 9) {
        let hi = u64::from_be_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]);
        let v = (hi << off) | (u64::from(b[8]) << off >> 8);
        v >> (64 - n)
    } else {
        let mut v = 0u64;
        for k in 0..u64::from(n) {
            let p = pos + k;
            let bit = (buf[(p >> 3) as usize] >> (7 - (p & 7))) & 1;
            v = (v << 1) | u64::from(bit);
        }
        v
    }
}

/// Search `buf` for the sync pattern (`l` bits, at most `tol` differing) at every bit position
/// from `from`. Returns the first match, or `None` and the first position not yet tried.
fn search(buf: &[u8], from: u64, pattern: u64, l: u32, tol: u32) -> (Option<u64>, u64) {
    let end = buf.len() as u64 * 8;
    let mut pos = from;
    if l <= 57 {
        // Byte-wise: one 64-bit load tries the 8 bit offsets of a byte.
        while pos & 7 != 0 && pos + u64::from(l) <= end {
            if (read_bits(buf, pos, l) ^ pattern).count_ones() <= tol {
                return (Some(pos), pos);
            }
            pos += 1;
        }
        while ((pos >> 3) as usize) + 8 <= buf.len() {
            let v = load_at(buf, pos);
            for j in 0..8u32 {
                let w = (v << j) >> (64 - l);
                if (w ^ pattern).count_ones() <= tol {
                    return (Some(pos + u64::from(j)), pos + u64::from(j));
                }
            }
            pos += 8;
        }
    }
    while pos + u64::from(l) <= end {
        if (read_bits(buf, pos, l) ^ pattern).count_ones() <= tol {
            return (Some(pos), pos);
        }
        pos += 1;
    }
    (None, pos)
}

/// Read `out.len()` consecutive `wb`-bit words from bit `pos` of `buf` (the caller guarantees
/// they lie inside it). One unaligned 64-bit load serves `k = ⌊57/wb⌋` words (57 = 64 − the
/// largest bit offset within a byte). Common word lengths get a copy with `wb` a constant, so
/// that the inner loop unrolls.
#[inline(always)]
fn extract_words(buf: &[u8], pos: u64, wb: u32, out: &mut [u32]) {
    let last_byte = ((pos + out.len() as u64 * u64::from(wb)) >> 3) as usize;
    if last_byte + 8 > buf.len() {
        let mut pos = pos;
        for w in out.iter_mut() {
            *w = read_bits(buf, pos, wb) as u32;
            pos += u64::from(wb);
        }
        return;
    }
    match wb {
        8 => extract_fixed::<8>(buf, pos, out),
        10 => extract_fixed::<10>(buf, pos, out),
        12 => extract_fixed::<12>(buf, pos, out),
        14 => extract_fixed::<14>(buf, pos, out),
        16 => extract_fixed::<16>(buf, pos, out),
        _ => extract_any(buf, pos, wb, out),
    }
}

#[inline(always)]
fn load_at(buf: &[u8], pos: u64) -> u64 {
    let byte = (pos >> 3) as usize;
    let b: [u8; 8] = buf[byte..byte + 8].try_into().expect("8 bytes");
    u64::from_be_bytes(b) << (pos & 7)
}

#[inline(always)]
fn extract_fixed<const WB: u32>(buf: &[u8], mut pos: u64, out: &mut [u32]) {
    let mask = (1u64 << WB) - 1;
    let k = (57 / WB) as usize;
    let mut chunks = out.chunks_exact_mut(k);
    for chunk in &mut chunks {
        let v = load_at(buf, pos);
        for (j, w) in chunk.iter_mut().enumerate() {
            *w = ((v >> (64 - WB * (j as u32 + 1))) & mask) as u32;
        }
        pos += k as u64 * u64::from(WB);
    }
    let rest = chunks.into_remainder();
    if !rest.is_empty() {
        let v = load_at(buf, pos);
        for (j, w) in rest.iter_mut().enumerate() {
            *w = ((v >> (64 - WB * (j as u32 + 1))) & mask) as u32;
        }
    }
}

fn extract_any(buf: &[u8], mut pos: u64, wb: u32, out: &mut [u32]) {
    let mask = if wb == 32 {
        u64::from(u32::MAX)
    } else {
        (1u64 << wb) - 1
    };
    let k = (57 / wb).max(1) as usize;
    for chunk in out.chunks_mut(k) {
        let v = load_at(buf, pos);
        let mut shift = 64;
        for w in chunk.iter_mut() {
            shift -= wb;
            *w = ((v >> shift) & mask) as u32;
        }
        pos += chunk.len() as u64 * u64::from(wb);
    }
}

impl FrameSynchronizer {
    /// A synchroniser for `format`, in SEARCH.
    pub fn new(format: FrameFormat, settings: SyncSettings) -> Result<Self, ConfigError> {
        settings.check_for(&format)?;
        let keep = (u64::from(settings.check.max(settings.flywheel)) + 3) * format.frame_bits();
        Ok(FrameSynchronizer {
            scratch: vec![0; format.words_per_frame()],
            buf: Vec::with_capacity((keep / 8) as usize + (1 << 16)),
            format,
            settings,
            base_bit: 0,
            state: State::Search { pos: 0 },
            last_good: None,
            summary: SyncSummary::default(),
        })
    }

    /// The frame format.
    pub fn format(&self) -> &FrameFormat {
        &self.format
    }

    /// The state now.
    pub fn state(&self) -> SyncState {
        match self.state {
            State::Search { .. } => SyncState::Search,
            State::Check { .. } => SyncState::Check,
            State::Lock { .. } => SyncState::Lock,
        }
    }

    /// What was found so far.
    pub fn summary(&self) -> &SyncSummary {
        &self.summary
    }

    /// Feed the next chunk of the raw stream; complete frames go to `sink`.
    pub fn feed<S: FrameSink + ?Sized>(&mut self, chunk: &[u8], sink: &mut S) {
        self.compact();
        self.buf.extend_from_slice(chunk);
        self.summary.bits += chunk.len() as u64 * 8;
        self.run(sink);
    }

    /// End of stream: frame periods after the last good frame that could not be decoded are
    /// counted as lost (a CHECK still in progress is not confirmed, so its frames are lost too),
    /// and the bits after the last frame are recorded. Returns the summary.
    pub fn finish(mut self) -> SyncSummary {
        let end = self.end_bit();
        let f = self.format.frame_bits();
        if let Some((i0, p0)) = self.last_good {
            let after = p0 + f;
            let periods = end.saturating_sub(after) / f;
            if periods > 0 {
                self.record_lost(i0 + 1, periods, after);
            }
            self.summary.trailing_bits = end.saturating_sub(after);
        } else {
            self.summary.trailing_bits = end;
        }
        self.summary
    }

    fn end_bit(&self) -> u64 {
        self.base_bit + self.buf.len() as u64 * 8
    }

    /// Drop the bytes no state can return to.
    fn compact(&mut self) {
        let keep_from = match self.state {
            State::Search { pos } => pos,
            State::Check { candidate, .. } => candidate,
            State::Lock { next_pos, .. } => match self.last_good {
                Some((_, p)) => (p + 1).min(next_pos),
                None => next_pos,
            },
        };
        let drop_bytes = ((keep_from.saturating_sub(self.base_bit)) / 8) as usize;
        let drop_bytes = drop_bytes.min(self.buf.len());
        if drop_bytes > 0 {
            self.buf.drain(..drop_bytes);
            self.base_bit += drop_bytes as u64 * 8;
        }
    }

    fn record_lost(&mut self, first_index: u64, count: u64, bit_position: u64) {
        self.summary.lost_frames += count;
        self.summary.lost.push(LostSpan {
            first_index,
            count,
            bit_position,
        });
    }

    #[inline(always)]
    fn sync_errors_at(&self, pos: u64) -> u32 {
        let l = self.format.pattern_bits();
        let w = read_bits(&self.buf, pos - self.base_bit, l);
        (w ^ self.format.pattern()).count_ones()
    }

    fn run<S: FrameSink + ?Sized>(&mut self, sink: &mut S) {
        let f = self.format.frame_bits();
        let l = u64::from(self.format.pattern_bits());
        let tol = self.settings.max_sync_errors;
        loop {
            let end = self.end_bit();
            match self.state {
                State::Search { pos } => {
                    let (found, pos) = search(
                        &self.buf,
                        pos - self.base_bit,
                        self.format.pattern(),
                        self.format.pattern_bits(),
                        tol,
                    );
                    let found = found.map(|p| p + self.base_bit);
                    let pos = pos + self.base_bit;
                    match found {
                        Some(candidate) => {
                            self.state = State::Check {
                                candidate,
                                verified: 0,
                            }
                        }
                        None => {
                            self.state = State::Search { pos };
                            return;
                        }
                    }
                }
                State::Check {
                    candidate,
                    verified,
                } => {
                    if verified == self.settings.check {
                        self.acquire(candidate, candidate + u64::from(verified) * f + l);
                        continue;
                    }
                    let next = candidate + u64::from(verified + 1) * f;
                    if next + l > end {
                        return;
                    }
                    if self.sync_errors_at(next) <= tol {
                        self.state = State::Check {
                            candidate,
                            verified: verified + 1,
                        };
                    } else {
                        self.summary.rejected_candidates += 1;
                        self.state = State::Search { pos: candidate + 1 };
                    }
                }
                State::Lock { .. } => {
                    if !self.run_lock(sink) {
                        return;
                    }
                }
            }
        }
    }

    /// Lock on the candidate frame at `candidate`.
    fn acquire(&mut self, candidate: u64, locked_at_bit: u64) {
        let f = self.format.frame_bits();
        let index = match self.last_good {
            Some((i0, p0)) => {
                let periods = ((candidate.saturating_sub(p0) + f / 2) / f).max(1);
                if periods > 1 {
                    self.record_lost(i0 + 1, periods - 1, p0 + f);
                }
                i0 + periods
            }
            None => {
                self.summary.leading_bits = Some(candidate);
                0
            }
        };
        self.summary.locks.push(LockEvent {
            frame_index: index,
            candidate_bit_position: candidate,
            locked_at_bit,
        });
        self.state = State::Lock {
            next_pos: candidate,
            next_index: index,
            misses: 0,
        };
    }

    /// Frames in LOCK while whole frames are available. Returns false when more bits are needed,
    /// true when the state changed to SEARCH.
    fn run_lock<S: FrameSink + ?Sized>(&mut self, sink: &mut S) -> bool {
        let State::Lock {
            mut next_pos,
            mut next_index,
            mut misses,
        } = self.state
        else {
            unreachable!("run_lock outside LOCK")
        };
        let f = self.format.frame_bits();
        let wb = self.format.word_bits();
        let nw = self.format.words_per_frame();
        let l = self.format.pattern_bits();
        let pattern = self.format.pattern();
        let tol = self.settings.max_sync_errors;
        let lsb = self.format.bit_order() == BitOrder::LsbFirst;
        let sync_words = self.format.sync_words();
        let end = self.end_bit();
        let base = self.base_bit;
        let buf = &self.buf[..];
        let mut dropped = false;
        while next_pos + f <= end {
            let rel = next_pos - base;
            let errors = (read_bits(buf, rel, l) ^ pattern).count_ones();
            if errors <= tol {
                if misses > 0 {
                    let m = u64::from(misses);
                    self.summary.lost_frames += m;
                    self.summary.lost.push(LostSpan {
                        first_index: next_index - m,
                        count: m,
                        bit_position: next_pos - m * f,
                    });
                    misses = 0;
                }
                extract_words(buf, rel, wb, &mut self.scratch);
                if lsb {
                    for w in self.scratch.iter_mut() {
                        *w = wire_word(*w, wb, BitOrder::LsbFirst);
                    }
                }
                debug_assert_eq!(self.scratch.len(), nw);
                sink.frame(&Frame {
                    index: next_index,
                    bit_position: next_pos,
                    sync_errors: errors,
                    words: &self.scratch,
                    sync_words,
                });
                self.summary.frames += 1;
                self.summary.sync_bit_errors += u64::from(errors);
                self.last_good = Some((next_index, next_pos));
            } else {
                misses += 1;
                if misses > self.settings.flywheel {
                    dropped = true;
                    break;
                }
            }
            next_pos += f;
            next_index += 1;
        }
        if dropped {
            self.summary.lock_losses += 1;
            let (_, p0) = self
                .last_good
                .expect("LOCK always starts with a good frame");
            self.state = State::Search { pos: p0 + 1 };
            true
        } else {
            self.state = State::Lock {
                next_pos,
                next_index,
                misses,
            };
            false
        }
    }
}

/// Decode a whole stream held in memory: the frames and the summary.
pub fn decode_all(
    format: &FrameFormat,
    settings: SyncSettings,
    stream: &[u8],
) -> Result<(FrameCollector, SyncSummary), ConfigError> {
    let mut sync = FrameSynchronizer::new(format.clone(), settings)?;
    let mut frames = FrameCollector::new();
    sync.feed(stream, &mut frames);
    let summary = sync.finish();
    Ok((frames, summary))
}

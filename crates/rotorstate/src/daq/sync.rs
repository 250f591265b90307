//! Bit-stream frame synchroniser (docs/model.md §8): the SEARCH / CHECK / LOCK decommutator.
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
//! **A frame is delivered only when it is confirmed**: its own sync *and the sync that follows
//! it*, one frame period later, are both found (each within the tolerance). A bit slip (an
//! inserted or deleted bit) inside a frame moves everything after it, so the following sync is
//! not where it must be: the slipped frame is dropped and counted as lost, never delivered with
//! words read off the wrong bit grid. A frame next to a destroyed sync is dropped for the same
//! reason (the synchroniser cannot tell a damaged sync from a slip before it), and so is the
//! last frame of a stream, which has no following sync: a stream of `n` clean frames delivers
//! `n − 1` and reports the last one lost. PCM frames carry no checksum, so a bit *inverted*
//! inside a data word cannot be seen; what a delivered frame guarantees is its framing: every
//! word is read from the bits sent in its place.
//!
//! A slip of `s` bits passes for a good sync only if the pattern differs from its own `s`-bit
//! shift in at most `max_sync_errors` bits; [`SyncSettings::check_for`] refuses a tolerance
//! that lets a one- or two-bit slip through (the PRDL pattern differs from its 1- and 2-bit
//! shifts in 9 bits, against a largest tolerance of 4).
//!
//! **No good frame is lost after lock is regained.** The synchroniser keeps the bits since the
//! last *confirmed* sync (the following sync of the last delivered frame; the last sync found
//! on the grid if LOCK coasted further than `max(check, flywheel) + 2` frames on unconfirmed
//! ones). On losing lock it searches again from one bit after that sync, so a bit slip costs no
//! frame whose sync and following sync are intact — also when data on the old grid matched
//! the pattern by chance after the slip; on reaching LOCK it emits the frames it verified
//! during CHECK, starting with the candidate. SEARCH never resumes before the candidate of the
//! lock just lost, so every LOCK starts further into the stream than the one before it and any
//! stream is decoded in time linear in its length.
//!
//! **Frame indices and lost frames.** The first frame found is index 0. A frame found after a
//! loss of lock gets the index of that sync plus the number of frame
//! periods between them, rounded (bit slips shift frames by a few bits, far less than half a
//! frame). Every frame period from index 0 to the end of the stream that was not delivered is
//! *lost*: counted, and each run of them reported as a [`LostSpan`] with its first index and
//! bit position; time is `index / frame rate`. So `frames + lost_frames` is the number of frame
//! periods from the first frame found to the end of the stream.
//!
//! **Streaming.** [`FrameSynchronizer::feed`] takes chunks of any size; frames go to a
//! [`FrameSink`] (a closure, or [`FrameCollector`]) as soon as the bits of their following sync
//! have arrived, as a borrowed slice of one scratch buffer: nothing is allocated per frame, and
//! the synchroniser keeps at most `(2·max(check, flywheel) + 5)` frames of bits besides the chunk.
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
    /// before declaring LOCK: 1 to [`MAX_CHECK_OR_FLYWHEEL`]. Not 0: a lone match of the
    /// pattern (random data offers one every few thousand bits) would set the frame grid, and
    /// the index of every frame found after it, unconfirmed.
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
    /// random data matches the pattern too often to search with (compared in `u64`: any `u32`
    /// is refused, none overflows). `check` must be 1 to [`MAX_CHECK_OR_FLYWHEEL`], `flywheel`
    /// at most that.
    pub fn check_for(&self, format: &FrameFormat) -> Result<(), ConfigError> {
        let l = format.pattern_bits();
        if u64::from(self.max_sync_errors) * 4 >= u64::from(l) {
            return Err(ConfigError::Field {
                field: "sync.max_sync_errors".into(),
                value: self.max_sync_errors.to_string(),
                expected: format!(
                    "must be below a quarter of the {l}-bit sync pattern (at most {}), or random data passes for sync",
                    (l - 1) / 4
                ),
            });
        }
        for shift in 1..=2u32.min(l - 1) {
            let d = shift_disagreement(format.pattern(), l, shift);
            if self.max_sync_errors >= d {
                return Err(ConfigError::Field {
                    field: "sync.max_sync_errors".into(),
                    value: self.max_sync_errors.to_string(),
                    expected: format!(
                        "must be below {d}: the sync pattern differs from itself shifted by {shift} bit(s) in only {d} bits, so a {shift}-bit slip would pass for sync"
                    ),
                });
            }
        }
        if self.check == 0 {
            return Err(ConfigError::Field {
                field: "sync.check".into(),
                value: "0".into(),
                expected: format!(
                    "must be between 1 and {MAX_CHECK_OR_FLYWHEEL} frames: a candidate sync must be confirmed one frame later before the frame grid is taken from it"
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

/// Bits in which an `l`-bit pattern and its copy shifted by `shift` bits differ, over the
/// `l − shift` bits where they overlap: the sync errors a `shift`-bit slip shows at least.
fn shift_disagreement(pattern: u64, l: u32, shift: u32) -> u32 {
    let overlap = l - shift;
    let mask = (1u64 << overlap) - 1;
    ((pattern >> shift) ^ (pattern & mask)).count_ones()
}

/// Most lost spans and lock events a [`SyncSummary`] records one by one (beyond, they are only
/// counted): 65 536 of each, 1.5 MiB each at most.
pub const MAX_RECORDED_EVENTS: usize = 1 << 16;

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
    /// Frames delivered: confirmed by their own sync and the one after them.
    pub frames: u64,
    /// Frame periods from the first frame found to the end of the stream that were not
    /// delivered (sum of [`Self::lost`]): syncs missed, frames whose following sync was
    /// missing (a slip inside, or a damaged sync after), dropouts, the unconfirmed last frame.
    pub lost_frames: u64,
    /// The runs of lost frames, in order: all of them, or the first [`MAX_RECORDED_EVENTS`]
    /// (memory stays bounded on any stream; [`Self::gaps`] counts them all).
    pub lost: Vec<LostSpan>,
    /// Runs of lost frames (gaps), all counted.
    pub gaps: u64,
    /// The LOCKs reached, in order: all, or the first [`MAX_RECORDED_EVENTS`].
    pub locks: Vec<LockEvent>,
    /// LOCKs reached, all counted.
    pub lock_count: u64,
    /// Times LOCK was lost (flywheel exhausted).
    pub lock_losses: u64,
    /// Candidates rejected during CHECK (false syncs in the data, or damage).
    pub rejected_candidates: u64,
    /// Bit errors in the syncs of delivered frames, summed.
    pub sync_bit_errors: u64,
    /// Bits before the first frame found (`None` if none was found).
    pub leading_bits: Option<u64>,
    /// Bits after the end of the last delivered frame, set by [`FrameSynchronizer::finish`].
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
    /// Index and bit position of the last delivered frame.
    last_good: Option<(u64, u64)>,
    /// Index and bit position of the last sync found on the grid in LOCK (the frame may not
    /// have been delivered: its following sync may be missing; after a slip, the match may be
    /// data that resembles the pattern on the old grid).
    last_sync: Option<(u64, u64)>,
    /// Index and bit position of the last *confirmed* sync: the following sync of the last
    /// delivered frame (two syncs one frame period apart). See [`Self::resume_point`].
    last_confirmed: Option<(u64, u64)>,
    /// Bit position of the candidate the current (or last) LOCK started from: SEARCH after a
    /// loss of lock resumes after it at the earliest, so every lock starts further on.
    lock_candidate: Option<u64>,
    /// One past the index of the last lost frame counted (to merge adjacent runs).
    lost_end: Option<u64>,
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
        let keep = (2 * u64::from(settings.check.max(settings.flywheel)) + 5) * format.frame_bits();
        Ok(FrameSynchronizer {
            scratch: vec![0; format.words_per_frame()],
            buf: Vec::with_capacity((keep / 8) as usize + (1 << 16)),
            format,
            settings,
            base_bit: 0,
            state: State::Search { pos: 0 },
            last_good: None,
            last_sync: None,
            last_confirmed: None,
            lock_candidate: None,
            lost_end: None,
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

    /// What was found so far (frame periods still undecided are not yet counted as lost).
    pub fn summary(&self) -> &SyncSummary {
        &self.summary
    }

    /// Feed the next chunk of the raw stream; confirmed frames go to `sink`.
    pub fn feed<S: FrameSink + ?Sized>(&mut self, chunk: &[u8], sink: &mut S) {
        self.compact();
        self.buf.extend_from_slice(chunk);
        self.summary.bits += chunk.len() as u64 * 8;
        self.run(sink);
    }

    /// End of stream: every whole frame period after the last delivered frame is counted as
    /// lost (the last frame of the stream has no following sync to confirm it; a CHECK still
    /// in progress is not confirmed either), and the bits after the last delivered frame are
    /// recorded. Returns the summary.
    pub fn finish(mut self) -> SyncSummary {
        let end = self.end_bit();
        let f = self.format.frame_bits();
        match self.next_undelivered() {
            Some((index, after)) => {
                let periods = end.saturating_sub(after) / f;
                if periods > 0 {
                    self.record_lost(index, periods, after);
                }
                self.summary.trailing_bits = end.saturating_sub(after);
            }
            None => self.summary.trailing_bits = end,
        }
        self.summary
    }

    fn end_bit(&self) -> u64 {
        self.base_bit + self.buf.len() as u64 * 8
    }

    /// Index and bit position of the first frame period after the last delivered frame, or of
    /// the first frame found when none was delivered yet (`None` before the first lock).
    fn next_undelivered(&self) -> Option<(u64, u64)> {
        match self.last_good {
            Some((i0, p0)) => Some((i0 + 1, p0 + self.format.frame_bits())),
            None => self.summary.leading_bits.map(|p| (0, p)),
        }
    }

    /// Drop the bytes no state can return to.
    fn compact(&mut self) {
        let keep_from = match self.state {
            State::Search { pos } => pos,
            State::Check { candidate, .. } => candidate,
            State::Lock { next_pos, .. } => match self.resume_point() {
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

    /// Count `count` lost frames from `first_index`, merging with the previous span when they
    /// follow it.
    fn record_lost(&mut self, first_index: u64, count: u64, bit_position: u64) {
        let s = &mut self.summary;
        s.lost_frames += count;
        let follows = self.lost_end == Some(first_index);
        self.lost_end = Some(first_index + count);
        if follows {
            if s.gaps == s.lost.len() as u64 {
                if let Some(last) = s.lost.last_mut() {
                    last.count += count;
                }
            }
            return;
        }
        s.gaps += 1;
        if s.lost.len() < MAX_RECORDED_EVENTS {
            s.lost.push(LostSpan {
                first_index,
                count,
                bit_position,
            });
        }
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

    /// Lock on the candidate frame at `candidate`. Its index counts the frame periods from the
    /// last sync found on the grid, rounded (lost frames are counted when the next frame is
    /// delivered).
    ///
    /// The rounding may give the index of that sync itself: after a slip that inserted bits
    /// (a burst) in frame `k`, LOCK went on reading the old grid, where the sync of frame `k + 1`
    /// was missed but a later old-grid position can match by chance (the tolerance allows a few
    /// bits); that false sync is the last one found, the true sync of the same frame a few bits
    /// after it. Forcing one more period there would index every later frame one too high. The
    /// index stays above that of the last delivered frame (which precedes the last sync on the
    /// grid), so indices always increase.
    ///
    /// A candidate that rounds to the frame period of the sync it is counted from (less than
    /// half a frame after it) claims a slot whose sync was already found there: at most one of
    /// the two is real, and the one counted from is the confirmed one. Such a candidate is noise
    /// that matched the pattern one frame period before a true sync (a burst, or the data of a
    /// slipped frame), or a sync cut by a slip: its frame is not delivered (it is lost), and
    /// LOCK starts at the next sync, which CHECK verified (`check ≥ 1`).
    fn acquire(&mut self, candidate: u64, locked_at_bit: u64) {
        let f = self.format.frame_bits();
        let above_delivered = self.last_good.map_or(0, |(i, _)| i + 1);
        let (index, same_slot) = match self.resume_point() {
            Some((i0, p0)) => {
                let periods = (candidate.saturating_sub(p0) + f / 2) / f;
                ((i0 + periods).max(above_delivered), periods == 0)
            }
            None => {
                self.summary.leading_bits = Some(candidate);
                (0, false)
            }
        };
        self.summary.lock_count += 1;
        if self.summary.locks.len() < MAX_RECORDED_EVENTS {
            self.summary.locks.push(LockEvent {
                frame_index: index,
                candidate_bit_position: candidate,
                locked_at_bit,
            });
        }
        let skip = u64::from(same_slot);
        self.lock_candidate = Some(candidate);
        self.state = State::Lock {
            next_pos: candidate + skip * f,
            next_index: index + skip,
            misses: 0,
        };
    }

    /// Frames in LOCK while a whole frame and its following sync are available. Returns false
    /// when more bits are needed, true when the state changed to SEARCH.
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
        let l = self.format.pattern_bits();
        let pattern = self.format.pattern();
        let tol = self.settings.max_sync_errors;
        let end = self.end_bit();
        let base = self.base_bit;
        let mut dropped = false;
        // The following sync of one frame is the own sync of the next: read each once.
        let mut carried: Option<u32> = None;
        while next_pos + f + u64::from(l) <= end {
            let rel = next_pos - base;
            let own = carried
                .take()
                .unwrap_or_else(|| (read_bits(&self.buf, rel, l) ^ pattern).count_ones());
            if own <= tol {
                misses = 0;
                self.last_sync = Some((next_index, next_pos));
                let following = (read_bits(&self.buf, rel + f, l) ^ pattern).count_ones();
                carried = Some(following);
                if following <= tol {
                    self.deliver(next_index, next_pos, own, sink);
                }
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
                .resume_point()
                .expect("LOCK always starts with a sync on the grid");
            // Not before the candidate of this lock: a LOCK that delivered nothing leaves the
            // confirmed sync where it was, and searching from there again would find the same
            // candidate and the same LOCK for ever (a fuzz finding:
            // fuzz/corpus/frame_sync_regressions/). Positions between are no loss: the search
            // that found this candidate had passed over them.
            let after_candidate = self.lock_candidate.map_or(0, |c| c + 1);
            self.state = State::Search {
                pos: (p0 + 1).max(after_candidate),
            };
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

    /// Deliver the confirmed frame at absolute bit `pos`, counting the frame periods since the
    /// last delivered frame as lost.
    #[inline(always)]
    fn deliver<S: FrameSink + ?Sized>(&mut self, index: u64, pos: u64, errors: u32, sink: &mut S) {
        if let Some((first, at)) = self.next_undelivered() {
            if index > first {
                self.record_lost(first, index - first, at);
            }
        }
        let wb = self.format.word_bits();
        extract_words(&self.buf, pos - self.base_bit, wb, &mut self.scratch);
        if self.format.bit_order() == BitOrder::LsbFirst {
            for w in self.scratch.iter_mut() {
                *w = wire_word(*w, wb, BitOrder::LsbFirst);
            }
        }
        sink.frame(&Frame {
            index,
            bit_position: pos,
            sync_errors: errors,
            words: &self.scratch,
            sync_words: self.format.sync_words(),
        });
        self.summary.frames += 1;
        self.summary.sync_bit_errors += u64::from(errors);
        self.last_good = Some((index, pos));
        self.last_confirmed = Some((index + 1, pos + self.format.frame_bits()));
    }

    /// Where SEARCH resumes after a loss of lock (one bit after it) and what the index of the
    /// next frame found is counted from: the last confirmed sync when it lies within
    /// `max(check, flywheel) + 2` frame periods of the last sync found on the grid, else that
    /// sync (so that the bits kept stay bounded when LOCK coasts on unconfirmed syncs).
    ///
    /// Not simply the last sync found: after a burst inserted in frame `k`, LOCK goes on reading
    /// the old grid, where data can match the pattern within the tolerance by chance. Resuming
    /// after such a false sync would skip the intact frames sent between it and the slip, and
    /// counting from it would misplace the index of every later frame.
    fn resume_point(&self) -> Option<(u64, u64)> {
        let reach = u64::from(self.settings.check.max(self.settings.flywheel) + 2)
            * self.format.frame_bits();
        match (self.last_confirmed, self.last_sync) {
            (Some(c), Some(s)) if c.1 + reach >= s.1 => Some(c),
            (_, s) => s,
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

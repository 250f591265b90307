//! The PRDL buffer card's tagged words (thesis §2.2–2.3, docs/model.md §8).
//!
//! The buffer card behind the PAD-400 decommutator prefixes a 6-bit channel identifier to every
//! 10-bit PCM word: a 16-bit word `id << 10 | code`. It can skip frames (frame-clock divide: only
//! every `divide`-th frame is passed on) and drop channels whose DIP switch is off; the words of
//! one frame follow in ascending channel order. The PC/AT stored them little-endian.
//!
//! **Channel numbering** (our choice; the thesis does not say): data word `i` of a frame (from
//! 0, after the two sync words) is PCM channel `i + 1`, so channels 1..=44 of the PDS-700.
//!
//! **Codes to volts**: 10-bit offset binary over −5..+5 V: code 0 is −5 V, one LSB is
//! 10 V / 1024 = 9.765625 mV, code 512 is 0 V and the largest code 1023 is +4.990234375 V
//! ([`code_to_volts`]).

use std::fmt;

use super::error::DaqError;

/// Bits of the channel identifier (the top bits of a tagged word).
pub const CHANNEL_BITS: u32 = 6;
/// Bits of the value (the bottom bits of a tagged word).
pub const VALUE_BITS: u32 = 10;
/// The largest channel identifier.
pub const MAX_CHANNEL: u8 = 63;
/// Volts per code of the 10-bit words: 10 V over 1024 codes ([`volts_per_code`] of
/// [`VALUE_BITS`]).
pub const VOLTS_PER_CODE: f64 = 10.0 / 1024.0;

/// A tagged word from a channel identifier and a 10-bit code.
///
/// # Panics
/// If `channel > 63` or `code > 1023`.
#[track_caller]
pub fn tag(channel: u8, code: u16) -> u16 {
    assert!(channel <= MAX_CHANNEL, "channel identifiers are 6 bits");
    assert!(code < 1 << VALUE_BITS, "codes are 10 bits");
    (u16::from(channel) << VALUE_BITS) | code
}

/// The channel identifier of a tagged word (its top 6 bits).
pub fn channel_of(word: u16) -> u8 {
    (word >> VALUE_BITS) as u8
}

/// The 10-bit code of a tagged word.
pub fn code_of(word: u16) -> u16 {
    word & ((1 << VALUE_BITS) - 1)
}

/// Volts of a 10-bit code: `V = −5 + code · 10/1024` (code 0 = −5 V, LSB 9.765625 mV);
/// [`word_to_volts`] with [`VALUE_BITS`] (docs/model.md §8.2).
pub fn code_to_volts(code: u16) -> f64 {
    word_to_volts(u32::from(code), VALUE_BITS)
}

/// Volts of one code of a `bits`-bit offset-binary word over −5..+5 V: `10 / 2^bits` V
/// (10 bits: 9.765625 mV; docs/model.md §8.1). Exact in `f64` for every width 1..=32.
pub fn volts_per_code(bits: u32) -> f64 {
    10.0 / 2f64.powi(bits as i32)
}

/// Volts of a `bits`-bit offset-binary PCM data word over −5..+5 V (docs/model.md §8.1):
/// `V = −5 + code · 10/2^bits`, so code 0 is −5 V, code `2^(bits−1)` is 0 V and the full-scale
/// code `2^bits − 1` is one code below +5 V. `bits` is the frame format's `word_bits`
/// (1..=[`MAX_WORD_BITS`](super::MAX_WORD_BITS)); the result is exact in `f64`.
pub fn word_to_volts(code: u32, bits: u32) -> f64 {
    -5.0 + f64::from(code) * volts_per_code(bits)
}

/// 16-bit words from the bytes of a tagged-word file, little-endian (IBM PC/AT).
/// An odd number of bytes is refused: the last word would be cut.
pub fn words_from_le_bytes(bytes: &[u8]) -> Result<Vec<u16>, DaqError> {
    if bytes.len() % 2 != 0 {
        return Err(DaqError::OddLength { bytes: bytes.len() });
    }
    Ok(bytes
        .chunks_exact(2)
        .map(|c| u16::from_le_bytes([c[0], c[1]]))
        .collect())
}

/// Bytes of a tagged-word file from words, little-endian.
pub fn words_to_le_bytes(words: &[u16]) -> Vec<u8> {
    words.iter().flat_map(|w| w.to_le_bytes()).collect()
}

/// A set of channel identifiers 0..=63: the buffer card's DIP switches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct ChannelMask(u64);

impl ChannelMask {
    /// No channel.
    pub fn none() -> Self {
        ChannelMask(0)
    }
    /// The mask of these channels; identifiers above 63 are refused.
    pub fn from_channels<I: IntoIterator<Item = u32>>(channels: I) -> Result<Self, DaqError> {
        let mut m = 0u64;
        for c in channels {
            if c > u32::from(MAX_CHANNEL) {
                return Err(DaqError::NoSuchChannel { channel: c });
            }
            m |= 1 << c;
        }
        Ok(ChannelMask(m))
    }
    /// The mask from its 64 bits (bit `c` set: channel `c` enabled).
    pub fn from_bits(bits: u64) -> Self {
        ChannelMask(bits)
    }
    /// The 64 bits.
    pub fn bits(&self) -> u64 {
        self.0
    }
    /// Whether channel `c` is enabled.
    pub fn contains(&self, c: u8) -> bool {
        c <= MAX_CHANNEL && self.0 >> c & 1 == 1
    }
    /// Enable channel `c`.
    ///
    /// # Panics
    /// If `c > 63`.
    #[track_caller]
    pub fn insert(&mut self, c: u8) {
        assert!(c <= MAX_CHANNEL, "channel identifiers are 6 bits");
        self.0 |= 1 << c;
    }
    /// Number of enabled channels.
    pub fn len(&self) -> usize {
        self.0.count_ones() as usize
    }
    /// Whether no channel is enabled.
    pub fn is_empty(&self) -> bool {
        self.0 == 0
    }
    /// The enabled channels, ascending.
    pub fn channels(&self) -> impl Iterator<Item = u8> + '_ {
        (0..=MAX_CHANNEL).filter(move |&c| self.contains(c))
    }
}

/// A channel list that is not one (see [`ChannelMask::parse`]); the message quotes the list.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum MaskError {
    /// A part is not a channel number 0 to 63.
    NotChannel {
        /// The whole list.
        text: String,
        /// The part.
        part: String,
    },
    /// A range `a-b` with `a > b`.
    Decreasing {
        /// The whole list.
        text: String,
        /// The range.
        part: String,
    },
    /// The list names no channel.
    Empty {
        /// The whole list.
        text: String,
    },
}

/// What a channel list holds, for the messages of [`MaskError`].
const MASK_EXPECTED: &str = "expected channel numbers 0 to 63 and increasing ranges, e.g. 2,3,7-17";

impl fmt::Display for MaskError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MaskError::NotChannel { text, part } => write!(
                f,
                "{text}: \"{part}\" is not a channel number ({MASK_EXPECTED})"
            ),
            MaskError::Decreasing { text, part } => write!(
                f,
                "{text}: the range {part} does not increase ({MASK_EXPECTED})"
            ),
            MaskError::Empty { text } => {
                write!(f, "\"{text}\" names no channel ({MASK_EXPECTED})")
            }
        }
    }
}

impl std::error::Error for MaskError {}

impl ChannelMask {
    /// The mask of a channel list as the buffer card's switches are written (docs/model.md
    /// §8.2): numbers 0 to 63 and increasing ranges separated by commas, e.g. `2,3,7-17`.
    pub fn parse(text: &str) -> Result<ChannelMask, MaskError> {
        let channel = |s: &str| -> Result<u32, MaskError> {
            match s.trim().parse::<u32>() {
                Ok(c) if c <= u32::from(MAX_CHANNEL) => Ok(c),
                _ => Err(MaskError::NotChannel {
                    text: text.to_string(),
                    part: s.trim().to_string(),
                }),
            }
        };
        let mut m = ChannelMask::none();
        for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let (a, b) = match part.split_once('-') {
                Some((a, b)) => (channel(a)?, channel(b)?),
                None => (channel(part)?, channel(part)?),
            };
            if a > b {
                let (text, part) = (text.to_string(), part.to_string());
                return Err(MaskError::Decreasing { text, part });
            }
            // Channels are at most 63 here.
            (a..=b).for_each(|c| m.insert(c as u8));
        }
        if m.is_empty() {
            return Err(MaskError::Empty {
                text: text.to_string(),
            });
        }
        Ok(m)
    }
}

impl fmt::Display for ChannelMask {
    /// Ranges: `2, 3, 7-17`; `none` when empty.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_empty() {
            return write!(f, "none");
        }
        let v: Vec<u8> = self.channels().collect();
        let mut parts = Vec::new();
        let mut i = 0;
        while i < v.len() {
            let mut j = i;
            while j + 1 < v.len() && v[j + 1] == v[j] + 1 {
                j += 1;
            }
            parts.push(if j >= i + 2 {
                format!("{}-{}", v[i], v[j])
            } else if j == i + 1 {
                format!("{}, {}", v[i], v[j])
            } else {
                format!("{}", v[i])
            });
            i = j + 1;
        }
        write!(f, "{}", parts.join(", "))
    }
}

/// The buffer card's settings: which channels pass (DIP switches), which frames (frame-clock
/// divide), and the channel number of the first data word.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BufferCard {
    /// Enabled channels.
    pub mask: ChannelMask,
    /// Frame-clock divide `d ≥ 1`: frames `0, d, 2d, …` pass, the others are skipped; the sample
    /// rate of every channel is the frame rate over `d`.
    pub divide: u32,
    /// Channel identifier of data word 0 (1 for the PRDL, see the module docs).
    pub first_channel: u8,
}

impl BufferCard {
    /// Tag the data words of frame number `frame` (counting every frame, skipped or not),
    /// appending to `out`. Data word `i` carries channel `first_channel + i`; words of channels
    /// above 63 or not enabled are dropped. Codes are the 10 low bits of the data words.
    pub fn tag_frame(&self, frame: u64, data: &[u32], out: &mut Vec<u16>) {
        if self.divide == 0 || frame % u64::from(self.divide) != 0 {
            return;
        }
        for (i, &w) in data.iter().enumerate() {
            let c = usize::from(self.first_channel) + i;
            if c <= usize::from(MAX_CHANNEL) && self.mask.contains(c as u8) {
                out.push(tag(c as u8, (w & 0x3FF) as u16));
            }
        }
    }

    /// Sample rate of each channel, Hz, for a PCM frame rate in Hz: `frame_rate / divide`.
    pub fn sample_rate(&self, frame_rate: f64) -> f64 {
        frame_rate / f64::from(self.divide.max(1))
    }
}

/// Whether a GETCHN request was met in full.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecordStatus {
    /// As many samples as requested were found.
    Complete,
    /// Fewer samples than requested: the record ended early.
    Short {
        /// Samples found.
        available: usize,
    },
}

/// One channel pulled out of a tagged-word record by [`getchn`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelRecord {
    /// The channel identifier.
    pub channel: u8,
    /// The codes found, in order (never padded).
    pub codes: Vec<u16>,
    /// Samples requested.
    pub requested: usize,
    /// Samples requested but not in the record (`requested − codes.len()`, or 0).
    pub missing: usize,
    /// [`RecordStatus::Short`] when `missing > 0`.
    pub status: RecordStatus,
}

impl ChannelRecord {
    /// The samples in volts ([`code_to_volts`]).
    pub fn volts(&self) -> Vec<f64> {
        self.codes.iter().map(|&c| code_to_volts(c)).collect()
    }
}

/// The thesis's GETCHN (§2.3): the first `requested` samples of `channel`, found by checking the
/// top six bits of every word. Where GETCHN returned −1 for samples requested beyond the end
/// of the record, this returns only the samples that exist and says how many are missing
/// (status [`RecordStatus::Short`]).
pub fn getchn(words: &[u16], channel: u8, requested: usize) -> ChannelRecord {
    let codes: Vec<u16> = words
        .iter()
        .filter(|&&w| channel_of(w) == channel)
        .take(requested)
        .map(|&w| code_of(w))
        .collect();
    let missing = requested - codes.len();
    ChannelRecord {
        channel,
        status: if missing == 0 {
            RecordStatus::Complete
        } else {
            RecordStatus::Short {
                available: codes.len(),
            }
        },
        codes,
        requested,
        missing,
    }
}

/// How many words of each channel a record holds: the `daq channels` summary.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelCensus {
    /// Words per channel identifier.
    pub counts: [u64; 64],
    /// Channels with at least one word.
    pub found: ChannelMask,
    /// Words in the record.
    pub words: u64,
}

/// Count the words of each channel.
pub fn census(words: &[u16]) -> ChannelCensus {
    let mut counts = [0u64; 64];
    for &w in words {
        counts[usize::from(channel_of(w))] += 1;
    }
    let mut found = ChannelMask::none();
    for (c, &n) in counts.iter().enumerate() {
        if n > 0 {
            found.insert(c as u8);
        }
    }
    ChannelCensus {
        counts,
        found,
        words: words.len() as u64,
    }
}

/// A word that broke the expected channel sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UnexpectedWord {
    /// Position of the word in the record.
    pub position: usize,
    /// Its channel identifier.
    pub channel: u8,
}

/// Marker of a missing word in a scan from [`ScanDemux`] and in [`Demux::codes`]: no 10-bit
/// code has this value.
pub const MISSING_CODE: u16 = u16::MAX;

/// Counts of a demultiplexed record ([`ScanDemux::counts`]).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct DemuxCounts {
    /// Scans begun.
    pub scans: u64,
    /// Scans missing one or more words (a word lost, or the record ending inside a scan).
    pub incomplete_scans: u64,
    /// Words missing from incomplete scans, per enabled channel (ascending).
    pub missing: Vec<u64>,
    /// Words of channels not enabled (refused, not used).
    pub unexpected: u64,
    /// Words seen.
    pub words: u64,
}

/// A streaming demultiplexer: words go in by chunks ([`ScanDemux::feed`]), every scan comes
/// out as soon as it is complete — or known to be incomplete — as one code per enabled channel
/// (ascending), [`MISSING_CODE`] where its word is missing. A scan with a lost word is
/// therefore **filled with the marker, never shifted**: slot `i` of every scan is always
/// channel `i`. State across chunks: the partial scan only (O(channels)).
///
/// The buffer card's order (docs/model.md §8): each scan has one word per enabled channel,
/// ascending. A word of a channel earlier than expected starts a new scan (the rest of the
/// current one is missing); a later one means the words in between are missing; a word of a
/// channel not enabled is set aside as unexpected.
#[derive(Debug, Clone)]
pub struct ScanDemux {
    channels: Vec<u8>,
    slot: [usize; 64],
    scan: Vec<u16>,
    next: usize,
    in_scan: bool,
    broken: bool,
    counts: DemuxCounts,
}

impl ScanDemux {
    /// A demultiplexer for the channels of `mask`; an empty mask is refused.
    pub fn new(mask: &ChannelMask) -> Result<Self, DaqError> {
        if mask.is_empty() {
            return Err(DaqError::Signal {
                signal: "tagged-word record".into(),
                reason: "no channel is enabled: give the channels the buffer card passed".into(),
            });
        }
        let channels: Vec<u8> = mask.channels().collect();
        let mut slot = [usize::MAX; 64];
        for (i, &c) in channels.iter().enumerate() {
            slot[usize::from(c)] = i;
        }
        let n = channels.len();
        Ok(ScanDemux {
            channels,
            slot,
            scan: vec![MISSING_CODE; n],
            next: 0,
            in_scan: false,
            broken: false,
            counts: DemuxCounts {
                missing: vec![0; n],
                ..DemuxCounts::default()
            },
        })
    }

    /// The enabled channels, ascending (the order of the codes in a scan).
    pub fn channels(&self) -> &[u8] {
        &self.channels
    }

    /// The counts so far.
    pub fn counts(&self) -> &DemuxCounts {
        &self.counts
    }

    /// Feed the next words; `each` gets every scan completed by them, in order. Its error
    /// stops the feeding.
    pub fn feed<E>(
        &mut self,
        words: &[u16],
        mut each: impl FnMut(&[u16]) -> Result<(), E>,
    ) -> Result<(), E> {
        let n = self.channels.len();
        for &w in words {
            self.counts.words += 1;
            let s = self.slot[usize::from(channel_of(w))];
            if s == usize::MAX {
                self.counts.unexpected += 1;
                continue;
            }
            if self.in_scan && s < self.next {
                // The current scan ended early.
                self.close(&mut each)?;
            }
            if !self.in_scan {
                self.counts.scans += 1;
                self.in_scan = true;
                self.next = 0;
                self.broken = false;
            }
            if s > self.next {
                for m in &mut self.counts.missing[self.next..s] {
                    *m += 1;
                }
                self.broken = true;
            }
            self.scan[s] = code_of(w);
            self.next = s + 1;
            if self.next == n {
                self.close(&mut each)?;
            }
        }
        Ok(())
    }

    /// The end of the record: a scan begun is delivered (its missing words marked).
    pub fn finish<E>(&mut self, mut each: impl FnMut(&[u16]) -> Result<(), E>) -> Result<(), E> {
        if self.in_scan {
            self.close(&mut each)?;
        }
        Ok(())
    }

    fn close<E>(&mut self, each: &mut impl FnMut(&[u16]) -> Result<(), E>) -> Result<(), E> {
        let n = self.channels.len();
        if self.next < n {
            for m in &mut self.counts.missing[self.next..] {
                *m += 1;
            }
            self.broken = true;
        }
        self.counts.incomplete_scans += u64::from(self.broken);
        self.in_scan = false;
        self.next = 0;
        let r = each(&self.scan);
        self.scan.fill(MISSING_CODE);
        r
    }
}

/// A record split into scans (one word per enabled channel, ascending) by [`demultiplex`].
#[derive(Debug, Clone, PartialEq)]
pub struct Demux {
    /// The enabled channels, ascending.
    pub channels: Vec<u8>,
    /// Codes of each channel (same order as `channels`), one per scan: all channels have
    /// `scans` codes, [`MISSING_CODE`] where the scan lacks that channel's word.
    pub codes: Vec<Vec<u16>>,
    /// Scans begun.
    pub scans: usize,
    /// Scans missing one or more words (a word lost, or the record ending inside a scan).
    pub incomplete_scans: usize,
    /// Words missing from incomplete scans, per channel (same order as `channels`).
    pub missing: Vec<usize>,
    /// Words of channels not enabled (refused, not used).
    pub unexpected: Vec<UnexpectedWord>,
}

/// Split a whole record into channels with [`ScanDemux`] (see there for the buffer card's
/// order and the marking of missing words). An empty `mask` is refused.
pub fn demultiplex(words: &[u16], mask: &ChannelMask) -> Result<Demux, DaqError> {
    let mut d = ScanDemux::new(mask)?;
    let n = d.channels().len();
    let mut codes: Vec<Vec<u16>> = (0..n).map(|_| Vec::new()).collect();
    let mut push = |scan: &[u16]| {
        for (col, &c) in codes.iter_mut().zip(scan) {
            col.push(c);
        }
        Ok::<_, std::convert::Infallible>(())
    };
    let Ok(()) = d.feed(words, &mut push);
    let Ok(()) = d.finish(&mut push);
    let unexpected = words
        .iter()
        .enumerate()
        .filter(|(_, &w)| !mask.contains(channel_of(w)))
        .map(|(position, &w)| UnexpectedWord {
            position,
            channel: channel_of(w),
        })
        .collect();
    let c = d.counts();
    Ok(Demux {
        channels: d.channels().to_vec(),
        codes,
        scans: c.scans as usize,
        incomplete_scans: c.incomplete_scans as usize,
        missing: c.missing.iter().map(|&m| m as usize).collect(),
        unexpected,
    })
}

impl Demux {
    /// The codes of channel `c`, or an error naming the enabled channels.
    pub fn channel(&self, c: u8) -> Result<&[u16], DaqError> {
        self.channels
            .iter()
            .position(|&x| x == c)
            .map(|i| &self.codes[i][..])
            .ok_or_else(|| DaqError::ChannelNotEnabled {
                channel: c,
                enabled: ChannelMask::from_channels(self.channels.iter().map(|&c| u32::from(c)))
                    .map(|m| m.to_string())
                    .unwrap_or_default(),
            })
    }
}

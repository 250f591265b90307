//! PCM frame formats (docs/model.md §8): word length, words per frame, the frame synchronisation
//! pattern and the bit order of the words, checked once into a [`FrameFormat`].
//!
//! A PCM minor frame is `words_per_frame` words of `word_bits` bits each, sent as one serial bit
//! stream; it begins with one or more *synchronisation words* whose concatenated bits form the
//! frame-sync pattern, followed by the data words. The raw stream recorded from a bit
//! synchroniser is packed into bytes **most significant bit first**: the first bit received is
//! bit 7 of byte 0. [`BitOrder`] is the order of the bits *within a PCM word* on the wire.

use serde::Deserialize;

use crate::config::{field, ConfigError};

/// Order in which the bits of one PCM word are transmitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum BitOrder {
    /// Most significant bit first (IRIG-106's usual choice, and the PDS-700's).
    #[default]
    MsbFirst,
    /// Least significant bit first.
    LsbFirst,
}

/// Longest frame-sync pattern, bits: the synchroniser compares it in one 64-bit register.
pub const MAX_SYNC_BITS: u32 = 64;
/// Longest PCM word, bits.
pub const MAX_WORD_BITS: u32 = 32;
/// Most words in a frame (IRIG-106 class II allows up to 8192 words per minor frame).
pub const MAX_WORDS_PER_FRAME: usize = 8192;

/// The PRDL's frame-sync words: the 20-bit pattern `1111 1110 0110 1011 0010` (`0xFE6B2`),
/// split into two 10-bit words `0x3F9`, `0x2B2`.
///
/// The thesis does not say which pattern the PDS-700 was set to. This is our choice: the first
/// 20 bits of IRIG-106's recommended 32-bit frame-sync pattern `0xFE6B2840`, which begins with
/// three ones as IRIG-106 asks of every recommended pattern. Its largest agreement with a shifted
/// copy of itself over the overlapping bits is checked in the tests (no shift of 1..19 bits
/// agrees with the pattern in more than 80% of the overlap).
pub const PRDL_SYNC: [u32; 2] = [0x3F9, 0x2B2];

/// A frame format as written in a configuration file (`[frame]` section):
///
/// ```toml
/// word_bits = 10
/// words_per_frame = 46
/// sync = [0x3F9, 0x2B2]
/// bit_order = "msb-first"
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameFormatConfig {
    /// Bits per PCM word, 1 to 32.
    pub word_bits: u32,
    /// Words per frame, synchronisation words included.
    pub words_per_frame: usize,
    /// The synchronisation words, each a `word_bits`-bit value, sent first in every frame.
    pub sync: Vec<u32>,
    /// Bit order within a word (default most significant bit first).
    #[serde(default)]
    pub bit_order: BitOrder,
}

/// A checked PCM frame format. Build it with [`FrameFormat::new`], from a
/// [`FrameFormatConfig`], or take the PRDL preset [`FrameFormat::prdl`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FrameFormat {
    word_bits: u32,
    words_per_frame: usize,
    sync: Vec<u32>,
    bit_order: BitOrder,
    pattern: u64,
    pattern_bits: u32,
}

impl FrameFormatConfig {
    /// Parse a frame-format TOML text (`word_bits`, `words_per_frame`, `sync = [...]`,
    /// `bit_order`) and check it (docs/model.md §8.1).
    pub fn from_toml(text: &str) -> Result<FrameFormat, ConfigError> {
        let config: FrameFormatConfig = toml::from_str(text)
            .map_err(|e| ConfigError::Parse(e.to_string().trim_end().to_string()))?;
        config.check()
    }

    /// Check every field; see [`FrameFormat::new`] for the rules.
    pub fn check(&self) -> Result<FrameFormat, ConfigError> {
        FrameFormat::new(
            self.word_bits,
            self.words_per_frame,
            &self.sync,
            self.bit_order,
        )
    }
}

impl FrameFormat {
    /// A frame format of `words_per_frame` words of `word_bits` bits, beginning with the
    /// synchronisation words `sync`.
    ///
    /// Refused, with the field named: a word length outside 1..=32 bits; fewer than two words per
    /// frame or more than [`MAX_WORDS_PER_FRAME`]; no sync word; a sync word wider than the word
    /// length; a sync pattern longer than [`MAX_SYNC_BITS`] bits or taking the whole frame (no
    /// data word left); a pattern of all zeros or all ones, which a stuck line or a dropout
    /// produces and so cannot mark a frame.
    pub fn new(
        word_bits: u32,
        words_per_frame: usize,
        sync: &[u32],
        bit_order: BitOrder,
    ) -> Result<FrameFormat, ConfigError> {
        if !(1..=MAX_WORD_BITS).contains(&word_bits) {
            return Err(field(
                "frame.word_bits",
                word_bits,
                format!("must be between 1 and {MAX_WORD_BITS} bits"),
            ));
        }
        if !(2..=MAX_WORDS_PER_FRAME).contains(&words_per_frame) {
            return Err(field(
                "frame.words_per_frame",
                words_per_frame,
                format!("must be between 2 and {MAX_WORDS_PER_FRAME} (sync words included)"),
            ));
        }
        if sync.is_empty() {
            return Err(field(
                "frame.sync",
                "[]",
                "must hold at least one synchronisation word",
            ));
        }
        let list = format!(
            "[{}]",
            sync.iter()
                .map(|w| format!("{w:#x}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        for (i, &w) in sync.iter().enumerate() {
            if word_bits < 32 && w >> word_bits != 0 {
                return Err(field(
                    &format!("frame.sync[{}]", i + 1),
                    format!("{w:#x}"),
                    format!(
                        "is wider than frame.word_bits = {word_bits}: a sync word must be below {:#x}",
                        1u64 << word_bits
                    ),
                ));
            }
        }
        if sync.len() >= words_per_frame {
            return Err(field(
                "frame.sync",
                &list,
                format!(
                    "has {} words but a frame has only frame.words_per_frame = {words_per_frame}: the sync pattern cannot be longer than the frame and must leave room for data",
                    sync.len()
                ),
            ));
        }
        let pattern_bits = word_bits * sync.len() as u32;
        if pattern_bits > MAX_SYNC_BITS {
            return Err(field(
                "frame.sync",
                &list,
                format!(
                    "is {pattern_bits} bits long ({} words of {word_bits} bits): at most {MAX_SYNC_BITS} bits are supported",
                    sync.len()
                ),
            ));
        }
        let mut pattern = 0u64;
        for &w in sync {
            pattern = (pattern << word_bits) | u64::from(wire_word(w, word_bits, bit_order));
        }
        let ones = pattern.count_ones();
        if ones == 0 || ones == pattern_bits {
            return Err(field(
                "frame.sync",
                &list,
                format!(
                    "is all {}: a stuck line or a dropout looks like that, so it cannot mark a frame",
                    if ones == 0 { "zeros" } else { "ones" }
                ),
            ));
        }
        Ok(FrameFormat {
            word_bits,
            words_per_frame,
            sync: sync.to_vec(),
            bit_order,
            pattern,
            pattern_bits,
        })
    }

    /// The PRDL format (thesis §2.2, docs/model.md §8): 46 words of 10 bits, MSB first, of which 2
    /// synchronisation words ([`PRDL_SYNC`]) and 44 data words; 460 bits per frame.
    pub fn prdl() -> FrameFormat {
        FrameFormat::new(10, 46, &PRDL_SYNC, BitOrder::MsbFirst).expect("the PRDL preset is valid")
    }

    /// Bits per word.
    pub fn word_bits(&self) -> u32 {
        self.word_bits
    }
    /// Words per frame, sync words included.
    pub fn words_per_frame(&self) -> usize {
        self.words_per_frame
    }
    /// Number of synchronisation words at the start of a frame.
    pub fn sync_words(&self) -> usize {
        self.sync.len()
    }
    /// Data words per frame (`words_per_frame − sync_words`).
    pub fn data_words(&self) -> usize {
        self.words_per_frame - self.sync.len()
    }
    /// The synchronisation words as values.
    pub fn sync(&self) -> &[u32] {
        &self.sync
    }
    /// Bit order within a word.
    pub fn bit_order(&self) -> BitOrder {
        self.bit_order
    }
    /// Bits per frame, `word_bits · words_per_frame`.
    pub fn frame_bits(&self) -> u64 {
        u64::from(self.word_bits) * self.words_per_frame as u64
    }
    /// The frame-sync pattern as it appears on the wire, in the low [`Self::pattern_bits`] bits,
    /// first transmitted bit most significant.
    pub fn pattern(&self) -> u64 {
        self.pattern
    }
    /// Length of the frame-sync pattern, bits.
    pub fn pattern_bits(&self) -> u32 {
        self.pattern_bits
    }

    /// Encode one frame's words (sync words included, `words_per_frame` of them) onto the wire,
    /// appending to a bit writer. Used to make synthetic telemetry and by tests.
    ///
    /// # Panics
    /// If `words.len() != words_per_frame`.
    #[track_caller]
    pub fn encode_frame(&self, words: &[u32], out: &mut BitWriter) {
        assert_eq!(
            words.len(),
            self.words_per_frame,
            "a frame has {} words",
            self.words_per_frame
        );
        for &w in words {
            out.push(
                u64::from(wire_word(
                    w & self.word_mask(),
                    self.word_bits,
                    self.bit_order,
                )),
                self.word_bits,
            );
        }
    }

    /// A frame of the given data words with the sync words in front.
    ///
    /// # Panics
    /// If `data.len() != data_words()`.
    #[track_caller]
    pub fn frame_with_data(&self, data: &[u32]) -> Vec<u32> {
        assert_eq!(data.len(), self.data_words(), "wrong number of data words");
        let mut v = self.sync.clone();
        v.extend_from_slice(data);
        v
    }

    /// Mask of the `word_bits` low bits.
    pub fn word_mask(&self) -> u32 {
        if self.word_bits == 32 {
            u32::MAX
        } else {
            (1u32 << self.word_bits) - 1
        }
    }
}

/// The word as its bits appear on the wire, first bit most significant.
#[inline]
pub(crate) fn wire_word(w: u32, word_bits: u32, order: BitOrder) -> u32 {
    match order {
        BitOrder::MsbFirst => w,
        BitOrder::LsbFirst => w.reverse_bits() >> (32 - word_bits),
    }
}

/// Packs bits into bytes, most significant bit first (the raw-stream convention of this module).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct BitWriter {
    bytes: Vec<u8>,
    acc: u64,
    acc_bits: u32,
}

impl BitWriter {
    /// An empty writer.
    pub fn new() -> Self {
        Self::default()
    }
    /// Append the low `n ≤ 32` bits of `value`, most significant first.
    ///
    /// # Panics
    /// If `n > 32`.
    #[track_caller]
    pub fn push(&mut self, value: u64, n: u32) {
        assert!(n <= 32, "push at most 32 bits at a time");
        if n == 0 {
            return;
        }
        let v = value & ((1u64 << n) - 1);
        self.acc = (self.acc << n) | v;
        self.acc_bits += n;
        while self.acc_bits >= 8 {
            self.acc_bits -= 8;
            self.bytes.push((self.acc >> self.acc_bits) as u8);
        }
        self.acc &= (1u64 << self.acc_bits) - 1;
    }
    /// Append one bit.
    pub fn push_bit(&mut self, bit: bool) {
        self.push(u64::from(bit), 1);
    }
    /// Bits written so far.
    pub fn len_bits(&self) -> u64 {
        self.bytes.len() as u64 * 8 + u64::from(self.acc_bits)
    }
    /// The bytes, the last one padded with zero bits.
    pub fn into_bytes(mut self) -> Vec<u8> {
        if self.acc_bits > 0 {
            self.bytes.push((self.acc << (8 - self.acc_bits)) as u8);
        }
        self.bytes
    }
}

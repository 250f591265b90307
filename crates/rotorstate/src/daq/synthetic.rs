//! Synthetic PCM recordings of any size with damage at known places, and their ground truth
//! (docs/model.md §8): the test bench of the frame synchroniser at recording scale.
//!
//! Frame `k` carries data words that are a hash of `(seed, k, word)` ([`SyntheticRecording::word`]),
//! so a decoded frame is checked without keeping the recording. Every `damage_spacing` frames
//! one damage is written, cycling through six kinds; [`RecordingTruth`] lists what each costs,
//! worked out from the rule that a frame is delivered only when its own sync and the one after
//! it are found (module [`super::sync`]), for a tolerance of 1 or 2 sync bit errors and
//! `check` below `damage_spacing − 10`:
//!
//! | kind | damage at frame `j` | frames lost |
//! |---|---|---|
//! | slip | one bit inserted or deleted in the data of `j` | `j` |
//! | sync flip | one bit of the sync of `j` inverted (within tolerance) | none |
//! | destroyed sync | four bits of the sync of `j` inverted | `j − 1`, `j` |
//! | data flip | one bit of a data word of `j` inverted (no checksum: delivered as is) | none |
//! | dropout | frames `j … j+m−1` all zeros, `m` in 1..=4 | `j − 1 … j+m−1` |
//! | garbage | frames `j … j+m−1` random bits, `m` in 1..=8 | `j − 1 … j+m−1` |
//!
//! and the last frame, which has no sync after it. Random bits lead the frames, zeros trail them.

use std::io::{self, Write};

use super::format::{wire_word, FrameFormat};

/// A synthetic recording to write: see the module documentation.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SyntheticRecording {
    /// The frame format.
    pub format: FrameFormat,
    /// Frames sent (damaged ones included).
    pub frames: u64,
    /// Seed of the data words and the damage.
    pub seed: u64,
    /// Frames between two damages (at least 16); 0: no damage.
    pub damage_spacing: u64,
    /// Random bits before the first frame.
    pub leading_bits: u32,
    /// Zero bits after the last frame (a dropout at the end of the recording).
    pub trailing_bits: u32,
}

/// What a [`SyntheticRecording`] holds, for checking a decoder against.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RecordingTruth {
    /// Frames sent.
    pub frames_sent: u64,
    /// Bits written (the last byte is padded with zeros to a whole byte).
    pub bits: u64,
    /// The runs of frames a correct decoder loses, in order: `(first frame, count)`.
    pub lost: Vec<(u64, u64)>,
    /// Frames lost, summed.
    pub lost_frames: u64,
    /// Data flips: `(frame, data word from 0, xor mask)`; those frames are delivered with the
    /// flipped word.
    pub flips: Vec<(u64, usize, u32)>,
    /// Damages written, per kind, in the order of the module table.
    pub damages: [u64; 6],
}

/// SplitMix64: a fast, well-mixed hash of a 64-bit value.
fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Bits packed most significant first, flushed to a writer in blocks of 1 MiB.
struct Packer<W: Write> {
    out: W,
    buf: Vec<u8>,
    acc: u64,
    acc_bits: u32,
    bits: u64,
}

impl<W: Write> Packer<W> {
    fn push(&mut self, value: u64, n: u32) -> io::Result<()> {
        debug_assert!(n <= 32);
        self.acc = (self.acc << n) | (value & ((1u64 << n) - 1));
        self.acc_bits += n;
        self.bits += u64::from(n);
        while self.acc_bits >= 8 {
            self.acc_bits -= 8;
            self.buf.push((self.acc >> self.acc_bits) as u8);
        }
        self.acc &= (1u64 << self.acc_bits) - 1;
        if self.buf.len() >= 1 << 20 {
            self.out.write_all(&self.buf)?;
            self.buf.clear();
        }
        Ok(())
    }
    fn push_bits(&mut self, bits: &[bool]) -> io::Result<()> {
        for &b in bits {
            self.push(u64::from(b), 1)?;
        }
        Ok(())
    }
    fn finish(mut self) -> io::Result<u64> {
        if self.acc_bits > 0 {
            self.buf.push((self.acc << (8 - self.acc_bits)) as u8);
        }
        self.out.write_all(&self.buf)?;
        self.out.flush()?;
        Ok(self.bits)
    }
}

impl SyntheticRecording {
    /// Data word `i` (from 0) of frame `k`, as sent before any damage.
    pub fn word(&self, k: u64, i: usize) -> u32 {
        (splitmix(self.seed ^ (k << 14 | i as u64)) as u32) & self.format.word_mask()
    }

    /// The words of frame `k` (sync words first) as sent before any damage.
    fn frame_words(&self, k: u64, out: &mut Vec<u32>) {
        out.clear();
        out.extend_from_slice(self.format.sync());
        out.extend((0..self.format.data_words()).map(|i| self.word(k, i)));
    }

    /// The bits of a frame on the wire.
    fn frame_bits(&self, words: &[u32]) -> Vec<bool> {
        let wb = self.format.word_bits();
        words
            .iter()
            .flat_map(|&w| {
                let v = wire_word(w, wb, self.format.bit_order());
                (0..wb).rev().map(move |b| (v >> b) & 1 == 1)
            })
            .collect()
    }

    /// Write the recording; returns its ground truth.
    ///
    /// # Panics
    /// If `damage_spacing` is 1 to 15 (damages would overlap).
    pub fn write<W: Write>(&self, out: W) -> io::Result<RecordingTruth> {
        assert!(
            self.damage_spacing == 0 || self.damage_spacing >= 16,
            "damages must be at least 16 frames apart"
        );
        let mut p = Packer {
            out,
            buf: Vec::with_capacity(1 << 20),
            acc: 0,
            acc_bits: 0,
            bits: 0,
        };
        let mut rng = self.seed ^ 0x5EED;
        let mut random = move || {
            rng = splitmix(rng);
            rng
        };
        for _ in 0..self.leading_bits {
            p.push(random() & 1, 1)?;
        }
        let mut truth = RecordingTruth {
            frames_sent: self.frames,
            ..RecordingTruth::default()
        };
        let wb = self.format.word_bits();
        let order = self.format.bit_order();
        let fb = self.format.frame_bits() as usize;
        let l = self.format.pattern_bits() as usize;
        let sw = self.format.sync_words();
        let mut words = Vec::with_capacity(self.format.words_per_frame());
        let mut k = 0u64;
        let mut damage = 0u64;
        while k < self.frames {
            let damaged_here = self.damage_spacing > 0
                && k > 0
                && k % self.damage_spacing == 0
                && k + 10 < self.frames;
            if !damaged_here {
                self.frame_words(k, &mut words);
                for &w in &words {
                    p.push(u64::from(wire_word(w, wb, order)), wb)?;
                }
                k += 1;
                continue;
            }
            let kind = (damage % 6) as usize;
            damage += 1;
            truth.damages[kind] += 1;
            let r = random();
            self.frame_words(k, &mut words);
            let mut bits = self.frame_bits(&words);
            let mut lose = |first: u64, count: u64| {
                truth.lost.push((first, count));
                truth.lost_frames += count;
            };
            let mut span = 1;
            match kind {
                0 => {
                    let at = l + (r as usize >> 8) % (fb - l);
                    if r & 1 == 0 {
                        bits.insert(at, r & 2 != 0);
                    } else {
                        bits.remove(at);
                    }
                    lose(k, 1);
                }
                1 => bits[(r as usize >> 8) % l] ^= true,
                2 => {
                    for i in 0..4 {
                        bits[(i * 5 + (r as usize >> 8)) % l] ^= true;
                    }
                    lose(k - 1, 2);
                }
                3 => {
                    let word = (r as usize >> 8) % self.format.data_words();
                    let mask = 1u32 << ((r >> 32) as u32 % wb);
                    let at = (sw + word) * wb as usize;
                    // The mask is on the value; on the wire the bit is where the order puts it.
                    let wire = wire_word(mask, wb, order);
                    for b in 0..wb as usize {
                        if (wire >> (wb as usize - 1 - b)) & 1 == 1 {
                            bits[at + b] ^= true;
                        }
                    }
                    truth.flips.push((k, word, mask));
                }
                4 | 5 => {
                    span = 1 + (r >> 8) as usize % if kind == 4 { 4 } else { 8 };
                    bits = self.damaged_run(kind == 5, span, &mut random);
                    lose(k - 1, span as u64 + 1);
                }
                _ => unreachable!("six kinds"),
            }
            p.push_bits(&bits)?;
            k += span as u64;
        }
        truth.lost.push((self.frames - 1, 1));
        truth.lost_frames += 1;
        for _ in 0..self.trailing_bits {
            p.push(0, 1)?;
        }
        truth.bits = p.finish()?;
        Ok(truth)
    }

    /// `frames` frame periods of zeros (a dropout) or of random bits (garbage); a garbage
    /// frame whose sync slot falls within 3 bits of the pattern is drawn again, so that no
    /// garbage passes for a frame.
    fn damaged_run(
        &self,
        garbage: bool,
        frames: usize,
        random: &mut impl FnMut() -> u64,
    ) -> Vec<bool> {
        let fb = self.format.frame_bits() as usize;
        let l = self.format.pattern_bits();
        let pattern = self.format.pattern();
        let mut bits = Vec::with_capacity(frames * fb);
        for _ in 0..frames {
            if !garbage {
                bits.extend(std::iter::repeat_n(false, fb));
                continue;
            }
            let frame = loop {
                let f: Vec<bool> = (0..fb).map(|_| random() & 1 == 1).collect();
                let slot = f[..l as usize]
                    .iter()
                    .fold(0u64, |v, &b| (v << 1) | u64::from(b));
                if (slot ^ pattern).count_ones() > 3 {
                    break f;
                }
            };
            bits.extend(frame);
        }
        bits
    }
}

/// The buffer card of the synthetic tagged-word recording: PRDL channels 2, 3 and 7–17 enabled,
/// every frame passed, data word 0 is channel 1.
pub fn synthetic_tagged_card() -> super::tagged::BufferCard {
    super::tagged::BufferCard {
        mask: super::tagged::ChannelMask::from_channels((2..=3).chain(7..=17))
            .expect("PRDL channels are 6-bit identifiers"),
        divide: 1,
        first_channel: 1,
    }
}

/// The 44 data words of scan `k` of the synthetic tagged-word recording at 1000 Hz: channel 2 a
/// 1/rev pulse at 4 Hz (code 1000 for the first 10 samples of every 250, else 0), channel 3 a
/// ramp of 4 codes a sample restarting at every pulse, and channel `c` otherwise the code
/// `(3k + c) mod 1024`.
pub fn synthetic_tagged_scan(k: u64) -> Vec<u32> {
    let phase = (k % 250) as u32;
    let mut data: Vec<u32> = (1..=44u32)
        .map(|c| ((3 * k + u64::from(c)) % 1024) as u32)
        .collect();
    data[1] = if phase < 10 { 1000 } else { 0 };
    data[2] = phase * 4;
    data
}

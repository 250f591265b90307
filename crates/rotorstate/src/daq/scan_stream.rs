//! Live telemetry decoding (docs/model.md §8.6): the PRDL PCM bit
//! stream or the buffer card's tagged-word stream, fed in byte chunks cut anywhere (as UDP
//! datagrams cut them), decoded into *scans* — one engineering value per mapped channel — as
//! soon as each is complete, with nothing allocated per sample after construction.
//!
//! The values are those of the batch channels pipeline ([`ChannelsSpec`], `daq channels` /
//! `daq decode --map`) row for row: the same channel map and calibration
//! ([`Channel::from_code`](super::Channel::from_code): `value = Σ c_k V^k` of the 10-bit code's
//! voltage), NaN for a word missing from its scan, scan `k` at `k / rate` seconds.
//!
//! - **PCM frames**: the [`FrameSynchronizer`] (SEARCH / CHECK / LOCK, docs/model.md §8.1) finds
//!   and resynchronises the frames; data word `i` is channel `i + 1`. A frame is delivered when
//!   the sync after it has arrived (one frame of latency). Frame periods lost between delivered
//!   frames become scans of NaN, as in the batch pipeline, so scan indices stay frame indices.
//! - **Tagged words**: 16-bit little-endian words (a chunk may end inside a word: its first byte
//!   is kept for the next chunk), demultiplexed into scans of the enabled channels by the
//!   [`ScanDemux`] of the batch pipeline, which resynchronises by itself at the next word of a
//!   lower channel. Enabled channels: the spec's mask, else the channels of the map (the batch
//!   pipeline defaults to every channel found in the whole record, which a live stream cannot
//!   know).
//!
//! **Where it differs from the batch pipeline**: no survey pass. So (1) the 1/rev threshold is
//! not estimated here — the scan carries the pulse channel's volts for a
//! [`PulseTracker`](super::PulseTracker), and the azimuth is the tracker's; (2) the ramp check
//! that lets the batch pipeline insert rows of NaN for whole scans the buffer card dropped
//! needs the ramp's step and span estimated from the whole record: live, tagged-word scans the
//! card dropped entirely are not re-inserted (the next scan takes the next index; the rig's
//! ramp, a mapped channel, still shows the jump). On a recording without dropped scans the
//! scans equal the batch rows bit for bit (tested for every chunk size).

use super::channel_map::{Channel, ChannelRole};
use super::channels::{ChannelsSpec, PCM_FIRST_CHANNEL};
use super::error::DaqError;
use super::format::FrameFormat;
use super::sync::{Frame, FrameSink, FrameSynchronizer, SyncSettings, SyncSummary};
use super::tagged::{
    code_to_volts, ChannelMask, DemuxCounts, ScanDemux, MAX_CHANNEL, MISSING_CODE, VALUE_BITS,
};

/// One decoded scan, lent to the caller's closure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scan<'a> {
    /// Scan number from 0 (PCM: the frame index, lost frame periods included).
    pub index: u64,
    /// `index / rate`, s.
    pub time_s: f64,
    /// One value per mapped channel, in map order ([`ScanDecoder::channels`]), in the unit of
    /// its channel; NaN for a missing word.
    pub values: &'a [f64],
    /// Volts of the map's `one-per-rev` channel (NaN when missing or when the map has none),
    /// for a [`PulseTracker`](super::PulseTracker).
    pub pulse_v: f64,
    /// Whether every word of the scan was present.
    pub complete: bool,
}

/// What a [`ScanDecoder`] has seen.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct StreamCounts {
    /// Bytes fed.
    pub bytes: u64,
    /// Scans delivered (PCM: frames delivered plus lost frame periods before them).
    pub scans: u64,
    /// Scans with at least one word missing (PCM: the lost frame periods).
    pub incomplete_scans: u64,
    /// Words missing from their scans, all channels.
    pub missing_words: u64,
    /// Tagged words of channels not enabled (bad words), set aside.
    pub unexpected_words: u64,
    /// PCM frames delivered.
    pub frames: u64,
    /// PCM frame periods lost between delivered frames.
    pub lost_frames: u64,
    /// PCM: times the synchroniser lost lock and searched again (resynchronisations).
    pub lock_losses: u64,
    /// PCM: LOCKs reached (the first and every resynchronisation).
    pub locks: u64,
    /// PCM: false syncs rejected during CHECK.
    pub rejected_candidates: u64,
}

/// The per-scan conversion, shared by both sources.
#[derive(Debug, Clone)]
struct Convert {
    rate: f64,
    /// Each mapped channel and its slot in a scan of codes.
    mapped: Vec<(Channel, usize)>,
    pulse_slot: Option<usize>,
    values: Vec<f64>,
    next: u64,
    counts: StreamCounts,
}

impl Convert {
    fn new(spec: &ChannelsSpec, slots: &[u8]) -> Result<Self, DaqError> {
        spec.check_rate()?;
        let slot = |id: u8| slots.iter().position(|&c| c == id);
        let mapped = spec
            .map
            .channels()
            .iter()
            .map(|c| slot(c.id).map(|s| (c.clone(), s)))
            .collect::<Option<Vec<_>>>()
            .ok_or_else(|| DaqError::Signal {
                signal: "channel map".into(),
                reason: "names a channel the stream does not carry".into(),
            })?;
        let pulse_slot = spec
            .map
            .with_role(ChannelRole::OnePerRev)
            .and_then(|c| slot(c.id));
        Ok(Convert {
            rate: spec.rate,
            values: vec![f64::NAN; mapped.len()],
            mapped,
            pulse_slot,
            next: 0,
            counts: StreamCounts::default(),
        })
    }

    /// Scan `codes` (a code per slot, [`MISSING_CODE`] for a missing word) to `each`.
    fn scan(&mut self, codes: &[u16], complete: bool, each: &mut dyn FnMut(&Scan<'_>)) {
        for (v, (c, s)) in self.values.iter_mut().zip(&self.mapped) {
            *v = c.from_code(codes[*s]);
        }
        let pulse_v = match self.pulse_slot.map(|s| codes[s]) {
            Some(c) if c != MISSING_CODE => code_to_volts(c),
            _ => f64::NAN,
        };
        let index = self.next;
        self.next += 1;
        self.counts.scans += 1;
        self.counts.incomplete_scans += u64::from(!complete);
        each(&Scan {
            index,
            time_s: index as f64 / self.rate,
            values: &self.values,
            pulse_v,
            complete,
        });
    }
}

#[derive(Debug, Clone)]
enum Source {
    Pcm {
        sync: Box<FrameSynchronizer>,
        codes: Vec<u16>,
        /// Sync summary figures already counted.
        lost_seen: u64,
    },
    Tagged {
        demux: Box<ScanDemux>,
        held: Option<u8>,
        missing_seen: u64,
    },
}

/// The live decoder. See the module documentation.
#[derive(Debug, Clone)]
pub struct ScanDecoder {
    source: Source,
    convert: Convert,
}

/// Words decoded per call of the demultiplexer (a stack buffer).
const WORDS_PER_BATCH: usize = 256;

impl ScanDecoder {
    /// A decoder of a PCM bit stream of `format`, synchronised with `settings`, through the
    /// map and rate of `spec` (its mask is ignored: frames carry every channel).
    ///
    /// # Errors
    /// A rate that is not positive, a format whose words are not 10 bits, bad sync settings,
    /// a map naming a channel the frames do not carry.
    pub fn pcm(
        spec: &ChannelsSpec,
        format: &FrameFormat,
        settings: SyncSettings,
    ) -> Result<Self, DaqError> {
        ChannelsSpec::check_format(format)?;
        let slots: Vec<u8> = (0..format.data_words())
            .map(|i| usize::from(PCM_FIRST_CHANNEL) + i)
            .filter(|&c| c <= usize::from(MAX_CHANNEL))
            .map(|c| c as u8)
            .collect();
        let mask = ChannelMask::from_channels(slots.iter().map(|&c| u32::from(c)))?;
        spec.map.check_enabled(&mask)?;
        let convert = Convert::new(spec, &slots)?;
        let sync = FrameSynchronizer::new(format.clone(), settings)?;
        Ok(ScanDecoder {
            source: Source::Pcm {
                sync: Box::new(sync),
                codes: vec![MISSING_CODE; slots.len()],
                lost_seen: 0,
            },
            convert,
        })
    }

    /// A decoder of 16-bit little-endian tagged words through `spec`: the channels of its
    /// mask, else of its map, are enabled.
    ///
    /// # Errors
    /// A rate that is not positive, an empty mask, a map naming a channel not enabled.
    pub fn tagged(spec: &ChannelsSpec) -> Result<Self, DaqError> {
        let mask = spec.mask.unwrap_or_else(|| spec.map.mask());
        let demux = ScanDemux::new(&mask)?;
        spec.map.check_enabled(&mask)?;
        let convert = Convert::new(spec, demux.channels())?;
        Ok(ScanDecoder {
            source: Source::Tagged {
                demux: Box::new(demux),
                held: None,
                missing_seen: 0,
            },
            convert,
        })
    }

    /// The mapped channels, in the order of [`Scan::values`].
    pub fn channels(&self) -> impl Iterator<Item = &Channel> + '_ {
        self.convert.mapped.iter().map(|(c, _)| c)
    }

    /// The counts so far.
    pub fn counts(&self) -> &StreamCounts {
        &self.convert.counts
    }

    /// The frame synchroniser's summary (PCM only): lost spans, locks, where.
    pub fn sync_summary(&self) -> Option<&SyncSummary> {
        match &self.source {
            Source::Pcm { sync, .. } => Some(sync.summary()),
            Source::Tagged { .. } => None,
        }
    }

    /// Feed the next bytes; `each` gets every scan they complete, in order.
    pub fn feed(&mut self, bytes: &[u8], each: &mut dyn FnMut(&Scan<'_>)) {
        self.convert.counts.bytes += bytes.len() as u64;
        match &mut self.source {
            Source::Pcm {
                sync,
                codes,
                lost_seen,
            } => {
                let mut sink = PcmSink {
                    convert: &mut self.convert,
                    codes,
                    each,
                };
                sync.feed(bytes, &mut sink);
                let s = sync.summary();
                let c = &mut self.convert.counts;
                c.lost_frames = s.lost_frames;
                c.frames = s.frames;
                c.lock_losses = s.lock_losses;
                c.locks = s.lock_count;
                c.rejected_candidates = s.rejected_candidates;
                // Lost frame periods became NaN scans: every word of them is missing.
                let new_lost = s.lost_frames - *lost_seen;
                *lost_seen = s.lost_frames;
                c.missing_words += new_lost * codes.len() as u64;
            }
            Source::Tagged { demux, held, .. } => {
                let mut words = [0u16; WORDS_PER_BATCH];
                let mut n = 0;
                let mut rest = bytes;
                if let (Some(lo), Some((&hi, tail))) = (*held, rest.split_first()) {
                    words[0] = u16::from_le_bytes([lo, hi]);
                    n = 1;
                    rest = tail;
                    *held = None;
                }
                let mut pairs = rest.chunks_exact(2);
                for p in pairs.by_ref() {
                    words[n] = u16::from_le_bytes([p[0], p[1]]);
                    n += 1;
                    if n == WORDS_PER_BATCH {
                        self.convert.tagged(demux, &words[..n], each);
                        n = 0;
                    }
                }
                if let [b] = pairs.remainder() {
                    *held = Some(*b);
                }
                self.convert.tagged(demux, &words[..n], each);
            }
        }
        self.sync_tagged_counts();
    }

    /// A break in the stream the caller knows of (a datagram lost): tagged words drop the
    /// byte held from the last chunk and deliver the scan begun (its missing words NaN); the
    /// PCM synchroniser needs nothing (it finds the frame grid again itself).
    pub fn discontinuity(&mut self, each: &mut dyn FnMut(&Scan<'_>)) {
        if let Source::Tagged { demux, held, .. } = &mut self.source {
            *held = None;
            let convert = &mut self.convert;
            let _ = demux.finish(|codes| {
                convert.scan(codes, false, each);
                Ok::<(), std::convert::Infallible>(())
            });
        }
        self.sync_tagged_counts();
    }

    /// Copy the demultiplexer's counts (tagged words).
    fn sync_tagged_counts(&mut self) {
        if let Source::Tagged {
            demux,
            missing_seen,
            ..
        } = &mut self.source
        {
            let d: &DemuxCounts = demux.counts();
            let c = &mut self.convert.counts;
            let missing: u64 = d.missing.iter().sum();
            c.missing_words += missing - *missing_seen;
            *missing_seen = missing;
            c.incomplete_scans = d.incomplete_scans;
            c.unexpected_words = d.unexpected;
        }
    }
}

impl Convert {
    /// Tagged words through the demultiplexer; the scans it completes to `each`.
    fn tagged(&mut self, demux: &mut ScanDemux, words: &[u16], each: &mut dyn FnMut(&Scan<'_>)) {
        let _ = demux.feed(words, |codes| {
            // A scan is complete when no slot kept the missing code (codes are 10 bits).
            let complete = !codes.contains(&MISSING_CODE);
            self.scan(codes, complete, each);
            Ok::<(), std::convert::Infallible>(())
        });
    }
}

/// Frames from the synchroniser to scans.
struct PcmSink<'a, 'b> {
    convert: &'a mut Convert,
    codes: &'a mut Vec<u16>,
    each: &'a mut (dyn FnMut(&Scan<'_>) + 'b),
}

impl FrameSink for PcmSink<'_, '_> {
    fn frame(&mut self, frame: &Frame<'_>) {
        while self.convert.next < frame.index {
            self.codes.fill(MISSING_CODE);
            self.convert.scan(self.codes, false, self.each);
        }
        let data = frame.data();
        for (s, code) in self.codes.iter_mut().enumerate() {
            *code = (data[s] & ((1 << VALUE_BITS) - 1)) as u16;
        }
        self.convert.scan(self.codes, true, self.each);
    }
}

//! The channels pipeline (docs/model.md §8.2–8.4): tagged words of the buffer card, or decoded
//! PCM frames, → a [`Record`] of the mapped channels in engineering units, streamed in blocks,
//! with a [`ChannelsReport`] of what the record held (scans, missing words, ramp verdict, rotor
//! and carriage speed, warnings). What `rotorstate daq channels` runs; no file I/O.
//!
//! Two passes over the recording, each in chunks of any size with O(channels) state:
//!
//! 1. a [`Survey`] ([`ChannelsSpec::survey`]) counts the words of each channel and finds what
//!    the checks estimate from the whole record: the ramp's step and span, the lowest and
//!    highest code of the 1/rev and carriage-position pulses (their thresholds);
//! 2. a [`ChannelsRun`] ([`ChannelsSpec::tagged`] or [`ChannelsSpec::frames`]) demultiplexes
//!    and hands each block of rows to a [`ChannelsSink`] as its scans complete — one revolution
//!    behind when there is a 1/rev channel, whose pulses give the azimuth (docs/model.md §7.2).
//!
//! The output columns are `time_s` (scan `k` at `k / rate`), `azimuth_rad` (when the map has a
//! usable `one-per-rev` channel) and one per mapped channel under [`Channel::column_name`]:
//! `b{k}_acc{i}_mps2`, `b{k}_pitch_rad` for a channel the map places on a blade (calibrated by
//! the map's gain and offset, V → m/s² or rad), `{name}_{unit}` otherwise. A scan that lacks a
//! word, and a PCM frame period whose frame was lost, get NaN in the missing columns — the
//! explicit marker, never a shift.

use std::convert::Infallible;

use super::azimuth_rows::AzimuthRows;
use super::channel_map::{Channel, ChannelMap, ChannelRole};
use super::error::DaqError;
use super::format::FrameFormat;
use super::signals::{
    CarriageTracker, PulseDetector, RampCheck, RampReport, RampStats, RampTracker,
    MAX_LISTED_JUMPS, POSITION_PULSE_SPACING,
};
use super::sync::{Frame, FrameSink, FrameSynchronizer, SyncSettings, SyncSummary};
use super::tagged::{
    channel_of, code_of, code_to_volts, ChannelMask, DemuxCounts, ScanDemux, MAX_CHANNEL,
    MISSING_CODE, VALUE_BITS,
};
use crate::record::{Column, Record, Series};

/// Channel identifier of data word 0 of a PCM frame (docs/model.md §8.2: data word `i` is PCM
/// channel `i + 1`).
pub const PCM_FIRST_CHANNEL: u8 = 1;

/// Rows per block handed to a [`ChannelsSink`] (the last block may be shorter).
pub const BLOCK_ROWS: usize = 4096;

/// What to extract from a recording: the channel map, the sample rate, the enabled channels
/// and the ramp check's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelsSpec {
    /// Which channel is what, and its calibration (docs/model.md §8.3).
    pub map: ChannelMap,
    /// Sample rate of each channel, Hz (a tagged-word file: the frame rate over the buffer
    /// card's frame-clock divide; PCM frames: the frame rate).
    pub rate: f64,
    /// Tagged words: the channels the buffer card passed (`None`: every channel the survey
    /// found). PCM frames carry every channel and ignore it.
    pub mask: Option<ChannelMask>,
    /// Ramp check settings (default: estimated from the record).
    pub ramp: RampCheck,
}

/// A channel of the recording with its word count, for the summary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChannelCount {
    /// Channel identifier.
    pub id: u8,
    /// Words found in the recording.
    pub words: u64,
    /// Whether the channel is enabled (part of every scan).
    pub enabled: bool,
}

/// Mean carriage speed from the 10 ft position pulses (docs/model.md §8.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CarriageSummary {
    /// Mean speed over the stretches between pulses, m/s.
    pub speed: f64,
    /// Stretches averaged.
    pub intervals: usize,
}

/// A doubt about a recording that still gives a result.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ChannelsWarning {
    /// Under 99 % (and at least half) of the tagged words form complete scans: the census.
    FewCompleteScans(String),
    /// No 1/rev pulse for this many scans: the azimuth was extrapolated from the last
    /// revolution there (NaN before two pulses).
    PulseOverdue {
        /// Scans waiting for the pulse.
        scans: usize,
    },
    /// Fewer than two 1/rev pulses: `azimuth_rad` is NaN.
    FewPulses {
        /// Pulses found.
        pulses: u64,
    },
}

impl std::fmt::Display for ChannelsWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ChannelsWarning::FewCompleteScans(census) => f.write_str(census),
            ChannelsWarning::PulseOverdue { scans } => write!(
                f,
                "no 1/rev pulse for {scans} scans: azimuth extrapolated from the last revolution there (NaN before two pulses)"
            ),
            ChannelsWarning::FewPulses { pulses } => write!(
                f,
                "{pulses} 1/rev pulse(s) found: azimuth_rad is NaN (two are needed for a revolution)"
            ),
        }
    }
}

/// What a recording held, returned with the last block.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelsReport {
    /// Words surveyed (tagged words, or data words of the delivered frames).
    pub words: u64,
    /// Every channel with at least one word, ascending.
    pub channels: Vec<ChannelCount>,
    /// The enabled channels.
    pub enabled: ChannelMask,
    /// Scans (rows), incomplete scans, missing words per enabled channel, words of channels
    /// not enabled. PCM: a lost frame period is an incomplete scan missing every word.
    pub counts: DemuxCounts,
    /// PCM frames delivered (`None` for tagged words).
    pub frames: Option<u64>,
    /// The ramp's verdict on lost telemetry, when the map has a ramp channel.
    pub ramp: Option<RampReport>,
    /// Where the output holds rows of NaN for telemetry the ramp says was lost and no row
    /// accounts for (tagged words: the card drops whole scans), so that later rows keep their
    /// true time; the first [`MAX_LISTED_JUMPS`].
    pub gaps: Vec<TelemetryGap>,
    /// Losses that rows of NaN stand for, in all (the first [`MAX_LISTED_JUMPS`] are in
    /// `gaps`).
    pub gap_count: u64,
    /// Rows of NaN inserted for lost telemetry, in all.
    pub gap_rows: u64,
    /// 1/rev pulses found, when the map has a usable `one-per-rev` channel.
    pub pulses: Option<u64>,
    /// Mean rotor speed from the 1/rev pulses, Hz (two pulses or more).
    pub rotor_speed_hz: Option<f64>,
    /// Carriage speed from the position pulses, when found.
    pub carriage: Option<CarriageSummary>,
    /// The mapped channels, in map order (one output column each).
    pub mapped: Vec<Channel>,
    /// The output column names, in order.
    pub columns: Vec<String>,
    /// The doubts, in the order they arose.
    pub warnings: Vec<ChannelsWarning>,
}

/// Telemetry lost inside a record: rows of NaN stand for it in the output (docs/model.md
/// §8.4). Serialised as `{"time_s", "rows"}`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TelemetryGap {
    /// Time of the first lost row, s.
    pub time_s: f64,
    /// Rows lost.
    pub rows: u64,
}

/// The telemetry a record lost and where, as an output's metadata records it
/// (`rotorstate.daq.lost_telemetry`, docs/model.md §8.4): the losses the ramp revealed that
/// rows of NaN stand for — `gap_count` in all, `gap_rows` rows of NaN, the first
/// [`MAX_LISTED_JUMPS`] located in `gaps` (`gaps_listed` of them) —, and the words missing
/// from their scans (`missing_words`, NaN in their channel; of a PCM file, every word of a
/// lost frame period).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LostTelemetry {
    /// Losses that rows of NaN stand for.
    pub gap_count: u64,
    /// Rows of NaN inserted for them.
    pub gap_rows: u64,
    /// Losses located in `gaps`.
    pub gaps_listed: usize,
    /// The first [`MAX_LISTED_JUMPS`] losses: time of the first lost row (s) and rows.
    pub gaps: Vec<TelemetryGap>,
    /// Words missing from their scans, every enabled channel together.
    pub missing_words: u64,
}

impl ChannelsReport {
    /// The lost telemetry of the record, counted and located.
    pub fn lost_telemetry(&self) -> LostTelemetry {
        LostTelemetry {
            gap_count: self.gap_count,
            gap_rows: self.gap_rows,
            gaps_listed: self.gaps.len(),
            gaps: self.gaps.clone(),
            missing_words: self.counts.missing.iter().sum(),
        }
    }
}

/// Where a [`ChannelsRun`] puts its rows.
pub trait ChannelsSink {
    /// What the sink can fail with (a file writer's error).
    type Error;
    /// A block of up to [`BLOCK_ROWS`] rows, the columns of [`ChannelsRun::header`].
    fn block(&mut self, block: Record) -> Result<(), Self::Error>;
    /// A doubt, as soon as it arises (also listed in the report).
    fn warning(&mut self, warning: &ChannelsWarning) {
        let _ = warning;
    }
}

/// Why a run stopped: the recording ([`DaqError`]) or the sink.
#[derive(Debug, Clone, PartialEq)]
pub enum ChannelsError<E> {
    /// The recording cannot give a result.
    Data(DaqError),
    /// The sink failed.
    Sink(E),
}

impl<E: std::fmt::Display> std::fmt::Display for ChannelsError<E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ChannelsError::Data(e) => e.fmt(f),
            ChannelsError::Sink(e) => e.fmt(f),
        }
    }
}

impl<E: std::fmt::Debug + std::fmt::Display> std::error::Error for ChannelsError<E> {}

/// First pass: words per channel, lowest and highest code of each channel, ramp statistics.
#[derive(Debug, Clone)]
pub struct Survey {
    counts: [u64; 64],
    lo: [u16; 64],
    hi: [u16; 64],
    ramp: RampStats,
    ramp_id: Option<u8>,
    words: u64,
}

impl Survey {
    fn push(&mut self, c: u8, v: u16) {
        let i = usize::from(c);
        self.counts[i] += 1;
        self.lo[i] = self.lo[i].min(v);
        self.hi[i] = self.hi[i].max(v);
        if Some(c) == self.ramp_id {
            self.ramp.push(v);
        }
        self.words += 1;
    }

    /// Take the next tagged words.
    pub fn push_words(&mut self, words: &[u16]) {
        for &w in words {
            self.push(channel_of(w), code_of(w));
        }
    }

    /// Take the data words of the next PCM frame (word `i` is channel
    /// [`PCM_FIRST_CHANNEL`]` + i`; words of channels above 63 are ignored; codes are the low
    /// 10 bits).
    pub fn push_frame(&mut self, data: &[u32]) {
        for (i, &w) in data.iter().enumerate() {
            let c = usize::from(PCM_FIRST_CHANNEL) + i;
            if c <= usize::from(MAX_CHANNEL) {
                self.push(c as u8, (w & ((1 << VALUE_BITS) - 1)) as u16);
            }
        }
    }

    /// Words surveyed.
    pub fn words(&self) -> u64 {
        self.words
    }

    /// Words of each channel.
    pub fn counts(&self) -> &[u64; 64] {
        &self.counts
    }

    /// The channels with at least one word.
    pub fn found(&self) -> ChannelMask {
        ChannelMask::from_bits((0..64).fold(0u64, |m, c| m | (u64::from(self.counts[c] > 0) << c)))
    }
}

impl FrameSink for Survey {
    fn frame(&mut self, frame: &Frame<'_>) {
        self.push_frame(frame.data());
    }
}

impl ChannelsSpec {
    /// A spec for `map` at `rate` Hz, every channel found enabled, ramp settings estimated.
    pub fn new(map: ChannelMap, rate: f64) -> Self {
        ChannelsSpec {
            map,
            rate,
            mask: None,
            ramp: RampCheck::default(),
        }
    }

    /// An empty first pass for this spec.
    pub fn survey(&self) -> Survey {
        Survey {
            counts: [0; 64],
            lo: [u16::MAX; 64],
            hi: [0; 64],
            ramp: RampStats::default(),
            ramp_id: self.map.with_role(ChannelRole::Ramp).map(|c| c.id),
            words: 0,
        }
    }

    /// The channels a tagged-word run enables: the spec's mask, else every channel found.
    pub fn mask_for(&self, survey: &Survey) -> ChannelMask {
        self.mask.unwrap_or_else(|| survey.found())
    }

    /// Check the sample rate before any pass: > 0 Hz and finite (both passes check it again).
    ///
    /// # Errors
    /// [`ConfigError::Field`](crate::config::ConfigError::Field) `rate`.
    pub fn check_rate(&self) -> Result<(), crate::config::ConfigError> {
        if self.rate > 0.0 && self.rate.is_finite() {
            return Ok(());
        }
        Err(crate::config::field(
            "rate",
            self.rate,
            "must be > 0 Hz (the sample rate of each channel)",
        ))
    }

    /// Check, before any pass, that frames of `format` can go through the pipeline: words of
    /// 10 bits, the channels' codes (docs/model.md §8.2).
    ///
    /// # Errors
    /// [`ConfigError::Field`](crate::config::ConfigError::Field) `word_bits`.
    pub fn check_format(format: &FrameFormat) -> Result<(), crate::config::ConfigError> {
        if format.word_bits() == VALUE_BITS {
            return Ok(());
        }
        Err(crate::config::field(
            "word_bits",
            format.word_bits(),
            "must be 10 for channels: codes are 10-bit offset binary over −5..+5 V",
        ))
    }

    /// The second pass over tagged words, after `survey` saw them all.
    ///
    /// # Errors
    /// A rate that is not positive, a survey without words, and a map naming a channel the
    /// mask does not enable.
    pub fn tagged(&self, survey: &Survey) -> Result<ChannelsRun, DaqError> {
        self.check_rate()?;
        if survey.words == 0 {
            return Err(DaqError::Signal {
                signal: "tagged words".into(),
                reason: "none found".into(),
            });
        }
        let mask = self.mask_for(survey);
        let demux = ScanDemux::new(&mask)?;
        self.map.check_enabled(&mask)?;
        let scans = Scans::new(self, survey, demux.channels())?;
        Ok(ChannelsRun::new(
            Source::Tagged(Box::new(demux)),
            mask,
            survey,
            scans,
        ))
    }

    /// The second pass over decoded PCM frames of `format`, after `survey` saw them all.
    ///
    /// # Errors
    /// A rate that is not positive, a format whose words are not 10 bits, and a map naming a
    /// channel the frames do not carry.
    pub fn frames(&self, survey: &Survey, format: &FrameFormat) -> Result<ChannelsRun, DaqError> {
        self.check_rate()?;
        Self::check_format(format)?;
        let channels: Vec<u8> = (0..format.data_words())
            .map(|i| usize::from(PCM_FIRST_CHANNEL) + i)
            .filter(|&c| c <= usize::from(MAX_CHANNEL))
            .map(|c| c as u8)
            .collect();
        let mask = ChannelMask::from_channels(channels.iter().map(|&c| u32::from(c)))?;
        self.map.check_enabled(&mask)?;
        let scans = Scans::new(self, survey, &channels)?;
        let source = Source::Frames {
            next: 0,
            scan: vec![MISSING_CODE; channels.len()],
            counts: DemuxCounts {
                missing: vec![0; channels.len()],
                ..DemuxCounts::default()
            },
            delivered: 0,
        };
        Ok(ChannelsRun::new(source, mask, survey, scans))
    }
}

/// Where the scans come from.
#[derive(Debug, Clone)]
enum Source {
    Tagged(Box<ScanDemux>),
    Frames {
        /// Index of the next frame period.
        next: u64,
        scan: Vec<u16>,
        counts: DemuxCounts,
        delivered: u64,
    },
}

/// The per-scan work: housekeeping signals, the row of engineering values, the azimuth.
#[derive(Debug, Clone)]
struct Scans {
    fs: f64,
    mapped: Vec<(Channel, usize)>,
    ramp: Option<RampTracker>,
    ramp_error: Option<DaqError>,
    ramp_slot: Option<usize>,
    pulse: Option<PulseDetector>,
    pulse_slot: Option<usize>,
    carriage: Option<CarriageTracker>,
    carriage_slot: Option<usize>,
    carriage_sum: f64,
    carriage_n: usize,
    azimuth: Option<AzimuthRows>,
    columns: Vec<(String, String)>,
    row: Vec<f64>,
    k: u64,
    ready: Vec<f64>,
    warnings: Vec<ChannelsWarning>,
    told: usize,
    /// Row of the last ramp sample.
    last_ramp_row: Option<u64>,
    /// Where rows of NaN stand for lost telemetry (the first [`MAX_LISTED_JUMPS`]).
    gaps: Vec<TelemetryGap>,
    /// Losses that rows of NaN stand for, in all.
    gap_count: u64,
    /// Rows of NaN inserted in all.
    gap_rows: u64,
}

impl Scans {
    /// `channels`: the channel of each slot of a scan.
    fn new(spec: &ChannelsSpec, survey: &Survey, channels: &[u8]) -> Result<Scans, DaqError> {
        let map = &spec.map;
        let fs = spec.rate;
        let slot = |id: u8| channels.iter().position(|&c| c == id);
        let role = |r: ChannelRole| map.with_role(r).map(|c| c.id);
        let mapped: Vec<(Channel, usize)> = map
            .channels()
            .iter()
            .map(|c| slot(c.id).map(|s| (c.clone(), s)))
            .collect::<Option<_>>()
            .ok_or_else(|| DaqError::Signal {
                signal: "channel map".into(),
                reason: "names a channel the record does not carry".into(),
            })?;
        let ramp_slot = role(ChannelRole::Ramp).and_then(slot);
        // What the ramp's survey estimated is judged only after the validity census: on data
        // that is no tagged-word recording at all, "the ramp does not rise" would blame the ramp.
        let (ramp, ramp_error) = match ramp_slot.map(|_| survey.ramp.tracker(spec.ramp)) {
            Some(Ok(t)) => (Some(t), None),
            Some(Err(e)) => (None, Some(e)),
            None => (None, None),
        };
        let (lo, hi) = (
            |c: u8| survey.lo[usize::from(c)],
            |c: u8| survey.hi[usize::from(c)],
        );
        let pulse_id = role(ChannelRole::OnePerRev).filter(|&c| hi(c) > lo(c));
        let pulse = pulse_id
            .map(|c| PulseDetector::new(0.5 * (code_to_volts(lo(c)) + code_to_volts(hi(c))), fs));
        let carriage_id = role(ChannelRole::CarriagePosition);
        let carriage = carriage_id
            .and_then(|c| CarriageTracker::new(lo(c), hi(c), fs, POSITION_PULSE_SPACING).ok());
        let mut columns = vec![(Column::Time.name(), Column::Time.unit().to_string())];
        if pulse.is_some() {
            columns.push((Column::Azimuth.name(), Column::Azimuth.unit().to_string()));
        }
        columns.extend(
            mapped
                .iter()
                .map(|(c, _)| (c.column_name(), c.unit.clone())),
        );
        let width = columns.len();
        Ok(Scans {
            fs,
            mapped,
            ramp,
            ramp_error,
            ramp_slot,
            pulse_slot: pulse_id.and_then(slot),
            azimuth: pulse.map(|_| AzimuthRows::new(fs, width)),
            pulse,
            carriage,
            carriage_slot: carriage_id.and_then(slot),
            carriage_sum: 0.0,
            carriage_n: 0,
            columns,
            row: vec![f64::NAN; width],
            k: 0,
            ready: Vec::new(),
            warnings: Vec::new(),
            told: 0,
            last_ramp_row: None,
            gaps: Vec::new(),
            gap_count: 0,
            gap_rows: 0,
        })
    }

    /// One scan: a code per slot, [`MISSING_CODE`] where the word is missing. A jump of the
    /// ramp that rows already account for (incomplete scans, lost PCM frame periods) adds
    /// nothing; the samples it says were lost beyond them become rows of NaN first, so every
    /// later row keeps its true time (docs/model.md §8.4).
    fn scan(&mut self, scan: &[u16]) {
        let present = |s: Option<usize>| s.map(|s| scan[s]).filter(|&c| c != MISSING_CODE);
        if let (Some(r), Some(c)) = (&mut self.ramp, present(self.ramp_slot)) {
            let lost = r.push(c).map_or(0, |j| j.lost_samples);
            let rows_between = self.last_ramp_row.map_or(0, |r| self.k - r - 1);
            let unseen = lost.saturating_sub(rows_between);
            if unseen > 0 {
                self.lost_rows(unseen);
            }
            self.last_ramp_row = Some(self.k);
        }
        let k = self.k;
        if let (Some(t), Some(c)) = (&mut self.carriage, present(self.carriage_slot)) {
            if let Some(s) = t.push(k, c) {
                self.carriage_sum += s.speed;
                self.carriage_n += 1;
            }
        }
        let pulse_at = match (&mut self.pulse, present(self.pulse_slot)) {
            (Some(p), Some(c)) => p.push(k, code_to_volts(c)),
            _ => None,
        };
        let offset = 1 + usize::from(self.azimuth.is_some());
        self.row[0] = k as f64 / self.fs;
        for (i, (c, s)) in self.mapped.iter().enumerate() {
            self.row[offset + i] = c.from_code(scan[*s]);
        }
        self.finish_row(pulse_at);
    }

    /// `n` rows of telemetry the ramp says were lost: their times, NaN in every channel.
    fn lost_rows(&mut self, n: u64) {
        if self.gaps.len() < MAX_LISTED_JUMPS {
            let time_s = self.k as f64 / self.fs;
            self.gaps.push(TelemetryGap { time_s, rows: n });
        }
        self.gap_count += 1;
        self.gap_rows += n;
        let offset = 1 + usize::from(self.azimuth.is_some());
        for _ in 0..n {
            self.row[0] = self.k as f64 / self.fs;
            self.row[offset..].fill(f64::NAN);
            self.finish_row(None);
        }
    }

    /// The row in `self.row` is complete: count it and pass it on (through the azimuth, when
    /// there is one), with the time of a 1/rev pulse found in it.
    fn finish_row(&mut self, pulse_at: Option<f64>) {
        self.k += 1;
        match &mut self.azimuth {
            Some(az) => {
                if let Some(t) = pulse_at {
                    az.pulse(t, &mut self.ready);
                }
                if let Some(scans) = az.row(&self.row, &mut self.ready) {
                    self.warnings.push(ChannelsWarning::PulseOverdue { scans });
                }
            }
            None => self.ready.extend_from_slice(&self.row),
        }
    }

    /// Pass the warnings not yet told to the sink.
    fn tell<S: ChannelsSink>(&mut self, sink: &mut S) {
        for w in &self.warnings[self.told..] {
            sink.warning(w);
        }
        self.told = self.warnings.len();
    }

    /// Hand the ready rows to the sink in blocks of [`BLOCK_ROWS`] (the rest too when `all`).
    fn emit<S: ChannelsSink>(&mut self, sink: &mut S, all: bool) -> Result<(), S::Error> {
        self.tell(sink);
        let width = self.columns.len();
        let rows = self.ready.len() / width;
        let whole = if all { rows } else { rows - rows % BLOCK_ROWS };
        let mut start = 0;
        while start < whole {
            let n = BLOCK_ROWS.min(whole - start);
            let values = &self.ready[start * width..(start + n) * width];
            let series = self
                .columns
                .iter()
                .enumerate()
                .map(|(j, (name, unit))| Series {
                    name: name.clone(),
                    unit: unit.clone(),
                    values: values.iter().skip(j).step_by(width).copied().collect(),
                })
                .collect();
            sink.block(Record::new(series).expect("columns of one block agree"))?;
            start += n;
        }
        self.ready.drain(..whole * width);
        Ok(())
    }
}

/// The second pass of the channels pipeline: feed it the recording again (tagged words or
/// decoded frames, in chunks of any size), then [`ChannelsRun::finish`].
#[derive(Debug, Clone)]
pub struct ChannelsRun {
    source: Source,
    enabled: ChannelMask,
    channels: Vec<ChannelCount>,
    words: u64,
    scans: Scans,
}

impl ChannelsRun {
    fn new(source: Source, enabled: ChannelMask, survey: &Survey, scans: Scans) -> Self {
        let channels = (0..64u8)
            .filter(|&c| survey.counts[usize::from(c)] > 0)
            .map(|c| ChannelCount {
                id: c,
                words: survey.counts[usize::from(c)],
                enabled: enabled.contains(c),
            })
            .collect();
        ChannelsRun {
            source,
            enabled,
            channels,
            words: survey.words,
            scans,
        }
    }

    /// The output's columns (no rows), with their units.
    pub fn header(&self) -> Record {
        let series = self
            .scans
            .columns
            .iter()
            .map(|(name, unit)| Series {
                name: name.clone(),
                unit: unit.clone(),
                values: Vec::new(),
            })
            .collect();
        Record::new(series).expect("column names are unique: the map checks them")
    }

    /// The enabled channels.
    pub fn enabled(&self) -> ChannelMask {
        self.enabled
    }

    /// Take the next tagged words; complete blocks go to `sink`.
    ///
    /// # Panics
    /// On a run made by [`ChannelsSpec::frames`].
    #[track_caller]
    pub fn feed_words<S: ChannelsSink>(
        &mut self,
        words: &[u16],
        sink: &mut S,
    ) -> Result<(), S::Error> {
        let Source::Tagged(demux) = &mut self.source else {
            panic!("feed_words on a run of PCM frames");
        };
        let scans = &mut self.scans;
        let _ = demux.feed(words, |scan| {
            scans.scan(scan);
            Ok::<(), Infallible>(())
        });
        scans.emit(sink, false)
    }

    /// Take the next decoded frame; frame periods lost before it become rows of NaN; complete
    /// blocks go to `sink`.
    ///
    /// # Panics
    /// On a run made by [`ChannelsSpec::tagged`].
    #[track_caller]
    pub fn feed_frame<S: ChannelsSink>(
        &mut self,
        frame: &Frame<'_>,
        sink: &mut S,
    ) -> Result<(), S::Error> {
        let Source::Frames {
            next,
            scan,
            counts,
            delivered,
        } = &mut self.source
        else {
            panic!("feed_frame on a run of tagged words");
        };
        let width = self.scans.columns.len();
        while *next < frame.index {
            scan.fill(MISSING_CODE);
            self.scans.scan(scan);
            counts.scans += 1;
            counts.incomplete_scans += 1;
            counts.missing.iter_mut().for_each(|m| *m += 1);
            *next += 1;
            if self.scans.ready.len() >= BLOCK_ROWS * width {
                self.scans.emit(sink, false)?;
            }
        }
        let data = frame.data();
        for (s, code) in scan.iter_mut().enumerate() {
            *code = (data[s] & ((1 << VALUE_BITS) - 1)) as u16;
        }
        self.scans.scan(scan);
        counts.scans += 1;
        counts.words += scan.len() as u64;
        *delivered += 1;
        *next = frame.index + 1;
        self.scans.emit(sink, false)
    }

    /// The end of the recording: the checks, the last rows, the report.
    ///
    /// # Errors
    /// [`ChannelsError::Data`]: tagged words mostly not complete scans
    /// ([`DaqError::NotScans`]), a ramp that cannot be checked, a ramp that never resets
    /// ([`DaqError::RampCycle`]); [`ChannelsError::Sink`] as the sink fails. Warnings raised
    /// before an error are told to the sink first.
    pub fn finish<S: ChannelsSink>(
        self,
        sink: &mut S,
    ) -> Result<ChannelsReport, ChannelsError<S::Error>> {
        let ChannelsRun {
            source,
            enabled,
            channels,
            words,
            mut scans,
        } = self;
        let (counts, frames) = match source {
            Source::Tagged(mut demux) => {
                let _ = demux.finish(|scan| {
                    scans.scan(scan);
                    Ok::<(), Infallible>(())
                });
                let counts = demux.counts().clone();
                match census(&counts, demux.channels().len(), &enabled) {
                    Err(e) => return Err(fail(&mut scans, sink, e)),
                    Ok(Some(w)) => scans.warnings.push(w),
                    Ok(None) => {}
                }
                (counts, None)
            }
            Source::Frames {
                counts, delivered, ..
            } => (counts, Some(delivered)),
        };
        if let Some(e) = scans.ramp_error.take() {
            return Err(fail(&mut scans, sink, e));
        }
        let ramp = scans.ramp.take().map(RampTracker::finish);
        if ramp.as_ref().is_some_and(|r| r.resets == 0) {
            let e = DaqError::RampCycle {
                scans: counts.scans,
            };
            return Err(fail(&mut scans, sink, e));
        }
        let (pulses, rotor_speed_hz) = match scans.azimuth.take() {
            Some(az) => {
                let (pulses, speed) = az.finish(&mut scans.ready);
                if pulses < 2 {
                    scans.warnings.push(ChannelsWarning::FewPulses { pulses });
                }
                (Some(pulses), speed)
            }
            None => (None, None),
        };
        scans.emit(sink, true).map_err(ChannelsError::Sink)?;
        Ok(ChannelsReport {
            words,
            channels,
            enabled,
            counts,
            frames,
            ramp,
            gaps: scans.gaps,
            gap_count: scans.gap_count,
            gap_rows: scans.gap_rows,
            pulses,
            rotor_speed_hz,
            carriage: (scans.carriage_n > 0).then(|| CarriageSummary {
                speed: scans.carriage_sum / scans.carriage_n as f64,
                intervals: scans.carriage_n,
            }),
            mapped: scans.mapped.into_iter().map(|(c, _)| c).collect(),
            columns: scans.columns.into_iter().map(|(n, _)| n).collect(),
            warnings: scans.warnings,
        })
    }
}

/// Tell the sink the warnings so far, then stop with `e`.
fn fail<S: ChannelsSink>(scans: &mut Scans, sink: &mut S, e: DaqError) -> ChannelsError<S::Error> {
    scans.tell(sink);
    ChannelsError::Data(e)
}

/// The validity census of tagged words: refuse a record in which most words do not form
/// complete scans of the enabled channels (random bytes, the wrong mask, or a recording mostly
/// lost — below half, nothing derived from it would mean anything); below 99 %, a warning.
fn census(
    counts: &DemuxCounts,
    channels: usize,
    mask: &ChannelMask,
) -> Result<Option<ChannelsWarning>, DaqError> {
    let words = counts.words;
    let valid = (counts.scans - counts.incomplete_scans) * channels as u64;
    let share = 100.0 * valid as f64 / words.max(1) as f64;
    let doubt = format!(
        "only {share:.1} % of the {words} words form complete scans of the channels {mask} ({} of {} scans incomplete, {} words of other channels)",
        counts.incomplete_scans, counts.scans, counts.unexpected
    );
    if 2 * valid < words {
        return Err(DaqError::NotScans { census: doubt });
    }
    Ok((100 * valid < 99 * words).then_some(ChannelsWarning::FewCompleteScans(doubt)))
}

/// A [`FrameSink`] feeding decoded frames to a run (for a synchroniser's `feed`); the first
/// error of the sink stops the feeding and is returned by [`FrameFeed::check`].
pub struct FrameFeed<'a, S: ChannelsSink> {
    run: &'a mut ChannelsRun,
    sink: &'a mut S,
    error: Option<S::Error>,
}

impl<'a, S: ChannelsSink> FrameFeed<'a, S> {
    /// Feed `run`, its blocks to `sink`.
    pub fn new(run: &'a mut ChannelsRun, sink: &'a mut S) -> Self {
        FrameFeed {
            run,
            sink,
            error: None,
        }
    }

    /// The sink's first error since the last check.
    pub fn check(&mut self) -> Result<(), S::Error> {
        self.error.take().map_or(Ok(()), Err)
    }
}

impl<S: ChannelsSink> FrameSink for FrameFeed<'_, S> {
    fn frame(&mut self, frame: &Frame<'_>) {
        if self.error.is_none() {
            if let Err(e) = self.run.feed_frame(frame, self.sink) {
                self.error = Some(e);
            }
        }
    }
}

/// A sink gathering every block into one [`Record`].
#[derive(Debug, Clone, Default)]
pub struct RecordCollector {
    series: Vec<Series>,
}

impl RecordCollector {
    /// A collector for the columns of `run`.
    pub fn for_run(run: &ChannelsRun) -> Self {
        RecordCollector {
            series: run.header().series().to_vec(),
        }
    }

    /// The gathered record.
    pub fn into_record(self) -> Record {
        Record::new(self.series).expect("blocks of one run agree")
    }
}

impl ChannelsSink for RecordCollector {
    type Error = Infallible;
    fn block(&mut self, block: Record) -> Result<(), Infallible> {
        for (s, b) in self.series.iter_mut().zip(block.series()) {
            s.values.extend_from_slice(&b.values);
        }
        Ok(())
    }
}

fn data_only(e: ChannelsError<Infallible>) -> DaqError {
    match e {
        ChannelsError::Data(e) => e,
        ChannelsError::Sink(never) => match never {},
    }
}

/// The channels of a tagged-word recording held in memory: both passes, one Record.
///
/// # Errors
/// As [`ChannelsSpec::tagged`] and [`ChannelsRun::finish`].
pub fn channels_of_words(
    spec: &ChannelsSpec,
    words: &[u16],
) -> Result<(Record, ChannelsReport), DaqError> {
    let mut survey = spec.survey();
    survey.push_words(words);
    let mut run = spec.tagged(&survey)?;
    let mut sink = RecordCollector::for_run(&run);
    let Ok(()) = run.feed_words(words, &mut sink);
    let report = run.finish(&mut sink).map_err(data_only)?;
    Ok((sink.into_record(), report))
}

/// The channels of a PCM bit stream held in memory: decoded by the frame synchroniser (twice,
/// one pass each), one Record; with the synchroniser's summary (lost frames and where).
///
/// # Errors
/// A bad format or settings, a stream holding no frame, and as [`ChannelsSpec::frames`] and
/// [`ChannelsRun::finish`].
pub fn channels_of_pcm(
    spec: &ChannelsSpec,
    format: &FrameFormat,
    settings: SyncSettings,
    bytes: &[u8],
) -> Result<(Record, ChannelsReport, SyncSummary), DaqError> {
    let mut survey = spec.survey();
    let mut sync = FrameSynchronizer::new(format.clone(), settings)?;
    sync.feed(bytes, &mut survey);
    let summary = sync.finish();
    if summary.frames == 0 {
        return Err(DaqError::Signal {
            signal: "PCM stream".into(),
            reason: format!("no frames found in {} bytes", bytes.len()),
        });
    }
    let mut run = spec.frames(&survey, format)?;
    let mut sink = RecordCollector::for_run(&run);
    let mut sync = FrameSynchronizer::new(format.clone(), settings)?;
    let mut feed = FrameFeed::new(&mut run, &mut sink);
    sync.feed(bytes, &mut feed);
    let Ok(()) = feed.check();
    let report = run.finish(&mut sink).map_err(data_only)?;
    Ok((sink.into_record(), report, summary))
}

//! `rotorstate daq decode | channels` and `rotorstate calibrate balance`: the lab data path
//! (docs/model.md §8).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::Subcommand;
use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressStyle};
use rotorstate::daq::{
    calibrate, channel_of, code_of, code_to_volts, CarriageTracker, ChannelMap, ChannelMask,
    ChannelRole, DemuxCounts, Frame, FrameFormat, FrameFormatConfig, FrameSink, LoadCase,
    PulseDetector, RampCheck, RampReport, RampStats, ScanDemux, SyncSettings, SyncSummary,
    BALANCE_COMPONENTS, MISSING_CODE, POSITION_PULSE_SPACING,
};
use rotorstate_io::frames_parquet::FrameParquetWriter;
use rotorstate_io::record::{ColumnType, RecordWriter, Schema};
use rotorstate_io::telemetry::{decode_pcm_file_with, for_each_tagged_chunk, open_regular};
use serde_json::json;

use crate::common::{print_json, write_text};

/// Arguments of `rotorstate daq`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    action: Action,
}

#[derive(Subcommand, Debug)]
enum Action {
    /// Decode a raw PCM bit stream into frames: lost frames counted and located, words in volts.
    Decode(DecodeArgs),
    /// Extract the channels of a buffer-card tagged-word file, with engineering units from a
    /// channel map, lost-data check from the ramp, rotor speed from the 1/rev pulse.
    Channels(ChannelsArgs),
}

#[derive(clap::Args, Debug)]
struct DecodeArgs {
    /// The raw PCM file (a bit stream, most significant bit of each byte first).
    raw: PathBuf,
    /// Frame format: `prdl` (46 words of 10 bits: 2 sync + 44 data) or a TOML file with
    /// `word_bits`, `words_per_frame`, `sync = [...]`, `bit_order`.
    #[arg(long, default_value = "prdl")]
    format: String,
    /// Sync words allowed to differ from the pattern by this many bits.
    #[arg(long, default_value_t = 1)]
    max_sync_errors: u32,
    /// Consecutive good syncs needed to lock.
    #[arg(long, default_value_t = 2)]
    check: u32,
    /// Missed syncs tolerated in lock before searching again.
    #[arg(long, default_value_t = 2)]
    flywheel: u32,
    /// Frame rate, frames/s (the PRDL commutator runs up to 1000).
    #[arg(long, default_value_t = 1000.0)]
    frame_rate: f64,
    /// Output (.parquet or .csv): `time_s`, `frame`, and `ch{i}_v` per data word i (from 1), in V
    /// (10-bit codes over −5..+5 V; Parquet: the codes stored as dictionary indices of volts).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args, Debug)]
struct ChannelsArgs {
    /// The tagged-word file (16-bit little-endian words, channel id in the top 6 bits).
    file: PathBuf,
    /// Channels the buffer card passed, e.g. 2,3,7-17 (default: every channel found).
    #[arg(long)]
    mask: Option<String>,
    /// Channel map: `prdl` or a TOML file (`[[channel]] id, name, unit, gain/offset or polynomial, role`).
    #[arg(long, default_value = "prdl")]
    map: String,
    /// Sample rate of each channel, Hz (the frame rate over the frame-clock divide).
    #[arg(long, default_value_t = 1000.0)]
    rate: f64,
    /// Output (.parquet or .csv): `time_s`, `azimuth_rad` (from the 1/rev channel), and one
    /// column per mapped channel `{name}_{unit}`.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
}

/// Run `rotorstate daq`.
pub fn run(args: Args) -> Result<()> {
    match args.action {
        Action::Decode(a) => decode(a),
        Action::Channels(a) => channels(a),
    }
}

fn frame_format(spec: &str) -> Result<FrameFormat> {
    if spec == "prdl" {
        return Ok(FrameFormat::prdl());
    }
    let text = rotorstate_io::input::read_input_text(
        Path::new(spec),
        rotorstate_io::input::TEXT_LIMIT,
        "a frame format",
    )
    .with_context(|| format!("--format {spec}: not `prdl`, so a frame-format file"))?;
    let config: FrameFormatConfig = toml::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{spec}: {}", e.to_string().trim_end()))?;
    config.check().with_context(|| spec.to_string())
}

/// Frames decoded into rows of the output table (`time_s`, `frame`, the data words in volts),
/// gathered per chunk of the raw file (1 MiB: about 18 000 PRDL frames, 6.7 MB of rows) and
/// then handed to the writer: the CSV output (and a Parquet output of words wider than
/// `FrameParquetWriter` stores as codes).
struct RowSink {
    rows: Vec<f64>,
    frame_rate: f64,
    writer: RecordWriter,
}

impl FrameSink for RowSink {
    fn frame(&mut self, frame: &Frame<'_>) {
        let index = frame.index as f64;
        self.rows.push(index / self.frame_rate);
        self.rows.push(index);
        self.rows
            .extend(frame.data().iter().map(|&code| code_to_volts(code as u16)));
    }
}

/// Where `daq decode` puts the frames: nowhere (summary only), rows for a `RecordWriter`,
/// or the Parquet frame writer (codes bit-packed as they arrive, BENCHMARKS.md "daq decode
/// at the speed of the raw stream").
enum DecodeSink {
    Summary,
    Rows(RowSink),
    Frames(FrameParquetWriter),
}

impl FrameSink for DecodeSink {
    fn frame(&mut self, frame: &Frame<'_>) {
        match self {
            DecodeSink::Summary => {}
            DecodeSink::Rows(s) => s.frame(frame),
            DecodeSink::Frames(w) => w.frame(frame),
        }
    }
}

impl DecodeSink {
    fn open(out: Option<&Path>, raw: &Path, format: &FrameFormat, frame_rate: f64) -> Result<Self> {
        let Some(out) = out else {
            return Ok(DecodeSink::Summary);
        };
        let data_words = format.data_words();
        let mut meta = BTreeMap::new();
        meta.insert("rotorstate.source".into(), raw.display().to_string());
        let parquet = rotorstate_io::record::Format::of(out, rotorstate_io::record::Role::Output)?
            == rotorstate_io::record::Format::Parquet;
        if parquet && FrameParquetWriter::supports(format.word_bits()) {
            return Ok(DecodeSink::Frames(FrameParquetWriter::create(
                out,
                data_words,
                format.word_bits(),
                frame_rate,
                meta,
            )?));
        }
        let mut columns = vec!["time_s".to_string(), "frame".to_string()];
        columns.extend((1..=data_words).map(|i| format!("ch{i}_v")));
        // Volts of codes are multiples of 10/1024 V, exact in `FLOAT` (the writer checks):
        // half the bytes of `DOUBLE`, read back as the same `f64`.
        let mut types = vec![ColumnType::Double, ColumnType::Int64];
        types.resize(columns.len(), ColumnType::Float);
        Ok(DecodeSink::Rows(RowSink {
            rows: Vec::new(),
            frame_rate,
            writer: RecordWriter::create(out, &Schema::typed(columns, types), meta)?,
        }))
    }

    /// After each chunk of the raw file: the gathered rows to the writer, or the frame
    /// writer's first error.
    fn after_chunk(&mut self, width: usize) -> Result<()> {
        match self {
            DecodeSink::Summary => {}
            DecodeSink::Rows(s) => {
                // Blocks of 1024 rows (368 KB for the PRDL) stay in cache while the writer
                // transposes them into its column-major row group.
                for block in s.rows.chunks(1024 * width) {
                    s.writer.write_rows(block, width)?;
                }
                s.rows.clear();
            }
            DecodeSink::Frames(w) => w.check()?,
        }
        Ok(())
    }

    fn finish(self, extra: BTreeMap<String, String>) -> Result<()> {
        match self {
            DecodeSink::Summary => {}
            DecodeSink::Rows(s) => s.writer.finish_with(extra)?,
            DecodeSink::Frames(w) => w.finish(extra)?,
        }
        Ok(())
    }
}

/// A progress bar over the bytes of a file, shown only when stderr is a terminal and the
/// file is large enough for the wait to be felt (64 MiB).
fn byte_progress(what: &str, total: u64) -> ProgressBar {
    if total < 64 << 20 || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(total);
    b.set_style(
        ProgressStyle::with_template(&format!(
            "{{spinner}} {what} [{{bar:40}}] {{bytes}}/{{total_bytes}} {{bytes_per_sec}} eta {{eta}}"
        ))
        .expect("static template")
        .progress_chars("=> "),
    );
    b
}

/// Most lost spans listed in the output file's metadata (all are counted in `gaps`).
const METADATA_SPANS: usize = 10_000;

/// One run of lost frames in the decoding summary.
#[derive(serde::Serialize)]
struct LostJson {
    first_frame: u64,
    count: u64,
    bit_position: u64,
    time_s: f64,
}

/// The decoding summary printed by `--json` and stored as the output's
/// `rotorstate.daq.summary` metadata: lost spans with their first frame, count, bit position
/// and time (s). Serialised straight from this struct: no JSON tree of the spans is built.
#[derive(serde::Serialize)]
struct DecodeReport {
    bits: u64,
    frames: u64,
    lost_frames: u64,
    gaps: u64,
    lost: Vec<LostJson>,
    /// Spans listed in `lost` (all of them, or the first `MAX_RECORDED_EVENTS`).
    lost_listed: usize,
    lock_losses: u64,
    sync_bit_errors: u64,
    rejected_candidates: u64,
    leading_bits: Option<u64>,
    trailing_bits: u64,
    data_words_per_frame: usize,
    frame_rate_hz: f64,
}

impl DecodeReport {
    fn new(summary: &SyncSummary, frame_rate: f64, data_words: usize) -> Self {
        DecodeReport {
            bits: summary.bits,
            frames: summary.frames,
            lost_frames: summary.lost_frames,
            gaps: summary.gaps,
            lost: summary
                .lost
                .iter()
                .map(|l| LostJson {
                    first_frame: l.first_index,
                    count: l.count,
                    bit_position: l.bit_position,
                    time_s: l.first_index as f64 / frame_rate,
                })
                .collect(),
            lost_listed: summary.lost.len(),
            lock_losses: summary.lock_losses,
            sync_bit_errors: summary.sync_bit_errors,
            rejected_candidates: summary.rejected_candidates,
            leading_bits: summary.leading_bits,
            trailing_bits: summary.trailing_bits,
            data_words_per_frame: data_words,
            frame_rate_hz: frame_rate,
        }
    }
}

fn decode(a: DecodeArgs) -> Result<()> {
    let format_file = (a.format != "prdl").then(|| Path::new(&a.format));
    crate::common::guard_outputs(&[Some(&a.raw), format_file], &[a.out.as_deref()])?;
    let format = frame_format(&a.format)?;
    if !(a.frame_rate > 0.0 && a.frame_rate.is_finite()) {
        bail!("--frame-rate = {} must be > 0 frames/s", a.frame_rate);
    }
    let settings = SyncSettings {
        max_sync_errors: a.max_sync_errors,
        check: a.check,
        flywheel: a.flywheel,
    };
    // The options are checked before the file is opened (the synchroniser checks them again).
    settings.check_for(&format)?;
    let data_words = format.data_words();
    let width = 2 + data_words;
    let (_, size) = open_regular(&a.raw)?;
    let mut sink = DecodeSink::open(a.out.as_deref(), &a.raw, &format, a.frame_rate)?;
    let bar = byte_progress("decoding", size);
    let summary = decode_pcm_file_with(
        &a.raw,
        &format,
        settings,
        &mut sink,
        |sink: &mut DecodeSink, done, _| -> Result<()> {
            sink.after_chunk(width)?;
            bar.set_position(done);
            Ok(())
        },
    )?;
    bar.finish_and_clear();
    if !matches!(sink, DecodeSink::Summary) {
        let mut extra = BTreeMap::new();
        extra.insert(
            "rotorstate.daq.lost_frames".into(),
            summary.lost_frames.to_string(),
        );
        let mut report = DecodeReport::new(&summary, a.frame_rate, data_words);
        // The writer parses metadata back into a JSON tree for the sidecar (about 600 bytes a
        // span): list at most METADATA_SPANS there.
        report.lost.truncate(METADATA_SPANS);
        report.lost_listed = report.lost.len();
        extra.insert(
            "rotorstate.daq.summary".into(),
            serde_json::to_string(&report)?,
        );
        sink.finish(extra)?;
    }
    warn_if_mostly_lost(&summary, &a.raw);
    if a.json {
        return print_json(&DecodeReport::new(&summary, a.frame_rate, data_words));
    }
    println!(
        "{}: {} bits, {} frames decoded, {} frames lost in {} gap(s), {} loss(es) of lock, {} sync bit errors",
        a.raw.display(),
        summary.bits,
        summary.frames,
        summary.lost_frames,
        summary.gaps,
        summary.lock_losses,
        summary.sync_bit_errors
    );
    for l in summary.lost.iter().take(20) {
        println!(
            "  lost frames {}..{} (t = {:.4} s, from bit {})",
            l.first_index,
            l.first_index + l.count - 1,
            l.first_index as f64 / a.frame_rate,
            l.bit_position
        );
    }
    if summary.gaps > 20 {
        println!(
            "  … and {} more gaps{}",
            summary.gaps - 20,
            if a.out.is_some() {
                " (listed in the output's rotorstate.daq.summary metadata)"
            } else {
                ""
            }
        );
    }
    println!(
        "{} data channels per frame at {} frames/s",
        data_words, a.frame_rate
    );
    if let Some(out) = &a.out {
        println!("wrote {}", out.display());
    }
    Ok(())
}

/// A `warning:` line when most frame periods of a decoded stream were lost.
fn warn_if_mostly_lost(summary: &SyncSummary, raw: &std::path::Path) {
    let periods = summary.frames + summary.lost_frames;
    if periods > 0 && summary.lost_frames * 2 > periods {
        eprintln!(
            "warning: {}: {} of {} frame periods ({:.1} %) were lost: the recording is mostly damaged",
            raw.display(),
            summary.lost_frames,
            periods,
            100.0 * summary.lost_frames as f64 / periods as f64
        );
    }
}

/// Parse `--mask`, e.g. `2,3,7-17`, into a channel mask: one clear line naming the option, the
/// value and what was expected for a part that is not a channel number (0 to 63) or an
/// increasing range of them.
fn parse_mask(text: &str) -> Result<ChannelMask> {
    const EXPECTED: &str = "expected channel numbers 0 to 63 and increasing ranges, e.g. 2,3,7-17";
    let channel = |s: &str| -> Result<u32> {
        match s.trim().parse::<u32>() {
            Ok(c) if c <= u32::from(rotorstate::daq::MAX_CHANNEL) => Ok(c),
            _ => bail!(
                "--mask = {text}: \"{}\" is not a channel number ({EXPECTED})",
                s.trim()
            ),
        }
    };
    let mut ids = Vec::new();
    for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        match part.split_once('-') {
            Some((a, b)) => {
                let (a, b) = (channel(a)?, channel(b)?);
                if a > b {
                    bail!("--mask = {text}: the range {part} does not increase ({EXPECTED})");
                }
                ids.extend(a..=b);
            }
            None => ids.push(channel(part)?),
        }
    }
    if ids.is_empty() {
        bail!("--mask = \"{text}\" names no channel ({EXPECTED})");
    }
    Ok(ChannelMask::from_channels(ids)?)
}

/// Refuse a record in which most words do not form complete scans of the enabled channels:
/// random bytes, the wrong mask, or a recording mostly lost. Below half, nothing derived from it
/// would mean anything (an error); below 99 %, a `warning:` line names the doubt.
fn check_scans_valid(
    file: &std::path::Path,
    counts: &DemuxCounts,
    channels: usize,
    mask: &ChannelMask,
) -> Result<()> {
    let words = counts.words;
    let valid = (counts.scans - counts.incomplete_scans) * channels as u64;
    let share = 100.0 * valid as f64 / words.max(1) as f64;
    let doubt = format!(
        "only {share:.1} % of the {words} words form complete scans of the channels {mask} ({} of {} scans incomplete, {} words of other channels)",
        counts.incomplete_scans, counts.scans, counts.unexpected
    );
    if 2 * valid < words {
        bail!(
            "{}: {doubt}: not a tagged-word recording of these channels, or mostly lost; give the right --mask or file",
            file.display()
        );
    }
    if 100 * valid < 99 * words {
        eprintln!("warning: {}: {doubt}", file.display());
    }
    Ok(())
}

/// Refuse a record in which the ramp never resets: less than one revolution (one ramp cycle) was
/// recorded, so the span of the ramp — what tells a reset from telemetry lost across it
/// (docs/model.md §8) — is not known, and neither a lost-data verdict nor anything per
/// revolution would mean anything.
fn check_ramp_cycle(file: &Path, ramp: &RampReport, scans: u64) -> Result<()> {
    if ramp.resets == 0 {
        bail!(
            "{}: the ramp channel never resets in the {scans} scans: less than one revolution recorded, too short to check for lost telemetry (a whole ramp cycle is needed)",
            file.display()
        );
    }
    Ok(())
}

/// Most values of buffered rows awaiting their revolution's closing 1/rev pulse (16 MB).
const MAX_PENDING_VALUES: usize = 2 << 20;

/// Rows of `daq channels` held back one revolution until the 1/rev pulse that closes it, then
/// written with their azimuth (column 1) — docs/model.md §7.2, the policy of
/// `spectral::azimuth_from_pulses`: pulse `i` is ψ = 2πi, linear in time between pulses, and
/// before the first pulse and after the last ψ continues at the speed of the nearest
/// revolution. A revolution longer than [`MAX_PENDING_VALUES`] allows is written extrapolated
/// from the last revolution (NaN before two pulses), with a warning.
struct AzimuthRows {
    fs: f64,
    width: usize,
    rows: Vec<f64>,
    first_k: u64,
    first_pulse: f64,
    prev: f64,
    pulses: u64,
    speed_sum: f64,
    last_speed: f64,
    overflowed: bool,
}

impl AzimuthRows {
    fn new(fs: f64, width: usize) -> Self {
        AzimuthRows {
            fs,
            width,
            rows: Vec::new(),
            first_k: 0,
            first_pulse: f64::NAN,
            prev: f64::NAN,
            pulses: 0,
            speed_sum: 0.0,
            last_speed: f64::NAN,
            overflowed: false,
        }
    }

    /// Write the buffered rows with time ≤ `until` (all with `None`), azimuth from `psi(time)`.
    fn flush(
        &mut self,
        until: Option<f64>,
        psi: impl Fn(f64) -> f64,
        w: &mut Option<RecordWriter>,
    ) -> Result<()> {
        let mut done = 0;
        for row in self.rows.chunks_exact_mut(self.width) {
            let time = (self.first_k + (done / self.width) as u64) as f64 / self.fs;
            if until.is_some_and(|u| time > u) {
                break;
            }
            row[1] = psi(time);
            if let Some(w) = w {
                w.write_row(row)?;
            }
            done += self.width;
        }
        self.rows.drain(..done);
        self.first_k += (done / self.width) as u64;
        Ok(())
    }

    /// ψ after the last pulse (or NaN before two).
    fn after_last(&self) -> impl Fn(f64) -> f64 {
        let (t1, speed) = (self.prev, self.last_speed);
        let psi1 = std::f64::consts::TAU * self.pulses.saturating_sub(1) as f64;
        move |time| psi1 + (time - t1) * speed
    }

    fn row(&mut self, row: &[f64], w: &mut Option<RecordWriter>) -> Result<()> {
        self.rows.extend_from_slice(row);
        if self.rows.len() > MAX_PENDING_VALUES {
            if !self.overflowed {
                eprintln!(
                    "warning: no 1/rev pulse for {} scans: azimuth extrapolated from the last revolution there (NaN before two pulses)",
                    self.rows.len() / self.width
                );
                self.overflowed = true;
            }
            let psi = self.after_last();
            self.flush(None, psi, w)?;
        }
        Ok(())
    }

    fn pulse(&mut self, t: f64, w: &mut Option<RecordWriter>) -> Result<()> {
        const TAU: f64 = std::f64::consts::TAU;
        self.pulses += 1;
        if self.pulses == 1 {
            (self.first_pulse, self.prev) = (t, t);
            return Ok(());
        }
        let (t0, speed) = (self.prev, TAU / (t - self.prev));
        let rev = (self.pulses - 2) as f64;
        let first = self.first_pulse;
        self.flush(
            Some(t),
            move |time| {
                if time < t0 {
                    (time - first) * speed // before the first pulse
                } else {
                    TAU * (rev + (time - t0) / (t - t0))
                }
            },
            w,
        )?;
        self.speed_sum += speed;
        (self.prev, self.last_speed) = (t, speed);
        Ok(())
    }

    /// Write the rest; the mean rotor speed (Hz) if two pulses were found.
    fn finish(mut self, w: &mut Option<RecordWriter>) -> Result<Option<f64>> {
        let psi = self.after_last();
        self.flush(None, psi, w)?;
        if self.pulses < 2 {
            eprintln!(
                "warning: {} 1/rev pulse(s) found: azimuth_rad is NaN (two are needed for a revolution)",
                self.pulses
            );
            return Ok(None);
        }
        let revs = (self.pulses - 1) as f64;
        Ok(Some(self.speed_sum / revs / std::f64::consts::TAU))
    }
}

/// First pass over a tagged-word file: words, lowest and highest code of each channel, and the
/// ramp statistics of channel `ramp`.
struct FirstPass {
    counts: [u64; 64],
    lo: [u16; 64],
    hi: [u16; 64],
    ramp: RampStats,
    words: u64,
}

fn first_pass(file: &Path, ramp: Option<u8>) -> Result<FirstPass> {
    let mut f = FirstPass {
        counts: [0; 64],
        lo: [u16::MAX; 64],
        hi: [0; 64],
        ramp: RampStats::default(),
        words: 0,
    };
    f.words = for_each_tagged_chunk(file, |words, _, _| {
        for &w in words {
            let (c, v) = (usize::from(channel_of(w)), code_of(w));
            f.counts[c] += 1;
            f.lo[c] = f.lo[c].min(v);
            f.hi[c] = f.hi[c].max(v);
            if Some(c as u8) == ramp {
                f.ramp.push(v);
            }
        }
        Ok::<_, anyhow::Error>(())
    })?;
    Ok(f)
}

/// `daq channels`: two streaming passes over the file (1 MiB chunks, O(channels) state): the
/// first counts the words of each channel and finds what the checks estimate from the whole
/// record (ramp step and span, pulse thresholds); the second demultiplexes and writes each row
/// as its scan completes (one revolution behind when there is a 1/rev channel). A scan that
/// lacks a word gets NaN in that channel's column (the explicit marker), never a shift.
fn channels(a: ChannelsArgs) -> Result<()> {
    let map_file = (a.map != "prdl").then(|| Path::new(&a.map));
    crate::common::guard_outputs(&[Some(&a.file), map_file], &[a.out.as_deref()])?;
    if !(a.rate > 0.0 && a.rate.is_finite()) {
        bail!(
            "--rate = {} must be > 0 Hz (the sample rate of each channel)",
            a.rate
        );
    }
    let map = if a.map == "prdl" {
        ChannelMap::prdl()
    } else {
        let text = rotorstate_io::input::read_input_text(
            Path::new(&a.map),
            rotorstate_io::input::TEXT_LIMIT,
            "a channel map",
        )
        .with_context(|| format!("--map {}: not `prdl`, so a channel-map file", a.map))?;
        ChannelMap::from_toml(&text).with_context(|| a.map.clone())?
    };
    let role = |role: ChannelRole| {
        map.channels()
            .iter()
            .find(|c| c.role == Some(role))
            .map(|c| c.id)
    };
    // Options are checked before the file is read.
    let given_mask = a.mask.as_deref().map(parse_mask).transpose()?;
    let first = first_pass(&a.file, role(ChannelRole::Ramp))?;
    if first.words == 0 {
        bail!(
            "{}: the file is empty: no tagged words found",
            a.file.display()
        );
    }
    let mask = match given_mask {
        Some(m) => m,
        None => ChannelMask::from_channels((0..64u32).filter(|&c| first.counts[c as usize] > 0))?,
    };
    let mut demux = ScanDemux::new(&mask)?;
    map.check_enabled(&mask)
        .with_context(|| format!("applying the channel map to the channels {mask}"))?;
    let slot = |id: u8| demux.channels().iter().position(|&c| c == id);
    let mapped: Vec<(&rotorstate::daq::Channel, usize)> = map
        .channels()
        .iter()
        .map(|c| (c, slot(c.id).expect("checked enabled")))
        .collect();
    let fs = a.rate;
    let ramp_slot = role(ChannelRole::Ramp).and_then(slot);
    // What the ramp's first pass estimated is judged only after the validity census: on data
    // that is no tagged-word recording at all, "the ramp does not rise" would blame the ramp.
    let (mut ramp, ramp_error) = match ramp_slot.map(|_| first.ramp.tracker(RampCheck::default())) {
        Some(Ok(t)) => (Some(t), None),
        Some(Err(e)) => (None, Some(e)),
        None => (None, None),
    };
    let pulse_id = role(ChannelRole::OnePerRev)
        .filter(|&c| first.hi[usize::from(c)] > first.lo[usize::from(c)]);
    let pulse_slot = pulse_id.and_then(slot);
    let mut pulse = pulse_id.map(|c| {
        let (lo, hi) = (first.lo[usize::from(c)], first.hi[usize::from(c)]);
        PulseDetector::new(0.5 * (code_to_volts(lo) + code_to_volts(hi)), fs)
    });
    let carriage_id = role(ChannelRole::CarriagePosition);
    let carriage_slot = carriage_id.and_then(slot);
    let mut carriage = carriage_id.and_then(|c| {
        CarriageTracker::new(
            first.lo[usize::from(c)],
            first.hi[usize::from(c)],
            fs,
            POSITION_PULSE_SPACING,
        )
        .ok()
    });
    let (mut carriage_sum, mut carriage_n) = (0.0, 0usize);
    let mut columns = vec!["time_s".to_string()];
    if pulse.is_some() {
        columns.push("azimuth_rad".into());
    }
    columns.extend(mapped.iter().map(|(c, _)| c.column_name()));
    let mut writer = match &a.out {
        Some(out) => {
            let mut meta = BTreeMap::new();
            meta.insert("rotorstate.source".into(), a.file.display().to_string());
            Some(RecordWriter::create(
                out,
                &Schema::new(columns.clone()),
                meta,
            )?)
        }
        None => None,
    };
    let mut azimuth = pulse.map(|_| AzimuthRows::new(fs, columns.len()));
    let offset = 1 + usize::from(azimuth.is_some());
    let mut row = vec![f64::NAN; columns.len()];
    let mut k = 0u64;
    let mut on_scan = |scan: &[u16]| -> Result<()> {
        let present = |s: Option<usize>| s.map(|s| scan[s]).filter(|&c| c != MISSING_CODE);
        if let (Some(r), Some(c)) = (&mut ramp, present(ramp_slot)) {
            r.push(c);
        }
        if let (Some(t), Some(c)) = (&mut carriage, present(carriage_slot)) {
            if let Some(s) = t.push(k, c) {
                carriage_sum += s.speed;
                carriage_n += 1;
            }
        }
        let pulse_at = match (&mut pulse, present(pulse_slot)) {
            (Some(p), Some(c)) => p.push(k, code_to_volts(c)),
            _ => None,
        };
        row[0] = k as f64 / fs;
        for (i, (c, s)) in mapped.iter().enumerate() {
            row[offset + i] = c.from_code(scan[*s]);
        }
        k += 1;
        match &mut azimuth {
            Some(az) => {
                if let Some(t) = pulse_at {
                    az.pulse(t, &mut writer)?;
                }
                az.row(&row, &mut writer)
            }
            None => match &mut writer {
                Some(w) => Ok(w.write_row(&row)?),
                None => Ok(()),
            },
        }
    };
    for_each_tagged_chunk(&a.file, |words, _, _| demux.feed(words, &mut on_scan))?;
    demux.finish(&mut on_scan)?;
    let counts = demux.counts().clone();
    check_scans_valid(&a.file, &counts, demux.channels().len(), &mask)?;
    if let Some(e) = ramp_error {
        bail!("{}: {e}", a.file.display());
    }
    let ramp = ramp.map(|r| r.finish());
    if let Some(r) = &ramp {
        check_ramp_cycle(&a.file, r, counts.scans)?;
    }
    let speed_hz = match azimuth {
        Some(az) => az.finish(&mut writer)?,
        None => None,
    };
    if let Some(w) = writer {
        w.finish()?;
    }
    let carriage = (carriage_n > 0).then(|| (carriage_sum / carriage_n as f64, carriage_n));
    let channels_found: Vec<serde_json::Value> = (0..64usize)
        .filter(|&c| first.counts[c] > 0)
        .map(|c| json!({"id": c, "words": first.counts[c], "enabled": mask.contains(c as u8)}))
        .collect();
    if a.json {
        return print_json(&json!({
            "words": first.words,
            "channels": channels_found,
            "scans": counts.scans,
            "incomplete_scans": counts.incomplete_scans,
            "missing_words": counts.missing.iter().sum::<u64>(),
            "unexpected_words": counts.unexpected,
            "ramp_jumps": ramp.as_ref().map(|r| r.jump_count),
            "ramp_lost_samples": ramp.as_ref().map(|r| r.lost_samples),
            "rotor_speed_hz": speed_hz,
            "carriage_speed_m_s": carriage.map(|c| c.0),
            "mapped": mapped.iter().map(|(c, _)| json!({"id": c.id, "name": c.name, "unit": c.unit})).collect::<Vec<_>>(),
        }));
    }
    println!(
        "{}: {} words, channels enabled {mask}",
        a.file.display(),
        first.words
    );
    println!("{:>8} {:>10} {:>9}", "channel", "words", "enabled");
    for c in &channels_found {
        println!(
            "{:>8} {:>10} {:>9}",
            c["id"],
            c["words"],
            if c["enabled"].as_bool() == Some(true) {
                "yes"
            } else {
                "no"
            }
        );
    }
    println!(
        "{} scans ({} incomplete), {} unexpected words",
        counts.scans, counts.incomplete_scans, counts.unexpected
    );
    match &ramp {
        Some(r) if r.jumps.is_empty() => println!("ramp channel: no jumps — no telemetry lost"),
        Some(r) => println!(
            "ramp channel: {} jump(s) — telemetry lost there",
            r.jump_count
        ),
        None => println!("no ramp channel in the map: lost data cannot be checked"),
    }
    if let Some(s) = speed_hz {
        println!(
            "rotor speed from the 1/rev pulse: {s:.4} Hz ({:.1} rpm)",
            s * 60.0
        );
    }
    if let Some((speed, n)) = carriage {
        println!("carriage speed from the 10 ft pulses: {speed:.3} m/s (mean of {n} intervals)");
    }
    println!(
        "mapped channels: {}",
        mapped
            .iter()
            .map(|(c, _)| format!("{} ({}, {})", c.id, c.name, c.unit))
            .collect::<Vec<_>>()
            .join(", ")
    );
    if let Some(out) = &a.out {
        println!("wrote {}", out.display());
    }
    Ok(())
}

/// Arguments of `rotorstate calibrate`.
#[derive(clap::Args, Debug)]
pub struct CalibrateArgs {
    #[command(subcommand)]
    action: CalibrateAction,
}

#[derive(Subcommand, Debug)]
enum CalibrateAction {
    /// Sting-balance calibration `y = H x` by least squares from load cases.
    Balance(BalanceArgs),
}

#[derive(clap::Args, Debug)]
struct BalanceArgs {
    /// CSV of the calibration: columns `case`, `zero` (1 for the zero reading of the case, 0 for
    /// loaded samples), loads `X`, `L`, `M`, `Z`, `Y`, `N` and bridge voltages `v1` … `v6` (V).
    cases: PathBuf,
    /// Apply H to a run: CSV with `v1` … `v6` (and optionally `time_s`); zero voltages are the
    /// first row unless `--zero-row` says otherwise.
    #[arg(long)]
    apply: Option<PathBuf>,
    /// Row (from 1) of the run holding the zero reading.
    #[arg(long, default_value_t = 1)]
    zero_row: usize,
    /// Write the run's loads (CSV) here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print JSON instead of tables.
    #[arg(long)]
    json: bool,
}

/// Run `rotorstate calibrate`.
pub fn calibrate_command(args: CalibrateArgs) -> Result<()> {
    let CalibrateAction::Balance(a) = args.action;
    crate::common::guard_outputs(&[Some(&a.cases), a.apply.as_deref()], &[a.out.as_deref()])?;
    let t = rotorstate_io::record::read_csv(&a.cases)?;
    let cases_file = a.cases.display().to_string();
    let col = |n: &str| rotorstate_io::record::column(&t, &cases_file, n);
    let case = col("case")?;
    let zero = col("zero")?;
    let loads: Vec<&[f64]> = BALANCE_COMPONENTS
        .iter()
        .map(|c| col(c))
        .collect::<Result<_, _>>()?;
    let volts: Vec<&[f64]> = (1..=6)
        .map(|i| col(&format!("v{i}")))
        .collect::<Result<_, _>>()?;
    let mut ids: Vec<i64> = case.iter().map(|&c| c as i64).collect();
    ids.dedup();
    let mut cases = Vec::new();
    let mut seen = std::collections::BTreeSet::new();
    for &id in &ids {
        if !seen.insert(id) {
            continue;
        }
        let rows: Vec<usize> = (0..t.rows()).filter(|&r| case[r] as i64 == id).collect();
        let zero_rows: Vec<usize> = rows.iter().copied().filter(|&r| zero[r] > 0.5).collect();
        let load_rows: Vec<usize> = rows.iter().copied().filter(|&r| zero[r] <= 0.5).collect();
        if zero_rows.is_empty() {
            bail!(
                "{}: case {id} has no zero reading (a row with zero = 1)",
                a.cases.display()
            );
        }
        let mean = |cols: &[&[f64]], rs: &[usize]| -> [f64; 6] {
            std::array::from_fn(|c| rs.iter().map(|&r| cols[c][r]).sum::<f64>() / rs.len() as f64)
        };
        cases.push(LoadCase {
            zero_loads: mean(&loads, &zero_rows),
            zero_voltages: mean(&volts, &zero_rows),
            loads: load_rows
                .iter()
                .map(|&r| std::array::from_fn(|c| loads[c][r]))
                .collect(),
            voltages: load_rows
                .iter()
                .map(|&r| std::array::from_fn(|c| volts[c][r]))
                .collect(),
        });
    }
    let cal = calibrate(&cases).with_context(|| a.cases.display().to_string())?;
    let mut run_loads = None;
    if let Some(run) = &a.apply {
        let r = rotorstate_io::record::read_csv(run)?;
        let run_file = run.display().to_string();
        let v: Vec<&[f64]> = (1..=6)
            .map(|i| rotorstate_io::record::column(&r, &run_file, &format!("v{i}")))
            .collect::<Result<_, _>>()?;
        if a.zero_row == 0 || a.zero_row > r.rows() {
            bail!(
                "--zero-row = {} must be between 1 and the run's {} rows",
                a.zero_row,
                r.rows()
            );
        }
        let z: [f64; 6] = std::array::from_fn(|c| v[c][a.zero_row - 1]);
        let samples: Vec<[f64; 6]> = (0..r.rows())
            .map(|k| std::array::from_fn(|c| v[c][k]))
            .collect();
        let y = cal.apply_run(&samples, &z);
        if let Some(out) = &a.out {
            let mut text = String::from("X,L,M,Z,Y,N\n");
            for row in &y {
                text.push_str(
                    &row.iter()
                        .map(|v| v.to_string())
                        .collect::<Vec<_>>()
                        .join(","),
                );
                text.push('\n');
            }
            write_text(out, &text)?;
        }
        run_loads = Some(y);
    }
    let residuals = cal.residuals(&cases);
    let rms: Vec<f64> = (0..6)
        .map(|c| {
            (residuals.iter().map(|r| r[c] * r[c]).sum::<f64>() / residuals.len().max(1) as f64)
                .sqrt()
        })
        .collect();
    if a.json {
        return print_json(&json!({
            "components": BALANCE_COMPONENTS,
            "h": (0..6).map(|i| (0..6).map(|j| cal.h[(i, j)]).collect::<Vec<_>>()).collect::<Vec<_>>(),
            "standard_errors": (0..6).map(|i| (0..6).map(|j| cal.standard_errors[(i, j)]).collect::<Vec<_>>()).collect::<Vec<_>>(),
            "residual_std": cal.residual_std,
            "residual_rms": rms,
            "samples": cal.samples,
            "condition_number": cal.condition_number,
            "cases": cases.len(),
            "run_samples": run_loads.as_ref().map(|y| y.len()),
        }));
    }
    println!(
        "Sting-balance calibration y = H x from {} load cases, {} samples (zero-differenced):",
        cases.len(),
        cal.samples
    );
    println!(
        "{:>4} {}",
        "",
        (1..=6)
            .map(|j| format!("{:>14}", format!("v{j}")))
            .collect::<String>()
    );
    for (i, name) in BALANCE_COMPONENTS.iter().enumerate() {
        println!(
            "{name:>4} {}",
            (0..6)
                .map(|j| format!("{:>14.6e}", cal.h[(i, j)]))
                .collect::<String>()
        );
    }
    println!();
    println!("{:>4} {:>16} {:>16}", "", "residual σ", "residual RMS");
    for (i, name) in BALANCE_COMPONENTS.iter().enumerate() {
        println!("{name:>4} {:>16.6e} {:>16.6e}", cal.residual_std[i], rms[i]);
    }
    println!(
        "condition number of the voltages: {:.3e}",
        cal.condition_number
    );
    if let Some(y) = &run_loads {
        println!(
            "applied to {} run samples{}",
            y.len(),
            a.out
                .as_ref()
                .map(|o| format!(", wrote {}", o.display()))
                .unwrap_or_default()
        );
    }
    Ok(())
}

//! `rotorstate daq decode | channels`: the lab data path (docs/model.md §8).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::Subcommand;
use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressStyle};
use rotorstate::daq::{
    code_to_volts, ChannelMap, ChannelMask, ChannelsError, ChannelsReport, ChannelsRun,
    ChannelsSink, ChannelsSpec, ChannelsWarning, Frame, FrameFeed, FrameFormat, FrameFormatConfig,
    FrameSink, SyncSettings, SyncSummary,
};
use rotorstate::record::Record;
use rotorstate_io::frames_parquet::FrameParquetWriter;
use rotorstate_io::record::{ColumnType, RecordWriter, Schema};
use rotorstate_io::telemetry::{
    decode_pcm_file, decode_pcm_file_with, for_each_tagged_chunk, open_regular,
};
use serde_json::json;

use crate::common::print_json;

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
    /// Extract the channels of a buffer-card tagged-word file (or of a PCM file, `--format`),
    /// with engineering units from a channel map, lost-data check from the ramp, rotor speed
    /// from the 1/rev pulse.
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
    /// The recording: a tagged-word file (16-bit little-endian words, channel id in the top 6
    /// bits), or a raw PCM bit stream with `--format prdl|FILE.toml`.
    file: PathBuf,
    /// What the file is: `tagged` (the buffer card's tagged words), or the frame format of a
    /// PCM bit stream — `prdl` or a TOML frame-format file as for `daq decode` — decoded with
    /// the synchroniser's default settings; data word i is channel i + 1.
    #[arg(long, default_value = "tagged")]
    format: String,
    /// Channels the buffer card passed, e.g. 2,3,7-17 (default: every channel found).
    #[arg(long)]
    mask: Option<String>,
    /// Channel map: `prdl` or a TOML file (`[[channel]] id, name, unit, gain/offset or polynomial, role`).
    #[arg(long, default_value = "prdl")]
    map: String,
    /// Sample rate of each channel, Hz (the frame rate over the frame-clock divide; of a PCM
    /// file, the frame rate).
    #[arg(long, default_value_t = 1000.0)]
    rate: f64,
    /// Output (.parquet or .csv): `time_s`, `azimuth_rad` (from the 1/rev channel), and one
    /// column per mapped channel: `b{k}_acc{i}_mps2` / `b{k}_pitch_rad` for a channel the map
    /// places on a blade, `{name}_{unit}` otherwise.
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

/// The channel map named by `--map`: `prdl` or a channel-map (or rig) file.
fn channel_map(spec: &str) -> Result<ChannelMap> {
    if spec == "prdl" {
        return Ok(ChannelMap::prdl());
    }
    let text = rotorstate_io::input::read_input_text(
        Path::new(spec),
        rotorstate_io::input::TEXT_LIMIT,
        "a channel map",
    )
    .with_context(|| format!("--map {spec}: not `prdl`, so a channel-map file"))?;
    ChannelMap::from_toml(&text).with_context(|| spec.to_string())
}

/// Where `daq channels` puts the rows: each block of the library's run to the streaming table
/// writer (the one place the CLI writes a channels Record), and the warnings to stderr.
struct ChannelsOut {
    file: PathBuf,
    writer: Option<RecordWriter>,
}

impl ChannelsOut {
    fn create(a: &ChannelsArgs, run: &ChannelsRun) -> Result<Self> {
        let writer = match &a.out {
            Some(out) => {
                let names: Vec<String> = run.header().names().map(str::to_string).collect();
                let mut meta = BTreeMap::new();
                meta.insert("rotorstate.source".into(), a.file.display().to_string());
                Some(RecordWriter::create(out, &Schema::new(names), meta)?)
            }
            None => None,
        };
        Ok(ChannelsOut {
            file: a.file.clone(),
            writer,
        })
    }

    /// The run's end: its checks (an error names the file), the file persisted.
    fn finish(mut self, run: ChannelsRun) -> Result<ChannelsReport> {
        let report = run.finish(&mut self).map_err(|e| match e {
            ChannelsError::Data(e) => anyhow::anyhow!("{}: {e}", self.file.display()),
            ChannelsError::Sink(e) => e,
        })?;
        if let Some(w) = self.writer {
            w.finish()?;
        }
        Ok(report)
    }
}

impl ChannelsSink for ChannelsOut {
    type Error = anyhow::Error;

    fn block(&mut self, block: Record) -> Result<()> {
        let Some(w) = &mut self.writer else {
            return Ok(());
        };
        let columns: Vec<&[f64]> = block.series().iter().map(|s| &s.values[..]).collect();
        Ok(w.write_columns(&columns)?)
    }

    fn warning(&mut self, warning: &ChannelsWarning) {
        match warning {
            ChannelsWarning::FewCompleteScans(_) => {
                eprintln!("warning: {}: {warning}", self.file.display())
            }
            _ => eprintln!("warning: {warning}"),
        }
    }
}

/// Both passes over a tagged-word file (1 MiB chunks).
fn tagged_channels(a: &ChannelsArgs, spec: &ChannelsSpec) -> Result<ChannelsReport> {
    let mut survey = spec.survey();
    for_each_tagged_chunk(&a.file, |words, _, _| {
        survey.push_words(words);
        Ok::<_, anyhow::Error>(())
    })?;
    if survey.words() == 0 {
        bail!(
            "{}: the file is empty: no tagged words found",
            a.file.display()
        );
    }
    let mask = spec.mask_for(&survey);
    let mut run = spec
        .tagged(&survey)
        .with_context(|| format!("applying the channel map to the channels {mask}"))?;
    let mut out = ChannelsOut::create(a, &run)?;
    for_each_tagged_chunk(&a.file, |words, _, _| run.feed_words(words, &mut out))?;
    out.finish(run)
}

/// Both passes over a PCM file (decoded twice by the frame synchroniser, default settings).
fn pcm_channels(
    a: &ChannelsArgs,
    spec: &ChannelsSpec,
    format: &FrameFormat,
) -> Result<(ChannelsReport, SyncSummary)> {
    let settings = SyncSettings::default();
    let mut survey = spec.survey();
    decode_pcm_file(&a.file, format, settings, &mut survey)?;
    let mut run = spec.frames(&survey, format).with_context(|| {
        format!(
            "applying the channel map to the {} data words of a frame",
            format.data_words()
        )
    })?;
    let mut out = ChannelsOut::create(a, &run)?;
    let mut feed = FrameFeed::new(&mut run, &mut out);
    let summary = decode_pcm_file_with(&a.file, format, settings, &mut feed, |f, _, _| f.check())?;
    warn_if_mostly_lost(&summary, &a.file);
    Ok((out.finish(run)?, summary))
}

/// `daq channels`: arguments → the library's channels pipeline (`rotorstate::daq::ChannelsSpec`,
/// two streaming passes) → the summary. A scan that lacks a word gets NaN in that channel's
/// column (the explicit marker), never a shift.
fn channels(a: ChannelsArgs) -> Result<()> {
    let map_file = (a.map != "prdl").then(|| Path::new(&a.map));
    let format_file =
        (!matches!(a.format.as_str(), "tagged" | "prdl")).then(|| Path::new(&a.format));
    crate::common::guard_outputs(&[Some(&a.file), map_file, format_file], &[a.out.as_deref()])?;
    if !(a.rate > 0.0 && a.rate.is_finite()) {
        bail!(
            "--rate = {} must be > 0 Hz (the sample rate of each channel)",
            a.rate
        );
    }
    let mut spec = ChannelsSpec::new(channel_map(&a.map)?, a.rate);
    // Options are checked before the file is read.
    spec.mask = a.mask.as_deref().map(parse_mask).transpose()?;
    let (report, sync) = if a.format == "tagged" {
        (tagged_channels(&a, &spec)?, None)
    } else {
        let format = frame_format(&a.format)?;
        if spec.mask.is_some() {
            bail!("--mask = {}: a PCM frame carries every channel; --mask is for tagged-word files (--format tagged)", a.mask.as_deref().unwrap_or_default());
        }
        let (report, summary) = pcm_channels(&a, &spec, &format)?;
        (report, Some(summary))
    };
    if a.json {
        return print_json(&channels_json(&report, sync.as_ref()));
    }
    print_channels(&a, &report, sync.as_ref());
    Ok(())
}

/// The `--json` summary of `daq channels`.
fn channels_json(r: &ChannelsReport, sync: Option<&SyncSummary>) -> serde_json::Value {
    let mut v = json!({
        "words": r.words,
        "channels": r.channels.iter().map(|c| json!({"id": c.id, "words": c.words, "enabled": c.enabled})).collect::<Vec<_>>(),
        "scans": r.counts.scans,
        "incomplete_scans": r.counts.incomplete_scans,
        "missing_words": r.counts.missing.iter().sum::<u64>(),
        "unexpected_words": r.counts.unexpected,
        "ramp_jumps": r.ramp.as_ref().map(|r| r.jump_count),
        "ramp_lost_samples": r.ramp.as_ref().map(|r| r.lost_samples),
        "rotor_speed_hz": r.rotor_speed_hz,
        "carriage_speed_m_s": r.carriage.map(|c| c.speed),
        "mapped": r.mapped.iter().map(|c| json!({"id": c.id, "name": c.name, "unit": c.unit})).collect::<Vec<_>>(),
    });
    if let Some(s) = sync {
        v["frames"] = json!(s.frames);
        v["lost_frames"] = json!(s.lost_frames);
        v["lock_losses"] = json!(s.lock_losses);
    }
    v
}

/// The printed summary of `daq channels`.
fn print_channels(a: &ChannelsArgs, r: &ChannelsReport, sync: Option<&SyncSummary>) {
    if let Some(s) = sync {
        println!(
            "{}: {} frames decoded, {} frames lost in {} gap(s), {} loss(es) of lock",
            a.file.display(),
            s.frames,
            s.lost_frames,
            s.gaps,
            s.lock_losses
        );
    }
    println!(
        "{}: {} words, channels enabled {}",
        a.file.display(),
        r.words,
        r.enabled
    );
    println!("{:>8} {:>10} {:>9}", "channel", "words", "enabled");
    for c in &r.channels {
        let enabled = if c.enabled { "yes" } else { "no" };
        println!("{:>8} {:>10} {:>9}", c.id, c.words, enabled);
    }
    println!(
        "{} scans ({} incomplete), {} unexpected words",
        r.counts.scans, r.counts.incomplete_scans, r.counts.unexpected
    );
    match &r.ramp {
        Some(r) if r.jumps.is_empty() => println!("ramp channel: no jumps — no telemetry lost"),
        Some(r) => println!(
            "ramp channel: {} jump(s) — telemetry lost there",
            r.jump_count
        ),
        None => println!("no ramp channel in the map: lost data cannot be checked"),
    }
    if let Some(s) = r.rotor_speed_hz {
        println!(
            "rotor speed from the 1/rev pulse: {s:.4} Hz ({:.1} rpm)",
            s * 60.0
        );
    }
    if let Some(c) = r.carriage {
        println!(
            "carriage speed from the 10 ft pulses: {:.3} m/s (mean of {} intervals)",
            c.speed, c.intervals
        );
    }
    let mapped: Vec<String> = r
        .mapped
        .iter()
        .map(|c| format!("{} ({}, {})", c.id, c.name, c.unit))
        .collect();
    println!("mapped channels: {}", mapped.join(", "));
    if let Some(out) = &a.out {
        println!("wrote {}", out.display());
    }
}

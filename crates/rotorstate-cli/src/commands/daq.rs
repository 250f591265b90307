//! `rotorstate daq decode | channels`: the lab data path (docs/model.md §8).

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use clap::Subcommand;
use rotorstate::daq::{ChannelMask, ChannelsSpec};
use rotorstate::daq::{FrameFormat, SyncSettings};
use rotorstate_io::decode::{channels_file, decode_file, pcm_channels_file};
use rotorstate_io::decode::{load_channel_map, load_frame_format};
use rotorstate_io::decode::{ChannelsNote, DecodeSpec, Recording};
use rotorstate_io::telemetry::open_regular;
use rotorstate_report::render::daq as render;

use crate::common::{byte_progress, print_either, JSON_HELP};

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
    /// Write a simulated record as the lab would have recorded it — the buffer card's tagged
    /// words or a PCM bit stream — through a channel map: the test recording of the lab path.
    Synthesise(SynthesiseArgs),
}

#[derive(clap::Args, Debug)]
struct SynthesiseArgs {
    /// The record: a file from `rotorstate simulate` (Parquet or CSV) with the columns the map
    /// names (`b{k}_acc{i}_mps2`, `b{k}_pitch_rad`, `azimuth_rad`, …); one frame per row.
    input: PathBuf,
    /// What to write: `tagged` (16-bit little-endian tagged words, the PRDL buffer card) or
    /// `pcm` (a raw bit stream of `--format`).
    #[arg(long = "as", default_value = "tagged")]
    kind: rotorstate::daq::RecordingKind,
    /// Frame format: `prdl` or a TOML frame-format file as for `daq decode` (its data words are
    /// the channels of a frame, tagged or not).
    #[arg(long, default_value = "prdl")]
    format: String,
    /// Channel map: `prdl` or a channel-map or rig TOML file, as for `daq channels`. Each
    /// mapped column is turned back into volts through the inverse of its calibration and into
    /// the nearest 10-bit code; the 1/rev and ramp channels are generated from the azimuth.
    #[arg(long, default_value = "prdl")]
    map: String,
    /// The recording to write (written atomically).
    #[arg(long)]
    out: PathBuf,
    #[arg(long, help = JSON_HELP)]
    json: bool,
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
    /// Channel map (`prdl` or a channel-map or rig TOML file, as for `daq channels`): the
    /// frames go through the channels pipeline at `--frame-rate` (data word i is channel
    /// i + 1) and come out with the map's names, calibrations and units, `azimuth_rad` from the
    /// 1/rev channel — `b{k}_acc{i}_mps2`, `b{k}_pitch_rad` for the channels it places on a
    /// blade, the columns `estimate` reads. Words must be 10 bits.
    #[arg(long)]
    map: Option<String>,
    /// Output (.parquet or .csv): `time_s`, `frame`, and `ch{i}_v` per data word i (from 1), in V
    /// (b-bit codes over −5..+5 V; Parquet: codes of up to 10 bits stored as dictionary indices
    /// of volts); with `--map`, the columns of `daq channels`.
    #[arg(long)]
    out: Option<PathBuf>,
    #[arg(long, help = JSON_HELP)]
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
    #[arg(long, help = JSON_HELP)]
    json: bool,
}

/// Run `rotorstate daq`.
pub fn run(args: Args) -> Result<()> {
    match args.action {
        Action::Decode(a) => decode(a),
        Action::Channels(a) => channels(a),
        Action::Synthesise(a) => synthesise(a),
    }
}

/// A `warning:` line when most frame periods of a decoded stream were lost.
fn warn_if_mostly_lost(frames: u64, lost: u64, raw: &Path) {
    if let Some(w) = render::mostly_lost_warning(raw, frames, lost) {
        eprintln!("{w}");
    }
}

/// Refuse, before the file is read, a frame format (given as `--format NAME`) whose words the
/// channels pipeline cannot take, naming the option.
fn check_channels_format(name: &str, format: &FrameFormat) -> Result<()> {
    ChannelsSpec::check_format(format).map_err(|e| anyhow::anyhow!("--format {name}: {e}"))
}

/// The `warning:` lines of a channels extraction from `file`, as they arise.
fn channels_note(file: &Path) -> impl FnMut(ChannelsNote<'_>) + '_ {
    move |n| match n {
        ChannelsNote::Channels(w) => eprintln!("{}", render::channels_warning(file, w)),
        ChannelsNote::MostlyLost(s) => warn_if_mostly_lost(s.frames, s.lost_frames, file),
    }
}

/// `daq decode`: arguments → [`rotorstate_io::decode::decode_file`] → the summary.
fn decode(a: DecodeArgs) -> Result<()> {
    let format_file = (a.format != "prdl").then(|| Path::new(&a.format));
    let map_file = a.map.as_deref().filter(|&m| m != "prdl").map(Path::new);
    crate::common::guard_outputs(&[Some(&a.raw), format_file, map_file], &[a.out.as_deref()])?;
    let format = load_frame_format("--format", &a.format)?;
    let map = a
        .map
        .as_deref()
        .map(|m| load_channel_map("--map", m))
        .transpose()?;
    let settings = SyncSettings {
        max_sync_errors: a.max_sync_errors,
        check: a.check,
        flywheel: a.flywheel,
    };
    let (raw, out, frame_rate) = (&a.raw, a.out.as_deref(), a.frame_rate);
    let spec = DecodeSpec {
        raw,
        format,
        settings,
        frame_rate,
        out,
    };
    // The options are checked before the file is opened (the decoder checks them again), and
    // a refused one is named as the option it was given by.
    let options = [
        ("frame_rate", "--frame-rate"),
        ("sync.max_sync_errors", "--max-sync-errors"),
        ("sync.check", "--check"),
        ("sync.flywheel", "--flywheel"),
    ];
    spec.check().map_err(|e| e.renamed(&options))?;
    if let Some(map) = map {
        check_channels_format(&a.format, &spec.format)?;
        return decode_mapped(&a, ChannelsSpec::new(map, frame_rate), &spec);
    }
    let (_, size) = open_regular(&a.raw)?;
    let bar = byte_progress("decoding", size);
    let report = decode_file(&spec, |done, _| bar.set_position(done))?;
    bar.finish_and_clear();
    warn_if_mostly_lost(report.frames, report.lost_frames, &a.raw);
    print_either(
        a.json,
        || &report,
        || render::decode_text(&a.raw, &report, a.out.as_deref()),
    )
}

/// `daq decode --map`: the frames through the channels pipeline
/// ([`rotorstate_io::decode::pcm_channels_file`], the code path of `daq channels --format`)
/// with the decoder's options → the decoding summary and the channels.
fn decode_mapped(a: &DecodeArgs, channels: ChannelsSpec, spec: &DecodeSpec<'_>) -> Result<()> {
    let (raw, out) = (&a.raw, a.out.as_deref());
    let note = channels_note(raw);
    let (report, decoding) =
        pcm_channels_file(&channels, raw, &spec.format, spec.settings, out, note)?;
    print_either(
        a.json,
        || render::decode_mapped_json(&decoding, &report),
        || render::decode_mapped_text(raw, &decoding, &report, out),
    )
}

/// `daq channels`: arguments → [`rotorstate_io::decode::channels_file`] (two streaming passes
/// of the library's channels pipeline) → the summary. A scan that lacks a word gets NaN in that
/// channel's column (the explicit marker), never a shift.
fn channels(a: ChannelsArgs) -> Result<()> {
    let map_file = (a.map != "prdl").then(|| Path::new(&a.map));
    let format_file =
        (!matches!(a.format.as_str(), "tagged" | "prdl")).then(|| Path::new(&a.format));
    crate::common::guard_outputs(&[Some(&a.file), map_file, format_file], &[a.out.as_deref()])?;
    let mut spec = ChannelsSpec::new(load_channel_map("--map", &a.map)?, a.rate);
    spec.check_rate()
        .map_err(|e| e.renamed(&[("rate", "--rate")]))?;
    // Options are checked before the file is read.
    let mask = |m: &str| ChannelMask::parse(m).map_err(|e| anyhow::anyhow!("--mask = {e}"));
    spec.mask = a.mask.as_deref().map(mask).transpose()?;
    let format = (a.format != "tagged")
        .then(|| load_frame_format("--format", &a.format))
        .transpose()?;
    if let (Some(_), Some(m)) = (&format, &a.mask) {
        bail!("--mask = {m}: a PCM frame carries every channel; --mask is for tagged-word files (--format tagged)");
    }
    let recording = match &format {
        Some(format) => {
            check_channels_format(&a.format, format)?;
            Recording::Pcm {
                format,
                settings: SyncSettings::default(),
            }
        }
        None => Recording::Tagged,
    };
    let note = channels_note(&a.file);
    let (report, sync) = channels_file(&spec, &a.file, recording, a.out.as_deref(), note)?;
    let (file, out, sync) = (&a.file, a.out.as_deref(), sync.as_ref());
    let json = || render::channels_json(&report, sync);
    print_either(a.json, json, || {
        render::channels_text(file, &report, sync, out)
    })
}

/// `daq synthesise`: the record → [`rotorstate::daq::recording_bytes`] → the file, atomically,
/// and what it holds.
fn synthesise(a: SynthesiseArgs) -> Result<()> {
    let map_file = (a.map != "prdl").then(|| Path::new(&a.map));
    let format_file = (a.format != "prdl").then(|| Path::new(&a.format));
    let inputs = [Some(a.input.as_path()), map_file, format_file];
    crate::common::guard_outputs(&inputs, &[Some(&a.out)])?;
    let map = load_channel_map("--map", &a.map)?;
    let format = load_frame_format("--format", &a.format)?;
    let record = rotorstate_io::record::read_record(&a.input)?;
    let (bytes, report) = rotorstate::daq::recording_bytes(&record, &map, a.kind, &format)
        .map_err(|e| anyhow::anyhow!("{}: {e}", a.input.display()))?;
    rotorstate_io::atomic::write_atomically::<std::io::Error>(&a.out, |w| w.write_all(&bytes))
        .map_err(|e| anyhow::anyhow!("writing {}: {e}", a.out.display()))?;
    let rate = record.sample_time().ok().map(|dt| 1.0 / dt);
    let s = render::Synthesis {
        input: &a.input,
        out: &a.out,
        kind: a.kind,
        map: &map,
        report: &report,
        bytes: bytes.len(),
        rate_hz: rate,
    };
    print_either(
        a.json,
        || render::synthesis_json(&s),
        || render::synthesis_text(&s),
    )
}

//! The lab data path as file pipelines (docs/model.md §8): a raw PCM file decoded to a table of
//! frames ([`decode_file`], `rotorstate daq decode`), and a tagged-word or PCM file to a table
//! of calibrated channels ([`channels_file`], `rotorstate daq channels`). Both stream: memory
//! is one chunk of the raw file and one block of rows, whatever the file size.

use std::collections::BTreeMap;
use std::path::Path;

use rotorstate::config::ConfigError;
use rotorstate::daq::{
    mostly_lost, word_to_volts, ChannelMap, ChannelMask, ChannelsError, ChannelsReport,
    ChannelsRun, ChannelsSink, ChannelsSpec, ChannelsWarning, DaqError, DecodeReport, Frame,
    FrameFeed, FrameFormat, FrameFormatConfig, FrameSink, SyncSettings,
};
use rotorstate::record::columns::decoded_frame_columns;
use rotorstate::record::Record;
use thiserror::Error;

use crate::frames_parquet::FrameParquetWriter;
use crate::input::{read_input_text, InputError, TEXT_LIMIT};
use crate::record::{ColumnType, Format, RecordIoError, RecordWriter, Role, Schema};
use crate::telemetry::{
    decode_pcm_file, decode_pcm_file_with, for_each_tagged_chunk, TelemetryError,
};

/// Why a decoding or channel extraction stopped.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum DecodeError {
    /// The input file could not be read or decoded.
    #[error(transparent)]
    Telemetry(#[from] TelemetryError),
    /// The output file could not be written.
    #[error(transparent)]
    Output(#[from] RecordIoError),
    /// The summary could not be serialised into the output's metadata.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// The specification is refused ([`DecodeSpec::check`]).
    #[error(transparent)]
    Spec(#[from] ConfigError),
    /// A tagged-word file without a word.
    #[error("{path}: the file is empty: no tagged words found")]
    Empty {
        /// The file.
        path: String,
    },
    /// The channel map does not fit the channels found (tagged) or the frame (PCM).
    #[error("applying the channel map to the {what}")]
    Map {
        /// `channels 2, 3, 7-17` or `44 data words of a frame`.
        what: String,
        /// Why.
        #[source]
        error: DaqError,
    },
    /// The recording cannot give a result (too few complete scans, a ramp that never resets).
    #[error("{path}: {error}")]
    Data {
        /// The file.
        path: String,
        /// Why.
        error: DaqError,
    },
}

/// A frame format or channel map named on the command line that could not be had.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SpecError {
    /// Not `prdl`, so a file; it could not be read.
    #[error("{option} {spec}: not `prdl`, so a {what}")]
    Read {
        /// The option that named it (`--format`, `--map`).
        option: String,
        /// What was given.
        spec: String,
        /// `frame-format file`, `channel-map file`.
        what: &'static str,
        /// Why.
        #[source]
        error: Box<InputError>,
    },
    /// The file's content is not a valid frame format or channel map.
    #[error("{spec}")]
    Invalid {
        /// The file.
        spec: String,
        /// Why.
        #[source]
        error: ConfigError,
    },
}

/// The text of the file `spec` (given by `option`; `kind` of content, `what` file), or `None`
/// for the embedded `prdl`.
fn spec_text(
    option: &str,
    spec: &str,
    kind: &'static str,
    what: &'static str,
) -> Result<Option<String>, SpecError> {
    if spec == "prdl" {
        return Ok(None);
    }
    read_input_text(Path::new(spec), TEXT_LIMIT, kind)
        .map(Some)
        .map_err(|error| SpecError::Read {
            option: option.to_string(),
            spec: spec.to_string(),
            what,
            error: Box::new(error),
        })
}

/// The frame format `spec` given by `option`: `prdl` ([`FrameFormat::prdl`]) or a TOML
/// frame-format file ([`FrameFormatConfig::from_toml`], docs/model.md §8.1).
pub fn load_frame_format(option: &str, spec: &str) -> Result<FrameFormat, SpecError> {
    let Some(text) = spec_text(option, spec, "a frame format", "frame-format file")? else {
        return Ok(FrameFormat::prdl());
    };
    FrameFormatConfig::from_toml(&text).map_err(|error| SpecError::Invalid {
        spec: spec.to_string(),
        error,
    })
}

/// The channel map `spec` given by `option`: `prdl` ([`ChannelMap::prdl`]) or a channel-map
/// (or rig) TOML file (docs/model.md §8.3).
pub fn load_channel_map(option: &str, spec: &str) -> Result<ChannelMap, SpecError> {
    let Some(text) = spec_text(option, spec, "a channel map", "channel-map file")? else {
        return Ok(ChannelMap::prdl());
    };
    ChannelMap::from_toml(&text).map_err(|error| SpecError::Invalid {
        spec: spec.to_string(),
        error,
    })
}

/// What [`decode_file`] decodes: the raw file, its frame format and synchroniser settings,
/// the frame rate (frames/s) and the output table (`.parquet` or `.csv`; none: summary only).
#[derive(Debug, Clone)]
pub struct DecodeSpec<'a> {
    /// The raw PCM bit stream.
    pub raw: &'a Path,
    /// The frame format (docs/model.md §8.1).
    pub format: FrameFormat,
    /// Sync tolerance, lock check and flywheel.
    pub settings: SyncSettings,
    /// Frames per second: `time_s = frame / frame_rate`.
    pub frame_rate: f64,
    /// The output table, if any.
    pub out: Option<&'a Path>,
}

impl DecodeSpec<'_> {
    /// Check the settings before the file is opened: a frame rate > 0 frames/s (`frame_rate`)
    /// and the synchroniser's settings for the format ([`SyncSettings::check_for`]).
    ///
    /// # Errors
    /// [`ConfigError::Field`] naming the field (`frame_rate`, `sync.check`, …).
    pub fn check(&self) -> Result<(), ConfigError> {
        if !(self.frame_rate > 0.0 && self.frame_rate.is_finite()) {
            let rate = self.frame_rate;
            return Err(rotorstate::config::field(
                "frame_rate",
                rate,
                "must be > 0 frames/s",
            ));
        }
        self.settings.check_for(&self.format)
    }
}

/// Most lost spans listed in the output file's metadata (all are counted in `gaps`).
pub const METADATA_SPANS: usize = 10_000;

/// Frames decoded into rows (`time_s`, `frame`, the data words in volts), gathered per chunk
/// of the raw file (1 MiB: about 18 000 PRDL frames) and then handed to the writer: the CSV
/// output, and a Parquet output of words wider than `FrameParquetWriter` stores as codes.
struct RowSink {
    rows: Vec<f64>,
    frame_rate: f64,
    /// The format's word width, bits (the volts of a code depend on it).
    word_bits: u32,
    writer: RecordWriter,
}

impl FrameSink for RowSink {
    fn frame(&mut self, frame: &Frame<'_>) {
        let index = frame.index as f64;
        self.rows.push(index / self.frame_rate);
        self.rows.push(index);
        let bits = self.word_bits;
        self.rows
            .extend(frame.data().iter().map(|&code| word_to_volts(code, bits)));
    }
}

/// The widest word whose volts (`5·2^(1−b)` times an integer of at most `5·2^(b−1)`) are all
/// exact in `FLOAT` (24-bit significand); wider words are written as `DOUBLE`.
const FLOAT_EXACT_BITS: u32 = 22;

/// Where the frames go: nowhere (summary only), rows for a `RecordWriter`, or the Parquet
/// frame writer (codes bit-packed as they arrive, docs/model.md §11.1).
enum DecodeSink {
    Summary,
    // Both boxed: the writers are a few hundred bytes each, and the summary-only sink none.
    Rows(Box<RowSink>),
    Frames(Box<FrameParquetWriter>),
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
    fn open(spec: &DecodeSpec<'_>) -> Result<Self, RecordIoError> {
        let Some(out) = spec.out else {
            return Ok(DecodeSink::Summary);
        };
        let format = &spec.format;
        let mut meta = BTreeMap::new();
        meta.insert("rotorstate.source".into(), spec.raw.display().to_string());
        let parquet = Format::of(out, Role::Output)? == Format::Parquet;
        if parquet && FrameParquetWriter::supports(format.word_bits()) {
            let (words, bits) = (format.data_words(), format.word_bits());
            let w = FrameParquetWriter::create(out, words, bits, spec.frame_rate, meta)?;
            return Ok(DecodeSink::Frames(Box::new(w)));
        }
        let columns = decoded_frame_columns(format.data_words());
        // Volts of codes are multiples of 10/2^bits V, exact in `FLOAT` up to
        // FLOAT_EXACT_BITS (the writer checks): half the bytes of `DOUBLE`, read back as the
        // same `f64`.
        let mut types = vec![ColumnType::Double, ColumnType::Int64];
        let volts = if format.word_bits() <= FLOAT_EXACT_BITS {
            ColumnType::Float
        } else {
            ColumnType::Double
        };
        types.resize(columns.len(), volts);
        Ok(DecodeSink::Rows(Box::new(RowSink {
            rows: Vec::new(),
            frame_rate: spec.frame_rate,
            word_bits: format.word_bits(),
            writer: RecordWriter::create(out, &Schema::typed(columns, types), meta)?,
        })))
    }

    /// After each chunk of the raw file: the gathered rows to the writer, or the frame
    /// writer's first error.
    fn after_chunk(&mut self, width: usize) -> Result<(), RecordIoError> {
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

    fn finish(self, extra: BTreeMap<String, String>) -> Result<(), RecordIoError> {
        match self {
            DecodeSink::Summary => Ok(()),
            DecodeSink::Rows(s) => s.writer.finish_with(extra),
            DecodeSink::Frames(w) => w.finish(extra),
        }
    }
}

/// Decode a raw PCM file (docs/model.md §8.1) into the table `spec.out` (`time_s`, `frame`,
/// `ch{i}_v` in V), with the summary in its metadata (`rotorstate.daq.lost_frames`,
/// `rotorstate.daq.summary`, at most [`METADATA_SPANS`] spans listed). `progress(done, total)`
/// is called with the bytes read after each chunk. Returns the whole summary.
pub fn decode_file(
    spec: &DecodeSpec<'_>,
    mut progress: impl FnMut(u64, u64),
) -> Result<DecodeReport, DecodeError> {
    spec.check()?;
    let data_words = spec.format.data_words();
    let width = 2 + data_words;
    let mut sink = DecodeSink::open(spec)?;
    let summary = decode_pcm_file_with(
        spec.raw,
        &spec.format,
        spec.settings,
        &mut sink,
        |sink: &mut DecodeSink, done, total| -> Result<(), DecodeError> {
            sink.after_chunk(width)?;
            progress(done, total);
            Ok(())
        },
    )?;
    let report = DecodeReport::new(&summary, spec.frame_rate, data_words);
    if !matches!(sink, DecodeSink::Summary) {
        sink.finish(decode_metadata(&report)?)?;
    }
    Ok(report)
}

/// The output metadata of a decoded PCM stream (docs/model.md §8.1, §11): the frames lost
/// (`rotorstate.daq.lost_frames`) and the decoding summary with the lost spans located
/// (`rotorstate.daq.summary`: first frame, count, time in s, bit position; at most
/// [`METADATA_SPANS`] listed, `lost_listed` says how many).
fn decode_metadata(report: &DecodeReport) -> Result<BTreeMap<String, String>, serde_json::Error> {
    let mut extra = BTreeMap::new();
    extra.insert(
        "rotorstate.daq.lost_frames".into(),
        report.lost_frames.to_string(),
    );
    // The writer parses metadata back into a JSON tree for the sidecar (about 600 bytes a
    // span): list at most METADATA_SPANS there.
    let mut listed = report.clone();
    listed.lost.truncate(METADATA_SPANS);
    listed.lost_listed = listed.lost.len();
    extra.insert(
        "rotorstate.daq.summary".into(),
        serde_json::to_string(&listed)?,
    );
    Ok(extra)
}

/// The output metadata of a channels extraction (docs/model.md §8.3, §8.4, §11): the channel
/// map used (`rotorstate.daq.channel_map`: per channel its source `id`, `name`, output
/// `column`, `role`, `unit`, `gain`, `offset`, `polynomial`, `blade`, `sensor` —
/// [`rotorstate::daq::Channel`]'s serialisation), the telemetry lost and where
/// (`rotorstate.daq.lost_telemetry`, [`rotorstate::daq::LostTelemetry`]), the sample rate
/// (`rotorstate.daq.rate_hz`) and, of a PCM recording, the decoding summary with its lost
/// frames located ([`decode_metadata`]).
pub fn channels_metadata(
    spec: &ChannelsSpec,
    report: &ChannelsReport,
    decoding: Option<&DecodeReport>,
) -> Result<BTreeMap<String, String>, serde_json::Error> {
    let mut extra = match decoding {
        Some(d) => decode_metadata(d)?,
        None => BTreeMap::new(),
    };
    extra.insert(
        "rotorstate.daq.channel_map".into(),
        serde_json::to_string(&report.mapped)?,
    );
    extra.insert(
        "rotorstate.daq.lost_telemetry".into(),
        serde_json::to_string(&report.lost_telemetry())?,
    );
    extra.insert("rotorstate.daq.rate_hz".into(), spec.rate.to_string());
    Ok(extra)
}

/// A doubt raised while extracting channels, for the caller to show as it arises.
#[derive(Debug, Clone, Copy)]
pub enum ChannelsNote<'a> {
    /// The channels pipeline's warning (docs/model.md §8.2).
    Channels(&'a ChannelsWarning),
    /// Most frame periods of the PCM file were lost (its decoding summary).
    MostlyLost(&'a DecodeReport),
}

/// What kind of recording [`channels_file`] reads.
#[derive(Debug, Clone, Copy)]
pub enum Recording<'a> {
    /// The buffer card's tagged words (docs/model.md §8.2).
    Tagged,
    /// A raw PCM bit stream (docs/model.md §8.1): data word `i` is channel `i + 1`.
    Pcm {
        /// Its frame format.
        format: &'a FrameFormat,
        /// The synchroniser's settings (`daq channels` takes the defaults, `daq decode --map`
        /// its options).
        settings: SyncSettings,
    },
}

/// Each block of the library's channels run to the streaming table writer, the warnings to
/// the caller's `note`.
struct ChannelsOut<'a, N: FnMut(ChannelsNote<'_>)> {
    file: &'a Path,
    writer: Option<RecordWriter>,
    note: &'a mut N,
}

impl<'a, N: FnMut(ChannelsNote<'_>)> ChannelsOut<'a, N> {
    fn create(
        file: &'a Path,
        out: Option<&Path>,
        run: &ChannelsRun,
        note: &'a mut N,
    ) -> Result<Self, RecordIoError> {
        let writer = match out {
            Some(out) => {
                let names: Vec<String> = run.header().names().map(str::to_string).collect();
                let mut meta = BTreeMap::new();
                meta.insert("rotorstate.source".into(), file.display().to_string());
                Some(RecordWriter::create(out, &Schema::new(names), meta)?)
            }
            None => None,
        };
        Ok(ChannelsOut { file, writer, note })
    }

    /// The run's end: its checks (an error names the file), the file persisted with the
    /// map and the lost telemetry in its metadata ([`channels_metadata`]).
    fn finish(
        mut self,
        spec: &ChannelsSpec,
        run: ChannelsRun,
        decoding: Option<&DecodeReport>,
    ) -> Result<ChannelsReport, DecodeError> {
        let report = run.finish(&mut self).map_err(|e| match e {
            ChannelsError::Data(error) => DecodeError::Data {
                path: self.file.display().to_string(),
                error,
            },
            ChannelsError::Sink(e) => e,
        })?;
        if let Some(w) = self.writer {
            w.finish_with(channels_metadata(spec, &report, decoding)?)?;
        }
        Ok(report)
    }
}

impl<N: FnMut(ChannelsNote<'_>)> ChannelsSink for ChannelsOut<'_, N> {
    type Error = DecodeError;

    fn block(&mut self, block: Record) -> Result<(), DecodeError> {
        let Some(w) = &mut self.writer else {
            return Ok(());
        };
        let columns: Vec<&[f64]> = block.series().iter().map(|s| &s.values[..]).collect();
        Ok(w.write_columns(&columns)?)
    }

    fn warning(&mut self, warning: &ChannelsWarning) {
        (self.note)(ChannelsNote::Channels(warning));
    }
}

/// Extract the channels of `file` (docs/model.md §8.2, §8.3) in two streaming passes: a
/// tagged-word file, or a PCM bit stream ([`pcm_channels_file`]). Rows go to the table `out`
/// (if any), with [`channels_metadata`]; warnings to `note` as they arise. Returns the report
/// and, of a PCM file, the decoding summary.
pub fn channels_file(
    spec: &ChannelsSpec,
    file: &Path,
    recording: Recording<'_>,
    out: Option<&Path>,
    mut note: impl FnMut(ChannelsNote<'_>),
) -> Result<(ChannelsReport, Option<DecodeReport>), DecodeError> {
    match recording {
        Recording::Tagged => Ok((tagged_channels(spec, file, out, &mut note)?, None)),
        Recording::Pcm { format, settings } => {
            let (report, decoding) = pcm_channels_file(spec, file, format, settings, out, note)?;
            Ok((report, Some(decoding)))
        }
    }
}

/// The channels of a PCM bit stream `file` of `format` (docs/model.md §8.1–§8.3), decoded
/// twice by the frame synchroniser with `settings` (data word i is channel i + 1, a lost
/// frame period keeps its row with NaN in every channel): what `daq channels --format` and
/// `daq decode --map` run. Returns the report and the decoding summary (lost frames located
/// at `spec.rate` frames/s).
pub fn pcm_channels_file(
    spec: &ChannelsSpec,
    file: &Path,
    format: &FrameFormat,
    settings: SyncSettings,
    out: Option<&Path>,
    mut note: impl FnMut(ChannelsNote<'_>),
) -> Result<(ChannelsReport, DecodeReport), DecodeError> {
    settings.check_for(format)?;
    ChannelsSpec::check_format(format)?;
    let mut survey = spec.survey();
    decode_pcm_file(file, format, settings, &mut survey)?;
    let mut run = spec
        .frames(&survey, format)
        .map_err(|error| DecodeError::Map {
            what: format!("{} data words of a frame", format.data_words()),
            error,
        })?;
    let mut out = ChannelsOut::create(file, out, &run, &mut note)?;
    let mut feed = FrameFeed::new(&mut run, &mut out);
    let summary = decode_pcm_file_with(file, format, settings, &mut feed, |f, _, _| f.check())?;
    let decoding = DecodeReport::new(&summary, spec.rate, format.data_words());
    if mostly_lost(summary.frames, summary.lost_frames) {
        (out.note)(ChannelsNote::MostlyLost(&decoding));
    }
    let report = out.finish(spec, run, Some(&decoding))?;
    Ok((report, decoding))
}

/// Both passes over a tagged-word file (1 MiB chunks).
fn tagged_channels<N: FnMut(ChannelsNote<'_>)>(
    spec: &ChannelsSpec,
    file: &Path,
    out: Option<&Path>,
    note: &mut N,
) -> Result<ChannelsReport, DecodeError> {
    let mut survey = spec.survey();
    for_each_tagged_chunk(file, |words, _, _| {
        survey.push_words(words);
        Ok::<_, DecodeError>(())
    })?;
    if survey.words() == 0 {
        let path = file.display().to_string();
        return Err(DecodeError::Empty { path });
    }
    let mask: ChannelMask = spec.mask_for(&survey);
    let mut run = spec.tagged(&survey).map_err(|error| DecodeError::Map {
        what: format!("channels {mask}"),
        error,
    })?;
    let mut out = ChannelsOut::create(file, out, &run, note)?;
    for_each_tagged_chunk(file, |words, _, _| run.feed_words(words, &mut out))?;
    out.finish(spec, run, None)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rotorstate::daq::BitWriter;
    use rotorstate::record::Column;

    /// Frames of 12, 16, 24 and 32-bit words (and the PRDL's 10) decoded to CSV and Parquet:
    /// the full-scale code `2^b − 1` reads `5 − 10/2^b` V, code 0 reads −5 V and code
    /// `2^(b−1)` 0 V, typed out by hand (docs/model.md §8.1) — not the 10-bit scale, which put
    /// a 12-bit full-scale word at 35 V.
    #[test]
    fn words_of_every_width_decode_to_their_own_full_scale() {
        let pattern = 0xFE6B_2840u32;
        let cases: [(u32, f64); 5] = [
            (10, 4.990_234_375),
            (12, 4.997_558_593_75),
            (16, 4.999_847_412_109_375),
            (24, 4.999_999_403_953_552),
            (32, 4.999_999_997_671_694),
        ];
        let dir = tempfile::tempdir().unwrap();
        for (bits, full_scale_volts) in cases {
            let sync: Vec<u32> = if bits <= 16 {
                let mask = (1u32 << bits) - 1;
                vec![pattern >> (32 - bits), (pattern >> (32 - 2 * bits)) & mask]
            } else {
                vec![pattern >> (32 - bits)]
            };
            let format = FrameFormat::new(
                bits,
                sync.len() + 3,
                &sync,
                rotorstate::daq::BitOrder::MsbFirst,
            )
            .unwrap();
            let full_scale = u32::MAX >> (32 - bits);
            let mut w = BitWriter::new();
            for _ in 0..12 {
                let data = [full_scale, 0, 1 << (bits - 1)];
                format.encode_frame(&format.frame_with_data(&data), &mut w);
            }
            let raw = dir.path().join(format!("r{bits}.pcm"));
            std::fs::write(&raw, w.into_bytes()).unwrap();
            for ext in ["csv", "parquet"] {
                let out = dir.path().join(format!("f{bits}.{ext}"));
                let spec = DecodeSpec {
                    raw: &raw,
                    format: format.clone(),
                    settings: SyncSettings::default(),
                    frame_rate: 100.0,
                    out: Some(&out),
                };
                let report = decode_file(&spec, |_, _| {}).unwrap();
                assert_eq!(report.frames, 11, "{bits} bits");
                let t = crate::record::read_record(&out).unwrap();
                let volts = |i: usize| t.column(&Column::Word { index: i }.name()).unwrap();
                for row in 0..t.rows() {
                    let got = [volts(1)[row], volts(2)[row], volts(3)[row]];
                    let want = [full_scale_volts, -5.0, 0.0];
                    for (g, v) in got.iter().zip(want) {
                        assert!((g - v).abs() < 1e-15, "{bits} bits {ext}: {g} V, not {v} V");
                    }
                }
            }
        }
    }

    /// 30 PRDL frames whose word i of frame k is the code (7k + i) mod 1024, decoded to CSV:
    /// every row holds `frame / rate` and the volts of its codes (`−5 + code · 10/1024` V, the
    /// scale of docs/model.md §8.1); the last frame, with no sync after it, is counted lost.
    #[test]
    fn a_decoded_csv_holds_the_volts_of_the_encoded_codes() {
        let format = FrameFormat::prdl();
        let mut w = BitWriter::new();
        let code = |k: u64, i: usize| ((7 * k + i as u64) % 1024) as u32;
        for k in 0..30u64 {
            let data: Vec<u32> = (0..44).map(|i| code(k, i)).collect();
            format.encode_frame(&format.frame_with_data(&data), &mut w);
        }
        let dir = tempfile::tempdir().unwrap();
        let (raw, out) = (dir.path().join("r.pcm"), dir.path().join("f.csv"));
        std::fs::write(&raw, w.into_bytes()).unwrap();
        let spec = DecodeSpec {
            raw: &raw,
            format,
            settings: SyncSettings::default(),
            frame_rate: 500.0,
            out: Some(&out),
        };
        let report = decode_file(&spec, |_, _| {}).unwrap();
        assert_eq!((report.frames, report.lost_frames), (29, 1));
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = DecodeSpec {
                frame_rate: bad,
                ..spec.clone()
            }
            .check()
            .unwrap_err();
            assert_eq!(
                e.to_string(),
                format!("frame_rate = {bad} must be > 0 frames/s")
            );
        }
        let loose = SyncSettings {
            check: 0,
            ..SyncSettings::default()
        };
        let e = DecodeSpec {
            settings: loose,
            ..spec.clone()
        }
        .check()
        .unwrap_err();
        assert!(e.to_string().starts_with("sync.check = 0"), "{e}");
        assert_eq!(report.lost[0].time_s.to_bits(), (29.0f64 / 500.0).to_bits());
        let t = crate::record::read_csv(&out).unwrap();
        let (frame, time) = (t.column("frame").unwrap(), t.column("time_s").unwrap());
        for (row, &f) in frame.iter().enumerate() {
            assert_eq!(time[row].to_bits(), (f / 500.0).to_bits());
            for i in [0usize, 43] {
                let v = t.column(&Column::Word { index: i + 1 }.name()).unwrap()[row];
                let volts = -5.0 + code(f as u64, i) as f64 * 10.0 / 1024.0;
                assert_eq!(v.to_bits(), volts.to_bits());
            }
        }
    }
}

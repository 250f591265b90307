//! `rotorstate daq decode | channels` (docs/model.md §8.1–§8.4): the decoding summary as text,
//! the channels report as JSON and text, and the warnings of both.

use std::fmt::Write;
use std::path::Path;

use rotorstate::daq::{ChannelsReport, ChannelsWarning, DecodeReport};
use serde_json::{json, Value};

/// Lost spans printed in the text summary of `daq decode` (all are in `--json`).
pub const PRINTED_SPANS: usize = 20;

/// The text summary of `daq decode` of `raw` (lost spans with their time, s, and first bit);
/// `out` is the table written, if any.
pub fn decode_text(raw: &Path, r: &DecodeReport, out: Option<&Path>) -> String {
    let mut s = decoding_lines(raw, r, out.is_some());
    if let Some(out) = out {
        let _ = writeln!(s, "wrote {}", out.display());
    }
    s
}

/// The decoding summary's lines; `in_metadata`: an output file lists the spans not printed.
fn decoding_lines(raw: &Path, r: &DecodeReport, in_metadata: bool) -> String {
    let raw = raw.display();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{raw}: {} bits, {} frames decoded, {} frames lost in {} gap(s), {} loss(es) of lock, {} sync bit errors",
        r.bits, r.frames, r.lost_frames, r.gaps, r.lock_losses, r.sync_bit_errors
    );
    for l in r.lost.iter().take(PRINTED_SPANS) {
        let _ = writeln!(
            s,
            "  lost frames {}..{} (t = {:.4} s, from bit {})",
            l.first_frame,
            l.first_frame + l.count - 1,
            l.time_s,
            l.bit_position
        );
    }
    if r.gaps > PRINTED_SPANS as u64 {
        let listed = if in_metadata {
            " (listed in the output's rotorstate.daq.summary metadata)"
        } else {
            ""
        };
        let _ = writeln!(
            s,
            "  … and {} more gaps{listed}",
            r.gaps - PRINTED_SPANS as u64
        );
    }
    let _ = writeln!(
        s,
        "{} data channels per frame at {} frames/s",
        r.data_words_per_frame, r.frame_rate_hz
    );
    s
}

/// The `warning:` line for a decoded stream of `path` whose frame periods were mostly lost
/// ([`rotorstate::daq::mostly_lost`]), if they were.
pub fn mostly_lost_warning(path: &Path, frames: u64, lost_frames: u64) -> Option<String> {
    let periods = frames + lost_frames;
    rotorstate::daq::mostly_lost(frames, lost_frames).then(|| format!(
        "warning: {}: {lost_frames} of {periods} frame periods ({:.1} %) were lost: the recording is mostly damaged",
        path.display(),
        100.0 * lost_frames as f64 / periods as f64
    ))
}

/// The `warning:` line for a doubt of the channels pipeline on `path`.
pub fn channels_warning(path: &Path, warning: &ChannelsWarning) -> String {
    match warning {
        ChannelsWarning::FewCompleteScans(_) => format!("warning: {}: {warning}", path.display()),
        _ => format!("warning: {warning}"),
    }
}

/// The `--json` summary of `daq channels`: words per channel, scans, the ramp check, the
/// losses rows of NaN stand for (`gap_count`, `gap_rows`, `gaps` located), rotor speed (Hz),
/// carriage speed (m/s), the mapped channels (as in the output's `rotorstate.daq.channel_map`
/// metadata); of a PCM file also its frames.
pub fn channels_json(r: &ChannelsReport, sync: Option<&DecodeReport>) -> Value {
    let mut v = json!({
        "words": r.words,
        "channels": r.channels.iter().map(|c| json!({"id": c.id, "words": c.words, "enabled": c.enabled})).collect::<Vec<_>>(),
        "scans": r.counts.scans,
        "incomplete_scans": r.counts.incomplete_scans,
        "missing_words": r.counts.missing.iter().sum::<u64>(),
        "unexpected_words": r.counts.unexpected,
        "ramp_jumps": r.ramp.as_ref().map(|r| r.jump_count),
        "ramp_lost_samples": r.ramp.as_ref().map(|r| r.lost_samples),
        "ramp_jumps_at_samples": r.ramp.as_ref().map(|r| r.jumps.iter().map(|j| j.sample).collect::<Vec<_>>()),
        "gap_count": r.gap_count,
        "gap_rows": r.gap_rows,
        "gaps": r.gaps,
        "rotor_speed_hz": r.rotor_speed_hz,
        "carriage_speed_m_s": r.carriage.map(|c| c.speed),
        "mapped": r.mapped,
    });
    if let Some(s) = sync {
        v["frames"] = json!(s.frames);
        v["lost_frames"] = json!(s.lost_frames);
        v["lock_losses"] = json!(s.lock_losses);
    }
    v
}

/// The text summary of `daq channels` of `file`; `out` is the table written, if any.
pub fn channels_text(
    file: &Path,
    r: &ChannelsReport,
    sync: Option<&DecodeReport>,
    out: Option<&Path>,
) -> String {
    let (file, out) = (file.display(), out.map(Path::display));
    let mut s = String::new();
    if let Some(y) = sync {
        let _ = writeln!(
            s,
            "{file}: {} frames decoded, {} frames lost in {} gap(s), {} loss(es) of lock",
            y.frames, y.lost_frames, y.gaps, y.lock_losses
        );
    }
    let _ = writeln!(
        s,
        "{file}: {} words, channels enabled {}",
        r.words, r.enabled
    );
    let _ = writeln!(s, "{:>8} {:>10} {:>9}", "channel", "words", "enabled");
    for c in &r.channels {
        let enabled = if c.enabled { "yes" } else { "no" };
        let _ = writeln!(s, "{:>8} {:>10} {:>9}", c.id, c.words, enabled);
    }
    let _ = writeln!(
        s,
        "{} scans ({} incomplete), {} unexpected words",
        r.counts.scans, r.counts.incomplete_scans, r.counts.unexpected
    );
    let _ = match &r.ramp {
        Some(r) if r.jumps.is_empty() => writeln!(s, "ramp channel: no jumps — no telemetry lost"),
        Some(r) => writeln!(
            s,
            "ramp channel: {} jump(s), {} sample(s) lost",
            r.jump_count, r.lost_samples
        ),
        None => writeln!(s, "no ramp channel in the map: lost data cannot be checked"),
    };
    /// Gaps listed one by one in the text (all are in the JSON).
    const LISTED: usize = 10;
    for g in r.gaps.iter().take(LISTED) {
        let _ = writeln!(
            s,
            "  telemetry lost at t = {:.4} s: {} row(s) of NaN keep the later rows at their time",
            g.time_s, g.rows
        );
    }
    if r.gaps.len() > LISTED {
        let more = r.gaps.len() - LISTED;
        let _ = writeln!(
            s,
            "  … and {more} more gap(s), {} rows of NaN in all",
            r.gap_rows
        );
    }
    if let Some(f) = r.rotor_speed_hz {
        let rpm = f * 60.0;
        let _ = writeln!(
            s,
            "rotor speed from the 1/rev pulse: {f:.4} Hz ({rpm:.1} rpm)"
        );
    }
    if let Some(c) = r.carriage {
        let _ = writeln!(
            s,
            "carriage speed from the 10 ft pulses: {:.3} m/s (mean of {} intervals)",
            c.speed, c.intervals
        );
    }
    let mapped: Vec<String> = r
        .mapped
        .iter()
        .map(|c| format!("{} ({}, {}) → {}", c.id, c.name, c.unit, c.column_name()))
        .collect();
    let _ = writeln!(s, "mapped channels: {}", mapped.join(", "));
    if let Some(out) = out {
        let _ = writeln!(s, "wrote {out}");
    }
    s
}

/// The `--json` summary of `daq decode --map`: the decoding summary's keys (as without
/// `--map`: frames, lost frames located, …) and the channels report under `channels`
/// ([`channels_json`]).
pub fn decode_mapped_json(decoding: &DecodeReport, channels: &ChannelsReport) -> Value {
    let mut v = serde_json::to_value(decoding).unwrap_or(Value::Null);
    v["channels"] = channels_json(channels, None);
    v
}

/// The text summary of `daq decode --map` of `raw`: the decoding summary ([`decode_text`],
/// lost frames located), then the channels ([`channels_text`]); `out` is the table written.
pub fn decode_mapped_text(
    raw: &Path,
    decoding: &DecodeReport,
    channels: &ChannelsReport,
    out: Option<&Path>,
) -> String {
    decoding_lines(raw, decoding, out.is_some()) + &channels_text(raw, channels, None, out)
}

/// A synthesised recording (`daq synthesise`): what was read and written, and what the
/// recording holds ([`rotorstate::daq::SynthesisReport`]).
#[derive(Debug, Clone, Copy)]
pub struct Synthesis<'a> {
    /// The record read.
    pub input: &'a std::path::Path,
    /// The recording written.
    pub out: &'a std::path::Path,
    /// Tagged words or PCM.
    pub kind: rotorstate::daq::RecordingKind,
    /// The channel map used.
    pub map: &'a rotorstate::daq::ChannelMap,
    /// Frames, pulses and clipped samples.
    pub report: &'a rotorstate::daq::SynthesisReport,
    /// Size of the recording, bytes.
    pub bytes: usize,
    /// Frame rate (the record's sample rate), Hz, when the record has a regular `time_s`.
    pub rate_hz: Option<f64>,
}

fn kind_name(kind: rotorstate::daq::RecordingKind) -> &'static str {
    match kind {
        rotorstate::daq::RecordingKind::Tagged => "tagged",
        rotorstate::daq::RecordingKind::Pcm => "pcm",
    }
}

/// `{"kind", "frames", "rate_hz", "pulses", "bytes", "clipped": {channel: samples}, "out"}`.
pub fn synthesis_json(s: &Synthesis<'_>) -> serde_json::Value {
    let clipped: serde_json::Map<String, serde_json::Value> = (s.map.channels().iter())
        .zip(&s.report.clipped)
        .map(|(c, n)| (c.name.clone(), (*n).into()))
        .collect();
    serde_json::json!({
        "kind": kind_name(s.kind),
        "frames": s.report.frames,
        "rate_hz": s.rate_hz,
        "pulses": s.report.pulses,
        "bytes": s.bytes,
        "clipped": clipped,
        "out": s.out.display().to_string(),
    })
}

/// The synthesis in words, a warning line per channel with clipped samples.
pub fn synthesis_text(s: &Synthesis<'_>) -> String {
    let rate = s
        .rate_hz
        .map(|r| format!(" at {} Hz", super::format::num(r, 6)))
        .unwrap_or_default();
    let mut t = format!(
        "{} recording of {}: {} frames{rate}, {} 1/rev pulses, {} channels mapped, {} bytes\n",
        kind_name(s.kind),
        s.input.display(),
        s.report.frames,
        s.report.pulses,
        s.map.channels().len(),
        s.bytes
    );
    for (c, n) in s.map.channels().iter().zip(&s.report.clipped) {
        if *n > 0 {
            t += &format!(
                "warning: channel {} ({}) clipped at the converter's range in {n} samples\n",
                c.id, c.name
            );
        }
    }
    t + &format!("wrote {}\n", s.out.display())
}

//! Recordings synthesised from a [`Record`] (docs/model.md §8): a simulated run written as the
//! lab would have recorded it — PCM frames, or the buffer card's tagged words — through a
//! channel map, so that the whole lab path (recording → `daq` → `estimate` → `identify`) can be
//! tested against the simulation's truth, and a live `replay` can stream a known run.
//!
//! Every mapped channel becomes one data word per frame (data word `i` is channel
//! `first_channel + i`, one frame per record row):
//! - a channel the map places on a blade ([`Channel::column`]) carries that column, turned back
//!   into volts through the inverse of its linear calibration (`V = (value − offset)/gain`) and
//!   into the nearest 10-bit code; values beyond −5…+4.99 V are clipped and counted;
//! - the `one-per-rev` channel carries a pulse at each passage of the reference blade through
//!   ψ = 0, shaped so that a threshold halfway up, interpolated linearly between samples, crosses
//!   at the passage ([`PULSE_CODES`]);
//! - the `ramp` channel rises [`RAMP_STEP`] codes a sample and restarts at each 1/rev pulse
//!   (before the first pulse it stands where the revolution in progress puts it);
//! - a channel named like a record column with its unit (`{name}_{unit}`) carries that column;
//! - any other channel, and unmapped data words, read 0 V (code 512).

use std::f64::consts::TAU;

use super::channel_map::{Channel, ChannelMap, ChannelRole};
use super::error::DaqError;
use super::format::{BitWriter, FrameFormat};
use super::tagged::{BufferCard, VALUE_BITS, VOLTS_PER_CODE};
use crate::record::{Column, Record};

/// Code of 0 V (offset binary: code 0 is −5 V).
const ZERO_CODE: i64 = 512;
/// The largest code.
const MAX_CODE: i64 = (1 << VALUE_BITS) - 1;
/// Height of the synthesised 1/rev pulse above 0 V, codes (400 codes = 3.906 25 V).
pub const PULSE_CODES: i64 = 400;
/// Rise of the synthesised ramp per sample, codes.
pub const RAMP_STEP: i64 = 4;

/// What a synthesised recording holds beyond its bytes.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct SynthesisReport {
    /// Frames written (one per record row).
    pub frames: usize,
    /// Samples clipped to the converter's range, per mapped channel (map order).
    pub clipped: Vec<usize>,
    /// 1/rev pulses written.
    pub pulses: usize,
}

/// Where a data word's values come from.
enum Source<'a> {
    Values(&'a [f64], f64, f64),
    Pulse,
    Ramp,
    Zero,
}

/// The source of one mapped channel's samples in `record`.
fn source<'a>(channel: &Channel, record: &'a Record) -> Result<Source<'a>, DaqError> {
    let calibrated = |values: &'a [f64]| match channel.polynomial.as_slice() {
        [offset] => Err(format!(
            "polynomial [{offset}] is constant: volts cannot be recovered"
        )),
        [offset, gain] => Ok(Source::Values(values, *offset, *gain)),
        p => Err(format!(
            "polynomial of degree {} cannot be inverted here: give gain and offset",
            p.len() - 1
        )),
    };
    let unusable = |reason: String| DaqError::Signal {
        signal: channel.name.clone(),
        reason,
    };
    match (channel.column, channel.role) {
        (Some(column), _) => {
            let values = record
                .quantity(column)
                .map_err(|e| unusable(e.to_string()))?;
            calibrated(values).map_err(unusable)
        }
        (None, Some(ChannelRole::OnePerRev)) => Ok(Source::Pulse),
        (None, Some(ChannelRole::Ramp)) => Ok(Source::Ramp),
        (None, _) => match record.get(&channel.column_name()) {
            Some(values) => calibrated(values).map_err(unusable),
            None => Ok(Source::Zero),
        },
    }
}

/// Fractions `f ∈ (0, 1]` of the sample step at which the reference blade passes ψ = 0,
/// indexed by the sample after the passage (`None` where there is none).
fn passages(azimuth: &[f64]) -> Vec<Option<f64>> {
    let mut out = vec![None; azimuth.len()];
    for i in 1..azimuth.len() {
        let (a, b) = (azimuth[i - 1], azimuth[i]);
        let turns = ((b / TAU).floor() - (a / TAU).floor()) as i64;
        let step = b - a;
        if turns == 1 && step > 0.0 {
            let zero = (b / TAU).floor() * TAU;
            out[i] = Some(((zero - a) / step).clamp(f64::MIN_POSITIVE, 1.0));
        } else if b < a && a - b > std::f64::consts::PI {
            // A wrapped azimuth in [0, 2π): the passage is where it restarts.
            let unwrapped = b + TAU;
            out[i] = Some(((TAU - a) / (unwrapped - a)).clamp(f64::MIN_POSITIVE, 1.0));
        }
    }
    out
}

/// Samples since the last passage through ψ = 0 at the first row of `azimuth` (rad), from its
/// first step: `⌊(ψ₀ mod 2π)/Δψ⌋`, the count the ramp would have reached (`None` for fewer than
/// two samples or a step that is not a forward one under half a revolution).
fn samples_into_revolution(azimuth: &[f64]) -> Option<i64> {
    let (&a0, &a1) = (azimuth.first()?, azimuth.get(1)?);
    let step = (a1 - a0).rem_euclid(TAU);
    (step > 0.0 && step < std::f64::consts::PI && a0.is_finite())
        .then(|| (a0.rem_euclid(TAU) / step).floor() as i64)
}

/// The data words of every frame of `record` through `map`, one frame per row, handed to
/// `each(frame, data)` in order (`data.len() == data_words`; data word `i` is channel
/// `first_channel + i`).
///
/// # Errors
/// [`DaqError::Signal`] for a mapped column the record lacks or a calibration that cannot be
/// inverted, or for a `one-per-rev` channel without an `azimuth_rad` column.
pub fn synthesise_frames(
    record: &Record,
    map: &ChannelMap,
    data_words: usize,
    first_channel: u8,
    mut each: impl FnMut(usize, &[u32]),
) -> Result<SynthesisReport, DaqError> {
    let sources: Vec<(usize, Source)> = map
        .channels()
        .iter()
        .filter_map(|c| {
            let word = usize::from(c.id).checked_sub(usize::from(first_channel))?;
            (word < data_words).then(|| source(c, record).map(|s| (word, s)))
        })
        .collect::<Result<_, _>>()?;
    let pulse = if sources.iter().any(|(_, s)| matches!(s, Source::Pulse)) {
        let azimuth = record
            .quantity(Column::Azimuth)
            .map_err(|e| DaqError::Signal {
                signal: "one-per-rev".into(),
                reason: e.to_string(),
            })?;
        passages(azimuth)
    } else {
        vec![None; record.rows()]
    };
    let mut report = SynthesisReport {
        frames: record.rows(),
        clipped: vec![0; sources.len()],
        pulses: pulse.iter().flatten().count(),
    };
    let mut data = vec![ZERO_CODE as u32; data_words];
    // Samples since the last pulse (`None` before the first). Before the first pulse the ramp
    // stands where the revolution in progress puts it, as a recording started mid-revolution
    // finds it (else the shortened first revolution would read as lost samples).
    let mut since_pulse: Option<i64> = None;
    let ramp_start = if sources.iter().any(|(_, s)| matches!(s, Source::Ramp)) {
        record
            .quantity(Column::Azimuth)
            .ok()
            .and_then(samples_into_revolution)
            .unwrap_or(0)
    } else {
        0
    };
    for row in 0..record.rows() {
        if pulse[row].is_some() {
            since_pulse = Some(0);
        }
        let next = pulse.get(row + 1).copied().flatten();
        for (k, (word, src)) in sources.iter().enumerate() {
            let code = match src {
                Source::Values(values, offset, gain) => {
                    let exact = ZERO_CODE as f64 + (values[row] - offset) / gain / VOLTS_PER_CODE;
                    let code = exact.round();
                    if !(0.0..=MAX_CODE as f64).contains(&code) {
                        report.clipped[k] += 1;
                    }
                    code.clamp(0.0, MAX_CODE as f64) as i64
                }
                Source::Pulse => ZERO_CODE + pulse_code(pulse[row], next, since_pulse),
                Source::Ramp => {
                    let n = since_pulse.unwrap_or(ramp_start + row as i64);
                    ZERO_CODE - 256 + (n * RAMP_STEP).rem_euclid(768)
                }
                Source::Zero => ZERO_CODE,
            };
            data[*word] = code as u32;
        }
        each(row, &data);
        since_pulse = since_pulse.map(|n| n + 1);
    }
    Ok(report)
}

/// The pulse channel's height above 0 V at a sample, codes: the edge straddles the half-height
/// threshold so that linear interpolation crosses it at the passage — the sample before a
/// passage at fraction `f` reads `(1 − f)/2` of the height (set through `next`), the sample
/// after it `1 − f/2`; the pulse stays up two more samples.
fn pulse_code(here: Option<f64>, next: Option<f64>, since_pulse: Option<i64>) -> i64 {
    let h = PULSE_CODES as f64;
    if let Some(f) = here {
        return (h * (1.0 - f / 2.0)).round() as i64;
    }
    if let Some(f) = next {
        return (h * (1.0 - f) / 2.0).round() as i64;
    }
    if since_pulse.is_some_and(|n| (1..=2).contains(&n)) {
        PULSE_CODES
    } else {
        0
    }
}

/// A PCM recording of `record`: every frame sync words then data words, bit-packed as `format`
/// says.
///
/// # Errors
/// As [`synthesise_frames`].
pub fn pcm_recording(
    record: &Record,
    map: &ChannelMap,
    format: &FrameFormat,
) -> Result<(Vec<u8>, SynthesisReport), DaqError> {
    let mut writer = BitWriter::new();
    let report = synthesise_frames(record, map, format.data_words(), 1, |_, data| {
        format.encode_frame(&format.frame_with_data(data), &mut writer);
    })?;
    Ok((writer.into_bytes(), report))
}

/// A tagged-word recording of `record` as the buffer card `card` passes it (its mask and
/// frame-clock divide), for frames of `data_words` data words.
///
/// # Errors
/// As [`synthesise_frames`].
pub fn tagged_recording(
    record: &Record,
    map: &ChannelMap,
    card: &BufferCard,
    data_words: usize,
) -> Result<(Vec<u16>, SynthesisReport), DaqError> {
    let mut words = Vec::new();
    let report = synthesise_frames(
        record,
        map,
        data_words,
        card.first_channel,
        |frame, data| {
            card.tag_frame(frame as u64, data, &mut words);
        },
    )?;
    Ok((words, report))
}

/// What kind of recording [`recording_bytes`] writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecordingKind {
    /// The buffer card's tagged words, 16-bit little-endian (every mapped channel enabled,
    /// frame-clock divide 1, data word 0 is channel 1: the PRDL card).
    Tagged,
    /// A raw PCM bit stream of the frame format.
    Pcm,
}

/// `tagged` or `pcm` ([`crate::config::choice`]).
impl std::str::FromStr for RecordingKind {
    type Err = crate::config::ConfigError;
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        crate::config::choice(
            text,
            &[
                ("tagged", RecordingKind::Tagged),
                ("pcm", RecordingKind::Pcm),
            ],
        )
    }
}

/// The bytes of a recording of `record` as the lab would have written it (module docs): one
/// frame of `format` per row, through `map`; the file `daq channels` (tagged words, or PCM with
/// `--format`) and `daq decode --map` read back.
///
/// # Errors
/// As [`synthesise_frames`].
pub fn recording_bytes(
    record: &Record,
    map: &ChannelMap,
    kind: RecordingKind,
    format: &FrameFormat,
) -> Result<(Vec<u8>, SynthesisReport), DaqError> {
    match kind {
        RecordingKind::Pcm => pcm_recording(record, map, format),
        RecordingKind::Tagged => {
            let card = BufferCard {
                mask: map.mask(),
                divide: 1,
                first_channel: 1,
            };
            let (words, report) = tagged_recording(record, map, &card, format.data_words())?;
            Ok((super::tagged::words_to_le_bytes(&words), report))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::daq::{demultiplex, ChannelMask};
    use crate::record::Series;

    const MAP: &str = r#"
[[channel]]
id = 2
name = "one_per_rev"
role = "one-per-rev"
[[channel]]
id = 3
name = "ramp"
role = "ramp"
[[channel]]
id = 10
name = "accel_root"
role = "blade-acceleration"
unit = "m/s^2"
gain = 20.0
offset = 1.5
blade = 1
sensor = 1
"#;

    /// 3.7 revolutions at 200 samples a second, 10.3 rad/s, with a known acceleration.
    fn record() -> Record {
        let n = 450;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / 200.0).collect();
        let psi: Vec<f64> = t.iter().map(|t| (0.3 + 10.3 * t).rem_euclid(TAU)).collect();
        let acc: Vec<f64> = t.iter().map(|t| 40.0 * (7.0 * t).sin()).collect();
        Record::new(vec![
            Series::new("time_s", t),
            Series::new("azimuth_rad", psi),
            Series::new("b1_acc1_mps2", acc),
        ])
        .unwrap()
    }

    #[test]
    fn tagged_words_carry_each_mapped_column_within_half_a_code() {
        let (record, map) = (record(), ChannelMap::from_toml(MAP).unwrap());
        let card = BufferCard {
            mask: ChannelMask::from_channels([2, 3, 10]).unwrap(),
            divide: 1,
            first_channel: 1,
        };
        let (words, report) = tagged_recording(&record, &map, &card, 44).unwrap();
        assert_eq!(report.frames, 450);
        assert_eq!(report.clipped, vec![0, 0, 0]);
        // 0.3 + 10.3 · 2.245 s spans 3.73 turns: passages at turns 1, 2 and 3.
        assert_eq!(report.pulses, 3);
        let demux = demultiplex(&words, &map.mask()).unwrap();
        let converted = map.convert(&demux).unwrap();
        let (channel, values) = &converted[2];
        assert_eq!(channel.column_name(), "b1_acc1_mps2");
        let truth = record.column("b1_acc1_mps2").unwrap();
        assert_eq!(values.len(), truth.len());
        // Half a code through the gain: 0.5 · 10/1024 V · 20 (m/s²)/V.
        let half_code = 0.5 * VOLTS_PER_CODE * 20.0;
        for (v, t) in values.iter().zip(truth) {
            assert!((v - t).abs() <= half_code * (1.0 + 1e-12), "{v} vs {t}");
        }
    }

    #[test]
    fn the_pulse_crosses_half_height_at_the_passage_through_zero_azimuth() {
        let (record, map) = (record(), ChannelMap::from_toml(MAP).unwrap());
        let mut pulse = Vec::new();
        synthesise_frames(&record, &map, 44, 1, |_, data| {
            pulse.push(f64::from(data[1]))
        })
        .unwrap();
        let threshold = ZERO_CODE as f64 + PULSE_CODES as f64 / 2.0;
        let edges: Vec<f64> = (1..pulse.len())
            .filter(|&i| pulse[i - 1] < threshold && pulse[i] >= threshold)
            .map(|i| (i - 1) as f64 + (threshold - pulse[i - 1]) / (pulse[i] - pulse[i - 1]))
            .collect();
        // ψ = 0.3 + 10.3 t passes 2πm at t = (2πm − 0.3)/10.3, sample 200 t.
        let expected: Vec<f64> = (1..=3)
            .map(|m| 200.0 * (TAU * m as f64 - 0.3) / 10.3)
            .collect();
        assert_eq!(edges.len(), expected.len());
        for (e, x) in edges.iter().zip(&expected) {
            // Rounding the two edge samples to whole codes moves the crossing by at most half
            // a code over the rise per sample (200 codes, 199 after rounding).
            assert!((e - x).abs() <= 0.5 / 199.0, "edge {e} vs {x}");
        }
    }

    #[test]
    fn a_missing_column_and_a_nonlinear_calibration_are_refused_naming_the_channel() {
        let record = record();
        let pitch = "[[channel]]\nid = 7\nname = \"pitch\"\nrole = \"blade-pitch\"\nunit = \"rad\"\nblade = 2\n";
        let e = synthesise_frames(
            &record,
            &ChannelMap::from_toml(pitch).unwrap(),
            44,
            1,
            |_, _| {},
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("pitch") && e.contains("b2_pitch_rad"), "{e}");
        let cubic = "[[channel]]\nid = 10\nname = \"acc\"\nrole = \"blade-acceleration\"\nunit = \"m/s^2\"\npolynomial = [0.0, 1.0, 0.1]\nblade = 1\nsensor = 1\n";
        let e = synthesise_frames(
            &record,
            &ChannelMap::from_toml(cubic).unwrap(),
            44,
            1,
            |_, _| {},
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("acc") && e.contains("degree 2"), "{e}");
    }
}

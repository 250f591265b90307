//! The channels pipeline on recordings synthesised from a known record (`daq::recording`): the
//! oracle is the record itself, through the map's calibration and the 10-bit quantisation, and
//! the analytic passages of its azimuth through 0.

use std::f64::consts::TAU;

use crate::daq::*;
use crate::record::{Record, Series};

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
id = 7
name = "pitch"
role = "blade-pitch"
unit = "rad"
gain = 0.01
blade = 1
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

/// 3.7 revolutions at 200 samples a second, ψ = 0.3 + 10.3 t, with known signals.
fn record() -> Record {
    let n = 450;
    let t: Vec<f64> = (0..n).map(|i| i as f64 / 200.0).collect();
    let psi: Vec<f64> = t.iter().map(|t| 0.3 + 10.3 * t).collect();
    let acc: Vec<f64> = t.iter().map(|t| 40.0 * (7.0 * t).sin()).collect();
    let pitch: Vec<f64> = t.iter().map(|t| 0.02 * (3.0 * t).cos()).collect();
    Record::new(vec![
        Series::new("time_s", t),
        Series::new("azimuth_rad", psi),
        Series::new("b1_pitch_rad", pitch),
        Series::new("b1_acc1_mps2", acc),
    ])
    .unwrap()
}

fn spec() -> ChannelsSpec {
    ChannelsSpec::new(ChannelMap::from_toml(MAP).unwrap(), 200.0)
}

fn tagged() -> (Record, ChannelsReport) {
    let card = BufferCard {
        mask: ChannelMask::from_channels([2, 3, 7, 10]).unwrap(),
        divide: 1,
        first_channel: 1,
    };
    let (words, _) = tagged_recording(&record(), &spec().map, &card, 44).unwrap();
    channels_of_words(&spec(), &words).unwrap()
}

#[test]
fn tagged_words_come_back_as_the_record_within_half_a_code_under_the_projects_names() {
    let (out, report) = tagged();
    let truth = record();
    assert_eq!(
        out.names().collect::<Vec<_>>(),
        report
            .columns
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>()
    );
    assert_eq!(
        report.columns,
        [
            "time_s",
            "azimuth_rad",
            "one_per_rev_v",
            "ramp_v",
            "b1_pitch_rad",
            "b1_acc1_mps2"
        ]
    );
    assert_eq!(out.series()[5].unit, "m/s^2");
    assert_eq!(out.series()[4].unit, "rad");
    assert_eq!(out.rows(), 450);
    assert_eq!(
        (report.counts.scans, report.counts.incomplete_scans),
        (450, 0)
    );
    assert_eq!(report.ramp.as_ref().map(|r| r.jump_count), Some(0));
    // ψ = 0.3 + 10.3 t passes 2π, 4π, 6π in 2.245 s.
    assert_eq!(report.pulses, Some(3));
    let speed = report.rotor_speed_hz.unwrap();
    assert!((speed - 10.3 / TAU).abs() < 1e-4 * speed, "{speed}");
    for (name, gain) in [("b1_acc1_mps2", 20.0), ("b1_pitch_rad", 0.01)] {
        // Half a code through the gain: 0.5 · 10/1024 V · gain.
        let half_code = 0.5 * VOLTS_PER_CODE * gain * (1.0 + 1e-12);
        for (v, t) in out
            .column(name)
            .unwrap()
            .iter()
            .zip(truth.column(name).unwrap())
        {
            assert!((v - t).abs() <= half_code, "{name}: {v} vs {t}");
        }
    }
    // Pulse 0 is the passage through 2π. Each pulse time is off by at most half a code over
    // the 199-code rise of a sample (docs/model.md §8.3): 0.5/199/200 s = 1.3e-5 s, i.e.
    // 1.3e-4 rad at 10.3 rad/s; the speed of the first revolution, which the 0.6 s before the
    // first pulse are extrapolated at, is off by twice that over 0.61 s: 2.5e-4 rad more.
    let az = out.column("azimuth_rad").unwrap();
    for (k, (a, t)) in az
        .iter()
        .zip(truth.column("azimuth_rad").unwrap())
        .enumerate()
    {
        assert!((a - (t - TAU)).abs() < 5e-4, "row {k}: {a} vs {}", t - TAU);
    }
}

#[test]
fn scans_the_card_dropped_come_back_as_nan_rows_at_their_true_time() {
    // The recording of `tagged()` with the 30 scans of rows 200..230 cut out (the card lost
    // them): the ramp rises 31 steps across the cut, so 30 rows of NaN stand in for them and
    // every row keeps its time k/200 s, with the values after the cut those of the truth.
    let card = BufferCard {
        mask: ChannelMask::from_channels([2, 3, 7, 10]).unwrap(),
        divide: 1,
        first_channel: 1,
    };
    let (words, _) = tagged_recording(&record(), &spec().map, &card, 44).unwrap();
    let per_scan = words.len() / 450;
    assert_eq!(per_scan * 450, words.len());
    let cut: Vec<u16> = [&words[..200 * per_scan], &words[230 * per_scan..]].concat();
    let (out, report) = channels_of_words(&spec(), &cut).unwrap();
    assert_eq!(report.counts.scans, 420);
    assert_eq!(out.rows(), 450);
    assert_eq!(report.gap_rows, 30);
    assert_eq!(report.gaps.len(), 1);
    assert!(
        (report.gaps[0].time_s - 1.0).abs() < 1e-12,
        "{:?}",
        report.gaps
    );
    assert_eq!(report.ramp.as_ref().map(|r| r.lost_samples), Some(30));
    for (k, t) in out.column("time_s").unwrap().iter().enumerate() {
        assert!((t - k as f64 / 200.0).abs() < 1e-12, "row {k}: {t}");
    }
    let truth = record();
    let half_code = 0.5 * VOLTS_PER_CODE * 20.0 * (1.0 + 1e-12);
    let acc = out.column("b1_acc1_mps2").unwrap();
    for (k, (v, t)) in acc
        .iter()
        .zip(truth.column("b1_acc1_mps2").unwrap())
        .enumerate()
    {
        if (200..230).contains(&k) {
            assert!(v.is_nan(), "row {k}: {v}");
        } else {
            assert!((v - t).abs() <= half_code, "row {k}: {v} vs {t}");
        }
    }
    let speed = report.rotor_speed_hz.unwrap();
    assert!((speed - 10.3 / TAU).abs() < 1e-3 * speed, "{speed}");
}

#[test]
fn pcm_frames_give_the_same_rows_as_tagged_words_and_lost_frames_become_nan_rows() {
    let (tagged, _) = tagged();
    let format = FrameFormat::prdl();
    let (bytes, _) = pcm_recording(&record(), &spec().map, &format).unwrap();
    let (pcm, report, summary) =
        channels_of_pcm(&spec(), &format, SyncSettings::default(), &bytes).unwrap();
    // The last frame has no sync after it: lost (docs/model.md §8.1).
    assert_eq!((summary.frames, summary.lost_frames), (449, 1));
    assert_eq!(pcm.rows(), 449);
    assert_eq!(report.frames, Some(449));
    for (a, b) in pcm.series().iter().zip(tagged.series()) {
        assert_eq!(a.name, b.name);
        for (x, y) in a.values.iter().zip(&b.values) {
            assert_eq!(x.to_bits(), y.to_bits(), "{}", a.name);
        }
    }
    // Frames 100..=104 sent as zeros: 99 (no sync after it) to 104 are lost; their rows are
    // NaN, the time column stays uniform, and the ramp counts the six samples lost.
    let mut w = BitWriter::new();
    synthesise_frames(&record(), &spec().map, 44, 1, |k, data| {
        let frame = format.frame_with_data(data);
        let frame = if (100..105).contains(&k) {
            vec![0; 46]
        } else {
            frame
        };
        format.encode_frame(&frame, &mut w);
    })
    .unwrap();
    let (lost, report, _) =
        channels_of_pcm(&spec(), &format, SyncSettings::default(), &w.into_bytes()).unwrap();
    assert_eq!(lost.rows(), 449);
    assert_eq!(report.counts.incomplete_scans, 6);
    assert_eq!(report.ramp.as_ref().map(|r| r.lost_samples), Some(6));
    let acc = lost.column("b1_acc1_mps2").unwrap();
    let time = lost.column("time_s").unwrap();
    for k in 0..449 {
        assert_eq!(acc[k].is_nan(), (99..=104).contains(&k), "row {k}");
        assert_eq!(time[k].to_bits(), (k as f64 / 200.0).to_bits());
    }
}

#[test]
fn a_recording_of_less_than_a_ramp_cycle_and_one_that_is_not_scans_are_refused() {
    let card = BufferCard {
        mask: ChannelMask::from_channels([2, 3, 7, 10]).unwrap(),
        divide: 1,
        first_channel: 1,
    };
    let (words, _) = tagged_recording(&record(), &spec().map, &card, 44).unwrap();
    // 100 scans: the first pulse is at scan 116, so the ramp never resets.
    let e = channels_of_words(&spec(), &words[..400]).unwrap_err();
    assert_eq!(e, DaqError::RampCycle { scans: 100 });
    // The words in reverse order: every word starts a new scan.
    let reversed: Vec<u16> = words.iter().rev().copied().collect();
    let e = channels_of_words(&spec(), &reversed)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("only 0.0 % of the 1800 words form complete scans"),
        "{e}"
    );
}

#[test]
fn a_sample_rate_not_above_zero_is_refused_before_any_pass() {
    assert_eq!(
        ChannelsSpec::new(ChannelMap::prdl(), 1000.0).check_rate(),
        Ok(())
    );
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = ChannelsSpec::new(ChannelMap::prdl(), bad)
            .check_rate()
            .unwrap_err();
        let expected = format!("rate = {bad} must be > 0 Hz (the sample rate of each channel)");
        assert_eq!(e.to_string(), expected);
    }
}

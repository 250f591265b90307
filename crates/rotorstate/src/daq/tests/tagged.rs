//! Tagged words, channel maps and the housekeeping signals, against synthetic records whose
//! content is known by construction.

use approx::assert_relative_eq;

use crate::config::ConfigError;
use crate::daq::*;

fn prdl_card(divide: u32) -> BufferCard {
    BufferCard {
        mask: ChannelMap::prdl().mask(),
        divide,
        first_channel: 1,
    }
}

/// Data word `i` of frame `k`: a code that names both.
fn code(k: u64, i: usize) -> u32 {
    ((k * 7 + i as u64 * 13) % 1024) as u32
}

#[test]
fn pcm_frames_through_the_buffer_card_come_back_per_channel() {
    // Frames -> PCM bit stream -> synchroniser -> buffer card (divide 3, PRDL channels) ->
    // little-endian file bytes -> words -> demultiplex.
    let format = FrameFormat::prdl();
    let mut w = BitWriter::new();
    for k in 0..90u64 {
        let data: Vec<u32> = (0..44).map(|i| code(k, i)).collect();
        format.encode_frame(&format.frame_with_data(&data), &mut w);
    }
    let card = prdl_card(3);
    let mut words = Vec::new();
    let mut sync = FrameSynchronizer::new(format, SyncSettings::default()).unwrap();
    sync.feed(&w.into_bytes(), &mut |f: &Frame<'_>| {
        card.tag_frame(f.index, f.data(), &mut words)
    });
    // Frame 89, the last, has no sync after it to confirm it (and divide 3 skips it anyway).
    assert_eq!(sync.finish().frames, 89);
    assert_eq!(words.len(), 30 * 13);
    let bytes = words_to_le_bytes(&words);
    assert_eq!(words_from_le_bytes(&bytes).unwrap(), words);
    let d = demultiplex(&words, &card.mask).unwrap();
    assert_eq!(d.scans, 30);
    assert_eq!(d.incomplete_scans, 0);
    assert!(d.unexpected.is_empty());
    for c in card.mask.channels() {
        let expected: Vec<u16> = (0..30)
            .map(|s| code(3 * s, usize::from(c) - 1) as u16)
            .collect();
        assert_eq!(d.channel(c).unwrap(), &expected[..], "channel {c}");
    }
    assert_relative_eq!(card.sample_rate(1000.0), 1000.0 / 3.0, max_relative = 1e-15);
    let census = census(&words);
    assert_eq!(census.found, card.mask);
    assert_eq!(census.counts[17], 30);
    assert_eq!(census.found.to_string(), "2, 3, 7-17");
}

#[test]
fn getchn_flags_a_short_record_instead_of_padding() {
    let words: Vec<u16> = (0..5u16)
        .flat_map(|k| [tag(2, k), tag(3, 100 + k)])
        .collect();
    let r = getchn(&words, 3, 8);
    assert_eq!(r.codes, vec![100, 101, 102, 103, 104]);
    assert_eq!(r.missing, 3);
    assert_eq!(r.status, RecordStatus::Short { available: 5 });
    let r = getchn(&words, 2, 4);
    assert_eq!(r.codes, vec![0, 1, 2, 3]);
    assert_eq!((r.missing, r.status), (0, RecordStatus::Complete));
    let r = getchn(&words, 9, 2);
    assert_eq!(r.status, RecordStatus::Short { available: 0 });
    assert_relative_eq!(getchn(&words, 2, 1).volts()[0], -5.0, max_relative = 1e-15);
}

/// Words of every width the frame formats allow span −5..+5 V: code 0 is −5 V, code
/// `2^(b−1)` is 0 V and the full-scale code `2^b − 1` is `5 − 10/2^b` V, typed out by hand
/// for 10, 12, 16, 24 and 32 bits (docs/model.md §8.1).
#[test]
fn words_of_any_width_map_full_scale_to_full_scale_volts() {
    let cases: [(u32, u32, f64); 5] = [
        (10, 1023, 4.990_234_375),
        (12, 4095, 4.997_558_593_75),
        (16, 65_535, 4.999_847_412_109_375),
        (24, 16_777_215, 5.0 - 10.0 / 16_777_216.0),
        (32, u32::MAX, 5.0 - 10.0 / 4_294_967_296.0),
    ];
    for (bits, full_scale, volts) in cases {
        assert_eq!(
            word_to_volts(full_scale, bits).to_bits(),
            volts.to_bits(),
            "{bits} bits"
        );
        assert_eq!(word_to_volts(0, bits).to_bits(), (-5.0f64).to_bits());
        assert_eq!(
            word_to_volts(1 << (bits - 1), bits).to_bits(),
            0f64.to_bits()
        );
        assert_eq!(
            volts_per_code(bits).to_bits(),
            (10.0 / (1u64 << bits) as f64).to_bits()
        );
    }
    // The 10-bit conversion is the one of the tagged words.
    assert_eq!(
        code_to_volts(1023).to_bits(),
        word_to_volts(1023, 10).to_bits()
    );
}

#[test]
fn codes_map_to_volts_with_code_0_at_minus_5() {
    assert_relative_eq!(code_to_volts(0), -5.0, max_relative = 1e-15);
    assert_relative_eq!(code_to_volts(512), 0.0, epsilon = 1e-15);
    assert_relative_eq!(code_to_volts(1023), 4.990_234_375, max_relative = 1e-15);
    assert_relative_eq!(
        code_to_volts(1) - code_to_volts(0),
        0.009_765_625,
        max_relative = 1e-12
    );
    assert_eq!(channel_of(tag(63, 1023)), 63);
    assert_eq!(code_of(tag(63, 1023)), 1023);
    assert_eq!(tag(17, 5), 17 << 10 | 5);
}

#[test]
fn a_truncated_record_and_bad_channels_are_refused() {
    assert_eq!(
        words_from_le_bytes(&[1, 2, 3]).unwrap_err().to_string(),
        "tagged-word record of 3 bytes is truncated: 16-bit words need an even number of bytes (the last word has only 1 of its 2 bytes)"
    );
    assert_eq!(
        ChannelMask::from_channels([2, 64]).unwrap_err().to_string(),
        "channel 64 does not exist: identifiers are 6 bits, 0 to 63"
    );
    let words = [tag(2, 1), tag(3, 2)];
    let mask = ChannelMask::from_channels([2, 3]).unwrap();
    assert_eq!(
        demultiplex(&words, &mask)
            .unwrap()
            .channel(10)
            .unwrap_err()
            .to_string(),
        "channel 10 is not enabled in this record: the enabled channels are 2, 3"
    );
}

#[test]
fn a_lost_word_and_a_stray_channel_are_flagged() {
    let mask = ChannelMask::from_channels([2, 3, 7]).unwrap();
    let mut words = Vec::new();
    for k in 0..6u16 {
        for c in [2u8, 3, 7] {
            if !(k == 2 && c == 3) {
                words.push(tag(c, k));
            }
        }
        if k == 4 {
            words.push(tag(40, 9));
        }
    }
    words.pop(); // the record ends inside the last scan: channel 7 of scan 5 missing
    let d = demultiplex(&words, &mask).unwrap();
    assert_eq!(d.scans, 6);
    assert_eq!(d.incomplete_scans, 2);
    assert_eq!(d.missing, vec![0, 1, 1]);
    // Scan k carries code k on every channel: a lost word is marked in its own scan, and
    // every channel stays aligned with the others (before the fix, channel 3 read
    // [0, 1, 3, 4, 5]: from scan 2 on, its samples sat one scan early).
    const M: u16 = MISSING_CODE;
    assert_eq!(d.channel(2).unwrap(), &[0, 1, 2, 3, 4, 5]);
    assert_eq!(d.channel(3).unwrap(), &[0, 1, M, 3, 4, 5]);
    assert_eq!(d.channel(7).unwrap(), &[0, 1, 2, 3, 4, M]);
    assert_eq!(
        d.unexpected,
        vec![UnexpectedWord {
            position: 14,
            channel: 40
        }]
    );
}

/// A 1/rev ramp sampled at 1000 Hz with the rotor at 4.05 Hz, codes 100..900.
fn ramp(n: usize) -> Vec<u16> {
    (0..n)
        .map(|i| {
            let phase = (i as f64 * 4.05 / 1000.0).fract();
            (100.0 + 800.0 * phase).round() as u16
        })
        .collect()
}

#[test]
fn ramp_jumps_are_found_where_samples_were_lost() {
    let full = ramp(5000);
    // Lose samples 1000..1010 (mid-ramp) and 3000..3003; a reset lies at 2 469.1 samples
    // (10 revolutions): lose 2460..2480 across it.
    let mut kept = Vec::new();
    let mut original_index = Vec::new();
    for (i, &c) in full.iter().enumerate() {
        if (1000..1010).contains(&i) || (3000..3003).contains(&i) || (2460..2480).contains(&i) {
            continue;
        }
        kept.push(c);
        original_index.push(i);
    }
    let r = ramp_jumps(&kept, RampCheck::default()).unwrap();
    assert_relative_eq!(r.step, 3.24, max_relative = 0.01);
    assert_eq!(r.jumps.len(), 3, "{:?}", r.jumps);
    let at = |j: &RampJump| original_index[j.sample];
    assert_eq!((at(&r.jumps[0]), r.jumps[0].lost_samples), (1010, 10));
    assert!(!r.jumps[0].across_reset);
    assert_eq!(at(&r.jumps[1]), 2480);
    assert!(r.jumps[1].across_reset);
    assert!(
        r.jumps[1].lost_samples.abs_diff(20) <= 1,
        "{:?}",
        r.jumps[1]
    );
    assert_eq!((at(&r.jumps[2]), r.jumps[2].lost_samples), (3003, 3));
    // 5000 samples at 4.05 rev per 1000 samples: resets after revolutions 1..=20.
    assert_eq!(r.resets, 20);
    // The intact ramp has no jump at all.
    assert!(ramp_jumps(&full, RampCheck::default())
        .unwrap()
        .jumps
        .is_empty());
    assert_eq!(
        ramp_jumps(&[500; 10], RampCheck::default())
            .unwrap_err()
            .to_string(),
        "ramp channel: the ramp does not rise (step 0 codes per sample): is channel 3 the ramp?"
    );
}

/// A ramp reset by a sampled 1/rev pulse whose passage falls on sample instants (1200 rpm at
/// 2 kHz: 100 samples a revolution) restarts one sample early or late now and then —
/// revolutions of 99, 100 and 101 samples. That is pulse jitter, not lost telemetry: no jump;
/// a loss of 3 samples mid-revolution still is one.
#[test]
fn a_ramp_reset_a_sample_early_or_late_is_not_lost_telemetry() {
    let lengths = [100, 101, 99, 100, 100, 101, 99, 100, 101, 100, 99, 100];
    let codes: Vec<u16> = lengths
        .iter()
        .flat_map(|&n| (0..n).map(|i| 256 + 4 * i as u16))
        .collect();
    let r = ramp_jumps(&codes, RampCheck::default()).unwrap();
    assert!(r.jumps.is_empty(), "{:?}", r.jumps);
    assert_eq!(r.resets, lengths.len() - 1);
    let mut lossy = codes.clone();
    lossy.drain(550..553);
    let r = ramp_jumps(&lossy, RampCheck::default()).unwrap();
    assert_eq!(r.jumps.len(), 1, "{:?}", r.jumps);
    assert_eq!((r.jumps[0].sample, r.jumps[0].lost_samples), (550, 3));
}

#[test]
fn carriage_speed_from_pulses_every_10_ft() {
    // 5 ft/s: a pulse every 2 s; each pulse rises over 4 ms from 0 V (code 512) to 4.9 V.
    let fs = 1000.0;
    let speed = 5.0 * 0.3048;
    let period = POSITION_PULSE_SPACING / speed;
    let t0 = 0.3137;
    let n = (fs * 9.0) as usize;
    let codes: Vec<u16> = (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            let tau = (t - t0).rem_euclid(period);
            let v = if t < t0 {
                0.0
            } else if tau < 0.004 {
                4.9 * tau / 0.004
            } else if tau < 0.05 {
                4.9
            } else if tau < 0.054 {
                4.9 * (1.0 - (tau - 0.05) / 0.004)
            } else {
                0.0
            };
            ((v + 5.0) / VOLTS_PER_CODE).round() as u16
        })
        .collect();
    let s = carriage_speed(&codes, fs, POSITION_PULSE_SPACING).unwrap();
    assert_eq!(s.len(), 4); // edges at 0.31, 2.31, 4.31, 6.31, 8.31 s
    for (k, v) in s.iter().enumerate() {
        assert_relative_eq!(v.speed, speed, max_relative = 1e-4);
        assert_relative_eq!(
            v.time,
            t0 + 0.002 + period * (k as f64 + 0.5),
            epsilon = 1e-4
        );
    }
    assert_eq!(
        carriage_speed(&[512; 100], fs, POSITION_PULSE_SPACING)
            .unwrap_err()
            .to_string(),
        "carriage position pulses: the signal spans only 0 codes (0.000 V): no pulses"
    );
}

#[test]
fn the_prdl_channel_map_matches_model_section_8() {
    let m = ChannelMap::prdl();
    let ids: Vec<u8> = m.channels().iter().map(|c| c.id).collect();
    assert_eq!(ids, vec![2, 3, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17]);
    assert_eq!(m.with_role(ChannelRole::Ramp).unwrap().id, 3);
    assert_eq!(m.with_role(ChannelRole::CarriagePosition).unwrap().id, 17);
    assert_eq!(m.get(11).unwrap().name, "accel_2_lead_lag");
}

fn map_err(text: &str) -> String {
    ChannelMap::from_toml(text).unwrap_err().to_string()
}

#[test]
fn bad_channel_maps_are_refused_with_the_field_named() {
    assert_eq!(
        map_err("[[channel]]\nid = 64\nname = \"a\"\n"),
        "channel[1].id = 64 is not a channel: identifiers are 6 bits, 0 to 63"
    );
    assert_eq!(
        map_err("[[channel]]\nid = 2\nname = \"a\"\n[[channel]]\nid = 2\nname = \"b\"\n"),
        "channel[2].id = 2 is already used by channel[1] (\"a\")"
    );
    assert_eq!(
        map_err("[[channel]]\nid = 2\nname = \"a\"\n[[channel]]\nid = 3\nname = \"a\"\n"),
        "channel[2].name = \"a\" is already the name of channel[1] (id 2)"
    );
    assert_eq!(
        map_err("[[channel]]\nid = 2\nname = \"a\"\ngain = 2.0\npolynomial = [0.0, 1.0]\n"),
        "channel[1].polynomial = [0.0, 1.0] cannot be given with gain or offset: give one or the other"
    );
    assert_eq!(
        map_err("[[channel]]\nid = 2\nname = \"a\"\ngain = 0.0\n"),
        "channel[1].gain = 0 must be finite and non-zero"
    );
    assert!(map_err("[[channel]]\nid = 2\nname = \"a\"\nscale = 2.0\n")
        .contains("unknown field `scale`"));
    let m = ChannelMap::from_toml(
        "[[channel]]\nid = 2\nname = \"rev\"\n[[channel]]\nid = 10\nname = \"acc\"\n",
    )
    .unwrap();
    let e = m
        .check_enabled(&ChannelMask::from_channels([2, 3]).unwrap())
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "channel[2].id = 10 (\"acc\") is not enabled in the record: the enabled channels are 2, 3"
    );
    assert!(matches!(e, DaqError::Config(ConfigError::Field { .. })));
}

#[test]
fn engineering_units_from_gain_offset_and_polynomial() {
    let m = ChannelMap::from_toml(
        "[[channel]]\nid = 10\nname = \"acc\"\nunit = \"m/s^2\"\ngain = 98.0665\noffset = -1.0\n\
         [[channel]]\nid = 7\nname = \"pitch\"\nunit = \"rad\"\npolynomial = [0.1, 0.02, 0.001]\n",
    )
    .unwrap();
    let words: Vec<u16> = (0..4u16)
        .flat_map(|k| [tag(7, 512 + 100 * k), tag(10, 612 + k)])
        .collect();
    let d = demultiplex(&words, &ChannelMask::from_channels([7, 10]).unwrap()).unwrap();
    let out = m.convert(&d).unwrap();
    assert_eq!(out[0].0.name, "acc");
    // code 612 = +100 codes = 0.9765625 V.
    assert_relative_eq!(
        out[0].1[0],
        98.0665 * 0.976_562_5 - 1.0,
        max_relative = 1e-12
    );
    let v = 200.0 * VOLTS_PER_CODE;
    assert_relative_eq!(
        out[1].1[2],
        0.1 + 0.02 * v + 0.001 * v * v,
        max_relative = 1e-12
    );
    assert_eq!(out[1].0.unit, "rad");
}

/// The streaming demultiplexer, fed in chunks of every awkward size (1 word, a prime, more than
/// the record), gives the scans the generator built — code `k + slot` in scan `k` — with the
/// lost words marked in place, and the same counts as the whole-record path.
#[test]
fn scans_stream_across_chunks_with_lost_words_marked_in_place() {
    let mask = ChannelMask::from_channels([2, 3, 7, 9]).unwrap();
    let chans = [2u8, 3, 7, 9];
    let lost = |k: u16, s: usize| (k % 37 == 5 && s == 1) || (k % 53 == 9 && s == 3);
    let mut words = Vec::new();
    for k in 0..2000u16 {
        for (s, &c) in chans.iter().enumerate() {
            if !lost(k, s) {
                words.push(tag(c, (k + s as u16) % 1024));
            }
        }
    }
    let whole = demultiplex(&words, &mask).unwrap();
    for chunk in [1usize, 7, 997, 100_000] {
        let mut d = ScanDemux::new(&mask).unwrap();
        let mut scans: Vec<Vec<u16>> = Vec::new();
        let mut push = |s: &[u16]| {
            scans.push(s.to_vec());
            Ok::<_, ()>(())
        };
        for part in words.chunks(chunk) {
            d.feed(part, &mut push).unwrap();
        }
        d.finish(&mut push).unwrap();
        assert_eq!(scans.len(), 2000, "chunk {chunk}");
        for (k, scan) in scans.iter().enumerate() {
            assert_eq!(scan.len(), 4);
            for (s, &c) in scan.iter().enumerate() {
                let want = if lost(k as u16, s) {
                    MISSING_CODE
                } else {
                    ((k + s) % 1024) as u16
                };
                assert_eq!(c, want, "chunk {chunk}, scan {k}, slot {s}");
                assert_eq!(whole.codes[s][k], want);
            }
        }
        let n_lost = (0..2000u16)
            .map(|k| (0..4).filter(|&s| lost(k, s)).count() as u64)
            .sum::<u64>();
        let c = d.counts();
        assert_eq!(c.scans, 2000);
        assert_eq!(c.missing.iter().sum::<u64>(), n_lost);
        assert_eq!(c.incomplete_scans as usize, whole.incomplete_scans);
        assert_eq!(c.words, words.len() as u64);
    }
}

/// Channel lists typed by hand (docs/model.md §8.2): ranges expand, a repeat is harmless,
/// and each malformed list names its bad part.
#[test]
fn channel_lists_parse_to_masks_and_bad_parts_are_named() {
    let m = ChannelMask::parse("2, 3,7-9,3").unwrap();
    assert_eq!(m.channels().collect::<Vec<_>>(), [2, 3, 7, 8, 9]);
    assert_eq!(ChannelMask::parse("0,63").unwrap().bits(), 1 | (1u64 << 63));
    let e = ChannelMask::parse("2,x").unwrap_err().to_string();
    assert!(
        e.starts_with("2,x: \"x\" is not a channel number (expected"),
        "{e}"
    );
    let e = ChannelMask::parse("64").unwrap_err().to_string();
    assert!(e.contains("\"64\" is not a channel number"), "{e}");
    let e = ChannelMask::parse("9-3").unwrap_err().to_string();
    assert!(e.starts_with("9-3: the range 9-3 does not increase"), "{e}");
    let e = ChannelMask::parse(" , ").unwrap_err().to_string();
    assert!(e.starts_with("\" , \" names no channel"), "{e}");
}

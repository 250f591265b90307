//! The lab data path on synthetic telemetry with known content.

mod common;

use std::path::Path;
use std::process::Command;

use common::{json, rotorstate};

use rotorstate::daq::{
    code_to_volts, words_to_le_bytes, BitWriter, BufferCard, ChannelMask, FrameFormat,
    RecordingTruth, SyntheticRecording,
};

/// 44 data words per frame: word i of frame k carries (k·44 + i) mod 1024.
fn data_of(k: u32) -> Vec<u32> {
    (0..44).map(|i| (k * 44 + i) % 1024).collect()
}

/// 200 PRDL frames of [`data_of`] in `run.pcm` of a new directory, frames 100..=104 lost in a
/// dropout (all-zero bits instead of the frames).
fn dropout_recording() -> (tempfile::TempDir, std::path::PathBuf) {
    let format = FrameFormat::prdl();
    let mut w = BitWriter::new();
    for k in 0..200u32 {
        if (100..105).contains(&k) {
            format.encode_frame(&[0; 46], &mut w);
        } else {
            format.encode_frame(&format.frame_with_data(&data_of(k)), &mut w);
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let raw = dir.path().join("run.pcm");
    std::fs::write(&raw, w.into_bytes()).unwrap();
    (dir, raw)
}

#[test]
fn decode_counts_a_dropout_exactly_and_recovers_the_rest() {
    let (dir, raw) = dropout_recording();
    let out = dir.path().join("frames.csv");
    let v = json(&[
        "daq",
        "decode",
        raw.to_str().unwrap(),
        "--format",
        "prdl",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    // Frames 100..=104 are zeros; frame 99 has no sync after it, nor has frame 199, the last.
    assert_eq!(v["lost_frames"], 7, "{v}");
    assert_eq!(v["frames"], 193);
    assert_eq!(v["lost"][0]["first_frame"], 99);
    assert_eq!(v["lost"][0]["count"], 6);
    assert_eq!(v["lost"][1]["first_frame"], 199);
    let t = rotorstate_io::record::read_csv(&out).unwrap();
    let frame = t.column("frame").unwrap();
    let ch3 = t.column("ch3_v").unwrap();
    for (row, &f) in frame.iter().enumerate() {
        let code = (f as u32 * 44 + 2) % 1024;
        // 10-bit codes over −5..+5 V: code 0 is −5 V, one code is 10/1024 V.
        assert!((ch3[row] - (-5.0 + code as f64 * 10.0 / 1024.0)).abs() < 1e-12);
    }
}

#[test]
fn channels_of_a_tagged_word_file_with_the_prdl_map() {
    // The PRDL map needs channels 2, 3, 7-17; channel 2 carries a 1/rev pulse at 4 Hz sampled at
    // 1000 Hz, channel 3 a ramp that restarts at every pulse, the others a constant code.
    let card = BufferCard {
        mask: ChannelMask::from_channels((2..=3).chain(7..=17)).unwrap(),
        divide: 1,
        first_channel: 1,
    };
    let mut words = Vec::new();
    for k in 0..3000u64 {
        let phase = (k % 250) as u32;
        let mut data = vec![512u32; 44];
        data[1] = if phase < 10 { 1000 } else { 0 }; // channel 2
        data[2] = phase * 4; // channel 3: ramp synchronised to 1/rev
        card.tag_frame(k, &data, &mut words);
    }
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("run.tag");
    std::fs::write(&file, words_to_le_bytes(&words)).unwrap();
    let v = json(&[
        "daq",
        "channels",
        file.to_str().unwrap(),
        "--rate",
        "1000",
        "--json",
    ]);
    assert_eq!(v["scans"], 3000);
    assert_eq!(v["incomplete_scans"], 0);
    assert_eq!(v["ramp_jumps"], 0);
    assert!(
        (v["rotor_speed_hz"].as_f64().unwrap() - 4.0).abs() < 1e-9,
        "{v}"
    );
    // A map naming a channel the card did not pass is refused.
    let (code, _, err) = rotorstate(&["daq", "channels", file.to_str().unwrap(), "--mask", "2,3"]);
    assert_eq!(code, 1);
    assert_eq!(
        err,
        "error: applying the channel map to the channels 2, 3: channel[3].id = 7 (\"pitch_blade_1\") is not enabled in the record: the enabled channels are 2, 3\n"
    );
    // A truncated file (odd byte count) is refused; the file's name says nothing about it, so
    // the message must.
    let short = dir.path().join("short.tag");
    std::fs::write(&short, [1u8, 2, 3]).unwrap();
    let (code, _, err) = rotorstate(&["daq", "channels", short.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert_eq!(
        err,
        format!(
            "error: {}: tagged-word record of 3 bytes is truncated: 16-bit words need an even number of bytes (the last word has only 1 of its 2 bytes)\n",
            short.display()
        )
    );
}

#[test]
fn balance_calibration_recovers_a_known_matrix() {
    // y = H x with a known H; six load cases, each a zero reading and 10 loaded samples.
    let h = [
        [100.0, 2.0, 0.0, 0.0, 1.0, 0.0],
        [0.0, 50.0, 1.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 80.0, 3.0, 0.0, 0.0],
        [1.0, 0.0, 0.0, 120.0, 0.0, 0.0],
        [0.0, 0.0, 2.0, 0.0, 90.0, 1.0],
        [0.0, 1.0, 0.0, 0.0, 0.0, 60.0],
    ];
    let mut text = String::from("case,zero,X,L,M,Z,Y,N,v1,v2,v3,v4,v5,v6\n");
    let zero_v = [0.01, -0.02, 0.03, 0.0, 0.015, -0.01];
    for case in 0..6 {
        let row = |zero: u8, x: [f64; 6]| {
            let y: Vec<f64> = (0..6)
                .map(|i| (0..6).map(|j| h[i][j] * (x[j] - zero_v[j])).sum())
                .collect();
            let cells: Vec<String> = y.iter().chain(x.iter()).map(|v| v.to_string()).collect();
            format!("{case},{zero},{}\n", cells.join(","))
        };
        text.push_str(&row(1, zero_v));
        for s in 1..=10 {
            let mut x = zero_v;
            x[case] += 0.01 * s as f64;
            x[(case + 1) % 6] += 0.002 * (s % 3) as f64;
            text.push_str(&row(0, x));
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let cases = dir.path().join("cal.csv");
    std::fs::write(&cases, text).unwrap();
    let v = json(&["calibrate", "balance", cases.to_str().unwrap(), "--json"]);
    for i in 0..6 {
        for j in 0..6 {
            let got = v["h"][i][j].as_f64().unwrap();
            assert!((got - h[i][j]).abs() < 1e-8, "H[{i}][{j}] = {got}");
        }
    }
}

#[test]
fn an_elastodyn_blade_file_becomes_a_blade_the_toolkit_uses() {
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../rotorstate-io/tests/data/elastodyn_blade.dat"
    );
    let (code, toml, err) = rotorstate(&["import", "elastodyn", file]);
    assert_eq!(code, 0, "{err}");
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("turbine.toml");
    let rotor = "[rotor]\nblades = 3\nradius = 63.0\nhinge_offset = 1.5\nchord = 3.5\nspeed = \"12.1 rpm\"\n\n";
    std::fs::write(&config, format!("{rotor}{toml}")).unwrap();
    let v = json(&["blade", "--config", config.to_str().unwrap(), "--json"]);
    let f1 = v["modes"][0]["frequency_hz"].as_f64().unwrap();
    let f2 = v["modes"][1]["frequency_hz"].as_f64().unwrap();
    assert!(f1 > 0.0 && f2 > f1, "{f1} {f2}");
    // The imported mass table integrates to the blade mass the file implies (trapezoid rule on
    // the same stations: ∫ m dξ (R − e)), within the FEM's quadrature of the linear table.
    let xi = [0.0, 0.00325, 0.01951, 0.25, 0.75, 1.0];
    let m = [
        709.7314916,
        709.7314916,
        808.44274568,
        445.8878544,
        229.770128,
        10.78706984,
    ];
    let trapezoid: f64 = (1..6)
        .map(|i| 0.5 * (m[i] + m[i - 1]) * (xi[i] - xi[i - 1]))
        .sum::<f64>()
        * 61.5;
    let mass = v["blade_mass_kg"].as_f64().unwrap();
    assert!(
        (mass - trapezoid).abs() < 1e-3 * trapezoid,
        "{mass} vs {trapezoid}"
    );
}

/// A synthetic PRDL recording of about `mib` MiB in `dir`, with its ground truth.
fn recording(
    dir: &Path,
    mib: u64,
    spacing: u64,
) -> (std::path::PathBuf, SyntheticRecording, RecordingTruth) {
    let format = FrameFormat::prdl();
    let rec = SyntheticRecording {
        frames: mib * (1 << 20) * 8 / format.frame_bits(),
        format,
        seed: 11,
        damage_spacing: spacing,
        leading_bits: 999,
        trailing_bits: 5,
    };
    let path = dir.join("rec.pcm");
    let file = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
    let truth = rec.write(file).unwrap();
    (path, rec, truth)
}

/// Run `rotorstate ARGS` under `/usr/bin/time -v`: exit status, stdout, stderr (without the
/// report of `time`) and the child's maximum resident set size in bytes.
fn rotorstate_rss(args: &[&str]) -> (i32, String, String, u64) {
    let out = Command::new("/usr/bin/time")
        .arg("-v")
        .arg(env!("CARGO_BIN_EXE_rotorstate"))
        .args(args)
        .output()
        .expect("run /usr/bin/time -v rotorstate");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    let kib: u64 = err
        .lines()
        .find_map(|l| {
            l.trim()
                .strip_prefix("Maximum resident set size (kbytes): ")
        })
        .expect("time -v reports the maximum resident set size")
        .parse()
        .unwrap();
    let own = err
        .lines()
        .take_while(|l| !l.trim_start().starts_with("Command being timed"))
        .collect::<Vec<_>>()
        .join("\n");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        own,
        kib * 1024,
    )
}

/// The lost spans of a `daq decode --json` summary as (first frame, count).
fn lost_spans(v: &serde_json::Value) -> Vec<(u64, u64)> {
    v["lost"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| {
            (
                l["first_frame"].as_u64().unwrap(),
                l["count"].as_u64().unwrap(),
            )
        })
        .collect()
}

const MAX_RSS: u64 = 64 << 20;

/// 128 MiB of PRDL stream with a damage every 50 frames (slips, flips, destroyed syncs,
/// dropouts, garbage): the binary streams it in bounded memory and loses exactly the frames the
/// generator's ground truth says, at the places it says.
#[test]
fn a_damaged_128_mib_recording_decodes_in_bounded_memory_with_exact_losses() {
    let dir = tempfile::tempdir().unwrap();
    let (raw, _, truth) = recording(dir.path(), 128, 50);
    let (code, out, err, rss) = rotorstate_rss(&["daq", "decode", raw.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    assert!(rss < MAX_RSS, "max RSS {rss} bytes");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["frames"], truth.frames_sent - truth.lost_frames);
    assert_eq!(v["lost_frames"], truth.lost_frames);
    assert_eq!(v["gaps"], truth.lost.len());
    assert_eq!(lost_spans(&v), truth.lost);
    assert_eq!(v["leading_bits"], 999);
    assert!(
        truth.damages.iter().all(|&d| d > 1000),
        "{:?}",
        truth.damages
    );
}

/// Every delivered row of the Parquet output is an original frame with the words the generator
/// sent (a data flip delivered as flipped: PCM has no checksum), every frame the truth keeps is
/// there, memory stays bounded, and the losses are in the file's metadata.
#[test]
fn decoded_parquet_rows_are_exactly_the_frames_sent() {
    let dir = tempfile::tempdir().unwrap();
    let (raw, rec, truth) = recording(dir.path(), 6, 20);
    let out = dir.path().join("frames.parquet");
    let (code, _, err, rss) = rotorstate_rss(&[
        "daq",
        "decode",
        raw.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(rss < MAX_RSS, "max RSS {rss} bytes");
    let t = rotorstate_io::record::read_record(&out).unwrap();
    let frame = t.column("frame").unwrap();
    let mut lost = vec![false; truth.frames_sent as usize];
    for &(first, count) in &truth.lost {
        lost[first as usize..(first + count) as usize].fill(true);
    }
    let kept: Vec<u64> = (0..truth.frames_sent)
        .filter(|&k| !lost[k as usize])
        .collect();
    assert_eq!(frame.len(), kept.len());
    let flips: std::collections::HashMap<(u64, usize), u32> =
        truth.flips.iter().map(|&(k, w, m)| ((k, w), m)).collect();
    let channels: Vec<&[f64]> = (1..=44)
        .map(|i| t.column(&format!("ch{i}_v")).unwrap())
        .collect();
    let time = t.column("time_s").unwrap();
    for (row, &k) in kept.iter().enumerate() {
        // Exact, bit for bit: the values are read back as f64.
        assert_eq!(frame[row].to_bits(), (k as f64).to_bits(), "row {row}");
        assert_eq!(time[row].to_bits(), (k as f64 / 1000.0).to_bits());
        for (i, ch) in channels.iter().enumerate() {
            let code = rec.word(k, i) ^ flips.get(&(k, i)).copied().unwrap_or(0);
            assert_eq!(
                ch[row].to_bits(),
                code_to_volts(code as u16).to_bits(),
                "frame {k} word {i}"
            );
        }
    }
    // The volts are stored as 4-byte FLOAT (exact for 10-bit codes: checked bit for bit above
    // against the generator's codes), time as DOUBLE and the frame as INT64: 192 bytes a row
    // against 368 for DOUBLE columns, plus pages and footer.
    let bytes = std::fs::metadata(&out).unwrap().len();
    assert!(
        bytes < 200 * kept.len() as u64,
        "{bytes} bytes for {} rows",
        kept.len()
    );
    let side: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("frames.parquet.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(side["rotorstate.daq.lost_frames"], truth.lost_frames);
    assert_eq!(lost_spans(&side["rotorstate.daq.summary"]), truth.lost);
}

#[test]
fn decode_refuses_empty_and_special_files_naming_them() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty.pcm");
    std::fs::write(&empty, b"").unwrap();
    let out = dir.path().join("x.parquet");
    let (code, stdout, err) = rotorstate(&[
        "daq",
        "decode",
        empty.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(stdout.is_empty());
    assert_eq!(
        err.trim(),
        format!(
            "error: {}: no frames found in 0 bytes (the file is empty)",
            empty.display()
        )
    );
    assert!(!out.exists());
    // Noise holds no frame either.
    let noise = dir.path().join("noise.pcm");
    let mut x = 1u64;
    let bytes: Vec<u8> = (0..100_000)
        .map(|_| {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 56) as u8
        })
        .collect();
    std::fs::write(&noise, bytes).unwrap();
    let (code, _, err) = rotorstate(&["daq", "decode", noise.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("noise.pcm: no frames found in 100000 bytes: the 20-bit frame-sync pattern never recurs"), "{err}");
    // /dev/zero and a FIFO: refused up front (a FIFO with no writer would block a reader).
    let fifo = dir.path().join("fifo.pcm");
    let made = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success());
    for (file, kind) in [
        (Path::new("/dev/zero"), "a character device"),
        (fifo.as_path(), "a FIFO"),
        (dir.path(), "a directory"),
    ] {
        if kind == "a FIFO" && !made {
            continue;
        }
        for cmd in ["decode", "channels"] {
            let (code, _, err) = rotorstate(&["daq", cmd, file.to_str().unwrap()]);
            assert_eq!(code, 1, "{cmd} {}", file.display());
            assert_eq!(
                err.trim(),
                format!(
                    "error: {} is {kind}, not a regular file: give a recorded file",
                    file.display()
                )
            );
        }
    }
}

#[test]
fn channels_refuses_a_zero_rate_random_bytes_and_an_empty_file() {
    let dir = tempfile::tempdir().unwrap();
    let card = BufferCard {
        mask: ChannelMask::from_channels((2..=3).chain(7..=17)).unwrap(),
        divide: 1,
        first_channel: 1,
    };
    let mut words = Vec::new();
    for k in 0..500u64 {
        card.tag_frame(k, &[512u32; 44], &mut words);
    }
    let good = dir.path().join("run.tag");
    std::fs::write(&good, words_to_le_bytes(&words)).unwrap();
    for rate in ["0", "-1000", "nan", "inf"] {
        let (code, _, err) = rotorstate(&[
            "daq",
            "channels",
            good.to_str().unwrap(),
            &format!("--rate={rate}"),
        ]);
        assert_eq!(code, 1, "--rate {rate}");
        assert!(err.starts_with("error: --rate = "), "{err}");
        assert!(err.contains("must be > 0 Hz"), "{err}");
    }
    // Random bytes: the census shows no scan structure; no rotor or carriage speed is printed.
    let noise = dir.path().join("noise.tag");
    let mut x = 7u64;
    let bytes: Vec<u8> = (0..200_000)
        .map(|_| {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 56) as u8
        })
        .collect();
    std::fs::write(&noise, bytes).unwrap();
    let (code, out, err) = rotorstate(&["daq", "channels", noise.to_str().unwrap()]);
    assert_eq!(code, 1, "{out}");
    assert!(out.is_empty(), "{out}");
    assert!(
        err.contains("noise.tag: only 0.")
            && err.contains("% of the 100000 words form complete scans"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    let empty = dir.path().join("empty.tag");
    std::fs::write(&empty, b"").unwrap();
    let (code, _, err) = rotorstate(&["daq", "channels", empty.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert_eq!(
        err.trim(),
        format!(
            "error: {}: the file is empty: no tagged words found",
            empty.display()
        )
    );
}

/// PRDL channels 2, 3, 7-17 at 1000 Hz: channel 2 a 1/rev pulse at 4 Hz (code 1000 for the
/// first 10 samples of every 250, else 0), channel 3 a ramp restarting at every pulse, data
/// channel `c` of scan `k` the code `(3k + c) mod 1024`. Scans listed in `lose` (scan, channel)
/// lose that word.
fn prdl_tagged(scans: u64, lose: &[(u64, u8)]) -> Vec<u16> {
    let card = rotorstate::daq::synthetic_tagged_card();
    let mut words = Vec::new();
    let mut frame = Vec::new();
    for k in 0..scans {
        let data = rotorstate::daq::synthetic_tagged_scan(k);
        frame.clear();
        card.tag_frame(k, &data, &mut frame);
        words.extend(
            frame
                .iter()
                .filter(|&&w| !lose.contains(&(k, rotorstate::daq::channel_of(w)))),
        );
    }
    words
}

/// Every row of `daq channels --out` against the generator's known values: the mapped channels
/// through the PRDL map's polynomials, NaN exactly where a word was lost (the other channels of
/// that scan intact, none shifted), and the azimuth of pulses at (250m − ½)/1000 s — the
/// crossing halfway between codes 0 and 1000 — so ψ_k = 2π(k − 249.5)/250, extrapolated at the
/// same speed before the first pulse and after the last.
#[test]
fn channels_rows_are_the_generated_values_with_lost_words_marked_not_shifted() {
    let dir = tempfile::tempdir().unwrap();
    let lose = [(1000u64, 9u8), (1001, 17), (2222, 7)];
    let file = dir.path().join("run.tag");
    std::fs::write(&file, words_to_le_bytes(&prdl_tagged(3000, &lose))).unwrap();
    let out = dir.path().join("run.parquet");
    let v = json(&[
        "daq",
        "channels",
        file.to_str().unwrap(),
        "--rate",
        "1000",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(v["scans"], 3000, "{v}");
    assert_eq!(v["incomplete_scans"], 3);
    assert_eq!(v["missing_words"], 3);
    assert_eq!(v["ramp_jumps"], 0);
    assert!(
        (v["rotor_speed_hz"].as_f64().unwrap() - 4.0).abs() < 1e-9,
        "{v}"
    );
    let t = rotorstate_io::record::read_record(&out).unwrap();
    let map = rotorstate::daq::ChannelMap::prdl();
    let az = t.column("azimuth_rad").unwrap();
    assert_eq!(az.len(), 3000);
    for (k, &psi) in az.iter().enumerate() {
        let want = std::f64::consts::TAU * (k as f64 - 249.5) / 250.0;
        assert!((psi - want).abs() < 1e-9, "row {k}: {psi} vs {want}");
    }
    for c in map.channels() {
        // Every PRDL channel is in volts: `{name}_v`, the unit spelled as in `ch1_v`.
        let col = t.column(&format!("{}_v", c.name)).unwrap();
        assert_eq!(col.len(), 3000);
        for (k, &x) in col.iter().enumerate() {
            let code = match c.id {
                2 => {
                    if k % 250 < 10 {
                        1000
                    } else {
                        0
                    }
                }
                3 => (k % 250) as u16 * 4,
                id => ((3 * k + usize::from(id)) % 1024) as u16,
            };
            if lose.contains(&(k as u64, c.id)) {
                assert!(x.is_nan(), "channel {} row {k}: {x}", c.id);
            } else {
                assert_eq!(
                    x.to_bits(),
                    c.from_code(code).to_bits(),
                    "channel {} row {k}",
                    c.id
                );
            }
        }
    }
}

/// A 104 MB tagged-word file (4 million scans of 13 channels, a word lost every 100 000 scans)
/// goes to Parquet in bounded memory with the counts the generator knows.
#[test]
fn a_104_mb_tagged_file_goes_to_parquet_in_bounded_memory() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("big.tag");
    {
        use std::io::Write;
        let mut f = std::io::BufWriter::new(std::fs::File::create(&file).unwrap());
        // 40 blocks of 100 000 scans; scan 500 of every block loses channel 12's word. The
        // data codes repeat every 1024 scans and the pulses every 250, so each block is the
        // same record shifted by a whole number of both (100 000 = 1024·97 + 672: no), hence
        // built per block.
        for b in 0..40u64 {
            let words = prdl_tagged(100_000, &[(500, 12)]);
            let _ = b;
            f.write_all(&words_to_le_bytes(&words)).unwrap();
        }
    }
    let bytes = std::fs::metadata(&file).unwrap().len();
    assert_eq!(bytes, 40 * (100_000 * 13 - 1) * 2);
    let out = dir.path().join("big.parquet");
    let (code, stdout, err, rss) = rotorstate_rss(&[
        "daq",
        "channels",
        file.to_str().unwrap(),
        "--rate",
        "1000",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(rss < MAX_RSS, "max RSS {rss} bytes");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["scans"], 4_000_000);
    assert_eq!(v["missing_words"], 40);
    assert_eq!(v["incomplete_scans"], 40);
    assert!(out.exists());
}

/// A refused synchroniser option is named as the user typed it, with the limit the module
/// documents (docs/model.md §8.1): `--check` 1 to 64 frames, `--flywheel` at most 64, and
/// `--max-sync-errors` below a quarter of the PRDL's 20-bit pattern (at most 4).
#[test]
fn a_refused_sync_option_is_named_as_the_option() {
    let dir = tempfile::tempdir().unwrap();
    let raw = dir.path().join("run.pcm");
    std::fs::write(&raw, [0u8; 64]).unwrap();
    for (option, value, message) in [
        ("--check", "0", "error: --check = 0 must be between 1 and 64 frames"),
        ("--flywheel", "65", "error: --flywheel = 65 must be at most 64 frames"),
        (
            "--max-sync-errors",
            "5",
            "error: --max-sync-errors = 5 must be below a quarter of the 20-bit sync pattern (at most 4)",
        ),
    ] {
        let (code, _, err) = rotorstate(&["daq", "decode", raw.to_str().unwrap(), option, value]);
        assert_eq!(code, 1, "{err}");
        assert!(err.starts_with(message), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
    }
}

/// The key-value metadata of a table written by rotorstate, each value read as JSON (text
/// that is not JSON as a string): of a Parquet file from its footer, of a CSV file from its
/// sidecar `<file>.json`, as a user's `jq` reads it.
fn metadata_of(out: &Path) -> std::collections::BTreeMap<String, serde_json::Value> {
    let as_json = |v: &str| serde_json::from_str(v).unwrap_or(serde_json::Value::String(v.into()));
    if out.extension().is_some_and(|e| e == "parquet") {
        let t = rotorstate_io::record::read_record(out).unwrap();
        return t
            .metadata
            .iter()
            .map(|(k, v)| (k.clone(), as_json(v)))
            .collect();
    }
    let side = std::fs::read_to_string(rotorstate_io::record::sidecar_path(out)).unwrap();
    serde_json::from_str(&side).unwrap()
}

/// A map with typed calibrations for `daq decode --map`: data word 2 (channel 3) a strain in N,
/// word 6 (channel 7) blade 1's pitch through a quadratic, word 9 (channel 10) blade 1's first
/// accelerometer.
const DECODE_MAP: &str = "[[channel]]\nid = 3\nname = \"strain\"\nunit = \"N\"\ngain = 2.0\noffset = -1.0\n\n\
    [[channel]]\nid = 7\nname = \"pitch\"\nrole = \"blade-pitch\"\nunit = \"rad\"\npolynomial = [0.1, 0.01, 0.001]\nblade = 1\n\n\
    [[channel]]\nid = 10\nname = \"acc\"\nrole = \"blade-acceleration\"\nunit = \"m/s^2\"\ngain = 98.1\noffset = 0.5\nblade = 1\nsensor = 1\n";

/// `daq decode --map`: the frames of `decode_counts_a_dropout…` (frames 100..=104 lost in a
/// dropout, 99 and 199 with no sync after them) come out under the map's names with its
/// calibrations — each value the typed formula of the generator's code, `V = −5 + code·10/1024`
/// —, the lost frame periods as rows of NaN at their time, and the output's metadata (Parquet
/// footer, CSV sidecar) holds the map (names, source channels, gains, offsets, units) and the
/// losses located.
#[test]
fn decode_with_a_map_writes_its_columns_and_records_the_map_and_the_losses() {
    let (dir, raw) = dropout_recording();
    let map = dir.path().join("map.toml");
    std::fs::write(&map, DECODE_MAP).unwrap();
    for ext in ["parquet", "csv"] {
        let out = dir.path().join(format!("mapped.{ext}"));
        let v = json(&[
            "daq",
            "decode",
            raw.to_str().unwrap(),
            "--map",
            map.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--json",
        ]);
        assert_eq!(v["frames"], 193, "{v}");
        assert_eq!(v["lost_frames"], 7);
        assert_eq!(v["lost"][0]["first_frame"], 99);
        // Every data word of the 6 lost frame periods inside the record.
        assert_eq!(v["channels"]["missing_words"], 6 * 44);
        let meta = metadata_of(&out);
        let expected = serde_json::json!([
            {"id": 3, "name": "strain", "column": "strain_n", "role": null, "unit": "N",
             "gain": 2.0, "offset": -1.0, "polynomial": [-1.0, 2.0], "blade": null, "sensor": null},
            {"id": 7, "name": "pitch", "column": "b1_pitch_rad", "role": "blade-pitch", "unit": "rad",
             "gain": null, "offset": null, "polynomial": [0.1, 0.01, 0.001], "blade": 1, "sensor": null},
            {"id": 10, "name": "acc", "column": "b1_acc1_mps2", "role": "blade-acceleration",
             "unit": "m/s^2", "gain": 98.1, "offset": 0.5, "polynomial": [0.5, 98.1], "blade": 1,
             "sensor": 1},
        ]);
        assert_eq!(meta["rotorstate.daq.channel_map"], expected, "{ext}");
        let lost = &meta["rotorstate.daq.lost_telemetry"];
        assert_eq!(lost["missing_words"], 6 * 44, "{lost}");
        assert_eq!(
            (lost["gap_count"].as_u64(), lost["gap_rows"].as_u64()),
            (Some(0), Some(0))
        );
        assert_eq!(meta["rotorstate.daq.lost_frames"], 7);
        let summary = &meta["rotorstate.daq.summary"];
        assert_eq!(lost_spans(summary), [(99, 6), (199, 1)]);
        assert_eq!(summary["lost"][0]["time_s"], 0.099);
        assert_eq!(meta["rotorstate.daq.rate_hz"], 1000);
    }
    let t = rotorstate_io::record::read_record(&dir.path().join("mapped.parquet")).unwrap();
    let names: Vec<&str> = t.names().collect();
    assert_eq!(
        names,
        ["time_s", "strain_n", "b1_pitch_rad", "b1_acc1_mps2"]
    );
    assert_eq!(t.rows(), 199);
    let volts = |k: usize, word: usize| -5.0 + ((k * 44 + word) % 1024) as f64 * 10.0 / 1024.0;
    for k in 0..199 {
        assert!((t.column("time_s").unwrap()[k] - k as f64 / 1000.0).abs() < 1e-15);
        let row = [
            t.column("strain_n").unwrap()[k],
            t.column("b1_pitch_rad").unwrap()[k],
            t.column("b1_acc1_mps2").unwrap()[k],
        ];
        if (99..105).contains(&k) {
            assert!(row.iter().all(|x| x.is_nan()), "row {k}: {row:?}");
            continue;
        }
        let (s, p, a) = (volts(k, 2), volts(k, 6), volts(k, 9));
        let want = [
            2.0 * s - 1.0,
            0.1 + 0.01 * p + 0.001 * p * p,
            98.1 * a + 0.5,
        ];
        for (g, x) in row.iter().zip(want) {
            assert!(
                (g - x).abs() <= 1e-12 * x.abs().max(1.0),
                "row {k}: {g} vs {x}"
            );
        }
    }
    // Words of another width than the channels' 10 bits are refused naming the option, the
    // file and the field, before the file is read.
    let wide = dir.path().join("wide.toml");
    std::fs::write(
        &wide,
        "word_bits = 12\nwords_per_frame = 10\nsync = [0xFE6, 0xB28]\n",
    )
    .unwrap();
    let (code, _, err) = rotorstate(&[
        "daq",
        "decode",
        raw.to_str().unwrap(),
        "--format",
        wide.to_str().unwrap(),
        "--map",
        map.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(
        err.starts_with("error: --format ") && err.contains("wide.toml: word_bits = 12"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
}

/// `daq channels --out` records the map it used and the telemetry lost: the PRDL tagged-word
/// recording with the 10 scans of rows 1100..1110 cut out (the card lost them; the ramp rises
/// 11 steps across the cut) has one gap of 10 rows at t = 1.1 s in the Parquet footer's and
/// the CSV sidecar's metadata, and the channel columns are named with the unit as `ch1_v`
/// spells it.
#[test]
fn channels_output_records_the_map_and_the_gaps_it_filled() {
    let words = prdl_tagged(3000, &[]);
    let per_scan = 13;
    assert_eq!(words.len(), 3000 * per_scan);
    let cut: Vec<u16> = [&words[..1100 * per_scan], &words[1110 * per_scan..]].concat();
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("run.tag");
    std::fs::write(&file, words_to_le_bytes(&cut)).unwrap();
    for ext in ["csv", "parquet"] {
        let out = dir.path().join(format!("run.{ext}"));
        let v = json(&[
            "daq",
            "channels",
            file.to_str().unwrap(),
            "--rate",
            "1000",
            "--out",
            out.to_str().unwrap(),
            "--json",
        ]);
        assert_eq!(
            (v["gap_count"].as_u64(), v["gap_rows"].as_u64()),
            (Some(1), Some(10)),
            "{v}"
        );
        let meta = metadata_of(&out);
        let lost = &meta["rotorstate.daq.lost_telemetry"];
        assert_eq!(lost["gap_count"], 1, "{lost}");
        assert_eq!(lost["gap_rows"], 10);
        assert_eq!(lost["gaps_listed"], 1);
        assert_eq!(lost["gaps"][0]["rows"], 10);
        assert!(
            (lost["gaps"][0]["time_s"].as_f64().unwrap() - 1.1).abs() < 1e-12,
            "{lost}"
        );
        let map = meta["rotorstate.daq.channel_map"].as_array().unwrap();
        // The PRDL map of docs/model.md §9.3: 13 channels, all in volts, uncalibrated.
        let ids: Vec<u64> = map.iter().map(|c| c["id"].as_u64().unwrap()).collect();
        assert_eq!(ids, [2, 3, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17]);
        assert_eq!(map[0]["name"], "one_per_rev");
        assert_eq!(map[0]["column"], "one_per_rev_v");
        assert_eq!(map[0]["role"], "one-per-rev");
        for c in map {
            let calibration = (c["unit"].as_str(), c["gain"].as_f64(), c["offset"].as_f64());
            assert_eq!(calibration, (Some("V"), Some(1.0), Some(0.0)), "{c}");
        }
        assert!(
            !meta.contains_key("rotorstate.daq.summary"),
            "tagged words have no frames"
        );
    }
    let t = rotorstate_io::record::read_record(&dir.path().join("run.parquet")).unwrap();
    assert_eq!(t.rows(), 3000);
    let names: Vec<&str> = t.names().take(5).collect();
    assert_eq!(
        names,
        [
            "time_s",
            "azimuth_rad",
            "one_per_rev_v",
            "ramp_v",
            "pitch_blade_1_v"
        ]
    );
    let ramp = t.column("ramp_v").unwrap();
    assert!(ramp[1100..1110].iter().all(|x| x.is_nan()));
    assert!(ramp[1099].is_finite() && ramp[1110].is_finite());
}

//! The lab data path on synthetic telemetry with known content.

mod common;

use common::{json, rotorstate};

use rotorstate::daq::{words_to_le_bytes, BitWriter, BufferCard, ChannelMask, FrameFormat};

/// 44 data words per frame: word i of frame k carries (k·44 + i) mod 1024.
fn data_of(k: u32) -> Vec<u32> {
    (0..44).map(|i| (k * 44 + i) % 1024).collect()
}

#[test]
fn decode_counts_a_dropout_exactly_and_recovers_the_rest() {
    let format = FrameFormat::prdl();
    let mut w = BitWriter::new();
    for k in 0..200u32 {
        // Frames 100..=104 are lost in a dropout (all-zero bits instead of the frames).
        if (100..105).contains(&k) {
            format.encode_frame(&[0; 46], &mut w);
        } else {
            format.encode_frame(&format.frame_with_data(&data_of(k)), &mut w);
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let raw = dir.path().join("run.pcm");
    std::fs::write(&raw, w.into_bytes()).unwrap();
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
    assert_eq!(v["lost_frames"], 5, "{v}");
    assert_eq!(v["frames"], 195);
    assert_eq!(v["lost"][0]["first_frame"], 100);
    let t = rotorstate_io::table::read_table(&out).unwrap();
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

//! Parquet files written by pandas and polars with their default settings (issue #13), read by
//! every subcommand that reads a Parquet record (spectrum, identify, resample, spillover,
//! estimate, and simulate's `[[pitch]] kind = "file"`), the results checked against the closed-form
//! answers of `tests/data/dataframes/expected.json` (peers/make_dataframe_parquet.py), not
//! against rotorstate's own output.

mod common;

use std::f64::consts::TAU;
use std::path::{Path, PathBuf};

use common::{json, rotorstate, zip_eq};
use serde_json::Value;

fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/dataframes")
}

fn expected() -> Value {
    let text = std::fs::read_to_string(data().join("expected.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// The files the script wrote, as it lists them in expected.json.
fn files(e: &Value) -> Vec<PathBuf> {
    let files: Vec<PathBuf> = e["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| data().join(f.as_str().unwrap()))
        .collect();
    assert!(files.len() >= 4, "{files:?}");
    for writer in ["pandas_", "polars_"] {
        assert!(files.iter().any(|f| f.to_str().unwrap().contains(writer)));
    }
    files
}

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn every_parquet_reading_subcommand_reads_pandas_and_polars_files() {
    let e = expected();
    let rows = e["rows"].as_u64().unwrap() as usize;
    let fs = num(&e["sample_rate_hz"]);
    let omega = num(&e["rotor_speed_rad_s"]);
    let psi0 = num(&e["azimuth_at_0_rad"]);
    let dir = tempfile::tempdir().unwrap();
    for file in files(&e) {
        let f = file.to_str().unwrap();
        let name = file.file_name().unwrap().to_str().unwrap().to_string();
        let out = |ext: &str| dir.path().join(format!("{name}.{ext}"));

        // The reader itself: every channel, in full, whatever the writer.
        let record = rotorstate_io::record::read_record(&file).unwrap();
        assert_eq!(record.rows(), rows, "{name}");
        let t = record.get("time_s").unwrap();
        for (k, &tk) in t.iter().enumerate() {
            // Exactly numpy's arange(n) / 500.0.
            assert_eq!(
                tk.to_bits(),
                (k as f64 / fs).to_bits(),
                "{name}: time_s[{k}]"
            );
        }
        // pandas' unnamed index (pandas_indexed: the sample counter 200, 201, …) is row
        // labels, not a channel.
        assert!(
            record.names().all(|n| !n.starts_with("__index_level_")),
            "{name}: {:?}",
            record.names().collect::<Vec<_>>()
        );
        assert_eq!(record.names().count(), 14, "{name}");

        // spectrum psd: the 1/rev tone peaks at the bin nearest Ω/2π.
        let tone = &e["tone"];
        let nperseg = tone["nperseg"].as_u64().unwrap().to_string();
        let v = json(&[
            "spectrum",
            "psd",
            "--input",
            f,
            "--x",
            tone["column"].as_str().unwrap(),
            "--nperseg",
            &nperseg,
            "--json",
        ]);
        let (freq, p) = (f64s(&v["frequency_hz"]), f64s(&v["psd"]));
        let imax = (0..p.len()).max_by(|&a, &b| p[a].total_cmp(&p[b])).unwrap();
        // The bins are k fs/nperseg with fs from the time_s column (500 Hz to rounding).
        let peak = freq[imax];
        assert!(
            (peak - num(&tone["peak_hz"])).abs() < 1e-9,
            "{name}: PSD peak {peak}"
        );
        assert!((num(&tone["frequency_hz"]) - peak).abs() <= 0.5 * fs / 500.0);

        // identify arx, raw and about the means: the recursion that made b1_q1 from b1_pitch_rad.
        let arx = &e["arx"];
        let orders: Vec<String> = arx["orders"]
            .as_array()
            .unwrap()
            .iter()
            .map(|o| o.to_string())
            .collect();
        let orders = orders.join(",");
        for detrend in [false, true] {
            let mut args = vec![
                "identify",
                "arx",
                "--input",
                f,
                "--y",
                arx["y"].as_str().unwrap(),
                "--u",
                arx["u"].as_str().unwrap(),
                "--orders",
                &orders,
                "--json",
            ];
            if detrend {
                args.push("--detrend");
            }
            let v = json(&args);
            let tol = num(&arx["tolerance"]);
            for (got, want) in zip_eq(f64s(&v["a"]), f64s(&arx["a"])) {
                assert!(
                    (got - want).abs() < tol,
                    "{name} detrend {detrend}: a = {}",
                    v["a"]
                );
            }
            for (got, want) in zip_eq(f64s(&v["b"][0]), f64s(&arx["b"])) {
                assert!(
                    (got - want).abs() < tol,
                    "{name} detrend {detrend}: b = {}",
                    v["b"]
                );
            }
            assert!((num(&v["sample_time_s"]) - 1.0 / fs).abs() < 1e-15);
            assert_eq!(v["samples"].as_u64().unwrap() as usize, rows - 2);
            let means = f64s(&v["removed_means"]);
            if detrend {
                for (got, want) in zip_eq(&means, f64s(&arx["removed_means"])) {
                    assert!((got - want).abs() < 1e-12, "{name}: means {means:?}");
                }
            } else {
                assert!(means.is_empty(), "{name}: {means:?}");
            }
        }

        // identify periodic: the constant coefficients of the flap equation b1_qdd1 was made by,
        // zero harmonics. The equation holds exactly; what is left is the bias of the recursive
        // fit's prior P = 10⁶ I on regressors that are nearly collinear (θ and the constant
        // term: the pitch steps by only ±0.02 rad about 8°), a few 1e-6 at most.
        let per = &e["periodic"];
        let v = json(&["identify", "periodic", "--input", f, "--json"]);
        let m = &v["modes"][0];
        for (series, want) in [
            (&m["stiffness"][0], num(&per["mk"])),
            (&m["damping"][0], num(&per["mc"])),
            (&m["pitch"], num(&per["mtheta"])),
            (&m["forcing"], num(&per["c"])),
        ] {
            assert!(
                (num(&series["constant"]) - want).abs() < 1e-5,
                "{name}: {series}"
            );
            for h in f64s(&series["cos"]).into_iter().chain(f64s(&series["sin"])) {
                assert!(h.abs() < 1e-5, "{name}: {series}");
            }
        }

        // spillover --amplitudes-from: mode 2 is a pure 1/rev A cos ψ + B sin ψ, modes 3 and 4
        // are zero, so q_S = (A − jB, 0, 0) at 1/rev and 0 at 2..8/rev. The bias T(jnΩ) q_S
        // is then zero at 2..8/rev; at 1/rev it is T₁₂(jΩ)(A − jB), T real (the sensor model
        // has no damping), so in phase with A − jB (or opposite), and at most the worst-case
        // gain times |A − jB| (Cauchy–Schwarz).
        let v = json(&["spillover", "--amplitudes-from", f, "--json"]);
        let sp = &e["spillover"];
        let (are, aim) = (num(&sp["re"]), num(&sp["im"]));
        let bias = v["bias"].as_array().unwrap();
        assert_eq!(bias.len(), 8, "{name}: {v}");
        let part = |h: &Value| (num(&h["bias"][0]["re"]), num(&h["bias"][0]["im"]));
        let size = |h: &Value| part(h).0.hypot(part(h).1);
        let (bre, bim) = part(&bias[0]);
        let first = size(&bias[0]);
        let gain = num(&v["gain"][0]["gain"][0]);
        assert!(
            first > 0.0 && first <= gain * are.hypot(aim) * (1.0 + 1e-9),
            "{name}: {v}"
        );
        // Im(bias · conj(a)) = 0: the two in phase.
        let cross = bim * are - bre * aim;
        assert!(
            cross.abs() < 1e-9 * first * are.hypot(aim),
            "{name}: {bre}{bim:+}j"
        );
        for h in &bias[1..] {
            assert!(size(h) < 1e-9 * first, "{name}: {h}");
        }

        // resample --rate 100: every fifth instant, the 4.3 Hz tone through the 40 Hz
        // anti-alias filter unchanged, the azimuth still Ω t + ψ0 wrapped.
        let rs = &e["resample"];
        let rate = num(&rs["rate_hz"]);
        let resampled = out("resampled.parquet");
        let (code, _, err) = rotorstate(&[
            "resample",
            "--input",
            f,
            "--rate",
            &rate.to_string(),
            "--out",
            resampled.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{name}: {err}");
        let back = rotorstate_io::record::read_record(&resampled).unwrap();
        assert_eq!(back.rows(), rs["rows"].as_u64().unwrap() as usize, "{name}");
        let t = back.get("time_s").unwrap();
        let at = t.iter().position(|&x| (x - 1.0).abs() < 1e-9).unwrap();
        let q2 = back.get("b1_q2").unwrap()[at];
        assert!(
            (q2 - num(&rs["b1_q2_at_1s"])).abs() < 1e-6,
            "{name}: b1_q2(1 s) = {q2}"
        );
        let psi = back.get("azimuth_rad").unwrap()[at];
        assert!(
            ((psi0 + omega).rem_euclid(TAU) - psi).abs() < 1e-9,
            "{name}: ψ(1 s) = {psi}"
        );
        // The output is rotorstate's file: no pandas or Arrow schema of the input's layout.
        for key in rotorstate_io::record::LAYOUT_KEYS {
            assert!(
                !back.metadata.contains_key(key),
                "{name}: {key} carried over"
            );
        }
        assert!(back.metadata.contains_key("rotorstate.resample"), "{name}");

        // simulate with the file's b1_pitch_rad as a `[[pitch]] kind = "file"` series on blade 1:
        // the simulated blade 1 pitch is the 8° collective plus the file's, row for row, and
        // blade 2 keeps the collective.
        let (code, preset, err) = rotorstate(&["preset", "show", "bittanti-lovera"]);
        assert_eq!(code, 0, "{err}");
        let config = out("toml");
        let pitch = format!(
            "\n[[pitch]]\nkind = \"file\"\ntarget = \"blades\"\nblades = [1]\npath = {:?}\n",
            f
        );
        std::fs::write(&config, preset + &pitch).unwrap();
        let simulated = out("simulated.parquet");
        let duration = format!("{}s", (rows - 1) as f64 / fs);
        let (code, _, err) = rotorstate(&[
            "simulate",
            "--config",
            config.to_str().unwrap(),
            "--duration",
            &duration,
            "--rate",
            &fs.to_string(),
            "--out",
            simulated.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{name}: {err}");
        let sim = rotorstate_io::record::read_record(&simulated).unwrap();
        assert_eq!(sim.rows(), rows, "{name}");
        let collective = 8f64.to_radians();
        let file_pitch = record.get("b1_pitch_rad").unwrap();
        for (got, p) in zip_eq(sim.get("b1_pitch_rad").unwrap(), file_pitch) {
            assert!(
                (got - (collective + p)).abs() < 1e-12,
                "{name}: {got} vs {p}"
            );
        }
        for &got in sim.get("b2_pitch_rad").unwrap() {
            assert!(
                (got - collective).abs() < 1e-12,
                "{name}: blade 2 pitch {got}"
            );
        }

        // estimate: the bittanti-lovera preset on the five blades' first accelerometers.
        let estimated = out("estimated.parquet");
        let v = json(&[
            "estimate",
            "--method",
            "inverse",
            "--preset",
            "bittanti-lovera",
            "--input",
            f,
            "--out",
            estimated.to_str().unwrap(),
            "--json",
        ]);
        assert_eq!(v["method"], "inverse", "{name}: {v}");
        let est = rotorstate_io::record::read_record(&estimated).unwrap();
        assert_eq!(est.rows(), rows, "{name}");
        for b in 1..=5 {
            let q = est.get(&format!("b{b}_q1_est")).unwrap();
            assert!(q.iter().all(|x| x.is_finite()), "{name}: b{b}_q1_est");
        }

        // daq synthesise: the file's blade-1 accelerometer as the buffer card's tagged words,
        // read back by daq channels within half a code (5/1024 V through the map's gain).
        let acc = record.get("b1_acc1_mps2").unwrap();
        let (lo, hi) = acc
            .iter()
            .fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
        let (offset, gain) = (0.5 * (lo + hi), 1.25 * 0.5 * (hi - lo) / 4.9);
        let map = out("map.toml");
        std::fs::write(
            &map,
            format!(
                "[[channel]]\nid = 2\nname = \"one_per_rev\"\nrole = \"one-per-rev\"\n\n\
                 [[channel]]\nid = 3\nname = \"ramp\"\nrole = \"ramp\"\n\n\
                 [[channel]]\nid = 10\nname = \"acc\"\nrole = \"blade-acceleration\"\n\
                 unit = \"m/s^2\"\ngain = {gain:?}\noffset = {offset:?}\nblade = 1\nsensor = 1\n"
            ),
        )
        .unwrap();
        let (tag, back) = (out("tag"), out("back.parquet"));
        let m = map.to_str().unwrap();
        let v = json(&[
            "daq",
            "synthesise",
            f,
            "--map",
            m,
            "--out",
            tag.to_str().unwrap(),
            "--json",
        ]);
        assert_eq!(v["frames"], rows, "{name}: {v}");
        let rate = format!("{fs}");
        let args = [
            "daq",
            "channels",
            tag.to_str().unwrap(),
            "--map",
            m,
            "--rate",
            &rate,
        ];
        let (code, _, err) =
            common::rotorstate(&[&args[..], &["--out", back.to_str().unwrap()]].concat());
        assert_eq!(code, 0, "{name}: {err}");
        let back = rotorstate_io::record::read_record(&back).unwrap();
        let half_code = 0.5 * 10.0 / 1024.0 * gain;
        for (got, want) in zip_eq(back.get("b1_acc1_mps2").unwrap(), acc) {
            assert!(
                (got - want).abs() <= half_code * (1.0 + 1e-9),
                "{name}: {got} vs {want}"
            );
        }
    }
}

/// The brotli file pyarrow wrote (`peers/make_brotli_parquet.py`) is one of the files the test
/// above checks against the closed-form answers, and it is brotli in every column chunk — so
/// those checks read brotli pages, not a plain file; its 1/rev tone reads back as
/// `A cos ψ + B sin ψ` at every row.
#[test]
fn a_brotli_file_written_by_pyarrow_is_read() {
    use parquet::basic::Compression;
    use parquet::file::reader::{FileReader, SerializedFileReader};
    let e = expected();
    let path = data().join("pyarrow_brotli.parquet");
    assert!(files(&e).contains(&path), "expected.json lists {path:?}");
    let reader = SerializedFileReader::new(std::fs::File::open(&path).unwrap()).unwrap();
    let groups = reader.metadata().row_groups();
    assert!(!groups.is_empty());
    for chunk in groups.iter().flat_map(|g| g.columns()) {
        assert!(
            matches!(chunk.compression(), Compression::BROTLI(_)),
            "{}: {:?}",
            chunk.column_path(),
            chunk.compression()
        );
    }
    let t = rotorstate_io::record::read_record(&path).unwrap();
    assert_eq!(t.rows(), e["rows"].as_u64().unwrap() as usize);
    let (fs, omega, psi0) = (
        num(&e["sample_rate_hz"]),
        num(&e["rotor_speed_rad_s"]),
        num(&e["azimuth_at_0_rad"]),
    );
    // The spillover amplitude is A − jB of the tone A cos ψ + B sin ψ.
    let (a, b) = (num(&e["spillover"]["re"]), -num(&e["spillover"]["im"]));
    for (k, q2) in t.column("b1_q2").unwrap().iter().enumerate() {
        let psi = psi0 + omega * k as f64 / fs;
        let want = a * psi.cos() + b * psi.sin();
        assert!((q2 - want).abs() < 1e-12, "row {k}: {q2} vs {want}");
    }
}

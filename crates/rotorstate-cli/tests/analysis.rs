//! The identification and spectrum subcommands on data with known answers.

mod common;

use common::{json, rotorstate, zip_eq};

/// y(t) = 1.5 y(t−1) − 0.7 y(t−2) + 1.0 u(t−1) + 0.5 u(t−2), noise-free, with a deterministic
/// pseudo-random input; also a 12 Hz sine for the spectrum.
fn write_data(path: &std::path::Path) {
    let n = 4000;
    let fs = 200.0;
    let mut u = vec![0.0; n];
    let mut state: u64 = 12345;
    for v in u.iter_mut() {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        *v = ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5;
    }
    let mut y = vec![0.0; n];
    // From rest: terms before t = 0 are zero.
    let at = |v: &[f64], t: usize, lag: usize| if t >= lag { v[t - lag] } else { 0.0 };
    for t in 1..n {
        y[t] = 1.5 * at(&y, t, 1) - 0.7 * at(&y, t, 2) + 1.0 * at(&u, t, 1) + 0.5 * at(&u, t, 2);
    }
    let mut text = String::from("time_s,u,y,sine\n");
    for t in 0..n {
        let time = t as f64 / fs;
        text.push_str(&format!(
            "{time},{},{},{}\n",
            u[t],
            y[t],
            (2.0 * std::f64::consts::PI * 12.0 * time).sin()
        ));
    }
    std::fs::write(path, text).unwrap();
}

#[test]
fn arx_recovers_a_known_noise_free_system() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("io.csv");
    write_data(&csv);
    let v = json(&[
        "identify",
        "arx",
        "--input",
        csv.to_str().unwrap(),
        "--y",
        "y",
        "--u",
        "u",
        "--orders",
        "2,2,1",
        "--json",
    ]);
    let a: Vec<f64> = v["a"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let b: Vec<f64> = v["b"][0]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    for (got, want) in zip_eq(&a, [1.0, -1.5, 0.7]) {
        assert!((got - want).abs() < 1e-9, "a = {a:?}");
    }
    for (got, want) in zip_eq(&b, [1.0, 0.5]) {
        assert!((got - want).abs() < 1e-9, "b = {b:?}");
    }
    for key in [
        "loss",
        "fpe",
        "aic",
        "fit_percent",
        "fit_one_step_percent",
        "fit_simulation_percent",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert!(v["fit_simulation_percent"].as_f64().unwrap() > 99.9);
    assert!((v["sample_time_s"].as_f64().unwrap() - 0.005).abs() < 1e-12);
}

#[test]
fn output_error_model_of_the_same_system() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("io.csv");
    write_data(&csv);
    // y = (q⁻¹ + 0.5 q⁻²)/(1 − 1.5 q⁻¹ + 0.7 q⁻²) u exactly: an OE(2,2,1) model.
    let v = json(&[
        "identify",
        "oe",
        "--input",
        csv.to_str().unwrap(),
        "--y",
        "y",
        "--u",
        "u",
        "--orders",
        "2,2,1",
        "--json",
    ]);
    let f: Vec<f64> = v["f"][0]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    for (got, want) in zip_eq(&f, [1.0, -1.5, 0.7]) {
        // Prediction-error iterations stop on a relative loss change of 1e-10.
        assert!((got - want).abs() < 1e-4, "f = {f:?}");
    }
}

#[test]
fn transient_samples_shorten_the_criterion_and_a_bad_count_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("io.csv");
    write_data(&csv);
    let c = csv.to_str().unwrap();
    let args = |skip: &str| {
        [
            "identify",
            "oe",
            "--input",
            c,
            "--y",
            "y",
            "--u",
            "u",
            "--orders",
            "2,2,1",
            "--transient-samples",
            skip,
            "--json",
        ]
        .map(String::from)
    };
    let all = json(&args("0").iter().map(|s| s.as_str()).collect::<Vec<_>>());
    let cut = json(&args("50").iter().map(|s| s.as_str()).collect::<Vec<_>>());
    assert_eq!(
        all["samples"].as_u64().unwrap() - cut["samples"].as_u64().unwrap(),
        50
    );
    let (code, _, err) = rotorstate(
        &args("1000000")
            .iter()
            .map(|s| s.as_str())
            .collect::<Vec<_>>(),
    );
    assert_eq!(code, 1);
    assert!(
        err.contains("transient_samples") && err.contains("1000000"),
        "{err}"
    );
}

#[test]
fn psd_peaks_at_the_sine_and_bad_columns_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("io.csv");
    write_data(&csv);
    let out = dir.path().join("psd.csv");
    let v = json(&[
        "spectrum",
        "psd",
        "--input",
        csv.to_str().unwrap(),
        "--x",
        "sine",
        "--nperseg",
        "400",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    let f: Vec<f64> = v["frequency_hz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let p: Vec<f64> = v["psd"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let imax = (0..p.len()).max_by(|&a, &b| p[a].total_cmp(&p[b])).unwrap();
    assert!((f[imax] - 12.0).abs() < 1e-9, "peak at {} Hz", f[imax]);
    assert!(std::fs::read_to_string(&out)
        .unwrap()
        .starts_with("frequency_hz,psd\n"));
    let (code, _, err) = rotorstate(&[
        "spectrum",
        "psd",
        "--input",
        csv.to_str().unwrap(),
        "--x",
        "nope",
    ]);
    assert_eq!(code, 1);
    assert!(
        err.contains("no column \"nope\"; the columns are time_s, u, y, sine"),
        "{err}"
    );
    let (code, _, err) = rotorstate(&[
        "identify",
        "arx",
        "--input",
        csv.to_str().unwrap(),
        "--y",
        "y",
        "--u",
        "u",
        "--orders",
        "2,2",
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("expected 3: na,nb,nk"), "{err}");
}

#[test]
fn validation_numbers_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("io.csv");
    write_data(&csv);
    let plots = dir.path().join("plots");
    let v = json(&[
        "identify",
        "arx",
        "--input",
        csv.to_str().unwrap(),
        "--y",
        "y",
        "--u",
        "u",
        "--orders",
        "2,2,1",
        "--plots",
        plots.to_str().unwrap(),
        "--json",
    ]);
    // Noise-free data of the true structure: poles of z² − 1.5z + 0.7, zero of z + 0.5.
    let poles = v["validation"]["poles"][0].as_array().unwrap();
    for p in poles {
        let (re, im) = (p["re"].as_f64().unwrap(), p["im"].as_f64().unwrap());
        assert!(
            (re - 0.75).abs() < 1e-8 && (im.abs() - (0.7f64 - 0.5625).sqrt()).abs() < 1e-8,
            "{p}"
        );
    }
    let zeros = v["validation"]["zeros"][0].as_array().unwrap();
    assert!((zeros[0]["re"].as_f64().unwrap() + 0.5).abs() < 1e-8);
    // The same poles in Hz and damping: s = ln z / Ts at Ts = 1/200 s, f = |s|/2π,
    // ζ = −Re s/|s|, with |z| = √0.7 and arg z = atan(√(0.7 − 0.75²)/0.75).
    let (r, theta) = (0.7f64.sqrt(), ((0.7f64 - 0.5625).sqrt() / 0.75).atan());
    let (sre, sim) = (r.ln() * 200.0, theta * 200.0);
    let wn = sre.hypot(sim);
    for p in v["poles"].as_array().unwrap() {
        let f = p["frequency_hz"].as_f64().unwrap();
        let zeta = p["damping_ratio"].as_f64().unwrap();
        assert!((f - wn / (2.0 * std::f64::consts::PI)).abs() < 1e-6, "{p}");
        assert!((zeta + sre / wn).abs() < 1e-8, "{p}");
    }
    assert_eq!(v["stable"], serde_json::json!(true));
    assert!((v["largest_pole"].as_f64().unwrap() - r).abs() < 1e-8);
    let bode = std::fs::read_to_string(plots.join("frequency_response.svg")).unwrap();
    assert!(bode.contains("|G| (dB)") && bode.contains("arg G (deg)"));
    // White-noise input: a coherence panel, no excited lines.
    assert!(
        bode.contains("Coherence γ² (Welch, 15 segments)"),
        "coherence panel"
    );
    assert!(!bode.contains("excited lines"));
    let sim = std::fs::read_to_string(plots.join("simulation.svg")).unwrap();
    assert!(
        sim.contains("Whole record (20.0 s)"),
        "whole-record statistics"
    );
    for (name, title) in [
        ("residual_autocorrelation.svg", "Residual autocorrelation"),
        (
            "residual_input_correlation_1.svg",
            "Residual–input cross-correlation, u",
        ),
        ("simulation.svg", "Simulation against data"),
        ("poles_zeros.svg", "Poles and zeros"),
        ("frequency_response.svg", "Frequency response"),
    ] {
        let text =
            std::fs::read_to_string(plots.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(text.starts_with("<svg") && text.contains(title), "{name}");
    }
}

/// A multisine input on 4, 12 and 30 Hz (bins of the plots' Welch estimate: 4000 samples at
/// 200 Hz give segments of 500, Δf = 0.4 Hz) through the ARX system of `write_data`: the Bode
/// plot marks exactly those lines, in Hz (no azimuth column), above the coherence panel.
#[test]
fn identify_plots_mark_the_lines_of_a_multisine_input() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("ms.csv");
    let (n, fs) = (4000, 200.0);
    let tones = [(4.0, 1.0), (12.0, 0.7), (30.0, 0.5)];
    let u: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 / fs;
            (tones.iter().enumerate())
                .map(|(m, (f, a))| a * (2.0 * std::f64::consts::PI * f * t + m as f64).cos())
                .sum()
        })
        .collect();
    let mut y = vec![0.0; n];
    for t in 2..n {
        y[t] = 1.5 * y[t - 1] - 0.7 * y[t - 2] + u[t - 1] + 0.5 * u[t - 2];
    }
    let mut text = String::from("time_s,u,y\n");
    for k in 0..n {
        text.push_str(&format!("{},{},{}\n", k as f64 / fs, u[k], y[k]));
    }
    std::fs::write(&csv, text).unwrap();
    let plots = dir.path().join("plots");
    let (code, _, err) = rotorstate(&[
        "identify",
        "arx",
        "--input",
        csv.to_str().unwrap(),
        "--y",
        "y",
        "--u",
        "u",
        "--orders",
        "2,2,1",
        "--plots",
        plots.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let bode = std::fs::read_to_string(plots.join("frequency_response.svg")).unwrap();
    assert!(bode.contains("excited lines (input)") && bode.contains("Coherence γ²"));
    for label in ["4.00 Hz", "12.00 Hz", "30.00 Hz"] {
        assert!(bode.contains(label), "no mark {label}");
    }
    assert_eq!(bode.matches(" Hz\n</text>").count(), 3, "three marks");
    // With a 4 Hz rotor the same lines are 1, 3 and 7.5 per rev.
    let base = [
        "identify",
        "arx",
        "--input",
        csv.to_str().unwrap(),
        "--y",
        "y",
        "--u",
        "u",
        "--orders",
        "2,2,1",
        "--plots",
        plots.to_str().unwrap(),
        "--rotor-speed",
        "4 Hz",
    ];
    let (code, _, err) = rotorstate(&base);
    assert_eq!(code, 0, "{err}");
    let bode = std::fs::read_to_string(plots.join("frequency_response.svg")).unwrap();
    for label in ["1.00/rev", "3.00/rev", "7.50/rev"] {
        assert!(bode.contains(label), "no mark {label}");
    }
}

/// `spectrum --out` writes the settings it was given, and the units, in the sidecar; `--plots`
/// draws the PSD in dB with the n/rev marks of `--rotor-speed`.
#[test]
fn spectrum_writes_its_settings_beside_the_csv_and_a_plot() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("io.csv");
    write_data(&csv);
    let (out, plots) = (dir.path().join("psd.csv"), dir.path().join("plots"));
    let (code, stdout, err) = rotorstate(&[
        "spectrum",
        "psd",
        "--input",
        csv.to_str().unwrap(),
        "--x",
        "sine",
        "--nperseg",
        "400",
        "--overlap",
        "100",
        "--window",
        "boxcar",
        "--detrend",
        "none",
        "--scaling",
        "spectrum",
        "--out",
        out.to_str().unwrap(),
        "--plots",
        plots.to_str().unwrap(),
        "--rotor-speed",
        "240 rpm",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("psd.csv.json"), "{stdout}");
    let side: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("psd.csv.json")).unwrap())
            .unwrap();
    let s = &side["rotorstate.spectrum"];
    assert_eq!(
        (
            &s["window"],
            &s["nperseg"],
            &s["noverlap"],
            &s["detrend"],
            &s["scaling"]
        ),
        (
            &"boxcar".into(),
            &400.into(),
            &100.into(),
            &"none".into(),
            &"spectrum".into()
        )
    );
    // 4000 samples at 200 Hz (time_s): (4000 − 100)/300 = 13 segments, Δf = 0.5 Hz.
    assert_eq!(s["sample_rate_hz"].as_f64(), Some(200.0));
    assert_eq!(s["segments"], 13);
    assert_eq!(s["frequency_resolution_hz"].as_f64(), Some(0.5));
    assert_eq!(s["units"]["frequency_hz"], "Hz");
    assert_eq!(s["units"]["psd"], "(unit(sine))^2");
    assert_eq!(side["rows"], 201);
    let svg = std::fs::read_to_string(plots.join("spectrum.svg")).unwrap();
    assert!(svg.contains("PSD of sine") && svg.contains("dB re 1"));
    // 4 Hz rotor, Nyquist 100 Hz: 24 harmonics drawn, 12 labelled (every second), 1/rev first.
    assert!(svg.contains("1/rev") && svg.contains("24/rev") && !svg.contains("25/rev"));
}

/// A record with a 12 Hz sine `x`, a zero channel `z` and a channel `big` ~ 1e200, at 200 Hz.
fn write_bad_data(path: &std::path::Path) {
    let mut text = String::from("time_s,x,z,big\n");
    for t in 0..2000 {
        let time = t as f64 / 200.0;
        let s = (2.0 * std::f64::consts::PI * 12.0 * time).sin();
        let noise = ((t * t) % 17) as f64 / 17.0 - 0.5;
        text.push_str(&format!("{time},{s},0,{:e}\n", 1e200 * (s + noise)));
    }
    std::fs::write(path, text).unwrap();
}

#[test]
fn spectrum_sizes_zero_power_and_huge_values_are_refused_with_the_column_named() {
    use common::refused;
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("bad.csv");
    write_bad_data(&csv);
    let input = csv.to_str().unwrap();
    // Both used to abort the process (capacity overflow, allocation failure).
    for n in ["18446744073709551615", "5000000000", "2001"] {
        refused(
            &[
                "spectrum",
                "psd",
                "--input",
                input,
                "--x",
                "x",
                "--nperseg",
                n,
            ],
            &[&format!(
                "--nperseg = {n} is longer than the record of 2000 samples"
            )],
        );
    }
    // All-NaN FRF and coherence columns before.
    refused(
        &[
            "spectrum",
            "frf",
            "--input",
            input,
            "--x",
            "z",
            "--y",
            "x",
            "--nperseg",
            "256",
        ],
        &["input column z has zero power"],
    );
    refused(
        &[
            "spectrum",
            "coherence",
            "--input",
            input,
            "--x",
            "x",
            "--y",
            "z",
            "--nperseg",
            "256",
        ],
        &["output column z has zero power"],
    );
    // NaN PSD and `null` JSON before.
    refused(
        &[
            "spectrum",
            "psd",
            "--input",
            input,
            "--x",
            "big",
            "--nperseg",
            "256",
            "--json",
        ],
        &["the spectrum of column big is outside the range of f64"],
    );
}

#[test]
fn identification_on_overflowing_values_is_refused_not_a_hang() {
    use common::refused;
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("bad.csv");
    write_bad_data(&csv);
    let input = csv.to_str().unwrap();
    // ARX and OE looped forever in the SVD of the overflowed R factor.
    refused(
        &[
            "identify", "arx", "--input", input, "--y", "big", "--u", "x", "--orders", "2,2,1",
        ],
        &["channel `big`: its sum of squares", "above 1e300"],
    );
    refused(
        &[
            "identify", "oe", "--input", input, "--y", "x", "--u", "big", "--orders", "2,2,1",
        ],
        &["channel `big`"],
    );
}

#[test]
fn fit_shape_refuses_span_fractions_off_the_blade() {
    use common::refused;
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("shape.csv");
    // ξ = 1e40 made the coefficients NaN and −inf, printed ready to paste.
    std::fs::write(&csv, "xi,eta\n0.1,0.01\n0.5,0.2\n0.8,0.6\n1e40,1\n").unwrap();
    refused(
        &["fit-shape", csv.to_str().unwrap()],
        &[
            "point 4 has ξ = 1",
            "span fractions run from 0 at the root to 1 at the tip",
        ],
    );
}

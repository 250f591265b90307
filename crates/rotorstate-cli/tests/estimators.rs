//! The estimator subcommands: design-filter, estimate, spillover, place.

mod common;
#[path = "common/prediction.rs"]
mod prediction;

use common::{json, rotorstate};

/// The steady-state rms error of blade 1's K = 1 inverse-filter estimate of the flap from one
/// sensor at `x_over_r`, predicted in the frequency domain from the simulated truth's harmonics
/// `0..=h` (see the derivation at its use and in `common/prediction.rs`).
fn predicted_rms_error(run: &std::path::Path, x_over_r: f64, h: usize) -> f64 {
    let sim = rotorstate_io::record::read_record(run).unwrap();
    prediction::predicted_error(&sim, x_over_r, h).0
}

#[test]
fn design_filter_json_meets_its_bound_and_places_poles_at_the_characteristic_frequency() {
    let v = json(&[
        "design-filter",
        "--modes",
        "1",
        "--sensors",
        "0.1",
        "--error-bound",
        "0.05",
        "--harmonics",
        "8",
        "--json",
    ]);
    let alpha = v["alpha"].as_f64().unwrap();
    assert!(alpha > 0.0);
    let errors = v["errors"].as_array().unwrap();
    assert_eq!(errors.len(), 8);
    let worst = errors
        .iter()
        .map(|e| e["magnitude_error"].as_f64().unwrap().abs())
        .fold(0.0, f64::max);
    assert!(
        (worst - 0.05).abs() < 1e-6,
        "the design rule makes the worst error equal the bound: {worst}"
    );
    for e in errors {
        assert!(e.get("harmonic").is_some() && e.get("complex_error").is_some());
    }
    // K = 1: poles −α ± jΩ₁(x); for a nearly rigid flap Ω₁(x)² ≈ Ω² x/(x − e) (docs/model.md §2) with
    // Ω = 27 rad/s, x = 0.8 m, e = 0.3 m.
    let poles = v["poles"].as_array().unwrap();
    assert_eq!(poles.len(), 2);
    let rigid = 27.0 * (0.8f64 / 0.5).sqrt();
    for p in poles {
        assert!((p["re"].as_f64().unwrap() + alpha).abs() < 1e-9 * alpha);
        assert!(
            (p["im"].as_f64().unwrap().abs() - rigid).abs() < 0.005 * rigid,
            "{p}"
        );
    }
    assert!(!v["sections"].as_array().unwrap().is_empty());
}

#[test]
fn estimate_spillover_and_place_on_the_bittanti_lovera_rotor() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run.parquet");
    let (code, _, err) = rotorstate(&[
        "simulate",
        "--preset",
        "bittanti-lovera",
        "--set",
        "flight.advance_ratio=0.2",
        "--duration",
        "6s",
        "--rate",
        "500",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let est = dir.path().join("est.csv");
    let v = json(&[
        "estimate",
        "--method",
        "inverse",
        "--input",
        run.to_str().unwrap(),
        "--out",
        est.to_str().unwrap(),
        "--modes",
        "1",
        "--json",
    ]);
    let errors = v["errors"].as_array().unwrap();
    assert_eq!(errors.len(), 5, "one row per blade");
    // The bound, derived: in periodic steady state the K = 1 filter's error at harmonic n is
    // e_n = (F_d(e^{jnΩT}) D_1(jnΩ) − 1) q_{1,n} + F_d(e^{jnΩT}) D_S(jnΩ) q_{S,n} (docs/model.md §3.2:
    // approximation plus spillover), with the digital filter actually run and the true harmonics
    // q_{j,n} of all four modes read off the simulated record (second half, as the report's
    // window). Its rms is √(e_0² + ½ Σ_{n≥1} |e_n|²); harmonics above 4 carry < 1e-6 rad. The
    // time-domain run must agree with this frequency-domain prediction to the filter's leftover
    // start-up transient (e^{−α t} with α = 2.34 rad/s over the 3 s skipped: 1e-3) and the fit of
    // non-whole revolutions, and blade 1's truth stands for all five (identical blades, phase
    // shifted): 1%. (Measured: within 0.4% on every blade; the rms error is 21% of the rms
    // flapping, dominated by the static bending seen at 10% R, e_0 ≈ 4.3e-3 rad.)
    let predicted = predicted_rms_error(&run, 0.1, 4);
    eprintln!("predicted steady-state rms error {predicted:.6e} rad");
    for e in errors {
        let got = e["rms_error"].as_f64().unwrap();
        assert!(
            (got - predicted).abs() < 0.01 * predicted,
            "rms error {got} vs predicted {predicted}: {e}"
        );
    }
    let text = std::fs::read_to_string(&est).unwrap();
    assert!(
        text.starts_with("time_s,azimuth_rad,b1_q1_est,b1_qd1_est"),
        "{}",
        &text[..80]
    );

    let v = json(&[
        "spillover",
        "--modes",
        "1",
        "--sensors",
        "0.1",
        "--harmonics",
        "4",
        "--json",
    ]);
    let gain = v["gain"].as_array().unwrap();
    assert_eq!(gain.len(), 4);
    assert_eq!(gain[0]["gain"].as_array().unwrap().len(), 1);
    // A tip sensor suffers far more spillover at 1/rev than a root sensor (paper Table 1).
    let tip = json(&[
        "spillover",
        "--modes",
        "1",
        "--sensors",
        "0.9",
        "--harmonics",
        "4",
        "--json",
    ]);
    assert!(
        tip["gain"][0]["gain"][0].as_f64().unwrap() > 5.0 * gain[0]["gain"][0].as_f64().unwrap()
    );

    let v = json(&[
        "place",
        "--count",
        "2",
        "--objective",
        "condition",
        "--method",
        "kinematic",
        "--bounds",
        "0.1,0.95",
        "--json",
    ]);
    let best: Vec<f64> = v["best"]["stations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(best.len(), 2);
    assert!(
        best.iter()
            .all(|&x| (0.1 - 1e-9..=0.95 + 1e-9).contains(&x)),
        "{best:?}"
    );
    assert!(!v["runners_up"].as_array().unwrap().is_empty());
}

#[test]
fn bad_sensor_sets_are_refused_with_the_reason() {
    let (code, _, err) = rotorstate(&["design-filter", "--modes", "2", "--sensors", "0.5,0.5"]);
    assert_eq!(code, 1);
    assert!(err.contains("condition number"), "{err}");
    let (code, _, err) = rotorstate(&["design-filter", "--modes", "2", "--sensors", "0.5"]);
    assert_eq!(code, 1);
    assert!(
        err.starts_with("error: designing the inverse-model filter"),
        "{err}"
    );
    let (code, _, err) = rotorstate(&["design-filter", "--modes", "1", "--sensors", "1.3"]);
    assert_eq!(code, 1);
    assert!(err.contains("--sensors[1] = 1.3 is off the blade"), "{err}");
}

/// docs/model.md §4: with spillover (N > K) the bias of the harmonic estimator on simulated data is
/// T(jnΩ) q_S,n computed from the simulated spillover harmonics — through two commands that share
/// no code path beyond the sensor model (estimate runs the streaming estimator on accelerations;
/// spillover evaluates D_K⁻¹ D_S on the true modal harmonics).
#[test]
fn harmonic_estimator_bias_equals_the_predicted_spillover_in_forward_flight() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("ff.parquet");
    let (code, _, err) = rotorstate(&[
        "simulate",
        "--preset",
        "bittanti-lovera",
        "--set",
        "flight.advance_ratio=0.3",
        "--duration",
        "6s",
        "--rate",
        "1000",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let mut gaps = Vec::new();
    for (sensor, station) in [("1", "0.1"), ("4", "0.9")] {
        let est = json(&[
            "estimate",
            "--method",
            "harmonic",
            "--input",
            run.to_str().unwrap(),
            "--out",
            dir.path().join("e.csv").to_str().unwrap(),
            "--use-sensors",
            sensor,
            "--json",
        ]);
        let sp = json(&[
            "spillover",
            "--modes",
            "1",
            "--sensors",
            station,
            "--harmonics",
            "4",
            "--amplitudes-from",
            run.to_str().unwrap(),
            "--json",
        ]);
        for h in 0..2 {
            let e = &est["errors"][0]["harmonic_errors"][h];
            let b = &sp["bias"][h]["bias"][0];
            let (er, ei) = (e["re"].as_f64().unwrap(), e["im"].as_f64().unwrap());
            let (br, bi) = (b["re"].as_f64().unwrap(), b["im"].as_f64().unwrap());
            let rel = ((er - br).powi(2) + (ei - bi).powi(2)).sqrt() / (br * br + bi * bi).sqrt();
            // The library test checks 1e-6 on exact periodic motion. Here 232.7 samples per
            // revolution make no window exactly whole revolutions, and the two commands fit their
            // harmonics on different windows, which leaves 1.4e-6 (root) to 5.7e-6 (tip) at 1/rev and up to 6e-5 on the
            // thousand times smaller 2/rev bias.
            let tolerance = if h == 0 { 1e-5 } else { 1e-4 };
            assert!(rel < tolerance, "sensor {station} R, harmonic {}: estimated error {er}{ei:+}j, predicted bias {br}{bi:+}j", h + 1);
        }
        gaps.push(
            est["errors"][0]["harmonic_errors"][0]["abs"]
                .as_f64()
                .unwrap(),
        );
    }
    // Table 1's shape: the tip sensor's first-harmonic flapping is far worse than the root's.
    assert!(
        gaps[1] > 10.0 * gaps[0],
        "root {} vs tip {}",
        gaps[0],
        gaps[1]
    );
}

#[test]
fn harmonic_counts_outside_1_to_1000_are_refused_naming_the_option() {
    use common::refused;
    for (cmd, opt) in [
        (&["spillover"][..], "--harmonics"),
        (&["design-filter", "--sensors", "0.5"][..], "--harmonics"),
        (
            &["place", "--count", "1", "--modes", "1"][..],
            "--harmonics",
        ),
        (&["campbell"][..], "--per-rev"),
    ] {
        for value in ["0", "100000000"] {
            let mut args = cmd.to_vec();
            args.extend([opt, value]);
            refused(
                &args,
                &[&format!("{opt} = {value} must be between 1 and 1000")],
            );
        }
    }
}

#[test]
fn place_with_no_sensors_or_an_oversized_search_is_refused_at_once() {
    use common::refused;
    // `--count 0 --objective spillover` indexed out of bounds (a panic, status 101).
    refused(
        &["place", "--count", "0", "--objective", "spillover"],
        &["--count = 0 must be at least 1"],
    );
    // C(200, 4) = 64 684 950 combinations plus 505 refinement evaluations.
    refused(
        &[
            "place",
            "--count",
            "4",
            "--modes",
            "1",
            "--grid",
            "200",
            "--min-spacing",
            "0.001",
        ],
        &["64685455 times", "--max-evaluations = 10000000"],
    );
    refused(
        &[
            "place",
            "--count",
            "4",
            "--modes",
            "1",
            "--grid",
            "200",
            "--min-spacing",
            "0.001",
            "--max-evaluations",
            "1000",
        ],
        &["--max-evaluations = 1000"],
    );
}

#[test]
fn estimate_blames_the_real_cause_and_refuses_short_records() {
    use common::refused;
    let dir = std::env::temp_dir().join(format!("rotorstate-est-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let short = dir.join("short.csv");
    let out = dir.join("est.csv");
    let (code, _, err) = rotorstate(&[
        "simulate",
        "--duration",
        "0.004 s",
        "--out",
        short.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    // 5 samples at 1 kHz and Ω = 27 rad/s: 0.004 · 27 / 2π = 0.0172 revolutions.
    refused(
        &[
            "estimate",
            "--method",
            "inverse",
            "--input",
            short.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &[
            "needs a record of at least 2 revolutions",
            "0.0172 revolutions (5 samples)",
        ],
    );
    assert!(!out.exists());
    // The nominal blade has 4 modes; --use-sensors was not given and must not be blamed.
    let line = refused(
        &[
            "estimate",
            "--method",
            "inverse",
            "--input",
            short.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--modes",
            "99",
        ],
        &["modes = 99, but the nominal blade has 4 modes"],
    );
    assert!(!line.contains("--use-sensors"), "{line}");
    refused(
        &["spillover", "--amplitudes-from", short.to_str().unwrap()],
        &["--amplitudes-from needs a record of at least 2 revolutions"],
    );
    std::fs::remove_dir_all(&dir).ok();
}

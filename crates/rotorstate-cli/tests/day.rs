//! A day at the rig as a test: `examples/day-at-the-rig/day.sh` — configuration → modes and
//! Campbell → placement → filter design → simulation with a multisine in /rev → estimate with
//! that design → resample → ARX and Box–Jenkins → the same run as a tagged-word and a PCM
//! recording through `daq … --map` → estimate — run end to end as a user types it, then the
//! numbers at the end checked against the truth the simulation recorded.
//!
//! References, none of them the code's own output:
//! - the seams: each step's file names what the next one used (stations, α, sensors);
//! - the estimate: at the multisine's lines n = 1..4/rev, its response to blade 1's pitch is
//!   `P(n) = Σ_i F_d,1i(e^{jnΩT}) Σ_j D_ij(jnΩ) G_j(n)` — every mode's empirical transfer
//!   function `G_j` from the simulated truth (DFT ratios over whole revolutions), through the
//!   two sensors' rows `D_ij` and the digital filter with the designed α: the flap's own
//!   response with the filter's approximation error and the spillover of mode 3 (docs/model.md
//!   §3.2). Tolerance 1 %, as in `chain.rs`: the window holds whole revolutions to a sample;
//! - the models: their frequency response at the lines against the resampled estimate's own
//!   empirical transfer function, 5 % (the start-up transient and the filter's own poles, as in
//!   `chain.rs`);
//! - the recordings: the same `P(n)` within 1 % plus what quantisation to 10 bits can add
//!   (half a code through the amplifier gain is 0.2 % of the root accelerometer's excursion and
//!   0.4 % of the tip's), and the azimuth from the 1/rev pulses equal to the truth's.

use std::path::Path;

use num_complex::Complex64;
use rotorstate::record::Record;
use rotorstate_io::record::read_record;

mod common;
// Shared with estimators.rs and chain.rs; this test uses only `line`.
#[allow(dead_code)]
#[path = "common/prediction.rs"]
mod prediction;

use prediction::line;

/// The multisine's lines, per rev.
const LINES: [usize; 4] = [1, 2, 3, 4];

fn read_json(dir: &Path, name: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Run the day into a temporary directory.
fn run_day() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/day-at-the-rig/day.sh");
    let out = std::process::Command::new("bash")
        .arg(&script)
        .arg(dir.path())
        .env("ROTORSTATE", env!("CARGO_BIN_EXE_rotorstate"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "day.sh failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    dir
}

/// Blade 1's response at `n`/rev from its pitch to `column` of `record`, over `window`.
fn response(record: &Record, column: &str, n: usize, window: std::ops::Range<usize>) -> Complex64 {
    let psi = rotorstate::spectral::unwrap_azimuth(record.column("azimuth_rad").unwrap());
    let pitch = record.column("b1_pitch_rad").unwrap();
    line(record.column(column).unwrap(), &psi, n, window.clone()) / line(pitch, &psi, n, window)
}

/// `P(n)` of the module docs for the K = 2 filter of `design` on the simulated `sim`.
fn predicted(
    sim: &Record,
    design: &serde_json::Value,
    window: std::ops::Range<usize>,
) -> Vec<Complex64> {
    use rotorstate::estimate::{AlphaSpec, InverseFilterSpec};
    let setup = rotorstate::scenario::Config::from_toml(&sim.metadata["rotorstate.config"])
        .unwrap()
        .check()
        .unwrap();
    let omega = setup.rotor.speed();
    let modes = setup.blade.modes_at(omega).unwrap();
    let radius = setup.rotor.radius();
    let stations: Vec<f64> = floats(&design["stations"])
        .iter()
        .map(|x| x * radius)
        .collect();
    let alpha = AlphaSpec::Given(design["alpha_per_rev"].as_f64().unwrap() * omega);
    let fs = 1.0 / sim.sample_time().unwrap();
    let filter = InverseFilterSpec::new(2, stations.clone(), alpha, 4, fs)
        .design(&modes)
        .unwrap();
    let array = rotorstate::sensor::SensorArray::new(&modes, &stations).unwrap();
    LINES
        .iter()
        .map(|&n| {
            let g: Vec<Complex64> = (1..=modes.count())
                .map(|j| response(sim, &format!("b1_q{j}"), n, window.clone()))
                .collect();
            let w = n as f64 * omega;
            let f = filter.discrete_response(w);
            let d = array.polynomial_matrix(Complex64::new(0.0, w), 0..modes.count());
            (0..2)
                .map(|i| {
                    f[(0, i)]
                        * (0..modes.count())
                            .map(|j| d[(i, j)] * g[j])
                            .sum::<Complex64>()
                })
                .sum()
        })
        .collect()
}

/// The steady whole revolutions of `record` (the second half, start-up transient left out).
fn steady(record: &Record) -> std::ops::Range<usize> {
    let psi = rotorstate::spectral::unwrap_azimuth(record.column("azimuth_rad").unwrap());
    rotorstate::spectral::steady_revolutions(&psi)
}

/// The fitted model's `B(z)/A(z)` (or `B/F` for Box–Jenkins) at `n`/rev, `omega` rad/s.
fn model_response(model: &serde_json::Value, n: usize, omega: f64) -> Complex64 {
    let ts = model["sample_time_s"].as_f64().unwrap();
    let z_inv = Complex64::from_polar(1.0, -(n as f64) * omega * ts);
    let poly = |c: &[f64], shift: i32| -> Complex64 {
        (c.iter().enumerate())
            .map(|(i, c)| c * z_inv.powi(shift + i as i32))
            .sum()
    };
    let nk = model["nk"][0].as_u64().unwrap() as i32;
    let b = poly(&floats(&model["b"][0]), nk);
    let den = if model["model"] == "bj" {
        poly(&floats(&model["f"][0]), 0)
    } else {
        poly(&floats(&model["a"]), 0)
    };
    b / den
}

fn off(a: Complex64, b: Complex64) -> f64 {
    (a - b).norm() / b.norm()
}

#[test]
fn a_day_at_the_rig_runs_command_to_command_and_ends_at_the_truth() {
    let day = run_day();
    let dir = day.path();

    // Seams: the placement is what the design and the simulation used, and the rig file says so.
    let place = read_json(dir, "place.json");
    let design = read_json(dir, "design.json");
    let best = floats(&place["best"]["stations"]);
    assert_eq!(floats(&design["stations"]), best);
    let sim = read_record(&dir.join("run.parquet")).unwrap();
    let setup = rotorstate::scenario::Config::from_toml(&sim.metadata["rotorstate.config"])
        .unwrap()
        .check()
        .unwrap();
    let radius = setup.rotor.radius();
    for (s, x) in common::zip_eq(&setup.sensors, &best) {
        assert!(
            (s / radius - x).abs() < 1e-12,
            "simulated sensor {s} m vs placed {x} R"
        );
    }
    let rig = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/day-at-the-rig/rotor.toml"),
    )
    .unwrap();
    let rig_setup = rotorstate::scenario::Config::from_toml(&rig)
        .unwrap()
        .check()
        .unwrap();
    for (s, x) in common::zip_eq(&rig_setup.sensors, &best) {
        assert!(
            (s / radius - x).abs() < 1e-9,
            "rig file sensor {s} m vs placed {x} R"
        );
    }
    for name in ["estimate.json", "estimate_tagged.json", "estimate_pcm.json"] {
        let est = read_json(dir, name);
        assert_eq!(est["alpha_per_rev"], design["alpha_per_rev"], "{name}");
        assert_eq!(est["modes"], 2, "{name}");
    }
    // The Campbell diagram was drawn and names the crossing near the operating speed.
    let campbell = read_json(dir, "campbell.json");
    let warnings = campbell["warnings"].as_array().unwrap();
    assert!(
        warnings
            .iter()
            .any(|w| w.as_str().unwrap().contains("crosses 5/rev")),
        "{warnings:?}"
    );
    assert!(std::fs::read_to_string(dir.join("campbell.svg"))
        .unwrap()
        .contains("<svg"));

    // The estimate against the truth's prediction.
    let window = steady(&sim);
    let omega = setup.rotor.speed();
    let p = predicted(&sim, &design, window.clone());
    let est = read_record(&dir.join("estimate.parquet")).unwrap();
    assert_eq!(est.rows(), sim.rows());
    for (i, &n) in LINES.iter().enumerate() {
        let got = response(&est, "b1_q1_est", n, window.clone());
        let truth = response(&sim, "b1_q1", n, window.clone());
        eprintln!(
            "{n}/rev: estimate {got:.4e}, predicted {:.4e}, truth {truth:.4e}",
            p[i]
        );
        assert!(
            off(got, p[i]) < 0.01,
            "{n}/rev: estimate {got} vs predicted {}",
            p[i]
        );
    }

    // The models against the resampled estimate's own response at the lines.
    let slow = read_record(&dir.join("estimate_400.parquet")).unwrap();
    let slow_window = steady(&slow);
    for name in ["arx.json", "bj.json"] {
        let model = read_json(dir, name);
        assert!(
            model["warnings"].as_array().unwrap().is_empty(),
            "{name}: {model}"
        );
        for &n in &LINES {
            let own = response(&slow, "b1_q1_est", n, slow_window.clone());
            let fitted = model_response(&model, n, omega);
            eprintln!("{name} {n}/rev: model {fitted:.4e}, estimate {own:.4e}");
            assert!(off(fitted, own) < 0.05, "{name} {n}/rev: {fitted} vs {own}");
        }
    }

    // The recordings: nothing clipped or lost but the PCM stream's last frame (no sync after
    // it), the azimuth from the pulses, the estimate at the prediction.
    for kind in ["tagged", "pcm"] {
        let synthesis = read_json(dir, &format!("synthesise_{kind}.json"));
        let clipped = synthesis["clipped"].as_object().unwrap();
        assert!(clipped.values().all(|c| c == 0), "{kind}: {clipped:?}");
    }
    let channels = read_json(dir, "channels_tagged.json");
    assert_eq!(channels["gap_count"], 0, "{channels}");
    let decoded = read_json(dir, "decode_pcm.json");
    assert_eq!(decoded["lost_frames"], 1, "{decoded}");
    for name in ["estimate_tagged.parquet", "estimate_pcm.parquet"] {
        let rec = read_record(&dir.join(name)).unwrap();
        let rows = rec.rows();
        assert!(
            rows + 1 >= sim.rows() && rows <= sim.rows(),
            "{name}: {rows} rows"
        );
        let tau = std::f64::consts::TAU;
        let truth_psi = &sim.column("azimuth_rad").unwrap()[..rows];
        for (a, t) in rec.column("azimuth_rad").unwrap().iter().zip(truth_psi) {
            let d = (a - t).rem_euclid(tau);
            assert!(d.min(tau - d) < 1e-3, "{name}: azimuth {a} vs {t}");
        }
        let w = window.start..window.end.min(rows);
        for (i, &n) in LINES.iter().enumerate() {
            let got = response(&rec, "b1_q1_est", n, w.clone());
            eprintln!("{name} {n}/rev: {got:.4e}, predicted {:.4e}", p[i]);
            assert!(
                off(got, p[i]) < 0.015,
                "{name} {n}/rev: {got} vs predicted {}",
                p[i]
            );
        }
    }
}

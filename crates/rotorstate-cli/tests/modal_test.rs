//! `rotorstate modal-test` on a synthetic impact test of a 2-mode beam written as CSV.

use std::f64::consts::PI;
use std::fmt::Write as _;

mod common;

use common::rotorstate;

const FREQ: [f64; 2] = [2.34, 15.62];

/// A record: station ξ, hit number, pulses (start sample, amplitude N).
type Record = (f64, usize, Vec<(usize, f64)>);

/// Thesis polynomials (powers 2..5), scaled to η(1) = 1.
fn shape(mode: usize, xi: f64) -> f64 {
    let c = [
        [0.0335, 3.925, -4.914, 1.903],
        [-11.878, 16.261, 2.934, -6.360],
    ];
    let e = |x: f64| -> f64 { (0..4).map(|k| c[mode][k] * x.powi(k as i32 + 2)).sum() };
    e(xi) / e(1.0)
}

/// Long-format CSV: 6 stations, one clean hit each, plus a double hit at ξ = 0.5. Responses by
/// discrete convolution of the sampled force with the modal acceleration impulse responses
/// (2% damping), accelerometer at the tip.
fn write_csv(path: &std::path::Path) {
    let (fs, n, zeta) = (256.0, 4096, 0.02);
    let dt = 1.0 / fs;
    let mut text = String::from("time_s,force_n,response_mps2,station_xi,hit\n");
    let stations = [0.25, 0.4, 0.5, 0.65, 0.8, 1.0];
    let mut records: Vec<Record> = stations
        .iter()
        .map(|&x| (x, 1, vec![(10, 100.0)]))
        .collect();
    records.push((0.5, 2, vec![(10, 100.0), (40, 60.0)]));
    let mut lcg: u64 = 99;
    for (xi, hit, pulses) in records {
        let mut force = vec![0.0; n];
        for &(k0, a) in &pulses {
            for (j, w) in [0.5, 1.0, 0.5].iter().enumerate() {
                force[k0 + j] += a * w;
            }
        }
        let mut resp = force
            .iter()
            .map(|f| f * (shape(0, xi) + shape(1, xi)))
            .collect::<Vec<_>>();
        for (r, freq) in FREQ.iter().enumerate() {
            let w = 2.0 * PI * freq;
            let (s, wd) = (zeta * w, w * (1.0 - zeta * zeta).sqrt());
            let ha = |t: f64| {
                (-s * t).exp() * (-2.0 * s * (wd * t).cos() + (s * s / wd - wd) * (wd * t).sin())
            };
            for (k, f) in force.iter().enumerate().filter(|(_, f)| **f != 0.0) {
                for (i, y) in resp.iter_mut().enumerate().skip(k + 1) {
                    *y += shape(r, xi) * f * dt * ha((i - k) as f64 * dt);
                }
            }
        }
        for i in 0..n {
            lcg = lcg
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let noise = ((lcg >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.01;
            writeln!(
                text,
                "{},{},{},{xi},{hit}",
                i as f64 * dt,
                force[i],
                resp[i] + noise
            )
            .unwrap();
        }
    }
    std::fs::write(path, text).unwrap();
}

#[test]
fn modal_test_on_synthetic_csv() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("hits.csv");
    write_csv(&csv);
    let toml_out = dir.path().join("shapes.toml");
    let frf_out = dir.path().join("frf.uff");
    let (code, out, err) = rotorstate(&[
        "modal-test",
        "--input",
        csv.to_str().unwrap(),
        "--exp-window",
        "4s",
        "--out",
        toml_out.to_str().unwrap(),
        "--frf-out",
        frf_out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["hits"], 7);
    assert_eq!(v["hits_used"], 6);
    assert_eq!(v["flagged"][0]["hit"], 7);
    let reason = v["flagged"][0]["reason"].as_str().unwrap();
    assert!(reason.starts_with("double hit"), "{reason}");
    for r in 0..2 {
        let f = v["modes"][r]["frequency_hz"].as_f64().unwrap();
        assert!((f - FREQ[r]).abs() / FREQ[r] < 0.005, "mode {}: {f}", r + 1);
        let eta = v["modes"][r]["shape"].as_array().unwrap();
        assert_eq!(eta.len(), 6);
        assert!((eta[5].as_f64().unwrap() - 1.0).abs() < 1e-12);
    }
    // Mode 2 changes sign along the span (node near ξ = 0.79).
    assert!(v["modes"][1]["shape"][0].as_f64().unwrap() < 0.0);
    let text = std::fs::read_to_string(&toml_out).unwrap();
    assert_eq!(text.matches("[[blade.shape]]").count(), 2, "{text}");
    assert!(text.contains("nonrotating_frequency = \"2.3"), "{text}");
    let sets = rotorstate_io::uff::read_uff58(&std::fs::read(&frf_out).unwrap()).unwrap();
    assert_eq!(sets.len(), 12);
    assert_eq!((sets[0].func_type, sets[0].reference_node), (4, 250));

    // The text summary names the flagged hit.
    let (code, out, err) = rotorstate(&["modal-test", "--input", csv.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("hit 7 (ξ = 0.5, label 2): double hit"),
        "{out}"
    );
    assert!(out.contains("[[blade.shape]]"), "{out}");
    // Default exponential window: a quarter of the 16 s record.
    assert!(out.contains("Exponential window τ = 4 s"), "{out}");
}

#[test]
fn modal_test_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("bad.csv");
    std::fs::write(&csv, "time_s,force_n,response_mps2,station_xi\n0,1,0,1.5\n0.01,0,0,1.5\n0.02,0,0,1.5\n0.03,0,0,1.5\n").unwrap();
    let (code, _, err) = rotorstate(&["modal-test", "--input", csv.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(
        err.contains("hit 1: station ξ = 1.5 is outside [0, 1]"),
        "{err}"
    );
    let (code, _, err) = rotorstate(&[
        "modal-test",
        "--input",
        csv.to_str().unwrap(),
        "--exp-window",
        "soon",
    ]);
    assert_ne!(code, 0);
    assert!(
        err.contains("--exp-window = \"soon\" is not a duration"),
        "{err}"
    );
}

/// The same hits as UFF 58 time records (force: ordinate type 13; node = 1000 ξ; load case =
/// hit) give the same result as the CSV.
#[test]
fn modal_test_uff_input_matches_csv() {
    use rotorstate_io::uff::{Abscissa, AxisSpec, Ordinate, Uff58};
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("hits.csv");
    write_csv(&csv);
    let table = rotorstate_io::record::read_csv(&csv).unwrap();
    let records =
        rotorstate_io::impact::impact_from_record(&table, &csv.display().to_string()).unwrap();
    let mut sets = Vec::new();
    for (k, h) in records.hits.iter().enumerate() {
        for (data, kind) in [(&h.force, 13), (&h.response, 12)] {
            let mut axes: [AxisSpec; 4] = Default::default();
            axes[1].spec_data_type = kind;
            sets.push(Uff58 {
                id: Default::default(),
                func_type: 1,
                func_id: 0,
                version: 0,
                load_case: k as i32 + 1,
                response_entity: "blade".into(),
                response_node: 1000,
                response_dir: 3,
                reference_entity: "blade".into(),
                reference_node: (h.station * 1000.0).round() as i32,
                reference_dir: 3,
                ordinate_type: 4,
                abscissa: Abscissa::Even {
                    min: 0.0,
                    increment: 1.0 / records.sample_rate,
                },
                z_axis_value: 0.0,
                axes,
                data: Ordinate::Real(data.clone()),
            });
        }
    }
    let uff = dir.path().join("hits.uff");
    let mut bytes = Vec::new();
    rotorstate_io::uff::write_uff58(&mut bytes, &sets, true).unwrap();
    std::fs::write(&uff, bytes).unwrap();
    let run = |path: &std::path::Path| -> serde_json::Value {
        let (code, out, err) = rotorstate(&[
            "modal-test",
            "--input",
            path.to_str().unwrap(),
            "--exp-window",
            "4000ms",
            "--json",
        ]);
        assert_eq!(code, 0, "{err}");
        serde_json::from_str(&out).unwrap()
    };
    let (a, b) = (run(&csv), run(&uff));
    assert_eq!(b["hits_used"], 6);
    for r in 0..2 {
        let (fa, fb) = (
            a["modes"][r]["frequency_hz"].as_f64().unwrap(),
            b["modes"][r]["frequency_hz"].as_f64().unwrap(),
        );
        assert!(
            (fa - fb).abs() < 1e-9 && (fb - FREQ[r]).abs() / FREQ[r] < 0.005,
            "{fa} {fb}"
        );
    }
}

#[test]
fn modal_test_refuses_more_modes_than_resonances() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("hits.csv");
    write_csv(&csv);
    // It used to list 48 noise ripples as modes.
    let line = common::refused(
        &[
            "modal-test",
            "--input",
            csv.to_str().unwrap(),
            "--modes",
            "50",
        ],
        &[
            "resonance(s) in the averaged FRF magnitude",
            "modes = 50 asked for",
        ],
    );
    assert!(line.contains("local maxima"), "{line}");
}

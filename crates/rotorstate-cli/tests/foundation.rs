//! The foundation subcommands run as a user runs them: exit status, JSON keys, error lines.

mod common;

use common::{json, rotorstate, zip_eq};

#[test]
fn blade_json_has_the_documented_keys_and_thesis_ratios() {
    let v = json(&["blade", "--preset", "prdl", "--json"]);
    let modes = v["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 2);
    for key in ["index", "frequency_hz", "frequency_ratio", "southwell"] {
        assert!(modes[0].get(key).is_some(), "missing modes[].{key}");
    }
    // Thesis: 1.38 and 4.80 at 4.05 Hz; Lock number 8.3 for the 48 g blade.
    assert!((modes[0]["frequency_ratio"].as_f64().unwrap() - 1.38).abs() < 0.005);
    assert!((modes[1]["frequency_ratio"].as_f64().unwrap() - 4.80).abs() < 0.01);
    assert!((v["lock_number"].as_f64().unwrap() - 8.3).abs() < 0.05);
    let v = json(&["blade", "--preset", "prdl", "--omega", "8 Hz", "--json"]);
    assert!((v["modes"][0]["frequency_ratio"].as_f64().unwrap() - 1.28).abs() < 0.005);
}

#[test]
fn sensors_json_reports_the_nondimensional_matrix() {
    let v = json(&[
        "sensors",
        "--preset",
        "prdl",
        "--at",
        "0.3,0.6,0.9",
        "--modes",
        "1",
        "--json",
    ]);
    let m = v["sensitivity_matrix"].as_array().unwrap();
    assert_eq!(m.len(), 3);
    assert_eq!(m[0].as_array().unwrap().len(), 2);
    assert!(v["condition_number"].as_f64().unwrap() > 1.0);
    assert_eq!(
        v["characteristic_frequency_per_rev"]
            .as_array()
            .unwrap()
            .len(),
        3
    );
}

#[test]
fn overrides_change_the_result() {
    let v = json(&[
        "blade",
        "--preset",
        "prdl",
        "--set",
        "rotor.speed=\"8 Hz\"",
        "--json",
    ]);
    assert!((v["rotor_speed_hz"].as_f64().unwrap() - 8.0).abs() < 1e-12);
}

#[test]
fn bad_input_fails_with_one_clear_line() {
    let (code, out, err) = rotorstate(&["sensors", "--preset", "prdl", "--at", "0.1"]);
    assert_eq!(code, 1);
    assert!(out.is_empty());
    assert_eq!(
        err.trim(),
        "error: --at[1] = 0.1 is off the blade: a station must lie between the root at 0.2375 R (0.1448 m) and the tip at 1.0 R (0.6096 m)"
    );
    let (code, _, err) = rotorstate(&[
        "blade",
        "--preset",
        "prdl",
        "--set",
        "rotor.radius=\"3 Hz\"",
    ]);
    assert_eq!(code, 1);
    assert_eq!(
        err.trim(),
        "error: preset prdl: --set rotor.radius=\"3 Hz\": \"3 Hz\" is not a length: expected a number in m or a string such as \"0.6 m\", \"2 ft\", \"5.7 in\""
    );
    let (code, _, err) = rotorstate(&[
        "blade",
        "--preset",
        "prdl",
        "--set",
        "rotor.hinge_offset=\"3 ft\"",
    ]);
    assert_eq!(code, 1);
    assert_eq!(err.trim(), "error: preset prdl: rotor.hinge_offset = \"3 ft\" must be smaller than rotor.radius = \"2 ft\"");
    let (code, _, err) = rotorstate(&[
        "sensors", "--preset", "prdl", "--at", "0.5,0.5", "--modes", "1",
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("is singular (condition number inf)"), "{err}");
}

#[test]
fn presets_list_and_show() {
    let (code, out, _) = rotorstate(&["preset", "list"]);
    assert_eq!(code, 0);
    assert!(out.contains("bittanti-lovera") && out.contains("prdl"));
    let (code, out, _) = rotorstate(&["preset", "show", "prdl"]);
    assert_eq!(code, 0);
    assert!(out.contains("[rotor]") && out.contains("\"4.05 Hz\""));
}

#[test]
fn fit_shape_selects_the_order_of_the_data_and_campbell_writes_svg() {
    let dir = tempfile::tempdir().unwrap();
    // A quartic shape sampled at 15 points (exact data): the F-test keeps raising the order until
    // the residual vanishes at order 4, then stops.
    let csv = dir.path().join("shape.csv");
    let mut text = String::from("xi,eta\n");
    for i in 0..15 {
        let x = i as f64 / 14.0;
        text.push_str(&format!(
            "{x},{}\n",
            0.4 * x * x + 0.9 * x.powi(3) - 0.3 * x.powi(4)
        ));
    }
    std::fs::write(&csv, text).unwrap();
    let v = json(&["fit-shape", csv.to_str().unwrap(), "--json"]);
    assert_eq!(v["order"], 4);
    let c: Vec<f64> = v["coefficients"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_f64().unwrap())
        .collect();
    for (got, want) in zip_eq(&c, [0.4, 0.9, -0.3]) {
        assert!((got - want).abs() < 1e-9, "{c:?}");
    }
    let e: f64 = v["elastodyn_coefficients"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_f64().unwrap())
        .sum();
    assert!((e - 1.0).abs() < 1e-12);
    let svg = dir.path().join("campbell.svg");
    let (code, out, err) = rotorstate(&[
        "campbell",
        "--preset",
        "prdl",
        "--points",
        "20",
        "--svg",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("mode 2 crosses"), "{out}");
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.contains("rotor speed Ω (rpm)"));
    let (code, _, err) = rotorstate(&[
        "fit-shape",
        dir.path().join("missing.csv").to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(
        err.starts_with("error: cannot read ") && err.contains("missing.csv"),
        "{err}"
    );
}

/// The PRDL blade's mode 2 is a modal blade's Southwell curve `ω² = ω₀² + K Ω²` with
/// `ω₀ = 2π · 15.62 Hz`, `K = 8.13` (presets/prdl.toml), so it crosses 5/rev at
/// `Ω* = ω₀/√(25 − K)` (docs/model.md §1.3). With the operating speed set 8 % above `Ω*`, the
/// campbell run warns of that crossing (and of no other: mode 2 crosses 4/rev at +35 % and
/// 6/rev at −28 %, mode 1 far below) on stdout, in the JSON `warnings` and on the plot; with a
/// 5 % margin it does not. Tolerance: linear interpolation over the 400-point grid errs by at
/// most `h² K/(8 ω₀ (n − √K))` ≈ 5e-5 rad/s, 2e-4 % of the operating speed.
#[test]
fn campbell_warns_of_a_crossing_near_the_operating_speed() {
    let w0 = 2.0 * std::f64::consts::PI * 15.62;
    let exact = w0 / (25.0f64 - 8.13).sqrt();
    let op_rpm = exact / 0.92 * 30.0 / std::f64::consts::PI;
    let set = format!("rotor.speed=\"{op_rpm} rpm\"");
    let base = [
        "campbell", "--preset", "prdl", "--points", "400", "--set", &set,
    ];
    let v = json(&[&base[..], &["--json"]].concat());
    let warnings = v["warnings"].as_array().unwrap();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    let w = warnings[0].as_str().unwrap();
    let want = format!(
        "mode 2 crosses 5/rev at {:.0} rpm, 8.0 % below the operating speed {op_rpm:.0} rpm (inside the ±10 % margin)",
        exact * 30.0 / std::f64::consts::PI
    );
    assert_eq!(w, want);
    let near: Vec<&serde_json::Value> = (v["crossings"].as_array().unwrap().iter())
        .filter(|c| c["near_operating"] == true)
        .collect();
    assert_eq!(near.len(), 1);
    let offset = near[0]["offset_percent"].as_f64().unwrap();
    assert!((offset + 8.0).abs() < 1e-3, "{offset}");
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("c.svg");
    let (code, out, err) = rotorstate(&[&base[..], &["--svg", svg.to_str().unwrap()]].concat());
    assert_eq!(code, 0, "{err}");
    assert!(err.is_empty(), "{err}");
    assert!(out.contains(&format!("warning: {want}\n")), "{out}");
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("1 crossing within ±10 % of the operating speed"));
    assert!(text.contains("mode 2 × 5/rev"));
    let v = json(&[&base[..], &["--margin", "5", "--json"]].concat());
    assert_eq!(v["warnings"].as_array().map(Vec::len), Some(0), "{v}");
    let (code, _, err) = rotorstate(&[&base[..], &["--margin", "-1"]].concat());
    assert_eq!(code, 1);
    assert_eq!(
        err.trim_end(),
        "error: --margin = -1 must be a percentage of the operating speed, at least 0 and below 100"
    );
}

#[test]
fn blade_design_numbers_follow_momentum_theory_in_hover() {
    let v = json(&["blade", "--preset", "bittanti-lovera", "--json"]);
    let ct = v["thrust_coefficient"].as_f64().unwrap();
    let lambda = v["inflow_ratio"].as_f64().unwrap();
    // Hover momentum theory: λ = sqrt(C_T/2); ideal power C_P = C_T^{3/2}/√2 (docs/model.md §1.5).
    assert!(
        (lambda - (ct / 2.0).sqrt()).abs() < 1e-6 * lambda,
        "λ = {lambda}, C_T = {ct}"
    );
    let cp = v["hover_power_coefficient"].as_f64().unwrap();
    assert!((cp - ct.powf(1.5) / 2f64.sqrt()).abs() < 1e-12);
    // Blade-element estimate with uniform inflow, no root cut-out: C_T = (σa/2)(θ0/3 + θtw/4 − λ/2)
    // = 0.000684 for θ0 = 8°, θtw = −8°, σ = 0.1035; the 1.2 m cut-out takes a little off.
    let sigma = v["solidity"].as_f64().unwrap();
    let bemt =
        sigma * 5.73 / 2.0 * (8f64.to_radians() / 3.0 - 8f64.to_radians() / 4.0 - lambda / 2.0);
    assert!(
        (ct - bemt).abs() < 0.05 * bemt,
        "C_T = {ct}, blade-element estimate {bemt}"
    );
    // γ = ρ a c R⁴ / I_b by hand from the preset's numbers (docs/model.md §1.5, §9): uniform
    // m = 12 kg/m hinged at e = 0.3 m, I_b = m (R − e)³/3 = 1826.13 kg·m²; γ = 1.225 · 5.73 ·
    // 0.52 · 8⁴ / I_b = 8.1869.
    let ib = 12.0 * 7.7f64.powi(3) / 3.0;
    let gamma = 1.225 * 5.73 * 0.52 * 8f64.powi(4) / ib;
    let got = v["lock_number"].as_f64().unwrap();
    assert!(
        (got - gamma).abs() < 1e-9 * gamma,
        "γ = {got}, by hand {gamma}"
    );
}

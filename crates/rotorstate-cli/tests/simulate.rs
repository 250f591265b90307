//! `rotorstate simulate` end to end: run the binary on a small configuration and read the
//! output back.

use std::process::Command;

mod common;

use common::rotorstate;

use rotorstate_io::record::{read_record, sidecar_path};

const CONFIG: &str = r#"
[rotor]
blades = 3
radius = 5.0
hinge_offset = 0.0
chord = 0.47
lift_slope = 5.7
speed = 30.0
[air]
density = 1.2
[blade]
root = "hinged"
mass_per_length = 6.0
[[blade.shape]]
rigid = true
[sensors]
stations = [0.5, 0.9]
[flight]
collective = "8 deg"
inflow = 0.05
"#;

#[test]
fn simulate_writes_parquet_and_csv_that_read_back_with_their_configuration() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("rotor.toml");
    std::fs::write(&cfg, CONFIG).unwrap();
    for name in ["run.parquet", "run.csv"] {
        let out = dir.path().join(name);
        let o = Command::new(env!("CARGO_BIN_EXE_rotorstate"))
            .args(["simulate", "--config"])
            .arg(&cfg)
            .args([
                "--duration",
                "0.5s",
                "--rate",
                "400",
                "--snr",
                "30",
                "--seed",
                "9",
                "--out",
            ])
            .arg(&out)
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success(),
            "{stdout}{}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(stdout.contains("3 blades x 1 modes"), "{stdout}");
        assert!(
            stdout.contains(&format!("wrote {}", out.display())),
            "{stdout}"
        );
        let t = read_record(&out).unwrap();
        assert_eq!(t.rows(), 201);
        assert_eq!(
            &t.names().take(4).collect::<Vec<_>>()[..],
            ["time_s", "azimuth_rad", "b1_pitch_rad", "b1_q1"]
        );
        assert!(t.get("b3_acc2_mps2").is_some() && t.get("hub_my_nm").is_some());
        // Hover coning (γ/ν²)(θ0/8 − λ/6) from the periodic start, γ = 8.037, ν = 1.
        let beta0 = 8.037 * (8f64.to_radians() / 8.0 - 0.05 / 6.0);
        let q = t.column("b2_q1").unwrap();
        assert!((q[100] - beta0).abs() < 1e-3 * beta0, "coning {}", q[100]);
        // The configuration and seed travel with the data.
        assert_eq!(t.metadata["rotorstate.seed"], "9");
        assert!(t.metadata["rotorstate.config"].contains("snr_db = 30"));
        let cfg_back = rotorstate::scenario::Config::from_toml(&t.metadata["rotorstate.config"])
            .unwrap()
            .check()
            .unwrap();
        assert_eq!(cfg_back.simulation.samples(), 201);
        assert!(sidecar_path(&out).exists());
    }
    // A bad SNR fails with one clear line and writes nothing.
    let out = dir.path().join("bad.parquet");
    let o = Command::new(env!("CARGO_BIN_EXE_rotorstate"))
        .args(["simulate", "--config"])
        .arg(&cfg)
        .args(["--snr", "NaN", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("measurement.snr_db = NaN must be a finite number of dB"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn a_very_slow_rotor_is_refused_at_once_and_blade_answers_without_thrust() {
    let dir = std::env::temp_dir().join(format!("rotorstate-slow-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("slow.parquet");
    // Both spun in the steady-state solver (30 s at 0.001 rad/s, hours at 0.0001 rpm).
    for speed in ["rotor.speed=0.001", "rotor.speed=\"0.0001 rpm\""] {
        let (code, stdout, err) = rotorstate(&[
            "simulate",
            "--set",
            speed,
            "--duration",
            "1s",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 1, "{stdout} {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.contains("too slow for the steady periodic response")
                && err.contains("the lowest speed for this blade and step is"),
            "{err}"
        );
        assert!(!out.exists());
    }
    let (code, stdout, err) = rotorstate(&["blade", "--omega", "0.001"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains(
            "Flight condition: no thrust numbers (rotor speed Ω = 1e-3 rad/s is too slow"
        ),
        "{stdout}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// A multisine written in /rev runs at multiples of the rotor speed: with Schroeder's phases
/// (φ_m = −π m(m − 1)/M, so 0 and −π for two components) the collective is
/// `θ0 + A (cos Ωt − cos 3Ωt)` in closed form. The same entry with bare numbers is read as
/// rad/s, and `simulate` says so.
#[test]
fn a_multisine_in_per_rev_runs_at_multiples_of_the_rotor_speed_and_bare_numbers_are_noted() {
    let dir = tempfile::tempdir().unwrap();
    let run = |frequencies: &str| {
        let cfg = dir.path().join("rotor.toml");
        let pitch = format!(
            "[[pitch]]\nkind = \"multisine\"\namplitude = 0.01\nfrequencies = {frequencies}\n"
        );
        std::fs::write(&cfg, format!("{CONFIG}{pitch}")).unwrap();
        let out = dir.path().join("run.parquet");
        let o = Command::new(env!("CARGO_BIN_EXE_rotorstate"))
            .args(["simulate", "--config"])
            .arg(&cfg)
            .args(["--duration", "0.5s", "--rate", "400", "--out"])
            .arg(&out)
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&o.stdout).to_string();
        assert!(
            o.status.success(),
            "{stdout}{}",
            String::from_utf8_lossy(&o.stderr)
        );
        (read_record(&out).unwrap(), stdout)
    };
    let (t, stdout) = run("[\"1/rev\", \"3/rev\"]");
    assert!(!stdout.contains("note:"), "{stdout}");
    let (time, pitch) = (
        t.column("time_s").unwrap(),
        t.column("b1_pitch_rad").unwrap(),
    );
    let omega = 30.0;
    let theta0 = 8f64.to_radians();
    for (ti, p) in time.iter().zip(pitch) {
        let expected = theta0 + 0.01 * ((omega * ti).cos() - (3.0 * omega * ti).cos());
        assert!(
            (p - expected).abs() < 1e-12,
            "t = {ti}: {p} against {expected}"
        );
    }
    let (_, stdout) = run("[1, 2]");
    assert!(
        stdout.contains("note: pitch[1].frequencies: [1, 2] read as rad/s (bare numbers)"),
        "{stdout}"
    );
}

/// `blade` and `campbell` use the rotor model alone: a sensor off the blade or a bad sample
/// rate in the same file is not theirs to refuse (the modes are those of the unchanged preset),
/// while `simulate` still refuses it with the field named.
#[test]
fn blade_and_campbell_ignore_the_sections_of_a_run_that_simulate_refuses() {
    let bad = [
        "--set",
        "sensors.stations=[1.5]",
        "--set",
        "simulation.rate=-1",
    ];
    let (code, plain, err) = rotorstate(&["blade", "--preset", "bittanti-lovera", "--json"]);
    assert_eq!(code, 0, "{err}");
    let mut args = vec!["blade", "--preset", "bittanti-lovera", "--json"];
    args.extend(bad);
    let (code, with_bad, err) = rotorstate(&args);
    assert_eq!(code, 0, "{err}");
    assert_eq!(with_bad, plain);
    let mut args = vec!["campbell", "--preset", "bittanti-lovera", "--json"];
    args.extend(bad);
    let (code, _, err) = rotorstate(&args);
    assert_eq!(code, 0, "{err}");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.parquet");
    let mut args = vec![
        "simulate",
        "--preset",
        "bittanti-lovera",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(bad);
    let (code, _, err) = rotorstate(&args);
    assert_eq!(code, 1);
    assert!(
        err.contains("sensors.stations[1]") || err.contains("simulation.rate"),
        "{err}"
    );
}

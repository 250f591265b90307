//! The lab chain end to end (issue #12): a simulated run written as the lab would have recorded
//! it — tagged words of the buffer card, and a PCM bit stream — by `daq::recording`, then
//! `daq channels rec --map rig.toml --out run.parquet` → `estimate --input run.parquet --config
//! rig.toml` → `identify` on the estimate, as a user runs them. The references are the
//! simulation's own truth columns and the frequency-domain prediction of the filter's error
//! from them (docs/model.md §3.2), never the pipeline's output.

mod common;
#[path = "common/prediction.rs"]
mod prediction;

use std::path::{Path, PathBuf};

use common::{json, rotorstate};
use rotorstate::daq::{BufferCard, ChannelMap, FrameFormat, VOLTS_PER_CODE};
use rotorstate::record::Record;

const RATE: &str = "500";
/// Rotor speed of the bittanti-lovera preset, rad/s.
const OMEGA: f64 = 27.0;

/// The rotor configuration: the bittanti-lovera preset in hover with a 1..4/rev multisine on the
/// collective (the paper's §VII identification input), 0.5° per component.
fn configuration() -> String {
    let (code, preset, err) = rotorstate(&["preset", "show", "bittanti-lovera"]);
    assert_eq!(code, 0, "{err}");
    let w: Vec<String> = (1..=4)
        .map(|n| format!("{:.1}", OMEGA * n as f64))
        .collect();
    format!(
        "{preset}\n[[pitch]]\nkind = \"multisine\"\ntarget = \"collective\"\namplitude = \"0.5 deg\"\nfrequencies = [{}]\n",
        w.join(", ")
    )
}

/// The channel map of the rig: 1/rev (2), ramp (3), blade 1's pitch (7, 0.01 rad/V about the
/// 8° collective) and the 10 % R accelerometer of each of the five blades (10..14), its
/// amplifier set as a lab engineer would: 0 V at the record's mean, full scale (4.9 V) at 1.25
/// times its largest excursion. Returns the map's TOML and the accelerometers' gain, (m/s²)/V.
fn channel_map(sim: &Record) -> (String, f64) {
    let mut peak: f64 = 0.0;
    let mut mean = 0.0;
    for k in 1..=5 {
        let a = sim.column(&format!("b{k}_acc1_mps2")).unwrap();
        let m = a.iter().sum::<f64>() / a.len() as f64;
        peak = a.iter().fold(peak, |p, x| p.max((x - m).abs()));
        mean += m / 5.0;
    }
    let gain = 1.25 * peak / 4.9;
    let mut text = String::from(
        "[[channel]]\nid = 2\nname = \"one_per_rev\"\nrole = \"one-per-rev\"\n\n\
         [[channel]]\nid = 3\nname = \"ramp\"\nrole = \"ramp\"\n\n\
         [[channel]]\nid = 7\nname = \"pitch_1\"\nrole = \"blade-pitch\"\nunit = \"rad\"\n\
         gain = 0.01\noffset = 0.14\nblade = 1\n",
    );
    for k in 1..=5 {
        text.push_str(&format!(
            "\n[[channel]]\nid = {}\nname = \"acc_{k}\"\nrole = \"blade-acceleration\"\nunit = \"m/s^2\"\n\
             gain = {gain:?}\noffset = {mean:?}\nblade = {k}\nsensor = 1\n",
            9 + k
        ));
    }
    (text, gain)
}

/// The simulation (6 s at 500 Hz) and the rig file (configuration + channel map).
struct Rig {
    dir: tempfile::TempDir,
    sim: Record,
    rig: PathBuf,
    map: ChannelMap,
    gain: f64,
}

fn rig() -> Rig {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("rotor.toml");
    std::fs::write(&config, configuration()).unwrap();
    let sim_path = dir.path().join("sim.parquet");
    let (code, _, err) = rotorstate(&[
        "simulate",
        "--config",
        config.to_str().unwrap(),
        "--duration",
        "6s",
        "--rate",
        RATE,
        "--out",
        sim_path.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let sim = rotorstate_io::record::read_record(&sim_path).unwrap();
    let (map_text, gain) = channel_map(&sim);
    let rig = dir.path().join("rig.toml");
    std::fs::write(&rig, format!("{}\n{map_text}", configuration())).unwrap();
    let map = ChannelMap::from_toml(&map_text).unwrap();
    Rig {
        dir,
        sim,
        rig,
        map,
        gain,
    }
}

/// Run `daq channels` on `recording` (extra arguments `more`), then `estimate` on its output;
/// returns the channels summary and the estimate.
fn channels_then_estimate(r: &Rig, recording: &Path, more: &[&str]) -> (serde_json::Value, Record) {
    let mut args = vec!["channels", "--rate", RATE];
    args.extend_from_slice(more);
    daq_then_estimate(r, recording, &args)
}

/// Run `daq ACTION` (`action[0]`, with the rest of `action` as its options) on `recording`
/// with the rig's map, then `estimate` on its output; returns the daq summary and the estimate.
fn daq_then_estimate(r: &Rig, recording: &Path, action: &[&str]) -> (serde_json::Value, Record) {
    let run = r.dir.path().join("run.parquet");
    let rec = recording.to_str().unwrap();
    let map = r.rig.to_str().unwrap();
    let out = run.to_str().unwrap();
    let mut args = vec!["daq", action[0], rec, "--map", map, "--out", out];
    args.extend_from_slice(&action[1..]);
    args.push("--json");
    let summary = json(&args);
    let est = r.dir.path().join("est.parquet");
    let (code, stdout, err) = rotorstate(&[
        "estimate",
        "--method",
        "inverse",
        "--modes",
        "1",
        "--input",
        out,
        "--config",
        map,
        "--out",
        est.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("no true states"), "{stdout}");
    (summary, rotorstate_io::record::read_record(&est).unwrap())
}

/// The simulation's azimuth (written wrapped to [0, 2π)) unwrapped, rad.
fn unwrapped_azimuth(sim: &Record) -> Vec<f64> {
    rotorstate::spectral::unwrap_azimuth(sim.column("azimuth_rad").unwrap())
}

/// Every blade's estimated flap against the simulation's truth over the whole revolutions of
/// the second half: the rms error equals the predicted steady-state error to within 1 % (the
/// filter's leftover start-up transient and the fit of non-whole revolutions, as in
/// `estimators.rs`) plus what the 10-bit quantisation of the accelerations can add — at most
/// half a code through the gain, ½·(10/1024 V)·gain, through the filter's ℓ1 norm.
fn check_estimate(r: &Rig, est: &Record) {
    let (predicted, l1) = prediction::predicted_error(&r.sim, 0.1, 8);
    let quantisation = l1 * 0.5 * VOLTS_PER_CODE * r.gain;
    let rows = est.rows();
    let psi = &r.sim.column("azimuth_rad").unwrap()[..rows];
    let window = rotorstate::spectral::steady_revolutions(&unwrapped_azimuth(&r.sim)[..rows]);
    eprintln!(
        "predicted {predicted:.4e}, quantisation bound {quantisation:.4e}, window {window:?}"
    );
    for k in 1..=5 {
        let truth = &r.sim.column(&format!("b{k}_q1")).unwrap()[window.clone()];
        let got = &est.column(&format!("b{k}_q1_est")).unwrap()[window.clone()];
        let rms = (truth
            .iter()
            .zip(got)
            .map(|(t, g)| (t - g).powi(2))
            .sum::<f64>()
            / truth.len() as f64)
            .sqrt();
        eprintln!("blade {k}: rms error {rms:.4e}");
        assert!(
            (rms - predicted).abs() <= 0.01 * predicted + quantisation,
            "blade {k}: rms error {rms:.4e} vs predicted {predicted:.4e} ± 1 % + {quantisation:.2e}"
        );
    }
    // The 1/rev pulse's azimuth is the truth's up to whole turns (pulse 0 is the first passage
    // of the reference blade through a multiple of 2π; the simulation's azimuth is wrapped to
    // [0, 2π)), to the pulse timing: half a code over the 199-code rise of a sample.
    let tau = std::f64::consts::TAU;
    for (a, t) in est.column("azimuth_rad").unwrap().iter().zip(psi) {
        let d = (a - t).rem_euclid(tau);
        assert!(d.min(tau - d) < 1e-3, "{a} vs {t}");
    }
}

/// `identify arx --detrend` on the chain's estimate finds the transfer function from blade 1's
/// pitch to the estimated flap that the simulation's truth predicts for it. Reference: at the
/// multisine's lines 1..4/rev, `P(n) = F_d D_1j G_j(n)` from the truth's empirical transfer
/// functions through the sensor and the designed filter (`predicted_line_response`) — not the
/// truth's flap response `G_1(n)` itself, from which the estimate differs by 28 % at 1/rev to
/// 150 % at 4/rev through the filter's approximation error and mode 2's spillover; the test
/// asserts that difference too, so that matching `P` is no accident of `P ≈ G_1`.
///
/// Three tolerances, one per link:
/// - the estimate file's own line response (DFT ratio over the same window) is `P` to 1 %, the
///   rms check of `check_estimate` seen line by line;
/// - ARX(4,4,1) on the noise-free truth reproduces `G_1` to 1 % (0.1 % seen): with the means
///   removed the fit is exact when the model holds the dynamics;
/// - ARX(4,4,1) on the chain's estimate reproduces the estimate's own line response to 5 %: a
///   fourth-order model (the flap's pair and the spilled-over second mode's) of a response
///   that also carries the filter's own poles and its start-up transient, from 10-bit data.
///   Seen: 2.1–4.6 %; the same fit to an estimate from unquantised accelerations is within
///   2.3 %, and higher orders do not close the gap at 4/rev (ARX(10,10,1): 1.5 %).
///
/// Every sample of the estimate is used.
fn check_identify(r: &Rig, est: &Record) {
    use num_complex::Complex64;
    let est_path = r.dir.path().join("est.parquet");
    let sim_path = r.dir.path().join("sim.parquet");
    let fit = |input: &Path, y: &str| -> serde_json::Value {
        json(&[
            "identify",
            "arx",
            "--input",
            input.to_str().unwrap(),
            "--y",
            y,
            "--u",
            "b1_pitch_rad",
            "--orders",
            "4,4,1",
            "--detrend",
            "--json",
        ])
    };
    // H(e^{jωT}) = Σ b_i z^{−(nk+i)} / Σ a_i z^{−i} of the fitted model at ω = nΩ.
    let response = |model: &serde_json::Value, n: usize| -> Complex64 {
        let coefficients = |v: &serde_json::Value| -> Vec<f64> {
            v.as_array()
                .unwrap()
                .iter()
                .map(|c| c.as_f64().unwrap())
                .collect()
        };
        let a = coefficients(&model["a"]);
        let b = coefficients(&model["b"][0]);
        let nk = model["nk"][0].as_u64().unwrap() as i32;
        let ts = model["sample_time_s"].as_f64().unwrap();
        let z_inv = Complex64::from_polar(1.0, -(n as f64) * OMEGA * ts);
        let num: Complex64 = (b.iter().enumerate())
            .map(|(i, c)| c * z_inv.powi(nk + i as i32))
            .sum();
        let den: Complex64 = (a.iter().enumerate())
            .map(|(i, c)| c * z_inv.powi(i as i32))
            .sum();
        num / den
    };
    let chain = fit(&est_path, "b1_q1_est");
    let truth = fit(&sim_path, "b1_q1");
    assert!(
        chain["samples"].as_u64().unwrap() + 4 >= est.rows() as u64,
        "{chain}"
    );
    let rows = est.rows();
    let window = rotorstate::spectral::steady_revolutions(&unwrapped_azimuth(&r.sim)[..rows]);
    let lines = [1, 2, 3, 4];
    let (predicted, flap) =
        prediction::predicted_line_response(&r.sim, 0.1, &lines, window.clone());
    let psi = r.sim.column("azimuth_rad").unwrap();
    let (q_est, pitch) = (
        est.column("b1_q1_est").unwrap(),
        est.column("b1_pitch_rad").unwrap(),
    );
    for (i, &n) in lines.iter().enumerate() {
        let (p, g) = (predicted[i], flap[i]);
        let own = prediction::line(q_est, psi, n, window.clone())
            / prediction::line(pitch, psi, n, window.clone());
        let (h_chain, h_truth) = (response(&chain, n), response(&truth, n));
        let off = |h: Complex64, reference: Complex64| (h - reference).norm() / reference.norm();
        eprintln!(
            "{n}/rev: predicted {:.4e}∠{:.1}°; estimate off it {:.2} %; chain ARX {:.4e}∠{:.1}° off \
             the estimate {:.2} %; truth ARX off G_1 {:.2} %; G_1 off the prediction {:.0} %",
            p.norm(),
            p.arg().to_degrees(),
            100.0 * off(own, p),
            h_chain.norm(),
            h_chain.arg().to_degrees(),
            100.0 * off(h_chain, own),
            100.0 * off(h_truth, g),
            100.0 * off(g, p)
        );
        assert!(
            off(own, p) < 0.01,
            "{n}/rev: estimate {own} vs predicted {p}"
        );
        assert!(
            off(h_truth, g) < 0.01,
            "{n}/rev: ARX of the truth {h_truth} vs {g}"
        );
        assert!(
            off(h_chain, own) < 0.05,
            "{n}/rev: chain ARX {h_chain} vs {own}"
        );
        if n > 1 {
            assert!(
                off(g, p) > 0.2,
                "{n}/rev: the prediction {p} is the flap's own {g}"
            );
        }
    }
}

#[test]
fn a_tagged_word_recording_of_a_simulation_reaches_estimate_and_identify() {
    let r = rig();
    let card = BufferCard {
        mask: r.map.mask(),
        divide: 1,
        first_channel: 1,
    };
    let (words, synthesis) = rotorstate::daq::tagged_recording(&r.sim, &r.map, &card, 44).unwrap();
    assert!(synthesis.clipped.iter().all(|&c| c == 0), "{synthesis:?}");
    let rec = r.dir.path().join("rec.tag");
    std::fs::write(&rec, rotorstate::daq::words_to_le_bytes(&words)).unwrap();
    let (summary, est) = channels_then_estimate(&r, &rec, &[]);
    assert_eq!(summary["scans"], r.sim.rows(), "{summary}");
    assert_eq!(summary["incomplete_scans"], 0);
    assert_eq!(summary["ramp_jumps"], 0);
    let speed = summary["rotor_speed_hz"].as_f64().unwrap();
    assert!(
        (speed * std::f64::consts::TAU - OMEGA).abs() < 1e-5 * OMEGA,
        "{speed}"
    );
    assert_eq!(est.rows(), r.sim.rows());
    check_estimate(&r, &est);
    check_identify(&r, &est);
}

#[test]
fn a_pcm_recording_of_a_simulation_reaches_estimate_and_identify() {
    let r = rig();
    let (bytes, synthesis) =
        rotorstate::daq::pcm_recording(&r.sim, &r.map, &FrameFormat::prdl()).unwrap();
    assert!(synthesis.clipped.iter().all(|&c| c == 0), "{synthesis:?}");
    let rec = r.dir.path().join("rec.pcm");
    std::fs::write(&rec, bytes).unwrap();
    let (summary, est) = channels_then_estimate(&r, &rec, &["--format", "prdl"]);
    // The last frame has no sync after it to confirm it (docs/model.md §8.1).
    assert_eq!(summary["frames"], r.sim.rows() - 1, "{summary}");
    assert_eq!(summary["lost_frames"], 1);
    assert_eq!(summary["ramp_jumps"], 0);
    assert_eq!(est.rows(), r.sim.rows() - 1);
    check_estimate(&r, &est);
    check_identify(&r, &est);
}

/// `daq decode --map rig.toml` on the PCM recording: the decoder's own command, through the
/// same channels pipeline, gives `estimate` its columns without renaming (`azimuth_rad`,
/// `b{k}_acc{i}_mps2`, `b1_pitch_rad`), and the estimate matches the simulation's truth as in
/// the `daq channels` chain.
#[test]
fn a_pcm_recording_decoded_with_the_rig_map_reaches_estimate() {
    let r = rig();
    let (bytes, synthesis) =
        rotorstate::daq::pcm_recording(&r.sim, &r.map, &FrameFormat::prdl()).unwrap();
    assert!(synthesis.clipped.iter().all(|&c| c == 0), "{synthesis:?}");
    let rec = r.dir.path().join("rec.pcm");
    std::fs::write(&rec, bytes).unwrap();
    let (summary, est) = daq_then_estimate(&r, &rec, &["decode", "--frame-rate", RATE]);
    // The last frame has no sync after it to confirm it (docs/model.md §8.1).
    assert_eq!(summary["frames"], r.sim.rows() - 1, "{summary}");
    assert_eq!(summary["lost_frames"], 1);
    assert_eq!(summary["channels"]["ramp_jumps"], 0);
    assert_eq!(est.rows(), r.sim.rows() - 1);
    check_estimate(&r, &est);
}

//! `rotorstate estimate`: modal positions and velocities from blade accelerations in a recorded or
//! simulated file (MODEL.md §3).

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use rotorstate::config::Config;
use rotorstate::estimate::{
    estimate_batch, fit_harmonics, AlphaSpec, Arrangement, ErrorMetric, Estimator,
    HarmonicEstimatorSpec, InverseFilterSpec, KinematicObserverSpec, ObserverGains,
};
use rotorstate_io::config::{load, Source};
use rotorstate_io::timeseries::{read_time_series, TimeSeriesWriter};
use serde_json::json;

use super::data::sample_time;
use crate::common::print_json;

/// Arguments of `rotorstate estimate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// inverse (one sensor per mode), kinematic (two per mode) or harmonic (periodic steady state).
    #[arg(long)]
    method: String,
    /// Input: a file from `rotorstate simulate` (Parquet or CSV) or a recording with columns
    /// `time_s`, `azimuth_rad` and `b{k}_acc{i}_mps2`.
    #[arg(long)]
    input: PathBuf,
    /// Output file (.parquet or .csv) with `b{k}_q{j}_est`, `b{k}_qd{j}_est`.
    #[arg(long)]
    out: PathBuf,
    /// The nominal configuration the estimator is designed on (default: the one embedded in
    /// the input file).
    #[arg(long, conflicts_with = "config")]
    preset: Option<String>,
    /// A TOML configuration file for the nominal blade and sensor stations.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Override a configuration key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Modes K to estimate.
    #[arg(long, default_value_t = 1)]
    modes: usize,
    /// Which of the file's sensors to use, numbered from 1 (default: the first K, or 2K for the
    /// kinematic observer).
    #[arg(long, value_delimiter = ',')]
    use_sensors: Vec<usize>,
    /// Approximation-error bound of the inverse filter's design rule.
    #[arg(long, default_value_t = 0.05)]
    error_bound: f64,
    /// Harmonics 1..H (filter design, harmonic estimator, error report).
    #[arg(long, default_value_t = 8)]
    harmonics: usize,
    /// Take the azimuth from this 1/rev pulse channel (rising edges at ψ = 0 of the reference
    /// blade, interpolated between pulses, extrapolated at the first and last revolution's speed)
    /// instead of the `azimuth_rad` column.
    #[arg(long)]
    pulses: Option<String>,
    /// Threshold of the pulse channel (default: halfway between its minimum and maximum).
    #[arg(long)]
    pulse_threshold: Option<f64>,
    /// Print the error report as JSON.
    #[arg(long)]
    json: bool,
}

/// Run the subcommand.
pub fn run(a: Args) -> Result<()> {
    let data = read_time_series(&a.input)?;
    let config: Config = match (&a.preset, &a.config) {
        (Some(p), _) => load(Source::Preset(p), &a.overrides)?,
        (None, Some(c)) => load(Source::File(c), &a.overrides)?,
        (None, None) => {
            let text = data.metadata.get("rotorstate.config").with_context(|| {
                format!(
                    "{} carries no configuration; give --preset or --config for the nominal blade",
                    a.input.display()
                )
            })?;
            Config::from_toml_with_overrides(text, &a.overrides)
                .context("the configuration embedded in the input")?
        }
    };
    let setup = config.check().context("nominal configuration")?;
    let table = rotorstate_io::table::Table {
        source: a.input.display().to_string(),
        names: data.columns.clone(),
        columns: data.data.clone(),
    };
    let ts = sample_time(&table)?;
    let fs = 1.0 / ts;
    let k = a.modes;
    let omega = setup.rotor.speed();
    let modes = setup
        .blade
        .modes_at(omega)
        .context("computing the nominal blade modes")?;
    if k == 0 || k > modes.count() {
        bail!(
            "--modes = {k} must be between 1 and the {} modes of the nominal blade",
            modes.count()
        );
    }
    let needed = if a.method == "kinematic" { 2 * k } else { k };
    let sensors: Vec<usize> = if a.use_sensors.is_empty() {
        if needed > setup.sensors.len() {
            bail!(
                "--modes = {k} needs {needed} sensors for the {} estimator ({}), but the configuration has {}",
                a.method,
                if a.method == "kinematic" { "two per mode" } else { "one per mode" },
                setup.sensors.len()
            );
        }
        (1..=needed).collect()
    } else {
        a.use_sensors.clone()
    };
    if let Some(&bad) = sensors.iter().find(|&&i| i == 0 || i > setup.sensors.len()) {
        bail!(
            "--use-sensors {bad}: the configuration has sensors 1..{}",
            setup.sensors.len()
        );
    }
    let stations: Vec<f64> = sensors.iter().map(|&i| setup.sensors[i - 1]).collect();
    let mut estimator: Box<dyn Estimator> = match a.method.as_str() {
        "inverse" => Box::new(
            InverseFilterSpec::new(
                k,
                stations.clone(),
                AlphaSpec::ErrorBound {
                    bound: a.error_bound,
                    metric: ErrorMetric::Magnitude,
                },
                a.harmonics,
                fs,
            )
            .design(&modes)
            .context("designing the inverse-model filter")?,
        ),
        "kinematic" => Box::new(
            KinematicObserverSpec::new(
                k,
                stations.clone(),
                ObserverGains::thesis(),
                a.harmonics,
                fs,
            )
            .design(&modes)
            .context("designing the kinematic observer")?,
        ),
        "harmonic" => Box::new(
            HarmonicEstimatorSpec::new(k, stations.clone(), Arrangement::Inverse, a.harmonics, fs)
                .design(&modes)
                .context("designing the harmonic estimator")?,
        ),
        m => bail!("--method = {m}: expected inverse, kinematic or harmonic"),
    };
    let col = |name: &str| table.column(name);
    let azimuth_owned: Vec<f64> = match &a.pulses {
        Some(c) => azimuth_from_pulses(col(c)?, fs, a.pulse_threshold)?,
        None => col("azimuth_rad")?.to_vec(),
    };
    let azimuth = azimuth_owned.as_slice();
    rotorstate::numerics::check_revolutions(azimuth, "estimating modal states")
        .with_context(|| a.input.display().to_string())?;
    let time = col("time_s")?;
    let blades = setup.rotor.blades();
    let mut out_columns = vec!["time_s".to_string(), "azimuth_rad".to_string()];
    let mut out_data: Vec<Vec<f64>> = vec![time.to_vec(), azimuth.to_vec()];
    let mut report = Vec::new();
    // Errors are evaluated over the whole revolutions of the second half of the record (after the
    // estimator's transient), the window `spillover --amplitudes-from` reads its harmonics from.
    let n = time.len();
    let window = super::data::second_half_revolutions(azimuth);
    let start = window.start;
    for b in 1..=blades {
        let channels: Vec<&[f64]> = sensors
            .iter()
            .map(|i| col(&format!("b{b}_acc{i}_mps2")))
            .collect::<Result<_, _>>()?;
        let offset = 2.0 * std::f64::consts::PI * (b - 1) as f64 / blades as f64;
        let psi: Vec<f64> = azimuth.iter().map(|p| p + offset).collect();
        estimator.reset();
        let est = estimate_batch(estimator.as_mut(), &channels, &psi);
        for j in 0..k {
            out_columns.push(format!("b{b}_q{}_est", j + 1));
            out_data.push(est.position[j].clone());
            out_columns.push(format!("b{b}_qd{}_est", j + 1));
            out_data.push(est.velocity[j].clone());
            if let (Some(truth), Some(truth_d)) = (
                data.column(&format!("b{b}_q{}", j + 1)),
                data.column(&format!("b{b}_qd{}", j + 1)),
            ) {
                let rms = |e: &[f64], t: &[f64]| {
                    (e[start..]
                        .iter()
                        .zip(&t[start..])
                        .map(|(x, y)| (x - y).powi(2))
                        .sum::<f64>()
                        / (n - start) as f64)
                        .sqrt()
                };
                let h_est = fit_harmonics(&est.position[j][start..], &psi[start..], 4);
                let h_true = fit_harmonics(&truth[start..], &psi[start..], 4);
                report.push(json!({
                    "blade": b,
                    "mode": j + 1,
                    "rms_error": rms(&est.position[j], truth),
                    "rms_velocity_error": rms(&est.velocity[j], truth_d),
                    "rms_truth": rms(&vec![0.0; n], truth),
                    "harmonic_errors": (1..=4).map(|h| {
                        let e = h_est[h] - h_true[h];
                        json!({"harmonic": h, "re": e.re, "im": e.im, "abs": e.norm(), "truth_abs": h_true[h].norm()})
                    }).collect::<Vec<_>>(),
                }));
            }
        }
        let d = estimator.diagnostics();
        if b == 1 && (d.flagged_samples > 0 || d.resets > 0) {
            eprintln!(
                "note: blade 1: {} samples flagged, {} resets (bad-sample policy)",
                d.flagged_samples, d.resets
            );
        }
    }
    let mut meta = BTreeMap::new();
    meta.insert("rotorstate.estimate.method".to_string(), a.method.clone());
    meta.insert(
        "rotorstate.estimate.stations_radius_fraction".to_string(),
        format!(
            "{:?}",
            stations
                .iter()
                .map(|x| x / setup.rotor.radius())
                .collect::<Vec<_>>()
        ),
    );
    meta.insert(
        "rotorstate.estimate.input".to_string(),
        a.input.display().to_string(),
    );
    let mut writer = TimeSeriesWriter::create(&a.out, &out_columns, meta)?;
    let mut row = vec![0.0; out_columns.len()];
    for i in 0..n {
        for (c, v) in out_data.iter().enumerate() {
            row[c] = v[i];
        }
        writer.write(&row)?;
    }
    writer.finish()?;
    if a.json {
        return print_json(
            &json!({ "method": a.method, "modes": k, "stations_radius_fraction": stations.iter().map(|x| x / setup.rotor.radius()).collect::<Vec<_>>(), "errors": report, "out": a.out }),
        );
    }
    let st: Vec<String> = stations
        .iter()
        .map(|x| format!("{:.3}", x / setup.rotor.radius()))
        .collect();
    println!(
        "{} estimator, K = {k}, sensors at [{}] R, {} blades, {} samples at {} Hz",
        a.method,
        st.join(", "),
        blades,
        n,
        fs
    );
    if report.is_empty() {
        println!("(the input holds no true states, so no errors are reported)");
    } else {
        println!("Errors against the true states over the second half of the record:");
        println!(
            "{:>5} {:>5} {:>13} {:>13} {:>11} {:>11} {:>11} {:>11}",
            "blade",
            "mode",
            "RMS error",
            "RMS truth",
            "|e| 1/rev",
            "|e| 2/rev",
            "|e| 3/rev",
            "|e| 4/rev"
        );
        for r in &report {
            let h: Vec<f64> = r["harmonic_errors"]
                .as_array()
                .map(|v| {
                    v.iter()
                        .map(|e| e["abs"].as_f64().unwrap_or(f64::NAN))
                        .collect()
                })
                .unwrap_or_default();
            println!(
                "{:>5} {:>5} {:>13.4e} {:>13.4e} {:>11.3e} {:>11.3e} {:>11.3e} {:>11.3e}",
                r["blade"],
                r["mode"],
                r["rms_error"].as_f64().unwrap_or(f64::NAN),
                r["rms_truth"].as_f64().unwrap_or(f64::NAN),
                h[0],
                h[1],
                h[2],
                h[3]
            );
        }
    }
    println!("wrote {}", a.out.display());
    Ok(())
}

/// Azimuth (rad) at every sample from a 1/rev pulse channel (MODEL.md §7): rising crossings of
/// `threshold` are ψ = 0 (mod 2π); between pulses the azimuth is linear in time, before the first
/// and after the last it continues at the speed of the nearest revolution.
fn azimuth_from_pulses(signal: &[f64], fs: f64, threshold: Option<f64>) -> Result<Vec<f64>> {
    use rotorstate::spectral::{pulse_times, AzimuthTrack};
    let (lo, hi) = signal
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    let threshold = threshold.unwrap_or(0.5 * (lo + hi));
    let times = pulse_times(signal, fs, threshold).context("finding the 1/rev pulses")?;
    let track = AzimuthTrack::from_pulses(times, 0.0).context("azimuth from the 1/rev pulses")?;
    let t = track.pulse_times();
    let speed = track.rotor_speed();
    let (t0, t1) = (t[0], t[t.len() - 1]);
    let psi1 = track.azimuth(t1).unwrap_or(0.0);
    Ok((0..signal.len())
        .map(|k| {
            let time = k as f64 / fs;
            match track.azimuth(time) {
                Some(p) => p,
                None if time < t0 => (time - t0) * speed[0],
                None => psi1 + (time - t1) * speed[speed.len() - 1],
            }
        })
        .collect())
}

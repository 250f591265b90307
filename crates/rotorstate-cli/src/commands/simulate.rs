//! `rotorstate simulate`: run the rotor simulator (docs/model.md §5) and write the time series.

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use rotorstate::sim::Simulation;
use rotorstate_io::pitch::read_pitch_csv;
use rotorstate_io::record::{sidecar_path, RecordWriter, Schema};

use crate::common::ConfigArgs;

/// Output samples above which a progress bar is shown (when stderr is a terminal).
const PROGRESS_SAMPLES: usize = 200_000;

/// Arguments of `rotorstate simulate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    config: ConfigArgs,
    /// Run length, e.g. 20s, "500 ms" (sets simulation.duration).
    #[arg(long)]
    duration: Option<String>,
    /// Output samples per second, Hz (sets simulation.rate).
    #[arg(long)]
    rate: Option<f64>,
    /// Signal-to-noise ratio of the accelerometers, dB (sets measurement.snr_db).
    #[arg(long)]
    snr: Option<f64>,
    /// Seed of noise and PRBS inputs (sets simulation.seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Output file: .parquet or .csv (a sidecar <file>.json is written beside it).
    #[arg(long)]
    out: PathBuf,
}

fn toml_number(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        }
    } else {
        format!("{v:?}")
    }
}

/// Run the subcommand.
pub fn run(args: Args) -> Result<()> {
    crate::common::guard_outputs(&[args.config.file()], &[Some(&args.out)])?;
    let mut cfg = args.config.clone();
    if let Some(d) = &args.duration {
        cfg.overrides
            .push(format!("simulation.duration=\"{}\"", d.trim_matches('"')));
    }
    if let Some(r) = args.rate {
        cfg.overrides
            .push(format!("simulation.rate={}", toml_number(r)));
    }
    if let Some(s) = args.snr {
        cfg.overrides
            .push(format!("measurement.snr_db={}", toml_number(s)));
    }
    if let Some(s) = args.seed {
        cfg.overrides.push(format!("simulation.seed={s}"));
    }
    let default = "bittanti-lovera";
    let (source, merged) = cfg.merged_text(default)?;
    let setup = cfg.setup(default)?;
    // A rotor too slow for the periodic solution: blame the key that sets the speed.
    let mut sim = Simulation::new(&setup)
        .map_err(|e| match e {
            rotorstate::sim::SimError::TooSlow { .. } => anyhow::Error::new(e).context(format!(
                "rotor.speed = {} rad/s",
                rotorstate::config::units::format_number(setup.rotor.speed())
            )),
            e => anyhow::Error::new(e),
        })
        .with_context(|| source.clone())?;
    let base = cfg
        .config
        .as_ref()
        .and_then(|p| p.parent().map(|d| d.to_path_buf()))
        .unwrap_or_default();
    for (i, path) in sim.pitch_files() {
        let p = base.join(&path);
        let series = read_pitch_csv(&p)?;
        sim.attach_pitch_series(i, series)?;
    }
    let columns = sim.columns();
    let mut meta = BTreeMap::new();
    meta.insert(
        "rotorstate.version".to_string(),
        env!("CARGO_PKG_VERSION").to_string(),
    );
    meta.insert("rotorstate.source".to_string(), source.clone());
    meta.insert("rotorstate.config".to_string(), merged);
    meta.insert(
        "rotorstate.seed".to_string(),
        setup.simulation.seed.to_string(),
    );
    meta.insert(
        "rotorstate.units".to_string(),
        "SI; q in rad for a rigid flap, tip deflection over R for computed elastic modes, the shape's own scale for user shapes; qd 1/s, qdd 1/s^2".to_string(),
    );
    let mut writer = RecordWriter::create(&args.out, &Schema::new(columns), meta)?;
    let samples = setup.simulation.samples();
    let bar = if samples >= PROGRESS_SAMPLES && std::io::stderr().is_terminal() {
        let b = ProgressBar::new(1000);
        b.set_style(
            ProgressStyle::with_template("{spinner} simulating [{bar:40}] {percent}% eta {eta}")
                .expect("static template")
                .progress_chars("=> "),
        );
        b
    } else {
        ProgressBar::hidden()
    };
    let started = Instant::now();
    let summary = sim
        .run(&mut writer, &mut |f| bar.set_position((f * 1000.0) as u64))
        .with_context(|| format!("simulating {source}"))?;
    let wall = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let mut extra = BTreeMap::new();
    extra.insert(
        "rotorstate.summary".to_string(),
        serde_json::to_string(&summary)?,
    );
    writer.finish_with(extra)?;

    let deg = |r: f64| r.to_degrees();
    println!("simulated {source}");
    println!(
        "  {} blades x {} modes, {} sensors per blade; {:.3} s at {} Hz ({} rows), record {} Hz, {} x {:?} step{} of {:.3} ms",
        summary.blades,
        summary.modes,
        summary.sensors,
        summary.duration_s,
        summary.rate_hz,
        summary.samples,
        summary.record_rate_hz,
        summary.substeps,
        summary.integrator,
        if summary.substeps == 1 { "" } else { "s" },
        summary.step_s * 1e3
    );
    let freqs: Vec<String> = summary
        .frequencies_per_rev
        .iter()
        .map(|f| format!("{f:.3}"))
        .collect();
    println!("  mode frequencies {} /rev", freqs.join(", "));
    println!(
        "  inflow ratio {:.5}, C_T {:.6}, controls θ0 {:.3}°, θ1c {:.3}°, θ1s {:.3}°",
        summary.inflow_ratio,
        summary.thrust_coefficient,
        deg(summary.controls_rad[0]),
        deg(summary.controls_rad[1]),
        deg(summary.controls_rad[2])
    );
    for (j, p) in summary.peak_q.iter().enumerate() {
        println!("  peak |q{}| {:.6}", j + 1, p);
    }
    if let Some((lo, hi)) = summary.achieved_snr_range_db() {
        println!(
            "  noise: SNR achieved {lo:.2} to {hi:.2} dB (seed {})",
            summary.seed
        );
    }
    if summary.saturated_samples > 0 {
        println!("  ADC saturated {} samples", summary.saturated_samples);
    }
    if summary.mass_coupling > 0.05 {
        println!(
            "  note: the mode shapes are not mass-orthogonal (coupling {:.3}); the model neglects that coupling",
            summary.mass_coupling
        );
    }
    println!(
        "  {:.0}x real time ({:.2} s wall)",
        summary.duration_s / wall.max(1e-9),
        wall
    );
    println!("wrote {}", args.out.display());
    println!("wrote {}", sidecar_path(&args.out).display());
    Ok(())
}

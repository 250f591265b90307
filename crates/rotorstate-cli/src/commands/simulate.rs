//! `rotorstate simulate`: run the rotor simulator (docs/model.md §5) and write the time series.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use rotorstate::config::units::{format_number, toml_float};
use rotorstate::sim::{SimError, Simulation};
use rotorstate_io::record::sidecar_path;
use rotorstate_io::simulate::{attach_pitch_files, simulate_to_file, Provenance};

use crate::common::{progress_bar, ConfigArgs};

/// Output samples above which a progress bar is shown (when stderr is a terminal).
const PROGRESS_SAMPLES: u64 = 200_000;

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

/// Run the subcommand.
pub fn run(args: Args) -> Result<()> {
    crate::common::guard_outputs(&[args.config.file()], &[Some(&args.out)])?;
    let mut cfg = args.config.clone();
    let set = |key: &str, v: Option<String>| v.map(|v| format!("{key}={v}"));
    let duration = args
        .duration
        .as_ref()
        .map(|d| format!("\"{}\"", d.trim_matches('"')));
    cfg.overrides.extend(
        [
            set("simulation.duration", duration),
            set("simulation.rate", args.rate.map(toml_float)),
            set("measurement.snr_db", args.snr.map(toml_float)),
            set("simulation.seed", args.seed.map(|s| s.to_string())),
        ]
        .into_iter()
        .flatten(),
    );
    let default = "bittanti-lovera";
    let (source, merged) = cfg.merged_text(default)?;
    let setup = cfg.setup(default)?;
    // A rotor too slow for the periodic solution: blame the key that sets the speed.
    let mut sim = Simulation::new(&setup)
        .map_err(|e| match e {
            SimError::TooSlow { .. } => anyhow::Error::new(e).context(format!(
                "rotor.speed = {} rad/s",
                format_number(setup.rotor.speed())
            )),
            e => anyhow::Error::new(e),
        })
        .with_context(|| source.clone())?;
    let base = cfg
        .config
        .as_ref()
        .and_then(|p| p.parent().map(|d| d.to_path_buf()));
    attach_pitch_files(&mut sim, &base.unwrap_or_default())?;
    let samples = setup.simulation.samples() as u64;
    let template = "{spinner} simulating [{bar:40}] {percent}% eta {eta}";
    let bar = progress_bar(template, 1000, samples >= PROGRESS_SAMPLES);
    let started = Instant::now();
    let seed = setup.simulation.seed;
    let p = Provenance {
        source: &source,
        config: &merged,
        seed,
    };
    let progress = &mut |f: f64| bar.set_position((f * 1000.0) as u64);
    let summary = simulate_to_file(&mut sim, &args.out, &p, progress)?;
    let wall = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let written = [
        args.out.display().to_string(),
        sidecar_path(&args.out).display().to_string(),
    ];
    print!(
        "{}",
        rotorstate_report::render::simulate::text(&summary, &source, wall, &written)
    );
    Ok(())
}

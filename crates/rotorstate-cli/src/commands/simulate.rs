//! `rotorstate simulate`: run the rotor simulator (docs/model.md §5) and write the time series.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Result;
use rotorstate_io::record::sidecar_path;
use rotorstate_io::simulate::{attach_pitch_files, new_simulation, simulate_to_file};
use rotorstate_io::simulate::{Provenance, RunSettings};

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
    /// Accelerometer stations (sets sensors.stations): radius fractions x/R or radii with a
    /// unit, comma-separated, or a `place --json` output file (its best stations).
    #[arg(long, value_delimiter = ',')]
    sensors: Vec<String>,
    /// Output file: .parquet or .csv (a sidecar <file>.json is written beside it).
    #[arg(long)]
    out: PathBuf,
}

/// Run the subcommand.
pub fn run(args: Args) -> Result<()> {
    crate::common::guard_outputs(&[args.config.file()], &[Some(&args.out)])?;
    let mut cfg = args.config.clone();
    let settings = RunSettings {
        duration: args.duration.clone(),
        rate: args.rate,
        snr_db: args.snr,
        seed: args.seed,
        sensors: (!args.sensors.is_empty())
            .then(|| crate::common::stations_arg(&args.sensors, "--sensors"))
            .transpose()?,
    };
    cfg.overrides.extend(settings.overrides());
    let default = "bittanti-lovera";
    let (source, merged) = cfg.merged_text(default)?;
    let setup = cfg.setup(default)?;
    let notes = cfg.written(default)?.unit_notes();
    let mut sim = new_simulation(&setup, &source)?;
    // Pitch files are named relative to the configuration file's directory.
    let base = cfg.file().and_then(Path::parent).unwrap_or(Path::new(""));
    attach_pitch_files(&mut sim, base)?;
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
        rotorstate_report::render::simulate::text(&summary, &source, wall, &written, &notes)
    );
    Ok(())
}

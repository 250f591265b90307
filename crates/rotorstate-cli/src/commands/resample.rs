//! `rotorstate resample`: a record to a lower rate through a zero-phase anti-alias filter
//! (docs/model.md §7.6), one [`ResampleSpec::run`].

use std::path::PathBuf;

use anyhow::{anyhow, Result};
use rotorstate::spectral::{ResampleSpec, SpectralError, DEFAULT_ORDER};
use rotorstate_io::record::{read_record, write_record};
use rotorstate_report::render::resample as render;

use crate::common::{guard_outputs, print_either, JSON_HELP};

/// Arguments of `rotorstate resample`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Input file (.parquet or .csv) with a uniform `time_s` column.
    #[arg(long)]
    input: PathBuf,
    /// New sample rate, Hz (below the input's).
    #[arg(long)]
    rate: f64,
    /// Anti-alias cut-off, Hz: −3 dB of each pass, −6 dB of the zero-phase filter (default:
    /// 0.4 × --rate, 80 % of the new Nyquist frequency).
    #[arg(long)]
    cutoff: Option<f64>,
    /// Butterworth order of each of the two passes.
    #[arg(long, default_value_t = DEFAULT_ORDER)]
    order: usize,
    /// Output file (.parquet or .csv): the same columns at the new rate, the input's metadata
    /// and the resampling settings (`rotorstate.resample`).
    #[arg(long)]
    out: PathBuf,
    #[arg(long, help = JSON_HELP)]
    json: bool,
}

/// Run the subcommand.
pub fn run(a: Args) -> Result<()> {
    guard_outputs(&[Some(&a.input)], &[Some(&a.out)])?;
    let record = read_record(&a.input)?;
    let spec = ResampleSpec {
        rate_hz: a.rate,
        cutoff_hz: a.cutoff,
        order: a.order,
    };
    let name = a.input.display().to_string();
    let mut done = spec.run(&record).map_err(|e| match e {
        SpectralError::Field {
            field,
            value,
            expected,
        } => anyhow!("--{field} = {value} {expected}"),
        e => anyhow::Error::new(e).context(name.clone()),
    })?;
    let settings = serde_json::to_string(&done.report)?;
    done.record
        .metadata
        .insert("rotorstate.resample".into(), settings);
    write_record(&a.out, &done.record)?;
    print_either(
        a.json,
        || &done.report,
        || render::text(&name, &done.report, &a.out),
    )
}

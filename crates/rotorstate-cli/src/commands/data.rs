//! Reading recorded or simulated channels for the analysis subcommands.

use std::path::PathBuf;

use anyhow::{bail, Result};
use rotorstate::record::Record;

/// `--input FILE [--rate HZ]`: a table of channels with a `time_s` column or a given rate.
#[derive(clap::Args, Debug, Clone)]
pub struct InputArgs {
    /// Input file: CSV with a header row (one column per channel), or a Parquet file from
    /// `rotorstate simulate`.
    #[arg(long)]
    pub input: PathBuf,
    /// Sample rate in Hz (default: from the `time_s` column).
    #[arg(long)]
    pub rate: Option<f64>,
}

/// A loaded input: the Record, the file it came from and its sample time.
pub struct Input {
    /// The channels.
    pub record: Record,
    /// The file, for messages.
    pub source: String,
    /// Sample time, s.
    pub ts: f64,
}

impl InputArgs {
    /// Load the file and find its sample time.
    pub fn load(&self) -> Result<Input> {
        let record = rotorstate_io::record::read_record(&self.input)?;
        let source = self.input.display().to_string();
        let ts = match self.rate {
            Some(r) if r > 0.0 && r.is_finite() => 1.0 / r,
            Some(r) => bail!("--rate = {r} Hz must be > 0"),
            None if record.get("time_s").is_none() => {
                bail!("{source}: no time_s column; give the sample rate with --rate")
            }
            // The library's check of a uniformly spaced `time_s` column (relative spread 1e-6).
            None => record
                .sample_time()
                .map_err(|e| anyhow::anyhow!("{source}: {e}; resample first or give --rate"))?,
        };
        Ok(Input { record, source, ts })
    }
}

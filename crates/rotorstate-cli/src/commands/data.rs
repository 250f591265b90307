//! Reading recorded or simulated channels for the analysis subcommands.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use rotorstate_io::table::Table;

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

/// A loaded input: the table and its sample time.
pub struct Input {
    /// The channels.
    pub table: Table,
    /// Sample time, s.
    pub ts: f64,
}

impl InputArgs {
    /// Load the file and find its sample time.
    pub fn load(&self) -> Result<Input> {
        let table = read_columns(&self.input)?;
        let ts = match self.rate {
            Some(r) if r > 0.0 && r.is_finite() => 1.0 / r,
            Some(r) => bail!("--rate = {r} Hz must be > 0"),
            None => sample_time(&table)?,
        };
        Ok(Input { table, ts })
    }
}

/// Read the channels of a CSV or Parquet file (by its extension).
pub fn read_columns(path: &Path) -> Result<Table> {
    let ts = rotorstate_io::timeseries::read_time_series(path)?;
    Ok(Table {
        source: path.display().to_string(),
        names: ts.columns,
        columns: ts.data,
    })
}

/// The sample time from a uniformly spaced `time_s` column.
pub fn sample_time(table: &Table) -> Result<f64> {
    let t = table.column("time_s").map_err(|_| {
        anyhow::anyhow!(
            "{}: no time_s column; give the sample rate with --rate",
            table.source
        )
    })?;
    if t.len() < 2 {
        bail!("{}: fewer than 2 samples", table.source);
    }
    let ts = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if !(ts > 0.0) {
        bail!("{}: time_s does not increase", table.source);
    }
    if let Some(i) =
        (1..t.len()).find(|&i| ((t[i] - t[i - 1]) - ts).abs() > 1e-6 * ts.max(1e-12) + 1e-9)
    {
        bail!(
            "{}: time_s is not uniformly sampled (step {} s at row {} against a mean of {} s); resample first or give --rate",
            table.source,
            t[i] - t[i - 1],
            i + 1,
            ts
        );
    }
    Ok(ts)
}

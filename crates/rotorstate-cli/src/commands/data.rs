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

/// The samples of the whole revolutions in the second half of a record, from its unwrapped
/// azimuth `psi` (rad): harmonics fitted over them are free of leakage from the other harmonics.
/// Falls back to the whole second half when it holds less than one revolution.
pub fn second_half_revolutions(psi: &[f64]) -> std::ops::Range<usize> {
    let n = psi.len();
    let half = n / 2;
    let two_pi = 2.0 * std::f64::consts::PI;
    if n < 4 {
        return half..n;
    }
    let first_rev = (psi[half] / two_pi).ceil();
    let start = (half..n)
        .find(|&i| psi[i] >= first_rev * two_pi)
        .unwrap_or(half);
    let revs = ((psi[n - 1] - psi[start]) / two_pi).floor();
    if revs < 1.0 {
        return half..n;
    }
    let end_psi = psi[start] + revs * two_pi;
    let end = (start..n).find(|&i| psi[i] >= end_psi - 1e-12).unwrap_or(n);
    start..end
}

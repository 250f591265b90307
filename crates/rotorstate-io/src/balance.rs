//! Sting-balance calibration files (docs/model.md §8.5): the load-case table and a run's bridge
//! voltages, both CSV with the columns named in `rotorstate::record::columns`.

use std::path::Path;

use rotorstate::daq::{load_cases, DaqError, LoadCase, BALANCE_COMPONENTS};
use rotorstate::record::columns::balance_voltage;
use rotorstate::record::Record;
use thiserror::Error;

use crate::record::{column, read_csv, RecordIoError};

/// A calibration file that cannot be used.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum BalanceFileError {
    /// The file could not be read, or lacks a column.
    #[error(transparent)]
    Record(#[from] RecordIoError),
    /// The table's content cannot give load cases.
    #[error("{path}: {error}")]
    Data {
        /// The file.
        path: String,
        /// Why.
        error: DaqError,
    },
}

/// The six bridge-voltage columns `v1` … `v6` (V) of `record`, read from `file`.
fn voltages<'a>(record: &'a Record, file: &str) -> Result<[&'a [f64]; 6], RecordIoError> {
    let mut v: [&[f64]; 6] = [&[]; 6];
    for (i, c) in v.iter_mut().enumerate() {
        *c = column(record, file, &balance_voltage(i + 1))?;
    }
    Ok(v)
}

/// The load cases of a calibration CSV ([`rotorstate::daq::load_cases`]): columns `case`,
/// `zero`, the loads `X`, `L`, `M`, `Z`, `Y`, `N` and the voltages `v1` … `v6` (V).
pub fn read_load_cases(path: &Path) -> Result<Vec<LoadCase>, BalanceFileError> {
    let t = read_csv(path)?;
    let file = path.display().to_string();
    let col = |n: &str| column(&t, &file, n);
    let (case, zero) = (col("case")?, col("zero")?);
    let mut loads: [&[f64]; 6] = [&[]; 6];
    for (c, name) in loads.iter_mut().zip(BALANCE_COMPONENTS) {
        *c = col(name)?;
    }
    let volts = voltages(&t, &file)?;
    load_cases(case, zero, loads, volts)
        .map_err(|error| BalanceFileError::Data { path: file, error })
}

/// The bridge voltages `v1` … `v6` (V) of every row of a run CSV.
pub fn read_run_voltages(path: &Path) -> Result<Vec<[f64; 6]>, RecordIoError> {
    let r = read_csv(path)?;
    let v = voltages(&r, &path.display().to_string())?;
    Ok((0..r.rows())
        .map(|k| std::array::from_fn(|c| v[c][k]))
        .collect())
}

//! [`Record`]s in files: CSV (with the metadata in the sidecar `<file>.json`) or Parquet (the
//! metadata in the footer), by extension, through the streaming atomic table writer
//! (docs/architecture.md, "The Record").

use std::path::Path;

use rotorstate::record::Record;

use crate::timeseries::{read_time_series, TimeSeriesError, TimeSeriesWriter};

/// Rows gathered per block handed to the writer.
const BLOCK_ROWS: usize = 4096;

/// Read a CSV or Parquet file as a Record (columns, units from the names, metadata).
pub fn read_record(path: &Path) -> Result<Record, TimeSeriesError> {
    let ts = read_time_series(path)?;
    let mut record =
        Record::from_columns(ts.columns, ts.data).map_err(|e| TimeSeriesError::Content {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
    record.metadata = ts.metadata;
    Ok(record)
}

/// Write a Record atomically (format by extension), its metadata in the footer or sidecar.
pub fn write_record(path: &Path, record: &Record) -> Result<(), TimeSeriesError> {
    let names: Vec<String> = record.names().map(str::to_string).collect();
    let mut writer = TimeSeriesWriter::create(path, &names, record.metadata.clone())?;
    let width = names.len();
    let series = record.series();
    let mut block = Vec::with_capacity(BLOCK_ROWS * width);
    let rows = record.rows();
    let mut start = 0;
    while start < rows {
        let end = (start + BLOCK_ROWS).min(rows);
        block.clear();
        for r in start..end {
            block.extend(series.iter().map(|s| s.values[r]));
        }
        writer.write_rows(&block, width)?;
        start = end;
    }
    writer.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rotorstate::record::Series;

    #[test]
    fn a_record_survives_both_formats() {
        let dir = tempfile::tempdir().unwrap();
        let n = 10_000; // more than one block
        let mut record = Record::new(vec![
            Series::new("time_s", (0..n).map(|k| k as f64 * 1e-3).collect()),
            Series::new(
                "b1_q1_est",
                (0..n).map(|k| (k as f64 * 0.1).sin()).collect(),
            ),
        ])
        .unwrap();
        record.metadata.insert("rotorstate.seed".into(), "7".into());
        for name in ["r.csv", "r.parquet"] {
            let path = dir.path().join(name);
            write_record(&path, &record).unwrap();
            let back = read_record(&path).unwrap();
            assert_eq!(back.rows(), n);
            assert_eq!(back.series(), record.series(), "{name}");
            assert_eq!(
                back.metadata.get("rotorstate.seed").map(String::as_str),
                Some("7")
            );
        }
    }
}

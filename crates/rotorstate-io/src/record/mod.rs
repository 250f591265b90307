//! [`Record`]s in files, the one currency of sampled data in and out of rotorstate
//! (docs/architecture.md, "The Record"): CSV (the metadata in the sidecar `<file>.json`) or
//! Parquet (the metadata in the footer), by extension.
//!
//! Reading: [`read_record`] (either format), [`read_csv`] (CSV whatever the extension, no
//! sidecar: the inputs that are always CSV). Parquet files from other tools are read too:
//! `DOUBLE`, `FLOAT`, `INT32` and `INT64` columns, `REQUIRED` or `OPTIONAL` (a null is refused
//! with its column and row), uncompressed or compressed with snappy, zstd, gzip, lz4 or brotli
//! (LZO is not built in); sizes claimed inside a file are checked against its real size
//! before anything is allocated from them. Writing: one streaming, atomic [`RecordWriter`]
//! (a [`Schema`] of names, units and storage, then rows or columns in blocks), and
//! [`write_record`] for a Record in memory.
//!
//! Layout (no module imports a later one): `format` (errors, format by extension, sidecar) ←
//! `csv`, `parquet`, `writer` ← this module.

mod csv;
mod format;
mod pages;
mod parquet;
mod writer;

use std::path::Path;

use rotorstate::record::Record;

pub use self::csv::{read_csv, read_csv_from};
pub(crate) use self::format::write_sidecar;
pub use self::format::{sidecar_path, Format, RecordIoError, Role};
pub use self::pages::ColumnType;
pub use self::writer::{RecordWriter, Schema, LAYOUT_KEYS, ROW_GROUP_ROWS, TYPED_GROUP_BYTES};

/// Read a CSV or Parquet file (format by extension) as a Record: the columns in file order,
/// the units from the names ([`rotorstate::record::Series::new`]), the metadata from the
/// Parquet footer or the CSV file's sidecar (empty if none).
pub fn read_record(path: &Path) -> Result<Record, RecordIoError> {
    match Format::of(path, Role::Input)? {
        Format::Csv => {
            let mut record = read_csv(path)?;
            record.metadata = format::read_sidecar(path)?;
            Ok(record)
        }
        Format::Parquet => parquet::read_parquet(path),
    }
}

/// Write a Record atomically (format by extension), its metadata in the footer or sidecar.
pub fn write_record(path: &Path, record: &Record) -> Result<(), RecordIoError> {
    let mut writer = RecordWriter::create(path, &Schema::of(record), record.metadata.clone())?;
    let columns: Vec<&[f64]> = record
        .series()
        .iter()
        .map(|s| s.values.as_slice())
        .collect();
    writer.write_columns(&columns)?;
    writer.finish()
}

/// A column of a Record read from `source`, or an error naming the file, the column and the
/// columns present (`"run.csv: no column \"q\"; the columns are time_s, u"`).
pub fn column<'a>(
    record: &'a Record,
    source: &str,
    name: &str,
) -> Result<&'a [f64], RecordIoError> {
    record.get(name).ok_or_else(|| RecordIoError::NoColumn {
        path: source.to_string(),
        column: name.to_string(),
        available: record.names().collect::<Vec<_>>().join(", "),
    })
}

/// The first of `names` that is a column of a Record read from `source`, with its name, or an
/// error naming them all (`no column "xi" or "span_fraction"`).
pub fn column_any<'a, 'n>(
    record: &'a Record,
    source: &str,
    names: &[&'n str],
) -> Result<(&'n str, &'a [f64]), RecordIoError> {
    match names.iter().find_map(|&n| record.get(n).map(|c| (n, c))) {
        Some(found) => Ok(found),
        None => Err(RecordIoError::NoColumn {
            path: source.to_string(),
            column: names.join("\" or \""),
            available: record.names().collect::<Vec<_>>().join(", "),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rotorstate::record::Series;

    #[test]
    fn column_any_gives_the_first_present_with_its_name() {
        let record = Record::new(vec![
            Series::new("span_fraction", vec![0.5, 1.0]),
            Series::new("eta", vec![0.2, 1.0]),
        ])
        .unwrap();
        let names = ["xi", "span_fraction", "eta"];
        let (name, values) = column_any(&record, "s.csv", &names).unwrap();
        assert_eq!((name, values), ("span_fraction", &[0.5, 1.0][..]));
        let e = column_any(&record, "s.csv", &["xi", "x"])
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("s.csv: no column \"xi\" or \"x\""), "{e}");
    }

    #[test]
    fn a_record_survives_both_formats() {
        let dir = tempfile::tempdir().unwrap();
        let n = 2 * ROW_GROUP_ROWS + 10; // more than one row group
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

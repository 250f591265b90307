//! The one streaming Record writer: CSV (the metadata in the sidecar `<file>.json`) or Parquet
//! (the metadata in the footer, and a copy in the sidecar), by extension. Rows are gathered into
//! row groups so memory stays flat whatever the record's length, and go to a temporary file
//! beside the target ([`crate::atomic::PendingFile`]) that replaces it on
//! [`RecordWriter::finish`] (docs/architecture.md, "The Record").
//!
//! Parquet files are written with one `REQUIRED DOUBLE` column per series, uncompressed, in row
//! groups of [`ROW_GROUP_ROWS`] rows; a [`Schema::typed`] stores chosen columns narrower
//! ([`ColumnType`]: `FLOAT`, `INT64`, values checked to be exact) in row groups of about
//! [`TYPED_GROUP_BYTES`] of gathered values.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use parquet::file::metadata::KeyValue;
use rotorstate::record::{Record, META_UNITS};
use rotorstate::sim::SampleSink;

use super::format::{write_sidecar, Format, RecordIoError, Role};
use super::pages::{ColumnType, PageError, ParquetPages};

/// Rows per Parquet row group (memory held while writing: this times the columns times 8 bytes).
pub const ROW_GROUP_ROWS: usize = 16_384;
/// Values gathered per row group by a [`Schema::typed`] Record, in bytes (8 per
/// value while gathering): fewer, larger row groups keep the footer small (its metadata, about
/// 600 bytes per column chunk, is held in memory until the end).
pub const TYPED_GROUP_BYTES: usize = 24 << 20;
/// Footer keys by which other writers describe their own file's layout — pyarrow's serialized
/// Arrow schema, pandas' columns, dtypes and index — read into a Record's metadata with the
/// rest of the footer: true of the file they came from, false of any file written from the
/// Record (other columns, types and rows), so never written.
pub const LAYOUT_KEYS: [&str; 2] = ["ARROW:schema", "pandas"];

/// What a [`RecordWriter`] writes: the column names with their units and Parquet storage,
/// and the rows per row group.
#[derive(Debug, Clone, PartialEq)]
pub struct Schema {
    names: Vec<String>,
    units: Vec<String>,
    types: Vec<ColumnType>,
    group_rows: usize,
}

impl Schema {
    /// Columns of these names, `DOUBLE`, in row groups of [`ROW_GROUP_ROWS`] rows; the units
    /// are read from the names ([`rotorstate::record::unit_of`], `""` when unknown).
    pub fn new(names: Vec<String>) -> Schema {
        let units = names
            .iter()
            .map(|n| rotorstate::record::unit_of(n).to_string())
            .collect();
        let types = vec![ColumnType::Double; names.len()];
        Schema {
            names,
            units,
            types,
            group_rows: ROW_GROUP_ROWS,
        }
    }

    /// The columns of a Record, with its units, `DOUBLE`.
    pub fn of(record: &Record) -> Schema {
        Schema {
            names: record.names().map(str::to_string).collect(),
            units: record.series().iter().map(|s| s.unit.clone()).collect(),
            types: vec![ColumnType::Double; record.series().len()],
            group_rows: ROW_GROUP_ROWS,
        }
    }

    /// [`Self::new`] with the Parquet storage of each column (`types`, one per column; a
    /// mismatch is refused by [`RecordWriter::create`]) and row groups of about
    /// [`TYPED_GROUP_BYTES`] of gathered values (at least [`ROW_GROUP_ROWS`] rows): the schema
    /// of large records of narrow values.
    pub fn typed(names: Vec<String>, types: Vec<ColumnType>) -> Schema {
        let group_rows =
            (TYPED_GROUP_BYTES / (8 * names.len().max(1))).max(ROW_GROUP_ROWS) / 1024 * 1024;
        Schema {
            types,
            group_rows,
            ..Schema::new(names)
        }
    }

    /// The column names in order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The unit of each column (`""` when unknown).
    pub fn units(&self) -> &[String] {
        &self.units
    }

    /// `{"name": "unit"}` of the columns whose unit is known, as JSON text ([`META_UNITS`]).
    pub fn units_json(&self) -> String {
        let known: serde_json::Map<String, serde_json::Value> = (self.names.iter())
            .zip(&self.units)
            .filter(|(_, u)| !u.is_empty())
            .map(|(n, u)| (n.clone(), u.as_str().into()))
            .collect();
        serde_json::Value::Object(known).to_string()
    }

    /// The number of columns.
    pub fn width(&self) -> usize {
        self.names.len()
    }
}

enum Inner {
    Csv {
        writer: Box<csv::Writer<BufWriter<File>>>,
        /// The text of one value, reused.
        cell: String,
    },
    Parquet(ParquetPages),
}

/// The streaming Record writer: rows (one by one, in row-major blocks, or in column-major
/// blocks) go to a temporary file that replaces `path` on [`RecordWriter::finish`]; dropped
/// unfinished, it leaves nothing behind.
pub struct RecordWriter {
    path: PathBuf,
    tmp: crate::atomic::PendingFile,
    inner: Option<Inner>,
    columns: usize,
    rows: usize,
    metadata: BTreeMap<String, String>,
}

impl std::fmt::Debug for RecordWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RecordWriter")
            .field("path", &self.path)
            .field("rows", &self.rows)
            .finish()
    }
}

impl RecordWriter {
    /// Start writing the columns of `schema` to `path` (format by extension), with key-value
    /// `metadata` (stored in the Parquet footer and in the sidecar JSON) but its
    /// [`LAYOUT_KEYS`], and the schema's units under [`META_UNITS`] (replacing any copied from
    /// an input).
    pub fn create(
        path: &Path,
        schema: &Schema,
        mut metadata: BTreeMap<String, String>,
    ) -> Result<RecordWriter, RecordIoError> {
        metadata.retain(|k, _| !LAYOUT_KEYS.contains(&k.as_str()));
        metadata.insert(META_UNITS.to_string(), schema.units_json());
        if schema.types.len() != schema.names.len() {
            return Err(RecordIoError::Content {
                path: path.display().to_string(),
                reason: format!(
                    "{} column types for {} columns",
                    schema.types.len(),
                    schema.names.len()
                ),
            });
        }
        Self::open(
            path,
            &schema.names,
            &schema.types,
            schema.group_rows,
            metadata,
        )
    }

    fn open(
        path: &Path,
        columns: &[String],
        types: &[ColumnType],
        group_capacity: usize,
        metadata: BTreeMap<String, String>,
    ) -> Result<RecordWriter, RecordIoError> {
        let format = Format::of(path, Role::Output)?;
        let p = path.display().to_string();
        let io = |error| RecordIoError::Io {
            path: p.clone(),
            error,
        };
        let tmp = crate::atomic::PendingFile::beside(path).map_err(io)?;
        let file = tmp.reopen().map_err(io)?;
        let inner = match format {
            Format::Csv => {
                let mut w = csv::Writer::from_writer(BufWriter::new(file));
                w.write_record(columns)
                    .map_err(|error| RecordIoError::Csv {
                        path: p.clone(),
                        error,
                    })?;
                Inner::Csv {
                    writer: Box::new(w),
                    cell: String::new(),
                }
            }
            Format::Parquet => Inner::Parquet(
                ParquetPages::new(file, columns, types, group_capacity).map_err(|error| {
                    RecordIoError::Parquet {
                        path: p.clone(),
                        error,
                    }
                })?,
            ),
        };
        Ok(RecordWriter {
            path: path.to_path_buf(),
            tmp,
            inner: Some(inner),
            columns: columns.len(),
            rows: 0,
            metadata,
        })
    }

    /// Rows written so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    fn flush_row_group(&mut self) -> Result<(), RecordIoError> {
        let Some(Inner::Parquet(pages)) = &mut self.inner else {
            return Ok(());
        };
        let first_row = self.rows - pages.rows();
        let result = pages.flush(first_row);
        result.map_err(|e| self.page_error(e))
    }

    fn page_error(&self, e: PageError) -> RecordIoError {
        let path = self.path.display().to_string();
        match e {
            PageError::Parquet(error) => RecordIoError::Parquet { path, error },
            PageError::Inexact(reason) => RecordIoError::Content { path, reason },
        }
    }

    fn csv_error(&self, error: csv::Error) -> RecordIoError {
        RecordIoError::Csv {
            path: self.path.display().to_string(),
            error,
        }
    }

    /// Write one row (the schema's columns in order).
    pub fn write_row(&mut self, row: &[f64]) -> Result<(), RecordIoError> {
        self.write_rows(row, row.len())
    }

    /// Write `rows.len() / width` rows given row-major (`width` values each, the schema's
    /// columns): Parquet copies such a block (those of [`rotorstate::sim::Simulation::run`])
    /// column by column into the row group being gathered; CSV writes the rows one by one.
    pub fn write_rows(&mut self, rows: &[f64], width: usize) -> Result<(), RecordIoError> {
        if width != self.columns || rows.len() % width.max(1) != 0 {
            return Err(RecordIoError::Content {
                path: self.path.display().to_string(),
                reason: format!(
                    "{} values in rows of {width} for {} columns",
                    rows.len(),
                    self.columns
                ),
            });
        }
        let mut rest = rows;
        while !rest.is_empty() {
            let full = match &mut self.inner {
                Some(Inner::Csv { writer, cell }) => {
                    let (row, later) = rest.split_at(width);
                    if let Err(e) = csv_row(writer, cell, row) {
                        return Err(self.csv_error(e));
                    }
                    self.rows += 1;
                    rest = later;
                    false
                }
                Some(Inner::Parquet(pages)) => {
                    let take = pages.room().min(rest.len() / width);
                    let (now, later) = rest.split_at(take * width);
                    pages.gather_rows(now, width);
                    self.rows += take;
                    rest = later;
                    pages.room() == 0
                }
                None => return Ok(()),
            };
            if full {
                self.flush_row_group()?;
            }
        }
        Ok(())
    }

    /// Write a block of rows given column by column (`columns[c]` the values of column `c`,
    /// all of one length): Parquet copies each column's slice into the row group being
    /// gathered; CSV writes the rows one by one.
    pub fn write_columns(&mut self, columns: &[&[f64]]) -> Result<(), RecordIoError> {
        let n = columns.first().map_or(0, |c| c.len());
        if columns.len() != self.columns || columns.iter().any(|c| c.len() != n) {
            return Err(RecordIoError::Content {
                path: self.path.display().to_string(),
                reason: format!(
                    "a block of {} columns of unequal or wrong lengths for {} columns",
                    columns.len(),
                    self.columns
                ),
            });
        }
        let mut done = 0;
        let mut row = Vec::new();
        while done < n {
            let full = match &mut self.inner {
                Some(Inner::Csv { writer, cell }) => {
                    row.clear();
                    row.extend(columns.iter().map(|c| c[done]));
                    if let Err(e) = csv_row(writer, cell, &row) {
                        return Err(self.csv_error(e));
                    }
                    done += 1;
                    self.rows += 1;
                    false
                }
                Some(Inner::Parquet(pages)) => {
                    let take = pages.room().min(n - done);
                    pages.gather_columns(columns, done, take);
                    self.rows += take;
                    done += take;
                    pages.room() == 0
                }
                None => return Ok(()),
            };
            if full {
                self.flush_row_group()?;
            }
        }
        Ok(())
    }

    /// Finish: flush, close, move the file into place, write the sidecar `<file>.json` (the
    /// metadata plus `rows` and `data_file`, atomically too).
    pub fn finish(self) -> Result<(), RecordIoError> {
        self.finish_with(BTreeMap::new())
    }

    /// [`Self::finish`], adding metadata known only at the end (a run summary) to the Parquet
    /// footer and the sidecar.
    pub fn finish_with(mut self, extra: BTreeMap<String, String>) -> Result<(), RecordIoError> {
        self.flush_row_group()?;
        self.metadata.extend(extra);
        let p = self.path.display().to_string();
        let io = |error| RecordIoError::Io {
            path: p.clone(),
            error,
        };
        let file = match self.inner.take() {
            Some(Inner::Csv { writer, .. }) => {
                let out = (*writer).into_inner().map_err(|e| io(e.into_error()))?;
                out.into_inner().map_err(|e| io(e.into_error()))?
            }
            Some(Inner::Parquet(pages)) => {
                let kv = self
                    .metadata
                    .iter()
                    .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
                    .collect();
                let first_row = self.rows - pages.rows();
                pages
                    .finish(first_row, self.rows, kv)
                    .map_err(|e| self.page_error(e))?
            }
            None => return Ok(()),
        };
        file.sync_all().map_err(io)?;
        self.tmp.commit().map_err(io)?;
        write_sidecar(&self.path, &self.metadata, self.rows as u64)
    }
}

/// One CSV row: each value's shortest round-trip text (`f64`'s `Display` is exact and
/// round-trips), written through one reused `cell`.
fn csv_row(
    w: &mut csv::Writer<BufWriter<File>>,
    cell: &mut String,
    row: &[f64],
) -> Result<(), csv::Error> {
    use std::fmt::Write as _;
    for v in row {
        cell.clear();
        // Writing to a String cannot fail.
        let _ = write!(cell, "{v}");
        w.write_field(cell.as_bytes())?;
    }
    w.write_record(None::<&[u8]>)
}

impl SampleSink for RecordWriter {
    fn write_row(&mut self, row: &[f64]) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        RecordWriter::write_row(self, row).map_err(|e| Box::new(e) as _)
    }
    fn write_rows(
        &mut self,
        rows: &[f64],
        width: usize,
    ) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        RecordWriter::write_rows(self, rows, width).map_err(|e| Box::new(e) as _)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::{read_record, sidecar_path};

    fn write(path: &Path, rows: usize) {
        let cols: Vec<String> = ["time_s", "a", "b"].iter().map(|s| s.to_string()).collect();
        let mut meta = BTreeMap::new();
        meta.insert("rotorstate.seed".to_string(), "7".to_string());
        let mut w = RecordWriter::create(path, &Schema::new(cols), meta).unwrap();
        for i in 0..rows {
            let t = i as f64 * 0.001;
            w.write_row(&[t, (t * 3.0).sin(), 1.0 / 3.0 + i as f64])
                .unwrap();
        }
        w.finish().unwrap();
    }

    #[test]
    fn csv_and_parquet_round_trip_exactly_with_metadata() {
        let dir = tempfile::tempdir().unwrap();
        for name in ["run.csv", "run.parquet"] {
            let path = dir.path().join(name);
            let rows = 2 * ROW_GROUP_ROWS + 17;
            write(&path, rows);
            let t = read_record(&path).unwrap();
            assert_eq!(t.names().collect::<Vec<_>>(), ["time_s", "a", "b"]);
            assert_eq!(t.rows(), rows);
            for i in [0, 5, ROW_GROUP_ROWS, rows - 1] {
                let ti = i as f64 * 0.001;
                assert_eq!(t.get("a").unwrap()[i].to_bits(), (ti * 3.0).sin().to_bits());
                assert_eq!(
                    t.get("b").unwrap()[i].to_bits(),
                    (1.0 / 3.0 + i as f64).to_bits()
                );
            }
            assert_eq!(
                t.metadata.get("rotorstate.seed").map(String::as_str),
                Some("7")
            );
            let side: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(sidecar_path(&path)).unwrap())
                    .unwrap();
            assert_eq!(side["rows"], rows);
            assert_eq!(side["rotorstate.seed"], 7);
            // The units of the columns that have one travel with the file.
            assert_eq!(side["rotorstate.units"], serde_json::json!({"time_s": "s"}));
        }
        // Nothing but the two tables and their sidecars is left in the directory.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 4);
    }

    #[test]
    fn rows_in_blocks_write_the_same_file_as_rows_one_by_one() {
        let dir = tempfile::tempdir().unwrap();
        let cols: Vec<String> = ["time_s", "a", "b"].iter().map(|s| s.to_string()).collect();
        let rows = 2 * ROW_GROUP_ROWS + 1234;
        let data: Vec<f64> = (0..rows)
            .flat_map(|i| {
                let t = i as f64 * 0.001;
                [t, (t * 3.0).sin(), -1.0 / (1.0 + i as f64)]
            })
            .collect();
        for ext in ["csv", "parquet"] {
            let one = dir.path().join(format!("one.{ext}"));
            let mut w =
                RecordWriter::create(&one, &Schema::new(cols.clone()), BTreeMap::new()).unwrap();
            for row in data.chunks_exact(3) {
                w.write_row(row).unwrap();
            }
            w.finish().unwrap();
            let blocks = dir.path().join(format!("blocks.{ext}"));
            let mut w =
                RecordWriter::create(&blocks, &Schema::new(cols.clone()), BTreeMap::new()).unwrap();
            // Blocks of 1000 rows straddle the row-group boundaries; then the rest.
            let (head, tail) = data.split_at(3 * 1000 * (rows / 1000));
            for block in head.chunks(3 * 1000) {
                w.write_rows(block, 3).unwrap();
            }
            w.write_rows(tail, 3).unwrap();
            assert_eq!(w.rows(), rows);
            assert!(w.write_rows(&[1.0, 2.0], 3).is_err());
            assert!(w.write_rows(&[1.0, 2.0], 2).is_err());
            w.finish().unwrap();
            assert!(std::fs::read(&one).unwrap() == std::fs::read(&blocks).unwrap());
        }
    }

    /// Narrow columns read back as the same `f64` values, in fewer bytes (4 a `FLOAT` value
    /// against 8), and a value the narrow type would round is refused, not rounded.
    #[test]
    fn typed_columns_round_trip_exactly_and_refuse_inexact_values() {
        let dir = tempfile::tempdir().unwrap();
        let cols: Vec<String> = ["time_s", "frame", "v"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let types = [ColumnType::Double, ColumnType::Int64, ColumnType::Float];
        let rows = 3 * ROW_GROUP_ROWS + 5;
        // Volts of 10-bit codes: -5 + code·10/1024, computed here in f64.
        let volts = |i: usize| -5.0 + ((i * 37) % 1024) as f64 * 10.0 / 1024.0;
        let data: Vec<f64> = (0..rows)
            .flat_map(|i| [i as f64 / 1000.0, i as f64, volts(i)])
            .collect();
        let typed = dir.path().join("typed.parquet");
        let mut w = RecordWriter::create(
            &typed,
            &Schema::typed(cols.clone(), types.to_vec()),
            BTreeMap::new(),
        )
        .unwrap();
        w.write_rows(&data, 3).unwrap();
        w.finish().unwrap();
        let plain = dir.path().join("plain.parquet");
        let mut w =
            RecordWriter::create(&plain, &Schema::new(cols.clone()), BTreeMap::new()).unwrap();
        w.write_rows(&data, 3).unwrap();
        w.finish().unwrap();
        let t = read_record(&typed).unwrap();
        assert_eq!(t.rows(), rows);
        for (i, row) in data.chunks_exact(3).enumerate() {
            for (c, v) in row.iter().enumerate() {
                assert_eq!(
                    t.series()[c].values[i].to_bits(),
                    v.to_bits(),
                    "row {i} column {c}"
                );
            }
        }
        let (typed_len, plain_len) = (
            std::fs::metadata(&typed).unwrap().len(),
            std::fs::metadata(&plain).unwrap().len(),
        );
        // 20 bytes a row against 24, plus the footers.
        assert!(
            typed_len < plain_len - 3 * rows as u64,
            "{typed_len} {plain_len}"
        );

        for (bad, what) in [
            (
                [0.0, 1.0, 0.1],
                "column v row 1: 0.1 is not exactly a FLOAT (f32)",
            ),
            (
                [0.0, 1.5, 0.5],
                "column frame row 1: 1.5 is not exactly an integer",
            ),
        ] {
            let path = dir.path().join("bad.parquet");
            let mut w = RecordWriter::create(
                &path,
                &Schema::typed(cols.clone(), types.to_vec()),
                BTreeMap::new(),
            )
            .unwrap();
            w.write_row(&[0.0, 0.0, 0.0]).unwrap();
            w.write_row(&bad).unwrap();
            let e = w.finish().unwrap_err().to_string();
            assert!(e.contains(what), "{e}");
            assert!(!path.exists());
        }
        assert!(RecordWriter::create(
            &typed,
            &Schema::typed(cols.clone(), types[..2].to_vec()),
            BTreeMap::new()
        )
        .is_err());
    }

    #[test]
    fn an_unfinished_writer_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.parquet");
        {
            let mut w =
                RecordWriter::create(&path, &Schema::new(vec!["t".to_string()]), BTreeMap::new())
                    .unwrap();
            w.write_row(&[1.0]).unwrap();
        }
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        assert!(RecordWriter::create(
            &dir.path().join("x.txt"),
            &Schema::new(vec![]),
            BTreeMap::new()
        )
        .is_err());
    }
}

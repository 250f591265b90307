//! Time-series tables in CSV and Parquet: the simulator's output, streamed row by row so memory
//! stays flat, written atomically (a temporary file beside the target, renamed at the end), with
//! the configuration and seed carried along (Parquet key-value metadata, and a sidecar
//! `<file>.json` for both formats); and the readers the estimators use.
//!
//! Parquet files are written with one `REQUIRED DOUBLE` column per series, uncompressed, in row
//! groups of [`ROW_GROUP_ROWS`] rows; [`TimeSeriesWriter::create_typed`] stores chosen columns
//! narrower ([`ColumnType`]: `FLOAT`, `INT64`, values checked to be exact) in row groups of
//! about [`TYPED_GROUP_BYTES`] of gathered values. Parquet files from other tools are read too: `DOUBLE`,
//! `FLOAT`, `INT32` and `INT64` columns, `REQUIRED` or `OPTIONAL` (a null is refused with its
//! column and row), uncompressed or compressed with snappy, zstd, gzip or lz4 (brotli and LZO
//! are not built in); see `parquet_read` for the checks on the footer.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use parquet::basic::{Repetition, Type as PhysicalType};
use parquet::data_type::{DoubleType, FloatType, Int64Type};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::{EnabledStatistics, WriterProperties};
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;
use rotorstate::rotor::PitchSeries;
use rotorstate::sim::SampleSink;
use thiserror::Error;

/// Rows per Parquet row group (memory held while writing: this times the columns times 8 bytes).
pub const ROW_GROUP_ROWS: usize = 16_384;
/// Values gathered per row group by a [`TimeSeriesWriter::create_typed`] table, in bytes (8 per
/// value while gathering): fewer, larger row groups keep the footer small (its metadata, about
/// 600 bytes per column chunk, is held in memory until the end).
pub const TYPED_GROUP_BYTES: usize = 24 << 20;

/// How a column is stored in a Parquet file (a CSV file writes every value as text). Values
/// are given as `f64`; a narrower type is written only when it holds each value exactly,
/// otherwise the write is refused naming the column and row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnType {
    /// `DOUBLE` (8 bytes a value).
    Double,
    /// `FLOAT` (4 bytes a value): for values that are exactly `f32`, such as the volts of a
    /// 10-bit code (multiples of 10/1024 V within ±5 V).
    Float,
    /// `INT64` (8 bytes a value, integers up to ±2⁵³, which read back exactly as `f64`).
    Int64,
}

impl ColumnType {
    fn physical(self) -> PhysicalType {
        match self {
            ColumnType::Double => PhysicalType::DOUBLE,
            ColumnType::Float => PhysicalType::FLOAT,
            ColumnType::Int64 => PhysicalType::INT64,
        }
    }
}

/// A time-series file that cannot be written or read.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum TimeSeriesError {
    /// File system error.
    // The causes are fields named `error`, not `source`: they are printed in the message, and a
    // chained source would print them a second time ("x.csv: No such file…: No such file…").
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        error: std::io::Error,
    },
    /// Parquet encoding or decoding error.
    #[error("{path}: {error}")]
    Parquet {
        /// The file.
        path: String,
        /// Why.
        error: parquet::errors::ParquetError,
    },
    /// CSV error.
    #[error("{path}: {error}")]
    Csv {
        /// The file.
        path: String,
        /// Why.
        error: csv::Error,
    },
    /// The extension names no known format.
    #[error("{path}: unknown {role} format; use a .csv or .parquet file name")]
    Format {
        /// The file.
        path: String,
        /// `input` or `output`.
        role: Role,
    },
    /// The input file cannot be opened, or is not a regular file.
    #[error(transparent)]
    Input(#[from] crate::input::InputError),
    /// A CSV table that is not a table of numbers.
    #[error(transparent)]
    Table(#[from] crate::table::TableError),
    /// The content is not what was expected.
    #[error("{path}: {reason}")]
    Content {
        /// The file.
        path: String,
        /// What is wrong.
        reason: String,
    },
}

/// File format of a table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Comma-separated text with a header row.
    Csv,
    /// Apache Parquet.
    Parquet,
}

/// Whether a table is read or written (named in messages).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// A file read.
    Input,
    /// A file written.
    Output,
}

impl std::fmt::Display for Role {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Role::Input => "input",
            Role::Output => "output",
        })
    }
}

impl Format {
    /// The format named by a path's extension (`.csv`, `.parquet`/`.pq`); `role` says in the
    /// message whether the file was to be read or written.
    pub fn of(path: &Path, role: Role) -> Result<Format, TimeSeriesError> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .as_deref()
        {
            Some("csv") => Ok(Format::Csv),
            Some("parquet") | Some("pq") => Ok(Format::Parquet),
            _ => Err(TimeSeriesError::Format {
                path: path.display().to_string(),
                role,
            }),
        }
    }
}

/// The sidecar metadata path of a table: `<file>.json`.
pub fn sidecar_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".json");
    PathBuf::from(s)
}

enum Inner {
    Csv(csv::Writer<BufWriter<File>>),
    Parquet {
        writer: SerializedFileWriter<BufWriter<File>>,
        /// The row group being gathered, column-major: column `c` at `[c·stride, c·stride + rows)`.
        group: Vec<f64>,
        /// Rows in `group`.
        group_rows: usize,
        /// Rows per row group.
        group_capacity: usize,
        /// Distance between two columns of `group`, in values: one cache line more than the
        /// rows (a power-of-two distance would put every column in the same cache sets).
        stride: usize,
        /// Storage of each column.
        types: Vec<ColumnType>,
        /// Column names (for messages).
        names: Vec<String>,
        /// Reused buffers for the columns stored narrower, converted at each row group.
        floats: Vec<f32>,
        ints: Vec<i64>,
    },
}

/// A streaming table writer: rows go to a temporary file that replaces `path` on
/// [`TimeSeriesWriter::finish`]; dropped unfinished, it leaves nothing behind.
pub struct TimeSeriesWriter {
    path: PathBuf,
    tmp: crate::atomic::PendingFile,
    inner: Option<Inner>,
    columns: usize,
    rows: usize,
    metadata: BTreeMap<String, String>,
}

impl std::fmt::Debug for TimeSeriesWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TimeSeriesWriter")
            .field("path", &self.path)
            .field("rows", &self.rows)
            .finish()
    }
}

impl TimeSeriesWriter {
    /// Start writing `columns` to `path` (format by extension), with key-value `metadata` (stored
    /// in the Parquet footer and in the sidecar JSON); Parquet columns are `DOUBLE`, in row
    /// groups of [`ROW_GROUP_ROWS`] rows.
    pub fn create(
        path: &Path,
        columns: &[String],
        metadata: BTreeMap<String, String>,
    ) -> Result<TimeSeriesWriter, TimeSeriesError> {
        let types = vec![ColumnType::Double; columns.len()];
        Self::open(path, columns, &types, ROW_GROUP_ROWS, metadata)
    }

    /// [`Self::create`] with the Parquet storage of each column (`types`, one per column) and
    /// row groups of about [`TYPED_GROUP_BYTES`] of gathered values (at least
    /// [`ROW_GROUP_ROWS`] rows): the writer for large tables of narrow values.
    pub fn create_typed(
        path: &Path,
        columns: &[String],
        types: &[ColumnType],
        metadata: BTreeMap<String, String>,
    ) -> Result<TimeSeriesWriter, TimeSeriesError> {
        if types.len() != columns.len() {
            return Err(TimeSeriesError::Content {
                path: path.display().to_string(),
                reason: format!("{} column types for {} columns", types.len(), columns.len()),
            });
        }
        let rows =
            (TYPED_GROUP_BYTES / (8 * columns.len().max(1))).max(ROW_GROUP_ROWS) / 1024 * 1024;
        Self::open(path, columns, types, rows, metadata)
    }

    fn open(
        path: &Path,
        columns: &[String],
        types: &[ColumnType],
        group_capacity: usize,
        metadata: BTreeMap<String, String>,
    ) -> Result<TimeSeriesWriter, TimeSeriesError> {
        let format = Format::of(path, Role::Output)?;
        let p = path.display().to_string();
        let io = |error| TimeSeriesError::Io {
            path: p.clone(),
            error,
        };
        let tmp = crate::atomic::PendingFile::beside(path).map_err(io)?;
        let file = tmp.reopen().map_err(io)?;
        let out = BufWriter::new(file);
        let inner = match format {
            Format::Csv => {
                let mut w = csv::Writer::from_writer(out);
                w.write_record(columns)
                    .map_err(|error| TimeSeriesError::Csv {
                        path: p.clone(),
                        error,
                    })?;
                Inner::Csv(w)
            }
            Format::Parquet => {
                let pq = |error| TimeSeriesError::Parquet {
                    path: p.clone(),
                    error,
                };
                let fields = columns
                    .iter()
                    .zip(types)
                    .map(|(c, t)| {
                        Type::primitive_type_builder(c, t.physical())
                            .with_repetition(Repetition::REQUIRED)
                            .build()
                            .map(Arc::new)
                    })
                    .collect::<Result<Vec<_>, _>>()
                    .map_err(pq)?;
                let schema = Type::group_type_builder("rotorstate")
                    .with_fields(fields)
                    .build()
                    .map_err(pq)?;
                let kv = metadata
                    .iter()
                    .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
                    .collect();
                let props = WriterProperties::builder()
                    .set_key_value_metadata(Some(kv))
                    .set_dictionary_enabled(false)
                    .set_statistics_enabled(EnabledStatistics::Chunk)
                    .build();
                let writer = SerializedFileWriter::new(out, Arc::new(schema), Arc::new(props))
                    .map_err(pq)?;
                let stride = group_capacity + 8;
                Inner::Parquet {
                    writer,
                    group: vec![0.0; stride * columns.len()],
                    group_rows: 0,
                    group_capacity,
                    stride,
                    types: types.to_vec(),
                    names: columns.to_vec(),
                    floats: Vec::new(),
                    ints: Vec::new(),
                }
            }
        };
        Ok(TimeSeriesWriter {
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

    fn flush_row_group(&mut self) -> Result<(), TimeSeriesError> {
        let p = self.path.display().to_string();
        let first_row = self.rows;
        if let Some(Inner::Parquet {
            writer,
            group,
            group_rows,
            stride,
            types,
            names,
            floats,
            ints,
            ..
        }) = &mut self.inner
        {
            let rows = *group_rows;
            if rows == 0 {
                return Ok(());
            }
            let pq = |error| TimeSeriesError::Parquet {
                path: p.clone(),
                error,
            };
            let mut rg = writer.next_row_group().map_err(pq)?;
            let mut i = 0;
            while let Some(mut col) = rg.next_column().map_err(pq)? {
                let values = &group[i * *stride..i * *stride + rows];
                let inexact = |row: usize, what: &str| TimeSeriesError::Content {
                    path: p.clone(),
                    reason: format!(
                        "column {} row {}: {} is not exactly {what}",
                        names[i],
                        first_row - rows + row,
                        values[row]
                    ),
                };
                match types[i] {
                    ColumnType::Double => {
                        col.typed::<DoubleType>()
                            .write_batch(values, None, None)
                            .map_err(pq)?;
                    }
                    ColumnType::Float => {
                        floats.clear();
                        floats.extend(values.iter().map(|&v| v as f32));
                        if let Some(row) = values.iter().zip(floats.iter()).position(|(&v, &f)| {
                            f64::from(f).to_bits() != v.to_bits() && !v.is_nan()
                        }) {
                            return Err(inexact(row, "a FLOAT (f32)"));
                        }
                        col.typed::<FloatType>()
                            .write_batch(floats, None, None)
                            .map_err(pq)?;
                    }
                    ColumnType::Int64 => {
                        ints.clear();
                        ints.extend(values.iter().map(|&v| v as i64));
                        if let Some(row) = values.iter().zip(ints.iter()).position(|(&v, &n)| {
                            (n as f64).to_bits() != v.to_bits() || n.unsigned_abs() > 1 << 53
                        }) {
                            return Err(inexact(row, "an integer within ±2^53"));
                        }
                        col.typed::<Int64Type>()
                            .write_batch(ints, None, None)
                            .map_err(pq)?;
                    }
                }
                col.close().map_err(pq)?;
                i += 1;
            }
            rg.close().map_err(pq)?;
            *group_rows = 0;
        }
        Ok(())
    }

    /// Write one row.
    pub fn write(&mut self, row: &[f64]) -> Result<(), TimeSeriesError> {
        if row.len() != self.columns {
            return Err(TimeSeriesError::Content {
                path: self.path.display().to_string(),
                reason: format!("a row of {} values for {} columns", row.len(), self.columns),
            });
        }
        let p = self.path.display().to_string();
        let full = match self.inner.as_mut() {
            Some(Inner::Csv(w)) => {
                let mut buf = ryu_free_record(row);
                w.write_record(buf.drain(..))
                    .map_err(|error| TimeSeriesError::Csv { path: p, error })?;
                false
            }
            Some(Inner::Parquet {
                group,
                group_rows,
                group_capacity,
                stride,
                ..
            }) => {
                for (c, v) in row.iter().enumerate() {
                    group[c * *stride + *group_rows] = *v;
                }
                *group_rows += 1;
                *group_rows >= *group_capacity
            }
            None => false,
        };
        self.rows += 1;
        if full {
            self.flush_row_group()?;
        }
        Ok(())
    }

    /// Write `rows.len() / width` rows given row-major (`width` values each, the table's
    /// columns): Parquet copies such a block (those of [`rotorstate::sim::Simulation::run`])
    /// column by column into the row group being gathered; CSV writes the rows one by one.
    pub fn write_rows(&mut self, rows: &[f64], width: usize) -> Result<(), TimeSeriesError> {
        if width != self.columns || rows.len() % width.max(1) != 0 {
            return Err(TimeSeriesError::Content {
                path: self.path.display().to_string(),
                reason: format!(
                    "{} values in rows of {width} for {} columns",
                    rows.len(),
                    self.columns
                ),
            });
        }
        if !matches!(self.inner, Some(Inner::Parquet { .. })) {
            for row in rows.chunks_exact(width) {
                self.write(row)?;
            }
            return Ok(());
        }
        let mut rest = rows;
        while !rest.is_empty() {
            let full = match self.inner.as_mut() {
                Some(Inner::Parquet {
                    group,
                    group_rows,
                    group_capacity,
                    stride,
                    ..
                }) => {
                    let take = (*group_capacity - *group_rows).min(rest.len() / width);
                    let (now, later) = rest.split_at(take * width);
                    // Column by column: the block is in cache, each column is written in
                    // sequence.
                    let r0 = *group_rows;
                    for (c, col) in group.chunks_exact_mut(*stride).enumerate() {
                        for (g, row) in col[r0..r0 + take].iter_mut().zip(now.chunks_exact(width)) {
                            *g = row[c];
                        }
                    }
                    *group_rows += take;
                    self.rows += take;
                    rest = later;
                    *group_rows >= *group_capacity
                }
                _ => unreachable!("checked above"),
            };
            if full {
                self.flush_row_group()?;
            }
        }
        Ok(())
    }

    /// Finish: flush, close, move the file into place, write the sidecar `<file>.json` (the
    /// metadata plus `rows` and `data_file`, atomically too).
    pub fn finish(self) -> Result<(), TimeSeriesError> {
        self.finish_with(BTreeMap::new())
    }

    /// [`Self::finish`], adding metadata known only at the end (a run summary) to the Parquet
    /// footer and the sidecar.
    pub fn finish_with(mut self, extra: BTreeMap<String, String>) -> Result<(), TimeSeriesError> {
        self.flush_row_group()?;
        if let Some(Inner::Parquet { writer, .. }) = &mut self.inner {
            for (k, v) in &extra {
                writer.append_key_value_metadata(KeyValue::new(k.clone(), v.clone()));
            }
        }
        self.metadata.extend(extra);
        let p = self.path.display().to_string();
        let io = |error| TimeSeriesError::Io {
            path: p.clone(),
            error,
        };
        match self.inner.take() {
            Some(Inner::Csv(mut w)) => {
                w.flush().map_err(io)?;
                let out = w.into_inner().map_err(|e| io(e.into_error()))?;
                out.into_inner()
                    .map_err(|e| io(e.into_error()))?
                    .sync_all()
                    .map_err(io)?;
            }
            Some(Inner::Parquet { writer, .. }) => {
                let out = writer
                    .into_inner()
                    .map_err(|error| TimeSeriesError::Parquet {
                        path: p.clone(),
                        error,
                    })?;
                out.into_inner()
                    .map_err(|e| io(e.into_error()))?
                    .sync_all()
                    .map_err(io)?;
            }
            None => {}
        }
        self.tmp.commit().map_err(io)?;
        write_sidecar(&self.path, &self.metadata, self.rows as u64)
    }
}

/// Write the sidecar `<file>.json` of a table at `path` (atomically): the key-value `metadata`
/// (values that are JSON text stored as JSON, others as strings), `rows` and `data_file`.
pub(crate) fn write_sidecar(
    path: &Path,
    metadata: &BTreeMap<String, String>,
    rows: u64,
) -> Result<(), TimeSeriesError> {
    let io = |error| TimeSeriesError::Io {
        path: path.display().to_string(),
        error,
    };
    let mut side: BTreeMap<String, serde_json::Value> = metadata
        .iter()
        .map(|(k, v)| {
            let v =
                serde_json::from_str(v).unwrap_or_else(|_| serde_json::Value::String(v.clone()));
            (k.clone(), v)
        })
        .collect();
    side.insert("rows".into(), rows.into());
    side.insert(
        "data_file".into(),
        path.file_name()
            .map(|f| f.to_string_lossy().to_string())
            .unwrap_or_default()
            .into(),
    );
    let json = serde_json::to_string_pretty(&side).map_err(|e| io(e.into()))?;
    crate::write_atomically(&sidecar_path(path), |w| w.write_all(json.as_bytes())).map_err(io)
}

/// Shortest round-trip text of each value (`f64`'s `Display` is exact and round-trips).
fn ryu_free_record(row: &[f64]) -> Vec<String> {
    row.iter().map(|v| format!("{v}")).collect()
}

impl SampleSink for TimeSeriesWriter {
    fn write_row(&mut self, row: &[f64]) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        self.write(row).map_err(|e| Box::new(e) as _)
    }
    fn write_rows(
        &mut self,
        rows: &[f64],
        width: usize,
    ) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        TimeSeriesWriter::write_rows(self, rows, width).map_err(|e| Box::new(e) as _)
    }
}

/// A table read back: columns by name, values column-major, and its metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeSeries {
    /// Column names.
    pub columns: Vec<String>,
    /// Values, one vector per column.
    pub data: Vec<Vec<f64>>,
    /// Key-value metadata (Parquet footer, or the sidecar JSON of a CSV file; empty if none).
    pub metadata: BTreeMap<String, String>,
}

impl TimeSeries {
    /// A column by name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns
            .iter()
            .position(|c| c == name)
            .map(|i| self.data[i].as_slice())
    }
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.data.first().map(|c| c.len()).unwrap_or(0)
    }
}

/// Read a CSV or Parquet table of numbers (format by extension). Special files are refused and
/// sizes claimed inside the file are checked against its real size before anything is
/// allocated from them (Parquet: see `parquet_read`); a CSV table's sidecar `<file>.json`, when
/// present, gives its metadata.
pub fn read_time_series(path: &Path) -> Result<TimeSeries, TimeSeriesError> {
    match Format::of(path, Role::Input)? {
        Format::Csv => {
            // One CSV reader for the whole crate: numbers checked, lines named in errors.
            let table = crate::table::read_table(path)?;
            Ok(TimeSeries {
                columns: table.names,
                data: table.columns,
                metadata: read_sidecar(path)?,
            })
        }
        Format::Parquet => crate::parquet_read::read_parquet(path),
    }
}

/// The sidecar metadata of a table (empty when there is none): string values as they are,
/// others as JSON text.
fn read_sidecar(path: &Path) -> Result<BTreeMap<String, String>, TimeSeriesError> {
    let side = sidecar_path(path);
    let text = match crate::input::read_input_text(&side, crate::input::TEXT_LIMIT, "a sidecar") {
        Ok(text) => text,
        Err(crate::input::InputError::Io {
            kind: std::io::ErrorKind::NotFound,
            ..
        }) => return Ok(BTreeMap::new()),
        Err(e) => return Err(e.into()),
    };
    let map: BTreeMap<String, serde_json::Value> =
        serde_json::from_str(&text).map_err(|e| TimeSeriesError::Content {
            path: side.display().to_string(),
            reason: format!("not the JSON object of a table's metadata: {e}"),
        })?;
    Ok(map
        .into_iter()
        .map(|(k, v)| {
            let s = match v {
                serde_json::Value::String(s) => s,
                other => other.to_string(),
            };
            (k, s)
        })
        .collect())
}

/// Read an individual-pitch time series from a CSV file for a `[[pitch]] kind = "file"` input:
/// a `time_s` column (uniformly spaced from 0) and either one `pitch_rad` column or
/// `b1_pitch_rad`, `b2_pitch_rad`, … per blade. The rate is `1/Δt` of `time_s`.
pub fn read_pitch_csv(path: &Path) -> Result<PitchSeries, TimeSeriesError> {
    let p = path.display().to_string();
    let bad = |reason: String| TimeSeriesError::Content {
        path: p.clone(),
        reason,
    };
    // A quick check that it is text with a header before the full read (a special file is
    // refused, and no more than the file's size is read).
    let (f, _) = crate::input::bounded_input(path)?;
    let mut first = String::new();
    // A header line is short: the first 64 KiB say whether this is one.
    BufReader::new(std::io::Read::take(f, 64 << 10))
        .read_line(&mut first)
        .map_err(|error| TimeSeriesError::Io {
            path: p.clone(),
            error,
        })?;
    if !first.contains("time_s") {
        return Err(bad(
            "the first line must be a header with a time_s column".into()
        ));
    }
    let table = read_time_series(path)?;
    let time = table
        .column("time_s")
        .ok_or_else(|| bad("no time_s column".into()))?;
    if time.len() < 2 {
        return Err(bad(format!(
            "{} rows; a pitch series needs at least 2",
            time.len()
        )));
    }
    let dt = time[1] - time[0];
    if dt.is_nan() || dt <= 0.0 || time[0].abs() > 1e-9 * dt.max(1e-300) {
        return Err(bad("time_s must start at 0 and increase".into()));
    }
    for (i, w) in time.windows(2).enumerate() {
        if ((w[1] - w[0]) - dt).abs() > 1e-6 * dt {
            return Err(bad(format!(
                "time_s is not uniformly spaced: step {} is {} s, the first is {dt} s",
                i + 1,
                w[1] - w[0]
            )));
        }
    }
    let columns: Vec<Vec<f64>> = if let Some(c) = table.column("pitch_rad") {
        vec![c.to_vec()]
    } else {
        let mut cols = Vec::new();
        while let Some(c) = table.column(&format!("b{}_pitch_rad", cols.len() + 1)) {
            cols.push(c.to_vec());
        }
        if cols.is_empty() {
            return Err(bad("no pitch_rad or b1_pitch_rad column".into()));
        }
        cols
    };
    let rate = 1.0 / ((time[time.len() - 1] - time[0]) / (time.len() - 1) as f64);
    Ok(PitchSeries { rate, columns })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(path: &Path, rows: usize) {
        let cols: Vec<String> = ["time_s", "a", "b"].iter().map(|s| s.to_string()).collect();
        let mut meta = BTreeMap::new();
        meta.insert("rotorstate.seed".to_string(), "7".to_string());
        let mut w = TimeSeriesWriter::create(path, &cols, meta).unwrap();
        for i in 0..rows {
            let t = i as f64 * 0.001;
            w.write(&[t, (t * 3.0).sin(), 1.0 / 3.0 + i as f64])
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
            let t = read_time_series(&path).unwrap();
            assert_eq!(t.columns, ["time_s", "a", "b"]);
            assert_eq!(t.rows(), rows);
            for i in [0, 5, ROW_GROUP_ROWS, rows - 1] {
                let ti = i as f64 * 0.001;
                assert_eq!(
                    t.column("a").unwrap()[i].to_bits(),
                    (ti * 3.0).sin().to_bits()
                );
                assert_eq!(
                    t.column("b").unwrap()[i].to_bits(),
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
            let mut w = TimeSeriesWriter::create(&one, &cols, BTreeMap::new()).unwrap();
            for row in data.chunks_exact(3) {
                w.write(row).unwrap();
            }
            w.finish().unwrap();
            let blocks = dir.path().join(format!("blocks.{ext}"));
            let mut w = TimeSeriesWriter::create(&blocks, &cols, BTreeMap::new()).unwrap();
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
        let mut w = TimeSeriesWriter::create_typed(&typed, &cols, &types, BTreeMap::new()).unwrap();
        w.write_rows(&data, 3).unwrap();
        w.finish().unwrap();
        let plain = dir.path().join("plain.parquet");
        let mut w = TimeSeriesWriter::create(&plain, &cols, BTreeMap::new()).unwrap();
        w.write_rows(&data, 3).unwrap();
        w.finish().unwrap();
        let t = read_time_series(&typed).unwrap();
        assert_eq!(t.rows(), rows);
        for (i, row) in data.chunks_exact(3).enumerate() {
            for (c, v) in row.iter().enumerate() {
                assert_eq!(t.data[c][i].to_bits(), v.to_bits(), "row {i} column {c}");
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
            let mut w =
                TimeSeriesWriter::create_typed(&path, &cols, &types, BTreeMap::new()).unwrap();
            w.write(&[0.0, 0.0, 0.0]).unwrap();
            w.write(&bad).unwrap();
            let e = w.finish().unwrap_err().to_string();
            assert!(e.contains(what), "{e}");
            assert!(!path.exists());
        }
        assert!(
            TimeSeriesWriter::create_typed(&typed, &cols, &types[..2], BTreeMap::new()).is_err()
        );
    }

    #[test]
    fn an_unfinished_writer_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.parquet");
        {
            let mut w =
                TimeSeriesWriter::create(&path, &["t".to_string()], BTreeMap::new()).unwrap();
            w.write(&[1.0]).unwrap();
        }
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        assert!(TimeSeriesWriter::create(&dir.path().join("x.txt"), &[], BTreeMap::new()).is_err());
    }

    #[test]
    fn pitch_csv_gives_the_rate_and_columns() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.csv");
        let mut text = String::from("time_s,b1_pitch_rad,b2_pitch_rad,b3_pitch_rad\n");
        for i in 0..11 {
            text.push_str(&format!(
                "{},{},0.1,0.2\n",
                i as f64 / 500.0,
                i as f64 * 0.001
            ));
        }
        std::fs::write(&path, text).unwrap();
        let s = read_pitch_csv(&path).unwrap();
        assert!((s.rate - 500.0).abs() < 1e-9);
        assert_eq!(s.columns.len(), 3);
        std::fs::write(&path, "time_s,pitch_rad\n0,0.1\n0.001,0.1\n0.003,0.1\n").unwrap();
        assert_eq!(
            read_pitch_csv(&path).unwrap_err().to_string(),
            format!(
                "{}: time_s is not uniformly spaced: step 2 is 0.002 s, the first is 0.001 s",
                path.display()
            )
        );
    }
}

//! The Parquet side of the [`super::RecordWriter`]: row groups gathered as the bytes of their
//! pages and written, on a writer thread, with the parquet crate's page writer, one `PLAIN` data page per column
//! chunk (version-1, uncompressed, `REQUIRED`: no levels), so that a value is copied once on
//! its way from the caller's row to the file (into the row group, which is the page), and the
//! chunk's min/max statistics come from one pass over the column (BENCHMARKS.md, "Writing
//! speed"). The footer is the parquet crate's ([`ParquetMetaDataWriter`]).
//!
//! The row group is one buffer: column `c`'s bytes at `[c·stride, c·stride + 8·rows)`, with
//! `stride` one cache line more than the capacity (a power-of-two distance would put every
//! column in the same cache sets while a block of rows is taken apart); `DOUBLE` values are
//! stored as their little-endian bytes, which is the page. Narrow columns (`FLOAT`, `INT64`)
//! are converted at the flush, each value checked to be exact.

use std::fs::File;
use std::io::Write;
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::sync::Arc;
use std::thread::JoinHandle;

use bytes::Bytes;
use parquet::basic::{Encoding, Repetition, Type as PhysicalType};
use parquet::column::page::{CompressedPage, Page, PageWriter};
use parquet::errors::ParquetError;
use parquet::file::metadata::{
    ColumnChunkMetaData, FileMetaData, KeyValue, ParquetMetaData, ParquetMetaDataWriter,
    RowGroupMetaData,
};
use parquet::file::statistics::Statistics;
use parquet::file::writer::{SerializedPageWriter, TrackedWrite};
use parquet::schema::types::{ColumnDescPtr, SchemaDescPtr, SchemaDescriptor, Type};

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
    pub(crate) fn physical(self) -> PhysicalType {
        match self {
            ColumnType::Double => PhysicalType::DOUBLE,
            ColumnType::Float => PhysicalType::FLOAT,
            ColumnType::Int64 => PhysicalType::INT64,
        }
    }
}

/// Bytes between the ends of two columns' room in the row-group buffer (one cache line).
const PAD: usize = 64;

/// Why a row group could not be written: the parquet crate's error, or a value a narrow
/// column cannot hold exactly (its column, row, value and the type).
#[derive(Debug)]
pub(crate) enum PageError {
    /// Encoding or writing failed.
    Parquet(ParquetError),
    /// `column {name} row {row}: {value} is not exactly {what}`.
    Inexact(String),
}

impl From<ParquetError> for PageError {
    fn from(e: ParquetError) -> Self {
        PageError::Parquet(e)
    }
}

/// A Parquet file being written row group by row group: the caller gathers rows into one
/// buffer while a writer thread writes the previous row group from another (two buffers in
/// turn), so that the simulation and the file's writing overlap.
pub(crate) struct ParquetPages {
    /// The row group being gathered (see the module documentation).
    buf: Vec<u8>,
    /// Bytes between two columns of `buf`.
    stride: usize,
    /// Columns.
    width: usize,
    /// Rows in `buf`.
    rows: usize,
    /// Rows per row group.
    capacity: usize,
    /// Row-group buffers made so far (at most 2).
    made: usize,
    /// Full row groups to the writer thread.
    to_writer: Option<SyncSender<Group>>,
    /// Buffers back from the writer thread.
    spare: Receiver<Vec<u8>>,
    /// The writer thread: its sink, or the first error.
    thread: Option<JoinHandle<Result<PageSink, PageError>>>,
}

/// A full row group handed to the writer thread.
struct Group {
    buf: Vec<u8>,
    rows: usize,
    first_row: usize,
}

/// The writer thread's side: the file, the schema and the row groups written.
struct PageSink {
    out: TrackedWrite<File>,
    schema: SchemaDescPtr,
    types: Vec<ColumnType>,
    names: Vec<String>,
    stride: usize,
    /// Scratch for the pages of narrow columns.
    narrow: Vec<u8>,
    /// The row groups written, for the footer.
    groups: Vec<RowGroupMetaData>,
}

impl ParquetPages {
    /// Start a file with the Parquet magic, for `REQUIRED` columns `names` of storage `types`,
    /// and its writer thread.
    pub(crate) fn new(
        file: File,
        names: &[String],
        types: &[ColumnType],
        capacity: usize,
    ) -> Result<ParquetPages, ParquetError> {
        let fields = names
            .iter()
            .zip(types)
            .map(|(c, t)| {
                Type::primitive_type_builder(c, t.physical())
                    .with_repetition(Repetition::REQUIRED)
                    .build()
                    .map(Arc::new)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let root = Type::group_type_builder("rotorstate")
            .with_fields(fields)
            .build()?;
        let mut out = TrackedWrite::new(file);
        out.write_all(b"PAR1")?;
        let stride = 8 * capacity + PAD;
        let sink = PageSink {
            out,
            schema: Arc::new(SchemaDescriptor::new(Arc::new(root))),
            types: types.to_vec(),
            names: names.to_vec(),
            stride,
            narrow: Vec::new(),
            groups: Vec::new(),
        };
        let (to_writer, groups) = sync_channel::<Group>(1);
        let (back, spare) = sync_channel::<Vec<u8>>(2);
        let thread = std::thread::Builder::new()
            .name("rotorstate-parquet".into())
            .spawn(move || {
                let mut sink = sink;
                for g in groups {
                    let buf = sink.write_group(g)?;
                    // The gatherer may be gone (an unfinished writer): nothing to give back.
                    let _ = back.send(buf);
                }
                Ok(sink)
            })
            .map_err(|e| ParquetError::External(Box::new(e)))?;
        Ok(ParquetPages {
            buf: vec![0; stride * names.len()],
            stride,
            width: names.len(),
            rows: 0,
            capacity,
            made: 1,
            to_writer: Some(to_writer),
            spare,
            thread: Some(thread),
        })
    }

    /// Rows gathered in the row group not yet handed over.
    pub(crate) fn rows(&self) -> usize {
        self.rows
    }

    /// Rows the row group being gathered can still take.
    pub(crate) fn room(&self) -> usize {
        self.capacity - self.rows
    }

    /// Gather `rows` (row-major, `width` values each, at most [`Self::room`] rows) column by
    /// column: the block is in cache, each column is written in sequence.
    pub(crate) fn gather_rows(&mut self, rows: &[f64], width: usize) {
        let at = 8 * self.rows;
        let n = rows.len() / width.max(1);
        for (c, col) in self.buf.chunks_exact_mut(self.stride).enumerate() {
            let dst = &mut col[at..at + 8 * n];
            for (d, row) in dst.chunks_exact_mut(8).zip(rows.chunks_exact(width)) {
                d.copy_from_slice(&row[c].to_le_bytes());
            }
        }
        self.rows += n;
    }

    /// Gather `n` rows given column by column (`columns[c][from..from + n]`, at most
    /// [`Self::room`] rows).
    pub(crate) fn gather_columns(&mut self, columns: &[&[f64]], from: usize, n: usize) {
        let at = 8 * self.rows;
        for (col, src) in self.buf.chunks_exact_mut(self.stride).zip(columns) {
            let dst = &mut col[at..at + 8 * n];
            for (d, v) in dst.chunks_exact_mut(8).zip(&src[from..from + n]) {
                d.copy_from_slice(&v.to_le_bytes());
            }
        }
        self.rows += n;
    }

    /// Hand the gathered rows to the writer thread as one row group and take an empty buffer
    /// (a new one, or one the thread has written); `first_row` (the table row of its first
    /// row) names rows in messages. The thread's first error comes back here or at
    /// [`Self::finish`].
    pub(crate) fn flush(&mut self, first_row: usize) -> Result<(), PageError> {
        if self.rows == 0 {
            return Ok(());
        }
        let group = Group {
            buf: std::mem::take(&mut self.buf),
            rows: self.rows,
            first_row,
        };
        self.rows = 0;
        let sent = self.to_writer.as_ref().map(|t| t.send(group).is_ok());
        if sent != Some(true) {
            return Err(self.stop());
        }
        self.buf = match self.spare.try_recv() {
            Ok(b) => b,
            Err(_) if self.made < 2 => {
                self.made += 1;
                vec![0; self.stride * self.width]
            }
            Err(_) => match self.spare.recv() {
                Ok(b) => b,
                Err(_) => return Err(self.stop()),
            },
        };
        Ok(())
    }

    /// The writer thread's error, once it has stopped.
    fn stop(&mut self) -> PageError {
        self.to_writer = None;
        match self.join() {
            Err(e) => e,
            Ok(_) => PageError::Parquet(ParquetError::General(
                "the writer thread stopped early".into(),
            )),
        }
    }

    fn join(&mut self) -> Result<PageSink, PageError> {
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(result)) => result,
            Some(Err(_)) => Err(PageError::Parquet(ParquetError::General(
                "the writer thread panicked".into(),
            ))),
            None => Err(PageError::Parquet(ParquetError::General(
                "the writer thread is gone".into(),
            ))),
        }
    }

    /// Write the last row group and the footer (`rows` in all, the key-value metadata), and
    /// hand back the file.
    pub(crate) fn finish(
        mut self,
        first_row: usize,
        rows: usize,
        key_values: Vec<KeyValue>,
    ) -> Result<File, PageError> {
        self.flush(first_row)?;
        self.to_writer = None;
        let sink = self.join()?;
        Ok(sink.finish(rows, key_values)?)
    }
}

impl PageSink {
    /// Write one row group, and give its buffer back.
    fn write_group(&mut self, g: Group) -> Result<Vec<u8>, PageError> {
        let rows = g.rows;
        let start = self.out.bytes_written() as i64;
        let whole = Bytes::from(g.buf);
        let mut chunks = Vec::with_capacity(self.names.len());
        let cols = self.schema.columns().to_vec();
        for (c, descr) in cols.iter().enumerate() {
            let bytes = whole.slice(c * self.stride..c * self.stride + 8 * rows);
            let (page, stats) = match self.types[c] {
                ColumnType::Double => {
                    let stats = double_statistics(&bytes);
                    (bytes, stats)
                }
                ColumnType::Float => self.float_page(&bytes, c, g.first_row)?,
                ColumnType::Int64 => self.int_page(&bytes, c, g.first_row)?,
            };
            chunks.push(write_chunk(&mut self.out, descr, page, rows, stats)?);
        }
        let total: i64 = chunks.iter().map(|c| c.uncompressed_size()).sum();
        let group = RowGroupMetaData::builder(self.schema.clone())
            .set_num_rows(rows as i64)
            .set_total_byte_size(total)
            .set_column_metadata(chunks)
            .set_file_offset(start)
            .set_ordinal(self.groups.len() as i32)
            .build()?;
        self.groups.push(group);
        Ok(reclaim(whole, self.stride * self.names.len()))
    }

    /// The `FLOAT` page of column `c` from its `f64` bytes, or the first value that is not
    /// exactly an `f32`.
    fn float_page(
        &mut self,
        bytes: &[u8],
        c: usize,
        first_row: usize,
    ) -> Result<(Bytes, Option<Statistics>), PageError> {
        let mut out = std::mem::take(&mut self.narrow);
        out.clear();
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for (row, b) in bytes.chunks_exact(8).enumerate() {
            let v = f64::from_le_bytes(b.try_into().unwrap_or_default());
            let f = v as f32;
            if f64::from(f).to_bits() != v.to_bits() && !v.is_nan() {
                return Err(self.inexact(c, first_row + row, v, "a FLOAT (f32)"));
            }
            lo = lo.min(f);
            hi = hi.max(f);
            out.extend_from_slice(&f.to_le_bytes());
        }
        let stats = (lo <= hi).then(|| {
            let (lo, hi) = signed_zeros(f64::from(lo), f64::from(hi));
            Statistics::new(Some(lo as f32), Some(hi as f32), None, Some(0), false)
        });
        Ok((Bytes::from(out), stats))
    }

    /// The `INT64` page of column `c` from its `f64` bytes, or the first value that is not an
    /// integer within ±2⁵³.
    fn int_page(
        &mut self,
        bytes: &[u8],
        c: usize,
        first_row: usize,
    ) -> Result<(Bytes, Option<Statistics>), PageError> {
        let mut out = std::mem::take(&mut self.narrow);
        out.clear();
        let (mut lo, mut hi) = (i64::MAX, i64::MIN);
        for (row, b) in bytes.chunks_exact(8).enumerate() {
            let v = f64::from_le_bytes(b.try_into().unwrap_or_default());
            let n = v as i64;
            if (n as f64).to_bits() != v.to_bits() || n.unsigned_abs() > 1 << 53 {
                return Err(self.inexact(c, first_row + row, v, "an integer within ±2^53"));
            }
            lo = lo.min(n);
            hi = hi.max(n);
            out.extend_from_slice(&n.to_le_bytes());
        }
        let stats = (lo <= hi).then(|| Statistics::new(Some(lo), Some(hi), None, Some(0), false));
        Ok((Bytes::from(out), stats))
    }

    fn inexact(&self, c: usize, row: usize, value: f64, what: &str) -> PageError {
        PageError::Inexact(format!(
            "column {} row {row}: {value} is not exactly {what}",
            self.names[c]
        ))
    }

    /// Write the footer (`rows` in all, the key-value metadata) and hand back the file.
    fn finish(mut self, rows: usize, key_values: Vec<KeyValue>) -> Result<File, ParquetError> {
        let file_meta = FileMetaData::new(
            1,
            rows as i64,
            Some(format!("rotorstate {}", env!("CARGO_PKG_VERSION"))),
            Some(key_values),
            self.schema.clone(),
            None,
        );
        let meta = ParquetMetaData::new(file_meta, std::mem::take(&mut self.groups));
        ParquetMetaDataWriter::new(&mut self.out, &meta).finish()?;
        self.out.flush()?;
        self.out.into_inner()
    }
}

/// Min and max of little-endian `f64` bytes, NaN left out (none if every value is NaN), with
/// Parquet's signed zeros ([`signed_zeros`]).
fn double_statistics(bytes: &[u8]) -> Option<Statistics> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for b in bytes.chunks_exact(8) {
        let v = f64::from_le_bytes(b.try_into().unwrap_or_default());
        // A NaN compares false and is left out; written as a select, the loop becomes the
        // processor's min/max instructions (`f64::min` keeps NaN rules that do not vectorise).
        lo = if v < lo { v } else { lo };
        hi = if v > hi { v } else { hi };
    }
    (lo <= hi).then(|| {
        let (lo, hi) = signed_zeros(lo, hi);
        Statistics::new(Some(lo), Some(hi), None, Some(0), false)
    })
}

/// The Parquet format's rule for floating-point statistics: a zero minimum is written `-0.0`
/// and a zero maximum `+0.0`, so that a reader skipping row groups by them never misses a zero
/// of either sign.
fn signed_zeros(lo: f64, hi: f64) -> (f64, f64) {
    (
        if lo == 0.0 { -0.0 } else { lo },
        if hi == 0.0 { 0.0 } else { hi },
    )
}

/// One column chunk of one `PLAIN` data page at the end of `out`, described for the footer.
fn write_chunk(
    out: &mut TrackedWrite<File>,
    column: &ColumnDescPtr,
    buf: Bytes,
    rows: usize,
    statistics: Option<Statistics>,
) -> Result<ColumnChunkMetaData, ParquetError> {
    let len = buf.len();
    let page = CompressedPage::new(
        Page::DataPage {
            buf,
            num_values: rows as u32,
            encoding: Encoding::PLAIN,
            def_level_encoding: Encoding::RLE,
            rep_level_encoding: Encoding::RLE,
            statistics: None,
        },
        len,
    );
    let mut pages = SerializedPageWriter::new(out);
    let spec = pages.write_page(page)?;
    let mut b = ColumnChunkMetaData::builder(column.clone())
        .set_encodings(vec![Encoding::PLAIN])
        .set_num_values(rows as i64)
        .set_total_compressed_size(spec.bytes_written as i64)
        .set_total_uncompressed_size(spec.bytes_written as i64)
        .set_data_page_offset(spec.offset as i64);
    if let Some(s) = statistics {
        b = b.set_statistics(s);
    }
    b.build()
}

/// The row-group buffer handed to the page writer back for reuse (its allocation, when no
/// page holds it any more; a new one otherwise), `len` bytes long.
fn reclaim(buf: Bytes, len: usize) -> Vec<u8> {
    let mut v: Vec<u8> = buf.try_into_mut().map(Vec::from).unwrap_or_default();
    v.resize(len, 0);
    v
}

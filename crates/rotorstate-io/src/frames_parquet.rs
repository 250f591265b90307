//! Decoded PCM frames straight to Parquet at the speed of the raw stream (docs/model.md §8,
//! the file layout and encodings in §11.1):
//! the writer of `rotorstate daq decode --out x.parquet`.
//!
//! The table is the one [`crate::record::RecordWriter`] would write from rows
//! `time_s, frame, ch1_v … chN_v` (volts of the data words, `V = −5 + code · 10/1024`), and
//! every reader reads the same `f64` values from it, bit for bit; only the storage differs:
//!
//! - `ch{i}_v` are `DOUBLE` columns **dictionary-encoded with the code table**: each column
//!   chunk starts with a dictionary page holding the volts of every code (`2^bits` entries,
//!   entry `k` = volts of code `k`), and its data page holds the codes themselves as the
//!   dictionary indices, bit-packed at the word size (10 bits for the PRDL). A reader gets
//!   volts (the dictionary does the scaling); the stored bytes are the codes, 1.25 bytes a
//!   word for the PRDL: the output is about the size of the raw stream.
//! - `frame` is `INT64` with `DELTA_BINARY_PACKED` (consecutive frames cost no bits; a gap
//!   costs a few bits in its block of 128), `time_s` is `DOUBLE` `PLAIN` (`frame / rate`).
//! - Chunk statistics (min/max) for `time_s` and `frame` only (row groups can be skipped by
//!   time); none for the data columns.
//! - Row groups of about [`FRAME_GROUP_BYTES`] of encoded codes, so that the footer (about
//!   600 bytes a column chunk, held until the end) stays small, and memory is the one row
//!   group being gathered: the codes are bit-packed as the frames arrive (8 frames at a time,
//!   column by column) into one reused page buffer per column; no row of `f64` is ever built.
//!
//! The file's key-value metadata states the scale (`rotorstate.daq.codes`: bits, volts per
//! code, offset), for a reader that wants the codes rather than the volts.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use bytes::Bytes;
use parquet::basic::{Encoding, PageType, Repetition, Type as PhysicalType};
use parquet::column::page::{CompressedPage, Page, PageWriter};
use parquet::errors::ParquetError;
use parquet::file::metadata::{
    ColumnChunkMetaData, FileMetaData, KeyValue, ParquetMetaData, ParquetMetaDataWriter,
    RowGroupMetaData,
};
use parquet::file::statistics::Statistics;
use parquet::file::writer::{SerializedPageWriter, TrackedWrite};
use parquet::schema::types::{SchemaDescPtr, SchemaDescriptor, Type};
use rotorstate::daq::{code_to_volts, Frame, FrameSink, VOLTS_PER_CODE};

use crate::record::RecordIoError;

/// Encoded codes gathered per row group, in bytes (the memory the writer holds, with one
/// `u64` frame index a row): 16 MiB is about 300 000 PRDL frames, 17 MB of raw stream.
pub const FRAME_GROUP_BYTES: usize = 16 << 20;
/// The widest data word stored as a code (the dictionary holds `2^bits` volts): the 10-bit
/// codes [`code_to_volts`] is defined for.
pub const MAX_CODE_BITS: u32 = 10;
/// Offset of the code-to-volts scale, V (`V = offset + code · VOLTS_PER_CODE`).
pub const VOLTS_OFFSET: f64 = -5.0;

/// Room kept before each data page's codes for its header (bit width and run header).
const HEAD: usize = 8;
/// Room after the codes for the 16-byte store of the last group of 8.
const TAIL: usize = 16;

/// A [`FrameSink`] that writes every frame it is given as a row of a Parquet table (see the
/// module documentation), to a temporary file that replaces `path` on
/// [`FrameParquetWriter::finish`]; dropped unfinished, it leaves nothing behind.
///
/// A write error is kept (a sink cannot return one): frames after it are ignored, and
/// [`FrameParquetWriter::check`] (call it after each chunk fed) or `finish` returns it.
pub struct FrameParquetWriter {
    path: PathBuf,
    tmp: crate::atomic::PendingFile,
    out: Option<TrackedWrite<File>>,
    schema: SchemaDescPtr,
    metadata: BTreeMap<String, String>,
    frame_rate: f64,
    data_words: usize,
    bits: usize,
    /// Rows per row group (a multiple of 8).
    group_capacity: usize,
    /// Codes of up to 8 frames, row-major (`staging[k·data_words + c]`: frame `k`, column `c`).
    staging: Vec<u16>,
    staged: usize,
    /// Frame index of each row of the group.
    index: Vec<u64>,
    /// One data page per data column: `HEAD` bytes of room, the packed codes, `TAIL` bytes.
    pages: Vec<Vec<u8>>,
    /// Bytes of packed codes in each page (after `HEAD`).
    packed: usize,
    /// The dictionary page: `PLAIN` volts of every code (shared by every column chunk).
    dictionary: Bytes,
    /// Scratch for the `time_s` and `frame` pages.
    scratch: Vec<u8>,
    row_groups: Vec<RowGroupMetaData>,
    rows: u64,
    error: Option<RecordIoError>,
}

impl std::fmt::Debug for FrameParquetWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FrameParquetWriter")
            .field("path", &self.path)
            .field("rows", &self.rows)
            .finish()
    }
}

impl FrameParquetWriter {
    /// Whether frames of `bits`-bit words can be stored as codes (`1..=MAX_CODE_BITS`).
    pub fn supports(bits: u32) -> bool {
        (1..=MAX_CODE_BITS).contains(&bits)
    }

    /// Start writing frames of `data_words` data words of `bits` bits each (at most
    /// [`MAX_CODE_BITS`]) at `frame_rate` frames/s to the Parquet file `path`, with key-value
    /// `metadata` (footer and sidecar `<file>.json`; the code scale is added).
    pub fn create(
        path: &Path,
        data_words: usize,
        bits: u32,
        frame_rate: f64,
        metadata: BTreeMap<String, String>,
    ) -> Result<FrameParquetWriter, RecordIoError> {
        let rows = (FRAME_GROUP_BYTES * 8 / (bits.max(1) as usize * data_words.max(1))).max(1024);
        Self::with_group_rows(
            path,
            data_words,
            bits,
            frame_rate,
            metadata,
            rows / 1024 * 1024,
        )
    }

    /// [`Self::create`] with row groups of `group_capacity` rows (a multiple of 8).
    fn with_group_rows(
        path: &Path,
        data_words: usize,
        bits: u32,
        frame_rate: f64,
        mut metadata: BTreeMap<String, String>,
        group_capacity: usize,
    ) -> Result<FrameParquetWriter, RecordIoError> {
        debug_assert!(group_capacity % 8 == 0 && group_capacity > 0);
        let p = path.display().to_string();
        let content = |reason: String| RecordIoError::Content {
            path: p.clone(),
            reason,
        };
        if !Self::supports(bits) {
            return Err(content(format!(
                "{bits}-bit words cannot be stored as codes (1 to {MAX_CODE_BITS} bits)"
            )));
        }
        if data_words == 0 || !(frame_rate > 0.0 && frame_rate.is_finite()) {
            return Err(content(format!(
                "{data_words} data words at {frame_rate} frames/s: need at least one word and a rate > 0"
            )));
        }
        let io = |error| RecordIoError::Io {
            path: p.clone(),
            error,
        };
        let pq = |error| RecordIoError::Parquet {
            path: p.clone(),
            error,
        };
        let schema = Arc::new(SchemaDescriptor::new(Arc::new(
            table_schema(data_words).map_err(pq)?,
        )));
        let tmp = crate::atomic::PendingFile::beside(path).map_err(io)?;
        let mut out = TrackedWrite::new(tmp.reopen().map_err(io)?);
        out.write_all(b"PAR1").map_err(io)?;
        let bits = bits as usize;
        let page_bytes = HEAD + group_capacity / 8 * bits + TAIL;
        let dictionary: Vec<u8> = (0..1u32 << bits)
            .flat_map(|k| code_to_volts(k as u16).to_le_bytes())
            .collect();
        metadata.insert(
            "rotorstate.daq.codes".into(),
            serde_json::json!({
                "columns": format!("ch1_v..ch{data_words}_v"),
                "bits": bits,
                "volts_per_code": VOLTS_PER_CODE,
                "offset_v": VOLTS_OFFSET,
                "storage": "DOUBLE volts, dictionary-encoded: dictionary entry k holds the volts of code k \
                            (offset_v + k * volts_per_code), so the data pages hold the codes",
            })
            .to_string(),
        );
        Ok(FrameParquetWriter {
            path: path.to_path_buf(),
            tmp,
            out: Some(out),
            schema,
            metadata,
            frame_rate,
            data_words,
            bits,
            group_capacity,
            staging: vec![0; 8 * data_words],
            staged: 0,
            index: Vec::with_capacity(group_capacity),
            pages: vec![vec![0; page_bytes]; data_words],
            packed: 0,
            dictionary: Bytes::from(dictionary),
            scratch: Vec::new(),
            row_groups: Vec::new(),
            rows: 0,
            error: None,
        })
    }

    /// Frames written so far (including those of the row group being gathered).
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// The first write error, if any (frames after it were ignored).
    pub fn check(&mut self) -> Result<(), RecordIoError> {
        match self.error.take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// Bit-pack the 8 staged frames of every column into its page (column by column: 8
    /// codes in `bits` bytes).
    fn pack_staged(&mut self) {
        let at = HEAD + self.packed;
        match self.bits {
            10 => pack_columns::<10>(&self.staging, &mut self.pages, at),
            9 => pack_columns::<9>(&self.staging, &mut self.pages, at),
            8 => pack_columns::<8>(&self.staging, &mut self.pages, at),
            7 => pack_columns::<7>(&self.staging, &mut self.pages, at),
            6 => pack_columns::<6>(&self.staging, &mut self.pages, at),
            5 => pack_columns::<5>(&self.staging, &mut self.pages, at),
            4 => pack_columns::<4>(&self.staging, &mut self.pages, at),
            3 => pack_columns::<3>(&self.staging, &mut self.pages, at),
            2 => pack_columns::<2>(&self.staging, &mut self.pages, at),
            _ => pack_columns::<1>(&self.staging, &mut self.pages, at),
        }
        self.packed += self.bits;
        self.staged = 0;
    }

    /// Write the gathered rows as one row group.
    fn flush_group(&mut self) -> Result<(), RecordIoError> {
        let rows = self.index.len();
        if rows == 0 {
            return Ok(());
        }
        if self.staged > 0 {
            // The last frames of the table: the group of 8 is padded with code 0, which the
            // page's value count leaves out.
            self.staging[self.staged * self.data_words..].fill(0);
            self.pack_staged();
        }
        let p = self.path.display().to_string();
        let pq = |error| RecordIoError::Parquet {
            path: p.clone(),
            error,
        };
        let out = self.out.as_mut().expect("open until finish");
        let start = out.bytes_written() as i64;
        let mut columns = Vec::with_capacity(self.data_words + 2);
        let cols = self.schema.columns();
        // time_s: PLAIN doubles, frame / rate.
        self.scratch.clear();
        let rate = self.frame_rate;
        let (mut t_min, mut t_max) = (f64::INFINITY, f64::NEG_INFINITY);
        for &k in &self.index {
            let t = k as f64 / rate;
            t_min = t_min.min(t);
            t_max = t_max.max(t);
            self.scratch.extend_from_slice(&t.to_le_bytes());
        }
        let whole = Bytes::from(std::mem::take(&mut self.scratch));
        let page = data_page(whole.clone(), rows, Encoding::PLAIN);
        let stats = Statistics::new(Some(t_min), Some(t_max), None, Some(0), false);
        columns.push(
            write_chunk(out, &cols[0], None, page, Encoding::PLAIN, Some(stats)).map_err(pq)?,
        );
        self.scratch = reclaim(whole, 0);
        // frame: DELTA_BINARY_PACKED.
        delta_binary_packed(&self.index, &mut self.scratch);
        let whole = Bytes::from(std::mem::take(&mut self.scratch));
        let page = data_page(whole.clone(), rows, Encoding::DELTA_BINARY_PACKED);
        let (f_min, f_max) = (self.index[0] as i64, self.index[rows - 1] as i64);
        let stats = Statistics::new(Some(f_min), Some(f_max), None, Some(0), false);
        columns.push(
            write_chunk(
                out,
                &cols[1],
                None,
                page,
                Encoding::DELTA_BINARY_PACKED,
                Some(stats),
            )
            .map_err(pq)?,
        );
        self.scratch = reclaim(whole, 0);
        // The data columns: the dictionary of volts, then the codes as its indices.
        let groups = rows.div_ceil(8);
        debug_assert_eq!(groups * self.bits, self.packed);
        for (c, page) in self.pages.iter_mut().enumerate() {
            let head = rle_bitpacked_header(self.bits as u8, groups);
            let first = HEAD - head.len();
            page[first..HEAD].copy_from_slice(&head);
            let whole = Bytes::from(std::mem::take(page));
            let body = whole.slice(first..HEAD + self.packed);
            let data = data_page(body, rows, Encoding::RLE_DICTIONARY);
            let dict = CompressedPage::new(
                Page::DictionaryPage {
                    buf: self.dictionary.clone(),
                    num_values: 1 << self.bits,
                    encoding: Encoding::PLAIN,
                    is_sorted: true,
                },
                self.dictionary.len(),
            );
            columns.push(
                write_chunk(
                    out,
                    &cols[c + 2],
                    Some(dict),
                    data,
                    Encoding::RLE_DICTIONARY,
                    None,
                )
                .map_err(pq)?,
            );
            *page = reclaim(whole, HEAD + self.group_capacity / 8 * self.bits + TAIL);
        }
        let total: i64 = columns.iter().map(|c| c.uncompressed_size()).sum();
        let group = RowGroupMetaData::builder(self.schema.clone())
            .set_num_rows(rows as i64)
            .set_total_byte_size(total)
            .set_column_metadata(columns)
            .set_file_offset(start)
            .set_ordinal(self.row_groups.len() as i32)
            .build()
            .map_err(pq)?;
        self.row_groups.push(group);
        self.index.clear();
        self.packed = 0;
        Ok(())
    }

    /// Finish: write the last row group and the footer (the metadata plus `extra`, known only
    /// at the end), close, move the file into place and write the sidecar `<file>.json`.
    pub fn finish(mut self, extra: BTreeMap<String, String>) -> Result<(), RecordIoError> {
        self.check()?;
        self.flush_group()?;
        self.metadata.extend(extra);
        let p = self.path.display().to_string();
        let pq = |error| RecordIoError::Parquet {
            path: p.clone(),
            error,
        };
        let io = |error| RecordIoError::Io {
            path: p.clone(),
            error,
        };
        let kv = self
            .metadata
            .iter()
            .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
            .collect();
        let file_meta = FileMetaData::new(
            1,
            self.rows as i64,
            Some(format!("rotorstate {}", env!("CARGO_PKG_VERSION"))),
            Some(kv),
            self.schema.clone(),
            None,
        );
        let meta = ParquetMetaData::new(file_meta, std::mem::take(&mut self.row_groups));
        let mut out = self.out.take().expect("open until finish");
        ParquetMetaDataWriter::new(&mut out, &meta)
            .finish()
            .map_err(pq)?;
        out.flush().map_err(io)?;
        out.into_inner().map_err(pq)?.sync_all().map_err(io)?;
        self.tmp.commit().map_err(io)?;
        crate::record::write_sidecar(&self.path, &self.metadata, self.rows)
    }
}

impl FrameSink for FrameParquetWriter {
    fn frame(&mut self, frame: &Frame<'_>) {
        // The data words are the last `data_words` of the frame (`Frame::data` without the
        // call: it is not inlined across crates, and this runs once a frame).
        let words = frame.words;
        let data = &words[words.len().saturating_sub(self.data_words)..];
        self.push(frame.index, data);
    }
}

impl FrameParquetWriter {
    /// One row: frame `index` and its data-word codes (`data_words` of them).
    fn push(&mut self, index: u64, codes: &[u32]) {
        if self.error.is_some() {
            return;
        }
        let w = self.data_words;
        debug_assert_eq!(codes.len(), w, "a frame of the format given to create");
        let row = &mut self.staging[self.staged * w..(self.staged + 1) * w];
        for (slot, &code) in row.iter_mut().zip(codes) {
            *slot = code as u16;
        }
        self.index.push(index);
        self.rows += 1;
        self.staged += 1;
        if self.staged == 8 {
            self.pack_staged();
        }
        if self.index.len() == self.group_capacity {
            if let Err(e) = self.flush_group() {
                self.error = Some(e);
            }
        }
    }
}

/// The schema: `time_s` (`DOUBLE`), `frame` (`INT64`), `ch1_v … ch{n}_v` (`DOUBLE`), required.
fn table_schema(data_words: usize) -> Result<Type, ParquetError> {
    let mut fields = vec![
        Type::primitive_type_builder("time_s", PhysicalType::DOUBLE)
            .with_repetition(Repetition::REQUIRED)
            .build()?,
        Type::primitive_type_builder("frame", PhysicalType::INT64)
            .with_repetition(Repetition::REQUIRED)
            .build()?,
    ];
    for i in 1..=data_words {
        fields.push(
            Type::primitive_type_builder(&format!("ch{i}_v"), PhysicalType::DOUBLE)
                .with_repetition(Repetition::REQUIRED)
                .build()?,
        );
    }
    Type::group_type_builder("rotorstate")
        .with_fields(fields.into_iter().map(Arc::new).collect())
        .build()
}

/// A buffer handed to the page writer back for reuse (its allocation, when no page holds it
/// any more; a new one otherwise), `len` bytes long.
fn reclaim(buf: Bytes, len: usize) -> Vec<u8> {
    let mut v: Vec<u8> = buf.try_into_mut().map(Vec::from).unwrap_or_default();
    v.resize(len, 0);
    v
}

/// A version-1 data page of a required column (no levels), uncompressed.
fn data_page(buf: Bytes, rows: usize, encoding: Encoding) -> CompressedPage {
    let len = buf.len();
    CompressedPage::new(
        Page::DataPage {
            buf,
            num_values: rows as u32,
            encoding,
            def_level_encoding: Encoding::RLE,
            rep_level_encoding: Encoding::RLE,
            statistics: None,
        },
        len,
    )
}

/// Write one column chunk (an optional dictionary page, then one data page) at the end of
/// `out`, and describe it for the footer.
fn write_chunk(
    out: &mut TrackedWrite<File>,
    column: &parquet::schema::types::ColumnDescPtr,
    dictionary: Option<CompressedPage>,
    data: CompressedPage,
    encoding: Encoding,
    statistics: Option<Statistics>,
) -> Result<ColumnChunkMetaData, ParquetError> {
    let values = data.num_values() as i64;
    let mut pages = SerializedPageWriter::new(out);
    let mut encodings = vec![encoding];
    let mut size = 0;
    let dict_offset = match dictionary {
        Some(d) => {
            let spec = pages.write_page(d)?;
            debug_assert_eq!(spec.page_type, PageType::DICTIONARY_PAGE);
            size += spec.bytes_written;
            encodings.insert(0, Encoding::PLAIN);
            Some(spec.offset as i64)
        }
        None => None,
    };
    let spec = pages.write_page(data)?;
    size += spec.bytes_written;
    let mut b = ColumnChunkMetaData::builder(column.clone())
        .set_encodings(encodings)
        .set_num_values(values)
        .set_total_compressed_size(size as i64)
        .set_total_uncompressed_size(size as i64)
        .set_data_page_offset(spec.offset as i64)
        .set_dictionary_page_offset(dict_offset);
    if let Some(s) = statistics {
        b = b.set_statistics(s);
    }
    b.build()
}

/// Bit-pack the 8 staged frames of every column (`staging[k·width + c]`: frame `k`, column
/// `c`) at `B` bits a value into `pages[c][at..at + B]`, least significant bit first
/// (Parquet's bit-packed run, "RLE/bit-packing hybrid"). Writes 16 bytes (the `TAIL` room
/// covers the last group); the shifts are constants once `B` is.
#[inline]
fn pack_columns<const B: usize>(staging: &[u16], pages: &mut [Vec<u8>], at: usize) {
    let width = pages.len();
    assert!(B <= 16 && staging.len() == 8 * width);
    let rows: [&[u16]; 8] = std::array::from_fn(|k| &staging[k * width..(k + 1) * width]);
    for (c, page) in pages.iter_mut().enumerate() {
        let (mut lo, mut hi) = (0u64, 0u64);
        for (k, row) in rows.iter().enumerate() {
            let v = u64::from(row[c]);
            let s = B * k;
            if s < 64 {
                lo |= v << s;
                if s + B > 64 {
                    hi |= v >> (64 - s);
                }
            } else {
                hi |= v << (s - 64);
            }
        }
        let dst = &mut page[at..at + 16];
        dst[..8].copy_from_slice(&lo.to_le_bytes());
        dst[8..].copy_from_slice(&hi.to_le_bytes());
    }
}

/// ULEB128 varint.
fn push_varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push(v as u8 | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// The start of an `RLE_DICTIONARY` data page holding one bit-packed run of `groups` groups
/// of 8 values: the bit width, then the run header `groups << 1 | 1`.
fn rle_bitpacked_header(bits: u8, groups: usize) -> Vec<u8> {
    let mut h = vec![bits];
    push_varint(&mut h, (groups as u64) << 1 | 1);
    h
}

/// `DELTA_BINARY_PACKED` encoding of `values` (as `INT64`): blocks of 128 values in 4
/// miniblocks of 32, each delta minus the block's smallest, bit-packed at the miniblock's
/// width (docs/model.md §11.1).
fn delta_binary_packed(values: &[u64], out: &mut Vec<u8>) {
    const BLOCK: usize = 128;
    const MINI: usize = 32;
    push_varint(out, BLOCK as u64);
    push_varint(out, (BLOCK / MINI) as u64);
    push_varint(out, values.len() as u64);
    let zigzag = |v: i64| ((v << 1) ^ (v >> 63)) as u64;
    let Some(&first) = values.first() else {
        push_varint(out, 0);
        return;
    };
    push_varint(out, zigzag(first as i64));
    let deltas: Vec<i64> = values
        .windows(2)
        .map(|w| (w[1] as i64).wrapping_sub(w[0] as i64))
        .collect();
    for block in deltas.chunks(BLOCK) {
        let min = block.iter().copied().min().unwrap_or(0);
        push_varint(out, zigzag(min));
        let minis: Vec<&[i64]> = block.chunks(MINI).collect();
        let widths: Vec<u32> = (0..BLOCK / MINI)
            .map(|m| {
                minis.get(m).map_or(0, |mb| {
                    let max = mb
                        .iter()
                        .map(|&d| d.wrapping_sub(min) as u64)
                        .max()
                        .unwrap_or(0);
                    64 - max.leading_zeros()
                })
            })
            .collect();
        out.extend(widths.iter().map(|&w| w as u8));
        for (mb, &w) in minis.iter().zip(&widths) {
            if w == 0 {
                continue;
            }
            // MINI values (the last miniblock padded with zeros), LSB first.
            let (mut acc, mut have) = (0u128, 0u32);
            for i in 0..MINI {
                let v = mb.get(i).map_or(0, |&d| d.wrapping_sub(min) as u64);
                acc |= u128::from(v) << have;
                have += w;
                while have >= 8 {
                    out.push(acc as u8);
                    acc >>= 8;
                    have -= 8;
                }
            }
            debug_assert_eq!(have, 0, "32 values of w bits are whole bytes");
        }
    }
}

#[cfg(test)]
mod tests;

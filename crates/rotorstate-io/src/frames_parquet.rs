//! Decoded PCM frames straight to Parquet at the speed of the raw stream (docs/model.md §8,
//! the file layout and encodings in §11.1):
//! the writer of `rotorstate daq decode --out x.parquet`.
//!
//! The table is the one [`crate::record::RecordWriter`] would write from rows
//! `time_s, frame, ch1_v … chN_v` (volts of the data words, `V = −5 + code · 10/2^bits`), and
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
//!   group being gathered: the codes are bit-packed as the frames arrive (one 64-bit word
//!   a column filled code by code, all columns at the same bit position; eight full words
//!   make a cache line, stored to the column's reused page buffer without reading it first);
//!   no row of `f64` is ever built.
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
use rotorstate::daq::{volts_per_code, word_to_volts, Frame, FrameSink};

use crate::record::RecordIoError;

/// Encoded codes gathered per row group, in bytes (the memory the writer holds, with one
/// `u64` frame index a row): 16 MiB is about 300 000 PRDL frames, 17 MB of raw stream.
pub const FRAME_GROUP_BYTES: usize = 16 << 20;
/// The widest data word stored as a code (the dictionary holds `2^bits` volts,
/// [`word_to_volts`]: at most 1 024 entries); wider words go through the `RecordWriter`.
pub const MAX_CODE_BITS: u32 = 10;
/// Offset of the code-to-volts scale, V (`V = offset + code · 10/2^bits`).
pub const VOLTS_OFFSET: f64 = -5.0;

/// Room kept before each data page's codes for its header (bit width and run header).
const HEAD: usize = 8;
/// Room after the codes for the last 64-bit word stored.
const TAIL: usize = 8;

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
    /// The 64-bit word each data column is filling (least significant bit first), its codes
    /// from bit 0 to bit `fill`.
    words: Vec<u64>,
    /// Bits filled in every column's word (the same for all: each frame adds one code to each).
    fill: u32,
    /// The cache line of full words each data column is filling (in L1), `in_line` of them.
    lines: Vec<[u64; 8]>,
    in_line: usize,
    /// Where each page's codes begin: after `HEAD` bytes of room, at a 64-byte boundary.
    starts: Vec<usize>,
    /// Frame index of each row of the group.
    index: Vec<u64>,
    /// One data page per data column: `HEAD` bytes of room, the packed codes, `TAIL` bytes (room for the last word).
    pages: Vec<Vec<u8>>,
    /// Bytes of whole cache lines stored in each page (after its start).
    packed: usize,
    /// The dictionary page: `PLAIN` volts of every code (shared by every column chunk).
    dictionary: Bytes,
    /// Scratch for the `time_s` and `frame` pages.
    scratch: Vec<u8>,
    row_groups: Vec<RowGroupMetaData>,
    rows: u64,
    /// The least index the next frame may have (one after the last frame's).
    next_index: u64,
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
        let page_bytes = page_bytes(group_capacity, bits);
        let dictionary: Vec<u8> = (0..1u32 << bits)
            .flat_map(|k| word_to_volts(k, bits as u32).to_le_bytes())
            .collect();
        metadata.insert(
            "rotorstate.daq.codes".into(),
            serde_json::json!({
                "columns": format!("ch1_v..ch{data_words}_v"),
                "bits": bits,
                "volts_per_code": volts_per_code(bits as u32),
                "offset_v": VOLTS_OFFSET,
                "storage": "DOUBLE volts, dictionary-encoded: dictionary entry k holds the volts of code k \
                            (offset_v + k * volts_per_code), so the data pages hold the codes",
            })
            .to_string(),
        );
        let pages: Vec<Vec<u8>> = (0..data_words).map(|_| vec![0; page_bytes]).collect();
        let starts = pages.iter().map(|p| code_start(p)).collect();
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
            words: vec![0; data_words],
            fill: 0,
            lines: vec![[0; 8]; data_words],
            in_line: 0,
            starts,
            index: Vec::with_capacity(group_capacity),
            pages,
            packed: 0,
            dictionary: Bytes::from(dictionary),
            scratch: Vec::new(),
            row_groups: Vec::new(),
            rows: 0,
            next_index: 0,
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

    /// Write the gathered rows as one row group.
    fn flush_group(&mut self) -> Result<(), RecordIoError> {
        let rows = self.index.len();
        if rows == 0 {
            return Ok(());
        }
        // The bit-packed run is in groups of 8 codes (`bits` bytes): the words being filled
        // are stored, and the last group padded with code 0 (which the page's value count
        // leaves out; the stored words are zero past `fill`, the bytes after them are zeroed).
        let groups = rows.div_ceil(8);
        let run = groups * self.bits;
        fence_line_stores();
        let pages = self.pages.iter_mut().zip(&self.starts);
        for ((page, &start), (line, word)) in pages.zip(self.lines.iter().zip(&mut self.words)) {
            let mut at = start + self.packed;
            for w in line[..self.in_line].iter().chain([&*word]) {
                page[at..at + 8].copy_from_slice(&w.to_le_bytes());
                at += 8;
            }
            page[at.min(start + run)..start + run].fill(0);
            *word = 0;
        }
        self.fill = 0;
        self.in_line = 0;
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
        self.scratch.resize(rows * 8, 0);
        for (t, &k) in self.scratch.chunks_exact_mut(8).zip(&self.index) {
            t.copy_from_slice(&(k as f64 / rate).to_le_bytes());
        }
        // Frame indices increase and the rate is positive: the first and last times are the
        // least and the greatest.
        let (t_min, t_max) = (
            self.index[0] as f64 / rate,
            self.index[rows - 1] as f64 / rate,
        );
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
        debug_assert!(run >= self.packed);
        for (c, (page, &start)) in self.pages.iter_mut().zip(&self.starts).enumerate() {
            let head = rle_bitpacked_header(self.bits as u8, groups);
            let first = start - head.len();
            page[first..start].copy_from_slice(&head);
            let whole = Bytes::from(std::mem::take(page));
            let body = whole.slice(first..start + run);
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
            *page = reclaim(whole, page_bytes(self.group_capacity, self.bits));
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
        self.starts = self.pages.iter().map(|p| code_start(p)).collect();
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
        if codes.len() != self.data_words || index < self.next_index {
            // Not a frame of the synchroniser this writer was made for (its frames have the
            // format's word count and increasing indices, which the `frame` column's
            // statistics rely on).
            self.error = Some(RecordIoError::Content {
                path: self.path.display().to_string(),
                reason: format!(
                    "frame {index} with {} data words after frame {} of {}: frames must have \
                     the format's word count and increasing indices",
                    codes.len(),
                    self.next_index as i128 - 1,
                    self.data_words
                ),
            });
            return;
        }
        self.next_index = index + 1;
        pack_frame(self, codes);
        self.index.push(index);
        self.rows += 1;
        if self.index.len() == self.group_capacity {
            if let Err(e) = self.flush_group() {
                self.error = Some(e);
            }
        }
    }
}

rotorstate::avx_dispatch! {
    /// Add one frame's codes to the columns' words ([`FrameParquetWriter::pack`] at the
    /// writer's word size), compiled with AVX2 when the CPU has it: four columns a vector
    /// instead of the baseline's two. The same integer operations either way.
    fn pack_frame(w: &mut FrameParquetWriter, codes: &[u32]) => with "avx2": pack_frame_body
}

/// The body of [`pack_frame`]: [`FrameParquetWriter::pack`] for the writer's word size.
#[inline(always)]
fn pack_frame_body(w: &mut FrameParquetWriter, codes: &[u32]) {
    match w.bits {
        10 => w.pack::<10>(codes),
        9 => w.pack::<9>(codes),
        8 => w.pack::<8>(codes),
        7 => w.pack::<7>(codes),
        6 => w.pack::<6>(codes),
        5 => w.pack::<5>(codes),
        4 => w.pack::<4>(codes),
        3 => w.pack::<3>(codes),
        2 => w.pack::<2>(codes),
        _ => w.pack::<1>(codes),
    }
}

impl FrameParquetWriter {
    /// Add one frame's codes (`B` bits each, masked to `B`) to the words the columns are
    /// filling, all at bit `fill`, least significant bit first (Parquet's bit-packed run,
    /// "RLE/bit-packing hybrid": code `n` of a column at bits `n·B … n·B + B − 1`). A word
    /// that fills is stored to its page, and the bits of a code that did not fit begin the
    /// next one. The shift is the same for every column, so the loop is one vector operation.
    #[inline(always)]
    fn pack<const B: u32>(&mut self, codes: &[u32]) {
        let mask = (1u64 << B) - 1;
        let off = self.fill;
        for (word, &code) in self.words.iter_mut().zip(codes) {
            *word |= (u64::from(code) & mask) << off;
        }
        if off + B < 64 {
            self.fill = off + B;
            return;
        }
        let k = self.in_line;
        for ((line, word), &code) in self.lines.iter_mut().zip(&mut self.words).zip(codes) {
            line[k] = *word;
            // The high bits of a code cut by the word's end (none when it ended exactly).
            *word = (u64::from(code) & mask) >> (64 - off);
        }
        self.fill = off + B - 64;
        self.in_line = k + 1;
        if self.in_line == 8 {
            let at = self.packed;
            for ((page, line), &start) in self.pages.iter_mut().zip(&self.lines).zip(&self.starts) {
                store_line(&mut page[start + at..start + at + 64], line);
            }
            self.packed += 64;
            self.in_line = 0;
        }
    }
}

/// Bytes of a page buffer for `rows` codes of `bits` bits: the room for the header, up to 63
/// bytes to reach a 64-byte boundary, the codes, and the last word stored.
fn page_bytes(rows: usize, bits: usize) -> usize {
    HEAD + 63 + rows.div_ceil(8) * bits + TAIL
}

/// Where the codes of `page` begin: the first 64-byte boundary at least `HEAD` bytes in.
fn code_start(page: &[u8]) -> usize {
    let at = page.as_ptr() as usize + HEAD;
    HEAD + (64 - at % 64) % 64
}

/// Store one cache line of packed codes (eight words, little-endian) to `dst` (64 bytes at a
/// 64-byte boundary) with non-temporal stores on x86-64: the line is written whole, so it is
/// not read from memory first, and it does not evict the cache the synchroniser works in (the
/// pages, 16 MiB, go to the file next). Other targets, or a `dst` not so aligned, copy.
#[inline(always)]
fn store_line(dst: &mut [u8], line: &[u64; 8]) {
    assert_eq!(dst.len(), 64);
    #[cfg(target_arch = "x86_64")]
    if (dst.as_ptr() as usize) % 16 == 0 {
        use std::arch::x86_64::{__m128i, _mm_loadu_si128, _mm_stream_si128};
        let d = dst.as_mut_ptr().cast::<__m128i>();
        let s = line.as_ptr().cast::<__m128i>();
        for i in 0..4 {
            // SAFETY: `dst` is 64 bytes (asserted) at a 16-byte boundary (checked), so each
            // of the four 16-byte stores is aligned and in bounds; `line` is 64 bytes and
            // read unaligned. SSE2 is in the x86-64 baseline.
            unsafe { _mm_stream_si128(d.add(i), _mm_loadu_si128(s.add(i))) };
        }
        return;
    }
    for (d, w) in dst.chunks_exact_mut(8).zip(line) {
        d.copy_from_slice(&w.to_le_bytes());
    }
}

/// Make the non-temporal stores of [`store_line`] visible to every later read of the pages
/// (they are weakly ordered until a store fence).
fn fence_line_stores() {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `sfence` has no operands and no preconditions; SSE is in the x86-64 baseline.
    unsafe {
        std::arch::x86_64::_mm_sfence()
    };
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
    // The names of `record::columns` (`ch{i}_v`), after `time_s` and `frame`.
    for name in &rotorstate::record::columns::decoded_frame_columns(data_words)[2..] {
        fields.push(
            Type::primitive_type_builder(name, PhysicalType::DOUBLE)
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

//! Reading a Parquet file of numeric columns as a Record, without trusting its footer.
//!
//! The footer says how many rows each row group holds and where each column chunk lies; a
//! damaged or hostile file can claim 10¹² rows in a file of a few hundred bytes. Nothing here is
//! allocated from those claims: the claims are first checked against the file's real size
//! (column chunks inside the file, row counts that add up, and no more decoded values than
//! [`MAX_EXPANSION`] per byte of file beyond [`FREE_VALUES`]), the reservation for a column is
//! at most what the file could hold in plain encoding, and values are decoded in batches of
//! [`BATCH`] records, so memory grows only with values really decoded.
//!
//! Columns may be `DOUBLE`, `FLOAT`, `INT32` or `INT64` (integers without a logical type, or
//! plain integer types; an `INT64` beyond ±2⁵³ is refused, not rounded), `REQUIRED` or
//! `OPTIONAL`; a null is refused with its column and row. Nested and repeated columns, and
//! decimals, dates and timestamps (whose numbers mean something else), are refused. An unnamed
//! pandas index (`__index_level_N__`, listed in the footer's `pandas` metadata) is row labels,
//! not a channel, and is not read.

use std::collections::BTreeMap;

use parquet::basic::{ConvertedType, LogicalType, Type as PhysicalType};
use parquet::column::reader::{ColumnReader, ColumnReaderImpl};
use parquet::data_type::DataType;
use parquet::file::metadata::ParquetMetaData;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::schema::types::ColumnDescriptor;

use rotorstate::record::Record;

use super::format::RecordIoError;

/// Records decoded per call (per column): the unit by which memory grows.
pub const BATCH: usize = 1 << 16;
/// Decoded values allowed per byte of file, beyond [`FREE_VALUES`] (plain encoding holds one
/// value in 4 or 8 bytes; dictionary and run-length encodings of constant columns, and
/// compression, more — but not without bound).
pub const MAX_EXPANSION: u64 = 1024;
/// Decoded values allowed whatever the file size (2²⁷ values, 1 GiB of `f64`).
pub const FREE_VALUES: u64 = 1 << 27;

fn content(path: &str, reason: String) -> RecordIoError {
    RecordIoError::Content {
        path: path.to_string(),
        reason,
    }
}

/// Read a Parquet file of numeric columns (see the module documentation) as a Record: the
/// columns in file order, the footer's key-value metadata. Two columns of one name are refused.
pub fn read_parquet(path: &std::path::Path) -> Result<Record, RecordIoError> {
    let p = path.display().to_string();
    let (file, file_len) = crate::input::open_input(path)?;
    let reader = SerializedFileReader::new(file).map_err(|error| RecordIoError::Parquet {
        path: p.clone(),
        error,
    })?;
    let meta = reader.metadata();
    let metadata = key_values(meta);
    let schema = meta.file_metadata().schema_descr();
    // The leaf columns read (by position in the file) and their names: all but an unnamed
    // pandas index.
    let unnamed_index = pandas_unnamed_index(&metadata);
    let (read, columns): (Vec<usize>, Vec<String>) = schema
        .columns()
        .iter()
        .map(|c| c.path().string())
        .enumerate()
        .filter(|(_, name)| !unnamed_index.contains(name))
        .unzip();
    for &c in &read {
        let c = schema.column(c);
        check_column(&c)
            .map_err(|reason| content(&p, format!("column {}: {reason}", c.path().string())))?;
    }
    let group_rows = check_footer(meta, file_len).map_err(|r| content(&p, r))?;
    let total: usize = group_rows.iter().sum();
    // Plain encoding needs at least 4 bytes a value: a reservation the file can back.
    let reserve = total.min(usize::try_from(file_len / 4).unwrap_or(usize::MAX));
    let mut data: Vec<Vec<f64>> = columns
        .iter()
        .map(|_| Vec::with_capacity(reserve))
        .collect();
    let mut first_row = 0;
    for (g, &rows) in group_rows.iter().enumerate() {
        let rg = reader
            .get_row_group(g)
            .map_err(|error| RecordIoError::Parquet {
                path: p.clone(),
                error,
            })?;
        for ((name, &c), col) in columns.iter().zip(&read).zip(data.iter_mut()) {
            let at =
                |reason: String| content(&p, format!("column {name}, row group {g}: {reason}"));
            let r = rg.get_column_reader(c).map_err(|e| at(e.to_string()))?;
            let descr = schema.column(c);
            read_column(r, &descr, rows, first_row, col).map_err(at)?;
        }
        first_row += rows;
    }
    let mut record = Record::from_columns(columns, data).map_err(|e| content(&p, e.to_string()))?;
    record.metadata = metadata;
    Ok(record)
}

/// The columns holding an unnamed pandas index: those the footer's `pandas` metadata lists in
/// `index_columns` under pandas' own names `__index_level_N__`. pandas writes an index that is
/// not a `RangeIndex` (a sample counter, a `DatetimeIndex`, the rows left by a filter) as such a
/// column, and reads it back as the frame's index, not as a column: row labels, not a channel
/// (filtered and resampled, or refused as a timestamp, they would be wrong either way). A named
/// index (`df.set_index("time_s")`) is a column of its own name and is read.
fn pandas_unnamed_index(metadata: &BTreeMap<String, String>) -> Vec<String> {
    let Some(pandas) = metadata.get("pandas") else {
        return Vec::new();
    };
    let Ok(pandas) = serde_json::from_str::<serde_json::Value>(pandas) else {
        return Vec::new();
    };
    let is_unnamed = |n: &str| {
        n.strip_prefix("__index_level_")
            .and_then(|n| n.strip_suffix("__"))
            .is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
    };
    pandas["index_columns"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|c| c.as_str())
        .filter(|n| is_unnamed(n))
        .map(str::to_string)
        .collect()
}

fn key_values(meta: &ParquetMetaData) -> BTreeMap<String, String> {
    meta.file_metadata()
        .key_value_metadata()
        .map(|kv| {
            kv.iter()
                .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default()
}

/// A column we can read as numbers: flat, numeric, not a decimal, date or time.
fn check_column(c: &ColumnDescriptor) -> Result<(), String> {
    if c.max_rep_level() > 0 {
        return Err("a repeated (list) column; only flat tables of numbers are read".into());
    }
    if c.max_def_level() > 1 || c.path().parts().len() > 1 {
        return Err("a nested column; only flat tables of numbers are read".into());
    }
    match c.physical_type() {
        PhysicalType::DOUBLE | PhysicalType::FLOAT | PhysicalType::INT32 | PhysicalType::INT64 => {}
        other => return Err(format!("type {other} is not a number")),
    }
    let plain_logical = match c.logical_type_ref() {
        None => true,
        Some(LogicalType::Integer(_)) => true,
        Some(_) => false,
    };
    let plain_converted = matches!(
        c.converted_type(),
        ConvertedType::NONE
            | ConvertedType::INT_8
            | ConvertedType::INT_16
            | ConvertedType::INT_32
            | ConvertedType::INT_64
            | ConvertedType::UINT_8
            | ConvertedType::UINT_16
            | ConvertedType::UINT_32
            | ConvertedType::UINT_64
    );
    if !(plain_logical && plain_converted) {
        let what = c
            .logical_type_ref()
            // The variant's name (`Timestamp`), not its fields.
            .map(|l| {
                let d = format!("{l:?}");
                d.split(['(', ' ', '{'])
                    .next()
                    .unwrap_or_default()
                    .to_string()
            })
            .unwrap_or_else(|| c.converted_type().to_string());
        return Err(format!(
            "logical type {what} is not a plain number (decimals, dates and times are not read)"
        ));
    }
    Ok(())
}

/// The row counts of the row groups, checked against each other and against the file size.
fn check_footer(meta: &ParquetMetaData, file_len: u64) -> Result<Vec<usize>, String> {
    let declared = meta.file_metadata().num_rows();
    let mut rows = Vec::with_capacity(meta.num_row_groups());
    let mut sum: i64 = 0;
    for (g, rg) in meta.row_groups().iter().enumerate() {
        let n = rg.num_rows();
        if n < 0 {
            return Err(format!("row group {g} declares {n} rows"));
        }
        sum = sum.saturating_add(n);
        for (c, cc) in rg.columns().iter().enumerate() {
            let (start, len) = cc.byte_range();
            if start.checked_add(len).is_none_or(|end| end > file_len) {
                return Err(format!(
                    "row group {g}, column {c}: the footer places its data at bytes {start}..{} of a {file_len}-byte file",
                    start.saturating_add(len)
                ));
            }
        }
        rows.push(n as u64);
    }
    if sum != declared {
        return Err(format!(
            "the footer declares {declared} rows but its row groups hold {sum}"
        ));
    }
    let columns = meta.file_metadata().schema_descr().num_columns() as u64;
    let values = (sum as u64).saturating_mul(columns);
    let allowed = file_len.saturating_mul(MAX_EXPANSION).max(FREE_VALUES);
    if values > allowed {
        return Err(format!(
            "the footer declares {sum} rows of {columns} columns ({values} values) in a {file_len}-byte file; \
             more than {MAX_EXPANSION} values per byte is not a table but a damaged or hostile footer"
        ));
    }
    rows.into_iter()
        .map(|n| usize::try_from(n).map_err(|_| format!("{n} rows do not fit in memory")))
        .collect()
}

/// Decode one column chunk of `rows` records into `out`, converting to `f64`.
fn read_column(
    r: ColumnReader,
    descr: &ColumnDescriptor,
    rows: usize,
    first_row: usize,
    out: &mut Vec<f64>,
) -> Result<(), String> {
    let unsigned = matches!(
        descr.logical_type_ref(),
        Some(LogicalType::Integer(t)) if !t.is_signed
    ) || matches!(
        descr.converted_type(),
        ConvertedType::UINT_8
            | ConvertedType::UINT_16
            | ConvertedType::UINT_32
            | ConvertedType::UINT_64
    );
    let optional = descr.max_def_level() > 0;
    let chunk = Chunk {
        rows,
        first_row,
        optional,
    };
    match r {
        ColumnReader::DoubleColumnReader(r) => chunk.read(r, out, |v: &f64| Ok(*v)),
        ColumnReader::FloatColumnReader(r) => chunk.read(r, out, |v: &f32| Ok(f64::from(*v))),
        ColumnReader::Int32ColumnReader(r) => chunk.read(r, out, |v: &i32| {
            Ok(if unsigned {
                f64::from(*v as u32)
            } else {
                f64::from(*v)
            })
        }),
        ColumnReader::Int64ColumnReader(r) => chunk.read(r, out, |v: &i64| {
            const EXACT: u64 = 1 << 53;
            let (exact, value) = if unsigned {
                let u = *v as u64;
                (u <= EXACT, u as f64)
            } else {
                (v.unsigned_abs() <= EXACT, *v as f64)
            };
            if exact {
                Ok(value)
            } else {
                Err(format!(
                    "{} is beyond ±2^53 and has no exact f64",
                    if unsigned {
                        (*v as u64).to_string()
                    } else {
                        v.to_string()
                    }
                ))
            }
        }),
        _ => Err("not a numeric column".into()),
    }
}

/// One column chunk being read: its declared rows, the table row of its first, nullability.
struct Chunk {
    rows: usize,
    first_row: usize,
    optional: bool,
}

impl Chunk {
    fn read<T: DataType>(
        &self,
        mut r: ColumnReaderImpl<T>,
        out: &mut Vec<f64>,
        convert: impl Fn(&T::T) -> Result<f64, String>,
    ) -> Result<(), String> {
        let mut values: Vec<T::T> = Vec::with_capacity(BATCH.min(self.rows));
        let mut defs: Vec<i16> = Vec::new();
        let mut read = 0;
        while read < self.rows {
            values.clear();
            defs.clear();
            let want = BATCH.min(self.rows - read);
            let levels = if self.optional { Some(&mut defs) } else { None };
            let (records, n_values, _) = r
                .read_records(want, levels, None, &mut values)
                .map_err(|e| e.to_string())?;
            if records == 0 {
                break;
            }
            let row = |k: usize| self.first_row + read + k + 1;
            if self.optional {
                if let Some(k) = defs.iter().position(|&d| d < 1) {
                    return Err(format!(
                        "row {} is null; a table of numbers has a value in every row",
                        row(k)
                    ));
                }
            }
            if n_values != records || values.len() != records {
                return Err(format!(
                    "{records} records decoded with {n_values} values; the file is damaged"
                ));
            }
            for (k, v) in values.iter().enumerate() {
                out.push(convert(v).map_err(|e| format!("row {}: {e}", row(k)))?);
            }
            read += records;
        }
        if read != self.rows {
            return Err(format!(
                "the footer declares {} rows but the column holds {read}",
                self.rows
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use parquet::data_type::{DoubleType, Int64Type};
    use parquet::file::metadata::KeyValue;
    use parquet::file::properties::WriterProperties;
    use parquet::file::writer::SerializedFileWriter;
    use parquet::schema::parser::parse_message_type;

    use super::*;
    use crate::record::{read_record, sidecar_path, write_record};

    /// A file laid out as pandas writes a frame with a `DatetimeIndex` (an unnamed index
    /// column of nanosecond timestamps, last), with footer keys `pandas` (when `pandas_key`)
    /// and `ARROW:schema`.
    fn pandas_like(path: &std::path::Path, index: &str, pandas_key: bool) {
        let schema = format!(
            "message schema {{ optional double b1_q1; \
             optional int64 {index} (TIMESTAMP(NANOS,false)); }}"
        );
        let schema = Arc::new(parse_message_type(&schema).unwrap());
        let pandas = format!(
            r#"{{"index_columns": ["{index}"], "columns": [{{"name": "b1_q1"}}, {{"name": null, "field_name": "{index}"}}]}}"#
        );
        let mut kv = vec![KeyValue::new("ARROW:schema".into(), "/////w==".to_string())];
        if pandas_key {
            kv.push(KeyValue::new("pandas".into(), pandas));
        }
        let props = WriterProperties::builder()
            .set_key_value_metadata(Some(kv))
            .build();
        let file = std::fs::File::create(path).unwrap();
        let mut w = SerializedFileWriter::new(file, schema, Arc::new(props)).unwrap();
        let mut rg = w.next_row_group().unwrap();
        let mut c = rg.next_column().unwrap().unwrap();
        c.typed::<DoubleType>()
            .write_batch(&[0.5, 0.25, -1.0], Some(&[1, 1, 1]), None)
            .unwrap();
        c.close().unwrap();
        let mut c = rg.next_column().unwrap().unwrap();
        let ns = 1_700_000_000_000_000_000;
        c.typed::<Int64Type>()
            .write_batch(
                &[ns, ns + 2_000_000, ns + 4_000_000],
                Some(&[1, 1, 1]),
                None,
            )
            .unwrap();
        c.close().unwrap();
        rg.close().unwrap();
        w.close().unwrap();
    }

    #[test]
    fn an_unnamed_pandas_index_is_row_labels_not_a_column() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("frame.parquet");
        pandas_like(&path, "__index_level_0__", true);
        let t = read_parquet(&path).unwrap();
        assert_eq!(t.names().collect::<Vec<_>>(), ["b1_q1"]);
        assert_eq!(t.get("b1_q1").unwrap(), [0.5, 0.25, -1.0]);
        // The footer is read whole; the layout keys are not written again (LAYOUT_KEYS).
        assert!(t.metadata.contains_key("pandas") && t.metadata.contains_key("ARROW:schema"));
        for out in ["out.parquet", "out.csv"] {
            let out = dir.path().join(out);
            write_record(&out, &t).unwrap();
            let back = read_record(&out).unwrap();
            assert_eq!(back.names().collect::<Vec<_>>(), ["b1_q1"]);
            let kept = |k: &String| crate::record::LAYOUT_KEYS.contains(&k.as_str());
            assert!(
                !back.metadata.keys().any(kept),
                "{out:?}: {:?}",
                back.metadata
            );
            let side = std::fs::read_to_string(sidecar_path(&out)).unwrap();
            assert!(
                !side.contains("ARROW") && !side.contains("pandas"),
                "{side}"
            );
        }
    }

    #[test]
    fn a_named_index_or_one_pandas_does_not_list_is_a_column() {
        let dir = tempfile::tempdir().unwrap();
        // Named `when`: a column of timestamps, refused as ever.
        let path = dir.path().join("named.parquet");
        pandas_like(&path, "when", true);
        let e = read_parquet(&path).unwrap_err().to_string();
        assert!(e.contains("column when: logical type Timestamp"), "{e}");
        // pandas' name without the pandas metadata that says it is an index: a column.
        let path = dir.path().join("bare.parquet");
        pandas_like(&path, "__index_level_0__", false);
        let e = read_parquet(&path).unwrap_err().to_string();
        assert!(e.contains("column __index_level_0__: logical type"), "{e}");
    }
}

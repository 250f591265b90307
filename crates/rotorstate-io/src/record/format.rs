//! What the Record readers and writer share: the error type, the file format chosen by
//! extension, and the sidecar `<file>.json` that carries a CSV file's metadata (and a copy of a
//! Parquet file's). A leaf module: the readers and the writer depend on it, it on none of them.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use thiserror::Error;

/// A Record file that cannot be read or written. The messages name the file and, for a
/// content error, the line or row, the column, the value and what was expected.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RecordIoError {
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
    /// Malformed CSV, or a CSV write that failed (the parser's message carries its line).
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
    /// A CSV cell that is not a finite number.
    #[error("{path}: line {line}, column \"{column}\": \"{value}\" is not a finite number")]
    NotANumber {
        /// The file.
        path: String,
        /// Line number (from 1, the header is line 1).
        line: u64,
        /// Column name.
        column: String,
        /// The text found.
        value: String,
    },
    /// A CSV row with the wrong number of cells.
    #[error("{path}: line {line} has {found} values but the header names {expected} columns")]
    Ragged {
        /// The file.
        path: String,
        /// Line number.
        line: u64,
        /// Cells found.
        found: usize,
        /// Columns in the header.
        expected: usize,
    },
    /// A column that was asked for is not there ([`super::column`]).
    #[error("{path}: no column \"{column}\"; the columns are {available}")]
    NoColumn {
        /// The file.
        path: String,
        /// The column asked for.
        column: String,
        /// The columns present.
        available: String,
    },
    /// Two columns of a CSV header share a name (a column asked for by name would be ambiguous).
    #[error("{path}: columns {first} and {second} are both named \"{column}\"; column names must be unique")]
    DuplicateColumn {
        /// The file.
        path: String,
        /// The name they share.
        column: String,
        /// Its first column, 1-based.
        first: usize,
        /// The column that repeats it, 1-based.
        second: usize,
    },
    /// The content is not what was expected.
    #[error("{path}: {reason}")]
    Content {
        /// The file.
        path: String,
        /// What is wrong.
        reason: String,
    },
}

/// File format of a Record.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Comma-separated text with a header row.
    Csv,
    /// Apache Parquet.
    Parquet,
}

/// Whether a file is read or written (named in messages).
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
    pub fn of(path: &Path, role: Role) -> Result<Format, RecordIoError> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .as_deref()
        {
            Some("csv") => Ok(Format::Csv),
            Some("parquet") | Some("pq") => Ok(Format::Parquet),
            _ => Err(RecordIoError::Format {
                path: path.display().to_string(),
                role,
            }),
        }
    }
}

/// The sidecar metadata path of a Record file: `<file>.json`.
pub fn sidecar_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".json");
    PathBuf::from(s)
}

/// Write the sidecar `<file>.json` of a Record file at `path` (atomically): the key-value
/// `metadata` (values that are JSON text stored as JSON, others as strings), `rows` and
/// `data_file`.
pub(crate) fn write_sidecar(
    path: &Path,
    metadata: &BTreeMap<String, String>,
    rows: u64,
) -> Result<(), RecordIoError> {
    let io = |error| RecordIoError::Io {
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

/// The sidecar metadata of a Record file (empty when there is none): string values as they
/// are, others as JSON text.
pub(crate) fn read_sidecar(path: &Path) -> Result<BTreeMap<String, String>, RecordIoError> {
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
        serde_json::from_str(&text).map_err(|e| RecordIoError::Content {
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

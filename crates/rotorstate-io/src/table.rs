//! Numeric CSV tables: a header row of column names, then rows of numbers.

use std::path::Path;

use thiserror::Error;

/// A CSV table that could not be read.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum TableError {
    /// The file could not be opened, or is not a regular file.
    #[error(transparent)]
    Input(#[from] crate::input::InputError),
    /// The CSV is malformed.
    #[error("{path}: {error}")]
    Csv {
        /// The file.
        path: String,
        /// The parser's message (with its line).
        error: csv::Error,
    },
    /// A cell is not a finite number.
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
    /// A row has the wrong number of cells.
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
    /// A column that was asked for is not there.
    #[error("{path}: no column \"{column}\"; the columns are {available}")]
    NoColumn {
        /// The file.
        path: String,
        /// The column asked for.
        column: String,
        /// The columns present.
        available: String,
    },
    /// Two columns of the header share a name (a column asked for by name would be ambiguous).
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
}

/// A table of numbers read from CSV, by column.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Where it came from, for messages.
    pub source: String,
    /// Column names from the header.
    pub names: Vec<String>,
    /// `columns[c][row]`.
    pub columns: Vec<Vec<f64>>,
}

impl Table {
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// A column by name.
    pub fn column(&self, name: &str) -> Result<&[f64], TableError> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
            .ok_or_else(|| TableError::NoColumn {
                path: self.source.clone(),
                column: name.to_string(),
                available: self.names.join(", "),
            })
    }

    /// The first column whose name is one of `names`.
    pub fn column_any(&self, names: &[&str]) -> Result<&[f64], TableError> {
        for n in names {
            if let Ok(c) = self.column(n) {
                return Ok(c);
            }
        }
        self.column(names.join("\" or \"").as_str())
    }
}

/// Read a numeric CSV file with a header row. `#` starts a comment line. Special files are
/// refused and no more than the file's size is read ([`crate::input`]).
pub fn read_table(path: &Path) -> Result<Table, TableError> {
    let (file, _) = crate::input::bounded_input(path)?;
    read_table_from(file, &path.display().to_string())
}

/// Read a numeric CSV table from any reader; `source` names it in messages.
pub fn read_table_from(reader: impl std::io::Read, source: &str) -> Result<Table, TableError> {
    let mut rdr = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(reader);
    let names: Vec<String> = rdr
        .headers()
        .map_err(|error| TableError::Csv {
            path: source.to_string(),
            error,
        })?
        .iter()
        .map(str::to_string)
        .collect();
    for (j, name) in names.iter().enumerate() {
        if let Some(i) = names[..j].iter().position(|n| n == name) {
            return Err(TableError::DuplicateColumn {
                path: source.to_string(),
                column: name.clone(),
                first: i + 1,
                second: j + 1,
            });
        }
    }
    let mut columns = vec![Vec::new(); names.len()];
    for record in rdr.records() {
        let record = record.map_err(|error| TableError::Csv {
            path: source.to_string(),
            error,
        })?;
        let line = record.position().map_or(0, |p| p.line());
        if record.len() != names.len() {
            return Err(TableError::Ragged {
                path: source.to_string(),
                line,
                found: record.len(),
                expected: names.len(),
            });
        }
        for (c, cell) in record.iter().enumerate() {
            let v: f64 = cell
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .ok_or_else(|| TableError::NotANumber {
                    path: source.to_string(),
                    line,
                    column: names[c].clone(),
                    value: cell.to_string(),
                })?;
            columns[c].push(v);
        }
    }
    Ok(Table {
        source: source.to_string(),
        names,
        columns,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_columns_and_names_bad_cells() {
        let t = read_table_from(
            "# shape\nxi, eta\n0.5, 0.25\n1.0, 1.0\n".as_bytes(),
            "s.csv",
        )
        .unwrap();
        assert_eq!(t.names, vec!["xi", "eta"]);
        assert_eq!(t.column("eta").unwrap(), &[0.25, 1.0]);
        assert_eq!(t.rows(), 2);
        let e = read_table_from("xi,eta\n0.5,abc\n".as_bytes(), "s.csv").unwrap_err();
        assert_eq!(
            e.to_string(),
            "s.csv: line 2, column \"eta\": \"abc\" is not a finite number"
        );
        let e = read_table_from("xi,eta\n0.5,NaN\n".as_bytes(), "s.csv").unwrap_err();
        assert_eq!(
            e.to_string(),
            "s.csv: line 2, column \"eta\": \"NaN\" is not a finite number"
        );
        let e = read_table_from("xi,eta\n0.5\n".as_bytes(), "s.csv").unwrap_err();
        assert_eq!(
            e.to_string(),
            "s.csv: line 2 has 1 values but the header names 2 columns"
        );
        assert_eq!(
            t.column("q").unwrap_err().to_string(),
            "s.csv: no column \"q\"; the columns are xi, eta"
        );
        let e = read_table_from("t,u,u\n0,1,2\n".as_bytes(), "d.csv").unwrap_err();
        assert_eq!(
            e.to_string(),
            "d.csv: columns 2 and 3 are both named \"u\"; column names must be unique"
        );
    }
}

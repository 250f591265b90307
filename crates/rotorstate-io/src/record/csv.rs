//! CSV Records: a header row of column names, then rows of finite numbers (`#` starts a
//! comment line). The metadata of a CSV Record lives in the sidecar `<file>.json`
//! ([`super::format::sidecar_path`]), which [`super::read_record`] reads.

use std::path::Path;

use rotorstate::record::Record;

use super::format::RecordIoError;

/// Read a CSV file with a header row as a Record without metadata (whatever the extension:
/// the readers of CSV-only inputs, a fit-shape table or impact records, take this;
/// [`super::read_record`] adds the sidecar's metadata). Special files are refused and no more
/// than the file's size is read ([`crate::input`]).
pub fn read_csv(path: &Path) -> Result<Record, RecordIoError> {
    let (file, _) = crate::input::bounded_input(path)?;
    read_csv_from(file, &path.display().to_string())
}

/// Read a CSV Record (no metadata) from any reader; `source` names it in messages.
pub fn read_csv_from(reader: impl std::io::Read, source: &str) -> Result<Record, RecordIoError> {
    let mut rdr = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(reader);
    let names: Vec<String> = rdr
        .headers()
        .map_err(|error| RecordIoError::Csv {
            path: source.to_string(),
            error,
        })?
        .iter()
        .map(str::to_string)
        .collect();
    for (j, name) in names.iter().enumerate() {
        if let Some(i) = names[..j].iter().position(|n| n == name) {
            return Err(RecordIoError::DuplicateColumn {
                path: source.to_string(),
                column: name.clone(),
                first: i + 1,
                second: j + 1,
            });
        }
    }
    let mut columns = vec![Vec::new(); names.len()];
    for record in rdr.records() {
        let record = record.map_err(|error| RecordIoError::Csv {
            path: source.to_string(),
            error,
        })?;
        let line = record.position().map_or(0, |p| p.line());
        if record.len() != names.len() {
            return Err(RecordIoError::Ragged {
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
                .ok_or_else(|| RecordIoError::NotANumber {
                    path: source.to_string(),
                    line,
                    column: names[c].clone(),
                    value: cell.to_string(),
                })?;
            columns[c].push(v);
        }
    }
    // Equal lengths (every row was checked) and unique names (checked above).
    Record::from_columns(names, columns).map_err(|e| RecordIoError::Content {
        path: source.to_string(),
        reason: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_columns_and_names_bad_cells() {
        let t = read_csv_from(
            "# shape\nxi, eta\n0.5, 0.25\n1.0, 1.0\n".as_bytes(),
            "s.csv",
        )
        .unwrap();
        assert_eq!(t.names().collect::<Vec<_>>(), vec!["xi", "eta"]);
        assert_eq!(t.get("eta").unwrap(), &[0.25, 1.0]);
        assert_eq!(t.rows(), 2);
        let e = read_csv_from("xi,eta\n0.5,abc\n".as_bytes(), "s.csv").unwrap_err();
        assert_eq!(
            e.to_string(),
            "s.csv: line 2, column \"eta\": \"abc\" is not a finite number"
        );
        let e = read_csv_from("xi,eta\n0.5,NaN\n".as_bytes(), "s.csv").unwrap_err();
        assert_eq!(
            e.to_string(),
            "s.csv: line 2, column \"eta\": \"NaN\" is not a finite number"
        );
        let e = read_csv_from("xi,eta\n0.5\n".as_bytes(), "s.csv").unwrap_err();
        assert_eq!(
            e.to_string(),
            "s.csv: line 2 has 1 values but the header names 2 columns"
        );
        assert_eq!(
            super::super::column(&t, "s.csv", "q")
                .unwrap_err()
                .to_string(),
            "s.csv: no column \"q\"; the columns are xi, eta"
        );
        let e = read_csv_from("t,u,u\n0,1,2\n".as_bytes(), "d.csv").unwrap_err();
        assert_eq!(
            e.to_string(),
            "d.csv: columns 2 and 3 are both named \"u\"; column names must be unique"
        );
    }
}

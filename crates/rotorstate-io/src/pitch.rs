//! Individual-pitch time series read from CSV or Parquet for a `[[pitch]] kind = "file"` input
//! (docs/model.md §5): a Record with a uniformly spaced `time_s` column from 0.

use std::io::{BufRead, BufReader};
use std::path::Path;

use rotorstate::record::Column;
use rotorstate::rotor::PitchSeries;

use crate::record::{Format, RecordIoError, Role};

/// Read an individual-pitch time series from a CSV or Parquet file (by extension, as
/// [`crate::record::read_record`]) for a `[[pitch]] kind = "file"` input: a `time_s` column
/// (uniformly spaced from 0) and either one `pitch_rad` column or `b1_pitch_rad`,
/// `b2_pitch_rad`, … per blade. The rate is `1/Δt` of `time_s`.
pub fn read_pitch_csv(path: &Path) -> Result<PitchSeries, RecordIoError> {
    let p = path.display().to_string();
    let bad = |reason: String| RecordIoError::Content {
        path: p.clone(),
        reason,
    };
    // A special file is refused first, whatever its name. A CSV file: a quick check that it is
    // text with a header before the full read (no more than the file's size is read). A
    // Parquet file is binary; its reader checks its footer against its size.
    let (f, _) = crate::input::bounded_input(path)?;
    if matches!(Format::of(path, Role::Input)?, Format::Csv) {
        check_csv_header(f, path)?;
    }
    let table = crate::record::read_record(path)?;
    let time = table
        .get(&Column::Time.name())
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
    let columns: Vec<Vec<f64>> = if let Some(c) = table.get("pitch_rad") {
        vec![c.to_vec()]
    } else {
        let mut cols = Vec::new();
        while let Some(c) = table.get(
            &Column::Pitch {
                blade: cols.len() + 1,
            }
            .name(),
        ) {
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

/// The first line of a CSV pitch file `f` is a header naming `time_s` (read from at most the
/// first 64 KiB: a header line is short).
fn check_csv_header(f: std::io::Take<std::fs::File>, path: &Path) -> Result<(), RecordIoError> {
    let mut first = String::new();
    BufReader::new(std::io::Read::take(f, 64 << 10))
        .read_line(&mut first)
        .map_err(|error| RecordIoError::Io {
            path: path.display().to_string(),
            error,
        })?;
    if !first.contains("time_s") {
        return Err(RecordIoError::Content {
            path: path.display().to_string(),
            reason: "the first line must be a header with a time_s column".into(),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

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
        // The same series as Parquet (binary: no header line to look for).
        let pq = dir.path().join("p.parquet");
        let record = crate::record::read_record(&path).unwrap();
        crate::record::write_record(&pq, &record).unwrap();
        assert_eq!(read_pitch_csv(&pq).unwrap(), s);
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

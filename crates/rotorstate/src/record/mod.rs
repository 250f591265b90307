//! The in-memory currency for sampled data (docs/architecture.md, "The Record"): named columns
//! of equal length with their units, the sample time, and metadata (configuration, seed,
//! provenance). Readers and writers of files live in `rotorstate-io`; the estimators,
//! identification and spectra take their signals from a Record by column name.

pub mod columns;

use std::collections::BTreeMap;

use thiserror::Error;

pub use columns::{blade_azimuth, unit_of, Column, Derivative};

/// Metadata key of the configuration (TOML text) a record was made with.
pub const META_CONFIG: &str = "rotorstate.config";
/// Metadata key of the configuration's source (`preset NAME` or a file).
pub const META_SOURCE: &str = "rotorstate.source";
/// Metadata key of the noise seed.
pub const META_SEED: &str = "rotorstate.seed";
/// Metadata key of the version of rotorstate that wrote the record.
pub const META_VERSION: &str = "rotorstate.version";
/// Metadata key of the columns' units, a JSON object `{"name": "unit"}` of every column whose
/// unit is known ([`unit_of`]; `1` for dimensionless), written with every file.
pub const META_UNITS: &str = "rotorstate.units";

/// Why a record could not be built or used.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum RecordError {
    /// Columns of different lengths.
    #[error("column {column} has {found} samples but {first} has {expected}")]
    Length {
        /// The column at fault.
        column: String,
        /// Its length.
        found: usize,
        /// The first column.
        first: String,
        /// The first column's length.
        expected: usize,
    },
    /// Two columns of one name.
    #[error("column {0} appears twice")]
    Duplicate(String),
    /// A column asked for is absent.
    #[error("no column {wanted} (the record has {available})")]
    Missing {
        /// The name asked for.
        wanted: String,
        /// The names present (shortened).
        available: String,
    },
    /// No sample time can be found.
    #[error("{0}")]
    SampleTime(String),
}

/// One named column.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The name (the project's names are made by [`Column::name`]).
    pub name: String,
    /// The unit of the values ([`unit_of`] the name; `""` if unknown).
    pub unit: String,
    /// The samples.
    pub values: Vec<f64>,
}

impl Series {
    /// A column; its unit is read from the name ([`unit_of`]).
    pub fn new(name: impl Into<String>, values: Vec<f64>) -> Series {
        let name = name.into();
        let unit = unit_of(&name).to_string();
        Series { name, unit, values }
    }
}

/// Named columns of equal length, with units and metadata.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Record {
    series: Vec<Series>,
    /// Key-value metadata: [`META_CONFIG`], [`META_SOURCE`], [`META_SEED`], [`META_VERSION`] and
    /// whatever a writer adds (run summaries as JSON text).
    pub metadata: BTreeMap<String, String>,
}

impl Record {
    /// A record of these columns; their lengths must agree and their names differ.
    pub fn new(series: Vec<Series>) -> Result<Record, RecordError> {
        if let Some(first) = series.first() {
            for s in &series[1..] {
                if s.values.len() != first.values.len() {
                    return Err(RecordError::Length {
                        column: s.name.clone(),
                        found: s.values.len(),
                        first: first.name.clone(),
                        expected: first.values.len(),
                    });
                }
            }
        }
        for (i, s) in series.iter().enumerate() {
            if series[..i].iter().any(|t| t.name == s.name) {
                return Err(RecordError::Duplicate(s.name.clone()));
            }
        }
        Ok(Record {
            series,
            metadata: BTreeMap::new(),
        })
    }

    /// From names and column-major values (as the file readers return them).
    pub fn from_columns(names: Vec<String>, data: Vec<Vec<f64>>) -> Result<Record, RecordError> {
        if names.len() != data.len() {
            return Err(RecordError::Length {
                column: "(names)".into(),
                found: names.len(),
                first: "(columns)".into(),
                expected: data.len(),
            });
        }
        Record::new(
            names
                .into_iter()
                .zip(data)
                .map(|(n, v)| Series::new(n, v))
                .collect(),
        )
    }

    /// Add a column at the end.
    pub fn push(&mut self, series: Series) -> Result<(), RecordError> {
        if let Some(first) = self.series.first() {
            if series.values.len() != first.values.len() {
                return Err(RecordError::Length {
                    column: series.name,
                    found: series.values.len(),
                    first: first.name.clone(),
                    expected: first.values.len(),
                });
            }
        }
        if self.series.iter().any(|s| s.name == series.name) {
            return Err(RecordError::Duplicate(series.name));
        }
        self.series.push(series);
        Ok(())
    }

    /// Copy the columns `names` of `other` that this record lacks, in that order (a name it
    /// already holds is skipped).
    ///
    /// # Errors
    /// [`RecordError`] for a name `other` lacks or a column of another length.
    pub fn copy_missing_from(
        &mut self,
        other: &Record,
        names: &[String],
    ) -> Result<(), RecordError> {
        for n in names {
            if self.get(n).is_none() {
                self.push(Series::new(n.clone(), other.column(n)?.to_vec()))?;
            }
        }
        Ok(())
    }

    /// Number of samples (rows).
    pub fn rows(&self) -> usize {
        self.series.first().map_or(0, |s| s.values.len())
    }

    /// The columns in order.
    pub fn series(&self) -> &[Series] {
        &self.series
    }

    /// The columns in order, taken out of the record (its metadata is dropped with it: take
    /// [`Record::metadata`] first), so that a caller can hand the samples on without a copy.
    pub fn into_series(self) -> Vec<Series> {
        self.series
    }

    /// The column names in order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.series.iter().map(|s| s.name.as_str())
    }

    /// A column's samples by name.
    pub fn get(&self, name: &str) -> Option<&[f64]> {
        self.series
            .iter()
            .find(|s| s.name == name)
            .map(|s| s.values.as_slice())
    }

    /// A column's samples by name, or an error naming it and the columns present.
    pub fn column(&self, name: &str) -> Result<&[f64], RecordError> {
        self.get(name).ok_or_else(|| {
            let names: Vec<&str> = self.names().collect();
            let available = if names.len() > 8 {
                format!("{}, … ({} columns)", names[..8].join(", "), names.len())
            } else if names.is_empty() {
                "no columns".to_string()
            } else {
                names.join(", ")
            };
            RecordError::Missing {
                wanted: name.to_string(),
                available,
            }
        })
    }

    /// One of the project's columns.
    pub fn quantity(&self, column: Column) -> Result<&[f64], RecordError> {
        self.column(&column.name())
    }

    /// The sample time, s, from a uniformly spaced `time_s` column (relative spread of the
    /// steps under 1e-6, at least 2 samples).
    pub fn sample_time(&self) -> Result<f64, RecordError> {
        let t = self.quantity(Column::Time).map_err(|_| {
            RecordError::SampleTime("no time_s column; give the sample rate".into())
        })?;
        uniform_step(t)
    }
}

/// The step of uniformly spaced, increasing sample times `t` (s).
pub fn uniform_step(t: &[f64]) -> Result<f64, RecordError> {
    if t.len() < 2 {
        return Err(RecordError::SampleTime(format!(
            "time_s has {} sample(s); at least 2 are needed for a sample rate",
            t.len()
        )));
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(RecordError::SampleTime(format!(
            "time_s does not increase (from {} s to {} s)",
            t[0],
            t[t.len() - 1]
        )));
    }
    for (i, w) in t.windows(2).enumerate() {
        let step = w[1] - w[0];
        if !((step - dt).abs() <= 1e-6 * dt) {
            return Err(RecordError::SampleTime(format!(
                "time_s is not uniformly spaced: step {step} s at row {} against {dt} s on average",
                i + 2
            )));
        }
    }
    Ok(dt)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Only the missing columns are copied, in the order named; a name the source lacks is an
    /// error (hand-built records).
    #[test]
    fn copy_missing_from_skips_present_columns() {
        let mut out = Record::default();
        out.push(Series::new("a", vec![1.0, 2.0])).unwrap();
        let mut src = Record::default();
        src.push(Series::new("b", vec![3.0, 4.0])).unwrap();
        src.push(Series::new("a", vec![9.0, 9.0])).unwrap();
        out.copy_missing_from(&src, &["a".into(), "b".into()])
            .unwrap();
        assert_eq!(out.names().collect::<Vec<_>>(), ["a", "b"]);
        assert_eq!(out.get("a"), Some(&[1.0, 2.0][..]));
        assert_eq!(out.get("b"), Some(&[3.0, 4.0][..]));
        assert!(out.copy_missing_from(&src, &["c".into()]).is_err());
    }

    /// The samples leave the record without a copy (the same allocation).
    #[test]
    fn into_series_hands_the_samples_on() {
        let r = Record::new(vec![Series::new("time_s", vec![0.0, 0.5])]).unwrap();
        let before = r.series()[0].values.as_ptr();
        let series = r.into_series();
        assert_eq!(series[0].values.as_ptr(), before);
        assert_eq!(series[0].unit, "s");
    }

    #[test]
    fn columns_of_unequal_length_or_one_name_are_refused() {
        let e = Record::new(vec![
            Series::new("time_s", vec![0.0, 1.0]),
            Series::new("b1_q1", vec![0.0]),
        ])
        .unwrap_err();
        assert_eq!(e.to_string(), "column b1_q1 has 1 samples but time_s has 2");
        let e = Record::new(vec![
            Series::new("x", vec![0.0]),
            Series::new("x", vec![1.0]),
        ])
        .unwrap_err();
        assert_eq!(e, RecordError::Duplicate("x".into()));
    }

    #[test]
    fn units_come_from_the_names_and_missing_columns_are_named() {
        let r = Record::new(vec![
            Series::new("time_s", vec![0.0, 0.001, 0.002]),
            Series::new("b2_acc1_mps2", vec![1.0, 2.0, 3.0]),
            Series::new("strain_gauge", vec![0.0; 3]),
        ])
        .unwrap();
        assert_eq!(r.series()[1].unit, "m/s^2");
        assert_eq!(r.series()[2].unit, "");
        assert_eq!(r.rows(), 3);
        assert!((r.sample_time().unwrap() - 0.001).abs() < 1e-15);
        let e = r.column("b1_acc1_mps2").unwrap_err().to_string();
        assert_eq!(
            e,
            "no column b1_acc1_mps2 (the record has time_s, b2_acc1_mps2, strain_gauge)"
        );
    }

    #[test]
    fn the_sample_time_needs_uniform_increasing_times() {
        assert!(uniform_step(&[0.0]).is_err());
        assert!(uniform_step(&[1.0, 1.0]).is_err());
        assert!(uniform_step(&[0.0, 1.0, 3.0]).is_err());
        assert!(uniform_step(&[0.0, f64::NAN, 2.0]).is_err());
        assert!((uniform_step(&[0.0, 0.5, 1.0]).unwrap() - 0.5).abs() < 1e-15);
    }
}

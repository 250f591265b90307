//! Impact-test records from CSV and UFF 58, and averaged FRFs written as UFF 58 (docs/model.md §7).
//!
//! **CSV (long format).** One row per sample, header with the columns
//! `time_s`, `force_n` (hammer force, N), `response_mps2` (accelerometer, m/s²), and optionally
//! `station_xi` (impact station, span fraction ξ; default 1 for every row) and `hit` (hit number
//! at that station; default: one hit per station). Consecutive rows with the same `station_xi`
//! and `hit` form one record; every record must have the same length and the same, uniform
//! sample time, read from `time_s`.
//!
//! **UFF 58 time records.** Each hit is a pair of datasets 58 of function type 1 (time
//! response) with real ordinates and an even abscissa (the sample time): the **force** record
//! has ordinate specific data type 13 (excitation force), the **response** record any other
//! (12, acceleration, as usual). The two of a hit share `load_case` (the hit number) and
//! `reference_node` (the impact node), and the station is `ξ = reference_node / 1000`
//! (nodes numbered in per-mille of the span: node 125 is ξ = 0.125).
//!
//! **UFF 58 FRFs.** [`frf_datasets`] writes, per station, `H1` (function type 4, complex,
//! (m/s²)/N) and the coherence (function type 6, real), with the same node convention.

use std::fmt;
use std::path::Path;

use num_complex::Complex64;
use rotorstate::modal_test::{HitRecord, ModalTestResult};

use rotorstate::record::Record;

use crate::uff::{Abscissa, AxisSpec, Ordinate, Uff58};

/// Records of an impact test and their sampling frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct ImpactRecords {
    /// Sampling frequency, Hz.
    pub sample_rate: f64,
    /// The hits, in file order.
    pub hits: Vec<HitRecord>,
}

/// Why impact-test records cannot be read.
#[derive(Debug, Clone, PartialEq)]
pub struct ImpactIoError(pub String);

impl fmt::Display for ImpactIoError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ImpactIoError {}

/// Why an impact-test file cannot be read, or the FRFs written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ImpactFileError {
    /// The CSV could not be read.
    #[error(transparent)]
    Record(#[from] crate::record::RecordIoError),
    /// The UFF file could not be read.
    #[error(transparent)]
    Uff(#[from] crate::uff::UffError),
    /// The CSV's records are not an impact test (the message names the file).
    #[error(transparent)]
    Csv(#[from] ImpactIoError),
    /// The UFF file's datasets are not an impact test.
    #[error("reading {path}")]
    UffContent {
        /// The file.
        path: String,
        /// Why.
        #[source]
        error: ImpactIoError,
    },
    /// The FRF file could not be written.
    #[error("writing {path}")]
    Write {
        /// The file.
        path: String,
        /// Why.
        #[source]
        error: std::io::Error,
    },
}

/// The layout of an impact-test file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImpactFormat {
    /// The long-format CSV of the module docs: `time_s`, `force_n`, `response_mps2`
    /// [, `station_xi`][, `hit`].
    Csv,
    /// UFF 58 time records (ASCII or binary).
    Uff,
}

impl ImpactFormat {
    /// The format a file's extension implies: `.uff` or `.unv` → UFF, anything else → CSV.
    pub fn of(path: &Path) -> ImpactFormat {
        match path.extension().and_then(|e| e.to_str()) {
            Some("uff" | "unv") => ImpactFormat::Uff,
            _ => ImpactFormat::Csv,
        }
    }
}

/// `csv` or `uff` ([`rotorstate::config::choice`]).
impl std::str::FromStr for ImpactFormat {
    type Err = rotorstate::config::ConfigError;
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let named = [("csv", ImpactFormat::Csv), ("uff", ImpactFormat::Uff)];
        rotorstate::config::choice(text, &named)
    }
}

/// The impact records of `path` in `format` (by default, [`ImpactFormat::of`] its extension).
pub fn read_impact_file(
    path: &Path,
    format: Option<ImpactFormat>,
) -> Result<ImpactRecords, ImpactFileError> {
    let name = path.display().to_string();
    if format.unwrap_or(ImpactFormat::of(path)) == ImpactFormat::Uff {
        let sets = crate::uff::read_uff58_file(path)?;
        return impact_from_uff(&sets)
            .map_err(|error| ImpactFileError::UffContent { path: name, error });
    }
    Ok(impact_from_record(&crate::record::read_csv(path)?, &name)?)
}

/// Write the averaged FRFs of `result` ([`frf_datasets`]) to `path` as ASCII UFF 58,
/// atomically.
pub fn write_frf_file(path: &Path, result: &ModalTestResult) -> Result<(), ImpactFileError> {
    let mut bytes = Vec::new();
    let write = |error| ImpactFileError::Write {
        path: path.display().to_string(),
        error,
    };
    crate::uff::write_uff58(&mut bytes, &frf_datasets(result), false).map_err(write)?;
    crate::write_atomically::<std::io::Error>(path, |w| w.write_all(&bytes)).map_err(write)
}

fn err(s: impl Into<String>) -> ImpactIoError {
    ImpactIoError(s.into())
}

fn sample_time(t: &[f64], what: &str) -> Result<f64, ImpactIoError> {
    if t.len() < 2 {
        return Err(err(format!(
            "{what}: {} sample(s): at least 2 are needed",
            t.len()
        )));
    }
    let dt = t[1] - t[0];
    if !(dt.is_finite() && dt > 0.0) {
        return Err(err(format!("{what}: time_s must increase (step {dt} s)")));
    }
    for (i, w) in t.windows(2).enumerate() {
        let d = w[1] - w[0];
        if !((d - dt).abs() <= 1e-6 * dt) {
            return Err(err(format!(
                "{what}: time step {d} s at row {} differs from {dt} s: samples must be uniform",
                i + 2
            )));
        }
    }
    Ok(dt)
}

/// Impact records from a long-format CSV Record read from `source` (see the module
/// documentation; `source` names the file in messages).
///
/// # Errors
/// A missing column (named with those present), a record of fewer than 2 rows, a non-uniform
/// time step, or records with different sample times.
pub fn impact_from_record(record: &Record, source: &str) -> Result<ImpactRecords, ImpactIoError> {
    let col = |n: &str| crate::record::column(record, source, n).map_err(|e| err(e.to_string()));
    let time = col("time_s")?;
    let force = col("force_n")?;
    let response = col("response_mps2")?;
    let station = record.get("station_xi");
    let hit = record.get("hit");
    let rows = record.rows();
    if rows == 0 {
        return Err(err(format!("{source}: no rows")));
    }
    let key = |i: usize| (station.map_or(1.0, |s| s[i]), hit.map_or(0.0, |h| h[i]));
    let mut records = Vec::new();
    let mut start = 0;
    for i in 1..=rows {
        #[allow(clippy::float_cmp)]
        let same = i < rows && key(i) == key(start);
        if !same {
            records.push((start, i));
            start = i;
        }
    }
    let mut sample = None;
    let mut hits = Vec::with_capacity(records.len());
    for (k, &(a, b)) in records.iter().enumerate() {
        let (xi, h) = key(a);
        let what = format!(
            "{}: hit {} (ξ = {xi}, rows {}..{})",
            source,
            k + 1,
            a + 2,
            b + 1
        );
        let dt = sample_time(&time[a..b], &what)?;
        match sample {
            None => sample = Some(dt),
            Some(d0) if (dt - d0).abs() > 1e-6 * d0 => {
                return Err(err(format!(
                    "{what}: sample time {dt} s differs from the first hit's {d0} s"
                )))
            }
            Some(_) => {}
        }
        hits.push(HitRecord {
            station: xi,
            label: if h.is_finite() && h >= 0.0 {
                h as usize
            } else {
                0
            },
            force: force[a..b].to_vec(),
            response: response[a..b].to_vec(),
        });
    }
    let dt = sample.ok_or_else(|| err(format!("{source}: no records")))?;
    Ok(ImpactRecords {
        sample_rate: 1.0 / dt,
        hits,
    })
}

/// Impact records from UFF 58 time records (see the module documentation for the convention).
///
/// # Errors
/// No time records, a record with complex data or an uneven abscissa, a force record without
/// its response (or the other way round), or different sample times.
pub fn impact_from_uff(sets: &[Uff58]) -> Result<ImpactRecords, ImpactIoError> {
    let mut forces: Vec<(i32, i32, f64, Vec<f64>)> = Vec::new();
    let mut responses: Vec<(i32, i32, f64, Vec<f64>)> = Vec::new();
    for (k, d) in sets.iter().enumerate() {
        if d.func_type != 1 {
            continue;
        }
        let what = format!(
            "dataset {} (node {}, load case {})",
            k + 1,
            d.reference_node,
            d.load_case
        );
        let dt = match d.abscissa {
            Abscissa::Even { increment, .. } if increment > 0.0 => increment,
            _ => {
                return Err(err(format!(
                    "{what}: a time record needs an even, increasing abscissa"
                )))
            }
        };
        let Ordinate::Real(v) = &d.data else {
            return Err(err(format!("{what}: a time record must be real")));
        };
        let entry = (d.reference_node, d.load_case, dt, v.clone());
        if d.axes[1].spec_data_type == 13 {
            forces.push(entry);
        } else {
            responses.push(entry);
        }
    }
    if forces.is_empty() {
        return Err(err(
            "no force time records (dataset 58, function type 1, ordinate data type 13)",
        ));
    }
    let mut hits = Vec::with_capacity(forces.len());
    let dt0 = forces[0].2;
    for (node, case, dt, f) in forces {
        let what = format!("force record of node {node}, load case {case}");
        if (dt - dt0).abs() > 1e-9 * dt0 {
            return Err(err(format!(
                "{what}: sample time {dt} s differs from {dt0} s"
            )));
        }
        let r = responses
            .iter()
            .position(|r| r.0 == node && r.1 == case)
            .ok_or_else(|| {
                err(format!(
                    "{what}: no response record with the same node and load case"
                ))
            })?;
        let (_, _, rdt, y) = responses.remove(r);
        if (rdt - dt0).abs() > 1e-9 * dt0 {
            return Err(err(format!("{what}: its response has sample time {rdt} s")));
        }
        hits.push(HitRecord {
            station: node as f64 / 1000.0,
            label: case.max(0) as usize,
            force: f,
            response: y,
        });
    }
    if let Some(r) = responses.first() {
        return Err(err(format!(
            "response record of node {}, load case {} has no force record",
            r.0, r.1
        )));
    }
    Ok(ImpactRecords {
        sample_rate: 1.0 / dt0,
        hits,
    })
}

fn axis(
    spec_data_type: i32,
    length_exp: i32,
    force_exp: i32,
    label: &str,
    units: &str,
) -> AxisSpec {
    AxisSpec {
        spec_data_type,
        length_exp,
        force_exp,
        temperature_exp: 0,
        label: label.into(),
        units: units.into(),
    }
}

fn dataset(
    title: String,
    func_type: i32,
    node: i32,
    (f0, df): (f64, f64),
    data: Ordinate,
    ord: AxisSpec,
    den: AxisSpec,
) -> Uff58 {
    Uff58 {
        id: [
            title,
            "rotorstate modal-test".into(),
            String::new(),
            String::new(),
            String::new(),
        ],
        func_type,
        func_id: 0,
        version: 0,
        load_case: 0,
        response_entity: "blade".into(),
        response_node: 1000,
        response_dir: 3,
        reference_entity: "blade".into(),
        reference_node: node,
        reference_dir: 3,
        ordinate_type: if matches!(data, Ordinate::Complex(_)) {
            6
        } else {
            4
        },
        abscissa: Abscissa::Even {
            min: f0,
            increment: df,
        },
        z_axis_value: 0.0,
        axes: [
            axis(18, 0, 0, "Frequency", "Hz"),
            ord,
            den,
            AxisSpec::default(),
        ],
        data,
    }
}

/// The averaged FRFs of a modal test as datasets 58: per station `H1` (function type 4,
/// complex, (m/s²)/N) then the coherence (function type 6), reference node `round(1000 ξ)`,
/// response node 1000 (the fixed accelerometer at the tip in the usual layout).
pub fn frf_datasets(result: &ModalTestResult) -> Vec<Uff58> {
    let f = &result.frequencies;
    let (f0, df) = (
        f.first().copied().unwrap_or(0.0),
        if f.len() > 1 { f[1] - f[0] } else { 1.0 },
    );
    let mut out = Vec::new();
    for s in &result.stations {
        let node = (s.station * 1000.0).round() as i32;
        let h1: Vec<Complex64> =
            s.h1.iter()
                .map(|v| {
                    if v.is_finite() {
                        *v
                    } else {
                        Complex64::new(0.0, 0.0)
                    }
                })
                .collect();
        out.push(dataset(
            format!("H1 accelerance, impact at xi = {}", s.station),
            4,
            node,
            (f0, df),
            Ordinate::Complex(h1),
            axis(12, 1, 0, "Acceleration", "m/s^2"),
            axis(13, 0, 1, "Force", "N"),
        ));
        let coh: Vec<f64> = s
            .coherence
            .iter()
            .map(|v| if v.is_finite() { *v } else { 0.0 })
            .collect();
        out.push(dataset(
            format!("Coherence, impact at xi = {}", s.station),
            6,
            node,
            (f0, df),
            Ordinate::Real(coh),
            axis(0, 0, 0, "Coherence", ""),
            AxisSpec::default(),
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::uff::{read_uff58, write_uff58};

    #[test]
    fn the_format_is_named_or_taken_from_the_extension() {
        assert_eq!("uff".parse::<ImpactFormat>(), Ok(ImpactFormat::Uff));
        assert_eq!("csv".parse::<ImpactFormat>(), Ok(ImpactFormat::Csv));
        let e = "xlsx".parse::<ImpactFormat>().unwrap_err().to_string();
        assert_eq!(e, "expected csv or uff");
        assert_eq!(ImpactFormat::of(Path::new("hits.unv")), ImpactFormat::Uff);
        assert_eq!(ImpactFormat::of(Path::new("a/hits.uff")), ImpactFormat::Uff);
        assert_eq!(ImpactFormat::of(Path::new("hits.csv")), ImpactFormat::Csv);
        assert_eq!(ImpactFormat::of(Path::new("hits")), ImpactFormat::Csv);
    }

    fn time_record(node: i32, case: i32, force: bool, v: Vec<f64>) -> Uff58 {
        let mut d = dataset(
            "t".into(),
            1,
            node,
            (0.0, 0.01),
            Ordinate::Real(v),
            axis(if force { 13 } else { 12 }, 0, 0, "", ""),
            AxisSpec::default(),
        );
        d.load_case = case;
        d.axes[0] = axis(17, 0, 0, "Time", "s");
        d
    }

    #[test]
    fn uff_time_records_round_trip_into_hits() {
        let sets = vec![
            time_record(250, 1, true, vec![0.0, 1.0, 0.0]),
            time_record(250, 1, false, vec![0.0, 2.0, 3.0]),
            time_record(500, 2, false, vec![1.0, 2.0, 3.0]),
            time_record(500, 2, true, vec![0.0, 5.0, 0.0]),
        ];
        let mut bytes = Vec::new();
        write_uff58(&mut bytes, &sets, false).unwrap();
        let back = read_uff58(&bytes).unwrap();
        let r = impact_from_uff(&back).unwrap();
        assert!((r.sample_rate - 100.0).abs() < 1e-9);
        assert_eq!(r.hits.len(), 2);
        assert_eq!((r.hits[0].station, r.hits[0].label), (0.25, 1));
        assert_eq!(r.hits[1].force, [0.0, 5.0, 0.0]);
        assert_eq!(r.hits[1].response, [1.0, 2.0, 3.0]);
        let e = impact_from_uff(&sets[..1]).unwrap_err().to_string();
        assert_eq!(e, "force record of node 250, load case 1: no response record with the same node and load case");
    }

    #[test]
    fn csv_long_format() {
        let text = "time_s,force_n,response_mps2,station_xi,hit\n0,1,2,0.5,1\n0.01,0,3,0.5,1\n0,4,5,0.5,2\n0.01,0,6,0.5,2\n0,7,8,1,1\n0.01,0,9,1,1\n";
        let t = crate::record::read_csv_from(text.as_bytes(), "t.csv").unwrap();
        let r = impact_from_record(&t, "t.csv").unwrap();
        assert_eq!(r.hits.len(), 3);
        assert_eq!(r.hits[1].force, [4.0, 0.0]);
        assert_eq!((r.hits[2].station, r.hits[2].label), (1.0, 1));
        assert!((r.sample_rate - 100.0).abs() < 1e-9);
        let bad = "time_s,force_n,response_mps2\n0,1,2\n0.01,0,3\n0.03,0,3\n";
        let t = crate::record::read_csv_from(bad.as_bytes(), "b.csv").unwrap();
        assert_eq!(
            impact_from_record(&t, "b.csv").unwrap_err().to_string(),
            "b.csv: hit 1 (ξ = 1, rows 2..4): time step 0.019999999999999997 s at row 3 differs from 0.01 s: samples must be uniform"
        );
    }
}

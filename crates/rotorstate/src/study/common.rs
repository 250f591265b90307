//! What the studies share: running the simulator into memory, reading its columns, the study's
//! own column names, RMS and the named records the studies return for plots and files.

use super::StudyError;
use crate::record::{Column, Derivative, Record, RecordError, Series};
use crate::scenario::Setup;
use crate::sim::{MemorySink, RunSummary, Simulation};

/// A study's time series: the file stem it is written under (`transient_inverse_k2`, …) and the
/// [`Record`] of its columns (docs/architecture.md, "The Record"). The column names beside
/// `time_s` are the study's own ([`TRUE`], [`ESTIMATED`], [`IDENT_COLUMNS`], …): they compare a
/// quantity with its estimate and are not simulator columns.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyRecord {
    /// File stem.
    pub name: String,
    /// The columns (metadata empty: the writer adds configuration and seed).
    pub record: Record,
}

impl StudyRecord {
    /// A column by name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.record.get(name)
    }
}

/// Study column of mode `j`'s true modal coordinate (`q1_true`, `q2_true`; dimensionless):
/// index `j − 1`. The studies estimate at most two modes.
pub const TRUE: [&str; 2] = ["q1_true", "q2_true"];
/// Study column of mode `j`'s estimated modal coordinate (`q1_estimated`, …), as [`TRUE`].
pub const ESTIMATED: [&str; 2] = ["q1_estimated", "q2_estimated"];
/// Columns of the identification records (after `time_s`), all mean-removed: the pitch (rad),
/// the true flapping `q1` recorded through the anti-alias filter and resampler, its estimate,
/// and the estimate from noise-free accelerations (docs/model.md §6), named as [`TRUE`] and
/// [`ESTIMATED`] are (`q1` is in the units of `q`, rad for this articulated blade's flap,
/// docs/model.md §0).
pub const IDENT_COLUMNS: [&str; 4] = [
    "pitch_rad",
    "q1_true",
    "q1_estimated",
    "q1_noise_free_estimate",
];
/// Column of an identified ARX model's simulated flapping `q1`.
pub const ARX_SIMULATED: &str = "q1_arx_simulated";
/// Column of an identified Box–Jenkins model's simulated flapping `q1`.
pub const BJ_SIMULATED: &str = "q1_bj_simulated";

/// A record from `(name, values)` pairs, `time_s` first.
pub(crate) fn study_record(
    name: &str,
    time: Vec<f64>,
    columns: Vec<(&str, Vec<f64>)>,
) -> Result<StudyRecord, StudyError> {
    let mut series = vec![Series::new(Column::Time.name(), time)];
    series.extend(columns.into_iter().map(|(c, v)| Series::new(c, v)));
    let record = Record::new(series).map_err(|e: RecordError| StudyError::Setup(e.to_string()))?;
    Ok(StudyRecord {
        name: name.into(),
        record,
    })
}

/// A finished simulation held in memory.
pub(crate) struct Run {
    pub sink: MemorySink,
    pub summary: RunSummary,
}

impl Run {
    pub fn col(&self, name: &str) -> Vec<f64> {
        self.sink
            .column(name)
            .unwrap_or_else(|| panic!("simulation column {name} missing"))
    }
    /// A simulator column of the project's names.
    pub fn quantity(&self, column: Column) -> Vec<f64> {
        self.col(&column.name())
    }
    /// `time_s`, s.
    pub fn time(&self) -> Vec<f64> {
        self.quantity(Column::Time)
    }
    /// `azimuth_rad`, rad.
    pub fn azimuth(&self) -> Vec<f64> {
        self.quantity(Column::Azimuth)
    }
    /// Blade 1's pitch, rad.
    pub fn pitch(&self) -> Vec<f64> {
        self.quantity(Column::Pitch { blade: 1 })
    }
    /// Blade 1's true modal coordinate `mode` (from 1) differentiated `derivative` times.
    pub fn modal(&self, mode: usize, derivative: Derivative) -> Vec<f64> {
        self.quantity(Column::Modal {
            blade: 1,
            mode,
            derivative,
        })
    }
    /// Accelerations of blade 1's sensors.
    pub fn accelerations(&self, sensors: usize) -> Vec<Vec<f64>> {
        (1..=sensors)
            .map(|sensor| self.quantity(Column::Acceleration { blade: 1, sensor }))
            .collect()
    }
}

/// Simulate `setup` into memory; `progress` gets the fraction done.
pub(crate) fn simulate(setup: &Setup, progress: &mut dyn FnMut(f64)) -> Result<Run, StudyError> {
    let mut sim = Simulation::new(setup)?;
    if !sim.pitch_files().is_empty() {
        return Err(StudyError::Setup(
            "pitch inputs read from files are not supported by the study".into(),
        ));
    }
    let mut sink = MemorySink::new(sim.columns());
    let summary = sim.run(&mut sink, progress)?;
    Ok(Run { sink, summary })
}

/// RMS of `a − b` over `range`.
pub(crate) fn rms_diff(a: &[f64], b: &[f64], range: std::ops::Range<usize>) -> f64 {
    let n = range.len().max(1) as f64;
    (a[range.clone()]
        .iter()
        .zip(&b[range])
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        / n)
        .sqrt()
}

/// Unwrap an azimuth record (rad) ([`crate::spectral::unwrap_azimuth`]).
pub(crate) use crate::spectral::unwrap_azimuth as unwrap;

/// Mean-removed copy.
pub(crate) fn detrend(v: &[f64]) -> Vec<f64> {
    let mut d = v.to_vec();
    crate::numerics::remove_mean(&mut d);
    d
}

/// Variance (mean-removed).
pub(crate) fn variance(v: &[f64]) -> f64 {
    let d = detrend(v);
    d.iter().map(|x| x * x).sum::<f64>() / d.len().max(1) as f64
}

/// Whole-record statistics of a signal, in its unit: RMS `√(Σx²/n)` and peak `max |x|`
/// (NaN for an empty signal).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SignalStats {
    /// Root mean square.
    pub rms: f64,
    /// Largest magnitude.
    pub peak: f64,
}

impl SignalStats {
    /// The statistics of `x`.
    pub fn of(x: &[f64]) -> SignalStats {
        if x.is_empty() {
            return SignalStats {
                rms: f64::NAN,
                peak: f64::NAN,
            };
        }
        SignalStats {
            rms: (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt(),
            peak: x.iter().fold(0.0, |m, v| m.max(v.abs())),
        }
    }
}

//! What the studies share: running the simulator into memory, reading columns, RMS.

use serde::Serialize;

use super::StudyError;
use crate::scenario::Setup;
use crate::sim::{MemorySink, RunSummary, Simulation};

/// A table of time series for plots and Parquet files: `columns[c]` names column `c` with its
/// unit (`time_s`, `q1_true`, …), `values[c][k]` its sample `k`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimeSeries {
    /// File stem (`transient_kinematic_rigid`, …).
    pub name: String,
    /// Column names with units.
    pub columns: Vec<String>,
    /// Column-major values.
    pub values: Vec<Vec<f64>>,
}

impl TimeSeries {
    /// A column by name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns
            .iter()
            .position(|c| c == name)
            .map(|i| self.values[i].as_slice())
    }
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
    /// Accelerations of blade 1's sensors.
    pub fn accelerations(&self, sensors: usize) -> Vec<Vec<f64>> {
        (1..=sensors)
            .map(|i| self.col(&format!("b1_acc{i}_mps2")))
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

/// Unwrap an azimuth record (rad) by adding 2π at every backward jump.
pub(crate) fn unwrap(psi: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(psi.len());
    let mut add = 0.0;
    let mut prev = f64::NAN;
    for &p in psi {
        if p < prev - std::f64::consts::PI {
            add += std::f64::consts::TAU;
        }
        prev = p;
        out.push(p + add);
    }
    out
}

/// Mean-removed copy.
pub(crate) fn detrend(v: &[f64]) -> Vec<f64> {
    let m = v.iter().sum::<f64>() / v.len().max(1) as f64;
    v.iter().map(|x| x - m).collect()
}

/// Variance (mean-removed).
pub(crate) fn variance(v: &[f64]) -> f64 {
    let d = detrend(v);
    d.iter().map(|x| x * x).sum::<f64>() / d.len().max(1) as f64
}

//! `rotorstate calibrate balance` (docs/model.md §8.5): the calibration matrix `H` (loads per
//! volt), its standard errors and residuals as JSON and text, and a run's loads as CSV.

use std::fmt::Write;
use std::path::Path;

use rotorstate::daq::{BalanceCalibration, BALANCE_COMPONENTS};
use rotorstate::record::columns::balance_voltage;
use serde_json::{json, Value};

/// What `calibrate balance` found: the calibration, the RMS residual of each load component
/// (load units), the number of load cases and, when applied to a run, its number of samples.
#[derive(Debug, Clone, Copy)]
pub struct Calibrated<'a> {
    /// `H` with its diagnostics.
    pub cal: &'a BalanceCalibration,
    /// RMS residual per component ([`BalanceCalibration::residual_rms`]).
    pub rms: &'a [f64; 6],
    /// Load cases used.
    pub cases: usize,
    /// Samples of the run `H` was applied to.
    pub run_samples: Option<usize>,
}

/// A 6 × 6 matrix as rows, from its entries `m(i, j)`.
fn rows(m: impl Fn(usize, usize) -> f64) -> Vec<Vec<f64>> {
    (0..6).map(|i| (0..6).map(|j| m(i, j)).collect()).collect()
}

/// The `--json` output.
pub fn json(c: &Calibrated<'_>) -> Value {
    json!({
        "components": BALANCE_COMPONENTS,
        "h": rows(|i, j| c.cal.h[(i, j)]),
        "standard_errors": rows(|i, j| c.cal.standard_errors[(i, j)]),
        "residual_std": c.cal.residual_std,
        "residual_rms": c.rms,
        "samples": c.cal.samples,
        "condition_number": c.cal.condition_number,
        "cases": c.cases,
        "run_samples": c.run_samples,
    })
}

/// The tables printed; `out` is the loads file written, if any.
pub fn text(c: &Calibrated<'_>, out: Option<&Path>) -> String {
    let (cal, mut s) = (c.cal, String::new());
    let _ = writeln!(
        s,
        "Sting-balance calibration y = H x from {} load cases, {} samples (zero-differenced):",
        c.cases, cal.samples
    );
    let head: String = (1..=6)
        .map(|j| format!("{:>14}", balance_voltage(j)))
        .collect();
    let _ = writeln!(s, "{:>4} {head}", "");
    for (i, name) in BALANCE_COMPONENTS.iter().enumerate() {
        let row: String = (0..6)
            .map(|j| format!("{:>14.6e}", cal.h[(i, j)]))
            .collect();
        let _ = writeln!(s, "{name:>4} {row}");
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "{:>4} {:>16} {:>16}", "", "residual σ", "residual RMS");
    for (i, name) in BALANCE_COMPONENTS.iter().enumerate() {
        let (std, rms) = (cal.residual_std[i], c.rms[i]);
        let _ = writeln!(s, "{name:>4} {std:>16.6e} {rms:>16.6e}");
    }
    let _ = writeln!(
        s,
        "condition number of the voltages: {:.3e}",
        cal.condition_number
    );
    if let Some(n) = c.run_samples {
        let wrote = out.map(|o| format!(", wrote {}", o.display()));
        let wrote = wrote.unwrap_or_default();
        let _ = writeln!(s, "applied to {n} run samples{wrote}");
    }
    s
}

/// A run's loads as CSV: the header `X,L,M,Z,Y,N`, then one row per sample (shortest
/// round-trip decimal).
pub fn loads_csv(loads: &[[f64; 6]]) -> String {
    let mut s = BALANCE_COMPONENTS.join(",");
    s.push('\n');
    for row in loads {
        let fields: Vec<String> = row.iter().map(|v| v.to_string()).collect();
        s.push_str(&fields.join(","));
        s.push('\n');
    }
    s
}

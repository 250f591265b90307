//! `rotorstate sensors`: a [`SensitivityReport`] of accelerometer stations (docs/model.md §2,
//! §3.1) as JSON and as tables.

use std::fmt::{self, Write};

use rotorstate::sensor::SensitivityReport;
use serde_json::{json, Value};

use super::format::{finite, hz, num};

/// The stations and rotor a [`SensitivityReport`] was made for.
#[derive(Debug, Clone, Copy)]
pub struct SensorsSummary<'a> {
    /// The report.
    pub report: &'a SensitivityReport,
    /// Stations, m from the axis.
    pub stations_m: &'a [f64],
    /// Rotor speed `Ω`, rad/s.
    pub rotor_speed_rad_s: f64,
    /// Rotor radius `R`, m.
    pub radius_m: f64,
    /// Blade root (hinge offset) `e`, m.
    pub hinge_offset_m: f64,
    /// Modes of the blade (the columns of the characteristic-frequency table).
    pub blade_modes: usize,
    /// Also show the dimensional (SI) matrix and its condition number.
    pub dimensional: bool,
}

/// The column labels of the sensitivity matrix: `[r̄ dη_j/dr̄ (q_j), η_j (q_j'')]` per mode.
fn matrix_columns(k: usize) -> Vec<String> {
    (1..=k)
        .flat_map(|j| [format!("r̄ dη{j}/dr̄ (q{j})"), format!("η{j} (q{j}'')")])
        .collect()
}

impl SensorsSummary<'_> {
    /// The report as JSON: rotor speed (rad/s), modes, each station as `x/R`, m and span
    /// fraction `ξ = (x − e)/(R − e)`, the non-dimensional matrix with its column labels and
    /// condition number (`null` when infinite), the characteristic frequencies `Ω_j(x)/Ω`, and
    /// with `dimensional` the SI matrix and its condition number.
    pub fn json(&self) -> Value {
        let (r, e, report) = (self.radius_m, self.hinge_offset_m, self.report);
        let mut out = json!({
            "rotor_speed_rad_s": self.rotor_speed_rad_s,
            "modes": report.modes,
            "stations": self.stations_m.iter().enumerate().map(|(i, &x)| json!({
                "index": i + 1, "radius_fraction": x / r, "radius_m": x, "span_fraction": (x - e) / (r - e)
            })).collect::<Vec<_>>(),
            "sensitivity_matrix_columns": matrix_columns(report.modes),
            "sensitivity_matrix": report.matrix,
            "condition_number": finite(report.condition_number),
            "characteristic_frequency_per_rev": report.characteristic_frequency_per_rev,
            "note": "non-dimensional: accelerations over Ω²R, time ψ = Ωt, rows [r̄ dη_j/dr̄, η_j]; characteristic frequency Ω_j(x)/Ω, negative when Ω_j(x)² < 0",
        });
        if self.dimensional {
            out["sensitivity_matrix_dimensional"] = json!(report.matrix_dimensional);
            out["condition_number_dimensional"] = finite(report.condition_number_dimensional);
        }
        out
    }

    /// The report as tables: stations with their characteristic frequencies, the
    /// non-dimensional matrix and its condition number.
    pub fn text(&self) -> String {
        let mut s = String::new();
        // Writing into a String cannot fail.
        let _ = self
            .write_stations(&mut s)
            .and_then(|()| self.write_matrix(&mut s));
        s
    }

    fn write_stations(&self, o: &mut String) -> fmt::Result {
        let (r, e, omega) = (self.radius_m, self.hinge_offset_m, self.rotor_speed_rad_s);
        writeln!(
            o,
            "{} sensors, {} modes in the matrix, Ω = {:.4} rad/s ({:.3} Hz); blade root e = {:.4} R",
            self.stations_m.len(),
            self.report.modes,
            omega,
            hz(omega),
            e / r
        )?;
        writeln!(o)?;
        write!(o, "{:>6} {:>9} {:>9} {:>9}", "sensor", "x/R", "x (m)", "ξ")?;
        for j in 1..=self.blade_modes {
            write!(o, " {:>12}", format!("Ω{j}(x)/Ω"))?;
        }
        writeln!(o)?;
        let freq = &self.report.characteristic_frequency_per_rev;
        for (i, (&x, f)) in self.stations_m.iter().zip(freq).enumerate() {
            let xi = (x - e) / (r - e);
            write!(o, "{:>6} {:>9.4} {:>9.4} {:>9.4}", i + 1, x / r, x, xi)?;
            for f in f {
                write!(o, " {:>12}", num(*f, 4))?;
            }
            writeln!(o)?;
        }
        writeln!(o)
    }

    fn write_matrix(&self, o: &mut String) -> fmt::Result {
        let report = self.report;
        writeln!(
            o,
            "Modal sensitivity matrix, non-dimensional (a/(Ω²R) = M [q1, q1'', …]ᵀ, ' = d/dψ):"
        )?;
        write!(o, "{:>6}", "sensor")?;
        for c in &matrix_columns(report.modes) {
            write!(o, " {:>16}", c)?;
        }
        writeln!(o)?;
        for (i, row) in report.matrix.iter().enumerate() {
            write!(o, "{:>6}", i + 1)?;
            for v in row {
                write!(o, " {:>16}", num(*v, 5))?;
            }
            writeln!(o)?;
        }
        writeln!(o)?;
        let cond = report.condition_number;
        if cond.is_finite() {
            writeln!(o, "Condition number (non-dimensional): {}", num(cond, 4))?;
        } else {
            writeln!(o, "Condition number (non-dimensional): inf — the matrix is singular or has fewer rows than columns")?;
        }
        if self.dimensional {
            let cond_dim = report.condition_number_dimensional;
            writeln!(o, "Condition number (dimensional, SI, time in s): {cond_dim:.4e}  (depends on the unit of time)")?;
        }
        writeln!(
            o,
            "Ω_j(x)/Ω is the characteristic frequency of sensor i for mode j (negative: Ω_j(x)² < 0)."
        )
    }
}

//! `rotorstate spillover`: a [`SpilloverReport`] (docs/model.md §4) as JSON and as tables.

use std::fmt::{self, Write};

use rotorstate::spillover::SpilloverReport;
use serde_json::{json, Value};

use super::format::{finite, num};

/// Where the spillover amplitudes of a report's bias came from: blade `blade` (from 1) of the
/// file named `source`.
#[derive(Debug, Clone, Copy)]
pub struct AmplitudeSource<'a> {
    /// Blade whose true spillover modes were fitted.
    pub blade: usize,
    /// The file, as shown.
    pub source: &'a str,
}

/// The `warning:` line for spillover amplitudes fitted from `path` over its whole record of
/// `revolutions` (fewer than [`rotorstate::numerics::MIN_REVOLUTIONS`]: the start-up
/// transient is included, [`rotorstate::spillover::MeasuredAmplitudes::whole_record`]).
pub fn whole_record_warning(path: &std::path::Path, revolutions: f64) -> String {
    format!(
        "warning: {}: the azimuth spans only {revolutions:.4} revolutions (fewer than {}): the spillover amplitudes are fitted over the whole record, start-up transient included, and are rough",
        path.display(),
        rotorstate::numerics::MIN_REVOLUTIONS
    )
}

/// The report as JSON: arrangement, stations `x/R`, mode counts, the objective
/// `Σ_n ‖T(jnΩ)‖²`, the worst-case gain per harmonic and estimated mode, and the bias
/// `T(jnΩ) q_S,n` (rad) where amplitudes were given.
pub fn json(report: &SpilloverReport) -> Value {
    json!({
        "arrangement": report.arrangement.name(),
        "stations": report.stations,
        "modes": report.modes,
        "spillover_modes": report.spillover_modes,
        "objective": finite(report.objective),
        "gain": report.harmonics.iter().map(|h| json!({
            "harmonic": h.harmonic,
            "gain": h.gain.iter().map(|&g| finite(g)).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "bias": report.harmonics.iter().filter_map(|h| h.bias.as_ref().map(|b| json!({
            "harmonic": h.harmonic,
            "bias": b.iter().map(|c| json!({"re": c.re, "im": c.im})).collect::<Vec<_>>(),
        }))).collect::<Vec<_>>(),
    })
}

/// The report as tables: the worst-case bias gain per harmonic and estimated mode, the
/// objective, and the bias per harmonic when `amplitudes` says where they came from.
pub fn text(report: &SpilloverReport, amplitudes: Option<AmplitudeSource>) -> String {
    let mut s = String::new();
    // Writing into a String cannot fail.
    let _ = write_text(&mut s, report, amplitudes);
    s
}

fn write_text(
    o: &mut String,
    report: &SpilloverReport,
    amplitudes: Option<AmplitudeSource>,
) -> fmt::Result {
    let st: Vec<String> = report.stations.iter().map(|s| format!("{s:.3}")).collect();
    writeln!(
        o,
        "Spillover into {} estimated mode(s) from {} spillover mode(s), {} arrangement, sensors at [{}] R",
        report.modes,
        report.spillover_modes,
        report.arrangement.name(),
        st.join(", ")
    )?;
    writeln!(o, "Worst-case bias gain per harmonic: the largest |T(jnΩ) q_S| for unit spillover amplitudes, per estimated mode.")?;
    write!(o, "{:>8}", "harmonic")?;
    for j in 1..=report.modes {
        write!(o, " {:>14}", format!("mode {j}"))?;
    }
    writeln!(o)?;
    for h in &report.harmonics {
        write!(o, "{:>8}", h.harmonic)?;
        for g in &h.gain {
            write!(o, " {:>14}", num(*g, 5))?;
        }
        writeln!(o)?;
    }
    writeln!(o, "objective Σ_n ‖T(jnΩ)‖² = {}", num(report.objective, 5))?;
    if let Some(a) = amplitudes {
        writeln!(o)?;
        writeln!(o, "Bias T(jnΩ) q_S,n of the estimated modes for the spillover harmonics of blade {} in {}:", a.blade, a.source)?;
        for h in &report.harmonics {
            if let Some(b) = &h.bias {
                let v: Vec<String> = b
                    .iter()
                    .map(|c| format!("{:+.4e}{:+.4e}j", c.re, c.im))
                    .collect();
                writeln!(o, "  {}/rev: {}", h.harmonic, v.join(", "))?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_whole_record_warning_names_the_file_and_the_revolutions() {
        let w = whole_record_warning(std::path::Path::new("sim.csv"), 1.5);
        assert!(
            w.starts_with(
                "warning: sim.csv: the azimuth spans only 1.5000 revolutions (fewer than "
            ),
            "{w}"
        );
        assert!(
            w.ends_with("start-up transient included, and are rough"),
            "{w}"
        );
    }
}

//! `rotorstate design-filter`: an [`InverseFilterReport`] (docs/model.md §3.2, §3.5) as tables.
//! Its JSON is the report's own `Serialize` form.

use std::fmt::{self, Write};

use rotorstate::estimate::InverseFilterReport;

use super::format::num;

/// The design as text: stations `x/R`, `Ω` (rad/s), `α` (rad/s and per rev), the roots of
/// `det D_K(s)` and the filter poles (rad/s), the errors at harmonics `1..harmonics` and the
/// digital realisation.
pub fn text(r: &InverseFilterReport, harmonics: usize) -> String {
    let mut s = String::new();
    // Writing into a String cannot fail.
    let _ = write_text(&mut s, r, harmonics);
    for w in &r.warnings {
        let _ = writeln!(s, "warning: {w}");
    }
    s
}

fn write_text(o: &mut String, r: &InverseFilterReport, harmonics: usize) -> fmt::Result {
    let stations: Vec<String> = r.stations.iter().map(|s| format!("{s:.3}")).collect();
    writeln!(
        o,
        "Inverse-model filter, K = {} mode(s) from sensor(s) at [{}] R, Ω = {:.3} rad/s, fs = {} Hz",
        r.modes,
        stations.join(", "),
        r.rotor_speed,
        r.sample_rate
    )?;
    let bound = r
        .error_bound
        .map(|e| format!("  (largest α with error ≤ {e} at harmonics 1..{harmonics})"));
    writeln!(
        o,
        "α = {:.4} rad/s = {:.4}/rev{}",
        r.alpha,
        r.alpha_per_rev,
        bound.unwrap_or_default()
    )?;
    writeln!(o)?;
    writeln!(
        o,
        "{:>26} {:>26}",
        "roots of det D_K(s) (rad/s)", "filter poles (rad/s)"
    )?;
    for (d, p) in r.det_roots.iter().zip(&r.poles) {
        writeln!(
            o,
            "{:>12.4} {:>+12.4}j {:>12.4} {:>+12.4}j",
            d.re, d.im, p.re, p.im
        )?;
    }
    writeln!(o)?;
    writeln!(
        o,
        "{:>8} {:>16} {:>16} {:>20}",
        "harmonic", "magnitude ε", "|F D_K − I|", "digital |F D_K − I|"
    )?;
    for e in &r.errors {
        writeln!(
            o,
            "{:>8} {:>16} {:>16} {:>20}",
            e.harmonic,
            num(e.magnitude_error, 5),
            num(e.complex_error, 5),
            num(e.discrete_complex_error, 5)
        )?;
    }
    writeln!(o)?;
    writeln!(
        o,
        "Digital realisation: {:?}, {} cascades of second-order sections (see --json for the coefficients).",
        r.discretisation,
        r.sections.len()
    )
}

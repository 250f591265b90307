//! `rotorstate fit-shape`: a [`ShapeFit`] by the F-test (docs/model.md §1.4) as JSON and as
//! the order table with the selected polynomial.

use std::fmt::{self, Write};

use rotorstate::blade::fit::elastodyn_lines;
use rotorstate::blade::{FitOptions, ShapeFit};
use serde_json::{json, Value};

use super::format::finite;

/// The fit as JSON: points, selected order, powers and coefficients of `η(ξ) = Σ c_p ξ^p`, the
/// critical F, each order's step (coefficients, residual sum of squares, F) and the ElastoDyn
/// coefficients `x² … x⁶` (docs/model.md §7.5) when they exist.
pub fn json(fit: &ShapeFit, options: &FitOptions, elastodyn: Option<[f64; 5]>) -> Value {
    json!({
        "points": fit.points,
        "order": fit.order,
        "powers": fit.powers,
        "coefficients": fit.coefficients,
        "critical_f": options.critical_f,
        "table": fit.table.iter().map(|s| json!({
            "order": s.order,
            "coefficients": s.coefficients,
            "residual_sum_squares": s.residual_sum_squares,
            "f_statistic": s.f_statistic.map(finite),
        })).collect::<Vec<_>>(),
        "elastodyn_coefficients": elastodyn,
    })
}

/// The fit as text: the order table with the F statistic of each step, the selected
/// polynomial, the `[[blade.shape]]` to paste and the ElastoDyn lines; `source` names the data.
pub fn text(
    fit: &ShapeFit,
    options: &FitOptions,
    elastodyn: Option<[f64; 5]>,
    source: &str,
) -> String {
    let mut s = String::new();
    // Writing into a String cannot fail.
    let _ = write_text(&mut s, fit, options, elastodyn, source);
    s
}

fn write_text(
    o: &mut String,
    fit: &ShapeFit,
    options: &FitOptions,
    elastodyn: Option<[f64; 5]>,
    source: &str,
) -> fmt::Result {
    let (points, first) = (fit.points, options.first_power);
    writeln!(o, "{points} points from {source}; powers of ξ from {first}")?;
    writeln!(o)?;
    writeln!(
        o,
        "{:>6} {:>13} {:>22} {:>12}",
        "order", "coefficients", "residual sum of squares", "F"
    )?;
    for s in &fit.table {
        let f = match s.f_statistic {
            None => "—".to_string(),
            Some(f) if f.is_infinite() => "inf".to_string(),
            Some(f) => format!("{f:.3}"),
        };
        let mark = if s.order == fit.order {
            "  ← selected"
        } else {
            ""
        };
        writeln!(
            o,
            "{:>6} {:>13} {:>22.6e} {:>12}{mark}",
            s.order, s.coefficients, s.residual_sum_squares, f
        )?;
    }
    writeln!(o)?;
    writeln!(
        o,
        "Selected order {} (the next order's F fell below {} or the highest order was reached):",
        fit.order, options.critical_f
    )?;
    let terms: Vec<String> = fit
        .powers
        .iter()
        .zip(&fit.coefficients)
        .map(|(p, c)| format!("{c:+.5} ξ^{p}"))
        .collect();
    writeln!(o, "  η(ξ) = {}", terms.join(" "))?;
    writeln!(o)?;
    writeln!(
        o,
        "As a modal-blade mode (paste into [blade], add its frequency):"
    )?;
    writeln!(o, "  [[blade.shape]]")?;
    if let Some(p) = fit.powers.first() {
        writeln!(o, "  first_power = {p}")?;
    }
    let c: Vec<String> = fit.coefficients.iter().map(|c| format!("{c:.6}")).collect();
    writeln!(o, "  coefficients = [{}]", c.join(", "))?;
    if let Some(e) = elastodyn {
        writeln!(o)?;
        writeln!(
            o,
            "OpenFAST ElastoDyn coefficients (x² … x⁶, rescaled to sum to 1):"
        )?;
        write!(o, "{}", elastodyn_lines("BldFl1Sh", "Flap mode 1", &e))?;
    }
    Ok(())
}

//! §VI: the four estimators from non-zero initial conditions.

use rotorstate::study::{StudyRecord, Transients, TransientsVerdict, ESTIMATED, TRUE};

use super::{e, f4, join, leave_room_for_legend, series_chart, table, verdict};
use crate::plot::{LineChart, PlotError, Series};

/// The verdict's words (also `transients.verdict` in metrics.json).
pub fn words(v: &TransientsVerdict) -> String {
    format!(
        "All four estimators converge from the offset start; in steady state the K = 2 filter's flapping error ({:.2e} rad) is {} the K = 1 filter's ({:.2e} rad): estimating the first bending mode removes its spillover. The kinematic observer is exact on the rigid blade ({:.2e} rad) and biased by bending on the flexible one ({:.2e} rad).",
        v.inverse_k2,
        if v.reproduced { "below" } else { "NOT below" },
        v.inverse_k1,
        v.kinematic_rigid,
        v.kinematic_flexible,
    )
}

/// Column heads of the §VI table.
pub(super) const HEAD: [&str; 6] = [
    "estimator",
    "stations (x/R)",
    "α (/rev)",
    "RMS error, whole record (q1 / q2)",
    "RMS error, steady (q1 / q2)",
    "|β̂1 − β1| 1/rev (rad)",
];

/// A short legend label for a run key.
fn short(key: &str) -> &str {
    match key {
        "kinematic_rigid" => "kinematic, rigid blade",
        "kinematic_flexible" => "kinematic, flexible blade",
        "inverse_k1" => "inverse K = 1",
        "inverse_k2" => "inverse K = 2",
        other => other,
    }
}

/// The section: flapping time histories, the error table, the harmonic errors, the verdict.
pub(super) fn html(t: &Transients, records: &[StudyRecord]) -> Result<String, PlotError> {
    let mut b = format!(
        "<h2>§VI Estimators from non-zero initial conditions (forward flight, μ = {})</h2>",
        t.advance_ratio
    );
    b += "<div class=\"figs\">";
    for r in &t.runs {
        let name = format!("transient_{}", r.key);
        if let Some(rec) = records.iter().find(|x| x.name == name) {
            b += &series_chart(
                rec,
                0..rec.record.rows(),
                &r.label,
                "flapping q1 (rad)",
                &[(TRUE[0], "true"), (ESTIMATED[0], "estimated")],
            )?;
        }
    }
    b += "</div>";
    let rows: Vec<Vec<String>> = t
        .runs
        .iter()
        .map(|r| {
            vec![
                r.label.clone(),
                join(&r.stations, ", ", |x| format!("{x:.2}")),
                r.alpha_per_rev.map(f4).unwrap_or("—".into()),
                join(&r.rms_error, " / ", e),
                join(&r.rms_error_steady, " / ", e),
                e(r.harmonics.get(1).map(|h| h.error).unwrap_or(f64::NAN)),
            ]
        })
        .collect();
    b += &table(&HEAD, &rows);
    let mut hc = LineChart::new(
        "Steady-state flapping harmonics, |estimate − truth|",
        "harmonic n (/rev)",
        "log10 |error| (rad)",
    );
    hc.size = (540, 360);
    for r in &t.runs {
        hc = hc.with(Series::line(
            short(&r.key),
            r.harmonics
                .iter()
                .map(|h| (h.harmonic as f64, h.error.max(1e-16).log10()))
                .collect(),
        ));
    }
    leave_room_for_legend(&mut hc);
    b += &hc.to_svg()?;
    b += &verdict(&words(&t.verdict), t.verdict.reproduced);
    Ok(b)
}

//! The sensor-location rationale.

use rotorstate::study::{PlacementSection, PlacementVerdict};

use super::{e, esc, f4, join, leave_room_for_legend, table, verdict};
use crate::plot::{LineChart, PlotError, Series};

/// The verdict's words (also `placement.verdict` in metrics.json).
pub fn words(v: &PlacementVerdict) -> String {
    format!(
        "One sensor: the spillover objective is smallest at {:.3} R (J = {:.3e}); it is {:.0}x larger at 90% R than at 10% R. Two sensors (K = 2): {} R.",
        v.best_k1_station,
        v.best_k1_objective,
        v.tip_to_root,
        join(&v.best_k2_stations, ", ", |x| format!("{x:.3}"))
    )
}

/// The section: the objective along the span, the best placements, the verdict.
pub(super) fn html(p: &PlacementSection) -> Result<String, PlotError> {
    let mut b = String::from("<h2>Sensor-location rationale</h2>");
    b += &format!("<p>Objective: {}.</p>", esc(&p.objective));
    let mut pc = LineChart::new(
        "Spillover objective of one sensor along the span (K = 1)",
        "sensor station x/R",
        "log10 J",
    );
    pc.size = (720, 340);
    pc = pc.with(Series::line(
        "J(x)",
        p.profile_k1
            .iter()
            .map(|(x, j)| (*x, j.max(1e-300).log10()))
            .collect(),
    ));
    leave_room_for_legend(&mut pc);
    b += &pc.to_svg()?;
    let mut rows = vec![
        vec![
            "K = 1 best".into(),
            join(&p.best_k1.stations, ", ", f4),
            e(p.best_k1.objective),
        ],
        vec!["K = 1 at 10% R".into(), "0.1".into(), e(p.objective_root)],
        vec!["K = 1 at 90% R".into(), "0.9".into(), e(p.objective_tip)],
        vec![
            "K = 2 best".into(),
            join(&p.best_k2.stations, ", ", f4),
            e(p.best_k2.objective),
        ],
    ];
    for (i, r) in p.runners_up_k2.iter().take(3).enumerate() {
        rows.push(vec![
            format!("K = 2 runner-up {}", i + 1),
            join(&r.stations, ", ", f4),
            e(r.objective),
        ]);
    }
    b += &table(&["placement", "stations (x/R)", "J"], &rows);
    b += &verdict(&words(&p.verdict), p.verdict.reproduced);
    Ok(b)
}

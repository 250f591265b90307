//! `rotorstate place`: a [`PlacementReport`] of a [`PlacementSpec`] (docs/model.md §4) as JSON
//! and as text.

use std::fmt::{self, Write};

use rotorstate::placement::{Objective, PlacementReport, PlacementSpec};
use serde_json::{json, Value};

use super::format::{finite, num};

/// The objective's name on the command line: `spillover`, `condition` or `efi`.
pub fn objective_name(objective: &Objective) -> &'static str {
    match objective {
        Objective::Spillover { .. } => "spillover",
        Objective::Condition => "condition",
        Objective::EffectiveIndependence => "efi",
    }
}

/// The placement as JSON: objective, modes, the refined best and the best candidate (stations
/// `x/R` and objective), the runners-up, the one-sensor profile along the span, evaluations and
/// candidates.
pub fn json(spec: &PlacementSpec, report: &PlacementReport) -> Value {
    let placed = |stations: &[f64], objective: f64| json!({"stations": stations, "objective": finite(objective)});
    json!({
        "objective": objective_name(&spec.objective),
        "modes": spec.modes,
        "best": placed(&report.best.stations, report.best.objective),
        "best_candidate": placed(&report.best_candidate.stations, report.best_candidate.objective),
        "runners_up": report.runners_up.iter().map(|p| placed(&p.stations, p.objective)).collect::<Vec<_>>(),
        "profile": report.profile.as_ref().map(|p| p.iter().map(|&(x, v)| json!({"station": x, "objective": finite(v)})).collect::<Vec<_>>()),
        "evaluations": report.evaluations,
        "candidates": report.candidates,
    })
}

/// The placement as text: the best stations `x/R` with their objective, the runners-up and
/// every tenth point of the one-sensor profile.
pub fn text(spec: &PlacementSpec, report: &PlacementReport) -> String {
    let mut s = String::new();
    // Writing into a String cannot fail.
    let _ = write_text(&mut s, spec, report);
    s
}

fn write_text(o: &mut String, spec: &PlacementSpec, report: &PlacementReport) -> fmt::Result {
    let fmt = |s: &[f64]| {
        s.iter()
            .map(|x| format!("{x:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    writeln!(
        o,
        "{} sensors for {} mode(s), {} arrangement, objective {} ({} candidates, {} evaluations)",
        spec.sensors,
        spec.modes,
        spec.arrangement.name(),
        objective_name(&spec.objective),
        report.candidates,
        report.evaluations
    )?;
    writeln!(
        o,
        "best (refined):     [{}] R   objective {}",
        fmt(&report.best.stations),
        num(report.best.objective, 6)
    )?;
    writeln!(
        o,
        "best candidate:     [{}] R   objective {}",
        fmt(&report.best_candidate.stations),
        num(report.best_candidate.objective, 6)
    )?;
    for (i, p) in report.runners_up.iter().enumerate() {
        writeln!(
            o,
            "runner-up {:>2}:       [{}] R   objective {}",
            i + 1,
            fmt(&p.stations),
            num(p.objective, 6)
        )?;
    }
    if let Some(profile) = &report.profile {
        writeln!(o)?;
        writeln!(o, "objective along the span (one sensor):")?;
        let step = (profile.len() / 10).max(1);
        for (x, v) in profile.iter().step_by(step) {
            writeln!(o, "  x/R = {x:.3}   {}", num(*v, 6))?;
        }
    }
    Ok(())
}

//! `rotorstate place`: a [`PlacementReport`] of a [`PlacementSpec`] (docs/model.md §4) as JSON
//! and as text.

use std::fmt::{self, Write};

use rotorstate::placement::{
    Objective, PlacementError, PlacementReport, PlacementSpec, PlacementVerdict, CHECK_ERROR_BOUND,
    CHECK_HARMONICS,
};
use serde_json::{json, Value};

use super::format::{finite, num};

/// The objective's name on the command line: `spillover`, `condition` or `efi`.
pub fn objective_name(objective: &Objective) -> &'static str {
    objective.kind().name()
}

/// The one-line message of the library's refusal of `spec`, worded with the options of
/// `place` its values came from (`modes` is `--modes` if given, else they default from
/// `--count`): `placing sensors with --min-spacing = 0.6: …`; a search too large for
/// `--max-evaluations` says what to change.
pub fn error_text(e: &PlacementError, spec: &PlacementSpec, modes: Option<usize>) -> String {
    let list = |v: &[f64]| v.iter().map(f64::to_string).collect::<Vec<_>>().join(",");
    let modes = match modes {
        Some(m) => format!("--modes = {m}"),
        None => format!(
            "--count = {} (the modes default to {})",
            spec.sensors, spec.modes
        ),
    };
    let option = match e {
        PlacementError::TooManyEvaluations { needed, limit, free, candidates } => return format!(
            "the search would evaluate the objective {needed} times ({free} free sensors among {candidates} candidates), more than --max-evaluations = {limit}: use a coarser --grid, a larger --min-spacing, --fixed sensors, or raise --max-evaluations"
        ),
        PlacementError::Spacing(_) | PlacementError::SpacingWiderThanBounds { .. } => {
            format!("--min-spacing = {}", spec.min_spacing)
        }
        PlacementError::CandidateOffBlade { .. } => {
            format!("--candidates = {}", list(spec.candidates.as_deref().unwrap_or(&[])))
        }
        PlacementError::Bounds { .. } => {
            format!("--bounds = {}", list(&[spec.bounds.0, spec.bounds.1]))
        }
        PlacementError::FixedOffBlade { .. } | PlacementError::TooManyFixed { .. } => {
            format!("--fixed = {}", list(&spec.fixed))
        }
        PlacementError::Count(c) if c.field == "grid" => format!("--grid = {}", spec.grid),
        PlacementError::Count(c) if c.field == "modes" => modes,
        PlacementError::Modes { .. } | PlacementError::TooFewSensors { .. } => modes,
        _ => return format!("placing sensors: {e}"),
    };
    format!("placing sensors with {option}: {e}")
}

/// The placement as JSON: objective, modes, the refined best and the best candidate (stations
/// `x/R` and objective), the runners-up, the one-sensor profile along the span, evaluations and
/// candidates; `verdict` (the objective's meaning, stations on a search bound, the inverse
/// filter's own errors at the best stations) and `warnings` (the same in words).
pub fn json(spec: &PlacementSpec, report: &PlacementReport, verdict: &PlacementVerdict) -> Value {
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
        "verdict": verdict,
        "warnings": warnings(verdict),
    })
}

/// The verdict's warnings in words: a sensor stopped by a search bound, an inverse filter the
/// design rule cannot make at the best stations, or one whose complex error at a harmonic is
/// large (above 0.1) although its magnitude error meets the bound.
pub fn warnings(v: &PlacementVerdict) -> Vec<String> {
    let mut w: Vec<String> = v
        .on_search_bound
        .iter()
        .map(|x| format!("the best placement puts a sensor on the search bound {x} R (not the end of the blade): the optimum may lie beyond it; widen --bounds to see"))
        .collect();
    if let Some(f) = &v.filter {
        if let Some(reason) = &f.failure {
            w.push(format!("the inverse filter cannot be designed at the best stations by the rule ε ≤ {CHECK_ERROR_BOUND} at harmonics 1..{CHECK_HARMONICS}: {reason}"));
        }
        let large: Vec<String> = (f.errors.iter())
            .filter(|e| e.complex_error > 0.1)
            .map(|e| format!("{:.2} at {}/rev", e.complex_error, e.harmonic))
            .collect();
        if !large.is_empty() {
            w.push(format!("the inverse filter at the best stations leaves complex errors |F D_K − I| of {}: the estimate will be off in phase or magnitude there whatever the spillover (compare other sets with design-filter)", large.join(", ")));
        }
    }
    w
}

/// The placement as text: the best stations `x/R` with their objective, the runners-up and
/// every tenth point of the one-sensor profile, then the verdict (the objective's meaning, the
/// inverse filter at the best stations) and its warnings.
pub fn text(spec: &PlacementSpec, report: &PlacementReport, verdict: &PlacementVerdict) -> String {
    let mut s = String::new();
    // Writing into a String cannot fail.
    let _ = write_text(&mut s, spec, report);
    let _ = write_verdict(&mut s, verdict);
    s
}

fn write_verdict(o: &mut String, v: &PlacementVerdict) -> fmt::Result {
    writeln!(o)?;
    writeln!(o, "objective {}", v.objective_meaning)?;
    if let Some(f) = &v.filter {
        if let Some(alpha) = f.alpha_per_rev {
            let errors: Vec<String> = (f.errors.iter())
                .map(|e| {
                    format!(
                        "{}/rev ε {} |F D_K − I| {}",
                        e.harmonic,
                        num(e.magnitude_error, 4),
                        num(e.complex_error, 4)
                    )
                })
                .collect();
            writeln!(
                o,
                "inverse filter at the best stations (rule ε ≤ {CHECK_ERROR_BOUND}, harmonics 1..{CHECK_HARMONICS}): α = {alpha:.4}/rev; {}",
                errors.join("; ")
            )?;
        }
    }
    for w in warnings(v) {
        writeln!(o, "warning: {w}")?;
    }
    Ok(())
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_refusal_is_worded_with_the_option_its_value_came_from() {
        use rotorstate::spillover::SpilloverArrangement::Inverse;
        let spec = PlacementSpec {
            min_spacing: 0.6,
            fixed: vec![0.5, 2.0],
            ..PlacementSpec::new(3, 3, Inverse, Objective::Condition)
        };
        let spacing = PlacementError::Spacing(0.6);
        let t = error_text(&spacing, &spec, None);
        assert_eq!(t, "placing sensors with --min-spacing = 0.6: minimum spacing = 0.6 R must be finite and ≥ 0");
        let off = PlacementError::FixedOffBlade {
            station: 2.0,
            root: 0.05,
        };
        assert!(error_text(&off, &spec, None).starts_with("placing sensors with --fixed = 0.5,2: "));
        let few = PlacementError::TooFewSensors {
            objective: "condition",
            modes: 3,
            needed: 3,
            given: 2,
        };
        let t = error_text(&few, &spec, None);
        assert!(
            t.starts_with("placing sensors with --count = 3 (the modes default to 3): "),
            "{t}"
        );
        assert!(error_text(&few, &spec, Some(4)).starts_with("placing sensors with --modes = 4: "));
        let many = PlacementError::TooManyEvaluations {
            needed: 9,
            limit: 5,
            free: 2,
            candidates: 4,
        };
        let t = error_text(&many, &spec, None);
        assert!(t.starts_with("the search would evaluate the objective 9 times (2 free sensors among 4 candidates), more than --max-evaluations = 5"), "{t}");
        let other = PlacementError::Spillover("bad weights".into());
        assert_eq!(
            error_text(&other, &spec, None),
            "placing sensors: spillover objective: bad weights"
        );
    }
}

//! What a placement's numbers mean for the estimator that will use it (docs/model.md §4.4): the
//! objective in words, the sensors the search bounds stopped, and — for the inverse filter —
//! the filter's own approximation error at the recommended stations, which the placement
//! objectives do not see (a set with little spillover can need a slow filter).

use serde::Serialize;

use super::{Objective, PlacementReport, PlacementSpec};
use crate::blade::BladeModes;
use crate::estimate::{AlphaSpec, ErrorMetric, HarmonicError, InverseFilterSpec};
use crate::spillover::SpilloverArrangement;

/// Error bound of the design rule the recommended stations are checked with: the
/// `design-filter` default, magnitude metric (docs/model.md §3.2).
pub const CHECK_ERROR_BOUND: f64 = 0.05;
/// Harmonics `1..H` of that check (the papers' design rule).
pub const CHECK_HARMONICS: usize = 4;

/// The inverse filter designed by the rule (`ε ≤` [`CHECK_ERROR_BOUND`] at harmonics
/// `1..=`[`CHECK_HARMONICS`]) at the recommended stations.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FilterCheck {
    /// The rule's degree of stability `α`, per rev (`None` when the bound cannot be met).
    pub alpha_per_rev: Option<f64>,
    /// Errors at harmonics `1..H`, magnitude `ε = |1 − |g||` and complex `|F D_K − I|`
    /// (empty when the bound cannot be met).
    pub errors: Vec<HarmonicError>,
    /// Why the design failed, when it did (the library's message).
    pub failure: Option<String>,
}

/// The meaning of the best placement ([`assess`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlacementVerdict {
    /// What the objective value is, in words with its unit.
    pub objective_meaning: &'static str,
    /// Free stations of the best placement (radius fractions) lying on a search bound that is
    /// not the end of the blade: the optimum may lie beyond it.
    pub on_search_bound: Vec<f64>,
    /// The inverse filter at the best stations (inverse arrangement with as many sensors as
    /// modes; `None` otherwise).
    pub filter: Option<FilterCheck>,
}

impl Objective {
    /// What the value of this objective is, with its unit (docs/model.md §4).
    pub fn meaning(&self) -> &'static str {
        match self {
            Objective::Spillover { .. } => "spillover: Σ_n w_n ‖T(jnΩ) q̄_S,n‖², the squared bias the spillover modes put into the estimated modes, summed over harmonics 1..H (units of q², per unit spillover amplitude when none is measured); lower is better",
            Objective::Condition => "condition: the 2-norm condition number of the sensor matrix (dimensionless, ≥ 1), the factor by which a relative sensor error can grow in the estimate; lower is better",
            Objective::EffectiveIndependence => "efi: −ln det(ΦᵀΦ) of the mode-shape matrix at the stations (dimensionless), the information the sensors carry about the modes; lower is better",
        }
    }
}

/// Tolerance of "on a bound", radius fraction (the refinement's golden-section resolution is far
/// finer than the grid; a station within this of a bound is on it).
const ON_BOUND: f64 = 1e-6;

/// Assess the best placement of `report` for `spec` on `blade`; `sample_rate` (Hz) is the rate
/// the filter would run at.
pub fn assess(
    blade: &BladeModes,
    spec: &PlacementSpec,
    report: &PlacementReport,
    sample_rate: f64,
) -> PlacementVerdict {
    let root = blade.root / blade.radius;
    let (lo, hi) = spec.bounds;
    let limiting = |x: f64| {
        let at_lo = (x - lo).abs() < ON_BOUND && lo > root + ON_BOUND;
        let at_hi = (x - hi).abs() < ON_BOUND && hi < 1.0 - ON_BOUND;
        let fixed = spec.fixed.iter().any(|f| (f - x).abs() < ON_BOUND);
        (at_lo || at_hi) && !fixed
    };
    let stations = &report.best.stations;
    let inverse = spec.arrangement == SpilloverArrangement::Inverse;
    PlacementVerdict {
        objective_meaning: spec.objective.meaning(),
        on_search_bound: stations.iter().copied().filter(|&x| limiting(x)).collect(),
        filter: (inverse && stations.len() == spec.modes)
            .then(|| filter_check(blade, spec.modes, stations, sample_rate)),
    }
}

/// The design rule's inverse filter for the first `modes` modes at `stations` (x/R).
fn filter_check(blade: &BladeModes, modes: usize, stations: &[f64], fs: f64) -> FilterCheck {
    let rule = AlphaSpec::ErrorBound {
        bound: CHECK_ERROR_BOUND,
        metric: ErrorMetric::Magnitude,
    };
    let radii = stations.iter().map(|x| x * blade.radius).collect();
    let designed = blade
        .truncated(modes)
        .map_err(|e| e.to_string())
        .and_then(|nominal| {
            InverseFilterSpec::new(modes, radii, rule, CHECK_HARMONICS, fs)
                .design(&nominal)
                .map_err(|e| e.to_string())
        });
    match designed {
        Ok(f) => FilterCheck {
            alpha_per_rev: Some(f.report().alpha_per_rev),
            errors: f.report().errors.clone(),
            failure: None,
        },
        Err(e) => FilterCheck {
            alpha_per_rev: None,
            errors: Vec::new(),
            failure: Some(e),
        },
    }
}

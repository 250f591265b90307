//! The sensor-location rationale (docs/model.md §4): the spillover objective along the span for
//! one sensor, the best station for K = 1 and the best pair for K = 2, weighted by the
//! forward-flight spillover amplitudes of Table 1's run.

use num_complex::Complex64;
use serde::Serialize;

use super::{HARMONICS, ROOT_STATION, TIP_STATION};
use crate::blade::BladeModes;
use crate::placement::{place, Objective, Placement, PlacementSpec};
use crate::spillover::SpilloverArrangement;
use crate::study::{Stage, StudyError};

/// The sensor-location rationale (docs/model.md §4).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlacementSection {
    /// The objective minimised.
    pub objective: String,
    /// Spillover objective of one sensor (K = 1) along the span: `(x/R, J)`.
    pub profile_k1: Vec<(f64, f64)>,
    /// Best single station (K = 1).
    pub best_k1: Placement,
    /// Best pair of stations (K = 2).
    pub best_k2: Placement,
    /// Runners-up for K = 2.
    pub runners_up_k2: Vec<Placement>,
    /// The objective at the paper's root and tip stations (K = 1).
    pub objective_root: f64,
    /// See `objective_root`.
    pub objective_tip: f64,
    /// The verdict (its words are the report's; not a metrics field).
    #[serde(skip)]
    pub verdict: PlacementVerdict,
}

/// The placement verdict: reproduced when the paper's root station (10% R) has a smaller
/// spillover objective than its tip station (90% R), the reason Table 1's root sensor wins.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacementVerdict {
    /// `objective_root < objective_tip`.
    pub reproduced: bool,
    /// Best single station, `x/R`.
    pub best_k1_station: f64,
    /// Its objective `J`.
    pub best_k1_objective: f64,
    /// `J(0.9 R) / J(0.1 R)` (the root objective floored at 1e-300).
    pub tip_to_root: f64,
    /// Best pair of stations, `x/R`.
    pub best_k2_stations: Vec<f64>,
}

/// Place one and two sensors; `true_harmonics[j][n]` is mode `j`'s harmonic `n` (Table 1's run).
pub(super) fn run(
    modes: &BladeModes,
    true_harmonics: &[Vec<Complex64>],
    mu: f64,
    progress: &mut dyn FnMut(Stage, f64),
) -> Result<PlacementSection, StudyError> {
    progress(Stage::Placement, 0.0);
    let objective = |k: usize| Objective::Spillover {
        harmonics: HARMONICS,
        weights: Vec::new(),
        amplitudes: Some(
            (k..modes.count())
                .map(|s| true_harmonics[s][1..=HARMONICS].to_vec())
                .collect(),
        ),
    };
    let mut spec1 = PlacementSpec::new(1, 1, SpilloverArrangement::Inverse, objective(1));
    spec1.grid = 90;
    let rep1 = place(modes, &spec1)?;
    progress(Stage::Placement, 0.4);
    let spec2 = PlacementSpec::new(2, 2, SpilloverArrangement::Inverse, objective(2));
    let rep2 = place(modes, &spec2)?;
    let at = |x: f64| -> Result<f64, StudyError> {
        let mut s = spec1.clone();
        s.candidates = Some(vec![x]);
        s.refine = false;
        Ok(place(modes, &s)?.best.objective)
    };
    let (objective_root, objective_tip) = (at(ROOT_STATION)?, at(TIP_STATION)?);
    let verdict = PlacementVerdict {
        reproduced: objective_root < objective_tip,
        best_k1_station: rep1.best.stations[0],
        best_k1_objective: rep1.best.objective,
        tip_to_root: objective_tip / objective_root.max(1e-300),
        best_k2_stations: rep2.best.stations.clone(),
    };
    let placement = PlacementSection {
        objective: format!(
            "spillover J(x) = Σ_n ‖T(jnΩ; x) q_S,n‖², n = 1..{HARMONICS}, inverse arrangement, spillover amplitudes from the forward-flight simulation (μ = {mu})"
        ),
        profile_k1: rep1.profile.clone().unwrap_or_default(),
        best_k1: rep1.best,
        best_k2: rep2.best,
        runners_up_k2: rep2.runners_up,
        objective_root,
        objective_tip,
        verdict,
    };
    progress(Stage::Placement, 1.0);
    Ok(placement)
}

//! Sensor placement (docs/model.md §4): objectives, constraints and an exhaustive, parallel search
//! over candidate stations with continuous refinement.
//!
//! **Objectives** (all minimised), for a placement `x = (x_1..x_m)`:
//! - [`Objective::Spillover`]: `J(x) = Σ_n w_n ‖T(jnΩ; x) q̄_{S,n}‖²` with `T` the spillover
//!   matrix of the arrangement ([`crate::spillover`]); at `s = jnΩ`, `D(jnΩ) = A0 − n²Ω² A2` is
//!   real, so `T` is real. Without amplitudes, unit amplitudes of every spillover mode with the
//!   worst phases: `‖T q̄‖² → Σ_j (Σ_s |T_js|)²` (the squared worst-case gains of
//!   [`crate::spillover::SpilloverReport`]).
//! - [`Objective::Condition`]: the condition number of the matrix the arrangement's estimator
//!   inverts: the mode shapes `[η_j(x_i)]` (K columns) for the inverse arrangement, the
//!   non-dimensional sensitivity matrix `M` (docs/model.md §3.1; `2K` sensors) for the
//!   kinematic one.
//! - [`Objective::EffectiveIndependence`] (Kammer 1991): EfI removes, from a candidate set, the
//!   sensors that contribute least to the determinant of the Fisher information `ΦᵀΦ`; as an
//!   objective for a placement we minimise `−ln det(ΦᵀΦ)`. `Φ` is the non-dimensional
//!   measurement matrix of the arrangement: `[η_j(x_i)]` (K columns, the mode-shape partition of
//!   Kammer's paper) for the inverse arrangement, and `M` non-dimensional (2K columns
//!   `[r̄ dη_j/dr̄, η_j]`) for the kinematic one.
//!
//! **Constraints**: span bounds (radius fractions), minimum spacing between any two sensors
//! (fixed ones included), sensors fixed by the user, and the candidate stations (given, or a
//! uniform grid inside the bounds).
//!
//! **Search**: every combination of free sensors among the candidates that satisfies the
//! constraints is evaluated, in parallel (rayon, over the first free sensor); the best `top`
//! are kept. The best is then refined continuously by coordinate-wise golden-section search of
//! each free sensor within its feasible interval (bounds and spacing to its neighbours), a few
//! sweeps, accepting only improvements.

use std::sync::atomic::{AtomicU64, Ordering};

use nalgebra::DMatrix;
use num_complex::Complex64;
use rayon::prelude::*;
use serde::Serialize;
use thiserror::Error;

use crate::blade::BladeModes;
use crate::spillover::SpilloverArrangement;

mod verdict;
pub use verdict::{assess, FilterCheck, PlacementVerdict, CHECK_ERROR_BOUND, CHECK_HARMONICS};

/// Why a placement cannot be searched.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum PlacementError {
    /// Bounds outside the blade or empty.
    #[error("span bounds [{low}, {high}] R must satisfy {root:.4} < low < high ≤ 1 (the blade runs from the root at {root:.4} R to the tip)")]
    Bounds {
        /// Lower bound, `x/R`.
        low: f64,
        /// Upper bound.
        high: f64,
        /// Root `e/R`.
        root: f64,
    },
    /// A fixed sensor off the blade.
    #[error("fixed sensor at {station} R is off the blade (root at {root:.4} R, tip at 1 R)")]
    FixedOffBlade {
        /// Station, `x/R`.
        station: f64,
        /// Root `e/R`.
        root: f64,
    },
    /// Fewer sensors than the objective needs.
    #[error("{objective} with {modes} modes needs at least {needed} sensors, but {given} were asked for")]
    TooFewSensors {
        /// The objective.
        objective: &'static str,
        /// Modes.
        modes: usize,
        /// Needed.
        needed: usize,
        /// Asked for.
        given: usize,
    },
    /// More modes than the blade model has (spillover needs at least one more).
    #[error("{what}: {requested} modes requested but the blade model has {available}")]
    Modes {
        /// What needs them.
        what: &'static str,
        /// Requested.
        requested: usize,
        /// Available.
        available: usize,
    },
    /// No combination satisfies the constraints.
    #[error("no placement of {free} free sensors among {candidates} candidates in [{low}, {high}] R satisfies a minimum spacing of {spacing} R")]
    Infeasible {
        /// Free sensors.
        free: usize,
        /// Candidates.
        candidates: usize,
        /// Bounds.
        low: f64,
        /// Bounds.
        high: f64,
        /// Spacing.
        spacing: f64,
    },
    /// Amplitudes or weights of the wrong shape.
    #[error("spillover objective: {0}")]
    Spillover(String),
    /// A count (sensors, modes, harmonics, grid) outside its range.
    #[error(transparent)]
    Count(#[from] crate::numerics::CountError),
    /// A spacing that is negative or not finite.
    #[error("minimum spacing = {0} R must be finite and ≥ 0")]
    Spacing(f64),
    /// A spacing wider than the span between the bounds.
    #[error("minimum spacing = {spacing} R is wider than the span bounds [{low}, {high}] R")]
    SpacingWiderThanBounds {
        /// Spacing, `x/R`.
        spacing: f64,
        /// Lower bound, `x/R`.
        low: f64,
        /// Upper bound, `x/R`.
        high: f64,
    },
    /// A candidate station off the blade (or not a number).
    #[error("candidate station {station} R is off the blade (root at {root:.4} R, tip at 1 R)")]
    CandidateOffBlade {
        /// Station, `x/R`.
        station: f64,
        /// Root `e/R`.
        root: f64,
    },
    /// More fixed sensors than sensors in all.
    #[error("{fixed} fixed sensors but only {sensors} sensors in all: the fixed ones are counted in the total")]
    TooManyFixed {
        /// Fixed sensors.
        fixed: usize,
        /// Sensors in all.
        sensors: usize,
    },
    /// The exhaustive search would evaluate the objective more often than allowed.
    #[error("the exhaustive search would evaluate the objective {needed} times ({free} free sensors among {candidates} candidates), more than the limit of {limit}: use fewer candidates (a coarser grid), a larger minimum spacing, fixed sensors, or raise the limit (--max-evaluations)")]
    TooManyEvaluations {
        /// Evaluations the search needs (combinations, profile and refinement).
        needed: u64,
        /// The limit.
        limit: u64,
        /// Free sensors.
        free: usize,
        /// Candidates.
        candidates: usize,
    },
}

/// Objective evaluations a search may perform unless [`PlacementSpec::max_evaluations`] says
/// otherwise: ten million, a minute or so on two cores for the spillover objective.
pub const DEFAULT_MAX_EVALUATIONS: u64 = 10_000_000;

/// Largest candidate grid, points.
pub const MAX_GRID: usize = 100_000;

/// A placement objective (module docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Objective {
    /// `Σ_n w_n ‖T(jnΩ) q̄_{S,n}‖²` over harmonics `1..=harmonics`.
    Spillover {
        /// Highest harmonic `H`.
        harmonics: usize,
        /// Weights `w_n` (`H` of them; empty: all 1).
        weights: Vec<f64>,
        /// `amplitudes[s][n − 1]` of spillover mode `s`; `None`: worst case with unit amplitudes.
        #[serde(skip)]
        amplitudes: Option<Vec<Vec<Complex64>>>,
    },
    /// Condition number of the non-dimensional `M`.
    Condition,
    /// `−ln det(ΦᵀΦ)` (effective independence).
    EffectiveIndependence,
}

/// A placement objective by name, as a command line or a script chooses it (docs/model.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjectiveKind {
    /// `spillover`: [`Objective::Spillover`].
    Spillover,
    /// `condition`: [`Objective::Condition`].
    Condition,
    /// `efi`: [`Objective::EffectiveIndependence`].
    Efi,
}

impl ObjectiveKind {
    /// Every kind, by [`ObjectiveKind::name`].
    const ALL: [ObjectiveKind; 3] = [Self::Spillover, Self::Condition, Self::Efi];

    /// The name used on the command line and in reports: `spillover`, `condition` or `efi`.
    pub fn name(self) -> &'static str {
        match self {
            ObjectiveKind::Spillover => "spillover",
            ObjectiveKind::Condition => "condition",
            ObjectiveKind::Efi => "efi",
        }
    }

    /// The objective of this kind: the spillover bias over harmonics `1..=harmonics` with unit
    /// weights and worst-case (unit) amplitudes; the other two take no options.
    pub fn objective(self, harmonics: usize) -> Objective {
        match self {
            ObjectiveKind::Spillover => Objective::Spillover {
                harmonics,
                weights: Vec::new(),
                amplitudes: None,
            },
            ObjectiveKind::Condition => Objective::Condition,
            ObjectiveKind::Efi => Objective::EffectiveIndependence,
        }
    }
}

/// `spillover`, `condition` or `efi` ([`crate::config::choice`]).
impl std::str::FromStr for ObjectiveKind {
    type Err = crate::config::ConfigError;
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        crate::config::choice(text, &Self::ALL.map(|k| (k.name(), k)))
    }
}

impl Objective {
    /// Which kind of objective this is.
    pub fn kind(&self) -> ObjectiveKind {
        match self {
            Objective::Spillover { .. } => ObjectiveKind::Spillover,
            Objective::Condition => ObjectiveKind::Condition,
            Objective::EffectiveIndependence => ObjectiveKind::Efi,
        }
    }

    fn name(&self) -> &'static str {
        match self {
            Objective::Spillover { .. } => "the spillover objective",
            Objective::Condition => "the condition-number objective",
            Objective::EffectiveIndependence => "the effective-independence objective",
        }
    }
}

/// A placement problem.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlacementSpec {
    /// Sensors in all (fixed included).
    pub sensors: usize,
    /// Estimated modes `K` (the blade's others are spillover modes).
    pub modes: usize,
    /// Which estimator's sensor model.
    pub arrangement: SpilloverArrangement,
    /// What to minimise.
    pub objective: Objective,
    /// Span bounds `(low, high)`, radius fractions.
    pub bounds: (f64, f64),
    /// Minimum spacing between sensors, radius fraction.
    pub min_spacing: f64,
    /// Fixed sensors, radius fractions.
    pub fixed: Vec<f64>,
    /// Candidate stations (radius fractions); `None`: `grid` points uniform in the bounds.
    pub candidates: Option<Vec<f64>>,
    /// Grid size without explicit candidates, points (2 to [`MAX_GRID`]; the bounds included).
    pub grid: usize,
    /// Runners-up kept (besides the best).
    pub top: usize,
    /// Refine the best continuously.
    pub refine: bool,
    /// Most objective evaluations allowed (counted before the search starts; see
    /// [`evaluations_needed`]).
    pub max_evaluations: u64,
}

impl PlacementSpec {
    /// `sensors` sensors for `modes` modes with bounds `(0.1, 1.0)`, spacing 0.02, a grid of 50,
    /// 5 runners-up and refinement.
    pub fn new(
        sensors: usize,
        modes: usize,
        arrangement: SpilloverArrangement,
        objective: Objective,
    ) -> Self {
        PlacementSpec {
            sensors,
            modes,
            arrangement,
            objective,
            bounds: (0.1, 1.0),
            min_spacing: 0.02,
            fixed: Vec::new(),
            candidates: None,
            grid: 50,
            top: 5,
            refine: true,
            max_evaluations: DEFAULT_MAX_EVALUATIONS,
        }
    }
}

/// One placement and its objective.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Placement {
    /// Stations, radius fractions, ascending.
    pub stations: Vec<f64>,
    /// Objective value.
    pub objective: f64,
}

/// Result of a search (serialisable for the CLI's `place --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlacementReport {
    /// The best placement (after refinement when asked for).
    pub best: Placement,
    /// The best on the candidates, before refinement.
    pub best_candidate: Placement,
    /// The next best on the candidates.
    pub runners_up: Vec<Placement>,
    /// For one free sensor: the objective at every candidate `(x/R, J)`.
    pub profile: Option<Vec<(f64, f64)>>,
    /// Objective evaluations performed.
    pub evaluations: u64,
    /// Candidate stations used.
    pub candidates: usize,
}

/// Precomputed per-station model rows.
struct Evaluator<'a> {
    blade: &'a BladeModes,
    spec: &'a PlacementSpec,
    evaluations: AtomicU64,
    progress: &'a (dyn Fn(u64) + Sync),
}

/// Evaluations between two calls of the progress callback.
const PROGRESS_EVERY: u64 = 1 << 14;

impl Evaluator<'_> {
    fn rows(&self, x: f64) -> (Vec<f64>, Vec<f64>) {
        let b = self.blade;
        let (r, w) = (b.radius, b.rotor_speed);
        let xr = x * r;
        let eta = b.modes.iter().map(|m| m.shape.value(xr)).collect();
        let xeta = b.modes.iter().map(|m| xr * m.shape.slope(xr)).collect();
        let _ = w;
        (eta, xeta)
    }

    /// Objective at stations `xs` (radius fractions).
    fn eval(&self, xs: &[f64]) -> f64 {
        let rows: Vec<(Vec<f64>, Vec<f64>)> = xs.iter().map(|&x| self.rows(x)).collect();
        let refs: Vec<&(Vec<f64>, Vec<f64>)> = rows.iter().collect();
        self.eval_rows(&refs)
    }

    /// Objective from precomputed rows `(η_j(x_i), x_i η_j'(x_i))` (row order is immaterial:
    /// every objective is invariant to permuting the sensors).
    fn eval_rows(&self, rows: &[&(Vec<f64>, Vec<f64>)]) -> f64 {
        let done = self.evaluations.fetch_add(1, Ordering::Relaxed) + 1;
        if done % PROGRESS_EVERY == 0 {
            (self.progress)(done);
        }
        let k = self.spec.modes;
        let m = rows.len();
        let n_modes = self.blade.count();
        // Non-dimensional: D(jn)/ (R Ω²) = r̄η'·… = [x η'](i,j) − n² η(i,j).
        let d = |n: f64, cols: std::ops::Range<usize>| {
            DMatrix::from_fn(m, cols.len(), |i, c| {
                rows[i].1[cols.start + c] - n * n * rows[i].0[cols.start + c]
            })
        };
        let mnd = || {
            DMatrix::from_fn(m, 2 * k, |i, c| {
                if c % 2 == 0 {
                    rows[i].1[c / 2]
                } else {
                    rows[i].0[c / 2]
                }
            })
        };
        // What the arrangement's estimator inverts: the mode shapes, or M.
        let measured = || match self.spec.arrangement {
            SpilloverArrangement::Inverse => DMatrix::from_fn(m, k, |i, j| rows[i].0[j]),
            SpilloverArrangement::Kinematic => mnd(),
        };
        match &self.spec.objective {
            Objective::Spillover {
                harmonics,
                weights,
                amplitudes,
            } => {
                let mut j_total = 0.0;
                for n in 1..=*harmonics {
                    let ds = d(n as f64, k..n_modes);
                    let t = match self.spec.arrangement {
                        SpilloverArrangement::Inverse => match solve_ls(&d(n as f64, 0..k), &ds) {
                            Some(t) => t,
                            None => return f64::INFINITY,
                        },
                        SpilloverArrangement::Kinematic => match solve_ls(&mnd(), &ds) {
                            Some(full) => DMatrix::from_fn(k, ds.ncols(), |j, s| full[(2 * j, s)]),
                            None => return f64::INFINITY,
                        },
                    };
                    let w = weights.get(n - 1).copied().unwrap_or(1.0);
                    let term: f64 = match amplitudes {
                        Some(a) => (0..k)
                            .map(|j| {
                                (0..t.ncols())
                                    .map(|s| a[s][n - 1] * t[(j, s)])
                                    .sum::<Complex64>()
                                    .norm_sqr()
                            })
                            .sum(),
                        None => (0..k)
                            .map(|j| (0..t.ncols()).map(|s| t[(j, s)].abs()).sum::<f64>().powi(2))
                            .sum(),
                    };
                    j_total += w * term;
                }
                j_total
            }
            Objective::Condition => crate::sensor::condition_number(&measured()),
            Objective::EffectiveIndependence => {
                let phi = measured();
                let det = (phi.transpose() * &phi).determinant();
                if det > 0.0 {
                    -det.ln()
                } else {
                    f64::INFINITY
                }
            }
        }
    }
}

/// Least squares `A X = B` (LU when square, Cholesky of the normal equations otherwise);
/// `None` when singular.
fn solve_ls(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    if a.nrows() == a.ncols() {
        let lu = a.clone().lu();
        let x = lu.solve(b)?;
        // Reject numerically singular systems.
        let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if lu.determinant().abs() <= 1e-12 * scale.powi(a.nrows() as i32) {
            return None;
        }
        Some(x)
    } else {
        let ata = a.transpose() * a;
        let chol = ata.cholesky()?;
        Some(chol.solve(&(a.transpose() * b)))
    }
}

struct TopK {
    k: usize,
    items: Vec<(f64, Vec<usize>)>,
}

impl TopK {
    fn push(&mut self, v: f64, idx: &[usize]) {
        if !v.is_finite() || (self.items.len() == self.k && v >= self.items[self.k - 1].0) {
            return;
        }
        let pos = self.items.partition_point(|(o, _)| *o <= v);
        self.items.insert(pos, (v, idx.to_vec()));
        self.items.truncate(self.k);
    }
}

/// Search the placement (module docs) on the (true or nominal) blade.
///
/// # Errors
/// [`PlacementError`] naming the bound, count or constraint at fault; in particular
/// [`PlacementError::TooManyEvaluations`] before any work when the search would need more than
/// [`PlacementSpec::max_evaluations`] objective evaluations.
pub fn place(blade: &BladeModes, spec: &PlacementSpec) -> Result<PlacementReport, PlacementError> {
    place_with_progress(blade, spec, &|_| {})
}

/// [`place`], calling `progress(done)` with the evaluations done so far every few thousand
/// evaluations (from any thread); the total is [`evaluations_needed`].
///
/// # Errors
/// As [`place`].
pub fn place_with_progress(
    blade: &BladeModes,
    spec: &PlacementSpec,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<PlacementReport, PlacementError> {
    let plan = plan_search(blade, spec)?;
    if plan.needed > spec.max_evaluations {
        return Err(PlacementError::TooManyEvaluations {
            needed: plan.needed,
            limit: spec.max_evaluations,
            free: plan.free,
            candidates: plan.candidates.len(),
        });
    }
    search(blade, spec, plan.candidates, progress)
}

/// The objective evaluations [`place`] performs for `spec`: every feasible combination of the
/// free sensors among the candidates (counted exactly, spacing included), the one-sensor
/// profile, and the refinement sweeps. Computed in `O(free × candidates)`, without evaluating.
///
/// # Errors
/// As [`place`], except the evaluation limit.
pub fn evaluations_needed(blade: &BladeModes, spec: &PlacementSpec) -> Result<u64, PlacementError> {
    Ok(plan_search(blade, spec)?.needed)
}

/// A checked search: its candidates, free sensors and evaluation count.
struct SearchPlan {
    candidates: Vec<f64>,
    free: usize,
    needed: u64,
}

/// Golden-section steps per free sensor and sweep of the refinement, and its sweeps.
const REFINE_STEPS: u64 = 40;
const REFINE_SWEEPS: u64 = 3;

fn plan_search(blade: &BladeModes, spec: &PlacementSpec) -> Result<SearchPlan, PlacementError> {
    use crate::numerics::{check_count, check_harmonics};
    check_count("sensors", spec.sensors, 1, usize::MAX)?;
    check_count("modes", spec.modes, 1, usize::MAX)?;
    if spec.candidates.is_none() {
        // One point is the lower bound alone: no search. Two are the bounds.
        check_count("grid", spec.grid, 2, MAX_GRID)?;
    }
    if let Objective::Spillover { harmonics, .. } = &spec.objective {
        check_harmonics("harmonics", *harmonics)?;
    }
    if !(spec.min_spacing.is_finite() && spec.min_spacing >= 0.0) {
        return Err(PlacementError::Spacing(spec.min_spacing));
    }
    if spec.fixed.len() > spec.sensors {
        return Err(PlacementError::TooManyFixed {
            fixed: spec.fixed.len(),
            sensors: spec.sensors,
        });
    }
    let candidates = check_spec(blade, spec)?;
    let free = spec.sensors - spec.fixed.len();
    let eligible: Vec<bool> = candidates
        .iter()
        .map(|&x| {
            spec.fixed
                .iter()
                .all(|o| (x - o).abs() >= spec.min_spacing - 1e-12)
        })
        .collect();
    let combinations = count_combinations(&candidates, &eligible, free, spec.min_spacing);
    let profile = if free == 1 {
        candidates.len() as u128
    } else {
        0
    };
    let refine = if spec.refine && free > 0 {
        1 + REFINE_SWEEPS as u128 * free as u128 * (2 + REFINE_STEPS as u128)
    } else {
        0
    };
    let needed = (combinations.max(1) + profile + refine).min(u64::MAX as u128) as u64;
    Ok(SearchPlan {
        candidates,
        free,
        needed,
    })
}

/// Number of increasing index chains `i_1 < … < i_free` over the sorted `candidates`, each
/// `eligible`, consecutive ones at least `spacing` apart (for sorted stations that is every
/// pair) — the combinations the exhaustive search visits. Suffix sums, `O(free × n)`;
/// saturates instead of overflowing.
fn count_combinations(candidates: &[f64], eligible: &[bool], free: usize, spacing: f64) -> u128 {
    let n = candidates.len();
    if free == 0 {
        return 1;
    }
    // next[i]: first j > i far enough from candidate i.
    let next: Vec<usize> = (0..n)
        .map(|i| {
            let from =
                candidates[i + 1..].partition_point(|&x| x - candidates[i] < spacing - 1e-12);
            i + 1 + from
        })
        .collect();
    // chains[i]: chains of the current length starting at i; suffix[i] = Σ_{j ≥ i} chains[j].
    let mut chains: Vec<u128> = eligible.iter().map(|&e| e as u128).collect();
    for _ in 1..free {
        let mut suffix = vec![0u128; n + 1];
        for i in (0..n).rev() {
            suffix[i] = suffix[i + 1].saturating_add(chains[i]);
        }
        chains = (0..n)
            .map(|i| if eligible[i] { suffix[next[i]] } else { 0 })
            .collect();
    }
    chains.iter().fold(0u128, |a, &c| a.saturating_add(c))
}

/// Bounds, fixed sensors, sensors per mode, modes and objective shape; the candidates.
fn check_spec(blade: &BladeModes, spec: &PlacementSpec) -> Result<Vec<f64>, PlacementError> {
    let root = blade.root / blade.radius;
    let (lo, hi) = spec.bounds;
    if !(lo > root && lo < hi && hi <= 1.0) {
        return Err(PlacementError::Bounds {
            low: lo,
            high: hi,
            root,
        });
    }
    if spec.min_spacing > hi - lo {
        return Err(PlacementError::SpacingWiderThanBounds {
            spacing: spec.min_spacing,
            low: lo,
            high: hi,
        });
    }
    for &f in &spec.fixed {
        if !(f > root && f <= 1.0) {
            return Err(PlacementError::FixedOffBlade { station: f, root });
        }
    }
    for &c in spec.candidates.iter().flatten() {
        if !(c > root && c <= 1.0) {
            return Err(PlacementError::CandidateOffBlade { station: c, root });
        }
    }
    let k = spec.modes;
    let needed = match (&spec.objective, spec.arrangement) {
        (_, SpilloverArrangement::Kinematic) => 2 * k,
        (_, SpilloverArrangement::Inverse) => k,
    };
    if spec.sensors < needed {
        return Err(PlacementError::TooFewSensors {
            objective: spec.objective.name(),
            modes: k,
            needed,
            given: spec.sensors,
        });
    }
    if let Objective::Spillover {
        harmonics,
        weights,
        amplitudes,
    } = &spec.objective
    {
        if k >= blade.count() {
            return Err(PlacementError::Modes {
                what: "the spillover objective needs at least one spillover mode",
                requested: k + 1,
                available: blade.count(),
            });
        }
        if !weights.is_empty() && weights.len() != *harmonics {
            return Err(PlacementError::Spillover(format!(
                "{} weights for {harmonics} harmonics",
                weights.len()
            )));
        }
        if let Some(a) = amplitudes {
            if a.len() != blade.count() - k || a.iter().any(|v| v.len() != *harmonics) {
                return Err(PlacementError::Spillover(format!(
                    "amplitudes must be {} spillover modes × {harmonics} harmonics",
                    blade.count() - k
                )));
            }
        }
    } else if k > blade.count() {
        return Err(PlacementError::Modes {
            what: "placement",
            requested: k,
            available: blade.count(),
        });
    }
    Ok(match &spec.candidates {
        Some(c) => {
            let mut c: Vec<f64> = c.iter().copied().filter(|x| *x >= lo && *x <= hi).collect();
            c.sort_by(f64::total_cmp);
            c
        }
        None => (0..spec.grid)
            .map(|i| lo + (hi - lo) * i as f64 / (spec.grid - 1) as f64)
            .collect(),
    })
}

/// The exhaustive search and refinement on checked `candidates`.
fn search(
    blade: &BladeModes,
    spec: &PlacementSpec,
    candidates: Vec<f64>,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<PlacementReport, PlacementError> {
    let (lo, hi) = spec.bounds;
    let free = spec.sensors - spec.fixed.len();
    let ev = Evaluator {
        blade,
        spec,
        evaluations: AtomicU64::new(0),
        progress,
    };
    let spacing_ok = |x: f64, others: &[f64]| {
        others
            .iter()
            .all(|o| (x - o).abs() >= spec.min_spacing - 1e-12)
    };
    let keep = spec.top + 1;
    let assemble = |idx: &[usize]| -> Vec<f64> {
        let mut xs: Vec<f64> = spec.fixed.clone();
        xs.extend(idx.iter().map(|&i| candidates[i]));
        xs.sort_by(f64::total_cmp);
        xs
    };
    // Enumerate combinations i0 < i1 < … in parallel over i0.
    fn recurse(
        start: usize,
        depth: usize,
        idx: &mut Vec<usize>,
        cand: &[f64],
        ok: &dyn Fn(f64, &[usize]) -> bool,
        f: &mut dyn FnMut(&[usize]),
    ) {
        if depth == 0 {
            f(idx);
            return;
        }
        for i in start..cand.len() {
            if ok(cand[i], idx) {
                idx.push(i);
                recurse(i + 1, depth - 1, idx, cand, ok, f);
                idx.pop();
            }
        }
    }
    let ok = |x: f64, idx: &[usize]| -> bool {
        spacing_ok(x, &spec.fixed)
            && idx
                .iter()
                .all(|&j| (x - candidates[j]).abs() >= spec.min_spacing - 1e-12)
    };
    let cand_rows: Vec<(Vec<f64>, Vec<f64>)> = candidates.iter().map(|&x| ev.rows(x)).collect();
    let fixed_rows: Vec<(Vec<f64>, Vec<f64>)> = spec.fixed.iter().map(|&x| ev.rows(x)).collect();
    let tops: Vec<TopK> = if free == 0 {
        let mut t = TopK {
            k: keep,
            items: Vec::new(),
        };
        t.push(ev.eval(&assemble(&[])), &[]);
        vec![t]
    } else {
        (0..candidates.len())
            .into_par_iter()
            .filter(|&i0| ok(candidates[i0], &[]))
            .map(|i0| {
                let mut t = TopK {
                    k: keep,
                    items: Vec::new(),
                };
                let mut idx = vec![i0];
                let mut rows: Vec<&(Vec<f64>, Vec<f64>)> = Vec::with_capacity(spec.sensors);
                recurse(i0 + 1, free - 1, &mut idx, &candidates, &ok, &mut |c| {
                    rows.clear();
                    rows.extend(fixed_rows.iter());
                    rows.extend(c.iter().map(|&i| &cand_rows[i]));
                    let v = ev.eval_rows(&rows);
                    t.push(v, c);
                });
                t
            })
            .collect()
    };
    let mut all = TopK {
        k: keep,
        items: Vec::new(),
    };
    for t in tops {
        for (v, i) in t.items {
            all.push(v, &i);
        }
    }
    if all.items.is_empty() {
        return Err(PlacementError::Infeasible {
            free,
            candidates: candidates.len(),
            low: lo,
            high: hi,
            spacing: spec.min_spacing,
        });
    }
    let placements: Vec<Placement> = all
        .items
        .iter()
        .map(|(v, i)| Placement {
            stations: assemble(i),
            objective: *v,
        })
        .collect();
    let best_candidate = placements[0].clone();
    let profile = (free == 1).then(|| {
        candidates
            .iter()
            .map(|&x| {
                (
                    x,
                    if spacing_ok(x, &spec.fixed) {
                        ev.eval(&assemble_one(&spec.fixed, x))
                    } else {
                        f64::NAN
                    },
                )
            })
            .collect()
    });
    let best = if spec.refine && free > 0 {
        refine(&ev, spec, &all.items[0].1, &candidates)
    } else {
        best_candidate.clone()
    };
    Ok(PlacementReport {
        best,
        best_candidate,
        runners_up: placements[1..].to_vec(),
        profile,
        evaluations: ev.evaluations.load(Ordering::Relaxed),
        candidates: candidates.len(),
    })
}

fn assemble_one(fixed: &[f64], x: f64) -> Vec<f64> {
    let mut xs = fixed.to_vec();
    xs.push(x);
    xs.sort_by(f64::total_cmp);
    xs
}

/// Coordinate-wise golden-section refinement of the free sensors (module docs).
fn refine(ev: &Evaluator, spec: &PlacementSpec, idx: &[usize], cand: &[f64]) -> Placement {
    let mut free: Vec<f64> = idx.iter().map(|&i| cand[i]).collect();
    let all = |free: &[f64]| -> Vec<f64> {
        let mut xs = spec.fixed.clone();
        xs.extend_from_slice(free);
        xs.sort_by(f64::total_cmp);
        xs
    };
    let mut best = ev.eval(&all(&free));
    let (lo, hi) = spec.bounds;
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _sweep in 0..REFINE_SWEEPS {
        for s in 0..free.len() {
            let x0 = free[s];
            let others: Vec<f64> = spec
                .fixed
                .iter()
                .copied()
                .chain(
                    free.iter()
                        .enumerate()
                        .filter(|(i, _)| *i != s)
                        .map(|(_, v)| *v),
                )
                .collect();
            let left = others
                .iter()
                .copied()
                .filter(|o| *o <= x0)
                .fold(lo - spec.min_spacing, f64::max)
                + spec.min_spacing;
            let right = others
                .iter()
                .copied()
                .filter(|o| *o > x0)
                .fold(hi + spec.min_spacing, f64::min)
                - spec.min_spacing;
            let (mut a, mut b) = (left.max(lo), right.min(hi));
            if !(b > a) {
                continue;
            }
            let f = |x: f64| {
                let mut trial = free.clone();
                trial[s] = x;
                ev.eval(&all(&trial))
            };
            let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
            let (mut fc, mut fd) = (f(c), f(d));
            for _ in 0..REFINE_STEPS {
                if fc < fd {
                    b = d;
                    d = c;
                    fd = fc;
                    c = b - g * (b - a);
                    fc = f(c);
                } else {
                    a = c;
                    c = d;
                    fc = fd;
                    d = a + g * (b - a);
                    fd = f(d);
                }
            }
            let (xb, fb) = if fc < fd { (c, fc) } else { (d, fd) };
            if fb < best {
                best = fb;
                free[s] = xb;
            }
        }
    }
    Placement {
        stations: all(&free),
        objective: best,
    }
}

#[cfg(test)]
mod tests;

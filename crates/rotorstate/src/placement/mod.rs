//! Sensor placement (MODEL.md §4): objectives, constraints and an exhaustive, parallel search
//! over candidate stations with continuous refinement.
//!
//! **Objectives** (all minimised), for a placement `x = (x_1..x_m)`:
//! - [`Objective::Spillover`]: `J(x) = Σ_n w_n ‖T(jnΩ; x) q̄_{S,n}‖²` with `T` the spillover
//!   matrix of the arrangement ([`crate::spillover`]); at `s = jnΩ`, `D(jnΩ) = A0 − n²Ω² A2` is
//!   real, so `T` is real. Without amplitudes, unit amplitudes of every spillover mode with the
//!   worst phases: `‖T q̄‖² → Σ_j (Σ_s |T_js|)²` (the squared worst-case gains of
//!   [`crate::spillover::SpilloverReport`]).
//! - [`Objective::Condition`]: the condition number of the non-dimensional sensitivity matrix
//!   `M` (MODEL.md §3.1; needs `2K` sensors).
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
}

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

impl Objective {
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
    /// Grid size without explicit candidates.
    pub grid: usize,
    /// Runners-up kept (besides the best).
    pub top: usize,
    /// Refine the best continuously.
    pub refine: bool,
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
}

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
        self.evaluations.fetch_add(1, Ordering::Relaxed);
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
            Objective::Condition => crate::sensor::condition_number(&mnd()),
            Objective::EffectiveIndependence => {
                let phi = match self.spec.arrangement {
                    SpilloverArrangement::Inverse => DMatrix::from_fn(m, k, |i, j| rows[i].0[j]),
                    SpilloverArrangement::Kinematic => mnd(),
                };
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
pub fn place(blade: &BladeModes, spec: &PlacementSpec) -> Result<PlacementReport, PlacementError> {
    let root = blade.root / blade.radius;
    let (lo, hi) = spec.bounds;
    if !(lo > root && lo < hi && hi <= 1.0) {
        return Err(PlacementError::Bounds {
            low: lo,
            high: hi,
            root,
        });
    }
    for &f in &spec.fixed {
        if !(f > root && f <= 1.0) {
            return Err(PlacementError::FixedOffBlade { station: f, root });
        }
    }
    let k = spec.modes;
    let needed = match (&spec.objective, spec.arrangement) {
        (Objective::Condition, _) | (_, SpilloverArrangement::Kinematic) => 2 * k,
        _ => k,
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
    let candidates: Vec<f64> = match &spec.candidates {
        Some(c) => {
            let mut c: Vec<f64> = c.iter().copied().filter(|x| *x >= lo && *x <= hi).collect();
            c.sort_by(f64::total_cmp);
            c
        }
        None => (0..spec.grid.max(1))
            .map(|i| {
                if spec.grid <= 1 {
                    lo
                } else {
                    lo + (hi - lo) * i as f64 / (spec.grid - 1) as f64
                }
            })
            .collect(),
    };
    let free = spec.sensors.saturating_sub(spec.fixed.len());
    let ev = Evaluator {
        blade,
        spec,
        evaluations: AtomicU64::new(0),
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
    for _sweep in 0..3 {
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
            for _ in 0..40 {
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

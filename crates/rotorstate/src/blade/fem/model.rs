//! Assembly of the Hermite-cubic Euler–Bernoulli flap model and its modes (docs/model.md §1.2).

use super::band::{lowest_eigenpairs, EigenPairs, SymBand};
use crate::blade::params::{Blade, Description, RootCondition};
use crate::blade::shape::{ModeShape, ShapeCurve};
use crate::blade::{BladeError, BladeModes, Mode};
use crate::numerics::gauss_legendre;

/// Gauss points per element. With `m`, `EI` linear inside an element the integrands are at most
/// of degree 7 (`T(r)` cubic times `N'N'` quartic), so 4 points are exact; 5 leave margin for
/// table breakpoints inside an element.
const GAUSS_POINTS: usize = 5;

/// The assembled finite-element model of a structural blade: a plan built once and solved at
/// any rotor speed.
///
/// `elements` equal Hermite-cubic elements over `[e, R]`, degrees of freedom `[w_i, dw/dr_i]` at
/// each node, with
///
/// * `K_EI = ∫ EI(r) N''ᵀ N'' dr` (bending),
/// * `K_T1 = ∫ (T(r)/Ω²) N'ᵀ N' dr` with `T(r)/Ω² = ∫_r^R m(ρ) ρ dρ + m_tip R` (centrifugal
///   stiffening per unit `Ω²`),
/// * `M = ∫ m(r) Nᵀ N dr + m_tip` on the tip deflection,
///
/// so that `K(Ω) = K_EI + Ω² K_T1` and `K(Ω) φ = ω² M φ`. The root condition removes `w` at `e`
/// (hinged) or `w` and `w'` (cantilever). The non-rotating modes are solved at construction
/// and give the non-rotating frequencies and the Southwell coefficients (Rayleigh quotient
/// `K_j = φ_jᵀ K_T1 φ_j / φ_jᵀ M φ_j` of the non-rotating shape, docs/model.md §1.3).
#[derive(Debug, Clone)]
pub struct FemModel {
    radius: f64,
    root_radius: f64,
    root: RootCondition,
    /// Node span fractions `ξ_i`, `elements + 1` of them.
    nodes: Vec<f64>,
    /// Constrained leading degrees of freedom (1 hinged, 2 cantilever).
    fixed: usize,
    bending: SymBand,
    tension: SymBand,
    mass: SymBand,
    modes: usize,
    damping: Vec<f64>,
    nonrotating: Vec<f64>,
    southwell: Vec<f64>,
}

impl FemModel {
    /// Assemble the model of a structural blade and solve its non-rotating modes
    /// (`blade.mode_count()` of them, `blade.elements()` elements).
    ///
    /// # Errors
    /// [`BladeError::NotStructural`] for a modal blade; [`BladeError::TooFewModes`] when the
    /// blade asks for more modes than the mesh has degrees of freedom; [`BladeError::Eigen`]
    /// when the non-rotating eigenproblem fails.
    pub fn new(blade: &Blade) -> Result<FemModel, BladeError> {
        if !matches!(blade.description(), Description::Structural) {
            return Err(BladeError::NotStructural {
                what: "the finite-element model",
            });
        }
        let stiffness = blade.stiffness_table().ok_or(BladeError::NotStructural {
            what: "the finite-element model",
        })?;
        let (e, big_r) = (blade.root_radius(), blade.radius());
        let length = big_r - e;
        let ne = blade.elements();
        let fixed = match blade.root() {
            RootCondition::Hinged => 1,
            RootCondition::Cantilever => 2,
        };
        let ndof = 2 * (ne + 1) - fixed;
        if blade.mode_count() > ndof {
            return Err(BladeError::TooFewModes {
                available: ndof,
                requested: blade.mode_count(),
            });
        }
        let nodes: Vec<f64> = (0..=ne).map(|i| i as f64 / ne as f64).collect();
        let radius_at = |xi: f64| e + xi * length;
        let (gx, gw) = gauss_legendre(GAUSS_POINTS);
        let m_at = |r: f64| blade.mass_per_length(r);
        let ei_at = |r: f64| stiffness.at((r - e) / length);
        // ∫_a^b m ρ dρ by the same rule (exact for m linear on [a, b]).
        let moment = |a: f64, b: f64| {
            let half = 0.5 * (b - a);
            let mid = 0.5 * (a + b);
            gx.iter()
                .zip(&gw)
                .map(|(x, w)| {
                    let rho = mid + half * x;
                    w * m_at(rho) * rho
                })
                .sum::<f64>()
                * half
        };
        // Tension per Ω² at each node, from the tip inwards.
        let mut node_tension = vec![0.0; ne + 1];
        node_tension[ne] = blade.tip_mass() * big_r;
        for k in (0..ne).rev() {
            node_tension[k] =
                node_tension[k + 1] + moment(radius_at(nodes[k]), radius_at(nodes[k + 1]));
        }
        let mut bending = SymBand::zeros(ndof);
        let mut tension = SymBand::zeros(ndof);
        let mut mass = SymBand::zeros(ndof);
        for el in 0..ne {
            let (ra, rb) = (radius_at(nodes[el]), radius_at(nodes[el + 1]));
            let h = rb - ra;
            let mut ke = [[0.0; 4]; 4];
            let mut kt = [[0.0; 4]; 4];
            let mut me = [[0.0; 4]; 4];
            for (x, w) in gx.iter().zip(&gw) {
                let t = 0.5 * (1.0 + x);
                let r = ra + t * h;
                let wt = 0.5 * w * h;
                let (t2, t3) = (t * t, t * t * t);
                let n = [
                    1.0 - 3.0 * t2 + 2.0 * t3,
                    h * (t - 2.0 * t2 + t3),
                    3.0 * t2 - 2.0 * t3,
                    h * (t3 - t2),
                ];
                let dn = [
                    (-6.0 * t + 6.0 * t2) / h,
                    1.0 - 4.0 * t + 3.0 * t2,
                    (6.0 * t - 6.0 * t2) / h,
                    3.0 * t2 - 2.0 * t,
                ];
                let ddn = [
                    (-6.0 + 12.0 * t) / (h * h),
                    (-4.0 + 6.0 * t) / h,
                    (6.0 - 12.0 * t) / (h * h),
                    (-2.0 + 6.0 * t) / h,
                ];
                let (m, ei) = (m_at(r), ei_at(r));
                let t1 = moment(r, rb) + node_tension[el + 1];
                for a in 0..4 {
                    for b in 0..4 {
                        ke[a][b] += wt * ei * ddn[a] * ddn[b];
                        kt[a][b] += wt * t1 * dn[a] * dn[b];
                        me[a][b] += wt * m * n[a] * n[b];
                    }
                }
            }
            for a in 0..4 {
                for b in 0..=a {
                    let (ga, gb) = (2 * el + a, 2 * el + b);
                    if gb < fixed {
                        continue;
                    }
                    let (fa, fb) = (ga - fixed, gb - fixed);
                    bending.add(fa, fb, ke[a][b]);
                    tension.add(fa, fb, kt[a][b]);
                    mass.add(fa, fb, me[a][b]);
                }
            }
        }
        let tip = 2 * ne - fixed;
        mass.add(tip, tip, blade.tip_mass());
        let modes = blade.mode_count();
        let mut model = FemModel {
            radius: big_r,
            root_radius: e,
            root: blade.root(),
            nodes,
            fixed,
            bending,
            tension,
            mass,
            modes,
            damping: (0..modes).map(|j| blade.damping_ratio(j)).collect(),
            nonrotating: Vec::new(),
            southwell: Vec::new(),
        };
        let rest = model.eigenpairs(0.0, modes)?;
        model.nonrotating = rest.values.iter().map(|&l| l.max(0.0).sqrt()).collect();
        model.southwell = rest
            .vectors
            .iter()
            .map(|v| model.tension.quad(v, v) / model.mass.quad(v, v))
            .collect();
        Ok(model)
    }

    /// Number of free degrees of freedom (order of the matrices).
    pub fn dofs(&self) -> usize {
        self.mass.dim()
    }

    /// Number of modes [`FemModel::modes_at`] returns.
    pub fn mode_count(&self) -> usize {
        self.modes
    }

    /// Node span fractions `ξ_i`, root to tip.
    pub fn nodes(&self) -> &[f64] {
        &self.nodes
    }

    /// Bending stiffness `K_EI`, N/m (free degrees of freedom).
    pub fn bending_stiffness(&self) -> &SymBand {
        &self.bending
    }

    /// Centrifugal stiffness per unit `Ω²`, `K_T1`, kg (free degrees of freedom).
    pub fn tension_stiffness(&self) -> &SymBand {
        &self.tension
    }

    /// Mass matrix `M` including the tip mass, kg (free degrees of freedom).
    pub fn mass(&self) -> &SymBand {
        &self.mass
    }

    /// `K(Ω) = K_EI + Ω² K_T1` at rotor speed `omega` (rad/s).
    pub fn stiffness_at(&self, omega: f64) -> SymBand {
        self.bending.plus_scaled(omega * omega, &self.tension)
    }

    /// Non-rotating frequencies `ω_NR,j`, rad/s (0 for a hinged blade's flap mode).
    pub fn nonrotating_frequencies(&self) -> &[f64] {
        &self.nonrotating
    }

    /// Southwell coefficients `K_j` of the non-rotating shapes (docs/model.md §1.3).
    pub fn southwell_coefficients(&self) -> &[f64] {
        &self.southwell
    }

    /// The `count` lowest eigenpairs of `K(Ω) φ = ω² M φ` on the free degrees of freedom,
    /// M-orthonormal.
    ///
    /// # Errors
    /// [`BladeError::BadSpeed`] for a negative or non-finite speed; otherwise as
    /// [`lowest_eigenpairs`].
    pub fn eigenpairs(&self, omega: f64, count: usize) -> Result<EigenPairs, BladeError> {
        if !omega.is_finite() || omega < 0.0 {
            return Err(BladeError::BadSpeed { value: omega });
        }
        lowest_eigenpairs(&self.stiffness_at(omega), &self.mass, count)
    }

    /// The shape `η(ξ)` of an eigenvector (free degrees of freedom), normalised to `η(R) = 1`,
    /// or `η(R) = (R − e)/R` when `flap` (a hinged blade's first mode, so `q_1 ≈ β`,
    /// docs/model.md §0). Returns the shape and the factor `s` with `η = φ / s` (values; slopes
    /// `dη/dξ = (R − e) dφ/dr / s`).
    ///
    /// A mode whose tip hardly moves (`|φ(R)|` below 1e-8 of its largest deflection, which a
    /// beam with a free tip does not have) is normalised to its largest deflection instead.
    pub fn shape_of(&self, vector: &[f64], flap: bool) -> (ModeShape, f64) {
        let length = self.radius - self.root_radius;
        let full: Vec<f64> = std::iter::repeat_n(0.0, self.fixed)
            .chain(vector.iter().copied())
            .collect();
        let nn = self.nodes.len();
        let w: Vec<f64> = (0..nn).map(|i| full[2 * i]).collect();
        let slope: Vec<f64> = (0..nn).map(|i| full[2 * i + 1] * length).collect();
        let tip = w[nn - 1];
        let biggest = w.iter().copied().fold(0.0_f64, |a, v| a.max(v.abs()));
        let target = if flap { length / self.radius } else { 1.0 };
        let reference = if tip.abs() > 1e-8 * biggest {
            tip
        } else {
            w.iter()
                .copied()
                .fold(0.0, |a: f64, v| if v.abs() > a.abs() { v } else { a })
        };
        let s = reference / target;
        let shape = ModeShape::new(
            ShapeCurve::Hermite {
                nodes: self.nodes.clone(),
                values: w.iter().map(|v| v / s).collect(),
                slopes: slope.iter().map(|v| v / s).collect(),
            },
            self.root_radius,
            self.radius,
        );
        (shape, s)
    }

    /// The blade's modes at rotor speed `omega` (rad/s): rotating frequencies, shapes
    /// normalised as docs/model.md §0, non-rotating frequencies and Southwell coefficients (from the
    /// construction), generalised masses `M_j = ∫ m η_j² dr + m_tip η_j(R)² = φᵀMφ / s²` (kg,
    /// exact for the element shapes) and damping ratios.
    ///
    /// # Errors
    /// As [`FemModel::eigenpairs`].
    pub fn modes_at(&self, omega: f64) -> Result<BladeModes, BladeError> {
        let pairs = self.eigenpairs(omega, self.modes)?;
        Ok(self.modes_from(omega, &pairs))
    }

    /// [`BladeModes`] from eigenpairs already solved at `omega` (the first
    /// [`FemModel::mode_count`] of them; fewer if fewer are given).
    pub fn modes_from(&self, omega: f64, pairs: &EigenPairs) -> BladeModes {
        let modes = pairs
            .values
            .iter()
            .zip(&pairs.vectors)
            .take(self.modes)
            .enumerate()
            .map(|(j, (&lambda, v))| {
                let flap = j == 0 && self.root == RootCondition::Hinged;
                let (shape, s) = self.shape_of(v, flap);
                Mode {
                    shape,
                    frequency: lambda.max(0.0).sqrt(),
                    nonrotating_frequency: self.nonrotating[j],
                    southwell: self.southwell[j],
                    generalised_mass: self.mass.quad(v, v) / (s * s),
                    damping_ratio: self.damping[j],
                }
            })
            .collect();
        BladeModes {
            rotor_speed: omega,
            radius: self.radius,
            root: self.root_radius,
            modes,
        }
    }
}

/// Rotating modes of a structural blade at rotor speed `omega` (rad/s): [`FemModel::new`] then
/// [`FemModel::modes_at`]. Build the [`FemModel`] once instead when solving at many speeds.
///
/// # Errors
/// As [`FemModel::new`] and [`FemModel::modes_at`].
pub fn structural_modes(blade: &Blade, omega: f64) -> Result<BladeModes, BladeError> {
    FemModel::new(blade)?.modes_at(omega)
}

//! Symmetric banded matrices and the lowest eigenpairs of `K φ = λ M φ` by Sturm-sequence
//! bisection and shift-invert inverse iteration (docs/model.md §1.2).
//!
//! The Hermite-cubic beam matrices couple the four degrees of freedom of an element, so with the
//! ordering `[w_0, w'_0, w_1, w'_1, …]` they have half-bandwidth [`BANDWIDTH`] = 3. Everything
//! here is `O(n)` per factorisation.
//!
//! * **Sturm count.** For `M` positive definite and any shift `σ`, the number of negative pivots
//!   `d_i` of `K − σM = L D Lᵀ` equals the number of eigenvalues below `σ` (Sylvester's law of
//!   inertia). Bisection on that count brackets each of the lowest eigenvalues.
//! * **Vectors.** Inverse iteration `(K − σM) x_{k+1} = M x_k` with `σ` at the bracket's centre
//!   converges by the factor `|λ_j − σ| / min_{i≠j} |λ_i − σ|` per step; the iterate is kept
//!   M-orthogonal to the modes already found and the eigenvalue is its Rayleigh quotient.

// Index loops mirror the band formulas (`A[i, i − k]`) more plainly than iterator chains.
#![allow(clippy::needless_range_loop)]

use super::super::BladeError;

/// Half-bandwidth of the Hermite-cubic beam matrices.
pub const BANDWIDTH: usize = 3;

/// A symmetric matrix of half-bandwidth [`BANDWIDTH`], stored by rows of its lower band:
/// `band[i][k] = A[i, i − k]`, `k = 0..=3` (entries before column 0 are zero).
#[derive(Debug, Clone, PartialEq)]
pub struct SymBand {
    band: Vec<[f64; BANDWIDTH + 1]>,
}

impl SymBand {
    /// An `n × n` zero matrix.
    pub fn zeros(n: usize) -> Self {
        SymBand {
            band: vec![[0.0; BANDWIDTH + 1]; n],
        }
    }

    /// Order `n`.
    pub fn dim(&self) -> usize {
        self.band.len()
    }

    /// `A[i, j]` (zero outside the band).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        if i - j > BANDWIDTH {
            0.0
        } else {
            self.band[i][i - j]
        }
    }

    /// Add `value` to `A[i, j]` (and so to `A[j, i]`).
    ///
    /// # Panics
    /// If `|i − j|` exceeds the bandwidth or an index is out of range.
    #[track_caller]
    pub fn add(&mut self, i: usize, j: usize, value: f64) {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        assert!(i - j <= BANDWIDTH, "entry ({i}, {j}) outside the band");
        self.band[i][i - j] += value;
    }

    /// `self + s · other`, elementwise.
    ///
    /// # Panics
    /// If the orders differ.
    #[track_caller]
    pub fn plus_scaled(&self, s: f64, other: &SymBand) -> SymBand {
        assert_eq!(self.dim(), other.dim(), "band matrices of different order");
        SymBand {
            band: self
                .band
                .iter()
                .zip(&other.band)
                .map(|(a, b)| std::array::from_fn(|k| a[k] + s * b[k]))
                .collect(),
        }
    }

    /// Write `self − σ·m` into `out` (same orders).
    fn shifted_into(&self, sigma: f64, m: &SymBand, out: &mut SymBand) {
        for ((o, a), b) in out.band.iter_mut().zip(&self.band).zip(&m.band) {
            for k in 0..=BANDWIDTH {
                o[k] = a[k] - sigma * b[k];
            }
        }
    }

    /// `y = A x`.
    ///
    /// # Panics
    /// If the lengths differ from the order.
    #[track_caller]
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        let n = self.dim();
        assert!(x.len() == n && y.len() == n, "vector length ≠ matrix order");
        y.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..n {
            let row = &self.band[i];
            y[i] += row[0] * x[i];
            for k in 1..=BANDWIDTH.min(i) {
                let j = i - k;
                y[i] += row[k] * x[j];
                y[j] += row[k] * x[i];
            }
        }
    }

    /// `xᵀ A y`.
    pub fn quad(&self, x: &[f64], y: &[f64]) -> f64 {
        let n = self.dim();
        let mut s = 0.0;
        for i in 0..n {
            let row = &self.band[i];
            s += row[0] * x[i] * y[i];
            for k in 1..=BANDWIDTH.min(i) {
                let j = i - k;
                s += row[k] * (x[i] * y[j] + x[j] * y[i]);
            }
        }
        s
    }

    /// The dense matrix (for the oracle and for export).
    pub fn to_dense(&self) -> nalgebra::DMatrix<f64> {
        let n = self.dim();
        nalgebra::DMatrix::from_fn(n, n, |i, j| self.get(i, j))
    }

    /// Largest absolute diagonal entry.
    fn max_diag(&self) -> f64 {
        self.band.iter().map(|r| r[0].abs()).fold(0.0, f64::max)
    }
}

/// `L D Lᵀ` factors of a symmetric band matrix without pivoting: unit lower `L` in the same band
/// layout (`l[i][k] = L[i, i − k]`, `k ≥ 1`) and `D` on `l[i][0]`.
#[derive(Debug, Clone)]
struct Ldl {
    l: Vec<[f64; BANDWIDTH + 1]>,
}

impl Ldl {
    fn new(n: usize) -> Self {
        Ldl {
            l: vec![[0.0; BANDWIDTH + 1]; n],
        }
    }

    /// Factor `a`; a pivot that vanishes (the shift sits on an eigenvalue) is replaced by
    /// `tiny` of the same sign convention (positive) so the solve stays finite. Returns the number
    /// of negative pivots.
    fn factor(&mut self, a: &SymBand, tiny: f64) -> usize {
        let n = a.dim();
        let mut negatives = 0;
        for i in 0..n {
            let kmax = BANDWIDTH.min(i);
            // L[i, j] for j = i − k, k = kmax..1 (ascending j).
            for k in (1..=kmax).rev() {
                let j = i - k;
                let mut s = a.band[i][k];
                // Σ_{c < j, c ≥ i − bw} L[i,c] D[c] L[j,c]
                for kc in (k + 1)..=kmax {
                    let c = i - kc;
                    let kj = j - c; // ≤ bandwidth since c ≥ i − bw
                    s -= self.l[i][kc] * self.l[c][0] * self.l[j][kj];
                }
                self.l[i][k] = s / self.l[j][0];
            }
            let mut d = a.band[i][0];
            for k in 1..=kmax {
                let c = i - k;
                d -= self.l[i][k] * self.l[i][k] * self.l[c][0];
            }
            if d.abs() < tiny {
                d = if d < 0.0 { -tiny } else { tiny };
            }
            if d < 0.0 {
                negatives += 1;
            }
            self.l[i][0] = d;
        }
        negatives
    }

    /// Solve `L D Lᵀ x = b` in place.
    fn solve(&self, x: &mut [f64]) {
        let n = x.len();
        for i in 0..n {
            let mut s = x[i];
            for k in 1..=BANDWIDTH.min(i) {
                s -= self.l[i][k] * x[i - k];
            }
            x[i] = s;
        }
        for i in 0..n {
            x[i] /= self.l[i][0];
        }
        for i in (0..n).rev() {
            let mut s = x[i];
            for k in 1..=BANDWIDTH.min(n - 1 - i) {
                s -= self.l[i + k][k] * x[i + k];
            }
            x[i] = s;
        }
    }
}

/// The lowest eigenpairs of `K φ = λ M φ`: eigenvalues ascending, vectors M-orthonormal
/// (`φ_iᵀ M φ_j = δ_ij`), plus how the solve went. An eigenvalue that the Sturm counts place
/// within `±10⁻¹³ max(K_ii)/max(M_ii)` of zero is returned as exactly 0.
#[derive(Debug, Clone, PartialEq)]
pub struct EigenPairs {
    /// Eigenvalues `λ_j = ω_j²`, (rad/s)², ascending.
    pub values: Vec<f64>,
    /// Eigenvectors, one per eigenvalue, M-orthonormal.
    pub vectors: Vec<Vec<f64>>,
    /// Diagnostics.
    pub info: EigenInfo,
}

/// Diagnostics of [`lowest_eigenpairs`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EigenInfo {
    /// `L D Lᵀ` factorisations made (Sturm counts and shifts).
    pub factorisations: usize,
    /// Inverse-iteration steps over all modes.
    pub iterations: usize,
    /// Largest relative residual `‖Kφ − λMφ‖ / ‖Kφ‖` (Euclidean; `‖λMφ‖` when `Kφ = 0`).
    pub max_residual: f64,
}

/// Relative width of a bracket holding one eigenvalue at which the vector iteration takes over:
/// with the shift at its centre, inverse iteration gains at least a factor
/// `0.01 λ / gap` per step.
const ISOLATED_WIDTH: f64 = 0.02;
/// Relative width at which bisection stops for eigenvalues it cannot separate (a cluster); the
/// M-orthogonalisation then separates their vectors.
const CLUSTER_WIDTH: f64 = 1e-12;
/// Inverse iteration stops when the M-norm change of the normalised iterate is below this.
const ITERATION_TOLERANCE: f64 = 1e-13;
/// Most inverse-iteration steps per mode.
const MAX_ITERATIONS: usize = 60;
/// A computed pair is refused when its relative residual exceeds this.
const RESIDUAL_LIMIT: f64 = 1e-6;

/// The `count` lowest eigenpairs of `K φ = λ M φ` for symmetric band `K` (positive
/// semi-definite) and `M` (positive definite), by Sturm bisection and shift-invert inverse
/// iteration (module docs).
///
/// # Errors
/// [`BladeError::Eigen`] when `M` is not positive definite, `K` has a negative eigenvalue, the
/// matrices are not finite, or the iteration does not converge; [`BladeError::TooFewModes`]
/// when `count` exceeds the order.
pub fn lowest_eigenpairs(k: &SymBand, m: &SymBand, count: usize) -> Result<EigenPairs, BladeError> {
    let n = k.dim();
    if m.dim() != n {
        return Err(BladeError::Eigen {
            reason: format!("stiffness of order {n} but mass of order {}", m.dim()),
        });
    }
    if count > n {
        return Err(BladeError::TooFewModes {
            available: n,
            requested: count,
        });
    }
    if k.band
        .iter()
        .chain(&m.band)
        .flatten()
        .any(|v| !v.is_finite())
    {
        return Err(BladeError::Eigen {
            reason: "the stiffness or mass matrix has a non-finite entry".into(),
        });
    }
    let mut info = EigenInfo::default();
    let mut ldl = Ldl::new(n);
    let mut work = SymBand::zeros(n);
    let scale_k = k.max_diag();
    let scale_m = m.max_diag();
    if scale_m.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return Err(BladeError::Eigen {
            reason: "the mass matrix is zero".into(),
        });
    }
    // M must be positive definite: factor it and look at the pivots.
    work.band.clone_from(&m.band);
    let tiny_m = scale_m * 1e-300;
    if ldl.factor(&work, tiny_m) > 0 || ldl.l.iter().any(|r| r[0] <= scale_m * 1e-14) {
        return Err(BladeError::Eigen {
            reason: "the mass matrix is not positive definite".into(),
        });
    }
    info.factorisations += 1;
    // Spectrum scale: eigenvalues lie in [0, λ_max] with λ_max ≤ ‖M⁻¹K‖; K_ii/M_ii is a fair
    // yardstick of the upper part.
    let scale = (scale_k / scale_m).max(f64::MIN_POSITIVE);
    let tiny = (scale_k + scale_m) * 1e-15;
    let floor = scale * 1e-13;
    let mut sturm = |sigma: f64, info: &mut EigenInfo| {
        k.shifted_into(sigma, m, &mut work);
        info.factorisations += 1;
        ldl.factor(&work, tiny)
    };
    // K must be positive semi-definite: nothing below −floor.
    if sturm(-floor, &mut info) > 0 {
        return Err(BladeError::Eigen {
            reason: "the stiffness matrix is not positive semi-definite (negative eigenvalue)"
                .into(),
        });
    }
    // Brackets lower[j] < λ_j ≤ upper[j], with the Sturm counts at their ends.
    let mut lower = vec![-floor; count];
    let mut upper = vec![f64::INFINITY; count];
    let mut count_lower = vec![0; count];
    let mut count_upper = vec![n; count];
    let update = |sigma: f64,
                  c: usize,
                  lower: &mut [f64],
                  upper: &mut [f64],
                  cl: &mut [usize],
                  cu: &mut [usize]| {
        for j in 0..count {
            if j < c {
                if sigma < upper[j] {
                    upper[j] = sigma;
                    cu[j] = c;
                }
            } else if sigma > lower[j] {
                lower[j] = sigma;
                cl[j] = c;
            }
        }
    };
    // Eigenvalues at zero (a hinged blade at rest: rigid flap).
    let c0 = sturm(floor, &mut info);
    update(
        floor,
        c0,
        &mut lower,
        &mut upper,
        &mut count_lower,
        &mut count_upper,
    );
    // An upper bound for the highest wanted eigenvalue.
    if count > 0 {
        let mut sigma = scale;
        for _ in 0..200 {
            let c = sturm(sigma, &mut info);
            update(
                sigma,
                c,
                &mut lower,
                &mut upper,
                &mut count_lower,
                &mut count_upper,
            );
            if c >= count {
                break;
            }
            sigma *= 8.0;
        }
        if !upper[count - 1].is_finite() {
            return Err(BladeError::Eigen {
                reason: "no upper bound found for the eigenvalues".into(),
            });
        }
    }
    // Bisection (geometric once the bracket is positive) until each eigenvalue is alone in a
    // bracket of relative width ISOLATED_WIDTH, or a cluster is bracketed to CLUSTER_WIDTH.
    for j in 0..count {
        for _ in 0..200 {
            let (lo, hi) = (lower[j], upper[j]);
            let size = hi.abs().max(floor);
            let isolated = count_lower[j] == j && count_upper[j] == j + 1;
            if (isolated && hi - lo <= ISOLATED_WIDTH * size) || hi - lo <= CLUSTER_WIDTH * size {
                break;
            }
            let sigma = if lo > 0.0 {
                (lo * hi).sqrt()
            } else {
                0.5 * (lo + hi)
            };
            let c = sturm(sigma, &mut info);
            update(
                sigma,
                c,
                &mut lower,
                &mut upper,
                &mut count_lower,
                &mut count_upper,
            );
        }
    }
    // Vectors by shift-invert inverse iteration.
    let mut values = Vec::with_capacity(count);
    let mut vectors: Vec<Vec<f64>> = Vec::with_capacity(count);
    let mut mx = vec![0.0; n];
    let mut kx = vec![0.0; n];
    for j in 0..count {
        let sigma = 0.5 * (lower[j] + upper[j]);
        k.shifted_into(sigma, m, &mut work);
        ldl.factor(&work, tiny);
        info.factorisations += 1;
        // Start: a smooth, generic vector.
        let mut x: Vec<f64> = (0..n)
            .map(|i| 1.0 + 0.37 * ((i as f64) * 0.913 + j as f64).sin())
            .collect();
        let mut converged = false;
        for _ in 0..MAX_ITERATIONS {
            info.iterations += 1;
            m.mul_vec(&x, &mut mx);
            let mut y = mx.clone();
            ldl.solve(&mut y);
            m_orthogonalise(&mut y, &vectors, m);
            let norm = m.quad(&y, &y).sqrt();
            if !(norm.is_finite() && norm > 0.0) {
                return Err(BladeError::Eigen {
                    reason: format!("inverse iteration for mode {} broke down", j + 1),
                });
            }
            y.iter_mut().for_each(|v| *v /= norm);
            // Align sign with the previous iterate before measuring the change.
            let s = m.quad(&x, &y);
            if s < 0.0 {
                y.iter_mut().for_each(|v| *v = -*v);
            }
            let mut d = y.clone();
            d.iter_mut().zip(&x).for_each(|(a, b)| *a -= b);
            let change = m.quad(&d, &d).sqrt();
            x = y;
            if change < ITERATION_TOLERANCE {
                converged = true;
                break;
            }
        }
        // A vector that still wanders at the rounding level (close eigenvalues) is accepted when
        // its residual is small; refused below otherwise.
        k.mul_vec(&x, &mut kx);
        m.mul_vec(&x, &mut mx);
        let lambda = m.quad(&x, &x).recip() * k.quad(&x, &x);
        let knorm = kx.iter().map(|v| v * v).sum::<f64>().sqrt();
        let rnorm = kx
            .iter()
            .zip(&mx)
            .map(|(a, b)| (a - lambda * b).powi(2))
            .sum::<f64>()
            .sqrt();
        let denom = if knorm > 0.0 {
            knorm
        } else {
            (lambda * mx.iter().map(|v| v * v).sum::<f64>().sqrt()).max(tiny)
        };
        let residual = rnorm / denom;
        // Residuals of a zero eigenvalue are measured against the matrix scale.
        let residual = if lambda.abs() <= floor {
            rnorm / (scale_k * x.iter().map(|v| v * v).sum::<f64>().sqrt()).max(tiny)
        } else {
            residual
        };
        if !residual.is_finite() || residual > RESIDUAL_LIMIT {
            return Err(BladeError::Eigen {
                reason: format!(
                    "inverse iteration for mode {} {} (relative residual {residual:.2e})",
                    j + 1,
                    if converged {
                        "converged to an inaccurate vector"
                    } else {
                        "did not converge"
                    }
                ),
            });
        }
        info.max_residual = info.max_residual.max(residual);
        // Below the resolution of the Sturm counts the eigenvalue is zero (a hinged blade at
        // rest); its Rayleigh quotient there is the rounding of K's largest entries.
        let lambda = if upper[j] <= floor && lambda.abs() <= floor {
            0.0
        } else {
            lambda
        };
        values.push(lambda);
        vectors.push(x);
    }
    Ok(EigenPairs {
        values,
        vectors,
        info,
    })
}

/// Remove from `y` its M-components along the M-orthonormal `basis` (twice, for stability).
fn m_orthogonalise(y: &mut [f64], basis: &[Vec<f64>], m: &SymBand) {
    for _ in 0..2 {
        for b in basis {
            let c = m.quad(b, y);
            y.iter_mut().zip(b).for_each(|(v, bv)| *v -= c * bv);
        }
    }
}

/// Dense oracle: all eigenpairs of `K φ = λ M φ` by the Cholesky factor `M = L Lᵀ` and the
/// symmetric eigen-decomposition of `L⁻¹ K L⁻ᵀ` (nalgebra). Slow (`O(n³)`) and obviously
/// correct; used by the tests to check [`lowest_eigenpairs`]. Eigenvalues ascending; vectors
/// M-orthonormal, as columns.
///
/// # Errors
/// [`BladeError::Eigen`] when `M` is not positive definite or the matrices differ in shape.
pub fn dense_eigenpairs(
    k: &nalgebra::DMatrix<f64>,
    m: &nalgebra::DMatrix<f64>,
) -> Result<(Vec<f64>, nalgebra::DMatrix<f64>), BladeError> {
    if k.shape() != m.shape() || !k.is_square() {
        return Err(BladeError::Eigen {
            reason: format!(
                "stiffness {:?} and mass {:?} must be square of one order",
                k.shape(),
                m.shape()
            ),
        });
    }
    let chol = m.clone().cholesky().ok_or_else(|| BladeError::Eigen {
        reason: "the mass matrix is not positive definite (Cholesky failed)".into(),
    })?;
    let l = chol.l();
    let linv = l.clone().try_inverse().ok_or_else(|| BladeError::Eigen {
        reason: "the Cholesky factor of the mass matrix is singular".into(),
    })?;
    let a = &linv * k * linv.transpose();
    let a = (&a + a.transpose()) * 0.5;
    let eig = a.symmetric_eigen();
    let mut order: Vec<usize> = (0..eig.eigenvalues.len()).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let values = order.iter().map(|&i| eig.eigenvalues[i]).collect();
    let lt_inv = linv.transpose();
    let vectors = nalgebra::DMatrix::from_fn(k.nrows(), order.len(), |r, c| {
        (lt_inv.row(r) * eig.eigenvectors.column(order[c]))[(0, 0)]
    });
    Ok((values, vectors))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// A random-ish symmetric band matrix that is diagonally dominant (positive definite).
    fn test_band(n: usize, seed: f64, diag: f64) -> SymBand {
        let mut a = SymBand::zeros(n);
        for i in 0..n {
            for k in 1..=BANDWIDTH.min(i) {
                a.add(i, i - k, ((i * 7 + k * 3) as f64 * seed).sin());
            }
            a.add(i, i, diag + (i as f64 * seed).cos());
        }
        a
    }

    #[test]
    fn ldl_solve_matches_dense_solve() {
        let a = test_band(17, 0.77, 8.0);
        let mut ldl = Ldl::new(17);
        assert_eq!(ldl.factor(&a, 1e-300), 0);
        let b: Vec<f64> = (0..17).map(|i| (i as f64).sqrt() - 1.5).collect();
        let mut x = b.clone();
        ldl.solve(&mut x);
        let dense = a
            .to_dense()
            .lu()
            .solve(&nalgebra::DVector::from_vec(b))
            .unwrap();
        for i in 0..17 {
            assert_relative_eq!(x[i], dense[i], epsilon = 1e-12);
        }
    }

    #[test]
    fn sturm_count_equals_dense_eigenvalues_below_shift() {
        let k = test_band(20, 0.31, 6.0);
        let m = test_band(20, 0.53, 9.0);
        let (values, _) = dense_eigenpairs(&k.to_dense(), &m.to_dense()).unwrap();
        let mut ldl = Ldl::new(20);
        let mut work = SymBand::zeros(20);
        for sigma in [0.1, 0.4, 0.6, 0.8, 1.0, 1.5] {
            k.shifted_into(sigma, &m, &mut work);
            let below = values.iter().filter(|&&v| v < sigma).count();
            assert_eq!(ldl.factor(&work, 1e-300), below, "σ = {sigma}");
        }
    }

    #[test]
    fn banded_eigenpairs_match_dense_oracle() {
        let k = test_band(30, 0.41, 7.0);
        let m = test_band(30, 0.29, 10.0);
        let (values, _) = dense_eigenpairs(&k.to_dense(), &m.to_dense()).unwrap();
        let pairs = lowest_eigenpairs(&k, &m, 5).unwrap();
        for j in 0..5 {
            assert_relative_eq!(pairs.values[j], values[j], max_relative = 1e-10);
        }
        for i in 0..5 {
            for j in 0..5 {
                let expected = if i == j { 1.0 } else { 0.0 };
                assert_relative_eq!(
                    m.quad(&pairs.vectors[i], &pairs.vectors[j]),
                    expected,
                    epsilon = 1e-10
                );
            }
        }
    }

    #[test]
    fn indefinite_mass_and_bad_entries_are_errors_not_panics() {
        let k = test_band(6, 0.3, 5.0);
        let mut m = test_band(6, 0.2, 5.0);
        m.add(2, 2, -20.0);
        assert!(matches!(
            lowest_eigenpairs(&k, &m, 2),
            Err(BladeError::Eigen { .. })
        ));
        let mut kbad = k.clone();
        kbad.add(0, 0, f64::NAN);
        assert!(matches!(
            lowest_eigenpairs(&kbad, &test_band(6, 0.2, 5.0), 2),
            Err(BladeError::Eigen { .. })
        ));
        let mut kneg = k.clone();
        kneg.add(3, 3, -40.0);
        assert!(matches!(
            lowest_eigenpairs(&kneg, &test_band(6, 0.2, 5.0), 2),
            Err(BladeError::Eigen { .. })
        ));
        assert!(matches!(
            lowest_eigenpairs(&k, &test_band(6, 0.2, 5.0), 7),
            Err(BladeError::TooFewModes {
                available: 6,
                requested: 7
            })
        ));
    }
}

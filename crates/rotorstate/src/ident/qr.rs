//! Streaming least squares: the upper-triangular factor `R` of `[Φ | y]`, updated row by row
//! with Givens rotations, so memory is `O(d²)` whatever the record length (docs/model.md §6.1).

use super::IdentError;
use crate::numerics::simd::avx_dispatch;
use nalgebra::{DMatrix, DVector};

/// Default limit on the condition number of the column-scaled `R` factor beyond which the
/// regressors are declared not persistently exciting.
pub const CONDITION_LIMIT: f64 = 1e10;

/// Upper-triangular `R` (`n × n`, row-major, `n = d + 1`) of the QR factorisation of the rows
/// `[φᵀ, y]` added so far: `RᵀR = [Φ y]ᵀ[Φ y]` without ever forming that product.
#[derive(Debug, Clone, PartialEq)]
pub struct QrAccumulator {
    n: usize,
    r: Vec<f64>,
    rows: usize,
}

/// The least-squares solution read from an accumulated `R`.
#[derive(Debug, Clone, PartialEq)]
pub struct LsSolution {
    /// `θ̂ = R₁₁⁻¹ r₁₂`.
    pub theta: Vec<f64>,
    /// Residual sum of squares `Σε² = r₂₂²`.
    pub rss: f64,
    /// `(ΦᵀΦ)⁻¹ = R₁₁⁻¹R₁₁⁻ᵀ` (multiply by the noise variance for the covariance).
    pub inv_gram: DMatrix<f64>,
    /// 2-norm condition number of `R₁₁` with unit-norm columns.
    pub condition: f64,
    /// Rows accumulated.
    pub rows: usize,
}

impl QrAccumulator {
    /// Empty accumulator for `d` regressors plus the right-hand side.
    pub fn new(d: usize) -> Self {
        let n = d + 1;
        QrAccumulator {
            n,
            r: vec![0.0; n * n],
            rows: 0,
        }
    }

    /// Number of regressors `d`.
    pub fn n_params(&self) -> usize {
        self.n - 1
    }

    /// Rows added so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Forget everything.
    pub fn reset(&mut self) {
        self.r.iter_mut().for_each(|v| *v = 0.0);
        self.rows = 0;
    }

    /// Entry `(i, j)` of `R`.
    pub fn r(&self, i: usize, j: usize) -> f64 {
        self.r[i * self.n + j]
    }

    /// Rotate the row `[φᵀ, y]` (length `d + 1`, overwritten as scratch) into `R`.
    /// No allocation; `O(d²)`.
    ///
    /// # Panics
    /// If `row.len() != d + 1`.
    #[track_caller]
    pub fn add_row(&mut self, row: &mut [f64]) {
        assert_eq!(row.len(), self.n, "QrAccumulator::add_row: row length");
        let n = self.n;
        for j in 0..n {
            let b = row[j];
            if b == 0.0 {
                continue;
            }
            let a = self.r[j * n + j];
            let rho = (a * a + b * b).sqrt();
            let (c, s) = (a / rho, b / rho);
            self.r[j * n + j] = rho;
            let rj = &mut self.r[j * n + j + 1..(j + 1) * n];
            for (rjk, xk) in rj.iter_mut().zip(row[j + 1..].iter_mut()) {
                let (p, q) = (*rjk, *xk);
                *rjk = c * p + s * q;
                *xk = c * q - s * p;
            }
        }
        self.rows += 1;
    }

    /// Rotate a block of `m` rows into `R` with one Householder reflection per column
    /// (`O(m n²)`, no square roots per row). `block` holds the rows column-major: column `j` of
    /// the block (regressor `j`, or the right-hand side for `j = d`) is
    /// `block[j*m .. (j+1)*m]`. The block is overwritten as scratch. No allocation.
    ///
    /// # Panics
    /// If `block.len() < m (d + 1)`.
    #[track_caller]
    pub fn add_block(&mut self, block: &mut [f64], m: usize) {
        let n = self.n;
        assert!(
            block.len() >= m * n,
            "QrAccumulator::add_block: block too short"
        );
        if m == 0 {
            return;
        }
        let block = &mut block[..m * n];
        householder(&mut self.r, n, block, m);
        self.rows += m;
    }

    /// The factor of rows whose Gram matrix `[Φ y]ᵀ[Φ y]` is `gram` (row-major
    /// `(d+1) × (d+1)`, only the upper triangle is read), by Cholesky — the same `R` as
    /// rotating the `rows` rows in, up to the signs of its rows, for a fraction of the work.
    ///
    /// Returns `None` when that would lose accuracy: when `R₁₁` is not numerically positive
    /// definite, or when with unit-norm columns `‖R₁₁‖_F ‖R₁₁⁻¹‖_F` (an upper bound on its
    /// 2-norm condition number) exceeds `limit`. Normal equations square the condition number,
    /// so callers keep `limit` small (say `1e4`, about 8 significant digits left in a solve)
    /// and rotate the rows in with [`QrAccumulator::add_block`] otherwise.
    pub(crate) fn from_gram(gram: &[f64], d: usize, rows: usize, limit: f64) -> Option<Self> {
        let n = d + 1;
        assert!(
            gram.len() >= n * n,
            "QrAccumulator::from_gram: gram too short"
        );
        let mut r = vec![0.0; n * n];
        for j in 0..n {
            let mut piv = gram[j * n + j];
            for k in 0..j {
                piv -= r[k * n + j] * r[k * n + j];
            }
            let rjj = if j < d {
                // a pivot lost to rounding against the column's own size: not positive definite
                if !(piv > 1e-14 * gram[j * n + j]) || !piv.is_finite() {
                    return None;
                }
                piv.sqrt()
            } else {
                // residual norm: may round to slightly negative for an exact fit
                piv.max(0.0).sqrt()
            };
            r[j * n + j] = rjj;
            if rjj == 0.0 {
                continue;
            }
            for i in j + 1..n {
                let mut v = gram[j * n + i];
                for k in 0..j {
                    v -= r[k * n + j] * r[k * n + i];
                }
                r[j * n + i] = v / rjj;
            }
        }
        // condition bound of the column-scaled R₁₁: ‖R_s‖_F = √d; ‖R_s⁻¹‖_F by back substitution
        let scale: Vec<f64> = (0..d).map(|j| gram[j * n + j].sqrt()).collect();
        let mut inv = vec![0.0; d * d]; // row-major upper triangle of R_s⁻¹
        let mut fro = 0.0;
        for c in 0..d {
            for i in (0..=c).rev() {
                let mut v = if i == c { 1.0 } else { 0.0 };
                for k in i + 1..=c {
                    v -= r[i * n + k] / scale[k] * inv[k * d + c];
                }
                let x = v / (r[i * n + i] / scale[i]);
                inv[i * d + c] = x;
                fro += x * x;
            }
        }
        let bound = (d as f64).sqrt() * fro.sqrt();
        if !(bound <= limit) {
            return None;
        }
        Some(QrAccumulator { n, r, rows })
    }

    /// `θ̂ = R₁₁⁻¹ r₁₂` by back substitution alone (no condition number, no covariance);
    /// `None` if a diagonal entry of `R₁₁` is zero or the result is not finite.
    pub(crate) fn back_substitute(&self) -> Option<Vec<f64>> {
        let (n, d) = (self.n, self.n - 1);
        let mut theta = vec![0.0; d];
        for i in (0..d).rev() {
            let mut v = self.r[i * n + d];
            for k in i + 1..d {
                v -= self.r[i * n + k] * theta[k];
            }
            let rii = self.r[i * n + i];
            if rii == 0.0 {
                return None;
            }
            theta[i] = v / rii;
        }
        theta.iter().all(|v| v.is_finite()).then_some(theta)
    }

    /// Solve the least-squares problem from `R`.
    ///
    /// # Errors
    /// [`IdentError::TooFewSamples`] if no more rows than parameters were added,
    /// [`IdentError::NotPersistentlyExciting`] if the column-scaled `R₁₁` has condition number
    /// above `limit`, [`IdentError::NotFiniteFactor`] if `R` holds a non-finite entry.
    pub fn solve(&self, limit: f64) -> Result<LsSolution, IdentError> {
        let d = self.n - 1;
        if self.rows <= d {
            return Err(IdentError::TooFewSamples {
                rows: self.rows,
                params: d,
            });
        }
        let mut r11 = DMatrix::<f64>::zeros(d, d);
        for i in 0..d {
            for j in i..d {
                r11[(i, j)] = self.r(i, j);
            }
        }
        let mut scaled = r11.clone();
        for j in 0..d {
            let norm = scaled.column(j).norm();
            if norm > 0.0 {
                scaled.column_mut(j).scale_mut(1.0 / norm);
            }
        }
        // Bounded: an R factor with a non-finite entry would keep nalgebra's SVD spinning.
        let sv = crate::numerics::bounded_svd(&scaled, false, false)
            .ok_or(IdentError::NotFiniteFactor)?
            .singular_values;
        let (smax, smin) = (sv.max(), sv.min());
        let condition = if smin > 0.0 {
            smax / smin
        } else {
            f64::INFINITY
        };
        if condition.is_nan() || condition > limit {
            return Err(IdentError::NotPersistentlyExciting { condition, limit });
        }
        let rhs = DVector::from_iterator(d, (0..d).map(|i| self.r(i, d)));
        let theta = r11
            .solve_upper_triangular(&rhs)
            .ok_or(IdentError::NotPersistentlyExciting { condition, limit })?;
        let rinv = r11
            .solve_upper_triangular(&DMatrix::identity(d, d))
            .ok_or(IdentError::NotPersistentlyExciting { condition, limit })?;
        let inv_gram = &rinv * rinv.transpose();
        let rdd = self.r(d, d);
        Ok(LsSolution {
            theta: theta.iter().copied().collect(),
            rss: rdd * rdd,
            inv_gram,
            condition,
            rows: self.rows,
        })
    }

    /// Solve the damped problem `min ‖Φδ − y‖² + μ Σ_i (s_i δ_i)²` (Levenberg–Marquardt with
    /// scaling `s`) by rotating the rows `√μ s_i e_iᵀ` into a copy of `R₁₁`. Returns `δ`.
    pub(crate) fn solve_damped(&self, mu: f64, scale: &[f64]) -> Option<Vec<f64>> {
        let d = self.n - 1;
        let mut acc = self.clone();
        let mut row = vec![0.0; self.n];
        // drop the residual row so only R₁₁ and r₁₂ matter
        for k in 0..d {
            row.iter_mut().for_each(|v| *v = 0.0);
            row[k] = (mu.sqrt()) * scale[k];
            acc.add_row(&mut row);
        }
        let mut r11 = DMatrix::<f64>::zeros(d, d);
        for i in 0..d {
            for j in i..d {
                r11[(i, j)] = acc.r(i, j);
            }
        }
        let rhs = DVector::from_iterator(d, (0..d).map(|i| acc.r(i, d)));
        r11.solve_upper_triangular(&rhs)
            .map(|v| v.iter().copied().collect())
    }
}

avx_dispatch! {
    /// [`householder_block`], with AVX when the CPU has it.
    fn householder(r: &mut [f64], n: usize, block: &mut [f64], m: usize) => householder_block
}

/// The body of [`QrAccumulator::add_block`] on the row-major `n × n` factor `r` (the same
/// operations with or without AVX, so the same results).
#[inline(always)]
fn householder_block(r: &mut [f64], n: usize, block: &mut [f64], m: usize) {
    for j in 0..n {
        let (head, tail) = block.split_at_mut((j + 1) * m);
        let col = &head[j * m..];
        let sigma = dot_body(col, col);
        if sigma == 0.0 {
            continue;
        }
        let x0 = r[j * n + j];
        let norm = (x0 * x0 + sigma).sqrt();
        let alpha = if x0 > 0.0 { -norm } else { norm };
        let v0 = x0 - alpha;
        let tau = 2.0 / (v0 * v0 + sigma);
        r[j * n + j] = alpha;
        let rj = &mut r[j * n + j + 1..(j + 1) * n];
        for (other, rjk) in tail.chunks_exact_mut(m).zip(rj.iter_mut()) {
            let s = tau * (v0 * *rjk + dot_body(col, other));
            *rjk -= s * v0;
            for (b, a) in other.iter_mut().zip(col) {
                *b -= s * a;
            }
        }
    }
}

/// Partial sums of [`dot`]: enough independent accumulators (four AVX registers) that the
/// additions are not one serial chain.
pub(crate) const LANES: usize = 16;

/// Sum of the [`LANES`] partial sums by halving (`h_i = s_i + s_{i+8}`, then `h_i + h_{i+4}`,
/// then the same on four and on two): a fixed order, so results are reproducible, and the order
/// in which vector registers reduce, so the partial sums stay in plain vector lanes inside the
/// loops.
#[inline(always)]
pub(crate) fn reduce(s: &[f64; LANES]) -> f64 {
    let mut h = [0.0; 8];
    for i in 0..8 {
        h[i] = s[i] + s[i + 8];
    }
    let q = [h[0] + h[4], h[1] + h[5], h[2] + h[6], h[3] + h[7]];
    (q[0] + q[2]) + (q[1] + q[3])
}

avx_dispatch! {
    /// `Σ aᵢbᵢ` over the common length with [`LANES`] independent partial sums, so the compiler
    /// can keep several SIMD accumulators in flight instead of one serial chain of additions.
    /// Uses AVX when the CPU has it: the same operations in the same order (no FMA), so the
    /// result is the same bit for bit either way.
    #[inline]
    pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 => dot_body
}

#[inline(always)]
fn dot_body(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let mut s = [0.0f64; LANES];
    let mut tail = 0.0;
    add_products(&a[..n], &b[..n], &mut s, &mut tail);
    reduce(&s) + tail
}

/// Add `Σ aᵢbᵢ` (over the common length) to the [`LANES`] partial sums `s`, the remainder that
/// does not fill a lane group to `tail` — the one inner loop of [`dot`] and of the streamed
/// Gram products.
#[inline(always)]
pub(crate) fn add_products(a: &[f64], b: &[f64], s: &mut [f64; LANES], tail: &mut f64) {
    let (ac, bc) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let (ar, br) = (ac.remainder(), bc.remainder());
    // a local copy keeps the partial sums in registers
    let mut acc = *s;
    for (x, y) in ac.zip(bc) {
        for i in 0..LANES {
            acc[i] += x[i] * y[i];
        }
    }
    *s = acc;
    for (x, y) in ar.iter().zip(br) {
        *tail += x * y;
    }
}

/// A buffer of rows that are rotated into a [`QrAccumulator`] in blocks of `m` with
/// [`QrAccumulator::add_block`]. Allocated once; [`RowBlock::push`] does not allocate.
#[derive(Debug, Clone)]
pub struct RowBlock {
    buf: Vec<f64>,
    m: usize,
    n: usize,
    filled: usize,
}

impl RowBlock {
    /// A buffer of `m` rows of `d + 1` entries.
    pub fn new(d: usize, m: usize) -> Self {
        RowBlock {
            buf: vec![0.0; m.max(1) * (d + 1)],
            m: m.max(1),
            n: d + 1,
            filled: 0,
        }
    }

    /// Append the row `[φᵀ, y]`, flushing into `acc` when the buffer is full.
    ///
    /// # Panics
    /// If `row.len() != d + 1`.
    #[track_caller]
    pub fn push(&mut self, acc: &mut QrAccumulator, row: &[f64]) {
        assert_eq!(row.len(), self.n, "RowBlock::push: row length");
        for (j, &v) in row.iter().enumerate() {
            self.buf[j * self.m + self.filled] = v;
        }
        self.filled += 1;
        if self.filled == self.m {
            acc.add_block(&mut self.buf, self.m);
            self.filled = 0;
        }
    }

    /// Rotate the rows still buffered into `acc`.
    pub fn flush(&mut self, acc: &mut QrAccumulator) {
        let p = self.filled;
        if p == 0 {
            return;
        }
        // compact to a contiguous block of p rows (in place, column by column)
        for j in 1..self.n {
            self.buf.copy_within(j * self.m..j * self.m + p, j * p);
        }
        acc.add_block(&mut self.buf, p);
        self.filled = 0;
    }
}

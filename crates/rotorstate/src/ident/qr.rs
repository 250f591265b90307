//! Streaming least squares: the upper-triangular factor `R` of `[Φ | y]`, updated row by row
//! with Givens rotations, so memory is `O(d²)` whatever the record length (MODEL.md §6.1).

use super::IdentError;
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
        for j in 0..n {
            let (head, tail) = block.split_at_mut((j + 1) * m);
            let col = &head[j * m..];
            let sigma: f64 = col.iter().map(|v| v * v).sum();
            if sigma == 0.0 {
                continue;
            }
            let x0 = self.r[j * n + j];
            let norm = (x0 * x0 + sigma).sqrt();
            let alpha = if x0 > 0.0 { -norm } else { norm };
            let v0 = x0 - alpha;
            let tau = 2.0 / (v0 * v0 + sigma);
            self.r[j * n + j] = alpha;
            for k in j + 1..n {
                let other = &mut tail[(k - j - 1) * m..(k - j) * m];
                let dot: f64 = col.iter().zip(other.iter()).map(|(a, b)| a * b).sum();
                let s = tau * (v0 * self.r[j * n + k] + dot);
                self.r[j * n + k] -= s * v0;
                for (b, a) in other.iter_mut().zip(col) {
                    *b -= s * a;
                }
            }
        }
        self.rows += m;
    }

    /// Solve the least-squares problem from `R`.
    ///
    /// # Errors
    /// [`IdentError::TooFewSamples`] if no more rows than parameters were added,
    /// [`IdentError::NotPersistentlyExciting`] if the column-scaled `R₁₁` has condition number
    /// above `limit`.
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
        let sv = scaled.singular_values();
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

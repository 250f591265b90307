//! Real polynomials with ascending coefficients and square polynomial matrices: just the
//! arithmetic the inverse-model filter design needs (products, sums, determinants and adjugates
//! by cofactors, evaluation at complex points). No root finding here.

use num_complex::Complex64;

/// A real polynomial `p(s) = Σ_k c_k s^k`, coefficients in ascending powers.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RealPoly {
    coefficients: Vec<f64>,
}

impl RealPoly {
    /// The polynomial with ascending coefficients `c_0, c_1, …` (trailing zeros are dropped).
    pub fn new(coefficients: Vec<f64>) -> Self {
        let mut p = RealPoly { coefficients };
        p.trim();
        p
    }
    /// The zero polynomial.
    pub fn zero() -> Self {
        RealPoly::default()
    }
    /// The constant `c`.
    pub fn constant(c: f64) -> Self {
        RealPoly::new(vec![c])
    }
    /// `s² + c1 s + c0`.
    pub fn quadratic(c1: f64, c0: f64) -> Self {
        RealPoly::new(vec![c0, c1, 1.0])
    }
    fn trim(&mut self) {
        while self.coefficients.last().is_some_and(|c| *c == 0.0) {
            self.coefficients.pop();
        }
    }
    /// Ascending coefficients (empty for the zero polynomial).
    pub fn coefficients(&self) -> &[f64] {
        &self.coefficients
    }
    /// Coefficient of `s^k` (0 beyond the degree).
    pub fn coefficient(&self, k: usize) -> f64 {
        self.coefficients.get(k).copied().unwrap_or(0.0)
    }
    /// Degree; `None` for the zero polynomial.
    pub fn degree(&self) -> Option<usize> {
        self.coefficients.len().checked_sub(1)
    }
    /// Leading coefficient (0 for the zero polynomial).
    pub fn leading(&self) -> f64 {
        self.coefficients.last().copied().unwrap_or(0.0)
    }
    /// `p(s)` at a complex point (Horner).
    pub fn eval(&self, s: Complex64) -> Complex64 {
        self.coefficients
            .iter()
            .rev()
            .fold(Complex64::new(0.0, 0.0), |acc, &c| acc * s + c)
    }
    /// `p(s) q(s)`.
    pub fn mul(&self, other: &RealPoly) -> RealPoly {
        if self.coefficients.is_empty() || other.coefficients.is_empty() {
            return RealPoly::zero();
        }
        let mut c = vec![0.0; self.coefficients.len() + other.coefficients.len() - 1];
        for (i, a) in self.coefficients.iter().enumerate() {
            for (j, b) in other.coefficients.iter().enumerate() {
                c[i + j] += a * b;
            }
        }
        RealPoly::new(c)
    }
    /// `p(s) + q(s)`.
    pub fn add(&self, other: &RealPoly) -> RealPoly {
        let n = self.coefficients.len().max(other.coefficients.len());
        RealPoly::new(
            (0..n)
                .map(|k| self.coefficient(k) + other.coefficient(k))
                .collect(),
        )
    }
    /// `c p(s)`.
    pub fn scale(&self, c: f64) -> RealPoly {
        RealPoly::new(self.coefficients.iter().map(|x| x * c).collect())
    }
    /// `s p(s)`.
    pub fn shift(&self) -> RealPoly {
        if self.coefficients.is_empty() {
            return RealPoly::zero();
        }
        let mut c = Vec::with_capacity(self.coefficients.len() + 1);
        c.push(0.0);
        c.extend_from_slice(&self.coefficients);
        RealPoly::new(c)
    }
}

/// Determinant of a square matrix of polynomials (row-major `m[i][j]`) by cofactor expansion
/// along the first row; fine for the small matrices (K ≤ 6) of the estimators.
pub(crate) fn poly_det(m: &[Vec<RealPoly>]) -> RealPoly {
    let n = m.len();
    match n {
        0 => RealPoly::constant(1.0),
        1 => m[0][0].clone(),
        _ => {
            let mut det = RealPoly::zero();
            for j in 0..n {
                let minor = minor(m, 0, j);
                let term = m[0][j].mul(&poly_det(&minor));
                det = det.add(&if j % 2 == 0 { term } else { term.scale(-1.0) });
            }
            det
        }
    }
}

fn minor(m: &[Vec<RealPoly>], row: usize, col: usize) -> Vec<Vec<RealPoly>> {
    m.iter()
        .enumerate()
        .filter(|(i, _)| *i != row)
        .map(|(_, r)| {
            r.iter()
                .enumerate()
                .filter(|(j, _)| *j != col)
                .map(|(_, p)| p.clone())
                .collect()
        })
        .collect()
}

/// Adjugate `adj M` (transpose of the cofactor matrix) of a square polynomial matrix, so that
/// `adj(M) M = det(M) I`.
pub(crate) fn poly_adjugate(m: &[Vec<RealPoly>]) -> Vec<Vec<RealPoly>> {
    let n = m.len();
    if n == 1 {
        return vec![vec![RealPoly::constant(1.0)]];
    }
    let mut adj = vec![vec![RealPoly::zero(); n]; n];
    for (i, row) in m.iter().enumerate() {
        for j in 0..row.len() {
            let c = poly_det(&minor(m, i, j));
            adj[j][i] = if (i + j) % 2 == 0 { c } else { c.scale(-1.0) };
        }
    }
    adj
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn adjugate_times_matrix_is_determinant_times_identity() {
        // M(s) = [[s²+2, 1], [3s, s²−1]]; det = s⁴ + s² − 3s − 2 (by hand).
        let m = vec![
            vec![RealPoly::quadratic(0.0, 2.0), RealPoly::constant(1.0)],
            vec![
                RealPoly::new(vec![0.0, 3.0]),
                RealPoly::quadratic(0.0, -1.0),
            ],
        ];
        let det = poly_det(&m);
        assert_eq!(det.coefficients(), &[-2.0, -3.0, 1.0, 0.0, 1.0]);
        let adj = poly_adjugate(&m);
        let s = Complex64::new(0.3, 1.7);
        for i in 0..2 {
            for j in 0..2 {
                let v: Complex64 = (0..2).map(|k| adj[i][k].eval(s) * m[k][j].eval(s)).sum();
                let expected = if i == j {
                    det.eval(s)
                } else {
                    Complex64::new(0.0, 0.0)
                };
                assert_relative_eq!(v.re, expected.re, epsilon = 1e-12);
                assert_relative_eq!(v.im, expected.im, epsilon = 1e-12);
            }
        }
    }
}

//! Recursive weighted least squares with forgetting: Bierman's UDUᵀ form and, for comparison,
//! the textbook covariance form (docs/model.md §6.4).
//!
//! Both minimise `Σ_s λ^{t−s} w_s (y_s − φ_sᵀθ)²` from the prior `θ = 0`, `P = p0·I`:
//! `K = Pφ/(λ/w + φᵀPφ)`, `θ ← θ + K(y − φᵀθ)`, `P ← [P − Pφφᵀ P/(λ/w + φᵀPφ)]/λ`.
//! The UDUᵀ form propagates `P = U D Uᵀ` (`U` unit upper triangular, `D` diagonal > 0), which
//! stays symmetric positive definite in floating point by construction; the covariance form
//! does not.

use super::IdentError;
use nalgebra::DMatrix;

fn check_lambda(lambda: f64, p0: f64, n: usize) -> Result<(), IdentError> {
    if !(lambda > 0.0 && lambda <= 1.0) {
        return Err(IdentError::Field {
            field: "lambda".into(),
            value: lambda.to_string(),
            expected: "must be in (0, 1] (forgetting factor)".into(),
        });
    }
    if !(p0.is_finite() && p0 > 0.0) {
        return Err(IdentError::Field {
            field: "p0".into(),
            value: p0.to_string(),
            expected: "must be finite and positive (initial covariance scale)".into(),
        });
    }
    if n == 0 {
        return Err(IdentError::Field {
            field: "n_params".into(),
            value: "0".into(),
            expected: "must be at least 1".into(),
        });
    }
    Ok(())
}

fn check_sample(phi: &[f64], y: f64, weight: f64) -> Result<(), IdentError> {
    if let Some(index) = phi.iter().position(|v| !v.is_finite()) {
        return Err(IdentError::NotFinite {
            channel: "phi".into(),
            index,
            value: phi[index],
        });
    }
    if !y.is_finite() {
        return Err(IdentError::NotFinite {
            channel: "y".into(),
            index: 0,
            value: y,
        });
    }
    if !(weight.is_finite() && weight > 0.0) {
        return Err(IdentError::Field {
            field: "weight".into(),
            value: weight.to_string(),
            expected: "must be finite and positive".into(),
        });
    }
    Ok(())
}

/// Recursive least squares in Bierman's UDUᵀ factorised form with forgetting factor `λ`.
/// All memory is allocated in [`UduRls::new`]; [`UduRls::update`] is `O(n²)` and does not
/// allocate. A sample with NaN/∞ is rejected with an error and leaves the state unchanged.
#[derive(Debug, Clone, PartialEq)]
pub struct UduRls {
    n: usize,
    lambda: f64,
    p0: f64,
    theta: Vec<f64>,
    /// `U`, row-major `n × n`, unit upper triangular (only `i < j` entries used).
    u: Vec<f64>,
    d: Vec<f64>,
    f: Vec<f64>,
    v: Vec<f64>,
    k: Vec<f64>,
    updates: usize,
}

impl UduRls {
    /// `n` parameters, forgetting factor `λ ∈ (0, 1]`, prior covariance `p0·I`.
    ///
    /// # Errors
    /// [`IdentError::Field`] for `λ` outside `(0, 1]`, `p0 ≤ 0` or `n = 0`.
    pub fn new(n: usize, lambda: f64, p0: f64) -> Result<Self, IdentError> {
        check_lambda(lambda, p0, n)?;
        let mut u = vec![0.0; n * n];
        for i in 0..n {
            u[i * n + i] = 1.0;
        }
        Ok(UduRls {
            n,
            lambda,
            p0,
            theta: vec![0.0; n],
            u,
            d: vec![p0; n],
            f: vec![0.0; n],
            v: vec![0.0; n],
            k: vec![0.0; n],
            updates: 0,
        })
    }

    /// Back to the prior.
    pub fn reset(&mut self) {
        let n = self.n;
        self.theta.iter_mut().for_each(|v| *v = 0.0);
        self.u.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..n {
            self.u[i * n + i] = 1.0;
        }
        self.d.iter_mut().for_each(|v| *v = self.p0);
        self.updates = 0;
    }

    /// Update with regressor `φ` and measurement `y` at unit weight; returns the a-priori error
    /// `y − φᵀθ`.
    ///
    /// # Errors
    /// [`IdentError::NotFinite`] for a NaN/∞ sample (state unchanged).
    ///
    /// # Panics
    /// If `phi.len() != n`.
    #[track_caller]
    pub fn update(&mut self, phi: &[f64], y: f64) -> Result<f64, IdentError> {
        self.update_weighted(phi, y, 1.0)
    }

    /// Update with weight `w > 0` (inverse measurement variance). Bierman's algorithm with
    /// `r = λ/w`: `f = Uᵀφ`, `v = Df`, `α_j = α_{j−1} + v_j f_j`, `d_j ← d_j α_{j−1}/(α_j λ)`,
    /// and the column updates of `U`; gain `K = k/α_n`.
    ///
    /// # Errors
    /// As [`UduRls::update`], and [`IdentError::Field`] for a non-positive weight.
    ///
    /// # Panics
    /// If `phi.len() != n`.
    #[track_caller]
    #[allow(clippy::needless_range_loop)] // triangular index arithmetic, as in Bierman's text
    pub fn update_weighted(&mut self, phi: &[f64], y: f64, weight: f64) -> Result<f64, IdentError> {
        assert_eq!(phi.len(), self.n, "UduRls::update: phi length");
        check_sample(phi, y, weight)?;
        let n = self.n;
        // f = Uᵀ φ, v = D f
        for j in 0..n {
            let mut s = phi[j];
            for i in 0..j {
                s += self.u[i * n + j] * phi[i];
            }
            self.f[j] = s;
            self.v[j] = self.d[j] * s;
        }
        let r = self.lambda / weight;
        let mut alpha = r + self.v[0] * self.f[0];
        self.d[0] *= r / alpha;
        self.k[0] = self.v[0];
        for j in 1..n {
            let alpha_prev = alpha;
            alpha += self.v[j] * self.f[j];
            let p = -self.f[j] / alpha_prev;
            self.d[j] *= alpha_prev / alpha;
            let vj = self.v[j];
            for i in 0..j {
                let t = self.u[i * n + j];
                self.u[i * n + j] = t + self.k[i] * p;
                self.k[i] += t * vj;
            }
            self.k[j] = vj;
        }
        let e = y - phi.iter().zip(&self.theta).map(|(a, b)| a * b).sum::<f64>();
        for i in 0..n {
            self.theta[i] += self.k[i] / alpha * e;
            self.d[i] /= self.lambda;
        }
        self.updates += 1;
        Ok(e)
    }

    /// Current estimate `θ`.
    pub fn theta(&self) -> &[f64] {
        &self.theta
    }

    /// The diagonal factor `D` (all entries > 0 while the update is well defined).
    pub fn d_factor(&self) -> &[f64] {
        &self.d
    }

    /// Number of parameters.
    pub fn n_params(&self) -> usize {
        self.n
    }

    /// Updates so far.
    pub fn updates(&self) -> usize {
        self.updates
    }

    /// `P = U D Uᵀ` (allocates; not for the streaming loop).
    pub fn covariance(&self) -> DMatrix<f64> {
        let n = self.n;
        let u = DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                1.0
            } else if i < j {
                self.u[i * n + j]
            } else {
                0.0
            }
        });
        let d = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&self.d));
        &u * d * u.transpose()
    }
}

/// Textbook covariance-form RLS, `P ← (P − Pφ φᵀP/(λ/w + φᵀPφ))/λ`, kept for comparison with
/// [`UduRls`]. On well-conditioned regressors it gives the exponentially weighted least-squares
/// estimate (to 1e-9 of batch QR, `tests/rls.rs`). **Limit:** in floating point `P` drifts from
/// symmetry, and with forgetting on ill-conditioned regressors (condition number of the
/// covariance near 1/ε) it loses positive definiteness within a few thousand updates, after
/// which its estimates are meaningless; use [`UduRls`] there. No allocation in
/// [`CovarianceRls::update`].
#[derive(Debug, Clone, PartialEq)]
pub struct CovarianceRls {
    n: usize,
    lambda: f64,
    theta: Vec<f64>,
    p: Vec<f64>,
    pphi: Vec<f64>,
    phip: Vec<f64>,
}

impl CovarianceRls {
    /// As [`UduRls::new`].
    ///
    /// # Errors
    /// As [`UduRls::new`].
    pub fn new(n: usize, lambda: f64, p0: f64) -> Result<Self, IdentError> {
        check_lambda(lambda, p0, n)?;
        let mut p = vec![0.0; n * n];
        for i in 0..n {
            p[i * n + i] = p0;
        }
        Ok(CovarianceRls {
            n,
            lambda,
            theta: vec![0.0; n],
            p,
            pphi: vec![0.0; n],
            phip: vec![0.0; n],
        })
    }

    /// Update at unit weight; returns the a-priori error.
    ///
    /// # Errors
    /// [`IdentError::NotFinite`] for a NaN/∞ sample.
    ///
    /// # Panics
    /// If `phi.len() != n`.
    #[track_caller]
    pub fn update(&mut self, phi: &[f64], y: f64) -> Result<f64, IdentError> {
        assert_eq!(phi.len(), self.n, "CovarianceRls::update: phi length");
        check_sample(phi, y, 1.0)?;
        let n = self.n;
        for i in 0..n {
            self.pphi[i] = (0..n).map(|j| self.p[i * n + j] * phi[j]).sum();
            self.phip[i] = (0..n).map(|j| phi[j] * self.p[j * n + i]).sum();
        }
        let den = self.lambda + phi.iter().zip(&self.pphi).map(|(a, b)| a * b).sum::<f64>();
        let e = y - phi.iter().zip(&self.theta).map(|(a, b)| a * b).sum::<f64>();
        for i in 0..n {
            self.theta[i] += self.pphi[i] / den * e;
            for j in 0..n {
                self.p[i * n + j] =
                    (self.p[i * n + j] - self.pphi[i] * self.phip[j] / den) / self.lambda;
            }
        }
        Ok(e)
    }

    /// Current estimate.
    pub fn theta(&self) -> &[f64] {
        &self.theta
    }

    /// `P` as propagated (not symmetrised).
    pub fn covariance(&self) -> DMatrix<f64> {
        DMatrix::from_row_slice(self.n, self.n, &self.p)
    }
}

/// Smallest eigenvalue of the symmetric part `(P + Pᵀ)/2` — negative means `P` has lost
/// positive definiteness.
pub fn min_eigenvalue_sym(p: &DMatrix<f64>) -> f64 {
    let s = (p + p.transpose()) * 0.5;
    s.symmetric_eigenvalues().min()
}

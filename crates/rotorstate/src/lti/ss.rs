//! Continuous `ẋ = A x + B u, y = C x + D u` and discrete `x[k+1] = A x[k] + B u[k],
//! y[k] = C x[k] + D u[k]` state-space models, their frequency responses, and an
//! allocation-free runner for the discrete one.

use nalgebra::DMatrix;
use num_complex::Complex64;

use super::LtiError;

fn check(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: &DMatrix<f64>,
) -> Result<(), LtiError> {
    let n = a.nrows();
    if a.ncols() != n
        || b.nrows() != n
        || c.ncols() != n
        || d.nrows() != c.nrows()
        || d.ncols() != b.ncols()
    {
        return Err(LtiError::Dimensions {
            a_rows: a.nrows(),
            a_cols: a.ncols(),
            b_rows: b.nrows(),
            b_cols: b.ncols(),
            c_rows: c.nrows(),
            c_cols: c.ncols(),
            d_rows: d.nrows(),
            d_cols: d.ncols(),
        });
    }
    Ok(())
}

/// `C (zI − A)⁻¹ B + D` at a complex point `z` (LU solve; infinite entries at a pole).
fn response(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: &DMatrix<f64>,
    z: Complex64,
) -> DMatrix<Complex64> {
    let n = a.nrows();
    let m = DMatrix::from_fn(n, n, |i, j| {
        let diag = if i == j { z } else { Complex64::new(0.0, 0.0) };
        diag - a[(i, j)]
    });
    let bc = b.map(|v| Complex64::new(v, 0.0));
    let x = m
        .lu()
        .solve(&bc)
        .unwrap_or_else(|| DMatrix::from_element(n, b.ncols(), Complex64::new(f64::INFINITY, 0.0)));
    c.map(|v| Complex64::new(v, 0.0)) * x + d.map(|v| Complex64::new(v, 0.0))
}

/// A continuous-time state-space model; time in whatever unit the caller chose (s, or `ψ`).
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// State matrix `A` (n × n).
    pub a: DMatrix<f64>,
    /// Input matrix `B` (n × m).
    pub b: DMatrix<f64>,
    /// Output matrix `C` (p × n).
    pub c: DMatrix<f64>,
    /// Feedthrough `D` (p × m).
    pub d: DMatrix<f64>,
}

impl StateSpace {
    /// A model from its matrices, checked for consistent dimensions.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
    ) -> Result<Self, LtiError> {
        check(&a, &b, &c, &d)?;
        Ok(StateSpace { a, b, c, d })
    }
    /// Number of states.
    pub fn states(&self) -> usize {
        self.a.nrows()
    }
    /// Number of inputs.
    pub fn inputs(&self) -> usize {
        self.b.ncols()
    }
    /// Number of outputs.
    pub fn outputs(&self) -> usize {
        self.c.nrows()
    }
    /// Transfer matrix `G(s) = C (sI − A)⁻¹ B + D` at a complex `s`.
    pub fn frequency_response(&self, s: Complex64) -> DMatrix<Complex64> {
        response(&self.a, &self.b, &self.c, &self.d, s)
    }
}

/// A discrete-time state-space model at sample time `sample_time` (in the time unit of the
/// continuous model it came from).
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteStateSpace {
    /// `A` (n × n).
    pub a: DMatrix<f64>,
    /// `B` (n × m).
    pub b: DMatrix<f64>,
    /// `C` (p × n).
    pub c: DMatrix<f64>,
    /// `D` (p × m).
    pub d: DMatrix<f64>,
    /// Sample time `T`.
    pub sample_time: f64,
}

impl DiscreteStateSpace {
    /// A model from its matrices, checked for consistent dimensions and a positive sample time.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
        sample_time: f64,
    ) -> Result<Self, LtiError> {
        check(&a, &b, &c, &d)?;
        if !(sample_time > 0.0 && sample_time.is_finite()) {
            return Err(LtiError::BadSampleTime { value: sample_time });
        }
        Ok(DiscreteStateSpace {
            a,
            b,
            c,
            d,
            sample_time,
        })
    }
    /// Transfer matrix `H(z) = C (zI − A)⁻¹ B + D` at `z = e^{jωT}`, `omega` in rad per unit time.
    pub fn frequency_response(&self, omega: f64) -> DMatrix<Complex64> {
        let z = Complex64::from_polar(1.0, omega * self.sample_time);
        response(&self.a, &self.b, &self.c, &self.d, z)
    }
    /// Markov parameters `h_0 = D, h_k = C A^{k−1} B` for `k = 0..count` (impulse response).
    pub fn markov_parameters(&self, count: usize) -> Vec<DMatrix<f64>> {
        let mut out = Vec::with_capacity(count);
        if count == 0 {
            return out;
        }
        out.push(self.d.clone());
        let mut ab = self.b.clone();
        for _ in 1..count {
            out.push(&self.c * &ab);
            ab = &self.a * ab;
        }
        out
    }
    /// An allocation-free runner with zero initial state.
    pub fn runner(&self) -> StateSpaceRunner {
        StateSpaceRunner::new(self)
    }
}

/// Runs a [`DiscreteStateSpace`] sample by sample with flat row-major matrices; all memory is
/// allocated here, none in [`StateSpaceRunner::step`].
#[derive(Debug, Clone)]
pub struct StateSpaceRunner {
    n: usize,
    m: usize,
    p: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
    x: Vec<f64>,
    next: Vec<f64>,
}

fn flat(m: &DMatrix<f64>) -> Vec<f64> {
    let mut v = Vec::with_capacity(m.len());
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            v.push(m[(i, j)]);
        }
    }
    v
}

impl StateSpaceRunner {
    /// A runner for `sys` with zero initial state.
    pub fn new(sys: &DiscreteStateSpace) -> Self {
        let n = sys.a.nrows();
        StateSpaceRunner {
            n,
            m: sys.b.ncols(),
            p: sys.c.nrows(),
            a: flat(&sys.a),
            b: flat(&sys.b),
            c: flat(&sys.c),
            d: flat(&sys.d),
            x: vec![0.0; n],
            next: vec![0.0; n],
        }
    }
    /// Zero the state.
    pub fn reset(&mut self) {
        self.x.fill(0.0);
    }
    /// The state.
    pub fn state(&self) -> &[f64] {
        &self.x
    }
    /// One sample: `y = C x + D u`, then `x ← A x + B u`.
    ///
    /// # Panics
    /// If `u` or `y` has the wrong length.
    #[track_caller]
    #[inline]
    pub fn step(&mut self, u: &[f64], y: &mut [f64]) {
        assert!(
            u.len() == self.m && y.len() == self.p,
            "runner needs {} inputs and {} outputs",
            self.m,
            self.p
        );
        let (n, m) = (self.n, self.m);
        for (i, yi) in y.iter_mut().enumerate() {
            let cr = &self.c[i * n..(i + 1) * n];
            let dr = &self.d[i * m..(i + 1) * m];
            *yi = dot(cr, &self.x) + dot(dr, u);
        }
        for i in 0..n {
            let ar = &self.a[i * n..(i + 1) * n];
            let br = &self.b[i * m..(i + 1) * m];
            self.next[i] = dot(ar, &self.x) + dot(br, u);
        }
        std::mem::swap(&mut self.x, &mut self.next);
    }
}

#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    // Four independent partial sums (fixed order, so results are reproducible).
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut s = [0.0; 4];
    let (ac, bc) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ar, br) = (ac.remainder(), bc.remainder());
    for (x, y) in ac.zip(bc) {
        s[0] += x[0] * y[0];
        s[1] += x[1] * y[1];
        s[2] += x[2] * y[2];
        s[3] += x[3] * y[3];
    }
    let mut t = (s[0] + s[2]) + (s[1] + s[3]);
    for (x, y) in ar.iter().zip(br) {
        t += x * y;
    }
    t
}

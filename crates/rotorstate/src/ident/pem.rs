//! Prediction-error models — Box–Jenkins, output error, ARMAX — by Levenberg–Marquardt on
//! the one-step prediction errors (MODEL.md §6.2).
//!
//! Model `A y = (B/F) u + (C/D) e` (single input, single output). The errors
//! `ε = (D/C)(A y − (B/F) u)` are minimised in `V = (1/N)Σε²` (maximum likelihood for Gaussian
//! `e`) over all `N` samples with zero initial conditions. The gradient comes from filtered
//! signals: with `w = (B/F)u` and `v = Ay − w`,
//! `∂ε/∂a_k = (D/C) y(t−k)`, `∂ε/∂b_k = −(D/(CF)) u(t−nk−k+1)`, `∂ε/∂c_k = −(1/C) ε(t−k)`,
//! `∂ε/∂d_k = (1/C) v(t−k)`, `∂ε/∂f_k = (D/(CF)) w(t−k)`.
//! Each iteration rotates the rows `[∂ε/∂θ, −ε]` into a triangular factor (no normal
//! equations) and solves the damped step `min ‖ε + Jδ‖² + μ Σ (s_i δ_i)²`, `s_i = ‖J_i‖`;
//! after every step the roots of `C`, `D` and `F` outside the unit circle are reflected inside,
//! so the predictor and the noise model are always stable.

use super::arx::{arx, ArxOrders};
use super::lagged::{Lag, Signals};
use super::model::{aic, fit_percent, fpe, parameter_names, FitReport, PolyModel};
use super::qr::{QrAccumulator, CONDITION_LIMIT};
use super::{IdentError, IoData};
use crate::lti::{filter, poly_mul, reflect_unstable_roots};
use nalgebra::{DMatrix, DVector};

/// Orders of `A y = q^{−nk}(B/F) u + (C/D) e`; `na = 0` gives Box–Jenkins (and output error with
/// `nc = nd = 0`), `nd = nf = 0` gives ARMAX.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PemOrders {
    /// Order of `A`.
    pub na: usize,
    /// Number of `B` coefficients.
    pub nb: usize,
    /// Order of `C`.
    pub nc: usize,
    /// Order of `D`.
    pub nd: usize,
    /// Order of `F`.
    pub nf: usize,
    /// Input delay in samples.
    pub nk: usize,
}

impl PemOrders {
    /// Box–Jenkins `y = (B/F)u + (C/D)e` (the paper: nb 2, nc 2, nd 4, nf 4).
    pub fn bj(nb: usize, nc: usize, nd: usize, nf: usize, nk: usize) -> Self {
        PemOrders {
            na: 0,
            nb,
            nc,
            nd,
            nf,
            nk,
        }
    }
    /// Output error `y = (B/F)u + e`.
    pub fn oe(nb: usize, nf: usize, nk: usize) -> Self {
        Self::bj(nb, 0, 0, nf, nk)
    }
    /// ARMAX `A y = B u + C e`.
    pub fn armax(na: usize, nb: usize, nc: usize, nk: usize) -> Self {
        PemOrders {
            na,
            nb,
            nc,
            nd: 0,
            nf: 0,
            nk,
        }
    }
    /// Number of parameters.
    pub fn n_params(&self) -> usize {
        self.na + self.nb + self.nc + self.nd + self.nf
    }
}

/// Options of the Levenberg–Marquardt search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PemOptions {
    /// Iteration limit.
    pub max_iterations: usize,
    /// Stop when the relative loss decrease of an accepted step is below this.
    pub tolerance: f64,
    /// Initial damping `μ` (relative to the column-norm scaling).
    pub initial_damping: f64,
}

impl Default for PemOptions {
    fn default() -> Self {
        PemOptions {
            max_iterations: 100,
            tolerance: 1e-10,
            initial_damping: 1e-3,
        }
    }
}

/// Why the search stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Convergence {
    /// Relative loss decrease below the tolerance.
    LossChange,
    /// Relative step length below the tolerance.
    StepSize,
    /// No damped step decreased the loss (a local minimum to working precision).
    NoDecrease,
    /// Iteration limit reached.
    MaxIterations,
}

/// A prediction-error estimate with its search report.
#[derive(Debug, Clone, PartialEq)]
pub struct PemFit {
    /// The model.
    pub model: PolyModel,
    /// Loss, FPE, AIC, covariance `V (JᵀJ)⁻¹` at the optimum, fits over all samples.
    pub report: FitReport,
    /// Iterations (Jacobian evaluations) used.
    pub iterations: usize,
    /// Why it stopped.
    pub convergence: Convergence,
    /// Loss of the initial (ARX / instrumental-variable) estimate.
    pub initial_loss: f64,
    /// Roots of `C`, `D`, `F` reflected into the unit circle over the search.
    pub reflected_roots: usize,
}

struct Problem<'a> {
    o: PemOrders,
    y: &'a [f64],
    u: &'a [f64],
}

struct Polys {
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
    f: Vec<f64>,
}

impl Problem<'_> {
    fn unpack(&self, th: &[f64]) -> Polys {
        let o = self.o;
        let mut k = 0;
        let mut take = |n: usize, monic: bool| {
            let mut p = if monic { vec![1.0] } else { vec![0.0; o.nk] };
            p.extend_from_slice(&th[k..k + n]);
            k += n;
            if p.is_empty() {
                p.push(0.0);
            }
            p
        };
        let a = take(o.na, true);
        let b = take(o.nb, false);
        let c = take(o.nc, true);
        let d = take(o.nd, true);
        let f = take(o.nf, true);
        Polys { a, b, c, d, f }
    }

    fn pack(&self, p: &Polys) -> Vec<f64> {
        let mut v = p.a[1..].to_vec();
        v.extend_from_slice(&p.b[self.o.nk..]);
        v.extend_from_slice(&p.c[1..]);
        v.extend_from_slice(&p.d[1..]);
        v.extend_from_slice(&p.f[1..]);
        v
    }

    /// Reflect unstable roots of C, D, F; returns how many. The roots are only computed for a
    /// polynomial that the Schur–Cohn test does not clear as comfortably stable.
    fn stabilise(&self, th: &mut Vec<f64>) -> Result<usize, IdentError> {
        let mut p = self.unpack(th);
        let mut count = 0;
        for poly in [&mut p.c, &mut p.d, &mut p.f] {
            if poly.len() > 1 && !clearly_stable(poly) {
                let (q, n) = reflect_unstable_roots(poly)?;
                *poly = q;
                count += n;
            }
        }
        if count > 0 {
            *th = self.pack(&p);
        }
        Ok(count)
    }
}

/// True when every root of the monic `p` (in `q⁻¹`) is inside the unit circle with margin, by
/// the Schur–Cohn (step-down) recursion: all reflection coefficients `|k_m| < 1 − 1e-6`.
/// False means "find the roots" (unstable, marginal, high degree, or not finite).
fn clearly_stable(p: &[f64]) -> bool {
    const MARGIN: f64 = 1e-6;
    let deg = p.len() - 1;
    if deg > 16 {
        return false;
    }
    let mut a = [0.0f64; 17];
    for (x, &v) in a.iter_mut().zip(p) {
        *x = v / p[0];
    }
    for m in (1..=deg).rev() {
        let k = a[m];
        if !(k.abs() < 1.0 - MARGIN) {
            return false;
        }
        let s = 1.0 - k * k;
        let prev = a;
        for i in 1..m {
            a[i] = (prev[i] - k * prev[m - i]) / s;
        }
    }
    true
}

/// Indices of the signals of [`Work`] in its signal table.
const S_YF: usize = 0;
const S_UF: usize = 1;
const S_EC: usize = 2;
const S_VC: usize = 3;
const S_WF: usize = 4;
const S_E: usize = 5;

/// `Σ_{k=1}^{len c} c_k h(τ−k)` with `c = [c_1, …]`; the `c_1` term is added last, so the
/// recursion's dependence on the newest output is one multiply-add deep.
#[inline(always)]
fn past(h: &[f64], tau: usize, c: &[f64]) -> f64 {
    let w = &h[tau - c.len()..tau];
    w.iter()
        .zip(c.iter().rev())
        .fold(0.0, |s, (x, a)| s + x * a)
}

/// `Σ_{k=0}^{len c − 1} c_k h(τ−k)`.
#[inline(always)]
fn current(h: &[f64], tau: usize, c: &[f64]) -> f64 {
    let w = &h[tau + 1 - c.len()..=tau];
    w.iter()
        .zip(c.iter().rev())
        .fold(0.0, |s, (x, a)| s + x * a)
}

/// The signals of one parameter vector, in buffers reused over the search. Every buffer holds
/// `pad` zeros (the record starts from rest) and then the `N` samples.
struct Work {
    pad: usize,
    n: usize,
    yp: Vec<f64>,
    up: Vec<f64>,
    /// `w = (B/F) u`.
    w: Vec<f64>,
    /// `v/C` with `v = A y − w`.
    vc: Vec<f64>,
    /// `ε = D · (v/C)`.
    e: Vec<f64>,
    /// `ε/C`.
    ec: Vec<f64>,
    /// `u/(CF)`, `w/(CF)`, `y/C` and after `D`: `uf`, `wf`, `yf`.
    ucf: Vec<f64>,
    wcf: Vec<f64>,
    ycf: Vec<f64>,
    uf: Vec<f64>,
    wf: Vec<f64>,
    yf: Vec<f64>,
}

impl Work {
    fn new(o: PemOrders, y: &[f64], u: &[f64]) -> Self {
        let pad = [o.na, o.nc + o.nf, o.nd, o.nk + o.nb]
            .into_iter()
            .max()
            .unwrap_or(0)
            + 1;
        let n = y.len();
        let padded = |x: &[f64]| {
            let mut v = vec![0.0; pad + n];
            v[pad..].copy_from_slice(x);
            v
        };
        let zeros = |on: bool| vec![0.0; if on { pad + n } else { 0 }];
        Work {
            pad,
            n,
            yp: padded(y),
            up: padded(u),
            w: zeros(true),
            vc: zeros(true),
            e: zeros(true),
            ec: zeros(o.nc > 0),
            ucf: zeros(true),
            wcf: zeros(o.nf > 0),
            ycf: zeros(o.na > 0),
            uf: zeros(true),
            wf: zeros(o.nf > 0),
            yf: zeros(o.na > 0),
        }
    }

    /// `ε` for the polynomials `p` into `self.e` (and, with `grad`, the filtered signals of the
    /// gradient); returns the loss `(1/N) Σ ε²`. One pass over the record runs all the
    /// recursions side by side.
    fn run(&mut self, p: &Polys, grad: bool) -> f64 {
        let (pad, n) = (self.pad, self.n);
        let (a1, c1, f1) = (&p.a[1..], &p.c[1..], &p.f[1..]);
        let cf = poly_mul(&p.c, &p.f);
        let cf1 = &cf[1..];
        let (b, d) = (&p.b[..], &p.d[..]);
        let (yp, up) = (&self.yp[..], &self.up[..]);
        let (w, vc, e) = (&mut self.w, &mut self.vc, &mut self.e);
        let mut sum = 0.0;
        if !grad {
            for tau in pad..pad + n {
                let wt = current(up, tau, b) - past(w, tau, f1);
                w[tau] = wt;
                let vt = yp[tau] + past(yp, tau, a1) - wt;
                let vct = vt - past(vc, tau, c1);
                vc[tau] = vct;
                let et = current(vc, tau, d);
                e[tau] = et;
                sum += et * et;
            }
            return sum / n as f64;
        }
        let (ec, ucf, wcf, ycf) = (&mut self.ec, &mut self.ucf, &mut self.wcf, &mut self.ycf);
        let (has_c, has_f, has_a) = (!c1.is_empty(), !f1.is_empty(), !a1.is_empty());
        for tau in pad..pad + n {
            let wt = current(up, tau, b) - past(w, tau, f1);
            w[tau] = wt;
            let vt = yp[tau] + past(yp, tau, a1) - wt;
            let vct = vt - past(vc, tau, c1);
            vc[tau] = vct;
            let et = current(vc, tau, d);
            e[tau] = et;
            sum += et * et;
            ucf[tau] = up[tau] - past(ucf, tau, cf1);
            if has_c {
                ec[tau] = et - past(ec, tau, c1);
            }
            if has_f {
                wcf[tau] = wt - past(wcf, tau, cf1);
            }
            if has_a {
                ycf[tau] = yp[tau] - past(ycf, tau, c1);
            }
        }
        // the FIR D, vectorised over the record
        let fir = |out: &mut [f64], x: &[f64]| {
            out[pad..].copy_from_slice(&x[pad..]);
            for (k, &dk) in d.iter().enumerate().skip(1) {
                for (o, xi) in out[pad..].iter_mut().zip(&x[pad - k..pad + n - k]) {
                    *o += dk * xi;
                }
            }
        };
        fir(&mut self.uf, &self.ucf);
        if has_f {
            fir(&mut self.wf, &self.wcf);
        }
        if has_a {
            fir(&mut self.yf, &self.ycf);
        }
        sum / n as f64
    }

    /// Triangular factor of `[J, −ε]` (rows `t = 0 … N−1`) from the signals of the last
    /// [`Work::run`] with `grad`:
    /// `∂ε/∂a_k = yf(t−k)`, `∂ε/∂b_k = −uf(t−nk−k)`, `∂ε/∂c_k = −ec(t−k)`,
    /// `∂ε/∂d_k = vc(t−k)`, `∂ε/∂f_k = wf(t−k)`.
    fn factor(&self, o: PemOrders) -> QrAccumulator {
        let mut cols = Vec::with_capacity(o.n_params() + 1);
        cols.extend((1..=o.na).map(|k| Lag::pos(S_YF, k)));
        cols.extend((0..o.nb).map(|k| Lag::neg(S_UF, o.nk + k)));
        cols.extend((1..=o.nc).map(|k| Lag::neg(S_EC, k)));
        cols.extend((1..=o.nd).map(|k| Lag::pos(S_VC, k)));
        cols.extend((1..=o.nf).map(|k| Lag::pos(S_WF, k)));
        cols.push(Lag::neg(S_E, 0));
        let sig: [&[f64]; 6] = [&self.yf, &self.uf, &self.ec, &self.vc, &self.wf, &self.e];
        Signals {
            x: &sig,
            pad: self.pad,
            t0: 0,
            n: self.n,
        }
        .factor(&cols)
    }

    /// `ε` of the last [`Work::run`].
    fn errors(&self) -> &[f64] {
        &self.e[self.pad..]
    }
}

/// `M θ = r` from `[M r] = Σ ζ [φᵀ y]` (instrumental variables), solved by LU.
fn iv_solve(mr: &[f64], d: usize) -> Option<Vec<f64>> {
    let m = DMatrix::from_fn(d, d, |i, j| mr[i * (d + 1) + j]);
    let r = DVector::from_fn(d, |i, _| mr[i * (d + 1) + d]);
    m.lu().solve(&r).map(|v| v.iter().copied().collect())
}

/// Hannan–Rissanen: regress `v` on `[−v(t−1..nd), ê(t−1..nc)]` with `ê` the residuals of a
/// long AR fit; returns `(c, d)` monic.
fn arma_init(v: &[f64], nc: usize, nd: usize) -> Result<(Vec<f64>, Vec<f64>), IdentError> {
    if nc == 0 && nd == 0 {
        return Ok((vec![1.0], vec![1.0]));
    }
    let n = v.len();
    let long = (nc + nd + 10).min(n / 10).max(1);
    const V: usize = 0;
    const E: usize = 1;
    let mut cols: Vec<Lag> = (1..=long).map(|k| Lag::neg(V, k)).collect();
    cols.push(Lag::pos(V, 0));
    let ar = Signals {
        x: &[v],
        pad: 0,
        t0: long,
        n,
    }
    .factor(&cols)
    .solve(1e14)?;
    let mut ar_poly = vec![1.0];
    ar_poly.extend_from_slice(&ar.theta);
    let e = filter(&ar_poly, &[1.0], v)?;
    let mut cols: Vec<Lag> = (1..=nd).map(|k| Lag::neg(V, k)).collect();
    cols.extend((1..=nc).map(|k| Lag::pos(E, k)));
    cols.push(Lag::pos(V, 0));
    let s = Signals {
        x: &[v, &e],
        pad: 0,
        t0: long.max(nc).max(nd),
        n,
    }
    .factor(&cols)
    .solve(1e14)?;
    let mut dp = vec![1.0];
    dp.extend_from_slice(&s.theta[..nd]);
    let mut cp = vec![1.0];
    cp.extend_from_slice(&s.theta[nd..]);
    Ok((cp, dp))
}

fn initial_estimate(pr: &Problem<'_>, data: &IoData) -> Result<Vec<f64>, IdentError> {
    let o = pr.o;
    let (y, u, n) = (pr.y, pr.u, pr.y.len());
    const Y: usize = 0;
    const U: usize = 1;
    const X: usize = 2;
    if o.na > 0 {
        // ARMAX: Hannan–Rissanen with a long ARX for the innovations
        const E: usize = 2;
        let long = ArxOrders::siso(o.na + o.nc + 8, o.nb + o.nc + 8, o.nk);
        let hi = arx(data, &long)?;
        let e = hi.model.residuals(y, &[u])?;
        let mut cols: Vec<Lag> = (1..=o.na).map(|k| Lag::neg(Y, k)).collect();
        cols.extend((0..o.nb).map(|k| Lag::pos(U, o.nk + k)));
        cols.extend((1..=o.nc).map(|k| Lag::pos(E, k)));
        cols.push(Lag::pos(Y, 0));
        let start = long.max_lag().max(o.nc);
        return Ok(Signals {
            x: &[y, u, &e],
            pad: 0,
            t0: start,
            n,
        }
        .factor(&cols)
        .solve(CONDITION_LIMIT)?
        .theta);
    }
    // B/F by ARX(nf, nb, nk) — the least squares of `arx`, rows t = max_lag … N−1 — then two
    // passes of instrumental variables with instruments from the noise-free simulation of the
    // current model (consistent under coloured noise).
    let ao = ArxOrders::siso(o.nf, o.nb, o.nk);
    ao.check(1, Some(n))?;
    let start = ao.max_lag();
    let b_cols = (0..o.nb).map(|k| Lag::pos(U, o.nk + k));
    let mut phi: Vec<Lag> = (1..=o.nf).map(|k| Lag::neg(Y, k)).collect();
    phi.extend(b_cols.clone());
    phi.push(Lag::pos(Y, 0));
    let a0 = Signals {
        x: &[y, u],
        pad: 0,
        t0: start,
        n,
    }
    .factor(&phi)
    .solve(CONDITION_LIMIT)?
    .theta;
    let mut f: Vec<f64> = std::iter::once(1.0)
        .chain(a0[..o.nf].iter().copied())
        .collect();
    let mut b = a0[o.nf..].to_vec();
    if o.nf > 0 {
        let dd = o.nf + o.nb;
        let mut zeta: Vec<Lag> = (1..=o.nf).map(|k| Lag::neg(X, k)).collect();
        zeta.extend(b_cols);
        let mut mr = vec![0.0; dd * (dd + 1)];
        for _ in 0..2 {
            let fs = reflect_unstable_roots(&f)?.0;
            let mut bfull = vec![0.0; o.nk];
            bfull.extend_from_slice(&b);
            let x = filter(&bfull, &fs, u)?;
            Signals {
                x: &[y, u, &x],
                pad: 0,
                t0: start,
                n,
            }
            .products(&zeta, &phi, false, &mut mr);
            match iv_solve(&mr, dd) {
                Some(th) => {
                    f = std::iter::once(1.0)
                        .chain(th[..o.nf].iter().copied())
                        .collect();
                    b = th[o.nf..].to_vec();
                }
                None => break,
            }
        }
        f = reflect_unstable_roots(&f)?.0;
    }
    let mut bfull = vec![0.0; o.nk];
    bfull.extend_from_slice(&b);
    let w = filter(&bfull, &f, u)?;
    let v: Vec<f64> = y.iter().zip(&w).map(|(a, b)| a - b).collect();
    let (c, d) = arma_init(&v, o.nc, o.nd)?;
    let p = Polys {
        a: vec![1.0],
        b: bfull,
        c,
        d,
        f,
    };
    Ok(pr.pack(&p))
}

/// Estimate a prediction-error model (BJ, OE or ARMAX) by Levenberg–Marquardt, initialised from
/// ARX and instrumental variables (BJ/OE) or Hannan–Rissanen (ARMAX).
///
/// # Errors
/// [`IdentError::Channels`] unless SISO, [`IdentError::Field`] for absurd orders or a structure
/// with both `A` and `D`/`F` (use `na = 0` or `nd = nf = 0`), [`IdentError::TooFewSamples`],
/// [`IdentError::ConstantInput`], [`IdentError::NotPersistentlyExciting`].
pub fn pem(data: &IoData, orders: PemOrders, options: PemOptions) -> Result<PemFit, IdentError> {
    data.require_single_output()?;
    if data.n_inputs() != 1 {
        return Err(IdentError::Channels {
            what: "inputs".into(),
            got: data.n_inputs(),
            expected: "1 (SISO prediction-error models)".into(),
        });
    }
    let o = orders;
    for (name, v) in [
        ("na", o.na),
        ("nb", o.nb),
        ("nc", o.nc),
        ("nd", o.nd),
        ("nf", o.nf),
        ("nk", o.nk),
    ] {
        if v > 100 {
            return Err(IdentError::Field {
                field: name.into(),
                value: v.to_string(),
                expected: "is absurd: prediction-error orders and delays must be at most 100"
                    .into(),
            });
        }
    }
    if o.nb == 0 {
        return Err(IdentError::Field {
            field: "nb".into(),
            value: "0".into(),
            expected: "must be at least 1".into(),
        });
    }
    if o.na > 0 && (o.nd > 0 || o.nf > 0) {
        return Err(IdentError::Field {
            field: "na".into(),
            value: o.na.to_string(),
            expected: format!("must be 0 when nd = {} or nf = {} are used (Box–Jenkins/OE have na = 0; ARMAX has nd = nf = 0)", o.nd, o.nf),
        });
    }
    let n = data.len();
    let dpar = o.n_params();
    let lag = [o.na, o.nc, o.nd, o.nf, o.nk + o.nb - 1]
        .into_iter()
        .max()
        .unwrap_or(0);
    if n <= dpar + lag + 10 {
        return Err(IdentError::TooFewSamples {
            rows: n.saturating_sub(lag),
            params: dpar,
        });
    }
    data.require_nonconstant_inputs()?;
    let pr = Problem {
        o,
        y: data.y(0),
        u: data.u(0),
    };
    let mut theta = initial_estimate(&pr, data)?;
    let mut reflected = pr.stabilise(&mut theta)?;
    // `work` holds the signals at θ; trial steps run in `spare`, swapped in when accepted.
    // The first trial of an iteration computes the gradient signals too (usually accepted,
    // so the next iteration needs no extra pass); later, more damped trials only the loss.
    let mut work = Work::new(o, pr.y, pr.u);
    let mut spare = Work::new(o, pr.y, pr.u);
    let mut v = work.run(&pr.unpack(&theta), true);
    let mut fresh = true;
    let initial_loss = v;
    let mut mu = options.initial_damping;
    let mut convergence = Convergence::MaxIterations;
    let mut iterations = 0;
    while iterations < options.max_iterations {
        iterations += 1;
        if !fresh {
            work.run(&pr.unpack(&theta), true);
        }
        let acc = work.factor(o);
        let scale: Vec<f64> = (0..dpar)
            .map(|j| {
                let s: f64 = (0..=j).map(|i| acc.r(i, j).powi(2)).sum::<f64>().sqrt();
                if s > 0.0 {
                    s
                } else {
                    1.0
                }
            })
            .collect();
        let mut accepted = false;
        let mut first = true;
        while mu <= 1e12 {
            let Some(delta) = acc.solve_damped(mu, &scale) else {
                mu *= 10.0;
                continue;
            };
            let mut trial: Vec<f64> = theta.iter().zip(&delta).map(|(a, b)| a + b).collect();
            let nref = pr.stabilise(&mut trial)?;
            let vt = spare.run(&pr.unpack(&trial), first);
            if vt.is_finite() && vt < v {
                std::mem::swap(&mut work, &mut spare);
                fresh = first;
                let step = delta.iter().map(|x| x * x).sum::<f64>().sqrt();
                let size = theta.iter().map(|x| x * x).sum::<f64>().sqrt();
                let rel = (v - vt) / v;
                theta = trial;
                v = vt;
                reflected += nref;
                mu = (mu / 10.0).max(1e-15);
                accepted = true;
                if rel < options.tolerance {
                    convergence = Convergence::LossChange;
                } else if step < options.tolerance.sqrt() * (size + options.tolerance.sqrt()) * 1e-3
                {
                    convergence = Convergence::StepSize;
                }
                break;
            }
            first = false;
            mu *= 10.0;
        }
        if !accepted {
            convergence = Convergence::NoDecrease;
            break;
        }
        if convergence != Convergence::MaxIterations {
            break;
        }
    }
    if !fresh {
        work.run(&pr.unpack(&theta), true);
    }
    let sol = work.factor(o).solve(CONDITION_LIMIT)?;
    let p = pr.unpack(&theta);
    let model = PolyModel {
        a: p.a,
        b: vec![p.b[o.nk..].to_vec()],
        nk: vec![o.nk],
        c: p.c,
        d: p.d,
        f: vec![p.f],
        ts: data.ts(),
    };
    let y = data.y(0);
    let yhat: Vec<f64> = y.iter().zip(work.errors()).map(|(a, b)| a - b).collect();
    let ys = model.simulate(&[data.u(0)])?;
    let report = FitReport {
        loss: v,
        fpe: fpe(v, dpar, n),
        aic: aic(v, dpar, n),
        n_samples: n,
        n_params: dpar,
        covariance: sol.inv_gram * v,
        parameter_names: parameter_names(o.na, &[o.nb], o.nc, o.nd, &[o.nf]),
        fit_one_step_percent: fit_percent(y, &yhat, 0),
        fit_simulation_percent: Some(fit_percent(y, &ys, 0)),
        condition_number: sol.condition,
    };
    Ok(PemFit {
        model,
        report,
        iterations,
        convergence,
        initial_loss,
        reflected_roots: reflected,
    })
}

/// Box–Jenkins `y = (B/F)u + (C/D)e` ([`pem`] with `na = 0`).
///
/// # Errors
/// As [`pem`].
pub fn bj(
    data: &IoData,
    nb: usize,
    nc: usize,
    nd: usize,
    nf: usize,
    nk: usize,
) -> Result<PemFit, IdentError> {
    pem(
        data,
        PemOrders::bj(nb, nc, nd, nf, nk),
        PemOptions::default(),
    )
}

/// Output error `y = (B/F)u + e`.
///
/// # Errors
/// As [`pem`].
pub fn oe(data: &IoData, nb: usize, nf: usize, nk: usize) -> Result<PemFit, IdentError> {
    pem(data, PemOrders::oe(nb, nf, nk), PemOptions::default())
}

/// ARMAX `A y = B u + C e`.
///
/// # Errors
/// As [`pem`].
pub fn armax(
    data: &IoData,
    na: usize,
    nb: usize,
    nc: usize,
    nk: usize,
) -> Result<PemFit, IdentError> {
    pem(
        data,
        PemOrders::armax(na, nb, nc, nk),
        PemOptions::default(),
    )
}

//! Prediction-error models — Box–Jenkins, output error, ARMAX — by Levenberg–Marquardt on
//! the one-step prediction errors (docs/model.md §6.2).
//!
//! Model `A y = (B/F) u + (C/D) e` (single input, single output). The errors
//! `ε = (D/C)(A y − (B/F) u)` are minimised in `V = (1/N)Σε²` (maximum likelihood for Gaussian
//! `e`) over all `N` samples with zero initial conditions. The gradient comes from filtered
//! signals: with `w = (B/F)u` and `v = Ay − w`,
//! `∂ε/∂a_k = (D/C) y(t−k)`, `∂ε/∂b_k = −(D/(CF)) u(t−nk−k+1)`, `∂ε/∂c_k = −(1/C) ε(t−k)`,
//! `∂ε/∂d_k = (1/C) v(t−k)`, `∂ε/∂f_k = (D/(CF)) w(t−k)`.
//! Each iteration forms the triangular factor `R` of the rows `[∂ε/∂θ, −ε]` and solves the
//! damped step `min ‖ε + Jδ‖² + μ Σ (s_i δ_i)²`, `s_i = ‖J_i‖`, from it; after every step the
//! roots of `C`, `D` and `F` outside the unit circle are reflected inside, so the predictor and
//! the noise model are always stable.
//!
//! How it is computed: one pass over the record per parameter vector runs all the filters side
//! by side on a short window and accumulates the products of the gradient columns while the
//! window is in cache (the columns are lagged copies of five signals, so each product of two
//! signals at one lag difference serves every pair of columns with that difference). `R` is
//! the Cholesky factor of that Gram matrix when the column-scaled Jacobian is well conditioned
//! (bound `1e4`, so a solve keeps about eight digits); otherwise the pass is repeated rotating the
//! rows in by Householder reflections, as the streaming least squares do, and the rest of the
//! search asks its passes for rotated rows directly. The initial least squares (ARX,
//! instrumental variables, Hannan–Rissanen) use the same products of lagged signals.

use super::arx::{arx, ArxOrders};
use super::lagged::{Lag, Signals, GRAM_CONDITION_GUARD};
use super::model::{aic, fit_percent, fpe, parameter_names, FitReport, PolyModel};
use super::qr::{add_products, reduce, QrAccumulator, CONDITION_LIMIT, LANES};
use super::{IdentError, IoData};
use crate::lti::{filter, poly_mul, reflect_unstable_roots};
use crate::numerics::simd::avx_dispatch;
use nalgebra::{DMatrix, DVector};
use std::collections::HashMap;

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
    /// Prediction errors left out of the criterion at the start of the record, samples. The
    /// predictor starts from zero initial conditions; on a record cut from the middle of a
    /// response its first errors are start-up transients, not prediction errors, and a search
    /// that must fit them lands away from the optimum. `V`, FPE and AIC then use
    /// `N − transient_samples` samples. Default 0 (every sample, as in the module docs). With a
    /// non-zero value the search rotates the rows in directly (no Gram shortcut).
    pub transient_samples: usize,
}

impl Default for PemOptions {
    fn default() -> Self {
        PemOptions {
            max_iterations: 100,
            tolerance: 1e-10,
            initial_damping: 1e-3,
            transient_samples: 0,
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

// Window buffers of [`Stream`], in this order: the data `y`, `u`; `w = (B/F) u`;
// `vc = v/C` with `v = A y − w`; `ε = D · vc`; `ec = ε/C`; `u/(CF)`, `w/(CF)`, `y/C`; and the
// last three after the FIR `D`: `uf`, `wf`, `yf`. The Jacobian columns read these:
const B_VC: usize = 3;
const B_E: usize = 4;
const B_EC: usize = 5;
const B_UF: usize = 9;
const B_WF: usize = 10;
const B_YF: usize = 11;
const N_BUF: usize = 12;

/// Samples per chunk of a [`Stream`] pass: a multiple of [`LANES`], small enough that the
/// windows of every signal stay in L1.
const CHUNK: usize = 256;

/// Rows per Householder block in an [`Output::Rows`] pass.
const ROWS_BLOCK: usize = 128;

/// `Σ_{k=1}^{len c} c_k h(τ−k)` with `c = [c_1, …]`; the `c_1` term is added last, so the
/// recursion's dependence on the newest output is one multiply-add deep.
#[inline(always)]
fn past(h: &[f64], tau: usize, c: &[f64]) -> f64 {
    window_dot(&h[..tau], c)
}

/// `Σ_{k=0}^{len c − 1} c_k h(τ−k)`.
#[inline(always)]
fn current(h: &[f64], tau: usize, c: &[f64]) -> f64 {
    window_dot(&h[..=tau], c)
}

/// `Σ_k c_k h(end−1−k)` over the last `len c` entries of `h`, oldest first. The short orders
/// are unrolled (the length is the same on every sample, so the branch is free).
#[inline(always)]
fn window_dot(h: &[f64], c: &[f64]) -> f64 {
    #[inline(always)]
    fn fixed<const K: usize>(h: &[f64], c: &[f64]) -> f64 {
        let w: &[f64; K] = h[h.len() - K..].try_into().expect("window");
        let c: &[f64; K] = c[..K].try_into().expect("coefficients");
        let mut s = 0.0;
        for i in 0..K {
            s += w[i] * c[K - 1 - i];
        }
        s
    }
    match c.len() {
        0 => 0.0,
        1 => fixed::<1>(h, c),
        2 => fixed::<2>(h, c),
        3 => fixed::<3>(h, c),
        4 => fixed::<4>(h, c),
        5 => fixed::<5>(h, c),
        6 => fixed::<6>(h, c),
        7 => fixed::<7>(h, c),
        8 => fixed::<8>(h, c),
        n => {
            // four partial sums: no single serial chain of additions
            let mut s = [0.0; 4];
            for (i, (x, a)) in h[h.len() - n..].iter().zip(c.iter().rev()).enumerate() {
                s[i % 4] += x * a;
            }
            (s[0] + s[1]) + (s[2] + s[3])
        }
    }
}

/// What a [`Stream::pass`] produces besides the loss.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Output {
    /// The loss only.
    Loss,
    /// The Gram matrix of `[J, −ε]`.
    Gram,
    /// The rows `[J, −ε]` rotated into a triangular factor (Householder).
    Rows,
}

/// One long product `F = Σ_{s=0}^{N−1} a(s) b(s−δ)` of two filtered signals (`δ ≥ 0`, zero
/// before `s = 0`), shared by every pair of Jacobian columns on those signals whose lags
/// differ by `δ`.
struct GramKey {
    a: usize,
    b: usize,
    delta: usize,
}

/// Entry `(i, j)` of the Gram matrix: `± (F_key − Σ_{s=N−lag}^{N−1} a(s) b(s−δ))`, where `lag`
/// is the smaller of the two columns' lags (the rows end at `t = N−1`).
struct GramPair {
    i: usize,
    j: usize,
    key: usize,
    lag: usize,
    neg: bool,
}

/// The prediction errors and their analytic gradient, computed in one pass over the record per
/// parameter vector: all the recursions run side by side on a window of [`CHUNK`] samples (plus
/// the `pad` samples of history the lags reach), and the products of the gradient columns are
/// accumulated while the window is in cache. Nothing of length `N` is stored.
///
/// The Jacobian columns (rows `t = 0 … N−1`, all filters from rest):
/// `∂ε/∂a_k = yf(t−k)`, `∂ε/∂b_k = −uf(t−nk−k)`, `∂ε/∂c_k = −ec(t−k)`,
/// `∂ε/∂d_k = vc(t−k)`, `∂ε/∂f_k = wf(t−k)`, and the right-hand side `−ε(t)`.
struct Stream<'a> {
    y: &'a [f64],
    u: &'a [f64],
    /// First row `t` in the criterion (`PemOptions::transient_samples`).
    skip: usize,
    pad: usize,
    buf: Vec<f64>,
    cols: Vec<Lag>,
    keys: Vec<GramKey>,
    pairs: Vec<GramPair>,
    acc: Vec<[f64; LANES]>,
    rem: Vec<f64>,
}

impl<'a> Stream<'a> {
    fn new(o: PemOrders, y: &'a [f64], u: &'a [f64], skip: usize) -> Self {
        let pad = [o.na, o.nc + o.nf, o.nd, o.nk + o.nb]
            .into_iter()
            .max()
            .unwrap_or(0)
            + 1;
        let mut cols = Vec::with_capacity(o.n_params() + 1);
        cols.extend((1..=o.na).map(|k| Lag::pos(B_YF, k)));
        cols.extend((0..o.nb).map(|k| Lag::neg(B_UF, o.nk + k)));
        cols.extend((1..=o.nc).map(|k| Lag::neg(B_EC, k)));
        cols.extend((1..=o.nd).map(|k| Lag::pos(B_VC, k)));
        cols.extend((1..=o.nf).map(|k| Lag::pos(B_WF, k)));
        cols.push(Lag::neg(B_E, 0));
        let mut keys: Vec<GramKey> = Vec::new();
        let mut index: HashMap<(usize, usize, usize), usize> = HashMap::new();
        let mut pairs = Vec::new();
        for (i, &ci) in cols.iter().enumerate() {
            for (j, &cj) in cols.iter().enumerate().skip(i) {
                // the column with the smaller lag leads
                let (p, q) = if ci.lag <= cj.lag { (ci, cj) } else { (cj, ci) };
                let delta = q.lag - p.lag;
                let (a, b) = if delta == 0 && q.sig < p.sig {
                    (q.sig, p.sig)
                } else {
                    (p.sig, q.sig)
                };
                let key = *index.entry((a, b, delta)).or_insert_with(|| {
                    keys.push(GramKey { a, b, delta });
                    keys.len() - 1
                });
                pairs.push(GramPair {
                    i,
                    j,
                    key,
                    lag: p.lag,
                    neg: ci.neg != cj.neg,
                });
            }
        }
        let nk = keys.len();
        Stream {
            y,
            u,
            skip,
            pad,
            buf: vec![0.0; N_BUF * (pad + CHUNK)],
            cols,
            keys,
            pairs,
            acc: vec![[0.0; LANES]; nk],
            rem: vec![0.0; nk],
        }
    }

    /// Number of columns of `[J, −ε]`.
    fn width(&self) -> usize {
        self.cols.len()
    }

    /// One pass at the polynomials `p`: returns the loss `(1/N) Σ ε²`, and with
    /// [`Output::Gram`] fills `gram` (row-major `width²`), with [`Output::Rows`] returns the
    /// Householder factor. A non-empty `errors` (length `N`) receives `ε`.
    fn pass(
        &mut self,
        p: &Polys,
        out: Output,
        gram: &mut [f64],
        errors: &mut [f64],
    ) -> (f64, Option<QrAccumulator>) {
        let (pad, n) = (self.pad, self.y.len());
        let (a1, c1, f1) = (&p.a[1..], &p.c[1..], &p.f[1..]);
        let cf = poly_mul(&p.c, &p.f);
        let cf1 = &cf[1..];
        let (b, d) = (&p.b[..], &p.d[..]);
        let grad = out != Output::Loss;
        let (has_c, has_f, has_a) = (!c1.is_empty(), !f1.is_empty(), !a1.is_empty());
        let len = pad + CHUNK;
        self.buf.iter_mut().for_each(|v| *v = 0.0);
        let mut rest: &mut [f64] = &mut self.buf;
        let mut win: [&mut [f64]; N_BUF] = std::array::from_fn(|_| {
            let (head, tail) = std::mem::take(&mut rest).split_at_mut(len);
            rest = tail;
            head
        });
        if grad {
            self.acc.iter_mut().for_each(|a| *a = [0.0; LANES]);
            self.rem.iter_mut().for_each(|a| *a = 0.0);
        }
        let mut qr = (out == Output::Rows).then(|| QrAccumulator::new(self.cols.len() - 1));
        let mut blk = if out == Output::Rows {
            vec![0.0; ROWS_BLOCK * self.cols.len()]
        } else {
            Vec::new()
        };
        let mut sum = 0.0;
        let mut c0 = 0;
        while c0 < n {
            let m = CHUNK.min(n - c0);
            let [yw, uw, w, vc, e, ec, ucf, wcf, ycf, uf, wf, yf] = &mut win;
            yw[pad..pad + m].copy_from_slice(&self.y[c0..c0 + m]);
            uw[pad..pad + m].copy_from_slice(&self.u[c0..c0 + m]);
            let (yw, uw) = (&**yw, &**uw);
            for tau in pad..pad + m {
                let wt = current(uw, tau, b) - past(w, tau, f1);
                w[tau] = wt;
                let vt = yw[tau] + past(yw, tau, a1) - wt;
                let vct = vt - past(vc, tau, c1);
                vc[tau] = vct;
                let et = current(vc, tau, d);
                e[tau] = et;
                if c0 + tau - pad >= self.skip {
                    sum += et * et;
                }
                if grad {
                    ucf[tau] = uw[tau] - past(ucf, tau, cf1);
                    if has_c {
                        ec[tau] = et - past(ec, tau, c1);
                    }
                    if has_f {
                        wcf[tau] = wt - past(wcf, tau, cf1);
                    }
                    if has_a {
                        ycf[tau] = yw[tau] - past(ycf, tau, c1);
                    }
                }
            }
            if grad {
                // the FIR D, vectorised over the window
                let fir = |o: &mut [f64], x: &[f64]| {
                    o[pad..pad + m].copy_from_slice(&x[pad..pad + m]);
                    for (k, &dk) in d.iter().enumerate().skip(1) {
                        for (oi, xi) in o[pad..pad + m].iter_mut().zip(&x[pad - k..pad + m - k]) {
                            *oi += dk * xi;
                        }
                    }
                };
                fir(uf, ucf);
                if has_f {
                    fir(wf, wcf);
                }
                if has_a {
                    fir(yf, ycf);
                }
            }
            let sig: [&[f64]; N_BUF] = std::array::from_fn(|i| &*win[i]);
            if !errors.is_empty() {
                errors[c0..c0 + m].copy_from_slice(&sig[B_E][pad..pad + m]);
            }
            match out {
                Output::Loss => {}
                Output::Gram => accumulate(&sig, &self.keys, pad, m, &mut self.acc, &mut self.rem),
                Output::Rows => {
                    // blocks of at most ROWS_BLOCK rows, as the streaming least squares use;
                    // the rows before `skip` are left out
                    let mut r0 = self.skip.saturating_sub(c0).min(m);
                    while r0 < m {
                        let mb = ROWS_BLOCK.min(m - r0);
                        for (j, c) in self.cols.iter().enumerate() {
                            let at = pad + r0 - c.lag;
                            let x = &sig[c.sig][at..at + mb];
                            for (o, &v) in blk[j * mb..(j + 1) * mb].iter_mut().zip(x) {
                                *o = if c.neg { -v } else { v };
                            }
                        }
                        if let Some(q) = qr.as_mut() {
                            q.add_block(&mut blk, mb);
                        }
                        r0 += mb;
                    }
                }
            }
            if c0 + m < n {
                for wb in win.iter_mut() {
                    wb.copy_within(m..m + pad, 0);
                }
            }
            c0 += m;
        }
        if out == Output::Gram {
            // the window now ends at time N−1: time T is at index pad + m_last − (N − T)
            let m_last = n - (n - 1) / CHUNK * CHUNK;
            let end = pad + m_last;
            let k = self.cols.len();
            for pr in &self.pairs {
                let key = &self.keys[pr.key];
                let s = &self.acc[pr.key];
                let mut v = reduce(s) + self.rem[pr.key];
                let (xa, xb) = (&win[key.a], &win[key.b]);
                for back in 1..=pr.lag {
                    v -= xa[end - back] * xb[end - back - key.delta];
                }
                let v = if pr.neg { -v } else { v };
                gram[pr.i * k + pr.j] = v;
                gram[pr.j * k + pr.i] = v;
            }
        }
        (sum / (n - self.skip) as f64, qr)
    }

    /// Triangular factor of `[J, −ε]` at `p`, from what is already `known` there: Cholesky of
    /// the Gram matrix `gram` when that is accurate (see [`QrAccumulator::from_gram`]), else a
    /// pass rotating the rows in — and from then on (`use_gram` cleared) the search asks its
    /// passes for rotated rows directly, since the problem is ill-conditioned.
    fn factor(
        &mut self,
        p: &Polys,
        known: Known,
        gram: &mut [f64],
        use_gram: &mut bool,
    ) -> QrAccumulator {
        let d = self.width() - 1;
        let rows = |s: &mut Self| {
            s.pass(p, Output::Rows, &mut [], &mut [])
                .1
                .expect("rows requested")
        };
        let known = match known {
            Known::Nothing if *use_gram => {
                self.pass(p, Output::Gram, gram, &mut []);
                Known::Gram
            }
            k => k,
        };
        match known {
            Known::Rows(acc) => acc,
            Known::Gram => {
                match QrAccumulator::from_gram(gram, d, self.y.len(), GRAM_CONDITION_GUARD) {
                    Some(acc) => acc,
                    None => {
                        *use_gram = false;
                        rows(self)
                    }
                }
            }
            Known::Nothing => rows(self),
        }
    }
}

/// What a [`Stream`] search already has of `[J, −ε]` at the current parameters.
enum Known {
    /// Only the loss and the errors.
    Nothing,
    /// Its Gram matrix.
    Gram,
    /// Its triangular factor.
    Rows(QrAccumulator),
}

avx_dispatch! {
    /// Add the products of the window rows `pad … pad+m−1` to the Gram accumulators: for each
    /// key, `Σ a(τ) b(τ−δ)` in [`LANES`] partial sums (the remainder of a short last chunk apart).
    fn accumulate(
        sig: &[&[f64]; N_BUF],
        keys: &[GramKey],
        pad: usize,
        m: usize,
        acc: &mut [[f64; LANES]],
        rem: &mut [f64],
    ) => accumulate_body
}

#[inline(always)]
fn accumulate_body(
    sig: &[&[f64]; N_BUF],
    keys: &[GramKey],
    pad: usize,
    m: usize,
    acc: &mut [[f64; LANES]],
    rem: &mut [f64],
) {
    for ((key, sa), r) in keys.iter().zip(acc.iter_mut()).zip(rem.iter_mut()) {
        let a = &sig[key.a][pad..pad + m];
        let b = &sig[key.b][pad - key.delta..pad - key.delta + m];
        add_products(a, b, sa, r);
    }
}

/// `lti::filter(b, a, x)` (from rest) for a monic `a`, by the direct form with unrolled short
/// sums — the initialisation's filters. Delegates to [`filter`] for anything unusual (a
/// non-monic or non-finite polynomial), so the errors are the same.
fn lfilter(b: &[f64], a: &[f64], x: &[f64]) -> Result<Vec<f64>, IdentError> {
    let monic = a.first().map(|v| v.to_bits()) == Some(1f64.to_bits());
    if !monic || b.is_empty() || !b.iter().chain(a).all(|v| v.is_finite()) {
        return Ok(filter(b, a, x)?);
    }
    let a1 = &a[1..];
    let n = x.len();
    let mut y = vec![0.0; n];
    if a1.is_empty() {
        // FIR: one vectorised pass per coefficient
        for (k, &bk) in b.iter().enumerate().take(n) {
            for (yi, xi) in y[k..].iter_mut().zip(x) {
                *yi += bk * xi;
            }
        }
        return Ok(y);
    }
    // the recursion, with the last outputs held in registers for the short orders (the
    // dependence of each output on the previous one is then one multiply-add, not a round trip
    // through memory)
    match a1.len() {
        1 => recursive::<1>(b, a1, x, &mut y),
        2 => recursive::<2>(b, a1, x, &mut y),
        3 => recursive::<3>(b, a1, x, &mut y),
        4 => recursive::<4>(b, a1, x, &mut y),
        5 => recursive::<5>(b, a1, x, &mut y),
        6 => recursive::<6>(b, a1, x, &mut y),
        7 => recursive::<7>(b, a1, x, &mut y),
        8 => recursive::<8>(b, a1, x, &mut y),
        _ => {
            let head = (b.len() - 1).max(a1.len()).min(n);
            for t in 0..head {
                let mut s = 0.0;
                for (k, bk) in b.iter().enumerate().take(t + 1) {
                    s += bk * x[t - k];
                }
                for (k, ak) in a1.iter().enumerate().take(t) {
                    s -= ak * y[t - 1 - k];
                }
                y[t] = s;
            }
            for t in head..n {
                y[t] = current(x, t, b) - past(&y, t, a1);
            }
        }
    }
    Ok(y)
}

/// `y(t) = Σ b_k x(t−k) − Σ_{k=1}^{K} a_k y(t−k)` from rest, `a1 = [a_1 … a_K]`.
fn recursive<const K: usize>(b: &[f64], a1: &[f64], x: &[f64], y: &mut [f64]) {
    let a: &[f64; K] = a1.try_into().expect("order");
    let mut h = [0.0f64; K]; // h[k] = y(t−1−k)
    let head = (b.len() - 1).min(x.len());
    for (t, yt) in y.iter_mut().enumerate() {
        let mut s = if t < head {
            b.iter()
                .enumerate()
                .take(t + 1)
                .fold(0.0, |s, (k, bk)| s + bk * x[t - k])
        } else {
            current(x, t, b)
        };
        for k in (1..K).rev() {
            s -= a[k] * h[k];
        }
        let v = s - a[0] * h[0];
        for k in (1..K).rev() {
            h[k] = h[k - 1];
        }
        h[0] = v;
        *yt = v;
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
    .solve(&cols, 1e14)?;
    let mut ar_poly = vec![1.0];
    ar_poly.extend_from_slice(&ar);
    let e = lfilter(&ar_poly, &[1.0], v)?;
    let mut cols: Vec<Lag> = (1..=nd).map(|k| Lag::neg(V, k)).collect();
    cols.extend((1..=nc).map(|k| Lag::pos(E, k)));
    cols.push(Lag::pos(V, 0));
    let s = Signals {
        x: &[v, &e],
        pad: 0,
        t0: long.max(nc).max(nd),
        n,
    }
    .solve(&cols, 1e14)?;
    let mut dp = vec![1.0];
    dp.extend_from_slice(&s[..nd]);
    let mut cp = vec![1.0];
    cp.extend_from_slice(&s[nd..]);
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
        return Signals {
            x: &[y, u, &e],
            pad: 0,
            t0: start,
            n,
        }
        .solve(&cols, CONDITION_LIMIT);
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
    .solve(&phi, CONDITION_LIMIT)?;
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
            let x = lfilter(&bfull, &fs, u)?;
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
    let w = lfilter(&bfull, &f, u)?;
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
    // `known` says what is known of `[J, −ε]` at θ (its Gram matrix is in `gram`); `e` holds
    // the errors at θ. The first trial of an iteration computes its own Jacobian products (it
    // is usually accepted, so the next iteration needs no extra pass); later, more damped
    // trials compute only the loss.
    let skip = options.transient_samples;
    if skip > 0 && n.saturating_sub(skip) <= dpar + lag + 10 {
        return Err(IdentError::Field {
            field: "transient_samples".into(),
            value: skip.to_string(),
            expected: format!(
                "must leave more than {} of the {n} samples in the criterion",
                dpar + lag + 10
            ),
        });
    }
    let mut stream = Stream::new(o, pr.y, pr.u, skip);
    let width = stream.width();
    let mut gram = vec![0.0; width * width];
    let mut trial_gram = vec![0.0; width * width];
    let mut e = vec![0.0; n];
    let mut trial_e = vec![0.0; n];
    // The Gram shortcut sums every row; with rows left out, rotate them in.
    let mut use_gram = skip == 0;
    let first_pass = if use_gram { Output::Gram } else { Output::Rows };
    let (mut v, rows) = stream.pass(&pr.unpack(&theta), first_pass, &mut gram, &mut e);
    let mut known = match rows {
        Some(acc) => Known::Rows(acc),
        None => Known::Gram,
    };
    let initial_loss = v;
    let mut mu = options.initial_damping;
    let mut convergence = Convergence::MaxIterations;
    let mut iterations = 0;
    while iterations < options.max_iterations {
        iterations += 1;
        let pt = pr.unpack(&theta);
        let acc = stream.factor(&pt, known, &mut gram, &mut use_gram);
        known = Known::Nothing;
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
            let want = match (first, use_gram) {
                (false, _) => Output::Loss,
                (true, true) => Output::Gram,
                (true, false) => Output::Rows,
            };
            let (vt, rows) = stream.pass(&pr.unpack(&trial), want, &mut trial_gram, &mut trial_e);
            if vt.is_finite() && vt < v {
                std::mem::swap(&mut e, &mut trial_e);
                known = match (want, rows) {
                    (Output::Gram, _) => {
                        std::mem::swap(&mut gram, &mut trial_gram);
                        Known::Gram
                    }
                    (Output::Rows, Some(acc)) => Known::Rows(acc),
                    _ => Known::Nothing,
                };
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
    let pt = pr.unpack(&theta);
    let sol = stream
        .factor(&pt, known, &mut gram, &mut use_gram)
        .solve(CONDITION_LIMIT)?;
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
    let yhat: Vec<f64> = y.iter().zip(&e).map(|(a, b)| a - b).collect();
    // `model.simulate`, `(B / (A F)) u`, with the faster direct form
    let ys = lfilter(
        &model.b_full(0),
        &poly_mul(&model.a, &model.f[0]),
        data.u(0),
    )?;
    let report = FitReport {
        loss: v,
        fpe: fpe(v, dpar, n - skip),
        aic: aic(v, dpar, n - skip),
        n_samples: n - skip,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::poly_roots;

    use crate::ident::lagged::tests::lcg;

    #[test]
    fn schur_cohn_never_clears_an_unstable_polynomial() {
        let r = lcg(4000, 3);
        let mut cleared = 0;
        for (i, c) in r.chunks_exact(5).enumerate() {
            let deg = 1 + i % 5;
            let mut p = vec![1.0];
            p.extend(c[..deg].iter().map(|v| 3.0 * v));
            let stable = poly_roots(&p).unwrap().iter().all(|z| z.norm() < 1.0);
            if clearly_stable(&p) {
                assert!(stable, "{p:?}");
                cleared += 1;
            }
        }
        assert!(cleared > 100, "the test should clear many: {cleared}");
        assert!(!clearly_stable(&[1.0, -2.0]));
        assert!(!clearly_stable(&[1.0, f64::NAN]));
        assert!(clearly_stable(&[1.0, -1.5, 0.7]));
    }

    /// The streamed errors and Jacobian products against the signals filtered one by one
    /// (`lti::filter`, the formulas of the module documentation), rows built explicitly.
    #[test]
    fn streamed_gram_equals_explicit_jacobian() {
        let n = 1500; // several windows and a short last one
        let u = lcg(n, 1);
        let y: Vec<f64> = lcg(n, 2)
            .iter()
            .zip(filter(&[0.0, 1.0, 0.5], &[1.0, -1.5, 0.7], &u).unwrap())
            .map(|(e, w)| w + 0.3 * e)
            .collect();
        for o in [
            PemOrders::bj(2, 2, 3, 2, 1),
            PemOrders::bj(1, 0, 0, 3, 0),
            PemOrders::armax(2, 2, 1, 2),
        ] {
            let pr = Problem { o, y: &y, u: &u };
            let d = o.n_params();
            let th: Vec<f64> = lcg(d, 7 + d as u64).iter().map(|v| 0.3 * v).collect();
            let p = pr.unpack(&th);
            let mut s = Stream::new(o, &y, &u, 0);
            let k = s.width();
            let mut g = vec![0.0; k * k];
            let mut e = vec![0.0; n];
            let loss = s.pass(&p, Output::Gram, &mut g, &mut e).0;
            // reference signals
            let cf = poly_mul(&p.c, &p.f);
            let w = filter(&p.b, &p.f, &u).unwrap();
            let mut v = filter(&p.a, &[1.0], &y).unwrap();
            v.iter_mut().zip(&w).for_each(|(a, b)| *a -= b);
            let er = filter(&p.d, &p.c, &v).unwrap();
            let yf = filter(&p.d, &p.c, &y).unwrap();
            let uf = filter(&p.d, &cf, &u).unwrap();
            let ec = filter(&[1.0], &p.c, &er).unwrap();
            let vc = filter(&[1.0], &p.c, &v).unwrap();
            let wf = filter(&p.d, &cf, &w).unwrap();
            let lag = |x: &[f64], t: usize, k: usize| if t >= k { x[t - k] } else { 0.0 };
            let row = |t: usize| {
                let mut r = Vec::new();
                r.extend((1..=o.na).map(|k| lag(&yf, t, k)));
                r.extend((0..o.nb).map(|k| -lag(&uf, t, o.nk + k)));
                r.extend((1..=o.nc).map(|k| -lag(&ec, t, k)));
                r.extend((1..=o.nd).map(|k| lag(&vc, t, k)));
                r.extend((1..=o.nf).map(|k| lag(&wf, t, k)));
                r.push(-er[t]);
                r
            };
            let scale = er.iter().map(|x| x * x).sum::<f64>();
            assert!((loss * n as f64 - scale).abs() < 1e-12 * scale);
            for (a, b) in crate::testing::zip_eq(&e, &er) {
                assert!((a - b).abs() < 1e-12 * (1.0 + b.abs()));
            }
            let mut want = vec![0.0; k * k];
            for t in 0..n {
                let r = row(t);
                for i in 0..k {
                    for j in 0..k {
                        want[i * k + j] += r[i] * r[j];
                    }
                }
            }
            for i in 0..k {
                for j in 0..k {
                    let tol = 1e-11 * (want[i * k + i] * want[j * k + j]).sqrt();
                    assert!(
                        (g[i * k + j] - want[i * k + j]).abs() < tol,
                        "{o:?} ({i},{j})"
                    );
                }
            }
            // the Householder pass factors the same rows
            let rows = s.pass(&p, Output::Rows, &mut [], &mut []).1.unwrap();
            let chol = QrAccumulator::from_gram(&g, d, n, GRAM_CONDITION_GUARD).unwrap();
            let (a, b) = (rows.solve(1e10).unwrap(), chol.solve(1e10).unwrap());
            for (x, z) in crate::testing::zip_eq(&a.theta, &b.theta) {
                assert!((x - z).abs() < 1e-9 * (1.0 + x.abs()), "{o:?}");
            }
        }
    }
}

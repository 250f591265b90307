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
use super::model::{aic, fit_percent, fpe, parameter_names, FitReport, PolyModel};
use super::qr::{QrAccumulator, RowBlock, CONDITION_LIMIT};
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
    /// Prediction errors left out of the criterion at the start of the record, samples. The
    /// predictor starts from zero initial conditions; on a record cut from the middle of a
    /// response its first errors are start-up transients, not prediction errors, and a search
    /// that must fit them lands away from the optimum. `V`, FPE and AIC then use
    /// `N − transient_samples` samples. Default 0 (every sample, as in the module docs).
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
    /// First sample in the criterion.
    skip: usize,
}

/// `(w, v, ε)`: `w = (B/F)u`, `v = Ay − w`, `ε = (D/C)v`.
type Signals = (Vec<f64>, Vec<f64>, Vec<f64>);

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

    /// Reflect unstable roots of C, D, F; returns how many.
    fn stabilise(&self, th: &mut Vec<f64>) -> Result<usize, IdentError> {
        let mut p = self.unpack(th);
        let mut count = 0;
        for poly in [&mut p.c, &mut p.d, &mut p.f] {
            if poly.len() > 1 {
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

    /// (w, v, ε).
    fn errors(&self, p: &Polys) -> Result<Signals, IdentError> {
        let w = filter(&p.b, &p.f, self.u)?;
        let mut v = filter(&p.a, &[1.0], self.y)?;
        v.iter_mut().zip(&w).for_each(|(a, b)| *a -= b);
        let e = filter(&p.d, &p.c, &v)?;
        Ok((w, v, e))
    }

    fn loss(&self, th: &[f64]) -> Result<f64, IdentError> {
        let (_, _, e) = self.errors(&self.unpack(th))?;
        let e = &e[self.skip..];
        Ok(e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64)
    }

    /// Triangular factor of `[J, −ε]`.
    fn jacobian_r(&self, th: &[f64]) -> Result<QrAccumulator, IdentError> {
        let o = self.o;
        let p = self.unpack(th);
        let (w, v, e) = self.errors(&p)?;
        let cf = poly_mul(&p.c, &p.f);
        let yf = if o.na > 0 {
            filter(&p.d, &p.c, self.y)?
        } else {
            Vec::new()
        };
        let uf = filter(&p.d, &cf, self.u)?;
        let ec = if o.nc > 0 {
            filter(&[1.0], &p.c, &e)?
        } else {
            Vec::new()
        };
        let vc = if o.nd > 0 {
            filter(&[1.0], &p.c, &v)?
        } else {
            Vec::new()
        };
        let wf = if o.nf > 0 {
            filter(&p.d, &cf, &w)?
        } else {
            Vec::new()
        };
        let d = o.n_params();
        let mut acc = QrAccumulator::new(d);
        const M: usize = 128;
        let mut blk = vec![0.0; M * (d + 1)];
        let lag = |x: &[f64], t: usize, k: usize| if t >= k { x[t - k] } else { 0.0 };
        let n = self.y.len();
        let mut t0 = self.skip;
        while t0 < n {
            let m = M.min(n - t0);
            let mut put = |j: usize, r: usize, v: f64| blk[j * m + r] = v;
            for r in 0..m {
                let t = t0 + r;
                let mut j = 0;
                for k in 1..=o.na {
                    put(j, r, lag(&yf, t, k));
                    j += 1;
                }
                for k in 0..o.nb {
                    put(j, r, -lag(&uf, t, o.nk + k));
                    j += 1;
                }
                for k in 1..=o.nc {
                    put(j, r, -lag(&ec, t, k));
                    j += 1;
                }
                for k in 1..=o.nd {
                    put(j, r, lag(&vc, t, k));
                    j += 1;
                }
                for k in 1..=o.nf {
                    put(j, r, lag(&wf, t, k));
                    j += 1;
                }
                put(d, r, -e[t]);
            }
            acc.add_block(&mut blk, m);
            t0 += m;
        }
        Ok(acc)
    }
}

/// Accumulates and solves the square instrumental-variable equations `(Σ ζ φᵀ) θ = Σ ζ y`.
struct IvSystem {
    m: DMatrix<f64>,
    r: DVector<f64>,
}

impl IvSystem {
    fn new(d: usize) -> Self {
        IvSystem {
            m: DMatrix::zeros(d, d),
            r: DVector::zeros(d),
        }
    }
    fn add(&mut self, z: &[f64], p: &[f64], y: f64) {
        for (i, &zi) in z.iter().enumerate() {
            self.r[i] += zi * y;
            for (j, &pj) in p.iter().enumerate() {
                self.m[(i, j)] += zi * pj;
            }
        }
    }
    fn solve(self) -> Option<Vec<f64>> {
        self.m
            .lu()
            .solve(&self.r)
            .map(|v| v.iter().copied().collect())
    }
}

fn lagged(x: &[f64], t: usize, k: usize) -> f64 {
    if t >= k {
        x[t - k]
    } else {
        0.0
    }
}

/// Hannan–Rissanen: regress `v` on `[−v(t−1..nd), ê(t−1..nc)]` with `ê` the residuals of a
/// long AR fit; returns `(c, d)` monic.
fn arma_init(v: &[f64], nc: usize, nd: usize) -> Result<(Vec<f64>, Vec<f64>), IdentError> {
    if nc == 0 && nd == 0 {
        return Ok((vec![1.0], vec![1.0]));
    }
    let n = v.len();
    let long = (nc + nd + 10).min(n / 10).max(1);
    let mut acc = QrAccumulator::new(long);
    let mut blk = RowBlock::new(long, 128);
    let mut row = vec![0.0; long + 1];
    for t in long..n {
        for k in 1..=long {
            row[k - 1] = -v[t - k];
        }
        row[long] = v[t];
        blk.push(&mut acc, &row);
    }
    blk.flush(&mut acc);
    let ar = acc.solve(1e14)?;
    let mut ar_poly = vec![1.0];
    ar_poly.extend_from_slice(&ar.theta);
    let e = filter(&ar_poly, &[1.0], v)?;
    let d = nc + nd;
    let mut acc = QrAccumulator::new(d);
    let mut blk = RowBlock::new(d, 128);
    let mut row = vec![0.0; d + 1];
    for t in long.max(nc).max(nd)..n {
        for k in 1..=nd {
            row[k - 1] = -v[t - k];
        }
        for k in 1..=nc {
            row[nd + k - 1] = e[t - k];
        }
        row[d] = v[t];
        blk.push(&mut acc, &row);
    }
    blk.flush(&mut acc);
    let s = acc.solve(1e14)?;
    let mut dp = vec![1.0];
    dp.extend_from_slice(&s.theta[..nd]);
    let mut cp = vec![1.0];
    cp.extend_from_slice(&s.theta[nd..]);
    Ok((cp, dp))
}

fn initial_estimate(pr: &Problem<'_>, ts: f64) -> Result<Vec<f64>, IdentError> {
    let o = pr.o;
    let data = IoData::siso(pr.y.to_vec(), pr.u.to_vec(), ts)?;
    if o.na > 0 {
        // ARMAX: Hannan–Rissanen with a long ARX for the innovations
        let long = ArxOrders::siso(o.na + o.nc + 8, o.nb + o.nc + 8, o.nk);
        let hi = arx(&data, &long)?;
        let e = hi.model.residuals(pr.y, &[pr.u])?;
        let d = o.na + o.nb + o.nc;
        let mut acc = QrAccumulator::new(d);
        let mut blk = RowBlock::new(d, 128);
        let mut row = vec![0.0; d + 1];
        let start = long.max_lag().max(o.nc);
        for t in start..pr.y.len() {
            let mut j = 0;
            for k in 1..=o.na {
                row[j] = -pr.y[t - k];
                j += 1;
            }
            for k in 0..o.nb {
                row[j] = lagged(pr.u, t, o.nk + k);
                j += 1;
            }
            for k in 1..=o.nc {
                row[j] = e[t - k];
                j += 1;
            }
            row[d] = pr.y[t];
            blk.push(&mut acc, &row);
        }
        blk.flush(&mut acc);
        return Ok(acc.solve(CONDITION_LIMIT)?.theta);
    }
    // B/F by ARX(nf, nb, nk), then one pass of instrumental variables with instruments from
    // the noise-free simulation of that ARX model (consistent under coloured noise).
    let ao = ArxOrders::siso(o.nf, o.nb, o.nk);
    let a0 = arx(&data, &ao)?;
    let (mut f, mut b) = (a0.model.a.clone(), a0.model.b[0].clone());
    if o.nf > 0 {
        for _ in 0..2 {
            let mut fs = f.clone();
            fs = reflect_unstable_roots(&fs)?.0;
            let mut bfull = vec![0.0; o.nk];
            bfull.extend_from_slice(&b);
            let x = filter(&bfull, &fs, pr.u)?;
            let start = ao.max_lag();
            let dd = o.nf + o.nb;
            let mut iv = IvSystem::new(dd);
            let mut z = vec![0.0; dd];
            let mut p = vec![0.0; dd];
            for t in start..pr.y.len() {
                for k in 1..=o.nf {
                    z[k - 1] = -x[t - k];
                    p[k - 1] = -pr.y[t - k];
                }
                for k in 0..o.nb {
                    z[o.nf + k] = lagged(pr.u, t, o.nk + k);
                    p[o.nf + k] = z[o.nf + k];
                }
                iv.add(&z, &p, pr.y[t]);
            }
            match iv.solve() {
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
    let w = filter(&bfull, &f, pr.u)?;
    let v: Vec<f64> = pr.y.iter().zip(&w).map(|(a, b)| a - b).collect();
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
    let pr = Problem {
        o,
        y: data.y(0),
        u: data.u(0),
        skip,
    };
    let mut theta = initial_estimate(&pr, data.ts())?;
    let mut reflected = pr.stabilise(&mut theta)?;
    let mut v = pr.loss(&theta)?;
    let initial_loss = v;
    let mut mu = options.initial_damping;
    let mut convergence = Convergence::MaxIterations;
    let mut iterations = 0;
    while iterations < options.max_iterations {
        iterations += 1;
        let acc = pr.jacobian_r(&theta)?;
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
        while mu <= 1e12 {
            let Some(delta) = acc.solve_damped(mu, &scale) else {
                mu *= 10.0;
                continue;
            };
            let mut trial: Vec<f64> = theta.iter().zip(&delta).map(|(a, b)| a + b).collect();
            let nref = pr.stabilise(&mut trial)?;
            let vt = pr.loss(&trial)?;
            if vt.is_finite() && vt < v {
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
    let acc = pr.jacobian_r(&theta)?;
    let sol = acc.solve(CONDITION_LIMIT)?;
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
    let e = model.residuals(y, &[data.u(0)])?;
    let yhat: Vec<f64> = y.iter().zip(&e).map(|(a, b)| a - b).collect();
    let ys = model.simulate(&[data.u(0)])?;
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

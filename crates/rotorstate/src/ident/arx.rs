//! ARX by least squares (docs/model.md §6.1): a whole record through the Cholesky factor of the
//! Gram matrix of its lagged products when the regressors are well conditioned, else (and for
//! streaming) by QR rotations of the rows; with order search.

use super::lagged::{Lag, Signals, GRAM_CONDITION_GUARD};
use super::model::{aic, fpe, parameter_names, FitReport, PolyModel};
use super::qr::{dot, LsSolution, QrAccumulator, CONDITION_LIMIT};
use super::{IdentError, IoData};
use std::ops::RangeInclusive;

/// Largest polynomial order or delay accepted; anything above is rejected as absurd.
pub const MAX_ORDER: usize = 1000;

/// ARX structure `A(q) y = Σ_i B_i(q) u_i + e`: `na` poles, and per input `nb_i` numerator
/// coefficients after a delay of `nk_i` samples.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ArxOrders {
    /// Order of `A`.
    pub na: usize,
    /// Per input, number of `B_i` coefficients.
    pub nb: Vec<usize>,
    /// Per input, delay in samples.
    pub nk: Vec<usize>,
}

impl ArxOrders {
    /// Single-input orders.
    pub fn siso(na: usize, nb: usize, nk: usize) -> Self {
        ArxOrders {
            na,
            nb: vec![nb],
            nk: vec![nk],
        }
    }

    /// Orders given as signed integers (as a command line or file may hold them).
    ///
    /// # Errors
    /// [`IdentError::Field`] naming a negative order or delay.
    pub fn from_signed(na: i64, nb: &[i64], nk: &[i64]) -> Result<Self, IdentError> {
        let conv = |name: String, v: i64| {
            usize::try_from(v).map_err(|_| IdentError::Field {
                field: name,
                value: v.to_string(),
                expected: "must be a non-negative integer".into(),
            })
        };
        Ok(ArxOrders {
            na: conv("na".into(), na)?,
            nb: nb
                .iter()
                .enumerate()
                .map(|(i, &v)| conv(format!("nb[{i}]"), v))
                .collect::<Result<_, _>>()?,
            nk: nk
                .iter()
                .enumerate()
                .map(|(i, &v)| conv(format!("nk[{i}]"), v))
                .collect::<Result<_, _>>()?,
        })
    }

    /// Number of parameters `d = na + Σ nb_i`.
    pub fn n_params(&self) -> usize {
        self.na + self.nb.iter().sum::<usize>()
    }

    /// Largest lag in the regression, `max(na, max_i(nk_i + nb_i − 1))`: the first usable
    /// sample index.
    pub fn max_lag(&self) -> usize {
        self.nb
            .iter()
            .zip(&self.nk)
            .filter(|(&b, _)| b > 0)
            .map(|(&b, &k)| k + b - 1)
            .fold(self.na, usize::max)
    }

    /// Check against the number of inputs and record length.
    ///
    /// # Errors
    /// [`IdentError::Channels`], [`IdentError::Field`] for absurd orders or no parameters,
    /// [`IdentError::TooFewSamples`].
    pub fn check(&self, n_inputs: usize, n_samples: Option<usize>) -> Result<(), IdentError> {
        if self.nb.len() != n_inputs || self.nk.len() != n_inputs {
            return Err(IdentError::Channels {
                what: "orders nb/nk (one per input)".into(),
                got: self.nb.len().min(self.nk.len()),
                expected: n_inputs.to_string(),
            });
        }
        let mut all = vec![("na".to_string(), self.na)];
        for i in 0..n_inputs {
            all.push((format!("nb[{i}]"), self.nb[i]));
            all.push((format!("nk[{i}]"), self.nk[i]));
        }
        for (name, v) in all {
            if v > MAX_ORDER {
                return Err(IdentError::Field {
                    field: name,
                    value: v.to_string(),
                    expected: format!("is absurd: orders and delays must be at most {MAX_ORDER}"),
                });
            }
        }
        if self.n_params() == 0 {
            return Err(IdentError::Field {
                field: "na + Σnb".into(),
                value: "0".into(),
                expected: "must be at least 1 (nothing to estimate)".into(),
            });
        }
        if let Some(n) = n_samples {
            let rows = n.saturating_sub(self.max_lag());
            if rows <= self.n_params() {
                return Err(IdentError::TooFewSamples {
                    rows,
                    params: self.n_params(),
                });
            }
        }
        Ok(())
    }
}

/// An estimated ARX model with its report.
#[derive(Debug, Clone, PartialEq)]
pub struct ArxFit {
    /// The model (`C = D = F = 1`).
    pub model: PolyModel,
    /// Loss, FPE, AIC, covariance `V R⁻¹R⁻ᵀ`, fits.
    pub report: FitReport,
}

/// Rows buffered before a blocked Householder update of the triangular factor.
const BLOCK: usize = 128;

/// Streaming ARX: push samples one at a time (or in blocks); each regression row
/// `[−y(t−1) … −y(t−na), u_i(t−nk_i) … u_i(t−nk_i−nb_i+1) …, y(t)]`, `t ≥ max_lag`, is
/// buffered and rotated into the `(d+1)×(d+1)` triangular factor [`QrAccumulator`] 128 rows at
/// a time (one Householder reflection per column), so memory does not grow with `N`.
/// No allocation in [`ArxAccumulator::push`] or [`ArxAccumulator::push_block`].
#[derive(Debug, Clone)]
pub struct ArxAccumulator {
    orders: ArxOrders,
    qr: QrAccumulator,
    lag: usize,
    hist_y: Vec<f64>,
    hist_u: Vec<Vec<f64>>,
    count: usize,
    block: Vec<f64>,
    pending: usize,
    rows: usize,
    mean: f64,
    m2: f64,
}

impl ArxAccumulator {
    /// A new accumulator for the given orders.
    ///
    /// # Errors
    /// As [`ArxOrders::check`] (without the length check).
    pub fn new(orders: ArxOrders) -> Result<Self, IdentError> {
        orders.check(orders.nb.len(), None)?;
        let lag = orders.max_lag();
        let d = orders.n_params();
        Ok(ArxAccumulator {
            hist_y: vec![0.0; lag + 1],
            hist_u: vec![vec![0.0; lag + 1]; orders.nb.len()],
            qr: QrAccumulator::new(d),
            block: vec![0.0; BLOCK * (d + 1)],
            pending: 0,
            rows: 0,
            lag,
            orders,
            count: 0,
            mean: 0.0,
            m2: 0.0,
        })
    }

    fn stats(&mut self, y: f64) {
        self.rows += 1;
        let delta = y - self.mean;
        self.mean += delta / self.rows as f64;
        self.m2 += delta * (y - self.mean);
    }

    /// The output statistics of a block of rows, merged into the running ones (the pairwise
    /// update of Chan, Golub & LeVeque: the block's own mean and sum of squared deviations,
    /// then the correction for the difference of the means).
    fn stats_block(&mut self, y: &[f64]) {
        if y.is_empty() {
            return;
        }
        let nb = y.len() as f64;
        let mean_b = y.iter().sum::<f64>() / nb;
        let m2_b: f64 = y.iter().map(|v| (v - mean_b) * (v - mean_b)).sum();
        let na = self.rows as f64;
        let n = na + nb;
        let delta = mean_b - self.mean;
        self.mean += delta * nb / n;
        self.m2 += m2_b + delta * delta * na * nb / n;
        self.rows += y.len();
    }

    fn flush(&mut self) {
        self.qr
            .add_block(&mut self.block, BLOCK.min(self.pending.max(1)));
        self.pending = 0;
    }

    /// Add sample `t`: output `y(t)` and inputs `u_i(t)`.
    ///
    /// # Panics
    /// If `u.len()` differs from the number of inputs of the orders.
    #[track_caller]
    pub fn push(&mut self, y: f64, u: &[f64]) {
        assert_eq!(u.len(), self.hist_u.len(), "ArxAccumulator::push: inputs");
        let m = self.lag + 1;
        let pos = self.count % m;
        self.hist_y[pos] = y;
        for (h, &v) in self.hist_u.iter_mut().zip(u) {
            h[pos] = v;
        }
        if self.count >= self.lag {
            let at = |k: usize| (self.count + m - k) % m;
            let r = self.pending;
            let mut j = 0;
            for k in 1..=self.orders.na {
                self.block[j * BLOCK + r] = -self.hist_y[at(k)];
                j += 1;
            }
            for (i, h) in self.hist_u.iter().enumerate() {
                let nk = self.orders.nk[i];
                for k in 0..self.orders.nb[i] {
                    self.block[j * BLOCK + r] = h[at(nk + k)];
                    j += 1;
                }
            }
            self.block[j * BLOCK + r] = y;
            self.pending += 1;
            if self.pending == BLOCK {
                self.flush();
            }
            self.stats(y);
        }
        self.count += 1;
    }

    /// Add a block of samples, `y[k]` with inputs `u[i][k]`. Rows whose lags fall inside the
    /// block are built straight from the slices.
    ///
    /// # Panics
    /// If the channel lengths differ or the number of inputs is wrong (at most 16 inputs).
    #[track_caller]
    pub fn push_block(&mut self, y: &[f64], u: &[&[f64]]) {
        let ni = self.hist_u.len();
        assert_eq!(u.len(), ni, "ArxAccumulator::push_block: inputs");
        assert!(
            u.iter().all(|x| x.len() == y.len()),
            "ArxAccumulator::push_block: lengths"
        );
        assert!(ni <= 16, "push_block supports at most 16 inputs");
        let mut buf = [0.0f64; 16];
        let lag = self.lag;
        let head = lag.min(y.len());
        for k in 0..head {
            for (b, ui) in buf.iter_mut().zip(u) {
                *b = ui[k];
            }
            self.push(y[k], &buf[..ni]);
        }
        if head == y.len() {
            return;
        }
        // rows t = lag..len, all lags inside the slices (t − lag ≥ 0), copied column by
        // column into the pending block
        let mut t = head;
        while t < y.len() {
            let r0 = self.pending;
            let take = (BLOCK - r0).min(y.len() - t);
            let mut j = 0;
            for k in 1..=self.orders.na {
                let col = &mut self.block[j * BLOCK + r0..][..take];
                for (c, v) in col.iter_mut().zip(&y[t - k..t - k + take]) {
                    *c = -v;
                }
                j += 1;
            }
            for (i, ui) in u.iter().enumerate() {
                let nk = self.orders.nk[i];
                for k in 0..self.orders.nb[i] {
                    self.block[j * BLOCK + r0..][..take]
                        .copy_from_slice(&ui[t - nk - k..t - nk - k + take]);
                    j += 1;
                }
            }
            self.block[j * BLOCK + r0..][..take].copy_from_slice(&y[t..t + take]);
            self.stats_block(&y[t..t + take]);
            self.pending += take;
            if self.pending == BLOCK {
                self.flush();
            }
            t += take;
        }
        // bring the ring history up to date with the last lag + 1 samples
        let m = lag + 1;
        let start = self.count;
        let len = y.len() - head;
        for t in y.len().saturating_sub(m).max(head)..y.len() {
            let pos = (start + t - head) % m;
            self.hist_y[pos] = y[t];
            for (h, ui) in self.hist_u.iter_mut().zip(u) {
                h[pos] = ui[t];
            }
        }
        self.count += len;
    }

    /// Samples pushed so far.
    pub fn samples(&self) -> usize {
        self.count
    }

    /// Solve for the model. The report's simulation fit is `None` (the record is not kept);
    /// the one-step fit is exact, from the residual and output sums of squares.
    ///
    /// # Errors
    /// [`IdentError::TooFewSamples`], [`IdentError::NotPersistentlyExciting`].
    pub fn finish(&self) -> Result<ArxFit, IdentError> {
        self.finish_with_ts(1.0)
    }

    /// [`ArxAccumulator::finish`] with the sample time `ts` (s) stored in the model.
    ///
    /// # Errors
    /// As [`ArxAccumulator::finish`].
    pub fn finish_with_ts(&self, ts: f64) -> Result<ArxFit, IdentError> {
        let mut qr = self.qr.clone();
        if self.pending > 0 {
            // compact the pending rows to a contiguous column-major block of `pending` rows
            let d1 = self.orders.n_params() + 1;
            let p = self.pending;
            let mut blk = vec![0.0; p * d1];
            for j in 0..d1 {
                blk[j * p..(j + 1) * p].copy_from_slice(&self.block[j * BLOCK..j * BLOCK + p]);
            }
            qr.add_block(&mut blk, p);
        }
        Ok(arx_fit(
            &self.orders,
            qr.solve(CONDITION_LIMIT)?,
            self.m2,
            ts,
        ))
    }
}

/// The ARX model and report from the least-squares solution `sol` of the rows `[φᵀ, y]`,
/// `m2 = Σ (y − ȳ)²` over the same rows and the sample time `ts` (s).
fn arx_fit(orders: &ArxOrders, sol: LsSolution, m2: f64, ts: f64) -> ArxFit {
    let n = sol.rows;
    let d = orders.n_params();
    let loss = sol.rss / n as f64;
    let na = orders.na;
    let mut a = vec![1.0];
    a.extend_from_slice(&sol.theta[..na]);
    let mut b = Vec::new();
    let mut j = na;
    for &nb in &orders.nb {
        b.push(sol.theta[j..j + nb].to_vec());
        j += nb;
    }
    let ni = orders.nb.len();
    let model = PolyModel {
        a,
        b,
        nk: orders.nk.clone(),
        c: vec![1.0],
        d: vec![1.0],
        f: vec![vec![1.0]; ni],
        ts,
    };
    let report = FitReport {
        loss,
        fpe: fpe(loss, d, n),
        aic: aic(loss, d, n),
        n_samples: n,
        n_params: d,
        covariance: sol.inv_gram * loss,
        parameter_names: parameter_names(na, &orders.nb, 0, 0, &vec![0; ni]),
        fit_one_step_percent: 100.0 * (1.0 - (sol.rss / m2).sqrt()),
        fit_simulation_percent: None,
        condition_number: sol.condition,
    };
    ArxFit { model, report }
}

/// The triangular factor of the ARX rows of a whole record by Cholesky of their Gram matrix,
/// each entry one long lagged dot product of the signals read in place (no regressor matrix is
/// built), when the column-scaled regressors are well conditioned enough for the normal
/// equations to keep about eight significant digits (`QrAccumulator::from_gram`); `None`
/// otherwise, and the rows are then rotated in by Householder reflections.
fn gram_factor(y: &[f64], u: &[&[f64]], orders: &ArxOrders) -> Option<QrAccumulator> {
    let lag = orders.max_lag();
    let x: Vec<&[f64]> = std::iter::once(y).chain(u.iter().copied()).collect();
    let mut cols: Vec<Lag> = (1..=orders.na).map(|k| Lag::neg(0, k)).collect();
    for (i, (&nb, &nk)) in orders.nb.iter().zip(&orders.nk).enumerate() {
        cols.extend((0..nb).map(|k| Lag::pos(1 + i, nk + k)));
    }
    cols.push(Lag::pos(0, 0));
    let signals = Signals {
        x: &x,
        pad: 0,
        t0: lag,
        n: y.len(),
    };
    let n1 = cols.len();
    let mut gram = vec![0.0; n1 * n1];
    signals.products(&cols, &cols, true, &mut gram);
    QrAccumulator::from_gram(&gram, n1 - 1, y.len() - lag, GRAM_CONDITION_GUARD)
}

/// One step of iterative refinement of a least-squares solution `theta` from the normal
/// equations (the corrected semi-normal equations of Björck, 1987): the residuals
/// `e = y − Φθ` and `g = Φᵀe` in one pass over the signals (in pieces of 256 rows, nothing
/// stored), the correction `δ = R₁₁⁻¹R₁₁⁻ᵀ g` from the Cholesky factor `qr`, and the residual
/// sum of squares `‖y − Φ(θ + δ)‖² = eᵀe − δᵀg` (exact for the corrected θ, as `Gδ = g`). With
/// the factor's condition bound at most 10⁴, the corrected θ and the sum of squares are as
/// accurate as a QR solution's; the sum is computed from the residuals themselves, not from
/// the Gram matrix (where a close fit would leave it to cancellation).
fn refine(
    y: &[f64],
    u: &[&[f64]],
    orders: &ArxOrders,
    qr: &QrAccumulator,
    theta: &[f64],
) -> (Vec<f64>, f64) {
    const PIECE: usize = 256;
    let lag = orders.max_lag();
    // each regressor column as (signal, delay, sign)
    let mut cols: Vec<(&[f64], usize, f64)> = (1..=orders.na).map(|k| (y, k, -1.0)).collect();
    for (i, (&nb, &nk)) in orders.nb.iter().zip(&orders.nk).enumerate() {
        cols.extend((0..nb).map(|k| (u[i], nk + k, 1.0)));
    }
    let d = cols.len();
    let mut g = vec![0.0; d];
    let mut ee = 0.0;
    let mut e = [0.0f64; PIECE];
    let mut t = lag;
    while t < y.len() {
        let m = PIECE.min(y.len() - t);
        let e = &mut e[..m];
        e.copy_from_slice(&y[t..t + m]);
        for (&(x, k, sign), th) in cols.iter().zip(theta) {
            let c = sign * th;
            for (ei, xi) in e.iter_mut().zip(&x[t - k..t - k + m]) {
                *ei -= c * xi;
            }
        }
        for (&(x, k, sign), gj) in cols.iter().zip(g.iter_mut()) {
            *gj += sign * dot(&x[t - k..t - k + m], e);
        }
        ee += dot(e, e);
        t += m;
    }
    // R₁₁ᵀ w = g, then R₁₁ δ = w
    let mut w = vec![0.0; d];
    for i in 0..d {
        let v = g[i] - (0..i).map(|k| qr.r(k, i) * w[k]).sum::<f64>();
        w[i] = v / qr.r(i, i);
    }
    let mut delta = vec![0.0; d];
    for i in (0..d).rev() {
        let v = w[i] - (i + 1..d).map(|k| qr.r(i, k) * delta[k]).sum::<f64>();
        delta[i] = v / qr.r(i, i);
    }
    let rss = (ee - dot(&delta, &g)).max(0.0);
    let refined = theta.iter().zip(&delta).map(|(a, b)| a + b).collect();
    (refined, rss)
}

/// Estimate an ARX model (SISO or MISO, single output) by least squares on the rows
/// `t = max_lag … N−1` ([`arx_one_step`]); the report has both fits over those samples.
///
/// # Errors
/// As [`arx_one_step`].
pub fn arx(data: &IoData, orders: &ArxOrders) -> Result<ArxFit, IdentError> {
    let mut fit = arx_one_step(data, orders)?;
    let fit_simulation =
        fit.model
            .simulation_fit_percent(data.y(0), &data.inputs(), orders.max_lag())?;
    fit.report.fit_simulation_percent = Some(fit_simulation);
    Ok(fit)
}

/// [`arx`] without the simulation fit (`report.fit_simulation_percent` is `None`; compute it
/// with [`PolyModel::simulation_fit_percent`] when it is wanted): the least squares alone,
/// for the order search and for callers that report the simulation fit only when asked. The
/// Gram matrix of the lagged products and its Cholesky factor when the regressors are well
/// conditioned, else QR rotations of the rows (module documentation).
///
/// # Errors
/// [`IdentError::Channels`], [`IdentError::Field`] (absurd orders),
/// [`IdentError::TooFewSamples`], [`IdentError::ConstantInput`],
/// [`IdentError::NotPersistentlyExciting`].
pub fn arx_one_step(data: &IoData, orders: &ArxOrders) -> Result<ArxFit, IdentError> {
    data.require_single_output()?;
    orders.check(data.n_inputs(), Some(data.len()))?;
    data.require_nonconstant_inputs()?;
    let u = data.inputs();
    let y = data.y(0);
    match gram_factor(y, &u, orders) {
        Some(qr) => {
            // θ, the condition number and the covariance from the Cholesky factor; then θ and
            // the residual sum of squares made as accurate as QR's by one refinement step
            let mut sol = qr.solve(CONDITION_LIMIT)?;
            (sol.theta, sol.rss) = refine(y, &u, orders, &qr, &sol.theta);
            let rows = &y[orders.max_lag()..];
            let mean = rows.iter().sum::<f64>() / rows.len() as f64;
            let m2 = rows.iter().map(|v| (v - mean) * (v - mean)).sum();
            Ok(arx_fit(orders, sol, m2, data.ts()))
        }
        None => {
            let mut acc = ArxAccumulator::new(orders.clone())?;
            acc.push_block(y, &u);
            acc.finish_with_ts(data.ts())
        }
    }
}

/// One row of an ARX order search (MATLAB `arxstruc`).
#[derive(Debug, Clone, PartialEq)]
pub struct OrderRow {
    /// Order of `A`.
    pub na: usize,
    /// Order of `B`.
    pub nb: usize,
    /// Delay.
    pub nk: usize,
    /// Parameters `na + nb`.
    pub n_params: usize,
    /// Loss on the estimation data.
    pub loss: f64,
    /// FPE on the estimation data.
    pub fpe: f64,
    /// AIC on the estimation data.
    pub aic: f64,
    /// Mean squared one-step error on the validation data, if given.
    pub validation_loss: Option<f64>,
}

/// Criterion for [`select_order`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OrderCriterion {
    /// Smallest FPE.
    Fpe,
    /// Smallest AIC.
    Aic,
    /// Smallest validation loss (falls back to FPE when there is no validation data).
    Validation,
}

/// Estimate every SISO ARX structure of the grid `na × nb × nk` (MATLAB `arxstruc`), each on
/// the rows `t ≥ max_lag` of its own structure, with the loss on `validation` if given.
/// Structures that cannot be estimated (too few rows) are skipped.
///
/// # Errors
/// [`IdentError::Channels`] for a data set that is not SISO, [`IdentError::ConstantInput`],
/// and the first [`IdentError::NotPersistentlyExciting`] met.
pub fn arx_order_search(
    data: &IoData,
    validation: Option<&IoData>,
    na: RangeInclusive<usize>,
    nb: RangeInclusive<usize>,
    nk: RangeInclusive<usize>,
) -> Result<Vec<OrderRow>, IdentError> {
    data.require_single_output()?;
    if data.n_inputs() != 1 {
        return Err(IdentError::Channels {
            what: "inputs for the order search".into(),
            got: data.n_inputs(),
            expected: "1".into(),
        });
    }
    let mut rows = Vec::new();
    for a in na.clone() {
        for b in nb.clone() {
            for k in nk.clone() {
                let o = ArxOrders::siso(a, b, k);
                match o.check(1, Some(data.len())) {
                    Err(IdentError::TooFewSamples { .. }) => continue,
                    Err(e) => return Err(e),
                    Ok(()) => {}
                }
                let fit = arx_one_step(data, &o)?;
                let validation_loss = match validation {
                    Some(v) => {
                        let e = fit.model.residuals(v.y(0), &v.inputs())?;
                        let from = o.max_lag().min(e.len());
                        let tail = &e[from..];
                        Some(tail.iter().map(|x| x * x).sum::<f64>() / tail.len().max(1) as f64)
                    }
                    None => None,
                };
                rows.push(OrderRow {
                    na: a,
                    nb: b,
                    nk: k,
                    n_params: o.n_params(),
                    loss: fit.report.loss,
                    fpe: fit.report.fpe,
                    aic: fit.report.aic,
                    validation_loss,
                });
            }
        }
    }
    Ok(rows)
}

/// The row with the smallest criterion (MATLAB `selstruc`), `None` for an empty table.
pub fn select_order(rows: &[OrderRow], criterion: OrderCriterion) -> Option<&OrderRow> {
    let key = |r: &OrderRow| match criterion {
        OrderCriterion::Fpe => r.fpe,
        OrderCriterion::Aic => r.aic,
        OrderCriterion::Validation => r.validation_loss.unwrap_or(r.fpe),
    };
    rows.iter().min_by(|x, y| key(x).total_cmp(&key(y)))
}

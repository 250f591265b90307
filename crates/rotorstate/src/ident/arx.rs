//! ARX by streaming QR least squares, with order search (docs/model.md §6.1).

use super::model::{aic, fit_percent, fpe, parameter_names, FitReport, PolyModel};
use super::qr::{QrAccumulator, CONDITION_LIMIT};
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
        // rows t = lag..len, all lags inside the slices (t − lag ≥ 0)
        for t in head..y.len() {
            if self.count + t - head < lag {
                // fewer than `lag` samples seen in total: no row yet (only at the very start)
                continue;
            }
            let r = self.pending;
            let mut j = 0;
            for k in 1..=self.orders.na {
                self.block[j * BLOCK + r] = -y[t - k];
                j += 1;
            }
            for (i, ui) in u.iter().enumerate() {
                let nk = self.orders.nk[i];
                for k in 0..self.orders.nb[i] {
                    self.block[j * BLOCK + r] = ui[t - nk - k];
                    j += 1;
                }
            }
            self.block[j * BLOCK + r] = y[t];
            self.pending += 1;
            if self.pending == BLOCK {
                self.flush();
            }
            self.stats(y[t]);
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
        let sol = qr.solve(CONDITION_LIMIT)?;
        let n = sol.rows;
        let d = self.orders.n_params();
        let loss = sol.rss / n as f64;
        let na = self.orders.na;
        let mut a = vec![1.0];
        a.extend_from_slice(&sol.theta[..na]);
        let mut b = Vec::new();
        let mut j = na;
        for &nb in &self.orders.nb {
            b.push(sol.theta[j..j + nb].to_vec());
            j += nb;
        }
        let ni = self.orders.nb.len();
        let model = PolyModel {
            a,
            b,
            nk: self.orders.nk.clone(),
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
            parameter_names: parameter_names(na, &self.orders.nb, 0, 0, &vec![0; ni]),
            fit_one_step_percent: 100.0 * (1.0 - (sol.rss / self.m2).sqrt()),
            fit_simulation_percent: None,
            condition_number: sol.condition,
        };
        Ok(ArxFit { model, report })
    }
}

/// Estimate an ARX model (SISO or MISO, single output) by QR least squares on the rows
/// `t = max_lag … N−1`; the report has both fits over those samples.
///
/// # Errors
/// [`IdentError::Channels`], [`IdentError::Field`] (absurd orders),
/// [`IdentError::TooFewSamples`], [`IdentError::ConstantInput`],
/// [`IdentError::NotPersistentlyExciting`].
pub fn arx(data: &IoData, orders: &ArxOrders) -> Result<ArxFit, IdentError> {
    data.require_single_output()?;
    orders.check(data.n_inputs(), Some(data.len()))?;
    data.require_nonconstant_inputs()?;
    let mut acc = ArxAccumulator::new(orders.clone())?;
    let u = data.inputs();
    acc.push_block(data.y(0), &u);
    let mut fit = acc.finish_with_ts(data.ts())?;
    let ys = fit.model.simulate(&u)?;
    fit.report.fit_simulation_percent = Some(fit_percent(data.y(0), &ys, orders.max_lag()));
    Ok(fit)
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
                let fit = arx(data, &o)?;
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

//! Six-component sting-balance calibration (thesis §4.1, docs/model.md §8).
//!
//! The balance gives six bridge voltages `x` for the six loads `y = [X L M Z Y N]` (forces X, Z,
//! Y in N; moments L, M, N in N·m — or whatever units the calibration loads were given in):
//! `y = H x`. Each load case is recorded with a zero (the unloaded reading `y₀`, `x₀`), and the
//! fit uses the zero-differenced samples `y_d = y − y₀`, `x_d = x − x₀` stacked over all cases:
//!
//! `Hᵀ = (X_d X_dᵀ)⁻¹ X_d Y_dᵀ`  (thesis; `X_d` is 6 × n, one column per sample)
//!
//! computed here as the least-squares solution of `X_dᵀ Hᵀ = Y_dᵀ` by the SVD of `X_dᵀ`
//! (nalgebra), never by forming `X_d X_dᵀ`. The residuals `e = y_d − H x_d` give each load
//! component's residual variance `σ_i² = Σ e_i² / (n − 6)`, and the covariance of `H`:
//! `Cov(H_ij, H_kl) = S_ik P_jl`, `S = EᵀE/(n − 6)`, `P = (X_d X_dᵀ)⁻¹ = V Σ⁻² Vᵀ`.
//!
//! **A channel off during part of the calibration** ([`calibrate_with_missing_channel`]): the
//! thesis's yaw channel was off for the first five load cases and on only for the last (yaw).
//! With the missing channel `m` last, `[y₅; y_m] = [H₅ A; B C] [x₅; x_m]`, and the thesis
//! (§4.1) proceeds in three steps:
//!
//! 1. `[B C]` from the last load set: least squares of `y_m` on all six voltages;
//! 2. `H₅` from the first sets, neglecting the yaw coupling: least squares of `y₅` on `x₅`;
//! 3. `A` from the last set: least squares of `y₅ − H₅ x₅` on `M = C⁻¹ (y_m − B x₅)`, the
//!    missing voltage reconstructed from the yaw load (the thesis's `(M)`).
//!
//! What this recovers, and when (our analysis, not the thesis's): step 2 is exact only if the
//! missing voltage does not enter the other loads (`A = 0`); otherwise it returns the Schur
//! complement `H₅ − A C⁻¹ B`. Step 1 needs the last load set to move all six voltages
//! independently; a pure single-component load moves them along one direction only, so the
//! six-unknown regression is rank-deficient: we then return the minimum-norm solution and
//! report the rank in [`PartialCalibration::step1_rank`]. (The thesis's printed last row of H,
//! with entries as large as the diagonal, looks like such a solution.)

use nalgebra::{DMatrix, Matrix6};

use super::error::DaqError;
use crate::config::ConfigError;

/// Names of the six load components, in the order of `y`.
pub const BALANCE_COMPONENTS: [&str; 6] = ["X", "L", "M", "Z", "Y", "N"];

/// One calibration load case: its zero reading and its loaded samples.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadCase {
    /// Loads of the zero reading `y₀` (usually all zero).
    pub zero_loads: [f64; 6],
    /// Voltages of the zero reading `x₀`, V.
    pub zero_voltages: [f64; 6],
    /// Applied loads `y`, one row per sample.
    pub loads: Vec<[f64; 6]>,
    /// Bridge voltages `x`, V, one row per sample (same length as `loads`).
    pub voltages: Vec<[f64; 6]>,
}

/// The load cases of a calibration table (docs/model.md §8.5): rows numbered by `case`
/// (gathered in the order cases first appear), `zero` > 0.5 marking the rows of the case's
/// zero reading (their mean is `y₀`, `x₀`), the other rows its loaded samples; `loads` are the
/// columns of [`BALANCE_COMPONENTS`], `volts` the bridge voltages `v1` … `v6`, V.
/// A case without a zero reading is refused.
pub fn load_cases(
    case: &[f64],
    zero: &[f64],
    loads: [&[f64]; 6],
    volts: [&[f64]; 6],
) -> Result<Vec<LoadCase>, DaqError> {
    let mut ids: Vec<i64> = Vec::new();
    for &c in case {
        if !ids.contains(&(c as i64)) {
            ids.push(c as i64);
        }
    }
    let row = |cols: &[&[f64]; 6], r: usize| -> [f64; 6] { std::array::from_fn(|c| cols[c][r]) };
    let mean = |cols: &[&[f64]; 6], rs: &[usize]| -> [f64; 6] {
        std::array::from_fn(|c| rs.iter().map(|&r| cols[c][r]).sum::<f64>() / rs.len() as f64)
    };
    ids.into_iter()
        .map(|id| {
            let rows = (0..case.len()).filter(|&r| case[r] as i64 == id);
            let (zero_rows, load_rows): (Vec<usize>, Vec<usize>) =
                rows.partition(|&r| zero[r] > 0.5);
            if zero_rows.is_empty() {
                return Err(DaqError::NoZeroReading { case: id });
            }
            Ok(LoadCase {
                zero_loads: mean(&loads, &zero_rows),
                zero_voltages: mean(&volts, &zero_rows),
                loads: load_rows.iter().map(|&r| row(&loads, r)).collect(),
                voltages: load_rows.iter().map(|&r| row(&volts, r)).collect(),
            })
        })
        .collect()
}

/// A calibration matrix with its diagnostics.
#[derive(Debug, Clone, PartialEq)]
pub struct BalanceCalibration {
    /// `H`, loads per volt: `y = H x`.
    pub h: Matrix6<f64>,
    /// Residual standard deviation of each load component, `σ_i` (load units).
    pub residual_std: [f64; 6],
    /// Covariance of the 36 entries of `H`, row-major (`H_ij` at `6i + j`).
    pub covariance: DMatrix<f64>,
    /// Standard error of each entry, `√Cov(H_ij, H_ij)`.
    pub standard_errors: Matrix6<f64>,
    /// Samples used.
    pub samples: usize,
    /// Singular values of the stacked voltage matrix `X_dᵀ`, largest first.
    pub singular_values: Vec<f64>,
    /// Their ratio, largest over smallest.
    pub condition_number: f64,
}

/// The result of the missing-channel procedure.
#[derive(Debug, Clone, PartialEq)]
pub struct PartialCalibration {
    /// The assembled `H`, in the original component order.
    pub h: Matrix6<f64>,
    /// Rank of the six voltages of the last load set used in step 1 (6 when identified).
    pub step1_rank: usize,
    /// Residual RMS of each load component over all samples where all its regressors were
    /// recorded: the first sets for the five, the last set for all six.
    pub residual_rms: [f64; 6],
}

/// Least squares `a z ≈ b` by SVD; singular values below `rcond · σ_max` are dropped (minimum-
/// norm solution). Returns the solution, the rank and the singular values.
fn lstsq(a: &DMatrix<f64>, b: &DMatrix<f64>, rcond: f64) -> (DMatrix<f64>, usize, Vec<f64>) {
    let svd = a.clone().svd(true, true);
    let s: Vec<f64> = svd.singular_values.iter().copied().collect();
    let smax = s.iter().copied().fold(0.0, f64::max);
    let eps = rcond * smax;
    let rank = s.iter().filter(|&&v| v > eps).count();
    let z = svd
        .solve(b, eps)
        .unwrap_or_else(|_| DMatrix::zeros(a.ncols(), b.ncols()));
    let mut sorted = s;
    sorted.sort_by(|x, y| y.total_cmp(x));
    (z, rank, sorted)
}

fn fmt_values(s: &[f64]) -> String {
    s.iter()
        .map(|v| format!("{v:.3e}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Default relative singular-value cut-off.
const RCOND: f64 = 1e-10;

/// Zero-differenced samples of the cases, as `n × 6` matrices of voltages and loads.
fn stack(cases: &[LoadCase]) -> Result<(DMatrix<f64>, DMatrix<f64>), DaqError> {
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    for (k, c) in cases.iter().enumerate() {
        if c.loads.len() != c.voltages.len() {
            return Err(DaqError::Calibration(format!(
                "load case {} has {} load samples but {} voltage samples",
                k + 1,
                c.loads.len(),
                c.voltages.len()
            )));
        }
        for (y, x) in c.loads.iter().zip(&c.voltages) {
            if y.iter().chain(x).any(|v| !v.is_finite()) {
                return Err(DaqError::Calibration(format!(
                    "load case {} holds a sample that is not finite",
                    k + 1
                )));
            }
            xs.push(std::array::from_fn::<f64, 6, _>(|i| {
                x[i] - c.zero_voltages[i]
            }));
            ys.push(std::array::from_fn::<f64, 6, _>(|i| y[i] - c.zero_loads[i]));
        }
    }
    let n = xs.len();
    let x = DMatrix::from_fn(n, 6, |r, c| xs[r][c]);
    let y = DMatrix::from_fn(n, 6, |r, c| ys[r][c]);
    Ok((x, y))
}

/// Least-squares calibration matrix from load cases (every channel recorded throughout).
///
/// Refused: fewer than 7 samples (no residual degree of freedom), voltages that do not span
/// all six directions (rank < 6: some component was never loaded independently), mismatched
/// lengths, non-finite samples.
pub fn calibrate(cases: &[LoadCase]) -> Result<BalanceCalibration, DaqError> {
    let (x, y) = stack(cases)?;
    let n = x.nrows();
    if n < 7 {
        return Err(DaqError::Calibration(format!(
            "{n} samples are too few: six unknowns per component need at least 7 samples"
        )));
    }
    let (ht, rank, s) = lstsq(&x, &y, RCOND);
    if rank < 6 {
        return Err(DaqError::Calibration(format!(
            "the voltages span only {rank} of 6 directions (singular values {}): every component must be loaded on its own in some case", fmt_values(&s)
        )));
    }
    let h = Matrix6::from_fn(|i, j| ht[(j, i)]);
    let e = &y - &x * &ht;
    let dof = (n - 6) as f64;
    let smat = e.transpose() * &e / dof;
    // P = (X_dᵀ X_d)⁻¹ = V Σ⁻² Vᵀ from the SVD of X_d.
    let svd = x.svd(false, true);
    let vt = svd.v_t.expect("V requested");
    let inv_s2 = DMatrix::from_diagonal(&svd.singular_values.map(|v| 1.0 / (v * v)));
    let p = vt.transpose() * inv_s2 * &vt;
    let covariance = DMatrix::from_fn(36, 36, |a, b| {
        let (i, j, k, l) = (a / 6, a % 6, b / 6, b % 6);
        smat[(i, k)] * p[(j, l)]
    });
    let standard_errors = Matrix6::from_fn(|i, j| covariance[(6 * i + j, 6 * i + j)].sqrt());
    Ok(BalanceCalibration {
        h,
        residual_std: std::array::from_fn(|i| smat[(i, i)].sqrt()),
        covariance,
        standard_errors,
        samples: n,
        condition_number: s[0] / s[5],
        singular_values: s,
    })
}

impl BalanceCalibration {
    /// Loads of one reading: `y = y₀ + H (x − x₀)`, with the run's zero reading.
    pub fn apply(
        &self,
        voltages: &[f64; 6],
        zero_voltages: &[f64; 6],
        zero_loads: &[f64; 6],
    ) -> [f64; 6] {
        apply(&self.h, voltages, zero_voltages, zero_loads)
    }

    /// Loads of every reading of a run, with its zero reading (`y₀ = 0`).
    pub fn apply_run(&self, run: &[[f64; 6]], zero_voltages: &[f64; 6]) -> Vec<[f64; 6]> {
        run.iter()
            .map(|x| apply(&self.h, x, zero_voltages, &[0.0; 6]))
            .collect()
    }

    /// Loads of every reading of a run whose zero reading is its row `zero_row` (from 1), as
    /// [`BalanceCalibration::apply_run`] (docs/model.md §8.5).
    ///
    /// # Errors
    /// [`ConfigError::Field`] `zero_row` when the run has no such row.
    pub fn apply_run_zeroed_at(
        &self,
        run: &[[f64; 6]],
        zero_row: usize,
    ) -> Result<Vec<[f64; 6]>, ConfigError> {
        match zero_row.checked_sub(1).and_then(|i| run.get(i)) {
            Some(zero) => Ok(self.apply_run(run, zero)),
            // The row as given, every digit (a count, not a measurement to shorten).
            None => Err(ConfigError::Field {
                field: "zero_row".into(),
                value: zero_row.to_string(),
                expected: format!("must be between 1 and the run's {} rows", run.len()),
            }),
        }
    }

    /// Residuals `y_d − H x_d` of every sample of the cases, per component.
    pub fn residuals(&self, cases: &[LoadCase]) -> Vec<[f64; 6]> {
        residuals(&self.h, cases)
    }

    /// Root mean square of the residuals of each component over every sample of the cases,
    /// `√(Σ r_i² / n)` in load units (0 when there is no sample).
    pub fn residual_rms(&self, cases: &[LoadCase]) -> [f64; 6] {
        let r = self.residuals(cases);
        let n = r.len().max(1) as f64;
        std::array::from_fn(|c| (r.iter().map(|r| r[c] * r[c]).sum::<f64>() / n).sqrt())
    }
}

fn apply(h: &Matrix6<f64>, x: &[f64; 6], x0: &[f64; 6], y0: &[f64; 6]) -> [f64; 6] {
    std::array::from_fn(|i| y0[i] + (0..6).map(|j| h[(i, j)] * (x[j] - x0[j])).sum::<f64>())
}

/// Residuals `y_d − H x_d` of every sample of the cases, per component.
pub fn residuals(h: &Matrix6<f64>, cases: &[LoadCase]) -> Vec<[f64; 6]> {
    cases
        .iter()
        .flat_map(|c| {
            c.loads.iter().zip(&c.voltages).map(move |(y, x)| {
                let p = apply(h, x, &c.zero_voltages, &c.zero_loads);
                std::array::from_fn(|i| y[i] - p[i])
            })
        })
        .collect()
}

/// The thesis's procedure for a channel that was off during part of the calibration (module
/// docs): `without` are the load cases recorded with channel `missing` (0..6, 5 for the yaw
/// moment N) off — its voltage there is ignored —, `with` the cases recorded with it on.
///
/// Refused: `missing ≥ 6`, too few samples in either group, first-group voltages that do not
/// span the five directions, and a vanishing `C` (the missing channel does not respond to its
/// own load in the last set).
pub fn calibrate_with_missing_channel(
    without: &[LoadCase],
    with: &[LoadCase],
    missing: usize,
) -> Result<PartialCalibration, DaqError> {
    if missing >= 6 {
        return Err(DaqError::Calibration(format!(
            "missing channel {missing} does not exist: channels are 0..=5 ({})",
            BALANCE_COMPONENTS.join(" ")
        )));
    }
    let others: Vec<usize> = (0..6).filter(|&i| i != missing).collect();
    let (x1, y1) = stack(without)?;
    let (x2, y2) = stack(with)?;
    if x1.nrows() < 6 || x2.nrows() < 2 {
        return Err(DaqError::Calibration(format!(
            "{} samples with the channel off and {} with it on are too few (at least 6 and 2)",
            x1.nrows(),
            x2.nrows()
        )));
    }
    let cols = |m: &DMatrix<f64>, idx: &[usize]| {
        DMatrix::from_fn(m.nrows(), idx.len(), |r, c| m[(r, idx[c])])
    };
    // Step 1: [B C] from the last sets: y_m on all six voltages (minimum norm if rank < 6).
    let ym2 = cols(&y2, &[missing]);
    let (bc, step1_rank, _) = lstsq(&x2, &ym2, 1e-8);
    let c = bc[(missing, 0)];
    if c.abs() < 1e-300 || !c.is_finite() {
        return Err(DaqError::Calibration(format!(
            "the missing channel's own coefficient C = {c:e}: its voltage does not respond to its load {} in the last load set",
            BALANCE_COMPONENTS[missing]
        )));
    }
    // Step 2: H5 from the first sets, ignoring the missing voltage.
    let x5_1 = cols(&x1, &others);
    let y5_1 = cols(&y1, &others);
    let (h5t, rank5, s5) = lstsq(&x5_1, &y5_1, RCOND);
    if rank5 < 5 {
        return Err(DaqError::Calibration(format!(
            "with channel {} off the voltages span only {rank5} of 5 directions (singular values {})",
            BALANCE_COMPONENTS[missing],
            fmt_values(&s5)
        )));
    }
    // Step 3: A from the last sets, on the reconstructed missing voltage M = (y_m − B x5)/C.
    let x5_2 = cols(&x2, &others);
    let y5_2 = cols(&y2, &others);
    let b: Vec<f64> = others.iter().map(|&j| bc[(j, 0)]).collect();
    let m = DMatrix::from_fn(x2.nrows(), 1, |r, _| {
        (ym2[(r, 0)] - (0..5).map(|k| b[k] * x5_2[(r, k)]).sum::<f64>()) / c
    });
    let rest = &y5_2 - &x5_2 * &h5t;
    let (a, _, _) = lstsq(&m, &rest, RCOND);
    let mut h = Matrix6::zeros();
    for (r, &i) in others.iter().enumerate() {
        for (k, &j) in others.iter().enumerate() {
            h[(i, j)] = h5t[(k, r)];
        }
        h[(i, missing)] = a[(0, r)];
        h[(missing, i)] = b[r];
    }
    h[(missing, missing)] = c;
    // Residuals: the five on the first sets (missing voltage unknown there, A·x_m left out),
    // all six on the last sets.
    let mut ss = [0.0; 6];
    let mut count = [0usize; 6];
    for r in 0..x1.nrows() {
        for (k, &i) in others.iter().enumerate() {
            let p: f64 = (0..5).map(|q| h5t[(q, k)] * x5_1[(r, q)]).sum();
            ss[i] += (y1[(r, i)] - p).powi(2);
            count[i] += 1;
        }
    }
    for r in 0..x2.nrows() {
        for i in 0..6 {
            let p: f64 = (0..6).map(|j| h[(i, j)] * x2[(r, j)]).sum();
            ss[i] += (y2[(r, i)] - p).powi(2);
            count[i] += 1;
        }
    }
    Ok(PartialCalibration {
        h,
        step1_rank,
        residual_rms: std::array::from_fn(|i| (ss[i] / count[i].max(1) as f64).sqrt()),
    })
}

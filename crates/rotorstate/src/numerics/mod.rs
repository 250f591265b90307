//! Small numerical building blocks shared by the domain modules: Gauss–Legendre quadrature,
//! piecewise-linear tables, a bounded SVD, the limits on counts a user may ask for and the SIMD
//! dispatch ([`simd`]).

pub mod simd;

use nalgebra::{ComplexField, DMatrix, Dyn, SVD};
use thiserror::Error;

/// Implicit-shift QR iterations allowed to an SVD per singular value (it needs about two; a
/// matrix that takes more than a hundred has non-finite or pathological entries).
pub const SVD_ITERATIONS_PER_VALUE: usize = 100;

/// The singular value decomposition of `m` (singular values in descending order), or `None`
/// when an entry is not finite or the iteration does not converge within
/// [`SVD_ITERATIONS_PER_VALUE`] iterations per singular value. nalgebra's `svd` and
/// `singular_values` iterate without bound, forever on a NaN; every SVD of the library goes
/// through here instead.
pub fn bounded_svd<T: ComplexField<RealField = f64>>(
    m: &DMatrix<T>,
    compute_u: bool,
    compute_v: bool,
) -> Option<SVD<T, Dyn, Dyn>> {
    if m.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let max_iterations = SVD_ITERATIONS_PER_VALUE * m.nrows().min(m.ncols()).max(1);
    m.clone()
        .try_svd(compute_u, compute_v, f64::EPSILON, max_iterations)
}

/// Least record, in revolutions, from which periodic or harmonic quantities (harmonics per
/// revolution, periodic coefficients, estimates and their errors, spillover amplitudes) are
/// computed: a revolution for the estimators' transients (their poles sit near 1/rev) and a
/// whole revolution to fit harmonics over. Shorter records leave the harmonics unidentifiable
/// (a fit over a fraction of a revolution cannot tell cos nψ from sin nψ).
pub const MIN_REVOLUTIONS: f64 = 2.0;

/// A record too short for a periodic quantity.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("{what} needs a record of at least {min} revolutions, but the azimuth spans {revolutions:.4} revolutions ({samples} samples)")]
pub struct ShortRecord {
    /// What was to be computed.
    pub what: String,
    /// Revolutions the record spans, `(ψ_last − ψ_first)/2π`.
    pub revolutions: f64,
    /// Samples.
    pub samples: usize,
    /// [`MIN_REVOLUTIONS`].
    pub min: f64,
}

/// The revolutions an azimuth record (rad, wrapped or not) spans — the sum of its sample-to-sample
/// increments taken in `(−π, π]` over 2π — refused below [`MIN_REVOLUTIONS`].
///
/// # Errors
/// [`ShortRecord`] naming `what`.
pub fn check_revolutions(azimuth: &[f64], what: &str) -> Result<f64, ShortRecord> {
    use std::f64::consts::{PI, TAU};
    let turned: f64 = azimuth
        .windows(2)
        .map(|w| {
            let d = (w[1] - w[0]).rem_euclid(TAU);
            if d > PI {
                d - TAU
            } else {
                d
            }
        })
        .sum();
    let revolutions = turned.abs() / TAU;
    if revolutions >= MIN_REVOLUTIONS {
        Ok(revolutions)
    } else {
        Err(ShortRecord {
            what: what.to_string(),
            revolutions: if revolutions.is_finite() {
                revolutions
            } else {
                0.0
            },
            samples: azimuth.len(),
            min: MIN_REVOLUTIONS,
        })
    }
}

/// Subtract the mean `x̄ = Σ xᵢ / n` from every sample in place and return `x̄` (in the unit of
/// the samples; 0 for an empty slice) — removing a signal's operating point before a linear
/// fit (docs/model.md §6), as MATLAB's `detrend(x, 0)`.
pub fn remove_mean(x: &mut [f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    for v in x.iter_mut() {
        *v -= mean;
    }
    mean
}

/// Largest number of harmonics (n/rev lines, harmonics of a fit, of an objective or of a filter's
/// error report) any computation accepts. The blade models carry a handful of modes below
/// 10/rev; a thousand harmonics bound the work (and the output) far above anything meaningful.
pub const MAX_HARMONICS: usize = 1000;

/// A count a user asked for is outside what the computation accepts.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[error("{field} = {value} must be {}{why}", range_text(*.min, *.max))]
pub struct CountError {
    /// The option or field (`harmonics`, `--per-rev`).
    pub field: String,
    /// The value given.
    pub value: usize,
    /// Smallest accepted.
    pub min: usize,
    /// Largest accepted.
    pub max: usize,
    /// Why the bound (may be empty; starts with `: ` otherwise).
    pub why: String,
}

fn range_text(min: usize, max: usize) -> String {
    if max == usize::MAX {
        format!("at least {min}")
    } else {
        format!("between {min} and {max}")
    }
}

/// Check `value` of `field` against `min..=max` (`max = usize::MAX`: no upper bound).
///
/// # Errors
/// [`CountError`] naming the field, the value and the range.
pub fn check_count(field: &str, value: usize, min: usize, max: usize) -> Result<usize, CountError> {
    if (min..=max).contains(&value) {
        Ok(value)
    } else {
        Err(CountError {
            field: field.to_string(),
            value,
            min,
            max,
            why: String::new(),
        })
    }
}

/// Check a number of harmonics `1..=`[`MAX_HARMONICS`].
///
/// # Errors
/// [`CountError`] naming the field.
pub fn check_harmonics(field: &str, value: usize) -> Result<usize, CountError> {
    check_count(field, value, 1, MAX_HARMONICS).map_err(|mut e| {
        e.why = if value == 0 {
            ": with none there is nothing to compute".into()
        } else {
            format!(": the limit bounds the work (MAX_HARMONICS = {MAX_HARMONICS})")
        };
        e
    })
}

/// Gauss–Legendre nodes and weights on `[-1, 1]` for `n` points (Golub–Welsch would be overkill:
/// Newton iteration on `P_n` from the Chebyshev guess, exact to rounding for `n ≤ 100`).
///
/// # Panics
/// If `n == 0`.
#[track_caller]
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    assert!(n > 0, "gauss_legendre needs at least one point");
    let mut nodes = vec![0.0; n];
    let mut weights = vec![0.0; n];
    for i in 0..n.div_ceil(2) {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let (p, d) = legendre(n, x);
            dp = d;
            let dx = p / d;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let (_, d) = legendre(n, x);
        if d != 0.0 {
            dp = d;
        }
        nodes[i] = -x;
        nodes[n - 1 - i] = x;
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        weights[i] = w;
        weights[n - 1 - i] = w;
    }
    (nodes, weights)
}

/// Legendre polynomial `P_n(x)` and its derivative by the three-term recurrence.
fn legendre(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    if n == 0 {
        return (1.0, 0.0);
    }
    for k in 2..=n {
        let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
        p0 = p1;
        p1 = p2;
    }
    let d = n as f64 * (x * p1 - p0) / (x * x - 1.0);
    (p1, d)
}

/// Integrate `f` over `[a, b]` with a composite Gauss–Legendre rule: `panels` equal panels of
/// `nodes.len()` points each, nodes and weights from [`gauss_legendre`].
pub fn integrate(
    a: f64,
    b: f64,
    panels: usize,
    rule: &(Vec<f64>, Vec<f64>),
    mut f: impl FnMut(f64) -> f64,
) -> f64 {
    let h = (b - a) / panels as f64;
    let mut sum = 0.0;
    for p in 0..panels {
        let mid = a + (p as f64 + 0.5) * h;
        for (x, w) in rule.0.iter().zip(&rule.1) {
            sum += w * f(mid + 0.5 * h * x);
        }
    }
    0.5 * h * sum
}

/// A piecewise-linear table `y(x)` with strictly increasing `x`; constant beyond the ends.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearTable {
    x: Vec<f64>,
    y: Vec<f64>,
}

impl LinearTable {
    /// A table from points; the caller has checked that `x` is strictly increasing and the
    /// lengths agree.
    ///
    /// # Panics
    /// If the lengths differ or the table is empty.
    #[track_caller]
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Self {
        assert!(
            !x.is_empty() && x.len() == y.len(),
            "LinearTable needs equal, non-empty x and y"
        );
        LinearTable { x, y }
    }
    /// A constant table.
    pub fn constant(y: f64) -> Self {
        LinearTable {
            x: vec![0.0],
            y: vec![y],
        }
    }
    /// Interpolated value at `x`.
    pub fn at(&self, x: f64) -> f64 {
        let n = self.x.len();
        if n == 1 || x <= self.x[0] {
            return self.y[0];
        }
        if x >= self.x[n - 1] {
            return self.y[n - 1];
        }
        let i = self.x.partition_point(|&xi| xi <= x) - 1;
        let t = (x - self.x[i]) / (self.x[i + 1] - self.x[i]);
        self.y[i] + t * (self.y[i + 1] - self.y[i])
    }
    /// Breakpoints.
    pub fn x(&self) -> &[f64] {
        &self.x
    }
    /// Values at the breakpoints.
    pub fn y(&self) -> &[f64] {
        &self.y
    }
    /// Whether the table is a single constant.
    pub fn is_constant(&self) -> bool {
        self.y.iter().all(|&v| (v - self.y[0]).abs() <= 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn remove_mean_leaves_a_zero_mean_signal_and_returns_the_mean() {
        // Worked by hand: (1 + 2 + 3 + 6)/4 = 3.
        let mut x = [1.0, 2.0, 3.0, 6.0];
        assert_relative_eq!(remove_mean(&mut x), 3.0, epsilon = 1e-15);
        for (got, want) in x.iter().zip([-2.0, -1.0, 0.0, 3.0]) {
            assert_relative_eq!(*got, want, epsilon = 1e-15);
        }
        assert_relative_eq!(remove_mean(&mut []), 0.0);
    }

    #[test]
    fn bounded_svd_refuses_non_finite_entries_instead_of_spinning() {
        // nalgebra's `singular_values` never returns on this matrix.
        let m = DMatrix::from_row_slice(2, 2, &[1.0, f64::NAN, 0.0, 1.0]);
        assert!(bounded_svd(&m, false, false).is_none());
        let m = DMatrix::from_row_slice(2, 2, &[f64::INFINITY, 1.0, 0.0, 1.0]);
        assert!(bounded_svd(&m, false, false).is_none());
        // Singular values of [[3, 0], [4, 5]]: √45 and √5 (σ₁σ₂ = |det| = 15, σ₁² + σ₂² = 50).
        let m = DMatrix::from_row_slice(2, 2, &[3.0, 0.0, 4.0, 5.0]);
        let sv = bounded_svd(&m, false, false).unwrap().singular_values;
        assert_relative_eq!(sv[0], 45f64.sqrt(), max_relative = 1e-14);
        assert_relative_eq!(sv[1], 5f64.sqrt(), max_relative = 1e-14);
    }

    #[test]
    fn records_shorter_than_two_revolutions_are_refused() {
        // 4 samples at 0.02 rad: 0.0095 revolutions.
        let psi: Vec<f64> = (0..4).map(|i| 0.02 * i as f64).collect();
        let e = check_revolutions(&psi, "the periodic coefficients").unwrap_err();
        assert_relative_eq!(e.revolutions, 0.06 / std::f64::consts::TAU);
        assert!(e.to_string().starts_with(
            "the periodic coefficients needs a record of at least 2 revolutions, but the azimuth spans 0.0095 revolutions (4 samples)"
        ), "{e}");
        // 2.02 revolutions, unwrapped or wrapped to [0, 2π).
        let psi: Vec<f64> = (0..=101)
            .map(|i| 0.04 * std::f64::consts::PI * i as f64)
            .collect();
        assert_relative_eq!(
            check_revolutions(&psi, "x").unwrap(),
            2.02,
            max_relative = 1e-12
        );
        let wrapped: Vec<f64> = psi
            .iter()
            .map(|p| p.rem_euclid(std::f64::consts::TAU))
            .collect();
        assert_relative_eq!(
            check_revolutions(&wrapped, "x").unwrap(),
            2.02,
            max_relative = 1e-12
        );
    }

    #[test]
    fn harmonic_counts_are_bounded_with_the_field_named() {
        assert_eq!(check_harmonics("harmonics", 8), Ok(8));
        let e = check_harmonics("--harmonics", 100_000_000).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("--harmonics = 100000000 must be between 1 and 1000"),
            "{e}"
        );
        let e = check_harmonics("harmonics", 0).unwrap_err();
        assert!(e.to_string().contains("nothing to compute"), "{e}");
    }

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        for n in 1..12 {
            let rule = gauss_legendre(n);
            // Exact for degree 2n − 1: ∫_0^2 x^(2n−1) dx = 2^(2n)/(2n).
            let deg = 2 * n - 1;
            let exact = 2f64.powi(deg as i32 + 1) / (deg as f64 + 1.0);
            assert_relative_eq!(
                integrate(0.0, 2.0, 1, &rule, |x| x.powi(deg as i32)),
                exact,
                max_relative = 1e-13
            );
        }
        // Five-point weights from Abramowitz & Stegun table 25.4.
        let (x, w) = gauss_legendre(5);
        assert_relative_eq!(x[4], 0.906_179_845_938_664, epsilon = 1e-15);
        assert_relative_eq!(w[4], 0.236_926_885_056_189, epsilon = 1e-15);
        assert_relative_eq!(w[2], 0.568_888_888_888_889, epsilon = 1e-15);
    }

    #[test]
    fn linear_table_interpolates_and_holds_ends() {
        let t = LinearTable::new(vec![0.0, 1.0, 3.0], vec![1.0, 3.0, 7.0]);
        assert_relative_eq!(t.at(0.5), 2.0);
        assert_relative_eq!(t.at(2.0), 5.0);
        assert_relative_eq!(t.at(-1.0), 1.0);
        assert_relative_eq!(t.at(4.0), 7.0);
    }
}

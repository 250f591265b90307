//! Mode-shape polynomial fitting with the thesis's F-test order selection, and OpenFAST
//! ElastoDyn coefficient sets (docs/model.md §1.4).
//!
//! Shapes are fitted as functions of the span fraction `ξ = (r − e)/(R − e)` (docs/model.md §0, the
//! convention of [`ModeShape`] polynomials and of ElastoDyn's `BlFract`), with powers from 2
//! upward — no constant or linear term, as for a cantilever:
//! `η(ξ) = Σ_{p=2..P} c_p ξ^p`. The least-squares problem is solved by Householder QR of the
//! design matrix (never the normal equations, whose condition number is the square).

use super::shape::{ModeShape, ShapeCurve};
use super::BladeError;

/// Critical value of the F statistic below which the thesis stops raising the order.
pub const THESIS_CRITICAL_F: f64 = 4.7;

/// The powers of an OpenFAST ElastoDyn mode-shape polynomial: `x², …, x⁶`.
pub const ELASTODYN_POWERS: [i32; 5] = [2, 3, 4, 5, 6];

/// Highest power of `ξ` a shape fit may use: powers above 12 are nearly collinear on `[0, 1]`
/// (the design matrix turns rank deficient), and no measured shape needs them.
pub const MAX_POWER: i32 = 12;

/// Options of [`fit_shape`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// Lowest power (default 2), `0..=`[`MAX_POWER`].
    pub first_power: i32,
    /// Highest power tried (default 8), `first_power..=`[`MAX_POWER`]; also limited by the
    /// number of points.
    pub max_power: i32,
    /// Critical F value (default [`THESIS_CRITICAL_F`] = 4.7).
    pub critical_f: f64,
}

impl FitOptions {
    /// Check the options: `0 ≤ first_power ≤ max_power ≤ `[`MAX_POWER`], a finite positive
    /// critical F.
    ///
    /// # Errors
    /// [`BladeError::Fit`] naming the option (`first_power`, `max_power`, `critical F`).
    pub fn check(&self) -> Result<(), BladeError> {
        if !(0..=MAX_POWER).contains(&self.first_power) {
            return Err(fit_error(format!(
                "first_power = {} must be between 0 and {MAX_POWER}",
                self.first_power
            )));
        }
        if !(self.first_power..=MAX_POWER).contains(&self.max_power) {
            return Err(fit_error(format!(
                "max_power = {} must be between first_power = {} and {MAX_POWER}",
                self.max_power, self.first_power
            )));
        }
        if !(self.critical_f.is_finite() && self.critical_f > 0.0) {
            return Err(fit_error(format!(
                "critical F = {} must be finite and > 0",
                self.critical_f
            )));
        }
        Ok(())
    }
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            first_power: 2,
            max_power: 8,
            critical_f: THESIS_CRITICAL_F,
        }
    }
}

/// One row of the order-selection table.
#[derive(Debug, Clone, PartialEq)]
pub struct FitStep {
    /// Highest power `P` of this fit.
    pub order: i32,
    /// Number of coefficients `n` (`P − first_power + 1`).
    pub coefficients: usize,
    /// Residual sum of squares `V_n = Σ (η_i − η̂(ξ_i))²`.
    pub residual_sum_squares: f64,
    /// `F = ((V_{n−1} − V_n)/V_n) · (N − n)/1` against the previous row (docs/model.md §1.4); `None`
    /// for the first row. Infinite when `V_n = 0` with `V_{n−1} > 0`.
    pub f_statistic: Option<f64>,
}

/// A polynomial shape fit and its order-selection table.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeFit {
    /// Powers of the selected fit, ascending.
    pub powers: Vec<i32>,
    /// Their coefficients `c_p`.
    pub coefficients: Vec<f64>,
    /// Selected order (highest power).
    pub order: i32,
    /// Number of points `N`.
    pub points: usize,
    /// Every order tried, lowest first; the last row is the one whose F fell below the critical
    /// value (not selected) unless the highest order was reached.
    pub table: Vec<FitStep>,
}

impl ShapeFit {
    /// The fitted shape on a blade with root `e` and radius `R` (m).
    pub fn shape(&self, root: f64, radius: f64) -> ModeShape {
        ModeShape::new(
            ShapeCurve::Polynomial {
                powers: self.powers.clone(),
                coefficients: self.coefficients.clone(),
            },
            root,
            radius,
        )
    }

    /// `η̂(ξ)`.
    pub fn eval(&self, xi: f64) -> f64 {
        self.powers
            .iter()
            .zip(&self.coefficients)
            .map(|(&p, c)| c * xi.powi(p))
            .sum()
    }
}

fn fit_error(reason: impl Into<String>) -> BladeError {
    BladeError::Fit {
        reason: reason.into(),
    }
}

/// Check fitting data: equal lengths, at least `min_points`, finite, `ξ` strictly increasing.
fn check_points(xi: &[f64], eta: &[f64], min_points: usize) -> Result<(), BladeError> {
    if xi.len() != eta.len() {
        return Err(fit_error(format!(
            "{} span fractions but {} shape values: they must pair up",
            xi.len(),
            eta.len()
        )));
    }
    if xi.len() < min_points {
        return Err(fit_error(format!(
            "{} points is too few: at least {min_points} are needed",
            xi.len()
        )));
    }
    for (i, (&x, &y)) in xi.iter().zip(eta).enumerate() {
        if !x.is_finite() || !y.is_finite() {
            return Err(fit_error(format!(
                "point {} (ξ = {x}, η = {y}) must be finite",
                i + 1
            )));
        }
        if !(0.0..=1.0).contains(&x) {
            return Err(fit_error(format!(
                "point {} has ξ = {x}: span fractions run from 0 at the root to 1 at the tip",
                i + 1
            )));
        }
        if i > 0 && x <= xi[i - 1] {
            return Err(fit_error(format!(
                "ξ[{}] = {x} must be greater than ξ[{}] = {}: span fractions must be increasing",
                i + 1,
                i,
                xi[i - 1]
            )));
        }
    }
    Ok(())
}

/// Least-squares coefficients of `η ≈ Σ c_p ξ^p` over `powers`, by Householder QR of the
/// design matrix `A_ip = ξ_i^p`: `c = R⁻¹ Qᵀ η`. Returns the coefficients and the residual sum
/// of squares `V = ‖η − A c‖²`.
///
/// # Errors
/// [`BladeError::Fit`] for fewer points than powers, non-finite data, `ξ` outside `[0, 1]` or
/// not increasing, a rank-deficient design (e.g. every `ξ = 0`), or a fit that is not finite.
pub fn least_squares_polynomial(
    xi: &[f64],
    eta: &[f64],
    powers: &[i32],
) -> Result<(Vec<f64>, f64), BladeError> {
    check_points(xi, eta, powers.len().max(1))?;
    let a = nalgebra::DMatrix::from_fn(xi.len(), powers.len(), |i, j| xi[i].powi(powers[j]));
    let y = nalgebra::DVector::from_column_slice(eta);
    let qr = a.clone().qr();
    let r = qr.r();
    let biggest = (0..powers.len())
        .map(|i| r[(i, i)].abs())
        .fold(0.0, f64::max);
    if (0..powers.len()).any(|i| r[(i, i)].abs() <= 1e-12 * biggest) || biggest <= 0.0 {
        return Err(fit_error(format!(
            "the design matrix of powers {powers:?} is rank deficient at these span fractions"
        )));
    }
    let qty = qr.q().transpose() * &y;
    let c = r
        .solve_upper_triangular(&qty)
        .ok_or_else(|| fit_error("the triangular factor of the design matrix is singular"))?;
    let v = (&y - &a * &c).norm_squared();
    let c: Vec<f64> = c.iter().copied().collect();
    if !(v.is_finite() && c.iter().all(|x| x.is_finite())) {
        return Err(fit_error(format!(
            "the fit with powers {powers:?} is not finite (coefficients {c:?}, residual sum of squares {v:e}): the shape values are too large for f64 squares; express η in a larger unit"
        )));
    }
    Ok((c, v))
}

/// Fit `η(ξ)` with powers `first_power..=P`, raising `P` while the F-test of the thesis
/// (docs/model.md §1.4) finds the extra coefficient significant:
/// `F = ((V_n1 − V_n2)/V_n2) · (N − n2)/(n2 − n1)` with `n2 = n1 + 1`; the order stops at `n1`
/// when `F < critical_f`. The highest order is `max_power`, and at most `N − 1` coefficients.
/// A shape that changes sign `k` times between its stations (values within
/// [`SIGN_CHANGE_FLOOR`] of the largest magnitude not counted) is fitted with `k + 1`
/// coefficients at the least (Descartes' rule of signs), the F-test deciding only above that.
///
/// # Errors
/// [`BladeError::Fit`] for fewer than 3 points, non-finite values, non-increasing `ξ`, options
/// out of range ([`FitOptions::check`]), a shape that is zero everywhere, a shape with more
/// sign changes than the admissible coefficients can follow, or a rank-deficient design.
pub fn fit_shape(xi: &[f64], eta: &[f64], options: &FitOptions) -> Result<ShapeFit, BladeError> {
    check_points(xi, eta, 3)?;
    options.check()?;
    if eta.iter().all(|&y| y == 0.0) {
        return Err(fit_error(format!(
            "every one of the {} shape values η is 0: a mode shape must move somewhere",
            eta.len()
        )));
    }
    let n_points = xi.len();
    let max_coefficients =
        ((options.max_power - options.first_power + 1) as usize).min(n_points - 1);
    // A polynomial of n powers has at most n − 1 positive roots (Descartes' rule of signs),
    // so a shape that changes sign k times between the stations needs k + 1 coefficients at
    // the least: below that the F-test is not asked (a mode with a node is never fitted by ξ²).
    let changes = sign_changes(eta);
    let min_coefficients = changes + 1;
    if min_coefficients > max_coefficients {
        return Err(fit_error(format!(
            "the shape changes sign {changes} times between the stations, which needs at least {min_coefficients} coefficients, but {n_points} points and powers {}..{} allow at most {max_coefficients}",
            options.first_power, options.max_power
        )));
    }
    let mut table = Vec::new();
    let mut best: Option<(Vec<i32>, Vec<f64>)> = None;
    let mut previous_v = f64::NAN;
    for n in 1..=max_coefficients {
        let powers: Vec<i32> = (0..n as i32).map(|i| options.first_power + i).collect();
        let (c, v) = least_squares_polynomial(xi, eta, &powers)?;
        let f = if n == 1 {
            None
        } else if v > 0.0 {
            Some(((previous_v - v) / v) * (n_points - n) as f64)
        } else if previous_v > 0.0 {
            Some(f64::INFINITY)
        } else {
            Some(0.0)
        };
        table.push(FitStep {
            order: *powers.last().unwrap_or(&options.first_power),
            coefficients: n,
            residual_sum_squares: v,
            f_statistic: f,
        });
        if let Some(f) = f {
            if n > min_coefficients && f < options.critical_f {
                break;
            }
        }
        best = Some((powers, c));
        previous_v = v;
    }
    let (powers, coefficients) =
        best.ok_or_else(|| fit_error("no fit could be made (no admissible order)"))?;
    Ok(ShapeFit {
        order: *powers.last().unwrap_or(&options.first_power),
        powers,
        coefficients,
        points: n_points,
        table,
    })
}

/// Values of a shape within this fraction of its largest magnitude count as zero in
/// [`sign_changes`]: measurement noise near the root or at a node flips their sign.
pub const SIGN_CHANGE_FLOOR: f64 = 0.05;

/// The number of sign changes along `eta`, values within [`SIGN_CHANGE_FLOOR`] of the largest
/// magnitude skipped.
fn sign_changes(eta: &[f64]) -> usize {
    let floor = SIGN_CHANGE_FLOOR * eta.iter().fold(0.0_f64, |m, y| m.max(y.abs()));
    let mut signs = eta.iter().filter(|&&y| y.abs() > floor).map(|&y| y > 0.0);
    let Some(mut last) = signs.next() else {
        return 0;
    };
    let mut changes = 0;
    for s in signs {
        if s != last {
            changes += 1;
            last = s;
        }
    }
    changes
}

/// OpenFAST ElastoDyn coefficients of a shape given at points: the least-squares fit over
/// `x², …, x⁶` ([`ELASTODYN_POWERS`], `x = ξ`), rescaled to sum to 1 (ElastoDyn's
/// normalisation `η(1) = 1`, docs/model.md §0).
///
/// # Errors
/// [`BladeError::Fit`] for fewer than 5 points, bad data (as [`least_squares_polynomial`]), or
/// a fit whose tip value `Σ c_p` vanishes (it cannot be scaled to 1).
pub fn elastodyn_coefficients(xi: &[f64], eta: &[f64]) -> Result<[f64; 5], BladeError> {
    let (c, _) = least_squares_polynomial(xi, eta, &ELASTODYN_POWERS)?;
    let sum: f64 = c.iter().sum();
    let size: f64 = c.iter().map(|v| v.abs()).sum();
    if !(sum.abs() > 1e-10 * size) {
        return Err(fit_error(format!(
            "the fitted tip value Σc = {sum:e} is zero: the coefficients cannot be scaled to sum to 1"
        )));
    }
    Ok(std::array::from_fn(|i| c[i] / sum))
}

/// ElastoDyn coefficients of a [`ModeShape`], sampled at `samples` equally spaced `ξ` in
/// `[0, 1]` (see [`elastodyn_coefficients`]).
///
/// # Errors
/// [`BladeError::Fit`] for fewer than 6 samples or as [`elastodyn_coefficients`].
pub fn elastodyn_coefficients_of(
    shape: &ModeShape,
    samples: usize,
) -> Result<[f64; 5], BladeError> {
    if samples < 6 {
        return Err(fit_error(format!(
            "{samples} samples is too few for the 5 ElastoDyn coefficients: at least 6 are needed"
        )));
    }
    let xi: Vec<f64> = (0..samples)
        .map(|i| i as f64 / (samples - 1) as f64)
        .collect();
    let eta: Vec<f64> = xi.iter().map(|&x| shape.eval_span(x)[0]).collect();
    elastodyn_coefficients(&xi, &eta)
}

/// The five lines of an ElastoDyn blade file for one mode, e.g. `name = "BldFl1Sh"`,
/// `title = "Flap mode 1"`:
///
/// ```text
///     0.062200   BldFl1Sh(2) - Flap mode 1, coeff of x^2
///     1.725400   BldFl1Sh(3) -            , coeff of x^3
/// ```
pub fn elastodyn_lines(name: &str, title: &str, coefficients: &[f64; 5]) -> String {
    let blank = " ".repeat(title.chars().count());
    let mut out = String::new();
    for (i, (c, p)) in coefficients.iter().zip(ELASTODYN_POWERS).enumerate() {
        let t = if i == 0 { title } else { blank.as_str() };
        out.push_str(&format!("{c:12.6}   {name}({p}) - {t}, coeff of x^{p}\n"));
    }
    out
}

/// The blade `modes` with every elastic shape replaced by its least-squares polynomial fit with
/// `powers` of `ξ` on `points` uniform stations from root to tip, rescaled to the original tip
/// value (so the modal coordinate keeps its meaning: `η(R) = 1` for elastic modes,
/// `(R − e)/R` for a flap mode). This is the paper's
/// robustness case (§VIII, docs/model.md §1.4): a filter designed with approximate low-order shapes.
/// Frequencies, masses and damping are kept (only the shapes the estimator inverts change).
///
/// # Errors
/// [`BladeError::Fit`] as [`least_squares_polynomial`], or when a fitted tip value vanishes.
pub fn approximate_modes(
    modes: &super::BladeModes,
    powers: &[i32],
    points: usize,
) -> Result<super::BladeModes, BladeError> {
    let n = points.max(powers.len() + 1);
    let xi: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
    let mut out = modes.clone();
    for m in out.modes.iter_mut() {
        let eta: Vec<f64> = xi.iter().map(|&x| m.shape.eval_span(x)[0]).collect();
        let (c, _) = least_squares_polynomial(&xi, &eta, powers)?;
        let tip: f64 = c.iter().sum();
        if !(tip.abs() > 1e-12) {
            return Err(fit_error(format!(
                "the fitted tip value Σc = {tip:e} is zero: the shape cannot be scaled"
            )));
        }
        m.shape = ModeShape::new(
            ShapeCurve::Polynomial {
                powers: powers.to_vec(),
                coefficients: c.iter().map(|v| v * eta[n - 1] / tip).collect(),
            },
            modes.root,
            modes.radius,
        );
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    /// Noise standard deviation on shapes of unit tip value.
    const NOISE: f64 = 0.003;

    fn sample(shape: impl Fn(f64) -> f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let noise = Normal::new(0.0, NOISE).unwrap();
        let xi: Vec<f64> = (1..=20).map(|i| i as f64 / 20.0).collect();
        let eta = xi
            .iter()
            .map(|&x| shape(x) + noise.sample(&mut rng))
            .collect();
        (xi, eta)
    }

    #[test]
    fn least_squares_recovers_an_exact_polynomial() {
        let xi: Vec<f64> = (0..9).map(|i| i as f64 / 8.0).collect();
        let eta: Vec<f64> = xi
            .iter()
            .map(|x| 0.3 * x * x - 1.1 * x.powi(3) + 1.8 * x.powi(5))
            .collect();
        let (c, v) = least_squares_polynomial(&xi, &eta, &[2, 3, 4, 5]).unwrap();
        for (got, want) in crate::testing::zip_eq(&c, [0.3, -1.1, 0.0, 1.8]) {
            assert_relative_eq!(*got, want, epsilon = 1e-11);
        }
        assert!(v < 1e-24);
    }

    /// F-test on a cubic-like shape `0.4ξ² + 0.6ξ³` and a quartic-like one
    /// `1.6ξ² − 1.5ξ³ + 0.9ξ⁴` with Gaussian noise σ = 0.003: over ten seeds, the cubic order
    /// is chosen at least 8 times and never a lower one (a 4.7 critical value lets an extra
    /// coefficient through in roughly 5% of cases).
    #[test]
    fn a_shape_with_a_node_is_never_fitted_by_xi_squared_alone() {
        // Mode 2 measured at four stations, negative inboard of a node and 1 at the tip. The
        // plain F-test stops at one coefficient (V₁ = 1.172, V₂ = 0.625: F = 1.75 < 4.7) and
        // gives η = 0.789 ξ², positive everywhere — the 0.806 ξ² of issue #13. One sign change
        // asks for two coefficients at the least; the third is then significant (V₃ = 0.0055:
        // F = 113). Reference: numpy.linalg.lstsq on powers 2, 3, 4 gives
        // [−19.82095731, 48.18090556, −27.36351876] (printed to 8 decimals, so 1e-7).
        let xi = [0.25, 0.5, 0.75, 1.0];
        let eta = [-0.65, -0.6, 0.5, 1.0];
        let fit = fit_shape(&xi, &eta, &FitOptions::default()).unwrap();
        assert_eq!(fit.powers, vec![2, 3, 4]);
        for (c, r) in fit
            .coefficients
            .iter()
            .zip([-19.82095731, 48.18090556, -27.36351876])
        {
            assert!((c - r).abs() < 1e-7, "{c} against numpy {r}");
        }
        assert!(fit.eval(0.25) < 0.0 && fit.eval(1.0) > 0.0);
        // Three sign changes at four stations need four coefficients: more than N − 1.
        let e = fit_shape(&xi, &[-0.3, 0.1, -0.2, 1.0], &FitOptions::default()).unwrap_err();
        assert!(e.to_string().contains("changes sign 3 times"), "{e}");
    }

    #[test]
    fn f_test_picks_order_three_and_four() {
        for (shape, order) in [
            (
                Box::new(|x: f64| 0.4 * x * x + 0.6 * x.powi(3)) as Box<dyn Fn(f64) -> f64>,
                3,
            ),
            (
                Box::new(|x: f64| 1.6 * x * x - 1.5 * x.powi(3) + 0.9 * x.powi(4)),
                4,
            ),
        ] {
            let mut right = 0;
            for seed in 1..=10 {
                let (xi, eta) = sample(&shape, seed);
                let fit = fit_shape(&xi, &eta, &FitOptions::default()).unwrap();
                assert!(
                    fit.order >= order,
                    "seed {seed}: order {} < {order}",
                    fit.order
                );
                if fit.order == order {
                    right += 1;
                }
                // The table: one row per order tried, F missing only on the first.
                assert!(fit.table[0].f_statistic.is_none());
                assert!(fit.table[1..].iter().all(|s| s.f_statistic.is_some()));
            }
            assert!(right >= 8, "order {order} chosen {right}/10 times");
        }
    }

    #[test]
    fn f_statistic_follows_the_thesis_formula() {
        let (xi, eta) = sample(|x| 0.4 * x * x + 0.6 * x.powi(3), 7);
        let fit = fit_shape(&xi, &eta, &FitOptions::default()).unwrap();
        let (v1, v2) = (
            fit.table[0].residual_sum_squares,
            fit.table[1].residual_sum_squares,
        );
        let n = xi.len() as f64;
        assert_relative_eq!(
            fit.table[1].f_statistic.unwrap(),
            (v1 - v2) / v2 * (n - 2.0) / 1.0,
            max_relative = 1e-12
        );
        // A huge critical value stops at the first order.
        let strict = FitOptions {
            critical_f: 1e30,
            ..FitOptions::default()
        };
        assert_eq!(fit_shape(&xi, &eta, &strict).unwrap().order, 2);
    }

    #[test]
    fn elastodyn_coefficients_sum_to_one_and_reproduce_the_shape() {
        // η = 2ξ² − ξ³ + 0.5ξ⁶ has tip value 1.5; ElastoDyn scales it to 1.
        let xi: Vec<f64> = (0..=15).map(|i| i as f64 / 15.0).collect();
        let eta: Vec<f64> = xi
            .iter()
            .map(|x| 2.0 * x * x - x.powi(3) + 0.5 * x.powi(6))
            .collect();
        let c = elastodyn_coefficients(&xi, &eta).unwrap();
        assert_relative_eq!(c.iter().sum::<f64>(), 1.0, epsilon = 1e-12);
        for (got, want) in crate::testing::zip_eq(&c, [2.0, -1.0, 0.0, 0.0, 0.5]) {
            assert_relative_eq!(*got, want / 1.5, epsilon = 1e-9);
        }
        let shape = ModeShape::new(
            ShapeCurve::Polynomial {
                powers: vec![2, 3, 5],
                coefficients: vec![0.0335, 3.925, -4.914],
            },
            0.0,
            1.0,
        );
        let c = elastodyn_coefficients_of(&shape, 30).unwrap();
        assert_relative_eq!(c.iter().sum::<f64>(), 1.0, epsilon = 1e-12);
        let text = elastodyn_lines("BldFl1Sh", "Flap mode 1", &c);
        assert_eq!(text.lines().count(), 5);
        assert!(text
            .lines()
            .next()
            .unwrap()
            .contains("BldFl1Sh(2) - Flap mode 1, coeff of x^2"));
        assert!(text
            .lines()
            .nth(4)
            .unwrap()
            .ends_with("BldFl1Sh(6) -            , coeff of x^6"));
    }

    #[test]
    fn bad_data_are_errors_naming_the_problem() {
        let msg = |r: Result<ShapeFit, BladeError>| r.unwrap_err().to_string();
        assert_eq!(
            msg(fit_shape(&[0.1, 0.5], &[0.01, 0.2], &FitOptions::default())),
            "shape fit: 2 points is too few: at least 3 are needed"
        );
        assert_eq!(
            msg(fit_shape(&[0.1, 0.5, 0.5], &[0.01, 0.2, 0.3], &FitOptions::default())),
            "shape fit: ξ[3] = 0.5 must be greater than ξ[2] = 0.5: span fractions must be increasing"
        );
        assert_eq!(
            msg(fit_shape(
                &[0.1, 0.5, 0.9],
                &[0.01, f64::NAN, 0.3],
                &FitOptions::default()
            )),
            "shape fit: point 2 (ξ = 0.5, η = NaN) must be finite"
        );
        assert_eq!(
            msg(fit_shape(
                &[0.1, 0.5, 0.9],
                &[0.01, 0.2],
                &FitOptions::default()
            )),
            "shape fit: 3 span fractions but 2 shape values: they must pair up"
        );
        // A shape whose tip does not move cannot be scaled to sum to 1.
        let xi: Vec<f64> = (0..=10).map(|i| i as f64 / 10.0).collect();
        let eta: Vec<f64> = xi.iter().map(|x| x * x - x.powi(3)).collect();
        assert!(matches!(
            elastodyn_coefficients(&xi, &eta),
            Err(BladeError::Fit { .. })
        ));
        assert!(matches!(
            elastodyn_coefficients(&xi[..4], &eta[..4]),
            Err(BladeError::Fit { .. })
        ));
    }

    #[test]
    fn a_zero_shape_and_powers_beyond_the_limit_are_refused() {
        let xi: Vec<f64> = (1..=6).map(|i| i as f64 / 6.0).collect();
        assert_eq!(
            fit_shape(&xi, &[0.0; 6], &FitOptions::default())
                .unwrap_err()
                .to_string(),
            "shape fit: every one of the 6 shape values η is 0: a mode shape must move somewhere"
        );
        let eta: Vec<f64> = xi.iter().map(|x| x * x).collect();
        let with = |first_power, max_power| FitOptions {
            first_power,
            max_power,
            ..FitOptions::default()
        };
        let msg = |o: FitOptions| fit_shape(&xi, &eta, &o).unwrap_err().to_string();
        assert_eq!(
            msg(with(2, i32::MAX)),
            "shape fit: max_power = 2147483647 must be between first_power = 2 and 12"
        );
        assert_eq!(
            msg(with(2, 1)),
            "shape fit: max_power = 1 must be between first_power = 2 and 12"
        );
        assert_eq!(
            msg(with(-3, 8)),
            "shape fit: first_power = -3 must be between 0 and 12"
        );
        // The limit itself is allowed.
        assert!(fit_shape(&xi, &eta, &with(2, MAX_POWER)).is_ok());
    }

    #[test]
    fn span_fractions_outside_the_blade_are_refused() {
        // ξ = 1e40 made ξ⁸ overflow and the coefficients NaN/−inf, printed ready to paste.
        let err = fit_shape(&[0.1, 0.5, 1e40], &[0.01, 0.2, 1.0], &FitOptions::default())
            .unwrap_err()
            .to_string();
        assert_eq!(
            err,
            "shape fit: point 3 has ξ = 10000000000000000000000000000000000000000: span fractions run from 0 at the root to 1 at the tip"
        );
        assert!(fit_shape(&[-0.1, 0.5, 1.0], &[0.01, 0.2, 1.0], &FitOptions::default()).is_err());
    }

    #[test]
    fn a_fit_whose_residual_overflows_is_an_error_not_nan() {
        // η ~ 1e300: the residual sum of squares overflowed to inf and the F statistic became
        // NaN, printed as a selected order. A shape of moderate size fits exactly (in the basis).
        let xi: Vec<f64> = (1..=6).map(|i| i as f64 / 6.0).collect();
        let shape = |scale: f64| -> Vec<f64> {
            xi.iter()
                .map(|x| scale * (0.5 * x * x + 0.25 * x.powi(3) + 0.1 * x.powi(5)))
                .collect()
        };
        let err = least_squares_polynomial(&xi, &shape(1e300), &[2, 3])
            .unwrap_err()
            .to_string();
        assert!(err.contains("is not finite"), "{err}");
        let (c, _) = least_squares_polynomial(&xi, &shape(1e3), &[2, 3, 5]).unwrap();
        assert_relative_eq!(c[0], 500.0, max_relative = 1e-10);
        assert_relative_eq!(c[1], 250.0, max_relative = 1e-10);
        assert_relative_eq!(c[2], 100.0, max_relative = 1e-10);
    }

    #[test]
    fn approximate_modes_keep_the_tip_value_and_are_exact_for_shapes_in_the_basis() {
        let blade = crate::testing::bl_blade(3);
        // bl_blade's shapes are odd polynomials up to ξ^5: powers 1..5 reproduce them exactly,
        // powers 1, 2 do not.
        let exact = approximate_modes(&blade, &[1, 2, 3, 4, 5], 41).unwrap();
        let rough = approximate_modes(&blade, &[1, 2], 41).unwrap();
        for j in 0..3 {
            let tip = blade.modes[j].shape.eval_span(1.0)[0];
            assert_relative_eq!(
                rough.modes[j].shape.eval_span(1.0)[0],
                tip,
                max_relative = 1e-12
            );
            for xi in [0.1, 0.37, 0.8] {
                let t = blade.modes[j].shape.eval_span(xi)[0];
                assert_relative_eq!(exact.modes[j].shape.eval_span(xi)[0], t, epsilon = 1e-10);
            }
        }
        let worst = (0..=20)
            .map(|i| {
                let xi = i as f64 / 20.0;
                (rough.modes[2].shape.eval_span(xi)[0] - blade.modes[2].shape.eval_span(xi)[0])
                    .abs()
            })
            .fold(0.0, f64::max);
        assert!(
            worst > 0.05,
            "a two-term fit of the second bending mode is not exact: {worst}"
        );
    }
}

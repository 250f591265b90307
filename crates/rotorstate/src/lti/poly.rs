//! Polynomials in `q⁻¹`: roots, products, evaluation, stability reflection and the direct-form
//! filter `y = (B/A) x` (scipy.signal.lfilter's convention).

use super::LtiError;
use nalgebra::DMatrix;
use num_complex::Complex64;

fn check_poly(name: &str, p: &[f64]) -> Result<(), LtiError> {
    for (index, &value) in p.iter().enumerate() {
        if !value.is_finite() {
            return Err(LtiError::NotFinite {
                name: name.to_string(),
                index,
                value,
            });
        }
    }
    match p.first() {
        Some(&v) if v != 0.0 => Ok(()),
        Some(&value) => Err(LtiError::LeadingCoefficient {
            name: name.to_string(),
            value,
        }),
        None => Err(LtiError::LeadingCoefficient {
            name: name.to_string(),
            value: f64::NAN,
        }),
    }
}

/// Roots of `p_0 zⁿ + p_1 zⁿ⁻¹ + … + p_n` (equivalently the zeros in `z` of
/// `P(q⁻¹) = p_0 + … + p_n q⁻ⁿ`), as the eigenvalues of the companion matrix.
///
/// Trailing zero coefficients give roots at `z = 0`. Returns an empty vector for a constant.
///
/// # Errors
/// [`LtiError::LeadingCoefficient`] if `p_0 = 0`, [`LtiError::NotFinite`] for NaN or ∞,
/// [`LtiError::RootsDidNotConverge`] if the Schur iteration fails.
pub fn poly_roots(p: &[f64]) -> Result<Vec<Complex64>, LtiError> {
    check_poly("p", p)?;
    let n = p.len() - 1;
    if n == 0 {
        return Ok(Vec::new());
    }
    let mut c = DMatrix::<f64>::zeros(n, n);
    for j in 0..n {
        c[(0, j)] = -p[j + 1] / p[0];
    }
    for i in 1..n {
        c[(i, i - 1)] = 1.0;
    }
    let schur = nalgebra::linalg::Schur::try_new(c, f64::EPSILON, 10_000)
        .ok_or(LtiError::RootsDidNotConverge { degree: n })?;
    Ok(schur.complex_eigenvalues().iter().copied().collect())
}

/// Monic polynomial `Π (1 − r_i q⁻¹)` with the given roots, returned as real coefficients
/// `[1, p_1, …, p_n]` (imaginary parts, which cancel for conjugate pairs, are dropped).
pub fn poly_from_roots(roots: &[Complex64]) -> Vec<f64> {
    let mut c = vec![Complex64::new(1.0, 0.0)];
    for &r in roots {
        let mut next = vec![Complex64::new(0.0, 0.0); c.len() + 1];
        for (i, &ci) in c.iter().enumerate() {
            next[i] += ci;
            next[i + 1] -= ci * r;
        }
        c = next;
    }
    c.into_iter().map(|z| z.re).collect()
}

/// Product of two polynomials (convolution of the coefficient slices).
pub fn poly_mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    if a.is_empty() || b.is_empty() {
        return Vec::new();
    }
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, &ai) in a.iter().enumerate() {
        for (j, &bj) in b.iter().enumerate() {
            out[i + j] += ai * bj;
        }
    }
    out
}

/// `P(q⁻¹)` evaluated at `q⁻¹ = w`: `Σ p_k w^k` (Horner). For a frequency response use
/// `w = e^{−jωT}`.
pub fn poly_eval_backward(p: &[f64], w: Complex64) -> Complex64 {
    p.iter()
        .rev()
        .fold(Complex64::new(0.0, 0.0), |acc, &c| acc * w + c)
}

/// Reflect the roots of `p` that lie outside the unit circle to `1/r̄` and rebuild the
/// polynomial with the same leading coefficient `p_0` (MATLAB's `fstab`; docs/model.md §6.2).
///
/// `|P(e^{jω})|` changes only by a constant factor (`Π|r_i|` over the reflected roots), so a
/// noise spectrum keeps its shape. Returns the polynomial and how many roots were reflected.
/// Roots within `1e-12` of the circle are pulled to radius `1 − 1e-9`.
///
/// # Errors
/// As [`poly_roots`].
pub fn reflect_unstable_roots(p: &[f64]) -> Result<(Vec<f64>, usize), LtiError> {
    let roots = poly_roots(p)?;
    let mut count = 0;
    let fixed: Vec<Complex64> = roots
        .into_iter()
        .map(|r| {
            let m = r.norm();
            if m > 1.0 {
                count += 1;
                let inv = 1.0 / r.conj();
                if inv.norm() > 1.0 - 1e-9 {
                    inv / inv.norm() * (1.0 - 1e-9)
                } else {
                    inv
                }
            } else {
                r
            }
        })
        .collect();
    if count == 0 {
        return Ok((p.to_vec(), 0));
    }
    let mut out = poly_from_roots(&fixed);
    for c in &mut out {
        *c *= p[0];
    }
    out.resize(p.len(), 0.0);
    Ok((out, count))
}

/// Direct-form II transposed filter `a_0 y(t) = Σ b_k x(t−k) − Σ_{k≥1} a_k y(t−k)` from rest,
/// exactly as `scipy.signal.lfilter(b, a, x)`.
///
/// # Errors
/// [`LtiError::LeadingCoefficient`] if `a[0]` is zero, [`LtiError::NotFinite`] for NaN in
/// `a` or `b`.
pub fn filter(b: &[f64], a: &[f64], x: &[f64]) -> Result<Vec<f64>, LtiError> {
    let mut y = vec![0.0; x.len()];
    let mut z = vec![0.0; b.len().max(a.len())];
    filter_into(b, a, x, &mut y, &mut z)?;
    Ok(y)
}

/// [`filter`] writing into `y`, with caller-provided state `z` (length at least
/// `max(len b, len a)`, zeroed here), so it does not allocate.
///
/// # Errors
/// As [`filter`].
///
/// # Panics
/// If `y.len() != x.len()` or `z` is too short.
#[track_caller]
pub fn filter_into(
    b: &[f64],
    a: &[f64],
    x: &[f64],
    y: &mut [f64],
    z: &mut [f64],
) -> Result<(), LtiError> {
    let n = b.len().max(a.len());
    z.iter_mut().take(n).for_each(|v| *v = 0.0);
    filter_continue(b, a, x, y, z)
}

/// [`filter_into`] continuing from the state `z` a previous call left (scipy's `zi`/`zf`): a
/// signal filtered piece by piece, each piece with the state of the one before, gives exactly
/// the output of filtering it whole.
///
/// # Errors
/// As [`filter`].
///
/// # Panics
/// As [`filter_into`].
#[track_caller]
pub fn filter_continue(
    b: &[f64],
    a: &[f64],
    x: &[f64],
    y: &mut [f64],
    z: &mut [f64],
) -> Result<(), LtiError> {
    check_poly("a", a)?;
    for (index, &value) in b.iter().enumerate() {
        if !value.is_finite() {
            return Err(LtiError::NotFinite {
                name: "b".to_string(),
                index,
                value,
            });
        }
    }
    assert_eq!(y.len(), x.len(), "filter_into: y and x lengths differ");
    let n = b.len().max(a.len());
    assert!(z.len() >= n, "filter_into: state z too short");
    let a0 = a[0];
    // normalised, zero-padded coefficients on the stack for the usual small orders
    const SMALL: usize = 32;
    if n <= SMALL {
        let mut bb = [0.0f64; SMALL];
        let mut aa = [0.0f64; SMALL];
        for (k, v) in b.iter().enumerate() {
            bb[k] = v / a0;
        }
        for (k, v) in a.iter().enumerate() {
            aa[k] = v / a0;
        }
        filter_core(&bb[..n], &aa[..n], x, y, &mut z[..n]);
    } else {
        let bb: Vec<f64> = (0..n).map(|k| b.get(k).map_or(0.0, |v| v / a0)).collect();
        let aa: Vec<f64> = (0..n).map(|k| a.get(k).map_or(0.0, |v| v / a0)).collect();
        filter_core(&bb, &aa, x, y, &mut z[..n]);
    }
    Ok(())
}

/// Direct-form II transposed recursion with normalised coefficients of equal length `n`.
fn filter_core(b: &[f64], a: &[f64], x: &[f64], y: &mut [f64], z: &mut [f64]) {
    let n = b.len();
    if n == 1 {
        for (yi, &xi) in y.iter_mut().zip(x) {
            *yi = b[0] * xi;
        }
        return;
    }
    for (yi, &xi) in y.iter_mut().zip(x) {
        let yt = b[0] * xi + z[0];
        for k in 1..n - 1 {
            z[k - 1] = b[k] * xi - a[k] * yt + z[k];
        }
        z[n - 2] = b[n - 1] * xi - a[n - 1] * yt;
        *yi = yt;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn roots_of_known_quadratic() {
        // (1 − 0.5 q⁻¹)(1 + 0.25 q⁻¹) = 1 − 0.25 q⁻¹ − 0.125 q⁻²
        let mut r: Vec<f64> = poly_roots(&[1.0, -0.25, -0.125])
            .unwrap()
            .iter()
            .map(|z| z.re)
            .collect();
        r.sort_by(f64::total_cmp);
        assert_relative_eq!(r[0], -0.25, epsilon = 1e-14);
        assert_relative_eq!(r[1], 0.5, epsilon = 1e-14);
        let p = poly_from_roots(&[Complex64::new(0.5, 0.0), Complex64::new(-0.25, 0.0)]);
        assert_relative_eq!(p[1], -0.25, epsilon = 1e-15);
        assert_relative_eq!(p[2], -0.125, epsilon = 1e-15);
    }

    #[test]
    fn reflection_moves_root_inside() {
        // root at 2 → 0.5
        let (p, n) = reflect_unstable_roots(&[1.0, -2.0]).unwrap();
        assert_eq!(n, 1);
        assert_relative_eq!(p[1], -0.5, epsilon = 1e-14);
    }

    #[test]
    fn filter_matches_hand_recursion() {
        let x: Vec<f64> = (0..20).map(|k| ((k * 7) % 5) as f64 - 2.0).collect();
        let b = [0.5, 0.2, -0.1];
        let a = [2.0, -0.6, 0.18];
        let y = filter(&b, &a, &x).unwrap();
        let mut yr = vec![0.0; x.len()];
        for t in 0..x.len() {
            let mut s = 0.0;
            for k in 0..3 {
                if t >= k {
                    s += b[k] * x[t - k];
                }
            }
            for k in 1..3 {
                if t >= k {
                    s -= a[k] * yr[t - k];
                }
            }
            yr[t] = s / a[0];
        }
        for (u, v) in crate::testing::zip_eq(&y, &yr) {
            assert_relative_eq!(u, v, epsilon = 1e-14);
        }
    }

    #[test]
    fn zero_leading_coefficient_is_named() {
        let e = filter(&[1.0], &[0.0, 1.0], &[1.0]).unwrap_err();
        assert_eq!(e.to_string(), "a[0] = 0 must be finite and non-zero");
    }
}

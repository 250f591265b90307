//! Numbers in text output: fixed-point in the everyday range, scientific outside it, so that a
//! huge or tiny value never prints as hundreds of digits.

/// `x` with `decimals` digits: fixed-point when `1e-4 ≤ |x| < 1e6` (or `x = 0`), `{:e}` style
/// otherwise; `inf`, `-inf` and `NaN` as Rust writes them.
pub fn num(x: f64, decimals: usize) -> String {
    let a = x.abs();
    if !x.is_finite() || a == 0.0 || (1e-4..1e6).contains(&a) {
        format!("{x:.decimals$}")
    } else {
        format!("{x:.decimals$e}")
    }
}

#[cfg(test)]
mod tests {
    use super::num;

    #[test]
    fn everyday_values_are_fixed_point_and_extremes_scientific() {
        assert_eq!(num(1.38, 4), "1.3800");
        assert_eq!(num(0.0, 3), "0.000");
        assert_eq!(num(-12345.678, 2), "-12345.68");
        assert_eq!(num(1e6, 2), "1.00e6");
        assert_eq!(num(2.5e300, 3), "2.500e300");
        assert_eq!(num(-3e-5, 2), "-3.00e-5");
        assert_eq!(num(f64::INFINITY, 2), "inf");
        assert_eq!(num(f64::NAN, 2), "NaN");
    }
}

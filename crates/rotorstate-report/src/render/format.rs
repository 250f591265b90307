//! The number formats shared by the renderers: text numbers that never print as hundreds of
//! digits, JSON numbers that are never infinite, and the unit conversions a table shows.

use serde_json::Value;

/// `x` with `decimals` digits: fixed-point when `1e-4 ≤ |x| < 1e6` (or `x = 0`), `{:e}` style
/// otherwise (the rule of [`rotorstate::config::units::writes_plainly`]); `inf`, `-inf` and `NaN` as Rust writes them.
pub fn num(x: f64, decimals: usize) -> String {
    if rotorstate::config::units::writes_plainly(x) {
        format!("{x:.decimals$}")
    } else {
        format!("{x:.decimals$e}")
    }
}

/// A number for JSON: `null` when not finite (JSON has no infinity).
pub fn finite(v: f64) -> Value {
    if v.is_finite() {
        serde_json::json!(v)
    } else {
        Value::Null
    }
}

/// An angular speed `omega` (rad/s) in Hz: `ω/2π`.
pub fn hz(omega: f64) -> f64 {
    omega / (2.0 * std::f64::consts::PI)
}

/// An angular speed `omega` (rad/s) in revolutions per minute: `30 ω/π`.
pub fn rpm(omega: f64) -> f64 {
    omega * 30.0 / std::f64::consts::PI
}

/// A complex number as JSON `{"re", "im"}`, each `null` when not finite.
pub fn complex(z: num_complex::Complex64) -> Value {
    serde_json::json!({"re": finite(z.re), "im": finite(z.im)})
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hand-written expectations of the two formats (the rule of [`num`] applied by hand).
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

    /// JSON has no infinity or NaN: both become `null`; 2π rad/s is 1 Hz and 60 rpm.
    #[test]
    fn json_numbers_and_speed_units() {
        assert_eq!(finite(f64::INFINITY), Value::Null);
        assert_eq!(finite(2.5), serde_json::json!(2.5));
        let two_pi = 2.0 * std::f64::consts::PI;
        assert!((hz(two_pi) - 1.0).abs() < 1e-15);
        assert!((rpm(two_pi) - 60.0).abs() < 1e-12);
    }
}

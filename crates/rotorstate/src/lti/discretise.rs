//! Discretisation of a continuous state-space model at a sample time `T`.
//!
//! - [`Discretisation::ZeroOrderHold`]: exact for an input held constant over each sample,
//!   `Φ = e^{AT}`, `Γ = ∫_0^T e^{Aσ} dσ B`, both from one matrix exponential of `[[A, B], [0, 0]] T`.
//! - [`Discretisation::FirstOrderHold`] (triangle hold): exact for an input that is linear between
//!   samples. From `exp([[A, B, 0], [0, 0, I/T], [0, 0, 0]] T) = [[Φ, Γ1, Γ2], …]`,
//!   `x[k+1] = Φ x[k] + (Γ1 − Γ2) u[k] + Γ2 u[k+1]`; with the state `ξ = x − Γ2 u` it is causal:
//!   `ξ[k+1] = Φ ξ[k] + (Φ Γ2 + Γ1 − Γ2) u[k]`, `y = C ξ + (D + C Γ2) u`. For a sinusoid at `ω`
//!   its error relative to the continuous response is `O((ωT)²)` (the triangle's
//!   `sinc²(ωT/2) ≈ 1 − (ωT)²/12` magnitude, no phase lag), against ZOH's `O(ωT)` half-sample lag.
//! - [`Discretisation::Bilinear`]: Tustin, `s = (2/T')(z − 1)/(z + 1)`, with `T' = T` or, pre-warped
//!   at `ω0`, `T' = 2 tan(ω0 T/2)/ω0` so that the discrete response equals the continuous one at
//!   `ω0` exactly (scipy's `cont2discrete(method="bilinear")` form with `α = 1/2`).

use nalgebra::DMatrix;

use super::{DiscreteStateSpace, LtiError, StateSpace};

/// How to discretise (see the module documentation for the formulas and their errors).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub enum Discretisation {
    /// Exact for a piecewise-constant input.
    ZeroOrderHold,
    /// Exact for a piecewise-linear input (the default of the estimators).
    #[default]
    FirstOrderHold,
    /// Tustin; `prewarp` in rad per unit time (`None`: no pre-warping).
    Bilinear {
        /// Frequency at which the discrete response matches the continuous one exactly.
        prewarp: Option<f64>,
    },
}

/// Discretise `sys` at sample time `t` (same time unit as `sys`).
pub fn discretise(
    sys: &StateSpace,
    t: f64,
    method: Discretisation,
) -> Result<DiscreteStateSpace, LtiError> {
    if !(t > 0.0 && t.is_finite()) {
        return Err(LtiError::BadSampleTime { value: t });
    }
    let (n, m) = (sys.states(), sys.inputs());
    match method {
        Discretisation::ZeroOrderHold => {
            let mut big = DMatrix::zeros(n + m, n + m);
            big.view_mut((0, 0), (n, n)).copy_from(&(&sys.a * t));
            big.view_mut((0, n), (n, m)).copy_from(&(&sys.b * t));
            let e = big.exp();
            DiscreteStateSpace::new(
                e.view((0, 0), (n, n)).into_owned(),
                e.view((0, n), (n, m)).into_owned(),
                sys.c.clone(),
                sys.d.clone(),
                t,
            )
        }
        Discretisation::FirstOrderHold => {
            let mut big = DMatrix::zeros(n + 2 * m, n + 2 * m);
            big.view_mut((0, 0), (n, n)).copy_from(&(&sys.a * t));
            big.view_mut((0, n), (n, m)).copy_from(&(&sys.b * t));
            big.view_mut((n, n + m), (m, m))
                .copy_from(&DMatrix::identity(m, m));
            let e = big.exp();
            let phi = e.view((0, 0), (n, n)).into_owned();
            let g1 = e.view((0, n), (n, m)).into_owned();
            let g2 = e.view((0, n + m), (n, m)).into_owned();
            let b = &phi * &g2 + &g1 - &g2;
            let d = &sys.d + &sys.c * &g2;
            DiscreteStateSpace::new(phi, b, sys.c.clone(), d, t)
        }
        Discretisation::Bilinear { prewarp } => {
            let tp = match prewarp {
                None => t,
                Some(w0) => {
                    let nyquist = std::f64::consts::PI / t;
                    if !(w0 > 0.0 && w0 < nyquist) {
                        return Err(LtiError::BadPrewarp {
                            frequency: w0,
                            nyquist,
                        });
                    }
                    2.0 * (w0 * t / 2.0).tan() / w0
                }
            };
            let ima = DMatrix::identity(n, n) - &sys.a * (tp / 2.0);
            let inv = ima
                .try_inverse()
                .ok_or(LtiError::BilinearSingular { pole: 2.0 / tp })?;
            let a = &inv * (DMatrix::identity(n, n) + &sys.a * (tp / 2.0));
            let b = &inv * &sys.b * tp;
            let c = &sys.c * &inv;
            let d = &sys.d + &c * &sys.b * (tp / 2.0);
            DiscreteStateSpace::new(a, b, c, d, t)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use num_complex::Complex64;

    fn first_order(a: f64) -> StateSpace {
        StateSpace::new(
            DMatrix::from_element(1, 1, -a),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::zeros(1, 1),
        )
        .unwrap()
    }

    #[test]
    fn zero_order_hold_of_a_first_order_lag_is_the_textbook_one() {
        // ẋ = −a x + u: Φ = e^{−aT}, Γ = (1 − e^{−aT})/a.
        let (a, t) = (3.0, 0.1);
        let d = discretise(&first_order(a), t, Discretisation::ZeroOrderHold).unwrap();
        assert_relative_eq!(d.a[(0, 0)], (-a * t).exp(), max_relative = 1e-14);
        assert_relative_eq!(
            d.b[(0, 0)],
            (1.0 - (-a * t).exp()) / a,
            max_relative = 1e-13
        );
    }

    #[test]
    fn first_order_hold_is_exact_for_a_ramp() {
        // ẋ = −a x + u with u = t, x(0) = 0: x(t) = t/a − 1/a² + e^{−at}/a².
        let (a, t) = (2.0, 0.05);
        let d = discretise(&first_order(a), t, Discretisation::FirstOrderHold).unwrap();
        let mut r = d.runner();
        let mut y = [0.0];
        for k in 0..=40 {
            let time = k as f64 * t;
            r.step(&[time], &mut y);
            let exact = time / a - 1.0 / (a * a) + (-a * time).exp() / (a * a);
            assert_relative_eq!(y[0], exact, epsilon = 1e-13);
        }
    }

    #[test]
    fn prewarped_bilinear_matches_the_continuous_response_at_the_warping_frequency() {
        let sys = StateSpace::new(
            DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -25.0, -1.0]),
            DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
            DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
            DMatrix::zeros(1, 1),
        )
        .unwrap();
        let (t, w0) = (0.05, 5.0);
        let d = discretise(&sys, t, Discretisation::Bilinear { prewarp: Some(w0) }).unwrap();
        let hc = sys.frequency_response(Complex64::new(0.0, w0))[(0, 0)];
        let hd = d.frequency_response(w0)[(0, 0)];
        assert_relative_eq!(hd.re, hc.re, epsilon = 1e-13, max_relative = 1e-11);
        assert_relative_eq!(hd.im, hc.im, epsilon = 1e-13, max_relative = 1e-11);
        let err = discretise(
            &sys,
            t,
            Discretisation::Bilinear {
                prewarp: Some(100.0),
            },
        )
        .unwrap_err();
        assert_eq!(
            err.to_string(),
            "pre-warping frequency 1.000000e2 rad/s must be positive and below the Nyquist frequency π/T = 6.283185e1 rad/s"
        );
    }
}

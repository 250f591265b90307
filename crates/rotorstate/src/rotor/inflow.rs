//! Uniform inflow from momentum theory (docs/model.md §5): hover `λ = sqrt(C_T/2)`, forward flight
//! Glauert `λ = μ tan α + C_T / (2 sqrt(μ² + λ²))`, `α` the shaft tilt positive forward.

use super::RotorError;

/// Iterations of Newton's method on the Glauert equation before giving up.
pub const INFLOW_MAX_ITERATIONS: usize = 100;
/// Convergence of the inflow ratio (absolute).
pub const INFLOW_TOLERANCE: f64 = 1e-14;

/// The inflow ratio `λ` solving `λ = μ tan α + C_T/(2 sqrt(μ² + λ²))` for a thrust coefficient
/// `ct`, advance ratio `mu` and shaft tilt `alpha` (rad, positive forward), by Newton's method
/// from the hover value. In hover (`μ = 0`) the thrust must be positive.
pub fn glauert_inflow(ct: f64, mu: f64, alpha: f64) -> Result<f64, RotorError> {
    if mu <= 0.0 && ct <= 0.0 {
        return Err(RotorError::Inflow {
            thrust_coefficient: ct,
            reason: "momentum theory needs positive thrust in hover (the collective gives none)"
                .into(),
        });
    }
    let lc = mu * alpha.tan();
    let mut lambda = (ct.abs() / 2.0).sqrt() + lc;
    for _ in 0..INFLOW_MAX_ITERATIONS {
        let root = (mu * mu + lambda * lambda).sqrt();
        let g = lambda - lc - ct / (2.0 * root);
        let dg = 1.0 + ct * lambda / (2.0 * root * root * root);
        let step = g / dg;
        // Damped Newton keeps λ from jumping across λ = 0 when μ is small.
        let step = step.clamp(-0.5 * root.max(1e-6), 0.5 * root.max(1e-6));
        lambda -= step;
        if step.abs() < INFLOW_TOLERANCE {
            return Ok(lambda);
        }
    }
    Err(RotorError::Inflow {
        thrust_coefficient: ct,
        reason: format!("Newton's method did not converge in {INFLOW_MAX_ITERATIONS} iterations"),
    })
}

/// The inflow ratio when the thrust itself depends on it affinely, `C_T(λ) = c0 + c1 λ` (as it
/// does for the steady periodic response of the linear blade model): solves
/// `λ = μ tan α + C_T(λ)/(2 sqrt(μ² + λ²))` by damped Newton iteration. Returns `(λ, C_T)`.
pub fn momentum_inflow(c0: f64, c1: f64, mu: f64, alpha: f64) -> Result<(f64, f64), RotorError> {
    let lc = mu * alpha.tan();
    let mut lambda = glauert_inflow(c0.max(1e-6), mu, alpha)?;
    for _ in 0..INFLOW_MAX_ITERATIONS {
        let ct = c0 + c1 * lambda;
        let root = (mu * mu + lambda * lambda).sqrt().max(1e-12);
        let g = lambda - lc - ct / (2.0 * root);
        let dg = 1.0 - c1 / (2.0 * root) + ct * lambda / (2.0 * root * root * root);
        let step = (g / dg).clamp(-0.5 * root.max(1e-6), 0.5 * root.max(1e-6));
        lambda -= step;
        if step.abs() < INFLOW_TOLERANCE {
            let ct = c0 + c1 * lambda;
            if mu <= 0.0 && ct <= 0.0 {
                break;
            }
            return Ok((lambda, ct));
        }
    }
    Err(RotorError::Inflow {
        thrust_coefficient: c0 + c1 * lambda,
        reason: "no momentum-theory inflow with positive thrust for these controls (raise the collective or give flight.inflow)".into(),
    })
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn hover_inflow_is_sqrt_half_ct_and_forward_flight_satisfies_glauert() {
        assert_relative_eq!(
            glauert_inflow(0.008, 0.0, 0.0).unwrap(),
            (0.004f64).sqrt(),
            max_relative = 1e-12
        );
        let (ct, mu, a) = (0.006, 0.3, 0.08);
        let l = glauert_inflow(ct, mu, a).unwrap();
        assert_relative_eq!(
            l,
            mu * a.tan() + ct / (2.0 * (mu * mu + l * l).sqrt()),
            epsilon = 1e-14
        );
        // High speed: λ_i → C_T/(2μ).
        let l = glauert_inflow(ct, 0.3, 0.0).unwrap();
        assert_relative_eq!(l, ct / 0.6, max_relative = 1e-3);
        assert!(glauert_inflow(-0.001, 0.0, 0.0).is_err());
        // Thrust falling with inflow: C_T = 0.01 − 0.05 λ in hover: λ² = C_T/2.
        let (l, ct) = momentum_inflow(0.01, -0.05, 0.0, 0.0).unwrap();
        assert_relative_eq!(l * l, ct / 2.0, max_relative = 1e-12);
        assert_relative_eq!(ct, 0.01 - 0.05 * l, max_relative = 1e-12);
    }
}

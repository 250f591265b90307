//! The steady periodic response to the pilot controls, the inflow iterated with its thrust, and
//! trim to a thrust coefficient with zero 1/rev flapping (docs/model.md §5).
//!
//! With uniform inflow held constant, every blade is a linear time-periodic system forced by the
//! pitch and the inflow. Its periodic response is found exactly (to the integrator's accuracy) by
//! the monodromy matrix: integrating one revolution from `x_0` gives `x(T) = Φ x_0 + g`, so the
//! periodic start solves `(I − Φ) x_0 = g` (Floquet). Because the response is affine in the
//! inflow ratio and in the controls, the mean thrust is affine in both: momentum inflow needs two
//! periodic solutions, trim four.

use nalgebra::{DMatrix, DVector};

use super::integrator::{Integrator, Stepper};
use super::model::Model;
use super::SimError;
use crate::rotor::{glauert_inflow, momentum_inflow, FlightParams, Inflow};

/// Smallest number of steps per revolution for a periodic solution.
pub const MIN_STEPS_PER_REV: usize = 64;
/// Largest number of steps per revolution for a periodic solution. The steady state integrates
/// `2N + 2` revolutions per periodic solution (`N` modes) and up to 14 solutions for a trim, so
/// the work is about 30 · (2N + 2) · steps: this limit keeps it to seconds. It sets the lowest
/// rotor speed, `Ω_min = 2π / (MAX_STEPS_PER_REV · h)` with the step `h` (the smaller of the
/// output step and `MAX_OMEGA_H / ω_max`).
pub const MAX_STEPS_PER_REV: usize = 1 << 17;
/// Control perturbation for the trim Jacobian, rad (the problem is affine: any size works).
pub const TRIM_PERTURBATION: f64 = 0.01;

/// The periodic response of one blade over one revolution.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicBlade {
    /// State `[q, q̇]` of the blade at `t = 0`.
    pub start: Vec<f64>,
    /// Mean root shear over a revolution, N.
    pub mean_shear: f64,
    /// First-harmonic coefficients of `q_1` against the blade's azimuth, `[q_1c, q_1s]`.
    pub first_harmonic: [f64; 2],
}

/// The steady flight condition a run starts from.
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyState {
    /// Uniform inflow ratio `λ`.
    pub inflow: f64,
    /// Pilot controls `(θ_0, θ_1c, θ_1s)`, rad (trimmed when asked).
    pub controls: [f64; 3],
    /// Thrust coefficient of the periodic response, `b S̄/(ρπR²(ΩR)²)`.
    pub thrust_coefficient: f64,
    /// Periodic state of every blade at `t = 0` (the model's state layout).
    pub start: Vec<f64>,
    /// First-harmonic flapping `[q_1c, q_1s]` of mode 1.
    pub first_harmonic: [f64; 2],
}

fn pitch_of(controls: [f64; 3], psi: f64) -> f64 {
    let (s, c) = psi.sin_cos();
    controls[0] + controls[1] * c + controls[2] * s
}

/// The periodic response of blade `k` to pilot controls `controls` (rad) with inflow `lambda`,
/// integrated with `steps` steps of `method` per revolution.
pub fn periodic_blade(
    model: &Model,
    k: usize,
    controls: [f64; 3],
    lambda: f64,
    method: Integrator,
    steps: usize,
) -> Result<PeriodicBlade, SimError> {
    let m = 2 * model.modes();
    let period = std::f64::consts::TAU / model.rotor_speed();
    let h = period / steps as f64;
    let mut stepper = Stepper::new(method, m);
    let mut misc = model.misc();
    let mut f = |t: f64, x: &[f64], dx: &mut [f64]| {
        let psi = model.blade_azimuth(k, t);
        let theta = pitch_of(controls, psi);
        model.blade_derivative(psi.sin_cos(), x, theta, lambda, &mut misc, dx);
    };
    // One revolution of the (affine) discrete map: x(T) = Φ x(0) + g.
    let mut rev = |x: &mut [f64]| {
        for i in 0..steps {
            stepper.step(i as f64 * h, h, x, &mut f);
        }
    };
    let mut g = vec![0.0; m];
    rev(&mut g);
    let mut a = DMatrix::<f64>::identity(m, m);
    for i in 0..m {
        let mut x = vec![0.0; m];
        x[i] = 1.0;
        rev(&mut x);
        for r in 0..m {
            a[(r, i)] -= x[r] - g[r];
        }
    }
    let x0 = a
        .lu()
        .solve(&DVector::from_column_slice(&g))
        .filter(|v| v.iter().all(|x| x.is_finite()))
        .ok_or(SimError::NoPeriodicResponse { blade: k + 1 })?;
    let start: Vec<f64> = x0.iter().copied().collect();
    // One more revolution from the periodic start, averaging the shear and the 1/rev flapping.
    let mut x = start.clone();
    let mut misc2 = model.misc();
    let mut qdd = vec![0.0; model.modes()];
    let (mut shear, mut c1, mut s1) = (0.0, 0.0, 0.0);
    for i in 0..steps {
        let t = i as f64 * h;
        let psi = model.blade_azimuth(k, t);
        let theta = pitch_of(controls, psi);
        let (s, _) = model.blade_output(psi.sin_cos(), &x, theta, lambda, &mut misc2, &mut qdd);
        shear += s;
        c1 += x[0] * psi.cos();
        s1 += x[0] * psi.sin();
        stepper.step(t, h, &mut x, &mut f);
    }
    let n = steps as f64;
    Ok(PeriodicBlade {
        start,
        mean_shear: shear / n,
        first_harmonic: [2.0 * c1 / n, 2.0 * s1 / n],
    })
}

/// Steps per revolution for a step no longer than `max_step` (s): when the revolution is a
/// whole number of such steps, exactly that number, so that the periodic start is periodic for
/// the run's own discretisation too.
///
/// # Errors
/// [`SimError::TooSlow`] when that is more than [`MAX_STEPS_PER_REV`] (checked in floating
/// point, before any conversion or allocation).
pub fn steps_per_rev(model: &Model, max_step: f64) -> Result<usize, SimError> {
    let period = std::f64::consts::TAU / model.rotor_speed();
    let steps = (period / max_step - 1e-9).ceil();
    if !(steps <= MAX_STEPS_PER_REV as f64) {
        let min_speed = std::f64::consts::TAU / (MAX_STEPS_PER_REV as f64 * max_step);
        return Err(SimError::TooSlow {
            speed: model.rotor_speed(),
            period,
            steps,
            step_ms: max_step * 1e3,
            limit: MAX_STEPS_PER_REV,
            min_speed,
            min_rpm: min_speed * 30.0 / std::f64::consts::PI,
        });
    }
    Ok((steps as usize).max(MIN_STEPS_PER_REV))
}

/// The steady condition: inflow (given, or momentum theory iterated with the periodic thrust),
/// controls (as given, or trimmed to `flight.thrust_coefficient` with zero 1/rev flapping of
/// mode 1), and the periodic start of every blade. `rho` is the air density (kg/m³).
pub fn steady_state(
    model: &Model,
    flight: &FlightParams,
    rho: f64,
    method: Integrator,
    max_step: f64,
) -> Result<SteadyState, SimError> {
    let steps = steps_per_rev(model, max_step)?;
    let r = model.radius();
    let ct_scale = model.blades() as f64
        / (rho * std::f64::consts::PI * r * r * (model.rotor_speed() * r).powi(2));
    let mu = flight.advance_ratio;
    let ct_of = |controls: [f64; 3], lambda: f64| -> Result<(f64, [f64; 2]), SimError> {
        let p = periodic_blade(model, 0, controls, lambda, method, steps)?;
        Ok((p.mean_shear * ct_scale, p.first_harmonic))
    };
    let mut controls = [flight.collective, flight.cyclic_cos, flight.cyclic_sin];
    let inflow = match (flight.inflow, flight.thrust_coefficient) {
        (Inflow::Given(l), _) => l,
        (Inflow::Momentum, Some(target)) => glauert_inflow(target, mu, flight.shaft_tilt)?,
        (Inflow::Momentum, None) => {
            let probe = 0.05;
            let (c0, _) = ct_of(controls, 0.0)?;
            let (cp, _) = ct_of(controls, probe)?;
            momentum_inflow(c0, (cp - c0) / probe, mu, flight.shaft_tilt)?.0
        }
    };
    if let Some(target) = flight.thrust_coefficient {
        // Residuals r(u) = [C_T − target, q_1c, q_1s], affine in u: Newton converges in one
        // step; a second removes rounding.
        for _ in 0..2 {
            let residual = |u: [f64; 3]| -> Result<[f64; 3], SimError> {
                let (ct, h) = ct_of(u, inflow)?;
                Ok([ct - target, h[0], h[1]])
            };
            let r0 = residual(controls)?;
            let mut jac = DMatrix::<f64>::zeros(3, 3);
            for i in 0..3 {
                let mut u = controls;
                u[i] += TRIM_PERTURBATION;
                let ri = residual(u)?;
                for row in 0..3 {
                    jac[(row, i)] = (ri[row] - r0[row]) / TRIM_PERTURBATION;
                }
            }
            let du = jac
                .lu()
                .solve(&DVector::from_column_slice(&r0))
                .filter(|v| v.iter().all(|x| x.is_finite()))
                .ok_or(SimError::Trim {
                    reason: "the controls cannot change thrust and 1/rev flapping independently"
                        .into(),
                })?;
            for i in 0..3 {
                controls[i] -= du[i];
            }
        }
        if controls
            .iter()
            .any(|c| c.abs() > std::f64::consts::FRAC_PI_4)
        {
            return Err(SimError::Trim {
                reason: format!(
                    "the trimmed controls θ_0 = {:.2}°, θ_1c = {:.2}°, θ_1s = {:.2}° exceed ±45°",
                    controls[0].to_degrees(),
                    controls[1].to_degrees(),
                    controls[2].to_degrees()
                ),
            });
        }
    }
    let mut start = Vec::with_capacity(model.state_len());
    let mut thrust = 0.0;
    let mut first_harmonic = [0.0; 2];
    for k in 0..model.blades() {
        let p = periodic_blade(model, k, controls, inflow, method, steps)?;
        start.extend_from_slice(&p.start);
        thrust += p.mean_shear;
        if k == 0 {
            first_harmonic = p.first_harmonic;
        }
    }
    Ok(SteadyState {
        inflow,
        controls,
        thrust_coefficient: thrust * ct_scale / model.blades() as f64,
        start,
        first_harmonic,
    })
}

//! The numbers `rotorstate blade` shows of a configuration at a rotor speed: the blade's modes,
//! the design numbers and, from the steady periodic response of the configured flight condition,
//! the thrust and the ideal hover power (docs/model.md §1.5, §5).

use std::f64::consts::PI;

use super::Setup;
use crate::blade::design::ThrustNumbers;
use crate::blade::fit::elastodyn_coefficients_of;
use crate::blade::{BladeError, BladeModes, DesignNumbers};
use crate::sim::{SimError, Simulation, SteadyState};

/// Points along the span at which a mode shape is sampled for its ElastoDyn fit.
const ELASTODYN_POINTS: usize = 41;

/// The flight condition's numbers: the steady periodic response and the thrust it gives.
#[derive(Debug, Clone, PartialEq)]
pub struct FlightNumbers {
    /// The steady periodic response (inflow `λ`, controls, `C_T`).
    pub steady: SteadyState,
    /// Thrust `T = C_T ρ π R² (ΩR)²`, N (docs/model.md §1.5).
    pub thrust: f64,
    /// `C_T`, `C_T/σ` and the ideal hover power of that thrust.
    pub numbers: ThrustNumbers,
}

/// A configuration's blade and rotor numbers at one rotor speed.
#[derive(Debug)]
pub struct BladeSummary {
    /// The configuration with the rotor at the speed asked for.
    pub setup: Setup,
    /// The blade's modes at that speed.
    pub modes: BladeModes,
    /// Lock number, solidity, tip speed, frequency ratios (docs/model.md §1.5).
    pub design: DesignNumbers,
    /// Each mode's OpenFAST ElastoDyn coefficients (x² … x⁶ summing to 1), `None` for a mode
    /// whose tip value is zero.
    pub elastodyn: Vec<Option<[f64; 5]>>,
    /// The flight condition's thrust numbers, or why the condition has no steady solution (no
    /// collective, say).
    pub flight: Result<FlightNumbers, SimError>,
}

/// The [`BladeSummary`] of `setup` at rotor speed `omega` (rad/s).
///
/// # Errors
/// As [`crate::blade::Blade::modes_at`] at `omega`; a flight condition without a steady
/// solution is not an error (it is [`BladeSummary::flight`]).
pub fn blade_summary(setup: &Setup, omega: f64) -> Result<BladeSummary, BladeError> {
    let modes = setup.blade.modes_at(omega)?;
    let at_speed = Setup {
        rotor: setup.rotor.with_speed(omega),
        ..setup.clone()
    };
    let design = DesignNumbers::from_setup(&at_speed)?;
    let flight = Simulation::new(&at_speed).map(|sim| {
        let steady = sim.steady().clone();
        let thrust = steady.thrust_coefficient
            * at_speed.air_density
            * PI
            * at_speed.rotor.radius().powi(2)
            * design.tip_speed.powi(2);
        let numbers = design.with_thrust(thrust);
        FlightNumbers {
            steady,
            thrust,
            numbers,
        }
    });
    let elastodyn = modes
        .modes
        .iter()
        .map(|m| elastodyn_coefficients_of(&m.shape, ELASTODYN_POINTS).ok())
        .collect();
    Ok(BladeSummary {
        setup: at_speed,
        modes,
        design,
        elastodyn,
        flight,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{merged_toml, Config, PRESETS};
    use approx::assert_relative_eq;

    /// In hover with momentum inflow, `λ = √(C_T/2)` and the ideal hover power is the
    /// induced power `T v_i = T λ ΩR` (momentum theory, docs/model.md §5, §1.5); the summary is
    /// at the speed asked for.
    #[test]
    fn hover_thrust_and_power_obey_momentum_theory() {
        let text = PRESETS.iter().find(|p| p.0 == "prdl").unwrap().2;
        let hover = merged_toml(text, &["flight.advance_ratio=0.0".into()]).unwrap();
        let setup = Config::from_toml(&hover).unwrap().check().unwrap();
        let omega = 1.1 * setup.rotor.speed();
        let s = blade_summary(&setup, omega).unwrap();
        assert_relative_eq!(s.setup.rotor.speed(), omega);
        assert_relative_eq!(s.design.tip_speed, omega * setup.rotor.radius());
        let f = s.flight.as_ref().unwrap();
        assert!(f.thrust > 0.0);
        assert_relative_eq!(
            f.steady.inflow,
            (f.numbers.thrust_coefficient / 2.0).sqrt(),
            max_relative = 1e-8
        );
        assert_relative_eq!(
            f.numbers.hover_power,
            f.thrust * f.steady.inflow * s.design.tip_speed,
            max_relative = 1e-8
        );
        assert_eq!(s.elastodyn.len(), s.modes.count());
    }
}

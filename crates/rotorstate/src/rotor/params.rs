//! The `[rotor]`, `[air]` and `[flight]` configuration sections and their checked parameters.

use serde::Deserialize;

use crate::config::units::{Angle, Density, Length, Rate};
use crate::config::{field, ConfigError};

/// The `[rotor]` section.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RotorConfig {
    /// Number of blades `b`.
    pub blades: Option<usize>,
    /// Rotor radius `R`, m.
    pub radius: Option<Length>,
    /// Flap hinge offset or point of fixity `e`, m (from the rotation axis).
    pub hinge_offset: Option<Length>,
    /// Aerodynamic root cut-out `r0 ≥ e`, m (default `e`).
    pub root_cutout: Option<Length>,
    /// Blade chord `c`, m.
    pub chord: Option<Length>,
    /// Lift-curve slope `a`, 1/rad (default 5.73).
    pub lift_slope: Option<f64>,
    /// Linear twist `θ_tw` from the rotation axis to the tip (`θ = θ_0 + θ_tw r/R`), rad (default 0).
    pub twist: Option<Angle>,
    /// Rotor speed `Ω` (`"27 rad/s"`, `"480 rpm"`, `"4.05 Hz"`), rad/s.
    pub speed: Option<Rate>,
}

/// Checked rotor geometry and speed, SI.
#[derive(Debug, Clone, PartialEq)]
pub struct RotorParams {
    blades: usize,
    radius: f64,
    hinge_offset: f64,
    root_cutout: f64,
    chord: f64,
    lift_slope: f64,
    twist: f64,
    speed: f64,
}

fn required<T: Clone>(v: &Option<T>, name: &str, what: &str) -> Result<T, ConfigError> {
    v.clone()
        .ok_or_else(|| field(name, "(missing)", format!("must be given ({what})")))
}

impl RotorConfig {
    /// Check every field: `b ≥ 1`, `R > 0`, `0 ≤ e < R`, `e ≤ r0 < R`, `c > 0`, `a > 0`, `Ω > 0`.
    pub fn check(&self) -> Result<RotorParams, ConfigError> {
        let blades = required(&self.blades, "rotor.blades", "number of blades")?;
        if !(1..=12).contains(&blades) {
            return Err(field("rotor.blades", blades, "must be between 1 and 12"));
        }
        let radius = required(
            &self.radius,
            "rotor.radius",
            "a length such as 8.0 or \"2 ft\"",
        )?;
        if !(radius.value() > 0.0 && radius.value().is_finite()) {
            return Err(field("rotor.radius", radius.written(), "must be > 0"));
        }
        let r = radius.value();
        let e = self.hinge_offset.clone().unwrap_or_else(|| Length::si(0.0));
        if !(e.value() >= 0.0) {
            return Err(field("rotor.hinge_offset", e.written(), "must be ≥ 0"));
        }
        if e.value() >= r {
            return Err(field(
                "rotor.hinge_offset",
                e.written(),
                format!("must be smaller than rotor.radius = {}", radius.written()),
            ));
        }
        let r0 = self.root_cutout.clone().unwrap_or_else(|| e.clone());
        if r0.value() < e.value() || r0.value() >= r || !r0.value().is_finite() {
            return Err(field(
                "rotor.root_cutout",
                r0.written(),
                format!(
                    "must be at least rotor.hinge_offset = {} and smaller than rotor.radius = {}",
                    e.written(),
                    radius.written()
                ),
            ));
        }
        let chord = required(&self.chord, "rotor.chord", "a length")?;
        if !(chord.value() > 0.0 && chord.value() < r) {
            return Err(field(
                "rotor.chord",
                chord.written(),
                format!(
                    "must be > 0 and smaller than rotor.radius = {}",
                    radius.written()
                ),
            ));
        }
        let lift_slope = self.lift_slope.unwrap_or(5.73);
        if !(lift_slope > 0.0 && lift_slope < 20.0) {
            return Err(field(
                "rotor.lift_slope",
                lift_slope,
                "must be in (0, 20) 1/rad",
            ));
        }
        let twist = self.twist.clone().map(|t| t.value()).unwrap_or(0.0);
        if !(twist.abs() < std::f64::consts::FRAC_PI_2) {
            return Err(field("rotor.twist", twist, "must be within ±90 deg"));
        }
        let speed = required(
            &self.speed,
            "rotor.speed",
            "e.g. \"27 rad/s\", \"480 rpm\" or \"4.05 Hz\"",
        )?;
        if !(speed.value() > 0.0 && speed.value().is_finite()) {
            return Err(field("rotor.speed", speed.written(), "must be > 0"));
        }
        Ok(RotorParams {
            blades,
            radius: r,
            hinge_offset: e.value(),
            root_cutout: r0.value(),
            chord: chord.value(),
            lift_slope,
            twist,
            speed: speed.value(),
        })
    }
}

impl RotorParams {
    /// Number of blades `b`.
    pub fn blades(&self) -> usize {
        self.blades
    }
    /// Rotor radius `R`, m.
    pub fn radius(&self) -> f64 {
        self.radius
    }
    /// Hinge offset or point of fixity `e`, m.
    pub fn hinge_offset(&self) -> f64 {
        self.hinge_offset
    }
    /// Aerodynamic root cut-out `r0`, m.
    pub fn root_cutout(&self) -> f64 {
        self.root_cutout
    }
    /// Chord `c`, m.
    pub fn chord(&self) -> f64 {
        self.chord
    }
    /// Lift-curve slope `a`, 1/rad.
    pub fn lift_slope(&self) -> f64 {
        self.lift_slope
    }
    /// Linear twist `θ_tw`, rad.
    pub fn twist(&self) -> f64 {
        self.twist
    }
    /// Rotor speed `Ω`, rad/s.
    pub fn speed(&self) -> f64 {
        self.speed
    }
    /// The same rotor at another speed (rad/s, > 0, checked by the caller).
    pub fn with_speed(&self, speed: f64) -> RotorParams {
        RotorParams {
            speed,
            ..self.clone()
        }
    }
    /// Solidity `σ = b c / (π R)` (docs/model.md §1.5).
    pub fn solidity(&self) -> f64 {
        self.blades as f64 * self.chord / (std::f64::consts::PI * self.radius)
    }
}

/// The `[air]` section.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct AirConfig {
    /// Air density `ρ`, kg/m³ (default 1.225, ISA sea level).
    pub density: Option<Density>,
}

impl AirConfig {
    /// Checked air density `ρ`, kg/m³.
    pub fn check(&self) -> Result<f64, ConfigError> {
        let rho = self.density.clone().map(|d| d.value()).unwrap_or(1.225);
        if !(rho > 0.0 && rho < 100.0) {
            return Err(field("air.density", rho, "must be in (0, 100) kg/m³"));
        }
        Ok(rho)
    }
}

/// Inflow model: a given uniform inflow ratio or momentum theory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Inflow {
    /// Uniform inflow ratio `λ` (positive down through the disc), dimensionless.
    Given(f64),
    /// Momentum theory: hover `λ = sqrt(C_T/2)`, forward flight Glauert, iterated with thrust.
    Momentum,
}

/// The `[flight]` section.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct FlightConfig {
    /// Advance ratio `μ = V cos α / (ΩR)` (default 0, hover).
    pub advance_ratio: Option<f64>,
    /// Collective pitch `θ_0` at the rotation axis, rad.
    pub collective: Option<Angle>,
    /// Lateral cyclic `θ_1c` (coefficient of `cos ψ`), rad.
    pub cyclic_cos: Option<Angle>,
    /// Longitudinal cyclic `θ_1s` (coefficient of `sin ψ`), rad.
    pub cyclic_sin: Option<Angle>,
    /// `"momentum"` (default) or a uniform inflow ratio `λ`.
    pub inflow: Option<toml::Value>,
    /// Shaft (disc) tilt `α`, positive forward (nose down), rad (default 0): the free stream
    /// adds `μ tan α` to the inflow, `λ = λ_i + μ tan α` (Glauert; used with `inflow = "momentum"`).
    pub shaft_tilt: Option<Angle>,
    /// Target thrust coefficient `C_T = T/(ρπR²(ΩR)²)`: when given, collective and cyclic are
    /// trimmed to it with zero 1/rev flapping of mode 1 (`collective`, `cyclic_*` are then ignored).
    pub thrust_coefficient: Option<f64>,
}

/// Checked flight condition.
#[derive(Debug, Clone, PartialEq)]
pub struct FlightParams {
    /// Advance ratio `μ`, dimensionless.
    pub advance_ratio: f64,
    /// Collective `θ_0`, rad.
    pub collective: f64,
    /// `θ_1c`, rad.
    pub cyclic_cos: f64,
    /// `θ_1s`, rad.
    pub cyclic_sin: f64,
    /// Inflow model.
    pub inflow: Inflow,
    /// Shaft tilt `α`, positive forward, rad.
    pub shaft_tilt: f64,
    /// Trim target `C_T`, when trimming is asked for.
    pub thrust_coefficient: Option<f64>,
}

impl FlightConfig {
    /// Check: `0 ≤ μ ≤ 1`, pitch angles within ±45 deg, inflow `"momentum"` or a finite number,
    /// shaft tilt within ±30 deg, target `C_T` in (0, 0.1).
    pub fn check(&self) -> Result<FlightParams, ConfigError> {
        let mu = self.advance_ratio.unwrap_or(0.0);
        if !(0.0..=1.0).contains(&mu) {
            return Err(field("flight.advance_ratio", mu, "must be in [0, 1]"));
        }
        let angle = |a: &Option<Angle>, name: &str| -> Result<f64, ConfigError> {
            let v = a.as_ref().map(|a| a.value()).unwrap_or(0.0);
            if v.abs() > std::f64::consts::FRAC_PI_4 || !v.is_finite() {
                return Err(field(
                    name,
                    a.as_ref()
                        .map(|a| a.written().to_string())
                        .unwrap_or_default(),
                    "must be within ±45 deg",
                ));
            }
            Ok(v)
        };
        let inflow = match &self.inflow {
            None => Inflow::Momentum,
            Some(toml::Value::String(s)) if s == "momentum" => Inflow::Momentum,
            Some(toml::Value::Float(v)) if v.is_finite() && v.abs() < 1.0 => Inflow::Given(*v),
            Some(toml::Value::Integer(v)) if *v == 0 => Inflow::Given(0.0),
            Some(other) => {
                return Err(field(
                    "flight.inflow",
                    other,
                    "must be \"momentum\" or a uniform inflow ratio λ with |λ| < 1",
                ))
            }
        };
        let shaft_tilt = self.shaft_tilt.as_ref().map(|a| a.value()).unwrap_or(0.0);
        if !(shaft_tilt.abs() <= std::f64::consts::FRAC_PI_6) {
            return Err(field(
                "flight.shaft_tilt",
                self.shaft_tilt
                    .as_ref()
                    .map(|a| a.written().to_string())
                    .unwrap_or_default(),
                "must be within ±30 deg",
            ));
        }
        if let Some(ct) = self.thrust_coefficient {
            if !(ct > 0.0 && ct < 0.1) {
                return Err(field(
                    "flight.thrust_coefficient",
                    ct,
                    "must be in (0, 0.1) (typical rotors trim at 0.003 to 0.015)",
                ));
            }
        }
        Ok(FlightParams {
            shaft_tilt,
            thrust_coefficient: self.thrust_coefficient,
            advance_ratio: mu,
            collective: angle(&self.collective, "flight.collective")?,
            cyclic_cos: angle(&self.cyclic_cos, "flight.cyclic_cos")?,
            cyclic_sin: angle(&self.cyclic_sin, "flight.cyclic_sin")?,
            inflow,
        })
    }
}

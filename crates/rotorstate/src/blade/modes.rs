//! Blade modes at a rotor speed: frequencies, shapes, generalised masses, Southwell coefficients
//! (docs/model.md §1.2–1.3).

use super::params::{Blade, Description, FrequencySpec};
use super::shape::ModeShape;
use super::BladeError;
use crate::numerics::{gauss_legendre, integrate};

/// One out-of-plane mode of a blade at a given rotor speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// Shape `η(r)`, dimensionless; `z = R η q` (docs/model.md §0).
    pub shape: ModeShape,
    /// Rotating natural frequency `ω_j` at [`BladeModes::rotor_speed`], rad/s.
    pub frequency: f64,
    /// Non-rotating natural frequency `ω_NR,j`, rad/s (0 for a rigid flap).
    pub nonrotating_frequency: f64,
    /// Southwell coefficient `K_j` in `ω_j² = ω_NR,j² + K_j Ω²` (docs/model.md §1.3),
    /// dimensionless: the given one of a modal blade, else the Rayleigh quotient of the
    /// non-rotating shape (see [`BladeModes::southwell_at_speed`] for the one that reproduces
    /// the rotating frequency at this speed).
    pub southwell: f64,
    /// Generalised mass `M_j = ∫_e^R m η_j² dr`, kg (η dimensionless).
    pub generalised_mass: f64,
    /// Viscous damping ratio `ζ_j`, dimensionless.
    pub damping_ratio: f64,
}

/// The modes of a blade at one rotor speed.
#[derive(Debug, Clone, PartialEq)]
pub struct BladeModes {
    /// Rotor speed `Ω` at which the frequencies hold, rad/s.
    pub rotor_speed: f64,
    /// Rotor radius `R`, m.
    pub radius: f64,
    /// Blade root `e` (hinge or point of fixity), m.
    pub root: f64,
    /// The modes, lowest first.
    pub modes: Vec<Mode>,
}

impl BladeModes {
    /// Number of modes.
    pub fn count(&self) -> usize {
        self.modes.len()
    }

    /// The Southwell coefficient that reproduces mode `j`'s rotating frequency from its
    /// non-rotating one at this speed, `K_j(Ω) = (ω_j² − ω_NR,j²)/Ω²` (docs/model.md §1.3),
    /// dimensionless; NaN at `Ω = 0`. For a modal blade it is the given `K_j`; for a structural
    /// blade the FEM's `ω_j` holds the shape's change with speed, so it differs from the
    /// Rayleigh quotient [`Mode::southwell`] of the non-rotating shape (for the first mode it is
    /// below it, by Rayleigh's principle, and tends to it as `Ω → 0`).
    ///
    /// # Panics
    /// If `j` is not a mode index.
    #[track_caller]
    pub fn southwell_at_speed(&self, j: usize) -> f64 {
        let m = &self.modes[j];
        if self.rotor_speed == 0.0 {
            return f64::NAN;
        }
        (m.frequency.powi(2) - m.nonrotating_frequency.powi(2)) / self.rotor_speed.powi(2)
    }

    /// Frequency ratio `ν_j = ω_j/Ω` of mode `j` (from 0), per rev. Infinite at `Ω = 0`.
    ///
    /// # Panics
    /// If `j` is not a mode index.
    #[track_caller]
    pub fn frequency_ratio(&self, j: usize) -> f64 {
        self.modes[j].frequency / self.rotor_speed
    }

    /// The first `k` modes only.
    pub fn truncated(&self, k: usize) -> Result<BladeModes, BladeError> {
        if k > self.modes.len() {
            return Err(BladeError::TooFewModes {
                available: self.modes.len(),
                requested: k,
            });
        }
        Ok(BladeModes {
            modes: self.modes[..k].to_vec(),
            ..self.clone()
        })
    }
}

impl Blade {
    /// The blade's modes at rotor speed `omega` (rad/s): computed by the FEM for a structural
    /// blade (docs/model.md §1.2), from the given shapes and the Southwell form for a modal blade
    /// (§1.3).
    pub fn modes_at(&self, omega: f64) -> Result<BladeModes, BladeError> {
        if !omega.is_finite() || omega < 0.0 {
            return Err(BladeError::BadSpeed { value: omega });
        }
        match self.description() {
            Description::Structural => super::fem::structural_modes(self, omega),
            Description::Modal(specs) => {
                let mut modes = Vec::with_capacity(self.mode_count());
                for (j, spec) in specs.iter().take(self.mode_count()).enumerate() {
                    let southwell = match spec.southwell {
                        Some(k) => k,
                        None => self.rayleigh_southwell(&spec.shape),
                    };
                    let omega_nr = match spec.frequency {
                        FrequencySpec::NonRotating(w) => w,
                        FrequencySpec::Rotating {
                            frequency,
                            at_speed,
                        } => {
                            let w2 = frequency * frequency - southwell * at_speed * at_speed;
                            if w2 < 0.0 {
                                let hz = |w: f64| w / (2.0 * std::f64::consts::PI);
                                return Err(BladeError::ImaginaryFrequency {
                                    mode: j + 1,
                                    frequency_hz: hz(frequency),
                                    speed_hz: hz(at_speed),
                                    southwell,
                                });
                            }
                            w2.sqrt()
                        }
                    };
                    modes.push(Mode {
                        frequency: (omega_nr * omega_nr + southwell * omega * omega).sqrt(),
                        nonrotating_frequency: omega_nr,
                        southwell,
                        generalised_mass: self.generalised_mass(&spec.shape),
                        damping_ratio: self.damping_ratio(j),
                        shape: spec.shape.clone(),
                    });
                }
                Ok(BladeModes {
                    rotor_speed: omega,
                    radius: self.radius(),
                    root: self.root_radius(),
                    modes,
                })
            }
        }
    }

    /// Centrifugal tension per unit `Ω²` at radius `r`: `T(r)/Ω² = ∫_r^R m(ρ) ρ dρ + m_tip R`,
    /// kg·m (docs/model.md §1.2).
    pub fn tension_per_speed_squared(&self, r: f64) -> f64 {
        let rule = gauss_legendre(4);
        let panels = 32;
        integrate(r, self.radius(), panels, &rule, |rho| {
            self.mass_per_length(rho) * rho
        }) + self.tip_mass() * self.radius()
    }

    /// Generalised mass `∫_e^R m η² dr + m_tip η(R)²`, kg.
    pub fn generalised_mass(&self, shape: &ModeShape) -> f64 {
        let rule = gauss_legendre(6);
        let tip = shape.value(self.radius());
        integrate(self.root_radius(), self.radius(), 48, &rule, |r| {
            self.mass_per_length(r) * shape.value(r).powi(2)
        }) + self.tip_mass() * tip * tip
    }

    /// Southwell coefficient of a shape as the Rayleigh quotient
    /// `K = ∫ (T/Ω²) η'² dr / (∫ m η² dr + m_tip η(R)²)` (docs/model.md §1.3), dimensionless.
    pub fn rayleigh_southwell(&self, shape: &ModeShape) -> f64 {
        let rule = gauss_legendre(6);
        let num = integrate(self.root_radius(), self.radius(), 48, &rule, |r| {
            self.tension_per_speed_squared(r) * shape.slope(r).powi(2)
        });
        num / self.generalised_mass(shape)
    }

    /// Flap moment of inertia about the blade root used for the Lock number, kg·m²:
    /// `blade.flap_inertia` when given, else `∫_e^R m (r − e)² dr + m_tip (R − e)²`.
    pub fn flap_inertia(&self) -> f64 {
        if let Some(i) = self.flap_inertia_override() {
            return i;
        }
        let e = self.root_radius();
        let rule = gauss_legendre(6);
        integrate(e, self.radius(), 48, &rule, |r| {
            self.mass_per_length(r) * (r - e).powi(2)
        }) + self.tip_mass() * (self.radius() - e).powi(2)
    }

    /// Blade mass outboard of the root, `∫_e^R m dr + m_tip`, kg.
    pub fn mass(&self) -> f64 {
        let rule = gauss_legendre(6);
        integrate(self.root_radius(), self.radius(), 48, &rule, |r| {
            self.mass_per_length(r)
        }) + self.tip_mass()
    }
}

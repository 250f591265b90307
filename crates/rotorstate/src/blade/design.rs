//! Rotor design quantities (docs/model.md §1.5): Lock number, solidity, thrust and hover power
//! coefficients, blade frequency ratios.

/// Lock number `γ = ρ a c R⁴ / I_b` (docs/model.md §1.5), dimensionless: air density `rho` kg/m³,
/// lift slope `a` 1/rad, chord `c` m, radius `R` m, flap inertia about the hinge `I_b` kg·m².
pub fn lock_number(rho: f64, lift_slope: f64, chord: f64, radius: f64, flap_inertia: f64) -> f64 {
    rho * lift_slope * chord * radius.powi(4) / flap_inertia
}

/// Lock number of the thesis's uniform blade, `I_b = M R²/3`: `γ = 3 ρ a c R² / M`
/// (docs/model.md §1.5), with blade mass `M` in kg.
pub fn lock_number_uniform(rho: f64, lift_slope: f64, chord: f64, radius: f64, mass: f64) -> f64 {
    lock_number(rho, lift_slope, chord, radius, mass * radius * radius / 3.0)
}

/// Thrust coefficient `C_T = T / (ρ π R² (ΩR)²)` (docs/model.md §1.5): thrust `T` N, density kg/m³,
/// radius m, rotor speed rad/s.
pub fn thrust_coefficient(thrust: f64, rho: f64, radius: f64, omega: f64) -> f64 {
    thrust / (rho * std::f64::consts::PI * radius.powi(2) * (omega * radius).powi(2))
}

/// Hover power (= torque) coefficient of ideal momentum theory, `C_P = C_Q = C_T^{3/2}/√2`
/// (docs/model.md §1.5); 0 for `C_T ≤ 0`.
pub fn hover_power_coefficient(thrust_coefficient: f64) -> f64 {
    thrust_coefficient.max(0.0).powf(1.5) / std::f64::consts::SQRT_2
}

/// The design numbers of a configuration at its rotor speed, from
/// `DesignNumbers::from_setup` (defined with the scenario, `crate::scenario`, because it reads
/// the rotor as well as the blade).
#[derive(Debug, Clone, PartialEq)]
pub struct DesignNumbers {
    /// Lock number `γ = ρ a c R⁴ / I_b` with `I_b` = [`crate::blade::Blade::flap_inertia`].
    pub lock_number: f64,
    /// Flap inertia `I_b` used, kg·m².
    pub flap_inertia: f64,
    /// Solidity `σ = b c / (π R)`.
    pub solidity: f64,
    /// Rotor speed `Ω`, rad/s.
    pub rotor_speed: f64,
    /// Tip speed `ΩR`, m/s.
    pub tip_speed: f64,
    /// Frequency ratios `ν_j = ω_j/Ω` of the kept modes, per rev.
    pub frequency_ratios: Vec<f64>,
    /// Air density, kg/m³.
    pub air_density: f64,
    /// Rotor radius, m.
    pub radius: f64,
}

/// Thrust-dependent numbers, from [`DesignNumbers::with_thrust`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThrustNumbers {
    /// Thrust coefficient `C_T`.
    pub thrust_coefficient: f64,
    /// Blade loading `C_T/σ`.
    pub blade_loading: f64,
    /// Ideal hover power coefficient `C_P = C_T^{3/2}/√2`.
    pub hover_power_coefficient: f64,
    /// Ideal hover power `P = C_P ρ π R² (ΩR)³`, W.
    pub hover_power: f64,
}

impl DesignNumbers {
    /// `C_T`, `C_T/σ` and the ideal hover power for a thrust `T` (N).
    pub fn with_thrust(&self, thrust: f64) -> ThrustNumbers {
        let ct = thrust_coefficient(thrust, self.air_density, self.radius, self.rotor_speed);
        let cp = hover_power_coefficient(ct);
        ThrustNumbers {
            thrust_coefficient: ct,
            blade_loading: ct / self.solidity,
            hover_power_coefficient: cp,
            hover_power: cp
                * self.air_density
                * std::f64::consts::PI
                * self.radius.powi(2)
                * self.tip_speed.powi(3),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Config;
    use approx::assert_relative_eq;

    /// The thesis prints three figures.
    const THESIS_FIGURES: f64 = 5e-3;

    /// Thesis: Lock numbers 11.4 (35 g blade) and 8.3 (48 g) with R = 2 ft, c = 2 in, a = 5.73,
    /// ρ = 1.225 and `I_b = M R²/3` (docs/model.md §1.5).
    #[test]
    fn thesis_lock_numbers() {
        let setup = Config::preset("prdl").unwrap().check().unwrap();
        let r = &setup.rotor;
        let gamma = |m: f64| lock_number_uniform(1.225, r.lift_slope(), r.chord(), r.radius(), m);
        assert_relative_eq!(gamma(0.035), 11.4, max_relative = THESIS_FIGURES);
        assert_relative_eq!(gamma(0.048), 8.3, max_relative = THESIS_FIGURES);
        let d = DesignNumbers::from_setup(&setup).unwrap();
        assert_relative_eq!(d.lock_number, gamma(0.048), max_relative = 1e-4);
        // Solidity 3 · 2 in / (π · 2 ft) = 1/(4π).
        assert_relative_eq!(
            d.solidity,
            0.25 / std::f64::consts::PI,
            max_relative = 1e-12
        );
    }

    /// Thesis frequency ratios from `ω_NR = 2.34, 15.62 Hz`, `K = 1.56, 8.13`: 1.38 / 4.80 at
    /// 4.05 Hz and 1.28 / 3.43 at 8 Hz. The Southwell form gives 3.456 at 8 Hz for the second
    /// mode (√(15.62²/8² + 8.13)); the thesis prints 3.43, 0.75% lower, so that one is checked to
    /// 1%.
    #[test]
    fn thesis_frequency_ratios() {
        let at = |speed: &str| {
            let c = Config::preset_with_overrides("prdl", &[format!("rotor.speed=\"{speed}\"")])
                .unwrap();
            DesignNumbers::from_setup(&c.check().unwrap())
                .unwrap()
                .frequency_ratios
        };
        let slow = at("4.05 Hz");
        assert_relative_eq!(slow[0], 1.38, max_relative = THESIS_FIGURES);
        assert_relative_eq!(slow[1], 4.80, max_relative = THESIS_FIGURES);
        let fast = at("8 Hz");
        assert_relative_eq!(fast[0], 1.28, max_relative = THESIS_FIGURES);
        assert_relative_eq!(fast[1], 3.43, max_relative = 1e-2);
        assert_relative_eq!(
            fast[1],
            ((15.62f64 / 8.0).powi(2) + 8.13).sqrt(),
            max_relative = 1e-12
        );
    }

    #[test]
    fn bittanti_lovera_lock_number_and_thrust_numbers() {
        let setup = Config::preset("bittanti-lovera").unwrap().check().unwrap();
        let d = DesignNumbers::from_setup(&setup).unwrap();
        // I_b = m (R − e)³/3 = 12 · 7.7³/3; γ = 1.225 · 5.73 · 0.52 · 8⁴ / I_b (docs/model.md §9: ≈ 8.2).
        let ib = 12.0 * 7.7f64.powi(3) / 3.0;
        assert_relative_eq!(d.flap_inertia, ib, max_relative = 1e-10);
        assert_relative_eq!(
            d.lock_number,
            1.225 * 5.73 * 0.52 * 4096.0 / ib,
            max_relative = 1e-10
        );
        assert_relative_eq!(d.lock_number, 8.2, max_relative = 0.01);
        // C_T from a thrust, C_P = C_T^{3/2}/√2.
        let t = d.with_thrust(50_000.0);
        let ct = 50_000.0 / (1.225 * std::f64::consts::PI * 64.0 * (27.0f64 * 8.0).powi(2));
        assert_relative_eq!(t.thrust_coefficient, ct, max_relative = 1e-12);
        assert_relative_eq!(
            t.hover_power_coefficient,
            ct * (ct / 2.0).sqrt(),
            max_relative = 1e-12
        );
        // Ideal induced power T·v_i with v_i = sqrt(T / (2ρA)).
        let vi = (50_000.0 / (2.0 * 1.225 * std::f64::consts::PI * 64.0)).sqrt();
        assert_relative_eq!(t.hover_power, 50_000.0 * vi, max_relative = 1e-12);
    }
}

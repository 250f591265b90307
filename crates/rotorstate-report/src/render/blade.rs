//! `rotorstate blade`: a [`BladeSummary`] (docs/model.md §1, §1.5) as JSON and as the mode
//! table with the design numbers.

use std::fmt::{self, Write};

use rotorstate::blade::fit::elastodyn_lines;
use rotorstate::blade::{Description, RootCondition};
use rotorstate::scenario::BladeSummary;
use serde_json::{json, Value};

use super::format::{finite, hz, num, rpm};

/// `hinged` or `cantilever`.
fn root_name(root: RootCondition) -> &'static str {
    match root {
        RootCondition::Hinged => "hinged",
        RootCondition::Cantilever => "cantilever",
    }
}

/// How the blade is described: finite elements or user shapes.
fn description(s: &BladeSummary) -> String {
    match s.setup.blade.description() {
        Description::Structural => {
            format!("structural, {} finite elements", s.setup.blade.elements())
        }
        Description::Modal(_) => "modal (user shapes)".to_string(),
    }
}

/// The summary as JSON: rotor speed (rad/s, Hz), root, description, radius and hinge offset
/// (m), blade mass (kg), flap inertia (kg m²), Lock number, solidity, each mode (frequencies in
/// Hz and rad/s, `ν = ω/Ω`, Southwell coefficient, generalised mass in kg, damping ratio, tip
/// value, ElastoDyn coefficients), tip speed (m/s) and the flight condition's inflow, thrust (N),
/// `C_T`, `C_T/σ` and ideal hover power (W), or why the condition has none.
pub fn json(s: &BladeSummary) -> Value {
    let (blade, rotor, design) = (&s.setup.blade, &s.setup.rotor, &s.design);
    let omega = rotor.speed();
    let flight = s.flight.as_ref().ok();
    json!({
        "rotor_speed_rad_s": omega,
        "rotor_speed_hz": hz(omega),
        "root": root_name(blade.root()),
        "description": description(s),
        "radius_m": rotor.radius(),
        "hinge_offset_m": rotor.hinge_offset(),
        "blade_mass_kg": blade.mass(),
        "flap_inertia_kg_m2": blade.flap_inertia(),
        "lock_number": design.lock_number,
        "solidity": rotor.solidity(),
        "modes": s.modes.modes.iter().enumerate().map(|(j, m)| json!({
            "index": j + 1,
            "frequency_hz": hz(m.frequency),
            "frequency_rad_s": m.frequency,
            "nonrotating_frequency_hz": hz(m.nonrotating_frequency),
            "frequency_ratio": m.frequency / omega,
            "southwell": m.southwell,
            "southwell_at_speed": finite(s.modes.southwell_at_speed(j)),
            "generalised_mass_kg": m.generalised_mass,
            "damping_ratio": m.damping_ratio,
            "tip_value": m.shape.value(rotor.radius()),
            "elastodyn_coefficients": s.elastodyn[j],
        })).collect::<Vec<_>>(),
        "tip_speed_m_s": design.tip_speed,
        "inflow_ratio": flight.map(|f| f.steady.inflow),
        "thrust_n": flight.map(|f| f.thrust),
        "thrust_coefficient": flight.map(|f| f.numbers.thrust_coefficient),
        "blade_loading": flight.map(|f| f.numbers.blade_loading),
        "hover_power_coefficient": flight.map(|f| f.numbers.hover_power_coefficient),
        "hover_power_w": flight.map(|f| f.numbers.hover_power),
        "flight_condition_error": s.flight.as_ref().err().map(|e| e.to_string()),
    })
}

/// The summary as text: the blade line, the mode table (Hz, per rev, Southwell, kg, ζ), Lock
/// number, solidity, tip speed and the flight condition; with `elastodyn`, each mode's
/// ElastoDyn coefficient lines (docs/model.md §7.5).
pub fn text(s: &BladeSummary, elastodyn: bool) -> String {
    let mut out = String::new();
    // Writing into a String cannot fail.
    let _ = write_text(&mut out, s);
    if elastodyn {
        let _ = write_elastodyn(&mut out, s);
    }
    out
}

fn write_text(o: &mut String, s: &BladeSummary) -> fmt::Result {
    let (blade, rotor, design) = (&s.setup.blade, &s.setup.rotor, &s.design);
    let omega = rotor.speed();
    writeln!(
        o,
        "Blade: {} root at e = {:.4} m ({:.4} R), R = {:.4} m, {}; Ω = {} rad/s ({} Hz, {} rpm)",
        root_name(blade.root()),
        rotor.hinge_offset(),
        rotor.hinge_offset() / rotor.radius(),
        rotor.radius(),
        description(s),
        num(omega, 4),
        num(hz(omega), 3),
        num(rpm(omega), 1)
    )?;
    writeln!(o)?;
    writeln!(
        o,
        "{:>4} {:>14} {:>17} {:>10} {:>9} {:>9} {:>14} {:>8}",
        "mode",
        "rotating (Hz)",
        "non-rotating (Hz)",
        "ν (/rev)",
        "K at Ω",
        "K₀",
        "gen. mass (kg)",
        "ζ"
    )?;
    for (j, m) in s.modes.modes.iter().enumerate() {
        writeln!(
            o,
            "{:>4} {:>14} {:>17} {:>10} {:>9} {:>9} {:>14} {:>8}",
            j + 1,
            num(hz(m.frequency), 4),
            num(hz(m.nonrotating_frequency), 4),
            num(m.frequency / omega, 4),
            num(s.modes.southwell_at_speed(j), 4),
            num(m.southwell, 4),
            num(m.generalised_mass, 5),
            num(m.damping_ratio, 4)
        )?;
    }
    writeln!(
        o,
        "K at Ω = (ω² − ω_NR²)/Ω², the Southwell coefficient that gives the rotating frequency at \
         this speed; K₀ = the given one, or the Rayleigh quotient of the non-rotating shape"
    )?;
    writeln!(o)?;
    let inertia_source = if blade.flap_inertia_override().is_some() {
        "from blade.flap_inertia"
    } else {
        "∫ m (r − e)² dr about the root"
    };
    writeln!(
        o,
        "Lock number γ = ρacR⁴/I_b = {:.3}   (I_b = {:.5} kg·m², {inertia_source})",
        design.lock_number,
        blade.flap_inertia()
    )?;
    writeln!(
        o,
        "Solidity σ = bc/(πR) = {:.4}   Tip speed ΩR = {:.2} m/s   Blade mass outboard of the root = {:.4} kg",
        design.solidity,
        design.tip_speed,
        blade.mass()
    )?;
    match &s.flight {
        Ok(f) => {
            writeln!(
                o,
                "Flight condition (steady periodic response, μ = {}, θ0 = {:.2}°): inflow λ = {:.5}, thrust T = {:.1} N, C_T = {:.6}, C_T/σ = {:.4}",
                s.setup.flight.advance_ratio,
                f.steady.controls[0].to_degrees(),
                f.steady.inflow,
                f.thrust,
                f.numbers.thrust_coefficient,
                f.numbers.blade_loading
            )?;
            writeln!(
                o,
                "Ideal hover power estimate C_P = C_T^(3/2)/√2 = {:.3e}, P = {:.4e} W (momentum theory, no profile power)",
                f.numbers.hover_power_coefficient, f.numbers.hover_power
            )
        }
        Err(e) => writeln!(o, "Flight condition: no thrust numbers ({e})"),
    }
}

fn write_elastodyn(o: &mut String, s: &BladeSummary) -> fmt::Result {
    writeln!(o)?;
    writeln!(o, "OpenFAST ElastoDyn mode-shape coefficients (least squares over x² … x⁶, x = ξ, rescaled to sum to 1):")?;
    if s.setup.blade.root() == RootCondition::Hinged {
        writeln!(
            o,
            "  note: ElastoDyn shapes are for cantilevered blades; a hinged blade's mode 1 is the flap about the\n  hinge, which x² … x⁶ cannot represent (its fit below is least squares only)."
        )?;
    }
    for (j, c) in s.elastodyn.iter().enumerate() {
        match c {
            Some(c) => write!(
                o,
                "{}",
                elastodyn_lines(
                    &format!("BldFl{}Sh", j + 1),
                    &format!("Flap mode {}", j + 1),
                    c
                )
            )?,
            None => writeln!(
                o,
                "  mode {}: its tip value is zero; it cannot be scaled to sum to 1",
                j + 1
            )?,
        }
    }
    Ok(())
}

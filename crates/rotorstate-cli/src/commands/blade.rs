//! `rotorstate blade`: the blade's modes, frequencies and design numbers (docs/model.md §1).

use anyhow::{Context, Result};
use rotorstate::blade::fit::elastodyn_lines;
use rotorstate::blade::{Description, RootCondition};
use rotorstate::scenario::blade_summary;
use serde_json::json;

use super::number::num;
use crate::common::{hz, print_json, ConfigArgs, SpeedArg};

/// Arguments of `rotorstate blade`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    config: ConfigArgs,
    #[command(flatten)]
    speed: SpeedArg,
    /// Also print each mode as OpenFAST ElastoDyn coefficients (x² … x⁶, summing to 1).
    #[arg(long)]
    elastodyn: bool,
    /// Print JSON instead of tables.
    #[arg(long)]
    json: bool,
}

/// Run the subcommand.
pub fn run(args: Args) -> Result<()> {
    let setup = args.config.setup("prdl")?;
    let omega = args.speed.or(setup.rotor.speed())?;
    let summary = blade_summary(&setup, omega)
        .with_context(|| format!("computing blade modes at {}", args.speed.source(omega)))?;
    let blade = &setup.blade;
    let (modes, design, elastodyn) = (&summary.modes, &summary.design, &summary.elastodyn);
    let rotor = &summary.setup.rotor;
    // Thrust from the steady periodic response of the configured flight condition (docs/model.md §5);
    // a condition without a solution (no collective, say) leaves the thrust numbers out.
    let flight = summary
        .flight
        .as_ref()
        .map(|f| (&f.steady, f.thrust, f.numbers));
    let lock = design.lock_number;
    let kind = match blade.description() {
        Description::Structural => format!("structural, {} finite elements", blade.elements()),
        Description::Modal(_) => "modal (user shapes)".to_string(),
    };
    let root = match blade.root() {
        RootCondition::Hinged => "hinged",
        RootCondition::Cantilever => "cantilever",
    };
    if args.json {
        return print_json(&json!({
            "rotor_speed_rad_s": omega,
            "rotor_speed_hz": hz(omega),
            "root": root,
            "description": kind,
            "radius_m": rotor.radius(),
            "hinge_offset_m": rotor.hinge_offset(),
            "blade_mass_kg": blade.mass(),
            "flap_inertia_kg_m2": blade.flap_inertia(),
            "lock_number": lock,
            "solidity": rotor.solidity(),
            "modes": modes.modes.iter().enumerate().map(|(j, m)| json!({
                "index": j + 1,
                "frequency_hz": hz(m.frequency),
                "frequency_rad_s": m.frequency,
                "nonrotating_frequency_hz": hz(m.nonrotating_frequency),
                "frequency_ratio": m.frequency / omega,
                "southwell": m.southwell,
                "generalised_mass_kg": m.generalised_mass,
                "damping_ratio": m.damping_ratio,
                "tip_value": m.shape.value(rotor.radius()),
                "elastodyn_coefficients": elastodyn[j],
            })).collect::<Vec<_>>(),
            "tip_speed_m_s": design.tip_speed,
            "inflow_ratio": flight.as_ref().ok().map(|f| f.0.inflow),
            "thrust_n": flight.as_ref().ok().map(|f| f.1),
            "thrust_coefficient": flight.as_ref().ok().map(|f| f.2.thrust_coefficient),
            "blade_loading": flight.as_ref().ok().map(|f| f.2.blade_loading),
            "hover_power_coefficient": flight.as_ref().ok().map(|f| f.2.hover_power_coefficient),
            "hover_power_w": flight.as_ref().ok().map(|f| f.2.hover_power),
            "flight_condition_error": flight.as_ref().err().map(|e| e.to_string()),
        }));
    }
    println!(
        "Blade: {root} root at e = {:.4} m ({:.4} R), R = {:.4} m, {kind}; Ω = {} rad/s ({} Hz, {} rpm)",
        rotor.hinge_offset(),
        rotor.hinge_offset() / rotor.radius(),
        rotor.radius(),
        num(omega, 4),
        num(hz(omega), 3),
        num(omega * 30.0 / std::f64::consts::PI, 1)
    );
    println!();
    println!(
        "{:>4} {:>14} {:>17} {:>10} {:>12} {:>14} {:>8}",
        "mode",
        "rotating (Hz)",
        "non-rotating (Hz)",
        "ν (/rev)",
        "Southwell K",
        "gen. mass (kg)",
        "ζ"
    );
    for (j, m) in modes.modes.iter().enumerate() {
        println!(
            "{:>4} {:>14} {:>17} {:>10} {:>12} {:>14} {:>8}",
            j + 1,
            num(hz(m.frequency), 4),
            num(hz(m.nonrotating_frequency), 4),
            num(m.frequency / omega, 4),
            num(m.southwell, 4),
            num(m.generalised_mass, 5),
            num(m.damping_ratio, 4)
        );
    }
    println!();
    let inertia_source = if blade.flap_inertia_override().is_some() {
        "from blade.flap_inertia"
    } else {
        "∫ m (r − e)² dr about the root"
    };
    println!(
        "Lock number γ = ρacR⁴/I_b = {lock:.3}   (I_b = {:.5} kg·m², {inertia_source})",
        blade.flap_inertia()
    );
    println!(
        "Solidity σ = bc/(πR) = {:.4}   Tip speed ΩR = {:.2} m/s   Blade mass outboard of the root = {:.4} kg",
        design.solidity,
        design.tip_speed,
        blade.mass()
    );
    match &flight {
        Ok((steady, thrust, numbers)) => {
            println!(
                "Flight condition (steady periodic response, μ = {}, θ0 = {:.2}°): inflow λ = {:.5}, thrust T = {:.1} N, C_T = {:.6}, C_T/σ = {:.4}",
                setup.flight.advance_ratio,
                steady.controls[0].to_degrees(),
                steady.inflow,
                thrust,
                numbers.thrust_coefficient,
                numbers.blade_loading
            );
            println!(
                "Ideal hover power estimate C_P = C_T^(3/2)/√2 = {:.3e}, P = {:.4e} W (momentum theory, no profile power)",
                numbers.hover_power_coefficient, numbers.hover_power
            );
        }
        Err(e) => println!("Flight condition: no thrust numbers ({e})"),
    }
    if args.elastodyn {
        println!();
        println!("OpenFAST ElastoDyn mode-shape coefficients (least squares over x² … x⁶, x = ξ, rescaled to sum to 1):");
        if blade.root() == RootCondition::Hinged {
            println!(
                "  note: ElastoDyn shapes are for cantilevered blades; a hinged blade's mode 1 is the flap about the\n  hinge, which x² … x⁶ cannot represent (its fit below is least squares only)."
            );
        }
        for (j, c) in elastodyn.iter().enumerate() {
            match c {
                Some(c) => print!(
                    "{}",
                    elastodyn_lines(
                        &format!("BldFl{}Sh", j + 1),
                        &format!("Flap mode {}", j + 1),
                        c
                    )
                ),
                None => println!(
                    "  mode {}: its tip value is zero; it cannot be scaled to sum to 1",
                    j + 1
                ),
            }
        }
    }
    Ok(())
}

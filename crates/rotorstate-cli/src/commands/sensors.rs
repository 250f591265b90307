//! `rotorstate sensors`: what accelerometers at given stations see (docs/model.md §2, §3.1).

use anyhow::{Context, Result};
use rotorstate::sensor::{check_stations, SensorArray, StationConfig};
use serde_json::json;

use super::number::num;
use crate::common::{finite, hz, print_json, ConfigArgs, SpeedArg};

/// Arguments of `rotorstate sensors`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    config: ConfigArgs,
    /// Stations as radius fractions x/R or radii with a unit, comma-separated: 0.2,0.5,0.9 or "0.36 m".
    /// Default: the configuration's [sensors].
    #[arg(long, value_delimiter = ',')]
    at: Vec<String>,
    /// Number of modes K in the sensitivity matrix (default: as many as the sensors can separate,
    /// two sensors per mode, up to the blade's modes).
    #[arg(long)]
    modes: Option<usize>,
    #[command(flatten)]
    speed: SpeedArg,
    /// Also print the dimensional (SI) sensitivity matrix and its condition number.
    #[arg(long)]
    dimensional: bool,
    /// Print JSON instead of tables.
    #[arg(long)]
    json: bool,
}

/// Run the subcommand.
pub fn run(args: Args) -> Result<()> {
    let setup = args.config.setup("prdl")?;
    let omega = args.speed.or(setup.rotor.speed())?;
    let (r, e) = (setup.rotor.radius(), setup.rotor.hinge_offset());
    let stations = if args.at.is_empty() {
        setup.sensors.clone()
    } else {
        let parsed: Vec<StationConfig> = args.at.iter().map(|s| StationConfig::parse(s)).collect();
        check_stations(&parsed, "--at", r, e)?
    };
    let modes = setup
        .blade
        .modes_at(omega)
        .with_context(|| format!("computing blade modes at {}", args.speed.source(omega)))?;
    let array = SensorArray::new(&modes, &stations)?;
    let k = args
        .modes
        .unwrap_or_else(|| array.default_kinematic_modes());
    if k == 0 || k > modes.count() {
        anyhow::bail!(
            "--modes = {k} must be between 1 and the blade's {} modes",
            modes.count()
        );
    }
    let report = array.sensitivity_report(k);
    let (cond, cond_dim) = (report.condition_number, report.condition_number_dimensional);
    let (char_freq, rows) = (&report.characteristic_frequency_per_rev, &report.matrix);
    let columns: Vec<String> = (1..=k)
        .flat_map(|j| [format!("r̄ dη{j}/dr̄ (q{j})"), format!("η{j} (q{j}'')")])
        .collect();
    if args.json {
        let mut out = json!({
            "rotor_speed_rad_s": omega,
            "modes": k,
            "stations": stations.iter().enumerate().map(|(i, &x)| json!({
                "index": i + 1, "radius_fraction": x / r, "radius_m": x, "span_fraction": (x - e) / (r - e)
            })).collect::<Vec<_>>(),
            "sensitivity_matrix_columns": columns,
            "sensitivity_matrix": rows,
            "condition_number": finite(cond),
            "characteristic_frequency_per_rev": char_freq,
            "note": "non-dimensional: accelerations over Ω²R, time ψ = Ωt, rows [r̄ dη_j/dr̄, η_j]; characteristic frequency Ω_j(x)/Ω, negative when Ω_j(x)² < 0",
        });
        if args.dimensional {
            out["sensitivity_matrix_dimensional"] = json!(report.matrix_dimensional);
            out["condition_number_dimensional"] = finite(cond_dim);
        }
        print_json(&out)?;
        array.check_kinematic(k)?;
        return Ok(());
    }
    println!(
        "{} sensors, {} modes in the matrix, Ω = {:.4} rad/s ({:.3} Hz); blade root e = {:.4} R",
        stations.len(),
        k,
        omega,
        hz(omega),
        e / r
    );
    println!();
    print!("{:>6} {:>9} {:>9} {:>9}", "sensor", "x/R", "x (m)", "ξ");
    for j in 1..=modes.count() {
        print!(" {:>12}", format!("Ω{j}(x)/Ω"));
    }
    println!();
    for (i, &x) in stations.iter().enumerate() {
        print!(
            "{:>6} {:>9.4} {:>9.4} {:>9.4}",
            i + 1,
            x / r,
            x,
            (x - e) / (r - e)
        );
        for f in &char_freq[i] {
            print!(" {:>12}", num(*f, 4));
        }
        println!();
    }
    println!();
    println!("Modal sensitivity matrix, non-dimensional (a/(Ω²R) = M [q1, q1'', …]ᵀ, ' = d/dψ):");
    print!("{:>6}", "sensor");
    for c in &columns {
        print!(" {:>16}", c);
    }
    println!();
    for (i, row) in rows.iter().enumerate() {
        print!("{:>6}", i + 1);
        for v in row {
            print!(" {:>16}", num(*v, 5));
        }
        println!();
    }
    println!();
    if cond.is_finite() {
        println!("Condition number (non-dimensional): {}", num(cond, 4));
    } else {
        println!("Condition number (non-dimensional): inf — the matrix is singular or has fewer rows than columns");
    }
    if args.dimensional {
        println!("Condition number (dimensional, SI, time in s): {cond_dim:.4e}  (depends on the unit of time)");
    }
    println!(
        "Ω_j(x)/Ω is the characteristic frequency of sensor i for mode j (negative: Ω_j(x)² < 0)."
    );
    // A set that cannot separate the modes is an error (exit status 1), after the table that shows why.
    array.check_kinematic(k)?;
    Ok(())
}

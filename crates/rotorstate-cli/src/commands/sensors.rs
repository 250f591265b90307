//! `rotorstate sensors`: what accelerometers at given stations see (docs/model.md §2, §3.1).

use anyhow::Result;
use rotorstate::sensor::SensorArray;
use rotorstate_report::render::sensors::SensorsSummary;

use crate::common::{nominal, print_either, ConfigArgs, SpeedArg, JSON_HELP};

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
    #[arg(long, help = JSON_HELP)]
    json: bool,
}

/// Run the subcommand.
pub fn run(args: Args) -> Result<()> {
    let (setup, omega, modes) = nominal(&args.config, &args.speed, "prdl")?;
    let (r, e) = (setup.rotor.radius(), setup.rotor.hinge_offset());
    let stations = setup.stations_or_configured(&args.at, "--at")?;
    let array = SensorArray::new(&modes, &stations)?;
    let k = array.report_modes(args.modes);
    let k = k.map_err(|e| e.renamed(&[("modes", "--modes")]))?;
    let summary = SensorsSummary {
        report: &array.sensitivity_report(k),
        stations_m: &stations,
        rotor_speed_rad_s: omega,
        radius_m: r,
        hinge_offset_m: e,
        blade_modes: modes.count(),
        dimensional: args.dimensional,
    };
    print_either(args.json, || summary.json(), || summary.text())?;
    // A set that cannot separate the modes is an error (exit status 1), after the table that shows why.
    array.check_kinematic(k)?;
    Ok(())
}

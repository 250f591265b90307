//! `rotorstate blade`: the blade's modes, frequencies and design numbers (docs/model.md §1).

use anyhow::{Context, Result};
use rotorstate::scenario::blade_summary;
use rotorstate_report::render::blade as render;

use crate::common::{print_either, ConfigArgs, SpeedArg, JSON_HELP};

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
    #[arg(long, help = JSON_HELP)]
    json: bool,
}

/// Run the subcommand.
pub fn run(args: Args) -> Result<()> {
    let setup = args.config.model_setup("prdl")?;
    let omega = args.speed.or(setup.rotor.speed())?;
    let summary = blade_summary(&setup, omega)
        .with_context(|| format!("computing blade modes at {}", args.speed.source(omega)))?;
    print_either(
        args.json,
        || render::json(&summary),
        || render::text(&summary, args.elastodyn),
    )
}

//! `rotorstate campbell`: blade frequencies over rotor speed (docs/model.md §1.3).

use std::path::PathBuf;

use anyhow::{Context, Result};
use rotorstate::blade::{CampbellSpec, DEFAULT_CROSSING_MARGIN};
use rotorstate_report::campbell::{campbell_svg, Operating};
use rotorstate_report::render::campbell as render;

use rotorstate::config::units::rotor_speed;

use crate::common::{print_either, write_text, wrote, ConfigArgs, JSON_HELP};

/// Arguments of `rotorstate campbell`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    config: ConfigArgs,
    /// Highest rotor speed, e.g. "10 Hz", "600 rpm" (default: 1.5 × rotor.speed).
    #[arg(long)]
    omega_max: Option<String>,
    /// Number of speeds from 0 to --omega-max.
    #[arg(long, default_value_t = 100)]
    points: usize,
    /// Highest n/rev line drawn and searched for crossings.
    #[arg(long, default_value_t = 8)]
    per_rev: u32,
    /// Margin about the operating speed (rotor.speed), percent: a crossing of a mode with an
    /// n/rev line within ±margin of it gives a warning (default 10, the common design rule).
    #[arg(long, default_value_t = 100.0 * DEFAULT_CROSSING_MARGIN, allow_negative_numbers = true)]
    margin: f64,
    /// Write the Campbell diagram as SVG (rpm against Hz, n/rev lines labelled, crossings
    /// marked, the operating speed and its margin drawn).
    #[arg(long)]
    svg: Option<PathBuf>,
    #[arg(long, help = JSON_HELP)]
    json: bool,
}

/// Run the subcommand.
pub fn run(args: Args) -> Result<()> {
    crate::common::guard_outputs(&[args.config.file()], &[args.svg.as_deref()])?;
    let setup = args.config.model_setup("prdl")?;
    let top = match &args.omega_max {
        Some(t) => rotor_speed(t, "--omega-max")?,
        None => 1.5 * setup.rotor.speed(),
    };
    if !(2..=10_000).contains(&args.points) {
        anyhow::bail!("--points = {} must be between 2 and 10000", args.points);
    }
    rotorstate::numerics::check_harmonics("--per-rev", args.per_rev as usize)?;
    if !(args.margin >= 0.0 && args.margin < 100.0) {
        anyhow::bail!(
            "--margin = {} must be a percentage of the operating speed, at least 0 and below 100",
            args.margin
        );
    }
    let operating = Operating {
        speed: setup.rotor.speed(),
        margin: args.margin / 100.0,
    };
    let spec = CampbellSpec {
        top,
        points: args.points,
        per_rev: args.per_rev,
    };
    let sweep = spec
        .run(&setup.blade)
        .context("computing the Campbell diagram")?;
    if let Some(path) = &args.svg {
        write_text(path, &campbell_svg(&sweep, args.per_rev, operating)?)?;
    }
    let text = || render::text(&spec, &sweep, operating) + &wrote(args.svg.as_deref());
    print_either(args.json, || render::json(&sweep, operating), text)
}

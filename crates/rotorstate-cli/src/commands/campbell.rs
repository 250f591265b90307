//! `rotorstate campbell`: blade frequencies over rotor speed (docs/model.md §1.3).

use std::path::PathBuf;

use anyhow::{Context, Result};
use rotorstate::blade::CampbellSpec;
use rotorstate_report::campbell::campbell_chart;
use serde_json::json;

use crate::common::{hz, parse_speed, print_json, write_text, ConfigArgs};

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
    /// Write the Campbell diagram as SVG.
    #[arg(long)]
    svg: Option<PathBuf>,
    /// Print JSON instead of tables.
    #[arg(long)]
    json: bool,
}

/// Run the subcommand.
pub fn run(args: Args) -> Result<()> {
    crate::common::guard_outputs(&[args.config.file()], &[args.svg.as_deref()])?;
    let setup = args.config.setup("prdl")?;
    let top = match &args.omega_max {
        Some(t) => parse_speed(t, "--omega-max")?,
        None => 1.5 * setup.rotor.speed(),
    };
    if !(2..=10_000).contains(&args.points) {
        anyhow::bail!("--points = {} must be between 2 and 10000", args.points);
    }
    rotorstate::numerics::check_harmonics("--per-rev", args.per_rev as usize)?;
    let spec = CampbellSpec {
        top,
        points: args.points,
        per_rev: args.per_rev,
    };
    let sweep = spec
        .run(&setup.blade)
        .context("computing the Campbell diagram")?;
    let (data, crossings) = (&sweep.data, &sweep.crossings);
    let speeds = &data.speeds;
    if let Some(path) = &args.svg {
        let svg = campbell_chart(
            data,
            "Campbell diagram",
            args.per_rev,
            Some(setup.rotor.speed()),
        )?
        .to_svg()?;
        write_text(path, &svg)?;
    }
    if args.json {
        return print_json(&json!({
            "speeds_hz": speeds.iter().map(|&s| hz(s)).collect::<Vec<_>>(),
            "modes": data.frequencies.iter().enumerate().map(|(j, f)| json!({
                "index": j + 1,
                "frequency_hz": f.iter().map(|&w| hz(w)).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
            "crossings": crossings.iter().map(|c| json!({
                "mode": c.mode + 1, "per_rev": c.per_rev, "speed_hz": hz(c.speed), "speed_rpm": c.speed * 30.0 / std::f64::consts::PI,
            })).collect::<Vec<_>>(),
        }));
    }
    let step = (args.points / 12).max(1);
    print!("{:>12}", "Ω (Hz)");
    for j in 1..=data.mode_count() {
        print!(" {:>12}", format!("mode {j} (Hz)"));
    }
    println!();
    for k in (0..args.points)
        .step_by(step)
        .chain(std::iter::once(args.points - 1))
    {
        print!("{:>12.3}", hz(speeds[k]));
        for f in &data.frequencies {
            print!(" {:>12.3}", hz(f[k]));
        }
        println!();
        if k == args.points - 1 {
            break;
        }
    }
    println!();
    if crossings.is_empty() {
        println!(
            "No mode crosses a 1..{}/rev line below {:.3} Hz.",
            args.per_rev,
            hz(top)
        );
    } else {
        println!("Resonance crossings (mode frequency = n Ω):");
        for c in crossings {
            println!(
                "  mode {} crosses {}/rev at Ω = {:.3} Hz ({:.0} rpm)",
                c.mode + 1,
                c.per_rev,
                hz(c.speed),
                c.speed * 30.0 / std::f64::consts::PI
            );
        }
    }
    if let Some(path) = &args.svg {
        println!("Wrote {}", path.display());
    }
    Ok(())
}

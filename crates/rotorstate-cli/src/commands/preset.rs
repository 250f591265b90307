//! `rotorstate preset list | show NAME`.

use anyhow::Result;
use clap::Subcommand;
use rotorstate::scenario::{preset_text, PRESETS};

/// Arguments of `rotorstate preset`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    action: Action,
}

#[derive(Subcommand, Debug)]
enum Action {
    /// The embedded configurations, one a line.
    List,
    /// Print one as TOML, to start your own from.
    Show {
        /// Preset name.
        name: String,
    },
}

/// Run the subcommand.
pub fn run(args: Args) -> Result<()> {
    match args.action {
        Action::List => {
            for (name, description, _) in PRESETS {
                println!("{name:<18} {description}");
            }
        }
        Action::Show { name } => print!("{}", preset_text(&name)?),
    }
    Ok(())
}

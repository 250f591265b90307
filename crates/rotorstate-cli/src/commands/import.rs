//! `rotorstate import elastodyn FILE`: a blade from another tool's file, as configuration text.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Subcommand;

/// Arguments of `rotorstate import`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(Subcommand, Debug)]
enum What {
    /// An OpenFAST ElastoDyn blade file → the `[blade]` section of a rotorstate configuration.
    Elastodyn {
        /// The ElastoDyn blade file.
        file: PathBuf,
    },
}

/// Run the subcommand.
pub fn run(args: Args) -> Result<()> {
    let What::Elastodyn { file } = args.what;
    let text = std::fs::read_to_string(&file)
        .with_context(|| format!("cannot read {}", file.display()))?;
    let blade = rotorstate_io::elastodyn::read_elastodyn_blade(&text)
        .with_context(|| file.display().to_string())?;
    print!("{}", rotorstate_io::elastodyn::blade_section_toml(&blade));
    Ok(())
}

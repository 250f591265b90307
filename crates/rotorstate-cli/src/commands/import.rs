//! `rotorstate import elastodyn FILE`: a blade from another tool's file, as configuration text.

use std::path::PathBuf;

use anyhow::Result;
use clap::Subcommand;

/// Arguments of `rotorstate import`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(Subcommand, Debug)]
enum What {
    /// An OpenFAST ElastoDyn blade file (any layout OpenFAST has shipped: with or without the
    /// PitchAxis column, labels with or without parentheses) → the `[blade]` section of a
    /// rotorstate configuration. The file is checked as ElastoDyn checks it.
    Elastodyn {
        /// The ElastoDyn blade file.
        file: PathBuf,
    },
}

/// Run the subcommand.
pub fn run(args: Args) -> Result<()> {
    let What::Elastodyn { file } = args.what;
    // The reader's errors name the file (and refuse a directory or a device).
    let blade = rotorstate_io::elastodyn::read_elastodyn_blade_file(&file)?;
    print!("{}", rotorstate_io::elastodyn::blade_section_toml(&blade));
    Ok(())
}

//! The `rotorstate` command-line tool: every step of the toolkit as a subcommand.

mod commands;
mod common;

use clap::{Parser, Subcommand};

/// rotorstate — what the blades of a spinning rotor are doing, from accelerometers on them.
#[derive(Parser)]
#[command(name = "rotorstate", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List or print the embedded configurations.
    Preset(commands::preset::Args),
    /// Simulate the rotor and write its time series (CSV or Parquet).
    Simulate(commands::simulate::Args),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Preset(a) => commands::preset::run(a),
        Command::Simulate(a) => commands::simulate::run(a),
    };
    if let Err(e) = result {
        common::report_error(&e);
        std::process::exit(1);
    }
}

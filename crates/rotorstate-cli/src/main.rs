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
    /// Blade modes: frequencies, ratios, Southwell coefficients, Lock number.
    Blade(commands::blade::Args),
    /// Campbell diagram: frequencies over rotor speed, n/rev crossings, SVG.
    Campbell(commands::campbell::Args),
    /// Polynomial fit of a measured mode shape with the thesis's F-test; ElastoDyn coefficients.
    FitShape(commands::fit_shape::Args),
    /// What accelerometers at given stations see: sensitivity matrix, condition number.
    Sensors(commands::sensors::Args),
    /// Design the inverse-model filter: α by the design rule, poles, errors at harmonics, sections.
    DesignFilter(commands::estimators::DesignArgs),
    /// Estimate modal positions and velocities from blade accelerations in a file.
    Estimate(commands::estimate::Args),
    /// Spillover bias gains at the harmonics for given sensors; SVG of the gain along the span.
    Spillover(commands::estimators::SpilloverArgs),
    /// Choose sensor stations: spillover, condition number or effective independence.
    Place(commands::estimators::PlaceArgs),
    /// Identify ARX, Box–Jenkins, OE, ARMAX, PARX models or the periodic flap/bending coefficients.
    Identify(commands::identify::Args),
    /// Resample a record to a lower rate through a zero-phase anti-alias filter.
    Resample(commands::resample::Args),
    /// Spectra: PSD, CSD, FRF (H1, H2) and coherence by Welch averaging.
    Spectrum(commands::spectrum::Args),
    /// The lab data path: decode PCM telemetry, extract tagged-word channels.
    Daq(commands::daq::Args),
    /// Calibrations: the sting balance.
    Calibrate(commands::calibrate::CalibrateArgs),
    /// Import a blade from another tool's file (OpenFAST ElastoDyn) as configuration text.
    Import(commands::import::Args),
    /// List or print the embedded configurations.
    Preset(commands::preset::Args),
    /// Impact test: hammer hits to natural frequencies, mode shapes and `[[blade.shape]]` fits.
    ModalTest(commands::modal_test::Args),
    /// Simulate the rotor and write its time series (CSV or Parquet).
    Simulate(commands::simulate::Args),
    /// The live service: UDP scans in, modal states out, metrics, WebSocket, monitor page.
    Serve(commands::serve::Args),
    /// Send a simulated record as scan datagrams (at its pace × --speed, with --faults).
    Replay(commands::replay::Args),
    /// Reproduce the papers end to end: estimators, spillover, placement, identification, report.
    Study(commands::study::Args),
}

/// `--help` and `--version` print as usual; a command line that cannot be parsed gets one line
/// naming the option and the value (clap's first line, without the usage block), exit status 1.
fn usage_error(e: clap::Error) -> ! {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        e.exit();
    }
    let line = rotorstate_report::render::usage_line(&e.render().to_string());
    let hint = match e.kind() {
        ErrorKind::InvalidSubcommand
        | ErrorKind::UnknownArgument
        | ErrorKind::MissingRequiredArgument => " (see --help)",
        _ => "",
    };
    eprintln!("error: {line}{hint}");
    std::process::exit(1);
}

fn main() {
    rotorstate_io::atomic::install_panic_hook();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => usage_error(e),
    };
    // `serve` handles SIGINT/SIGTERM itself (a graceful stop that closes its recording).
    if !matches!(cli.command, Command::Serve(_)) {
        rotorstate_io::atomic::clean_up_on_signals();
    }
    let result = match cli.command {
        Command::Blade(a) => commands::blade::run(a),
        Command::Campbell(a) => commands::campbell::run(a),
        Command::FitShape(a) => commands::fit_shape::run(a),
        Command::Sensors(a) => commands::sensors::run(a),
        Command::DesignFilter(a) => commands::estimators::design_filter(a),
        Command::Estimate(a) => commands::estimate::run(a),
        Command::Spillover(a) => commands::estimators::spillover(a),
        Command::Place(a) => commands::estimators::place_sensors(a),
        Command::Identify(a) => commands::identify::run(a),
        Command::Resample(a) => commands::resample::run(a),
        Command::Spectrum(a) => commands::spectrum::run(a),
        Command::Daq(a) => commands::daq::run(a),
        Command::Calibrate(a) => commands::calibrate::calibrate_command(a),
        Command::Import(a) => commands::import::run(a),
        Command::Preset(a) => commands::preset::run(a),
        Command::ModalTest(a) => commands::modal_test::run(a),
        Command::Simulate(a) => commands::simulate::run(a),
        Command::Study(a) => commands::study::run(a),
        Command::Serve(a) => commands::serve::run(a),
        Command::Replay(a) => commands::replay::run(a),
    };
    if let Err(e) = result {
        common::report_error(&e);
        std::process::exit(1);
    }
}

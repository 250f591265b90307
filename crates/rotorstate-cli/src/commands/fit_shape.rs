//! `rotorstate fit-shape`: polynomial fit of a measured mode shape with the thesis's F-test.

use std::path::PathBuf;

use anyhow::{Context, Result};
use rotorstate::blade::fit::elastodyn_coefficients;
use rotorstate::blade::{fit_shape, FitOptions};
use rotorstate_io::record::{column, column_any, read_csv};
use rotorstate_report::render::fit_shape as render;

use crate::common::{print_either, JSON_HELP};

/// Arguments of `rotorstate fit-shape`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// CSV with a header: span fraction ξ (column `xi` or `span_fraction`) and η (column `eta`).
    data: PathBuf,
    /// Column of span fractions (default: `xi` or `span_fraction`).
    #[arg(long)]
    xi_column: Option<String>,
    /// Column of shape values (default: `eta`).
    #[arg(long, default_value = "eta")]
    eta_column: String,
    /// Critical F value below which the order stops rising (the thesis uses 4.7).
    #[arg(long, default_value_t = rotorstate::blade::fit::THESIS_CRITICAL_F)]
    critical_f: f64,
    /// Lowest power of ξ (2: no constant or linear term, as for a cantilever).
    #[arg(long, default_value_t = 2)]
    first_power: i32,
    /// Highest power tried (at most 12).
    #[arg(long, default_value_t = 8)]
    max_power: i32,
    #[arg(long, help = JSON_HELP)]
    json: bool,
}

/// Run the subcommand.
pub fn run(args: Args) -> Result<()> {
    let table = read_csv(&args.data)?;
    let source = args.data.display().to_string();
    let (xi_name, xi) = match &args.xi_column {
        Some(c) => (c.as_str(), column(&table, &source, c)?),
        None => column_any(&table, &source, &["xi", "span_fraction"])?,
    };
    let eta = column(&table, &source, &args.eta_column)?;
    let options = FitOptions {
        first_power: args.first_power,
        max_power: args.max_power,
        critical_f: args.critical_f,
    };
    let fit = fit_shape(xi, eta, &options).with_context(|| {
        format!(
            "fitting ξ = {xi_name}, η = {} of {}",
            args.eta_column,
            args.data.display()
        )
    })?;
    let elastodyn = elastodyn_coefficients(xi, eta).ok();
    print_either(
        args.json,
        || render::json(&fit, &options, elastodyn),
        || render::text(&fit, &options, elastodyn, &source),
    )
}

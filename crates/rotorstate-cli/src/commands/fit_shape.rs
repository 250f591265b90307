//! `rotorstate fit-shape`: polynomial fit of a measured mode shape with the thesis's F-test.

use std::path::PathBuf;

use anyhow::{Context, Result};
use rotorstate::blade::fit::elastodyn_coefficients;
use rotorstate::blade::{fit_shape, FitOptions};
use rotorstate_io::record::{column, column_any, read_csv};
use serde_json::json;

use crate::common::{finite, print_json};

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
    /// Print JSON instead of tables.
    #[arg(long)]
    json: bool,
}

/// Run the subcommand.
pub fn run(args: Args) -> Result<()> {
    let table = read_csv(&args.data)?;
    let source = args.data.display().to_string();
    let xi = match &args.xi_column {
        Some(c) => column(&table, &source, c)?,
        None => column_any(&table, &source, &["xi", "span_fraction"])?,
    };
    let eta = column(&table, &source, &args.eta_column)?;
    let options = FitOptions {
        first_power: args.first_power,
        max_power: args.max_power,
        critical_f: args.critical_f,
    };
    let xi_name = match &args.xi_column {
        Some(c) => c.as_str(),
        None if table.get("xi").is_some() => "xi",
        None => "span_fraction",
    };
    let fit = fit_shape(xi, eta, &options).with_context(|| {
        format!(
            "fitting ξ = {xi_name}, η = {} of {}",
            args.eta_column,
            args.data.display()
        )
    })?;
    let elastodyn = elastodyn_coefficients(xi, eta).ok();
    if args.json {
        return print_json(&json!({
            "points": fit.points,
            "order": fit.order,
            "powers": fit.powers,
            "coefficients": fit.coefficients,
            "critical_f": args.critical_f,
            "table": fit.table.iter().map(|s| json!({
                "order": s.order,
                "coefficients": s.coefficients,
                "residual_sum_squares": s.residual_sum_squares,
                "f_statistic": s.f_statistic.map(finite),
            })).collect::<Vec<_>>(),
            "elastodyn_coefficients": elastodyn,
        }));
    }
    println!(
        "{} points from {}; powers of ξ from {}",
        fit.points,
        args.data.display(),
        args.first_power
    );
    println!();
    println!(
        "{:>6} {:>13} {:>22} {:>12}",
        "order", "coefficients", "residual sum of squares", "F"
    );
    for s in &fit.table {
        let f = match s.f_statistic {
            None => "—".to_string(),
            Some(f) if f.is_infinite() => "inf".to_string(),
            Some(f) => format!("{f:.3}"),
        };
        let mark = if s.order == fit.order {
            "  ← selected"
        } else {
            ""
        };
        println!(
            "{:>6} {:>13} {:>22.6e} {:>12}{mark}",
            s.order, s.coefficients, s.residual_sum_squares, f
        );
    }
    println!();
    println!(
        "Selected order {} (the next order's F fell below {} or the highest order was reached):",
        fit.order, args.critical_f
    );
    let terms: Vec<String> = fit
        .powers
        .iter()
        .zip(&fit.coefficients)
        .map(|(p, c)| format!("{c:+.5} ξ^{p}"))
        .collect();
    println!("  η(ξ) = {}", terms.join(" "));
    println!();
    println!("As a modal-blade mode (paste into [blade], add its frequency):");
    println!("  [[blade.shape]]");
    println!("  first_power = {}", fit.powers[0]);
    let c: Vec<String> = fit.coefficients.iter().map(|c| format!("{c:.6}")).collect();
    println!("  coefficients = [{}]", c.join(", "));
    if let Some(e) = elastodyn {
        println!();
        println!("OpenFAST ElastoDyn coefficients (x² … x⁶, rescaled to sum to 1):");
        print!(
            "{}",
            rotorstate::blade::fit::elastodyn_lines("BldFl1Sh", "Flap mode 1", &e)
        );
    }
    Ok(())
}

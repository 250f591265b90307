//! `rotorstate calibrate balance`: the sting-balance calibration (docs/model.md §8.5).

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Subcommand;
use rotorstate::daq::{calibrate, LoadCase, BALANCE_COMPONENTS};
use serde_json::json;

use crate::common::{print_json, write_text};

/// Arguments of `rotorstate calibrate`.
#[derive(clap::Args, Debug)]
pub struct CalibrateArgs {
    #[command(subcommand)]
    action: CalibrateAction,
}

#[derive(Subcommand, Debug)]
enum CalibrateAction {
    /// Sting-balance calibration `y = H x` by least squares from load cases.
    Balance(BalanceArgs),
}

#[derive(clap::Args, Debug)]
struct BalanceArgs {
    /// CSV of the calibration: columns `case`, `zero` (1 for the zero reading of the case, 0 for
    /// loaded samples), loads `X`, `L`, `M`, `Z`, `Y`, `N` and bridge voltages `v1` … `v6` (V).
    cases: PathBuf,
    /// Apply H to a run: CSV with `v1` … `v6` (and optionally `time_s`); zero voltages are the
    /// first row unless `--zero-row` says otherwise.
    #[arg(long)]
    apply: Option<PathBuf>,
    /// Row (from 1) of the run holding the zero reading.
    #[arg(long, default_value_t = 1)]
    zero_row: usize,
    /// Write the run's loads (CSV) here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print JSON instead of tables.
    #[arg(long)]
    json: bool,
}

/// Run `rotorstate calibrate`.
pub fn calibrate_command(args: CalibrateArgs) -> Result<()> {
    let CalibrateAction::Balance(a) = args.action;
    crate::common::guard_outputs(&[Some(&a.cases), a.apply.as_deref()], &[a.out.as_deref()])?;
    let t = rotorstate_io::record::read_csv(&a.cases)?;
    let cases_file = a.cases.display().to_string();
    let col = |n: &str| rotorstate_io::record::column(&t, &cases_file, n);
    let case = col("case")?;
    let zero = col("zero")?;
    let loads: Vec<&[f64]> = BALANCE_COMPONENTS
        .iter()
        .map(|c| col(c))
        .collect::<Result<_, _>>()?;
    let volts: Vec<&[f64]> = (1..=6)
        .map(|i| col(&format!("v{i}")))
        .collect::<Result<_, _>>()?;
    let mut ids: Vec<i64> = case.iter().map(|&c| c as i64).collect();
    ids.dedup();
    let mut cases = Vec::new();
    let mut seen = std::collections::BTreeSet::new();
    for &id in &ids {
        if !seen.insert(id) {
            continue;
        }
        let rows: Vec<usize> = (0..t.rows()).filter(|&r| case[r] as i64 == id).collect();
        let zero_rows: Vec<usize> = rows.iter().copied().filter(|&r| zero[r] > 0.5).collect();
        let load_rows: Vec<usize> = rows.iter().copied().filter(|&r| zero[r] <= 0.5).collect();
        if zero_rows.is_empty() {
            bail!(
                "{}: case {id} has no zero reading (a row with zero = 1)",
                a.cases.display()
            );
        }
        let mean = |cols: &[&[f64]], rs: &[usize]| -> [f64; 6] {
            std::array::from_fn(|c| rs.iter().map(|&r| cols[c][r]).sum::<f64>() / rs.len() as f64)
        };
        cases.push(LoadCase {
            zero_loads: mean(&loads, &zero_rows),
            zero_voltages: mean(&volts, &zero_rows),
            loads: load_rows
                .iter()
                .map(|&r| std::array::from_fn(|c| loads[c][r]))
                .collect(),
            voltages: load_rows
                .iter()
                .map(|&r| std::array::from_fn(|c| volts[c][r]))
                .collect(),
        });
    }
    let cal = calibrate(&cases).with_context(|| a.cases.display().to_string())?;
    let mut run_loads = None;
    if let Some(run) = &a.apply {
        let r = rotorstate_io::record::read_csv(run)?;
        let run_file = run.display().to_string();
        let v: Vec<&[f64]> = (1..=6)
            .map(|i| rotorstate_io::record::column(&r, &run_file, &format!("v{i}")))
            .collect::<Result<_, _>>()?;
        if a.zero_row == 0 || a.zero_row > r.rows() {
            bail!(
                "--zero-row = {} must be between 1 and the run's {} rows",
                a.zero_row,
                r.rows()
            );
        }
        let z: [f64; 6] = std::array::from_fn(|c| v[c][a.zero_row - 1]);
        let samples: Vec<[f64; 6]> = (0..r.rows())
            .map(|k| std::array::from_fn(|c| v[c][k]))
            .collect();
        let y = cal.apply_run(&samples, &z);
        if let Some(out) = &a.out {
            let mut text = String::from("X,L,M,Z,Y,N\n");
            for row in &y {
                text.push_str(
                    &row.iter()
                        .map(|v| v.to_string())
                        .collect::<Vec<_>>()
                        .join(","),
                );
                text.push('\n');
            }
            write_text(out, &text)?;
        }
        run_loads = Some(y);
    }
    let residuals = cal.residuals(&cases);
    let rms: Vec<f64> = (0..6)
        .map(|c| {
            (residuals.iter().map(|r| r[c] * r[c]).sum::<f64>() / residuals.len().max(1) as f64)
                .sqrt()
        })
        .collect();
    if a.json {
        return print_json(&json!({
            "components": BALANCE_COMPONENTS,
            "h": (0..6).map(|i| (0..6).map(|j| cal.h[(i, j)]).collect::<Vec<_>>()).collect::<Vec<_>>(),
            "standard_errors": (0..6).map(|i| (0..6).map(|j| cal.standard_errors[(i, j)]).collect::<Vec<_>>()).collect::<Vec<_>>(),
            "residual_std": cal.residual_std,
            "residual_rms": rms,
            "samples": cal.samples,
            "condition_number": cal.condition_number,
            "cases": cases.len(),
            "run_samples": run_loads.as_ref().map(|y| y.len()),
        }));
    }
    println!(
        "Sting-balance calibration y = H x from {} load cases, {} samples (zero-differenced):",
        cases.len(),
        cal.samples
    );
    println!(
        "{:>4} {}",
        "",
        (1..=6)
            .map(|j| format!("{:>14}", format!("v{j}")))
            .collect::<String>()
    );
    for (i, name) in BALANCE_COMPONENTS.iter().enumerate() {
        println!(
            "{name:>4} {}",
            (0..6)
                .map(|j| format!("{:>14.6e}", cal.h[(i, j)]))
                .collect::<String>()
        );
    }
    println!();
    println!("{:>4} {:>16} {:>16}", "", "residual σ", "residual RMS");
    for (i, name) in BALANCE_COMPONENTS.iter().enumerate() {
        println!("{name:>4} {:>16.6e} {:>16.6e}", cal.residual_std[i], rms[i]);
    }
    println!(
        "condition number of the voltages: {:.3e}",
        cal.condition_number
    );
    if let Some(y) = &run_loads {
        println!(
            "applied to {} run samples{}",
            y.len(),
            a.out
                .as_ref()
                .map(|o| format!(", wrote {}", o.display()))
                .unwrap_or_default()
        );
    }
    Ok(())
}

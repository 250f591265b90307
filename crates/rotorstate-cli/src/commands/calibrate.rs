//! `rotorstate calibrate balance`: the sting-balance calibration (docs/model.md §8.5).

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Subcommand;
use rotorstate::daq::calibrate;
use rotorstate_io::balance::{read_load_cases, read_run_voltages};
use rotorstate_report::render::calibrate::{json, loads_csv, text, Calibrated};

use crate::common::{print_either, write_text, JSON_HELP};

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
    #[arg(long, help = JSON_HELP)]
    json: bool,
}

/// Run `rotorstate calibrate`.
pub fn calibrate_command(args: CalibrateArgs) -> Result<()> {
    let CalibrateAction::Balance(a) = args.action;
    crate::common::guard_outputs(&[Some(&a.cases), a.apply.as_deref()], &[a.out.as_deref()])?;
    let cases = read_load_cases(&a.cases)?;
    let cal = calibrate(&cases).with_context(|| a.cases.display().to_string())?;
    let mut run_samples = None;
    if let Some(run) = &a.apply {
        let v = read_run_voltages(run)?;
        let y = cal.apply_run_zeroed_at(&v, a.zero_row);
        let y = y.map_err(|e| e.renamed(&[("zero_row", "--zero-row")]))?;
        if let Some(out) = &a.out {
            write_text(out, &loads_csv(&y))?;
        }
        run_samples = Some(y.len());
    }
    let rms = cal.residual_rms(&cases);
    let c = Calibrated {
        cal: &cal,
        rms: &rms,
        cases: cases.len(),
        run_samples,
    };
    print_either(a.json, || json(&c), || text(&c, a.out.as_deref()))
}

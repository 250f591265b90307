//! `rotorstate modal-test`: impact-test processing from hammer hits to `[[blade.shape]]`
//! entries of a modal blade (docs/model.md §7, §1.4).

use std::path::PathBuf;

use anyhow::{Context, Result};
use rotorstate::blade::FitOptions;
use rotorstate::config::units::positive_duration;
use rotorstate::modal_test::{
    blade_shape_toml, default_exp_window, process_impact_test, ImpactOptions,
};
use rotorstate_io::impact::{read_impact_file, write_frf_file, ImpactFormat};
use rotorstate_report::render::modal_test::{self as render, ImpactTest};

use crate::common::{print_either, write_text, JSON_HELP};

/// Arguments of `rotorstate modal-test`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Hammer force and response records (see README.md, "Impact testing", for the layouts).
    #[arg(long)]
    input: PathBuf,
    /// Input format: csv (long-format: time_s, force_n, response_mps2[, station_xi][, hit]) or
    /// uff (UFF 58 time records, ASCII or binary). Default: from the extension, `.uff`/`.unv` →
    /// uff, else csv.
    #[arg(long)]
    format: Option<ImpactFormat>,
    /// Force window: time kept after the pulse onset (`0.05s`, `50ms`, or seconds).
    #[arg(long, default_value = "0.05s")]
    force_window: String,
    /// Exponential window time constant on the response (`0.5s`, `500ms`, or seconds).
    /// Default: a quarter of the record length (the window ends at e⁻⁴); a short τ adds much
    /// damping and shifts the peaks of low modes (2.34 Hz: +3.6% at τ = 0.5 s).
    #[arg(long)]
    exp_window: Option<String>,
    /// Number of modes.
    #[arg(long, default_value_t = 2)]
    modes: usize,
    /// Critical F value of the shape-order test (the thesis uses 4.7).
    #[arg(long, default_value_t = rotorstate::blade::fit::THESIS_CRITICAL_F)]
    critical_f: f64,
    /// Highest power of ξ tried in the shape fits.
    #[arg(long, default_value_t = 8)]
    max_power: i32,
    /// Double-hit level as a fraction of the peak force.
    #[arg(long, default_value_t = 0.1)]
    double_hit_fraction: f64,
    /// Force channel full scale, N (default: detect clipping by flat tops).
    #[arg(long)]
    force_full_scale: Option<f64>,
    /// Response channel full scale, m/s² (default: detect clipping by flat tops).
    #[arg(long)]
    response_full_scale: Option<f64>,
    /// Highest frequency searched for peaks, Hz.
    #[arg(long)]
    max_frequency: Option<f64>,
    /// Write the shapes as `[[blade.shape]]` TOML here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write the averaged H1 and coherence per station as UFF 58 (ASCII) here.
    #[arg(long)]
    frf_out: Option<PathBuf>,
    #[arg(long, help = JSON_HELP)]
    json: bool,
}

/// Run the subcommand.
pub fn run(args: Args) -> Result<()> {
    crate::common::guard_outputs(
        &[Some(&args.input)],
        &[args.out.as_deref(), args.frf_out.as_deref()],
    )?;
    let records = read_impact_file(&args.input, args.format)?;
    let options = ImpactOptions {
        force_window: positive_duration(&args.force_window, "--force-window")?,
        exp_window: match &args.exp_window {
            Some(t) => positive_duration(t, "--exp-window")?,
            None => default_exp_window(&records.hits, records.sample_rate),
        },
        modes: args.modes,
        double_hit_fraction: args.double_hit_fraction,
        force_full_scale: args.force_full_scale,
        response_full_scale: args.response_full_scale,
        max_frequency: args.max_frequency,
        fit: FitOptions {
            critical_f: args.critical_f,
            max_power: args.max_power,
            ..FitOptions::default()
        },
        ..ImpactOptions::new(records.sample_rate)
    };
    let result = process_impact_test(&records.hits, &options)
        .with_context(|| format!("processing {}", args.input.display()))?;
    let mut written = Vec::new();
    if let Some(path) = &args.out {
        write_text(path, &blade_shape_toml(&result))?;
        written.push(path.display().to_string());
    }
    if let Some(path) = &args.frf_out {
        write_frf_file(path, &result)?;
        written.push(path.display().to_string());
    }
    let (file, sample_rate) = (&args.input, records.sample_rate);
    let exp_window = options.exp_window;
    let t = ImpactTest {
        result: &result,
        file,
        sample_rate,
        exp_window,
        written: &written,
    };
    print_either(args.json, || render::json(&t), || render::text(&t))
}

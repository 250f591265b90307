//! `rotorstate modal-test`: impact-test processing from hammer hits to `[[blade.shape]]`
//! entries of a modal blade (docs/model.md §7, §1.4).

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use rotorstate::blade::FitOptions;
use rotorstate::modal_test::{
    blade_shape_toml, default_exp_window, process_impact_test, ImpactOptions,
};
use rotorstate_io::impact::{frf_datasets, impact_from_record, impact_from_uff};
use rotorstate_io::record::read_csv;
use rotorstate_io::uff::write_uff58;
use serde_json::json;

use crate::common::{finite, print_json, write_text};

/// Input format of `--input`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Long-format CSV: time_s, force_n, response_mps2[, station_xi][, hit].
    Csv,
    /// UFF 58 time records (ASCII or binary).
    Uff,
}

/// Arguments of `rotorstate modal-test`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Hammer force and response records (see README.md, "Impact testing", for the layouts).
    #[arg(long)]
    input: PathBuf,
    /// Input format (default: from the extension, `.uff`/`.unv` → uff, else csv).
    #[arg(long, value_enum)]
    format: Option<Format>,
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
    /// Print JSON instead of tables.
    #[arg(long)]
    json: bool,
}

/// Seconds from `0.05s`, `50ms` or `0.05`.
fn seconds(text: &str, option: &str) -> Result<f64> {
    let t = text.trim();
    let (number, scale) = if let Some(v) = t.strip_suffix("ms") {
        (v, 1e-3)
    } else if let Some(v) = t.strip_suffix('s') {
        (v, 1.0)
    } else {
        (t, 1.0)
    };
    let v: f64 = number
        .trim()
        .parse()
        .map_err(|_| anyhow::anyhow!("{option} = {text:?} is not a duration (`0.05s`, `50ms`)"))?;
    if !(v.is_finite() && v > 0.0) {
        bail!("{option} = {text} must be a positive duration");
    }
    Ok(v * scale)
}

/// Run the subcommand.
pub fn run(args: Args) -> Result<()> {
    crate::common::guard_outputs(
        &[Some(&args.input)],
        &[args.out.as_deref(), args.frf_out.as_deref()],
    )?;
    let format =
        args.format
            .unwrap_or_else(|| match args.input.extension().and_then(|e| e.to_str()) {
                Some("uff" | "unv") => Format::Uff,
                _ => Format::Csv,
            });
    let records = match format {
        Format::Csv => {
            impact_from_record(&read_csv(&args.input)?, &args.input.display().to_string())?
        }
        Format::Uff => {
            let sets = rotorstate_io::uff::read_uff58_file(&args.input)?;
            impact_from_uff(&sets).with_context(|| format!("reading {}", args.input.display()))?
        }
    };
    let options = ImpactOptions {
        force_window: seconds(&args.force_window, "--force-window")?,
        exp_window: match &args.exp_window {
            Some(t) => seconds(t, "--exp-window")?,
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
        let mut bytes = Vec::new();
        write_uff58(&mut bytes, &frf_datasets(&result), false)?;
        rotorstate_io::write_atomically::<std::io::Error>(path, |w| w.write_all(&bytes))
            .with_context(|| format!("writing {}", path.display()))?;
        written.push(path.display().to_string());
    }
    let xi = result.station_xi();
    let flagged: Vec<_> = result
        .hits
        .iter()
        .filter_map(|h| h.reason().map(|r| (h, r)))
        .collect();
    if args.json {
        return print_json(&json!({
            "sample_rate_hz": records.sample_rate,
            "hits": result.hits.len(),
            "hits_used": result.hits.iter().filter(|h| h.used()).count(),
            "flagged": flagged.iter().map(|(h, r)| json!({
                "hit": h.hit, "label": h.label, "station_xi": h.station, "reason": r,
                "double_hit_s": h.double_hit, "overload": h.overload,
            })).collect::<Vec<_>>(),
            "stations_xi": xi,
            "hits_per_station": result.stations.iter().map(|s| s.hits_used).collect::<Vec<_>>(),
            "force_band_hz": result.force_band,
            "exp_window_s": options.exp_window,
            "modes": result.modes.iter().map(|m| json!({
                "frequency_hz": m.frequency,
                "damping_ratio": m.damping_ratio.map(finite),
                "shape": m.shape,
                "phase_deg": m.phase_deg,
                "fit_order": m.fit.order,
                "fit_first_power": m.fit.powers.first(),
                "fit_coefficients": m.fit.coefficients,
                "fit_table": m.fit.table.iter().map(|s| json!({
                    "order": s.order,
                    "residual_sum_squares": s.residual_sum_squares,
                    "f_statistic": s.f_statistic.map(finite),
                })).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
            "files_written": written,
        }));
    }
    println!(
        "{} hits at {} stations from {} ({:.1} Hz sampling); {} used, {} flagged",
        result.hits.len(),
        xi.len(),
        args.input.display(),
        records.sample_rate,
        result.hits.iter().filter(|h| h.used()).count(),
        flagged.len()
    );
    for (h, r) in &flagged {
        println!(
            "  hit {} (ξ = {}, label {}): {r}",
            h.hit, h.station, h.label
        );
    }
    println!(
        "Exponential window τ = {} s; peaks searched up to {:.2} Hz (force spectrum −20 dB).",
        options.exp_window, result.force_band
    );
    println!();
    println!(
        "{:>5} {:>14} {:>10} {:>10}",
        "mode", "frequency Hz", "damping", "F order"
    );
    for (r, m) in result.modes.iter().enumerate() {
        let z = m
            .damping_ratio
            .map_or("—".to_string(), |z| format!("{z:.4}"));
        println!(
            "{:>5} {:>14.4} {:>10} {:>10}",
            r + 1,
            m.frequency,
            z,
            m.fit.order
        );
    }
    println!();
    print!("{:>8}", "ξ");
    for r in 0..result.modes.len() {
        print!(" {:>10}", format!("η{}", r + 1));
    }
    println!();
    for (i, x) in xi.iter().enumerate() {
        print!("{x:>8.4}");
        for m in &result.modes {
            print!(" {:>10.4}", m.shape[i]);
        }
        println!();
    }
    println!();
    if written.is_empty() {
        println!("As modal-blade modes (paste into a configuration):");
        print!("{}", blade_shape_toml(&result));
    } else {
        println!("Wrote {}", written.join(", "));
    }
    Ok(())
}

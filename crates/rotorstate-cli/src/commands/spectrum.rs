//! `rotorstate spectrum`: Welch PSD, CSD, FRF and coherence with scipy.signal's conventions
//! (docs/model.md §7).

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::ValueEnum;
use rotorstate::spectral::{peaks, Detrend, Quantity, Scaling, SpectralError, WelchSpec, Window};
use serde_json::json;

use super::data::InputArgs;
use crate::common::{print_json, write_text};

/// What to estimate.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum What {
    /// Power spectral density of `--x` (unit²/Hz; unit² with `--scaling spectrum`).
    Psd,
    /// Cross spectral density `conj(X)·Y` of `--x` and `--y`.
    Csd,
    /// Frequency response from `--x` (input) to `--y` (output): H1, H2 and coherence.
    Frf,
    /// Magnitude-squared coherence of `--x` and `--y`.
    Coherence,
}

/// Arguments of `rotorstate spectrum`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// psd, csd, frf or coherence.
    what: What,
    #[command(flatten)]
    input: InputArgs,
    /// First (input) channel.
    #[arg(long)]
    x: String,
    /// Second (output) channel, for csd, frf and coherence.
    #[arg(long)]
    y: Option<String>,
    /// Segment length in samples (also the FFT length).
    #[arg(long, default_value_t = 1024)]
    nperseg: usize,
    /// Overlap in samples (default: half a segment).
    #[arg(long)]
    overlap: Option<usize>,
    /// Window: hann or boxcar.
    #[arg(long, default_value = "hann")]
    window: String,
    /// Scaling: density (unit²/Hz) or spectrum (unit²).
    #[arg(long, default_value = "density")]
    scaling: String,
    /// Remove each segment's mean (constant) or not (none).
    #[arg(long, default_value = "constant")]
    detrend: String,
    /// Write the spectrum as CSV (frequency_hz and one column per quantity).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print JSON instead of a summary.
    #[arg(long)]
    json: bool,
}

/// Run the subcommand.
pub fn run(args: Args) -> Result<()> {
    crate::common::guard_outputs(&[Some(&args.input.input)], &[args.out.as_deref()])?;
    let input = args.input.load()?;
    let x = input.column(&args.x)?;
    let y = match (&args.y, args.what) {
        (Some(c), _) => Some(input.column(c)?),
        (None, What::Psd) => None,
        (None, w) => bail!("spectrum {w:?} needs --y (the second channel)"),
    };
    let spec = WelchSpec {
        fs: 1.0 / input.ts,
        nperseg: args.nperseg,
        noverlap: args.overlap,
        window: match args.window.as_str() {
            "hann" => Window::Hann,
            "boxcar" => Window::Boxcar,
            w => bail!("--window = {w}: expected hann or boxcar"),
        },
        detrend: match args.detrend.as_str() {
            "constant" => Detrend::Constant,
            "none" => Detrend::None,
            d => bail!("--detrend = {d}: expected constant or none"),
        },
        scaling: match args.scaling.as_str() {
            "density" => Scaling::Density,
            "spectrum" => Scaling::Spectrum,
            s => bail!("--scaling = {s}: expected density or spectrum"),
        },
    };
    if let Some(y) = y {
        if y.len() != x.len() {
            bail!(
                "--x {} has {} samples but --y {} has {}",
                args.x,
                x.len(),
                args.y.as_deref().unwrap_or_default(),
                y.len()
            );
        }
    }
    if let Some(o) = args.overlap {
        if o >= args.nperseg {
            bail!(
                "--overlap = {o} must be smaller than --nperseg = {}",
                args.nperseg
            );
        }
    }
    // Sizes are checked against the record before anything is allocated.
    let mut plan = spec.plan_for(x.len()).map_err(|e| match e {
        SpectralError::SegmentLongerThanData { len, nperseg, .. } => anyhow::anyhow!(
            "--nperseg = {nperseg} is longer than the record of {len} samples in {}",
            args.input.input.display()
        ),
        e => e.into(),
    })?;
    let f = plan.frequencies();
    let unit = if spec.scaling == Scaling::Density {
        "unit²/Hz"
    } else {
        "unit²"
    };
    let y_name = args.y.clone().unwrap_or_default();
    // The library names the channels by role (x, y; u, y for the FRF); name the columns and file.
    let file = args.input.input.display().to_string();
    let named = |e: SpectralError| -> anyhow::Error {
        let column = |role: &str| match role {
            "x" | "u" => args.x.clone(),
            _ => y_name.clone(),
        };
        match e {
            SpectralError::ZeroPower { channel, role } => anyhow::anyhow!(
                "{role} column {} has zero power in {file} (every segment is constant after detrending): H1, H2 and the coherence are undefined",
                column(channel)
            ),
            SpectralError::OutOfRange { channel, max } => anyhow::anyhow!(
                "the spectrum of column {} is outside the range of f64 in {file} (its largest |value| is {max:e}): express the data in another unit",
                column(channel)
            ),
            SpectralError::NotFinite { channel, index, value } => anyhow::anyhow!(
                "column {} of {file} row {} = {value} is not finite",
                column(channel),
                index + 1
            ),
            SpectralError::TooFewSegments { segments, len, nperseg } => anyhow::anyhow!(
                "the coherence needs at least 2 segments, but the {len} samples of {file} hold {segments} of --nperseg = {nperseg}: give a smaller --nperseg (a single segment's coherence is 1 whatever the data)"
            ),
            e => e.into(),
        }
    };
    let quantity = match args.what {
        What::Psd => Quantity::Psd,
        What::Csd => Quantity::Csd,
        What::Frf => Quantity::Frf,
        What::Coherence => Quantity::Coherence,
    };
    let columns: Vec<(&str, Vec<f64>)> = plan
        .quantity(quantity, x, y)
        .map_err(named)?
        .into_iter()
        .map(|c| (c.name, c.values))
        .collect();
    if let Some(path) = &args.out {
        let mut text = String::from("frequency_hz");
        for (n, _) in &columns {
            text.push(',');
            text.push_str(n);
        }
        text.push('\n');
        for (i, fi) in f.iter().enumerate() {
            text.push_str(&format!("{fi}"));
            for (_, v) in &columns {
                text.push_str(&format!(",{}", v[i]));
            }
            text.push('\n');
        }
        write_text(path, &text)?;
    }
    if args.json {
        let mut out = json!({
            "what": format!("{:?}", args.what).to_lowercase(),
            "sample_rate_hz": spec.fs,
            "nperseg": spec.nperseg,
            "frequency_hz": f,
        });
        for (n, v) in &columns {
            out[*n] = json!(v);
        }
        return print_json(&out);
    }
    let first = &columns[0].1;
    println!(
        "{:?} of {}{} from {}: {} bins, Δf = {:.4} Hz, fs = {} Hz, {} segments of {} samples ({} window)",
        args.what,
        args.x,
        args.y.as_ref().map(|y| format!(" and {y}")).unwrap_or_default(),
        args.input.input.display(),
        f.len(),
        spec.fs / spec.nperseg as f64,
        spec.fs,
        plan.segments(x.len()),
        spec.nperseg,
        args.window
    );
    if matches!(args.what, What::Psd) {
        let peaks = peaks(first);
        println!("strongest peaks ({unit}):");
        for &i in peaks.iter().take(8) {
            println!("  {:>10.4} Hz   {:.4e}", f[i], first[i]);
        }
    }
    if let Some(path) = &args.out {
        println!("Wrote {}", path.display());
    }
    Ok(())
}

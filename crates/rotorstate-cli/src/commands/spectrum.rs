//! `rotorstate spectrum`: Welch PSD, CSD, FRF and coherence with scipy.signal's conventions
//! (docs/model.md §7).

use std::path::PathBuf;

use anyhow::{anyhow, bail, Result};
use clap::ValueEnum;
use rotorstate::spectral::{Detrend, Quantity, Scaling, SpectralError, WelchSpec, Window};
use rotorstate_report::render::spectrum::{self as render, named_error, Spectrum};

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

/// The choice named `value` of `option`, or an error listing the two choices.
fn pick<T: Copy>(option: &str, value: &str, choices: [(&str, T); 2]) -> Result<T> {
    let [(a, _), (b, _)] = choices;
    let found = choices.iter().find(|c| c.0 == value).map(|c| c.1);
    found.ok_or_else(|| anyhow!("{option} = {value}: expected {a} or {b}"))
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
    let window = [("hann", Window::Hann), ("boxcar", Window::Boxcar)];
    let detrend = [("constant", Detrend::Constant), ("none", Detrend::None)];
    let scaling = [
        ("density", Scaling::Density),
        ("spectrum", Scaling::Spectrum),
    ];
    let spec = WelchSpec {
        fs: 1.0 / input.ts,
        nperseg: args.nperseg,
        noverlap: args.overlap,
        window: pick("--window", &args.window, window)?,
        detrend: pick("--detrend", &args.detrend, detrend)?,
        scaling: pick("--scaling", &args.scaling, scaling)?,
    };
    let y_name = args.y.as_deref().unwrap_or_default();
    if let Some(y) = y.filter(|y| y.len() != x.len()) {
        let (xn, yn) = (x.len(), y.len());
        bail!("--x {} has {xn} samples but --y {y_name} has {yn}", args.x);
    }
    if let Some(o) = args.overlap.filter(|&o| o >= args.nperseg) {
        bail!(
            "--overlap = {o} must be smaller than --nperseg = {}",
            args.nperseg
        );
    }
    let file = args.input.input.display().to_string();
    // Sizes are checked against the record before anything is allocated.
    let mut plan = spec.plan_for(x.len()).map_err(|e| match e {
        SpectralError::SegmentLongerThanData { len, nperseg, .. } => {
            anyhow!("--nperseg = {nperseg} is longer than the record of {len} samples in {file}")
        }
        e => e.into(),
    })?;
    let quantity = match args.what {
        What::Psd => Quantity::Psd,
        What::Csd => Quantity::Csd,
        What::Frf => Quantity::Frf,
        What::Coherence => Quantity::Coherence,
    };
    // The library names the channels by role (x, y; u, y for the FRF); name the columns and file.
    let columns = plan.quantity(quantity, x, y).map_err(|e| {
        named_error(e, &args.x, y_name, &file).map_or_else(anyhow::Error::from, |m| anyhow!(m))
    })?;
    let (f, segments) = (plan.frequencies(), plan.segments(x.len()));
    let (x, y, window) = (&args.x[..], args.y.as_deref(), &args.window[..]);
    let (what, file, spec) = (quantity, &args.input.input, &spec);
    let s = Spectrum {
        what,
        x,
        y,
        file,
        spec,
        segments,
        window,
        f: &f,
        columns: &columns,
    };
    if let Some(path) = &args.out {
        write_text(path, &render::csv(&s))?;
    }
    if args.json {
        return print_json(&render::json(&s));
    }
    print!("{}", render::text(&s, args.out.as_deref()));
    Ok(())
}

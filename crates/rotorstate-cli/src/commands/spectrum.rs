//! `rotorstate spectrum`: Welch PSD, CSD, FRF and coherence with scipy.signal's conventions
//! (docs/model.md §7).

use std::path::PathBuf;

use anyhow::{anyhow, bail, Result};
use rotorstate::spectral::{Detrend, Quantity, Scaling, WelchSpec, Window};
use rotorstate_report::render::spectrum::{self as render, named_error, Spectrum};

use super::data::InputArgs;
use crate::common::{print_either, JSON_HELP};

/// Arguments of `rotorstate spectrum`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// What to estimate: psd (power spectral density of --x, unit²/Hz; unit² with --scaling
    /// spectrum), csd (cross spectral density conj(X)·Y of --x and --y), frf (frequency
    /// response from --x to --y: H1, H2 and coherence) or coherence (magnitude-squared, of --x
    /// and --y).
    what: Quantity,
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
    window: Window,
    /// Scaling: density (unit²/Hz) or spectrum (unit²).
    #[arg(long, default_value = "density")]
    scaling: Scaling,
    /// Remove each segment's mean (constant) or not (none).
    #[arg(long, default_value = "constant")]
    detrend: Detrend,
    /// Write the spectrum as CSV (frequency_hz and one column per quantity), with the settings
    /// (window, segment length, overlap, sample rate, detrend, scaling, units of each column) in
    /// the sidecar FILE.csv.json.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write the plot spectrum.svg into this folder: a PSD or |CSD| in dB over Hz with the n/rev
    /// harmonics marked when the rotor speed is known; an FRF as Bode (H1, H2) over the
    /// coherence; a coherence on 0..1.
    #[arg(long)]
    plots: Option<PathBuf>,
    /// Rotor speed (`8 Hz`, `480 rpm`, or rad/s) for the n/rev marks of the plot (default: the
    /// mean speed of the input's azimuth_rad column, when it has one).
    #[arg(long)]
    rotor_speed: Option<String>,
    #[arg(long, help = JSON_HELP)]
    json: bool,
}

/// Run the subcommand.
pub fn run(args: Args) -> Result<()> {
    crate::common::guard_outputs(&[Some(&args.input.input)], &[args.out.as_deref()])?;
    let rotor_speed = (args.rotor_speed.as_deref())
        .map(|s| rotorstate::config::units::rotor_speed(s, "--rotor-speed"))
        .transpose()?;
    let input = args.input.load()?;
    let column = |name| rotorstate_io::record::column(&input.record, &input.source, name);
    let x = column(&args.x)?;
    let y = match (&args.y, args.what) {
        (Some(c), _) => Some(column(c)?),
        (None, Quantity::Psd) => None,
        (None, w) => bail!("spectrum {w:?} needs --y (the second channel)"),
    };
    let spec = WelchSpec {
        fs: 1.0 / input.ts,
        nperseg: args.nperseg,
        noverlap: args.overlap,
        window: args.window,
        detrend: args.detrend,
        scaling: args.scaling,
    };
    let y_name = args.y.as_deref().unwrap_or_default();
    let file = args.input.input.display().to_string();
    // The library's refusals (sizes, checked against the record before anything is allocated;
    // channels named by role x, y; u, y for the FRF) worded with the options, columns and file.
    let named = |e| {
        let named = named_error(e, &args.x, y_name, &file);
        named.map_or_else(anyhow::Error::from, |m| anyhow!(m))
    };
    let mut plan = spec.plan_for(x.len()).map_err(named)?;
    let columns = plan.quantity(args.what, x, y).map_err(named)?;
    let (f, segments) = (plan.frequencies(), plan.segments(x.len()));
    let unit = |name: Option<&str>| {
        (input.record.series().iter())
            .find(|s| Some(s.name.as_str()) == name)
            .map_or("", |s| s.unit.as_str())
    };
    let (x, y, what, file) = (&args.x[..], args.y.as_deref(), args.what, &args.input.input);
    let s = Spectrum {
        what,
        x,
        y,
        file,
        spec: &spec,
        noverlap: plan.noverlap(),
        units: (unit(Some(x)), unit(y)),
        segments,
        f: &f,
        columns: &columns,
    };
    if let Some(path) = &args.out {
        rotorstate_io::record::write_record(path, &render::record(&s))?;
    }
    if let Some(dir) = &args.plots {
        // The azimuth column's mean speed when no --rotor-speed is given (none: no n/rev marks).
        let from_azimuth = || {
            let source = rotorstate::ident::AzimuthSource::default();
            (rotorstate::ident::RotorAzimuth::from_record(&input.record, &source, input.ts).ok())
                .map(|a| a.mean_speed)
        };
        let speed = rotor_speed.or_else(from_azimuth);
        let svg = render::svg(&s, speed)?;
        rotorstate_io::atomic::write_text_files(dir, [("spectrum.svg", svg)])?;
    }
    print_either(
        args.json,
        || render::json(&s),
        || render::text(&s, args.out.as_deref(), args.plots.as_deref()),
    )
}

//! `rotorstate identify`: ARX, Box–Jenkins, OE, ARMAX, PARX and the thesis's periodic flap and
//! bending coefficients from recorded or estimated states (docs/model.md §6). Arguments → one
//! [`IdentSpec`] → [`Fit::fit`] on the input [`Record`] → the [`IdentReport`] printed.

use anyhow::{bail, Context, Result};
use clap::Subcommand;

use rotorstate::ident::{
    AzimuthSource, Family, Fit, IdentModel, IdentSpec, ParxForm, PemOptions, PeriodicBlade,
    PeriodicSpec, Signals,
};
use rotorstate_report::render::identify as render;

use super::data::{Input, InputArgs};
use crate::common::{print_either, JSON_HELP};

/// Arguments of `rotorstate identify`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    kind: Kind,
}

#[derive(Subcommand, Debug)]
enum Kind {
    /// ARX `A y = B u + e` by QR least squares; `--orders na,nb,nk` (the paper uses 4,2,1).
    Arx(PolyArgs),
    /// Box–Jenkins `y = (B/F) u + (C/D) e` by prediction error; `--orders nb,nc,nd,nf,nk` (paper 2,2,4,4,1).
    Bj(PolyArgs),
    /// Output error `y = (B/F) u + e`; `--orders nb,nf,nk`.
    Oe(PolyArgs),
    /// ARMAX `A y = B u + C e`; `--orders na,nb,nc,nk`.
    Armax(PolyArgs),
    /// Periodic ARX with coefficients periodic in azimuth; `--orders na,nb,nk` and `--harmonics H` or `--per-phase N`.
    Parx(ParxArgs),
    /// The thesis's periodic flap/bending coefficients by recursive UDUᵀ least squares.
    Periodic(PeriodicArgs),
}

#[derive(clap::Args, Debug)]
struct PolyArgs {
    #[command(flatten)]
    input: InputArgs,
    /// Output column.
    #[arg(long)]
    y: String,
    /// Input column(s), comma-separated.
    #[arg(long, value_delimiter = ',', required = true)]
    u: Vec<String>,
    /// Model orders, comma-separated (see the model's help).
    #[arg(
        long,
        value_delimiter = ',',
        required = true,
        allow_negative_numbers = true
    )]
    orders: Vec<i64>,
    /// Write validation plots (SVG) into this folder: residual autocorrelation and residual–input
    /// cross-correlation with 99% bands, simulation against data (a window of a few revolutions
    /// or seconds above whole-record statistics), poles and zeros, and the Bode diagram
    /// (magnitude and phase over a logarithmic frequency axis) against the Welch H1 estimate.
    #[arg(long)]
    plots: Option<std::path::PathBuf>,
    /// bj, oe, armax: prediction errors left out of the criterion at the start of the record
    /// (the predictor starts from zero initial conditions; use this on a record cut from the
    /// middle of a response).
    #[arg(long, default_value_t = 0)]
    transient_samples: usize,
    /// Subtract each column's mean before the fit, so the model describes the motion about the
    /// operating point (the rotor's coning and collective) — MATLAB's `detrend(data, 0)`,
    /// SIPPY's `centering='MeanVal'`. The simulation plot adds the output's mean back.
    #[arg(long)]
    detrend: bool,
    /// Rotor speed (`8 Hz`, `480 rpm`, or rad/s), to give the poles of a polynomial model per
    /// rev (PARX takes the speed from the azimuth).
    #[arg(long)]
    rotor_speed: Option<String>,
    #[arg(long, help = JSON_HELP)]
    json: bool,
}

#[derive(clap::Args, Debug)]
struct ParxArgs {
    #[command(flatten)]
    poly: PolyArgs,
    /// Azimuth column, rad.
    #[arg(long, default_value = "azimuth_rad")]
    azimuth: String,
    /// Take the azimuth from this 1/rev pulse column instead (azimuth 0 at each pulse).
    #[arg(long)]
    pulses: Option<String>,
    /// Fourier form: each coefficient a Fourier series in ψ with this many harmonics.
    #[arg(long, conflicts_with = "per_phase")]
    harmonics: Option<usize>,
    /// Per-phase form: one coefficient set per phase, N samples per revolution.
    #[arg(long)]
    per_phase: Option<usize>,
}

#[derive(clap::Args, Debug)]
struct PeriodicArgs {
    #[command(flatten)]
    input: InputArgs,
    /// Blade whose states are used (columns b{K}_q{j}, b{K}_qd{j}, b{K}_qdd{j}, b{K}_pitch_rad).
    #[arg(long, default_value_t = 1)]
    blade: usize,
    /// Number of blades (to place blade K at ψ + 2π(K−1)/b; default: counted from the columns).
    #[arg(long)]
    blades: Option<usize>,
    /// Modes in the regression.
    #[arg(long, default_value_t = 1)]
    modes: usize,
    /// Harmonics H of each periodic coefficient.
    #[arg(long, default_value_t = 2)]
    harmonics: usize,
    /// Forgetting factor λ of the recursive least squares (1 = none).
    #[arg(long, default_value_t = 1.0)]
    forgetting: f64,
    /// Let each mode's equation use the states of every mode.
    #[arg(long)]
    coupled: bool,
    /// Column suffix of the states, e.g. `_est` to use estimated states.
    #[arg(long, default_value = "")]
    suffix: String,
    /// Take the azimuth from this 1/rev pulse column instead of `azimuth_rad`.
    #[arg(long)]
    pulses: Option<String>,
    #[arg(long, help = JSON_HELP)]
    json: bool,
}

/// Run the subcommand.
pub fn run(args: Args) -> Result<()> {
    let (model, a) = match &args.kind {
        Kind::Arx(a) => (poly(Family::Arx, a)?, a),
        Kind::Bj(a) => (poly(Family::BoxJenkins, a)?, a),
        Kind::Oe(a) => (poly(Family::OutputError, a)?, a),
        Kind::Armax(a) => (poly(Family::Armax, a)?, a),
        Kind::Parx(a) => (parx(a)?, &a.poly),
        Kind::Periodic(a) => return fit_and_print(periodic(a), &a.input, None, a.json),
    };
    fit_and_print(model, &a.input, Some(a), a.json)
}

/// Fit `model` to the input file and print the report (and write the plots a polynomial or
/// PARX model's `poly` arguments ask for).
fn fit_and_print(
    model: IdentModel,
    input: &InputArgs,
    poly: Option<&PolyArgs>,
    json: bool,
) -> Result<()> {
    let rotor_speed_rad_s = (poly.and_then(|p| p.rotor_speed.as_deref()))
        .map(|s| rotorstate::config::units::rotor_speed(s, "--rotor-speed"))
        .transpose()?;
    let plots = poly.and_then(|p| p.plots.as_deref());
    let Input { record, ts, .. } = input.load()?;
    let spec = IdentSpec {
        model,
        sample_time_s: Some(ts),
        rotor_speed_rad_s,
        remove_means: poly.is_some_and(|p| p.detrend),
    };
    let report = spec.fit(&record).with_context(|| {
        let what = render::what(&spec.model);
        format!("identifying {what} from {}", input.input.display())
    })?;
    for w in &report.warnings {
        eprintln!("warning: {w}");
    }
    if let Some(dir) = plots {
        let svgs = rotorstate_report::validation::identification_plots(
            &report,
            &record,
            rotor_speed_rad_s,
        )?;
        rotorstate_io::atomic::write_text_files(dir, svgs)?;
    }
    print_either(
        json,
        || render::json(&report),
        || render::text(&report, plots),
    )
}

fn poly(family: Family, a: &PolyArgs) -> Result<IdentModel> {
    let options = PemOptions {
        transient_samples: a.transient_samples,
        ..PemOptions::default()
    };
    Ok(IdentModel::poly(
        family,
        &a.orders,
        Signals::new(&a.y, &a.u),
        options,
    )?)
}

fn parx(a: &ParxArgs) -> Result<IdentModel> {
    let form = match (a.harmonics, a.per_phase) {
        (Some(h), None) => ParxForm::Fourier { harmonics: h },
        (None, Some(n)) => ParxForm::PerPhase { period: n },
        _ => bail!("give --harmonics H (Fourier form) or --per-phase N (samples per revolution)"),
    };
    let source = AzimuthSource::column_or_pulses(&a.azimuth, a.pulses.as_deref());
    Ok(IdentModel::parx(
        &a.poly.orders,
        form,
        Signals::new(&a.poly.y, &a.poly.u),
        source,
    )?)
}

fn periodic(a: &PeriodicArgs) -> IdentModel {
    IdentModel::Periodic(PeriodicBlade {
        spec: PeriodicSpec {
            coupled: a.coupled,
            lambda: a.forgetting,
            ..PeriodicSpec::new(a.modes, a.harmonics)
        },
        blade: a.blade,
        blades: a.blades,
        suffix: a.suffix.clone(),
        azimuth: AzimuthSource::column_or_pulses("azimuth_rad", a.pulses.as_deref()),
    })
}

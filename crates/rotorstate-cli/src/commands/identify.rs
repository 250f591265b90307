//! `rotorstate identify`: ARX, Box–Jenkins, OE, ARMAX, PARX and the thesis's periodic flap and
//! bending coefficients from recorded or estimated states (docs/model.md §6). Arguments → one
//! [`IdentSpec`] → [`Fit::fit`] on the input [`Record`] → the [`IdentReport`] printed.

use anyhow::{bail, Context, Result};
use clap::Subcommand;
use serde_json::{json, Value};

use rotorstate::ident::{
    AzimuthSource, Family, Fit, FittedModel, FourierCoefficient, IdentModel, IdentReport,
    IdentSpec, ParxForm, PemOptions, PeriodicBlade, PeriodicSpec, Pole, Signals,
};
use rotorstate::record::Record;

use super::data::{Input, InputArgs};
use super::number::num;
use crate::common::{finite, hz, parse_speed, print_json};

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
    /// Rotor speed (`8 Hz`, `480 rpm`, or rad/s), to give the poles of a polynomial model per
    /// rev (PARX takes the speed from the azimuth).
    #[arg(long)]
    rotor_speed: Option<String>,
    /// Print JSON instead of tables.
    #[arg(long)]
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
    /// Print JSON instead of tables.
    #[arg(long)]
    json: bool,
}

/// Run the subcommand.
pub fn run(args: Args) -> Result<()> {
    match args.kind {
        Kind::Arx(a) => poly(Family::Arx, a),
        Kind::Bj(a) => poly(Family::BoxJenkins, a),
        Kind::Oe(a) => poly(Family::OutputError, a),
        Kind::Armax(a) => poly(Family::Armax, a),
        Kind::Parx(a) => parx(a),
        Kind::Periodic(a) => periodic(a),
    }
}

/// The input file as a record and its sample time (s).
fn load(args: &InputArgs) -> Result<(Record, f64)> {
    let Input { record, ts, .. } = args.load()?;
    Ok((record, ts))
}

fn signals(a: &PolyArgs) -> Signals {
    Signals {
        output: a.y.clone(),
        inputs: a.u.clone(),
    }
}

fn azimuth(column: &str, pulses: &Option<String>) -> AzimuthSource {
    match pulses {
        Some(c) => AzimuthSource::Pulses {
            column: c.clone(),
            threshold: None,
        },
        None => AzimuthSource::Column(column.to_string()),
    }
}

/// Fit `model` to the input file and print the report (and write the plots).
fn fit_and_print(
    model: IdentModel,
    input: &InputArgs,
    rotor_speed: Option<&str>,
    plots: Option<&std::path::Path>,
    json: bool,
) -> Result<()> {
    let rotor_speed_rad_s = rotor_speed
        .map(|s| parse_speed(s, "--rotor-speed"))
        .transpose()?;
    let (record, ts) = load(input)?;
    let spec = IdentSpec {
        model,
        sample_time_s: Some(ts),
        rotor_speed_rad_s,
    };
    let report = spec.fit(&record).with_context(|| {
        format!(
            "identifying {} from {}",
            what(&spec.model),
            input.input.display()
        )
    })?;
    for w in &report.warnings {
        eprintln!("warning: {w}");
    }
    if let Some(dir) = plots {
        write_plots(dir, &report, &record)?;
    }
    if json {
        return print_json(&report_json(&report));
    }
    print_report(&report);
    if let Some(dir) = plots {
        println!("validation plots written to {}", dir.display());
    }
    Ok(())
}

/// `a BJ model of y`, `the periodic coefficients of blade 2`.
fn what(model: &IdentModel) -> String {
    match model {
        IdentModel::Poly { spec, signals } => {
            format!("a {} model of {}", spec.family().label(), signals.output)
        }
        IdentModel::Parx { signals, .. } => format!("a PARX model of {}", signals.output),
        IdentModel::Periodic(p) => format!("the periodic coefficients of blade {}", p.blade),
    }
}

fn poly(family: Family, a: PolyArgs) -> Result<()> {
    let options = PemOptions {
        transient_samples: a.transient_samples,
        ..PemOptions::default()
    };
    let model = IdentModel::poly(family, &a.orders, signals(&a), options)?;
    fit_and_print(
        model,
        &a.input,
        a.rotor_speed.as_deref(),
        a.plots.as_deref(),
        a.json,
    )
}

fn parx(a: ParxArgs) -> Result<()> {
    let form = match (a.harmonics, a.per_phase) {
        (Some(h), None) => ParxForm::Fourier { harmonics: h },
        (None, Some(n)) => ParxForm::PerPhase { period: n },
        _ => bail!("give --harmonics H (Fourier form) or --per-phase N (samples per revolution)"),
    };
    let source = azimuth(&a.azimuth, &a.pulses);
    let model = IdentModel::parx(&a.poly.orders, form, signals(&a.poly), source)?;
    let p = &a.poly;
    fit_and_print(
        model,
        &p.input,
        p.rotor_speed.as_deref(),
        p.plots.as_deref(),
        p.json,
    )
}

fn periodic(a: PeriodicArgs) -> Result<()> {
    let model = IdentModel::Periodic(PeriodicBlade {
        spec: PeriodicSpec {
            n_modes: a.modes,
            harmonics: a.harmonics,
            coupled: a.coupled,
            with_constant: true,
            lambda: a.forgetting,
            p0: 1e6,
        },
        blade: a.blade,
        blades: a.blades,
        suffix: a.suffix.clone(),
        azimuth: azimuth("azimuth_rad", &a.pulses),
    });
    fit_and_print(model, &a.input, None, None, a.json)
}

fn write_plots(dir: &std::path::Path, report: &IdentReport, record: &Record) -> Result<()> {
    let plots = rotorstate_report::validation::identification_plots(report, record)?;
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    for (name, svg) in plots {
        crate::common::write_text(&dir.join(name), &svg)?;
    }
    Ok(())
}

fn complex(z: num_complex::Complex64) -> Value {
    json!({"re": finite(z.re), "im": finite(z.im)})
}

fn pole_json(p: &Pole) -> Value {
    json!({
        "z": p.z.map(complex),
        "s_rad_s": complex(p.s),
        "frequency_hz": finite(p.frequency_hz),
        "per_rev": p.per_rev.map(finite),
        "damping_ratio": p.damping_ratio.map(finite),
    })
}

fn series_json(c: &FourierCoefficient) -> Value {
    json!({"constant": c.constant, "cos": c.cos, "sin": c.sin})
}

/// The report as JSON: the figures common to every family, then the family's own.
fn report_json(r: &IdentReport) -> Value {
    let f = &r.figures;
    let mut out = json!({
        "model": r.family.name(),
        "output": r.outputs.first(),
        "inputs": r.inputs,
        "sample_time_s": r.sample_time_s,
        "loss": finite(f.loss), "fpe": finite(f.fpe), "aic": finite(f.aic),
        "fit_percent": finite(f.fit_simulation_percent.unwrap_or(f.fit_one_step_percent)),
        "fit_one_step_percent": finite(f.fit_one_step_percent),
        "fit_simulation_percent": f.fit_simulation_percent.map(finite),
        "samples": f.samples,
        "n_parameters": f.parameters,
        "parameters": r.parameters.iter().map(|p| json!({
            "name": p.name, "value": finite(p.value), "std_error": p.std_error.map(finite),
        })).collect::<Vec<_>>(),
        "condition_number": f.condition_number.map(finite),
        "poles": r.poles.iter().map(pole_json).collect::<Vec<_>>(),
        "largest_pole": finite(r.largest_pole),
        "stable": r.stable,
        "warnings": r.warnings,
    });
    let o = out.as_object_mut().expect("an object");
    if let Some(rotor) = &r.rotor {
        o.insert("rotor_speed_rad_s".into(), finite(rotor.speed_rad_s));
        o.insert("revolutions".into(), finite(rotor.revolutions));
    }
    match &r.model {
        FittedModel::Poly { model, search } => {
            for (k, v) in [
                ("a", json!(model.a)),
                ("b", json!(model.b)),
                ("c", json!(model.c)),
                ("d", json!(model.d)),
                ("f", json!(model.f)),
                ("nk", json!(model.nk)),
            ] {
                o.insert(k.into(), v);
            }
            if let Some(s) = search {
                o.insert("iterations".into(), json!(s.iterations));
                o.insert("convergence".into(), json!(format!("{:?}", s.convergence)));
                o.insert("initial_loss".into(), finite(s.initial_loss));
                o.insert("reflected_roots".into(), json!(s.reflected_roots));
            }
        }
        FittedModel::Parx(fit) => {
            o.insert("form".into(), json!(format!("{:?}", fit.form)));
            o.insert("coefficients".into(), json!(fit.coefficients));
        }
        FittedModel::Periodic { blade, fit } => {
            o.insert("blade".into(), json!(blade));
            let modes = fit.coefficients.iter().enumerate().map(|(j, m)| {
                json!({
                    "mode": j + 1,
                    "stiffness": m.stiffness.iter().map(series_json).collect::<Vec<_>>(),
                    "damping": m.damping.iter().map(series_json).collect::<Vec<_>>(),
                    "pitch": series_json(&m.pitch),
                    "forcing": m.forcing.as_ref().map(series_json),
                })
            });
            o.insert("modes".into(), json!(modes.collect::<Vec<_>>()));
        }
    }
    if let Some(v) = &r.validation {
        let c = |v: &[num_complex::Complex64]| v.iter().map(|z| complex(*z)).collect::<Vec<_>>();
        o.insert(
            "validation".into(),
            json!({
                "autocorrelation_band": v.autocorrelation.band,
                "autocorrelation_outside": v.autocorrelation.outside,
                "lags": v.autocorrelation.lags.len(),
                "cross_correlation_outside": v.cross_correlation.iter().map(|t| t.outside).collect::<Vec<_>>(),
                "poles": v.poles.iter().map(|p| c(p)).collect::<Vec<_>>(),
                "zeros": v.zeros.iter().map(|z| c(z)).collect::<Vec<_>>(),
                "noise_poles": c(&v.noise_poles),
                "noise_zeros": c(&v.noise_zeros),
            }),
        );
    }
    out
}

/// The report as tables.
fn print_report(r: &IdentReport) {
    let f = &r.figures;
    match &r.model {
        FittedModel::Periodic { blade, fit } => print_periodic(*blade, fit, r),
        FittedModel::Parx(fit) => println!(
            "PARX ({:?}) model of {} from {}: {} parameters, {} samples",
            fit.form,
            r.outputs[0],
            r.inputs.join(", "),
            f.parameters,
            f.samples
        ),
        FittedModel::Poly { .. } => {
            println!(
                "{} model of {} from {} ({} samples, Ts = {} s)",
                r.family.label(),
                r.outputs[0],
                r.inputs.join(", "),
                f.samples,
                r.sample_time_s
            );
            println!();
            println!("{:>10} {:>16} {:>14}", "parameter", "value", "std. error");
            for p in &r.parameters {
                let se = p.std_error.map_or("-".to_string(), |s| format!("{s:.3e}"));
                println!("{:>10} {:>16} {se:>14}", p.name, num(p.value, 6));
            }
            println!();
        }
    }
    println!(
        "loss V = {:.6e}   FPE = {:.6e}   AIC = {:.2}",
        f.loss, f.fpe, f.aic
    );
    let one_step = match r.family {
        Family::Periodic => "fit of q̈/Ω² from the measured states",
        _ => "fit, one-step prediction",
    };
    println!("{one_step} = {:.2} %", f.fit_one_step_percent);
    if let Some(s) = f.fit_simulation_percent {
        println!("fit, simulation (input only) = {s:.2} %");
    }
    if let FittedModel::Poly {
        search: Some(s), ..
    } = &r.model
    {
        println!(
            "iterations = {}, stopped on {:?}",
            s.iterations, s.convergence
        );
    }
    if let Some(v) = &r.validation {
        let outside: Vec<usize> = v.cross_correlation.iter().map(|t| t.outside).collect();
        println!(
            "residual whiteness: {} of {} lags outside the 99% band ±{:.4}; residual–input: {outside:?} outside",
            v.autocorrelation.outside,
            v.autocorrelation.lags.len(),
            v.autocorrelation.band
        );
    }
    print_poles(r);
}

fn print_poles(r: &IdentReport) {
    if let Some(rotor) = &r.rotor {
        println!(
            "rotor speed {:.4} rad/s ({:.4} Hz) over {:.2} revolutions",
            rotor.speed_rad_s,
            hz(rotor.speed_rad_s),
            rotor.revolutions
        );
    }
    if !r.poles.is_empty() {
        println!();
        let plane = if r.poles[0].z.is_some() {
            "pole z"
        } else {
            "pole s (rad/s)"
        };
        println!(
            "{plane:>22} {:>14} {:>10} {:>10}",
            "frequency (Hz)", "per rev", "damping ζ"
        );
        for p in &r.poles {
            let z = p.z.unwrap_or(p.s);
            let (re, im) = (num(z.re, 5), num(z.im.abs(), 5));
            let sign = if z.im < 0.0 { '-' } else { '+' };
            let per_rev = p.per_rev.map_or("-".to_string(), |v| num(v, 3));
            let zeta = p.damping_ratio.map_or("-".to_string(), |v| num(v, 4));
            println!(
                "{:>22} {:>14} {per_rev:>10} {zeta:>10}",
                format!("{re} {sign} {im}i"),
                num(p.frequency_hz, 4)
            );
        }
    }
    println!(
        "{} (largest pole magnitude {:.4})",
        if r.stable { "stable" } else { "UNSTABLE" },
        r.largest_pole
    );
}

fn print_periodic(k: usize, fit: &rotorstate::ident::PeriodicFit, r: &IdentReport) {
    let harmonics = fit.coefficients[0].pitch.cos.len();
    println!(
        "Periodic coefficients of blade {k} (UDUᵀ recursive least squares, {} harmonics), docs/model.md §6.4:",
        harmonics
    );
    println!("  q̈_j/Ω² = −M_k(ψ) q − M_c(ψ) q̇/Ω + M_θ(ψ) θ + C(ψ)");
    for j in 0..fit.coefficients.len() {
        println!();
        print!("mode {} {:>14} {:>10}", j + 1, "coefficient", "constant");
        for h in 1..=harmonics {
            print!(" {:>10} {:>10}", format!("cos {h}ψ"), format!("sin {h}ψ"));
        }
        println!();
        let prefix = format!("mode{}.", j + 1);
        let mut rows: Vec<(&str, Vec<f64>)> = Vec::new();
        for p in r.parameters.iter().filter(|p| p.name.starts_with(&prefix)) {
            match p.name[prefix.len()..].strip_suffix("[c0]") {
                Some(name) => rows.push((name, vec![p.value])),
                None => {
                    if let Some(row) = rows.last_mut() {
                        row.1.push(p.value);
                    }
                }
            }
        }
        for (name, values) in rows {
            print!("       {name:>14}");
            for v in values {
                print!(" {:>10}", num(v, 4));
            }
            println!();
        }
    }
    println!();
}

//! `rotorstate identify`: ARX, Box–Jenkins, OE, ARMAX, PARX and the thesis's periodic flap and
//! bending coefficients from recorded or estimated states (docs/model.md §6).

use anyhow::{bail, Context, Result};
use clap::Subcommand;
use num_complex::Complex64;
use std::path::Path;

use rotorstate::ident::{
    arx, fit_percent, fit_periodic, parx, pem, validate, ArxOrders, FitReport, IoData, ParxForm,
    PemOptions, PemOrders, PeriodicSamples, PeriodicSpec, PolyModel,
};
use rotorstate::spectral::WelchSpec;
use serde_json::json;

use super::data::{Input, InputArgs};
use super::number::num;
use crate::common::{finite, print_json};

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
    /// cross-correlation with 99% bands, simulation against data, poles and zeros, frequency
    /// response against the Welch H1 estimate.
    #[arg(long)]
    plots: Option<std::path::PathBuf>,
    /// bj, oe, armax: prediction errors left out of the criterion at the start of the record
    /// (the predictor starts from zero initial conditions; use this on a record cut from the
    /// middle of a response).
    #[arg(long, default_value_t = 0)]
    transient_samples: usize,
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
    /// Print JSON instead of tables.
    #[arg(long)]
    json: bool,
}

/// Run the subcommand.
pub fn run(args: Args) -> Result<()> {
    match args.kind {
        Kind::Arx(a) => poly("arx", a),
        Kind::Bj(a) => poly("bj", a),
        Kind::Oe(a) => poly("oe", a),
        Kind::Armax(a) => poly("armax", a),
        Kind::Parx(a) => run_parx(a),
        Kind::Periodic(a) => run_periodic(a),
    }
}

/// The output column `y` and input columns `u` of `input` as identification data; an error about
/// the data names the file `path`.
fn io_data(input: &Input, path: &Path, y: &str, u: &[String]) -> Result<IoData> {
    let yv = input.table.column(y)?.to_vec();
    let uv = u
        .iter()
        .map(|c| Ok(input.table.column(c)?.to_vec()))
        .collect::<Result<Vec<_>>>()?;
    IoData::new(vec![yv], uv, input.ts, vec![y.to_string()], u.to_vec())
        .with_context(|| path.display().to_string())
}

fn orders_usize(orders: &[i64], names: &str) -> Result<Vec<usize>> {
    let expected = names.split(',').count();
    if orders.len() != expected {
        bail!(
            "--orders {} gives {} numbers; expected {expected}: {names}",
            join(orders),
            orders.len()
        );
    }
    orders
        .iter()
        .zip(names.split(','))
        .map(|(&o, n)| {
            if !(0..=1000).contains(&o) {
                bail!("--orders: {n} = {o} must be between 0 and 1000");
            }
            Ok(o as usize)
        })
        .collect()
}

fn join(v: &[i64]) -> String {
    v.iter()
        .map(|o| o.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

fn poly(kind: &str, a: PolyArgs) -> Result<()> {
    let input = a.input.load()?;
    let data = io_data(&input, &a.input.input, &a.y, &a.u)?;
    let context = || {
        format!(
            "identifying a {} model of {} from {}",
            kind.to_uppercase(),
            a.y,
            a.input.input.display()
        )
    };
    let (model, report, extra) = match kind {
        "arx" => {
            let o = orders_usize(&a.orders, "na,nb,nk")?;
            let m = data.n_inputs();
            let orders =
                ArxOrders::from_signed(o[0] as i64, &vec![o[1] as i64; m], &vec![o[2] as i64; m])?;
            let fit = arx(&data, &orders).with_context(context)?;
            (fit.model, fit.report, json!({}))
        }
        "bj" | "oe" | "armax" => {
            if data.n_inputs() != 1 {
                bail!(
                    "{kind} models take one input; --u names {}",
                    data.n_inputs()
                );
            }
            let orders = match kind {
                "bj" => {
                    let o = orders_usize(&a.orders, "nb,nc,nd,nf,nk")?;
                    PemOrders::bj(o[0], o[1], o[2], o[3], o[4])
                }
                "oe" => {
                    let o = orders_usize(&a.orders, "nb,nf,nk")?;
                    PemOrders::oe(o[0], o[1], o[2])
                }
                _ => {
                    let o = orders_usize(&a.orders, "na,nb,nc,nk")?;
                    PemOrders::armax(o[0], o[1], o[2], o[3])
                }
            };
            let options = PemOptions {
                transient_samples: a.transient_samples,
                ..PemOptions::default()
            };
            let fit = pem(&data, orders, options).with_context(context)?;
            let extra = json!({
                "iterations": fit.iterations,
                "convergence": format!("{:?}", fit.convergence),
                "initial_loss": fit.initial_loss,
                "reflected_roots": fit.reflected_roots,
            });
            (fit.model, fit.report, extra)
        }
        _ => unreachable!("model kinds are fixed by the subcommands"),
    };
    let validation = validate(&model, &data, 25).context("validating the model")?;
    if let Some(dir) = &a.plots {
        write_validation_plots(dir, &model, &data, &validation, &a.y)?;
    }
    let mut extra = extra;
    if let Some(o) = extra.as_object_mut() {
        let c = |v: &[Complex64]| {
            v.iter()
                .map(|z| json!({"re": z.re, "im": z.im}))
                .collect::<Vec<_>>()
        };
        o.insert(
            "validation".into(),
            json!({
                "autocorrelation_band": validation.autocorrelation.band,
                "autocorrelation_outside": validation.autocorrelation.outside,
                "lags": validation.autocorrelation.lags.len(),
                "cross_correlation_outside": validation.cross_correlation.iter().map(|t| t.outside).collect::<Vec<_>>(),
                "poles": validation.poles.iter().map(|p| c(p)).collect::<Vec<_>>(),
                "zeros": validation.zeros.iter().map(|z| c(z)).collect::<Vec<_>>(),
                "noise_poles": c(&validation.noise_poles),
                "noise_zeros": c(&validation.noise_zeros),
            }),
        );
    }
    report_model(kind, &model, &report, extra, &a)
}

/// The validation plots of docs/model.md §6.5, one SVG each.
fn write_validation_plots(
    dir: &std::path::Path,
    model: &PolyModel,
    data: &IoData,
    v: &rotorstate::ident::Validation,
    y_name: &str,
) -> Result<()> {
    use rotorstate_report::validation::{
        correlation_chart, frequency_response_chart, pole_zero_chart, simulation_chart,
    };
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let svg = |name: &str, chart: rotorstate_report::LineChart| -> Result<()> {
        crate::common::write_text(&dir.join(name), &chart.to_svg()?)
    };
    svg(
        "residual_autocorrelation.svg",
        correlation_chart(&v.autocorrelation, "Residual autocorrelation", "r_εε(k)"),
    )?;
    for (i, t) in v.cross_correlation.iter().enumerate() {
        svg(
            &format!("residual_input_correlation_{}.svg", i + 1),
            correlation_chart(
                t,
                &format!("Residual–input cross-correlation, {}", data.u_names()[i]),
                "r_εu(k)",
            ),
        )?;
    }
    let y = data.y(0);
    let u = data.inputs();
    let ys = model.simulate(&u)?;
    let time: Vec<f64> = (0..y.len()).map(|k| k as f64 * data.ts()).collect();
    svg(
        "simulation.svg",
        simulation_chart(&time, y, &ys, v.fit_simulation_percent, y_name),
    )?;
    svg(
        "poles_zeros.svg",
        pole_zero_chart(
            &v.poles[0],
            &v.zeros[0],
            "Poles and zeros of B/(A F), z-plane",
        ),
    )?;
    let nperseg = (y.len() / 8).clamp(16, 1024);
    let mut plan = WelchSpec::new(1.0 / data.ts(), nperseg).plan()?;
    let s = plan.cross_spectra(u[0], y)?;
    let model_response = model.frequency_response(0, &s.frequencies);
    svg(
        "frequency_response.svg",
        frequency_response_chart(&s.frequencies, &model_response, &s.h1()),
    )?;
    Ok(())
}

fn report_model(
    kind: &str,
    model: &PolyModel,
    report: &FitReport,
    extra: serde_json::Value,
    a: &PolyArgs,
) -> Result<()> {
    let std = report.std_errors();
    if a.json {
        let mut out = json!({
            "model": kind,
            "output": a.y,
            "inputs": a.u,
            "sample_time_s": model.ts,
            "a": model.a,
            "b": model.b,
            "c": model.c,
            "d": model.d,
            "f": model.f,
            "nk": model.nk,
            "loss": report.loss,
            "fpe": report.fpe,
            "aic": report.aic,
            "fit_percent": report.fit_simulation_percent.map(finite).unwrap_or(finite(report.fit_one_step_percent)),
            "fit_one_step_percent": finite(report.fit_one_step_percent),
            "fit_simulation_percent": report.fit_simulation_percent.map(finite),
            "samples": report.n_samples,
            "parameters": report.parameter_names.iter().enumerate().map(|(i, n)| json!({
                "name": n, "std_error": finite(std[i]),
            })).collect::<Vec<_>>(),
            "condition_number": finite(report.condition_number),
        });
        if let (Some(o), Some(e)) = (out.as_object_mut(), extra.as_object()) {
            o.extend(e.clone());
        }
        return print_json(&out);
    }
    println!(
        "{} model of {} from {} ({} samples, Ts = {} s)",
        kind.to_uppercase(),
        a.y,
        a.u.join(", "),
        report.n_samples,
        model.ts
    );
    println!();
    let value_of = |name: &str| -> Option<f64> { parameter_value(model, name) };
    println!("{:>10} {:>16} {:>14}", "parameter", "value", "std. error");
    for (i, n) in report.parameter_names.iter().enumerate() {
        match value_of(n) {
            Some(v) => println!("{n:>10} {:>16} {:>14.3e}", num(v, 6), std[i]),
            None => println!("{n:>10} {:>16} {:>14.3e}", "?", std[i]),
        }
    }
    println!();
    println!(
        "loss V = {:.6e}   FPE = {:.6e}   AIC = {:.2}",
        report.loss, report.fpe, report.aic
    );
    println!(
        "fit, one-step prediction = {:.2} %",
        report.fit_one_step_percent
    );
    if let Some(f) = report.fit_simulation_percent {
        println!("fit, simulation (input only) = {f:.2} %");
    }
    if let Some(o) = extra.as_object() {
        if let (Some(it), Some(c)) = (o.get("iterations"), o.get("convergence")) {
            println!("iterations = {it}, stopped on {}", c.as_str().unwrap_or(""));
        }
        if let Some(v) = o.get("validation") {
            println!(
                "residual whiteness: {} of {} lags outside the 99% band ±{:.4}; residual–input: {} outside",
                v["autocorrelation_outside"], v["lags"], v["autocorrelation_band"].as_f64().unwrap_or(f64::NAN), v["cross_correlation_outside"]
            );
        }
    }
    if let Some(dir) = &a.plots {
        println!("validation plots written to {}", dir.display());
    }
    Ok(())
}

/// The value of a named parameter (`a1`, `b1_2`, `c1`, `d3`, `f1_2`) in a model.
fn parameter_value(model: &PolyModel, name: &str) -> Option<f64> {
    let (head, rest) = name.split_at(1);
    let idx = |s: &str| s.parse::<usize>().ok();
    match head {
        "a" => model.a.get(idx(rest)?).copied(),
        "c" => model.c.get(idx(rest)?).copied(),
        "d" => model.d.get(idx(rest)?).copied(),
        "b" | "f" => {
            // `b2` for a single input, `b1_2` (input 1, coefficient 2) for several.
            let (input, k) = rest.split_once('_').unwrap_or(("1", rest));
            let (input, k) = (idx(input)?, idx(k)?);
            if head == "b" {
                model
                    .b
                    .get(input.checked_sub(1)?)?
                    .get(k.checked_sub(1)?)
                    .copied()
            } else {
                model.f.get(input.checked_sub(1)?)?.get(k).copied()
            }
        }
        _ => None,
    }
}

fn run_parx(a: ParxArgs) -> Result<()> {
    let input = a.poly.input.load()?;
    let data = io_data(&input, &a.poly.input.input, &a.poly.y, &a.poly.u)?;
    let psi = input.table.column(&a.azimuth)?;
    let o = orders_usize(&a.poly.orders, "na,nb,nk")?;
    let form = match (a.harmonics, a.per_phase) {
        (Some(h), None) => ParxForm::Fourier { harmonics: h },
        (None, Some(n)) => ParxForm::PerPhase { period: n },
        _ => bail!("give --harmonics H (Fourier form) or --per-phase N (samples per revolution)"),
    };
    let m = data.n_inputs();
    let orders = ArxOrders::from_signed(o[0] as i64, &vec![o[1] as i64; m], &vec![o[2] as i64; m])?;
    let fit = parx(&data, psi, &orders, form).with_context(|| {
        format!(
            "identifying a PARX model from {}",
            a.poly.input.input.display()
        )
    })?;
    let y = data.y(0);
    let inputs = data.inputs();
    let from = orders.max_lag();
    let one_step = fit_percent(y, &fit.predict(y, &inputs, psi), from);
    let simulation = fit_percent(y, &fit.simulate(&inputs, psi), from);
    if a.poly.json {
        return print_json(&json!({
            "model": "parx",
            "form": format!("{form:?}"),
            "loss": fit.loss, "fpe": fit.fpe, "aic": fit.aic,
            "fit_one_step_percent": finite(one_step),
            "fit_simulation_percent": finite(simulation),
            "fit_percent": finite(simulation),
            "coefficients": fit.coefficients,
            "samples": fit.n_samples,
            "parameters": fit.n_params,
            "condition_number": finite(fit.condition_number),
        }));
    }
    println!(
        "PARX ({form:?}) model of {} from {}: {} parameters, {} samples",
        a.poly.y,
        a.poly.u.join(", "),
        fit.n_params,
        fit.n_samples
    );
    println!(
        "loss V = {:.6e}   FPE = {:.6e}   AIC = {:.2}",
        fit.loss, fit.fpe, fit.aic
    );
    println!("fit, one-step prediction = {one_step:.2} %");
    println!("fit, simulation (input only) = {simulation:.2} %");
    Ok(())
}

fn run_periodic(a: PeriodicArgs) -> Result<()> {
    let input = a.input.load()?;
    let t = &input.table;
    let blades = match a.blades {
        Some(b) if b == 0 || b > MAX_BLADES => {
            bail!("--blades = {b} must be between 1 and {MAX_BLADES}")
        }
        Some(b) => b,
        None => (1..=12)
            .take_while(|k| t.column(&format!("b{k}_q1{}", a.suffix)).is_ok())
            .count()
            .max(1),
    };
    if a.blade == 0 || a.blade > blades {
        bail!(
            "--blade = {} must be between 1 and the {blades} blades",
            a.blade
        );
    }
    let k = a.blade;
    let psi_ref = t.column("azimuth_rad")?;
    let offset = 2.0 * std::f64::consts::PI * (k - 1) as f64 / blades as f64;
    let psi: Vec<f64> = psi_ref.iter().map(|p| p + offset).collect();
    // Rotor speed from the azimuth record: dψ/dt by central differences of the unwrapped azimuth.
    let unwrapped = unwrap(psi_ref);
    let n = unwrapped.len();
    let omega: Vec<f64> = (0..n)
        .map(|i| {
            let (i0, i1) = (i.saturating_sub(1), (i + 1).min(n - 1));
            (unwrapped[i1] - unwrapped[i0]) / ((i1 - i0) as f64 * input.ts)
        })
        .collect();
    check_periodic_counts(&a, &input)?;
    let col = |name: String| -> Result<&[f64]> { Ok(t.column(&name)?) };
    let q: Vec<&[f64]> = (1..=a.modes)
        .map(|j| col(format!("b{k}_q{j}{}", a.suffix)))
        .collect::<Result<_>>()?;
    let qd: Vec<&[f64]> = (1..=a.modes)
        .map(|j| col(format!("b{k}_qd{j}{}", a.suffix)))
        .collect::<Result<_>>()?;
    let qdd: Vec<&[f64]> = (1..=a.modes)
        .map(|j| col(format!("b{k}_qdd{j}{}", a.suffix)))
        .collect::<Result<_>>()?;
    let theta = col(format!("b{k}_pitch_rad"))?;
    let spec = PeriodicSpec {
        n_modes: a.modes,
        harmonics: a.harmonics,
        coupled: a.coupled,
        with_constant: true,
        lambda: a.forgetting,
        p0: 1e6,
    };
    let samples = PeriodicSamples {
        psi: &psi,
        omega: &omega,
        q: &q,
        qdot: &qd,
        qddot: &qdd,
        theta,
    };
    let fit = fit_periodic(spec, samples).with_context(|| a.input.input.display().to_string())?;
    let series = |c: &rotorstate::ident::FourierCoefficient| json!({"constant": c.constant, "cos": c.cos, "sin": c.sin});
    if a.json {
        return print_json(&json!({
            "blade": k,
            "rotor_speed_rad_s": omega.iter().sum::<f64>() / n as f64,
            "modes": fit.coefficients.iter().enumerate().map(|(j, m)| json!({
                "mode": j + 1,
                "stiffness": m.stiffness.iter().map(series).collect::<Vec<_>>(),
                "damping": m.damping.iter().map(series).collect::<Vec<_>>(),
                "pitch": series(&m.pitch),
                "forcing": m.forcing.as_ref().map(series),
            })).collect::<Vec<_>>(),
        }));
    }
    println!(
        "Periodic coefficients of blade {k} (UDUᵀ recursive least squares, λ = {}, {} harmonics), docs/model.md §6.4:",
        a.forgetting, a.harmonics
    );
    println!("  q̈_j/Ω² = −M_k(ψ) q − M_c(ψ) q̇/Ω + M_θ(ψ) θ + C(ψ)");
    for (j, m) in fit.coefficients.iter().enumerate() {
        println!();
        print!("mode {} {:>14} {:>10}", j + 1, "coefficient", "constant");
        for h in 1..=a.harmonics {
            print!(" {:>10} {:>10}", format!("cos {h}ψ"), format!("sin {h}ψ"));
        }
        println!();
        let mut rows: Vec<(String, &rotorstate::ident::FourierCoefficient)> = Vec::new();
        for (i, c) in m.stiffness.iter().enumerate() {
            rows.push((
                if m.stiffness.len() > 1 {
                    format!("M_k,{}", i + 1)
                } else {
                    "M_k".into()
                },
                c,
            ));
        }
        for (i, c) in m.damping.iter().enumerate() {
            rows.push((
                if m.damping.len() > 1 {
                    format!("M_c,{}", i + 1)
                } else {
                    "M_c".into()
                },
                c,
            ));
        }
        rows.push(("M_θ".into(), &m.pitch));
        if let Some(c) = &m.forcing {
            rows.push(("C".into(), c));
        }
        for (name, c) in rows {
            print!("       {name:>14} {:>10}", num(c.constant, 4));
            for (cc, ss) in c.cos.iter().zip(&c.sin) {
                print!(" {:>10} {:>10}", num(*cc, 4), num(*ss, 4));
            }
            println!();
        }
    }
    Ok(())
}

/// Largest `--blades` of `identify periodic`.
const MAX_BLADES: usize = 100;

/// Refuse `--modes` of `identify periodic` beyond the modes whose state columns the file holds
/// (the regression itself checks the ranges of `--modes` and `--harmonics`).
fn check_periodic_counts(a: &PeriodicArgs, input: &Input) -> Result<()> {
    let k = a.blade;
    let has = |j: usize| {
        ["q", "qd", "qdd"].iter().all(|s| {
            input
                .table
                .column(&format!("b{k}_{s}{j}{}", a.suffix))
                .is_ok()
        })
    };
    let available = (1..=a.modes).take_while(|&j| has(j)).count();
    if available < a.modes {
        bail!(
            "--modes = {} but {} holds the states (b{k}_q{{j}}{s}, b{k}_qd{{j}}{s}, b{k}_qdd{{j}}{s}) of {available} mode(s) of blade {k}",
            a.modes,
            a.input.input.display(),
            s = a.suffix
        );
    }
    Ok(())
}

/// Unwrap an angle record (rad) so that it has no jumps of more than π.
fn unwrap(psi: &[f64]) -> Vec<f64> {
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut out = Vec::with_capacity(psi.len());
    let mut shift = 0.0;
    for (i, &p) in psi.iter().enumerate() {
        if i > 0 {
            let d = p - psi[i - 1];
            shift -= two_pi * (d / two_pi).round();
        }
        out.push(p + shift);
    }
    out
}

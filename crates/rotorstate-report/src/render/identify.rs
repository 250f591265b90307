//! `rotorstate identify`: an [`IdentReport`] (docs/model.md §6.6) as JSON and as tables.

use std::fmt::{self, Write};

use rotorstate::ident::{
    Family, FittedModel, FourierCoefficient, IdentModel, IdentReport, PeriodicFit, Pole,
};
use serde_json::{json, Value};

use super::format::{complex, finite, hz, num};

/// What is identified, for messages: `a BJ model of y`, `the periodic coefficients of blade 2`.
pub fn what(model: &IdentModel) -> String {
    match model {
        IdentModel::Poly { spec, signals } => {
            let label = spec.family().label();
            // "an ARX", "an OE", "an ARMAX", "a Box–Jenkins": the letters as they are read
            let article = if label.starts_with(['A', 'E', 'I', 'O', 'U']) {
                "an"
            } else {
                "a"
            };
            format!("{article} {label} model of {}", signals.output)
        }
        IdentModel::Parx { signals, .. } => format!("a PARX model of {}", signals.output),
        IdentModel::Periodic(p) => format!("the periodic coefficients of blade {}", p.blade),
    }
}

/// A pole as JSON: `z` (discrete models), `s_rad_s` (rad/s), `frequency_hz`, `per_rev` (when
/// the rotor speed is known) and `damping_ratio` (docs/model.md §6.6).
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

/// The report as JSON: the figures common to every family (loss, FPE, AIC, fits in %,
/// parameters, poles), then the family's own (polynomials, PARX coefficients or the periodic
/// coefficients per mode) and the validation (docs/model.md §6.5, §6.6).
pub fn json(r: &IdentReport) -> Value {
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
        "removed_means": r.removed_means.iter().map(|m| finite(*m)).collect::<Vec<_>>(),
    });
    if let Some(o) = out.as_object_mut() {
        if let Some(rotor) = &r.rotor {
            o.insert("rotor_speed_rad_s".into(), finite(rotor.speed_rad_s));
            o.insert("revolutions".into(), finite(rotor.revolutions));
        }
        o.extend(model_json(&r.model));
        if let Some(v) = &r.validation {
            let c =
                |v: &[num_complex::Complex64]| v.iter().map(|z| complex(*z)).collect::<Vec<_>>();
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
    }
    out
}

/// The family's own JSON keys: polynomials `a`…`f`, `nk` and the search (BJ, OE, ARMAX), the
/// PARX form and coefficients, or the periodic coefficients per mode (docs/model.md §6.1–§6.4).
fn model_json(model: &FittedModel) -> Vec<(String, Value)> {
    let mut o: Vec<(String, Value)> = Vec::new();
    match model {
        FittedModel::Poly { model, search } => {
            for (k, v) in [
                ("a", json!(model.a)),
                ("b", json!(model.b)),
                ("c", json!(model.c)),
                ("d", json!(model.d)),
                ("f", json!(model.f)),
                ("nk", json!(model.nk)),
            ] {
                o.push((k.into(), v));
            }
            if let Some(s) = search {
                o.push(("iterations".into(), json!(s.iterations)));
                o.push(("convergence".into(), json!(format!("{:?}", s.convergence))));
                o.push(("initial_loss".into(), finite(s.initial_loss)));
                o.push(("reflected_roots".into(), json!(s.reflected_roots)));
            }
        }
        FittedModel::Parx(fit) => {
            o.push(("form".into(), json!(format!("{:?}", fit.form))));
            o.push(("coefficients".into(), json!(fit.coefficients)));
        }
        FittedModel::Periodic { blade, fit } => {
            o.push(("blade".into(), json!(blade)));
            let modes = fit.coefficients.iter().enumerate().map(|(j, m)| {
                json!({
                    "mode": j + 1,
                    "stiffness": m.stiffness.iter().map(series_json).collect::<Vec<_>>(),
                    "damping": m.damping.iter().map(series_json).collect::<Vec<_>>(),
                    "pitch": series_json(&m.pitch),
                    "forcing": m.forcing.as_ref().map(series_json),
                })
            });
            o.push(("modes".into(), json!(modes.collect::<Vec<_>>())));
        }
    }
    o
}

/// The report as tables: the parameters, loss, FPE, AIC, fits (%), the validation's whiteness
/// counts and the poles (frequency Hz, per rev, damping ratio), docs/model.md §6.6; then where
/// the validation plots were written, if they were (`plots`).
pub fn text(r: &IdentReport, plots: Option<&std::path::Path>) -> String {
    let mut s = String::new();
    // Writing into a String cannot fail.
    let _ = write_report(&mut s, r);
    if let Some(dir) = plots {
        let _ = writeln!(s, "validation plots written to {}", dir.display());
    }
    s
}

fn write_report(o: &mut String, r: &IdentReport) -> fmt::Result {
    let f = &r.figures;
    match &r.model {
        FittedModel::Periodic { blade, fit } => write_periodic(o, *blade, fit, r)?,
        FittedModel::Parx(fit) => writeln!(
            o,
            "PARX ({:?}) model of {} from {}: {} parameters, {} samples",
            fit.form,
            r.outputs[0],
            r.inputs.join(", "),
            f.parameters,
            f.samples
        )?,
        FittedModel::Poly { .. } => {
            writeln!(
                o,
                "{} model of {} from {} ({} samples, Ts = {} s)",
                r.family.label(),
                r.outputs[0],
                r.inputs.join(", "),
                f.samples,
                r.sample_time_s
            )?;
            writeln!(o)?;
            writeln!(
                o,
                "{:>10} {:>16} {:>14}",
                "parameter", "value", "std. error"
            )?;
            for p in &r.parameters {
                let se = p.std_error.map_or("-".to_string(), |s| format!("{s:.3e}"));
                writeln!(o, "{:>10} {:>16} {se:>14}", p.name, num(p.value, 6))?;
            }
            writeln!(o)?;
        }
    }
    if !r.removed_means.is_empty() {
        let names = r.outputs.iter().take(1).chain(&r.inputs);
        let means: Vec<String> = (names.zip(&r.removed_means))
            .map(|(n, m)| format!("{n} {}", num(*m, 6)))
            .collect();
        writeln!(o, "means removed before the fit: {}", means.join(", "))?;
    }
    writeln!(
        o,
        "loss V = {:.6e}   FPE = {:.6e}   AIC = {:.2}",
        f.loss, f.fpe, f.aic
    )?;
    let one_step = match r.family {
        Family::Periodic => "fit of q̈/Ω² from the measured states",
        _ => "fit, one-step prediction",
    };
    writeln!(o, "{one_step} = {:.2} %", f.fit_one_step_percent)?;
    if let Some(s) = f.fit_simulation_percent {
        writeln!(o, "fit, simulation (input only) = {s:.2} %")?;
    }
    if let FittedModel::Poly {
        search: Some(s), ..
    } = &r.model
    {
        writeln!(
            o,
            "iterations = {}, stopped on {:?}",
            s.iterations, s.convergence
        )?;
    }
    if let Some(v) = &r.validation {
        let outside: Vec<usize> = v.cross_correlation.iter().map(|t| t.outside).collect();
        writeln!(
            o,
            "residual whiteness: {} of {} lags outside the 99% band ±{:.4}; residual–input: {outside:?} outside",
            v.autocorrelation.outside,
            v.autocorrelation.lags.len(),
            v.autocorrelation.band
        )?;
    }
    write_poles(o, r)
}

fn write_poles(o: &mut String, r: &IdentReport) -> fmt::Result {
    if let Some(rotor) = &r.rotor {
        writeln!(
            o,
            "rotor speed {:.4} rad/s ({:.4} Hz) over {:.2} revolutions",
            rotor.speed_rad_s,
            hz(rotor.speed_rad_s),
            rotor.revolutions
        )?;
    }
    if let Some(first) = r.poles.first() {
        writeln!(o)?;
        let plane = if first.z.is_some() {
            "pole z"
        } else {
            "pole s (rad/s)"
        };
        writeln!(
            o,
            "{plane:>22} {:>14} {:>10} {:>10}",
            "frequency (Hz)", "per rev", "damping ζ"
        )?;
        for p in &r.poles {
            let z = p.z.unwrap_or(p.s);
            let (re, im) = (num(z.re, 5), num(z.im.abs(), 5));
            let sign = if z.im < 0.0 { '-' } else { '+' };
            let per_rev = p.per_rev.map_or("-".to_string(), |v| num(v, 3));
            let zeta = p.damping_ratio.map_or("-".to_string(), |v| num(v, 4));
            writeln!(
                o,
                "{:>22} {:>14} {per_rev:>10} {zeta:>10}",
                format!("{re} {sign} {im}i"),
                num(p.frequency_hz, 4)
            )?;
        }
    }
    writeln!(
        o,
        "{} (largest pole magnitude {:.4})",
        if r.stable { "stable" } else { "UNSTABLE" },
        r.largest_pole
    )
}

/// The periodic coefficients of blade `k` per mode: constant, then cos/sin of each harmonic
/// (docs/model.md §6.4).
fn write_periodic(o: &mut String, k: usize, fit: &PeriodicFit, r: &IdentReport) -> fmt::Result {
    let harmonics = fit.coefficients.first().map_or(0, |c| c.pitch.cos.len());
    writeln!(
        o,
        "Periodic coefficients of blade {k} (UDUᵀ recursive least squares, {} harmonics), docs/model.md §6.4:",
        harmonics
    )?;
    writeln!(o, "  q̈_j/Ω² = −M_k(ψ) q − M_c(ψ) q̇/Ω + M_θ(ψ) θ + C(ψ)")?;
    for j in 0..fit.coefficients.len() {
        writeln!(o)?;
        write!(o, "mode {} {:>14} {:>10}", j + 1, "coefficient", "constant")?;
        for h in 1..=harmonics {
            write!(
                o,
                " {:>10} {:>10}",
                format!("cos {h}ψ"),
                format!("sin {h}ψ")
            )?;
        }
        writeln!(o)?;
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
            write!(o, "       {name:>14}")?;
            for v in values {
                write!(o, " {:>10}", num(v, 4))?;
            }
            writeln!(o)?;
        }
    }
    writeln!(o)
}

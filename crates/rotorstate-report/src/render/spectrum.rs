//! `rotorstate spectrum` (docs/model.md §7.1): a Welch spectrum as a Record (CSV with its
//! settings in the sidecar), JSON, a text summary with its strongest peaks and a plot, and the
//! library's errors worded with the column names.

use std::f64::consts::TAU;
use std::fmt::Write;
use std::path::Path;

use num_complex::Complex64;
use rotorstate::record::{Record, Series};
use rotorstate::spectral::{peaks, Quantity, Scaling, SpectralError, SpectrumColumn, WelchSpec};
use serde_json::{json, Value};

use crate::plot::{stacked_svg, LineChart, PlotError, Series as Line};
use crate::validation::{bode_charts, coherence_chart, Bode};

/// A computed spectrum with what it was computed from.
#[derive(Debug, Clone, Copy)]
pub struct Spectrum<'a> {
    /// Which estimate.
    pub what: Quantity,
    /// The first (input) column's name.
    pub x: &'a str,
    /// The second (output) column's name, if any.
    pub y: Option<&'a str>,
    /// The input file, for the summary.
    pub file: &'a Path,
    /// The estimate's settings: sample rate `fs` (Hz), segment length `nperseg`, scaling.
    pub spec: &'a WelchSpec,
    /// The overlap used, samples (the plan's: `nperseg / 2` when the spec gives none).
    pub noverlap: usize,
    /// The units of the `x` and `y` columns (`""` when the file does not say).
    pub units: (&'a str, &'a str),
    /// Segments averaged.
    pub segments: usize,
    /// Frequencies, Hz.
    pub f: &'a [f64],
    /// The quantity's columns, a value per frequency.
    pub columns: &'a [SpectrumColumn],
}

/// Lower-case name of a quantity (`psd`, `csd`, `frf`, `coherence`).
fn name(q: Quantity) -> String {
    format!("{q:?}").to_lowercase()
}

/// The unit of each column of the spectrum (docs/model.md §11): `Hz` for `frequency_hz`; the
/// input's unit squared per Hz (`density`) or squared (`spectrum`) for `psd`, the product of
/// the units for `csd_re`/`csd_im`, the output's unit per the input's for the FRF magnitudes,
/// `deg` for the phases and `1` for the coherence. A column whose unit the file does not give
/// is written `unit(name)`.
pub fn column_units(s: &Spectrum<'_>) -> Vec<(String, String)> {
    let unit = |u: &str, name: &str| {
        if u.is_empty() {
            format!("unit({name})")
        } else {
            u.to_string()
        }
    };
    let (ux, uy) = (unit(s.units.0, s.x), unit(s.units.1, s.y.unwrap_or(s.x)));
    let per = match s.spec.scaling {
        Scaling::Density => "/Hz",
        Scaling::Spectrum => "",
    };
    // A dimensionless unit `1` drops out of products and quotients.
    let product = |a: &str, b: &str| match (a, b) {
        ("1", "1") => "1".to_string(),
        ("1", u) | (u, "1") => u.to_string(),
        _ if a == b => format!("({a})^2"),
        _ => format!("({a})·({b})"),
    };
    let quotient = |a: &str, b: &str| match (a, b) {
        (_, "1") => a.to_string(),
        _ if a == b => "1".to_string(),
        _ => format!("({a})/({b})"),
    };
    let mut out = vec![("frequency_hz".to_string(), "Hz".to_string())];
    for c in s.columns {
        let u = match c.name {
            "psd" => format!("{}{per}", product(&ux, &ux)),
            "csd_re" | "csd_im" => format!("{}{per}", product(&ux, &uy)),
            "h1_magnitude" | "h2_magnitude" => quotient(&uy, &ux),
            "h1_phase_deg" | "h2_phase_deg" => "deg".to_string(),
            _ => "1".to_string(),
        };
        out.push((c.name.to_string(), u));
    }
    out
}

/// The settings of the estimate, the sidecar's `rotorstate.spectrum`: `what`, `x`, `y`, the
/// input `file`, `sample_rate_hz`, `nperseg`, `noverlap`, `window`, `detrend`, `scaling`,
/// `segments`, `frequency_resolution_hz` (`fs/nperseg`) and `units` (column → unit,
/// [`column_units`]).
pub fn settings(s: &Spectrum<'_>) -> Value {
    let units: serde_json::Map<String, Value> = (column_units(s).into_iter())
        .map(|(c, u)| (c, Value::String(u)))
        .collect();
    json!({
        "what": name(s.what),
        "x": s.x,
        "y": s.y,
        "file": s.file.display().to_string(),
        "sample_rate_hz": s.spec.fs,
        "nperseg": s.spec.nperseg,
        "noverlap": s.noverlap,
        "window": s.spec.window.name(),
        "detrend": s.spec.detrend.name(),
        "scaling": s.spec.scaling.name(),
        "segments": s.segments,
        "frequency_resolution_hz": s.spec.fs / s.spec.nperseg as f64,
        "units": units,
    })
}

/// The spectrum as a Record: `frequency_hz` and one column per quantity, each with its unit
/// ([`column_units`]), the settings in the metadata under `rotorstate.spectrum` ([`settings`])
/// and the input file as `rotorstate.source` — written as CSV, the settings go to the sidecar
/// `<file>.json` like every CSV table's metadata.
pub fn record(s: &Spectrum<'_>) -> Record {
    let units = column_units(s);
    let values = std::iter::once(s.f.to_vec()).chain(s.columns.iter().map(|c| c.values.clone()));
    let series: Vec<Series> = (units.into_iter().zip(values))
        .map(|((name, unit), values)| Series { name, unit, values })
        .collect();
    // Names are distinct and every column has a value per frequency.
    let mut record = Record::new(series).expect("the spectrum's columns agree");
    record
        .metadata
        .insert("rotorstate.spectrum".into(), settings(s).to_string());
    record.metadata.insert(
        rotorstate::record::META_SOURCE.into(),
        s.file.display().to_string(),
    );
    record
}

fn column<'a>(s: &'a Spectrum<'_>, name: &str) -> Option<&'a [f64]> {
    s.columns
        .iter()
        .find(|c| c.name == name)
        .map(|c| c.values.as_slice())
}

/// The plot of a spectrum, as SVG: a PSD (or the magnitude of a CSD) in dB
/// (`10 log10`, re 1 of the column's unit) over a linear frequency axis in Hz, the DC bin left
/// out and the axis held to 160 dB below the peak, with the `n/rev` harmonics dashed and
/// labelled when the rotor speed `rotor_speed` (rad/s) is known; an FRF as the Bode diagram of
/// H1 and H2 above the coherence; a coherence on 0..1 (docs/model.md §7.1).
///
/// # Errors
/// [`PlotError`] when nothing can be drawn (every value zero or not finite).
pub fn svg(s: &Spectrum<'_>, rotor_speed: Option<f64>) -> Result<String, PlotError> {
    let units = column_units(s);
    let coherence = column(s, "coherence").map(|c| coherence_chart(s.f, c, s.segments));
    let charts: Vec<LineChart> = match s.what {
        Quantity::Psd | Quantity::Csd => {
            let (label, values, unit) = match column(s, "psd") {
                Some(p) => ("PSD", p.to_vec(), &units[1].1),
                None => {
                    let (re, im) = (column(s, "csd_re"), column(s, "csd_im"));
                    let mag = (re.unwrap_or_default().iter().zip(im.unwrap_or_default()))
                        .map(|(a, b)| a.hypot(*b))
                        .collect();
                    ("|CSD|", mag, &units[1].1)
                }
            };
            vec![level_chart(s, label, &values, unit, rotor_speed)]
        }
        Quantity::Frf => {
            let bode = |m: &str, p: &str| {
                let g: Vec<Complex64> = (column(s, m).unwrap_or_default().iter())
                    .zip(column(s, p).unwrap_or_default())
                    .map(|(m, p)| Complex64::from_polar(*m, p.to_radians()))
                    .collect();
                Bode::of(s.f, &g)
            };
            let (h1, h2) = (
                bode("h1_magnitude", "h1_phase_deg"),
                bode("h2_magnitude", "h2_phase_deg"),
            );
            let mut charts = bode_charts(&h1, Some((&h2, "H2 = G_yy/G_yx"))).to_vec();
            charts[0].title = format!("FRF from {} to {} (Welch H1, H2)", s.x, s.y.unwrap_or(""));
            charts[0].series[0].label = "H1 = G_xy/G_xx".into();
            charts[1].series[0].label = "H1".into();
            charts[1].series[1].label = "H2".into();
            charts.extend(coherence);
            charts
        }
        Quantity::Coherence => coherence.into_iter().collect(),
    };
    stacked_svg(&charts)
}

/// A level in dB over Hz with the `n/rev` harmonics marked (at most 24, labelled up to 12 of
/// them evenly) when the rotor speed (rad/s) is known.
fn level_chart(
    s: &Spectrum<'_>,
    label: &str,
    values: &[f64],
    unit: &str,
    rotor_speed: Option<f64>,
) -> LineChart {
    let points: Vec<(f64, f64)> = (s.f.iter().zip(values).skip(1))
        .filter(|(_, v)| **v > 0.0 && v.is_finite())
        .map(|(&f, &v)| (f, 10.0 * v.log10()))
        .collect();
    let top = points.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    let low = points
        .iter()
        .map(|p| p.1)
        .fold(f64::INFINITY, f64::min)
        .max(top - 160.0);
    let of =
        s.y.map(|y| format!("{} and {y}", s.x))
            .unwrap_or_else(|| s.x.to_string());
    let mut chart = LineChart::new(
        format!(
            "{label} of {of} (Welch, {} window, {} segments of {}, Δf = {:.4} Hz)",
            s.spec.window.name(),
            s.segments,
            s.spec.nperseg,
            s.spec.fs / s.spec.nperseg as f64
        ),
        "frequency (Hz)",
        format!("{label} (dB re 1 {unit})"),
    )
    .with(Line::line(label, points));
    let nyquist = s.f.last().copied().unwrap_or(0.0);
    let speed = rotor_speed.filter(|w| w.is_finite() && *w > 0.0 && top.is_finite());
    if let Some(w) = speed {
        let f_rev = w / TAU;
        let count = ((nyquist / f_rev).floor() as usize).min(24);
        let every = count.div_ceil(12).max(1);
        for n in 1..=count {
            let f = n as f64 * f_rev;
            let name = if n == 1 { "n/rev" } else { "" };
            chart = chart.with(Line::reference(name, vec![(f, low), (f, top)]));
            if n % every == 0 || n == 1 {
                chart = chart.annotate((f, top - 0.04 * (top - low)), format!("{n}/rev"));
            }
        }
    }
    if top.is_finite() && low.is_finite() && top > low {
        let pad = 0.05 * (top - low);
        chart.y_range = Some((low - pad, top + pad));
    }
    chart
}

/// The `--json` output: `what`, `sample_rate_hz`, `nperseg`, `settings` (as in the CSV's
/// sidecar, [`settings`]), `frequency_hz` and the columns.
pub fn json(s: &Spectrum<'_>) -> Value {
    let mut out = json!({
        "what": name(s.what),
        "sample_rate_hz": s.spec.fs,
        "nperseg": s.spec.nperseg,
        "settings": settings(s),
        "frequency_hz": s.f,
    });
    for c in s.columns {
        out[c.name] = json!(c.values);
    }
    out
}

/// The text summary (bins, Δf = fs/nperseg Hz, segments, overlap, detrend) and, of a PSD, its
/// 8 strongest peaks; `out` is the CSV written (with its sidecar), `plots` the folder of the
/// plot, if any.
pub fn text(s: &Spectrum<'_>, out: Option<&Path>, plots: Option<&Path>) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "{:?} of {}{} from {}: {} bins, Δf = {:.4} Hz, fs = {} Hz, {} segments of {} samples ({} window)",
        s.what,
        s.x,
        s.y.map(|y| format!(" and {y}")).unwrap_or_default(),
        s.file.display(),
        s.f.len(),
        s.spec.fs / s.spec.nperseg as f64,
        s.spec.fs,
        s.segments,
        s.spec.nperseg,
        s.spec.window.name()
    );
    if s.what == Quantity::Psd {
        let first = &s.columns[0].values;
        let unit = match s.spec.scaling {
            Scaling::Density => "unit²/Hz",
            Scaling::Spectrum => "unit²",
        };
        let _ = writeln!(t, "strongest peaks ({unit}):");
        for &i in peaks(first).iter().take(8) {
            let _ = writeln!(t, "  {:>10.4} Hz   {:.4e}", s.f[i], first[i]);
        }
    }
    if let Some(out) = out {
        let _ = writeln!(
            t,
            "Wrote {} (settings in the sidecar {}.json)",
            out.display(),
            out.display()
        );
    }
    if let Some(dir) = plots {
        let _ = writeln!(t, "Wrote {}", dir.join("spectrum.svg").display());
    }
    t
}

/// The library's error about a channel (named by its role `x`, `y` or `u`) worded with the
/// column names `x`, `y` and the `file`, and its refusal of the segment sizes worded with the
/// options (`--nperseg` longer than the record, `--overlap` not below `--nperseg`, `--x` and
/// `--y` of different lengths); other errors are given back.
pub fn named_error(
    e: SpectralError,
    x: &str,
    y: &str,
    file: &str,
) -> Result<String, SpectralError> {
    let column = |role: &str| match role {
        "x" | "u" => x.to_string(),
        _ => y.to_string(),
    };
    Ok(match e {
        SpectralError::ZeroPower { channel, role } => format!(
            "{role} column {} has zero power in {file} (every segment is constant after detrending): H1, H2 and the coherence are undefined",
            column(channel)
        ),
        SpectralError::OutOfRange { channel, max } => format!(
            "the spectrum of column {} is outside the range of f64 in {file} (its largest |value| is {max:e}): express the data in another unit",
            column(channel)
        ),
        SpectralError::NotFinite { channel, index, value } => format!(
            "column {} of {file} row {} = {value} is not finite",
            column(channel),
            index + 1
        ),
        SpectralError::SegmentLongerThanData { len, nperseg, .. } => {
            format!("--nperseg = {nperseg} is longer than the record of {len} samples in {file}")
        }
        SpectralError::Field { field: "noverlap", value, expected } => {
            format!("--overlap = {value} {}", expected.replace("nperseg", "--nperseg"))
        }
        SpectralError::LengthMismatch { len_first, len_second, .. } => {
            format!("--x {x} has {len_first} samples but --y {y} has {len_second}")
        }
        SpectralError::TooFewSegments { segments, len, nperseg } => format!(
            "the coherence needs at least 2 segments, but the {len} samples of {file} hold {segments} of --nperseg = {nperseg}: give a smaller --nperseg (a single segment's coherence is 1 whatever the data)"
        ),
        e => return Err(e),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sine of amplitude `A = 2` on a bin (8 Hz at fs = 128 Hz, nperseg = 256) with the
    /// `spectrum` scaling has the one-sided power `A²/2` at that bin (docs/model.md §7.1), so
    /// the plot's peak is `10 log10 2 = 3.0103 dB`; the 2 Hz rotor's harmonics are marked at
    /// `n · 2 Hz` up to 24 of them, labelled `1/rev`, `2/rev`, …; the units of the columns are
    /// the input's squared.
    #[test]
    fn the_psd_plot_is_in_db_with_the_harmonics_of_the_rotor() {
        let spec = WelchSpec {
            scaling: Scaling::Spectrum,
            ..WelchSpec::new(128.0, 256)
        };
        let x: Vec<f64> = (0..4096)
            .map(|k| 2.0 * (TAU * 8.0 * k as f64 / 128.0).sin())
            .collect();
        let mut plan = spec.plan_for(x.len()).unwrap();
        let columns = plan.quantity(Quantity::Psd, &x, None).unwrap();
        let f = plan.frequencies();
        let s = Spectrum {
            what: Quantity::Psd,
            x: "b1_acc1_mps2",
            y: None,
            file: Path::new("run.csv"),
            spec: &spec,
            noverlap: plan.noverlap(),
            units: ("m/s^2", ""),
            segments: plan.segments(x.len()),
            f: &f,
            columns: &columns,
        };
        let chart = level_chart(&s, "PSD", &columns[0].values, "(m/s^2)^2", Some(TAU * 2.0));
        let peak = (chart.series[0].points.iter()).fold((0.0, f64::NEG_INFINITY), |m, p| {
            if p.1 > m.1 {
                *p
            } else {
                m
            }
        });
        assert_eq!(peak.0.to_bits(), 8f64.to_bits());
        assert!((peak.1 - 2f64.log10() * 10.0).abs() < 1e-9, "{peak:?}");
        let marks: Vec<f64> = (chart.series.iter().filter(|l| l.reference))
            .map(|l| l.points[0].0)
            .collect();
        assert_eq!(marks.len(), 24);
        assert!(marks
            .iter()
            .enumerate()
            .all(|(n, &m)| (m - 2.0 * (n + 1) as f64).abs() < 1e-12));
        assert_eq!(chart.annotations[0].text, "1/rev");
        assert_eq!(
            column_units(&s),
            [
                ("frequency_hz".into(), "Hz".into()),
                ("psd".into(), "(m/s^2)^2".into())
            ]
        );
        let meta = &record(&s).metadata["rotorstate.spectrum"];
        let v: Value = serde_json::from_str(meta).unwrap();
        assert_eq!(v["noverlap"], 128);
        assert_eq!(v["scaling"], "spectrum");
        assert!(svg(&s, None).unwrap().contains("PSD (dB re 1 (m/s^2)^2)"));
    }

    #[test]
    fn size_errors_are_worded_with_the_options() {
        let spec = WelchSpec {
            noverlap: Some(300),
            ..WelchSpec::new(100.0, 256)
        };
        let e = spec.plan_for(1000).unwrap_err();
        let m = named_error(e, "u", "y", "io.csv").unwrap();
        assert_eq!(m, "--overlap = 300 must be smaller than --nperseg = 256");
        let e = WelchSpec::new(100.0, 256).plan_for(100).unwrap_err();
        let m = named_error(e, "u", "y", "io.csv").unwrap();
        assert_eq!(
            m,
            "--nperseg = 256 is longer than the record of 100 samples in io.csv"
        );
        let mut plan = WelchSpec::new(100.0, 4).plan().unwrap();
        let e = plan
            .quantity(Quantity::Csd, &[0.0; 8], Some(&[0.0; 6]))
            .unwrap_err();
        let m = named_error(e, "u", "y", "io.csv").unwrap();
        assert_eq!(m, "--x u has 8 samples but --y y has 6");
        let other = SpectralError::Field {
            field: "fs",
            value: "0 Hz".into(),
            expected: "must be finite and positive".into(),
        };
        assert_eq!(named_error(other.clone(), "u", "y", "f"), Err(other));
    }
}

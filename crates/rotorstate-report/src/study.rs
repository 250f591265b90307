//! The study report: one self-contained HTML page (inline CSS and SVG, no scripts, no network)
//! from a [`Study`], one renderer per section (`study/*.rs`), and the words of the verdicts,
//! which [`metrics_json`] also writes into `metrics.json`.
//!
//! Numbers in the tables are printed from the same values `metrics.json` holds, rounded to
//! nearest at the shown place: `{:.4e}` ([`e`]) for errors, covariances and objectives, fixed
//! decimals for coefficients and stations (the renderers name the count).

mod identification;
mod metrics;
mod placement;
mod prdl;
mod robustness;
mod summary;
mod table1;
mod transients;

#[cfg(test)]
mod tests;

use rotorstate::study::{BittantiLoveraStudy, PrdlStudy, Study, StudyRecord};

use crate::plot::{LineChart, PlotError, Series};

pub use identification::words as identification_words;
pub use metrics::{metrics_json, MetricsError};
pub use placement::words as placement_words;
pub use prdl::{coefficients_words, observer_words, sensors_words};
pub use robustness::words as robustness_words;
pub use summary::summary;
pub use table1::words as table1_words;
pub use transients::words as transients_words;

const CSS: &str = "body{font-family:Georgia,serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222;background:#fff}\
h1{font-size:1.8em;border-bottom:2px solid #1f77b4}h2{margin-top:2em;color:#1f4e79;border-bottom:1px solid #ccc}\
table{border-collapse:collapse;margin:1em 0;font-family:Menlo,monospace;font-size:.85em}\
td,th{border:1px solid #bbb;padding:.25em .6em;text-align:right}th{background:#eef3f8}\
td:first-child,th:first-child{text-align:left}.verdict{background:#f3f8ee;border-left:4px solid #2ca02c;padding:.5em 1em;margin:1em 0}\
.verdict.not{background:#fbeeee;border-left-color:#d62728}\
pre{background:#f6f6f6;padding:1em;font-size:.8em;overflow:auto;max-height:30em}.figs{display:flex;flex-wrap:wrap;gap:8px}\
.figs svg{border:1px solid #eee}";

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// `{:.4e}`, or `—` for a value that is not finite.
fn e(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.4e}")
    } else {
        "—".into()
    }
}

/// `{:.4}`.
fn f4(v: f64) -> String {
    format!("{v:.4}")
}

/// Values joined by `sep`, each printed by `fmt`.
fn join(values: &[f64], sep: &str, fmt: impl Fn(f64) -> String) -> String {
    values.iter().map(|v| fmt(*v)).collect::<Vec<_>>().join(sep)
}

fn table(head: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = String::from("<table><tr>");
    for h in head {
        s += &format!("<th>{}</th>", esc(h));
    }
    s += "</tr>";
    for r in rows {
        s += "<tr>";
        for c in r {
            s += &format!("<td>{}</td>", esc(c));
        }
        s += "</tr>";
    }
    s + "</table>"
}

/// A verdict paragraph; red when the finding is not reproduced.
fn verdict(words: &str, reproduced: bool) -> String {
    format!(
        "<p class=\"verdict{}\"><b>Verdict.</b> {}</p>",
        if reproduced { "" } else { " not" },
        esc(words)
    )
}

fn pairs(x: &[f64], y: &[f64], step: usize) -> Vec<(f64, f64)> {
    x.iter()
        .zip(y)
        .step_by(step.max(1))
        .map(|(a, b)| (*a, *b))
        .collect()
}

/// Nominal height of one legend entry and the legend's padding, px (12 px labels).
const LEGEND_ENTRY_PX: f64 = 20.0;
/// See [`LEGEND_ENTRY_PX`].
const LEGEND_PAD_PX: f64 = 14.0;
/// Nominal height of a chart's caption, x-axis label area and margins, px (`LineChart::to_svg`).
const CHART_FRAME_PX: f64 = 100.0;

/// Set the chart's y range so the data stay below the legend (drawn in the upper left): the
/// data span plus 5% below, and above it the fraction of the plot the legend's entries take.
fn leave_room_for_legend(chart: &mut LineChart) {
    let entries = chart.series.iter().filter(|s| !s.label.is_empty()).count();
    let (lo, hi) = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .filter(|y| y.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| {
            (lo.min(y), hi.max(y))
        });
    if entries == 0 || lo > hi {
        return;
    }
    let span = if hi > lo { hi - lo } else { lo.abs().max(1.0) };
    let plot_px = (chart.size.1 as f64 - CHART_FRAME_PX).max(1.0);
    let legend = ((entries as f64 * LEGEND_ENTRY_PX + LEGEND_PAD_PX) / plot_px).min(0.6);
    let bottom = lo - 0.05 * span;
    let data_top = hi + 0.03 * span;
    chart.y_range = Some((bottom, bottom + (data_top - bottom) / (1.0 - legend)));
}

/// A chart of record columns against `time_s`, samples `range` (at most 1500 points drawn).
fn series_chart(
    record: &StudyRecord,
    range: std::ops::Range<usize>,
    title: &str,
    y_label: &str,
    cols: &[(&str, &str)],
) -> Result<String, PlotError> {
    let t = record.column("time_s").unwrap_or(&[]);
    let range = range.start.min(t.len())..range.end.min(t.len());
    let step = (range.len() / 1500).max(1);
    let mut c = LineChart::new(title, "time (s)", y_label);
    c.size = (540, 320);
    for (col, label) in cols {
        if let Some(v) = record.column(col) {
            c = c.with(Series::line(
                *label,
                pairs(&t[range.clone()], &v[range.clone()], step),
            ));
        }
    }
    leave_room_for_legend(&mut c);
    c.to_svg()
}

fn page(title: &str, body: &str) -> String {
    format!(
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title><style>{CSS}</style></head><body>{body}</body></html>\n",
        esc(title)
    )
}

fn footer(config_toml: &str, files: &[String]) -> String {
    let mut b = String::from("<h2>Configuration (merged TOML)</h2>");
    b += &format!("<pre>{}</pre>", esc(config_toml));
    b += "<h2>Files</h2><ul>";
    for f in files {
        b += &format!("<li><code>{}</code></li>", esc(f));
    }
    b + "</ul>"
}

/// The report of either study; `config_toml` is the merged configuration, `files` the data files
/// written beside it.
///
/// # Errors
/// [`PlotError`] when a figure cannot be drawn.
pub fn html(study: &Study, config_toml: &str, files: &[String]) -> Result<String, PlotError> {
    match study {
        Study::BittantiLovera(s) => bittanti_lovera_html(s, config_toml, files),
        Study::Prdl(s) => prdl_html(s, config_toml, files),
    }
}

/// The bittanti-lovera report, section by section.
///
/// # Errors
/// [`PlotError`] when a figure cannot be drawn.
pub fn bittanti_lovera_html(
    s: &BittantiLoveraStudy,
    config_toml: &str,
    files: &[String],
) -> Result<String, PlotError> {
    let mut b = String::new();
    b += "<h1>rotorstate study — Bittanti &amp; Lovera, rotor state estimation</h1>";
    b += &format!(
        "<p>A {}-mode articulated blade (frequencies {} /rev at Ω = {:.2} rad/s) simulated with quasi-steady strip aerodynamics; accelerometers on blade 1; estimators, spillover, placement and identification from the <code>rotorstate</code> library. Records: §VI {} s, Table 1 {} s at {} Hz, identification {} s at {} Hz (recorded at {} Hz){}.</p>",
        s.frequencies_per_rev.len(),
        join(&s.frequencies_per_rev, ", ", |f| format!("{f:.2}")),
        s.rotor_speed,
        s.options.transient_s,
        s.options.steady_s,
        s.sample_rate_hz,
        s.options.ident_s,
        s.identification.sample_rate_hz,
        s.sample_rate_hz,
        if s.options.quick { " (quick run)" } else { "" }
    );
    b += &transients::html(&s.transients, &s.records)?;
    b += &table1::html(&s.table1);
    b += &placement::html(&s.placement)?;
    b += &identification::html(&s.identification, &s.records)?;
    b += &robustness::html(&s.robustness);
    b += &footer(config_toml, files);
    Ok(page("rotorstate study — bittanti-lovera", &b))
}

/// The prdl report.
///
/// # Errors
/// [`PlotError`] when a figure cannot be drawn.
pub fn prdl_html(s: &PrdlStudy, config_toml: &str, files: &[String]) -> Result<String, PlotError> {
    let mut b = prdl::html(s)?;
    b += &footer(config_toml, files);
    Ok(page("rotorstate study — prdl", &b))
}

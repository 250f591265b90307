//! Plots of model validation (docs/model.md §6.5): residual correlations with their 99% bands,
//! simulated against measured output, pole-zero maps, model frequency response against a
//! non-parametric estimate.

use num_complex::Complex64;
use rotorstate::ident::CorrelationTest;

use crate::plot::{LineChart, Series};

/// A correlation `r(k)` over lag with the `±2.58/√N` band (99%) dashed.
pub fn correlation_chart(test: &CorrelationTest, title: &str, y_label: &str) -> LineChart {
    let pts: Vec<(f64, f64)> = test
        .lags
        .iter()
        .zip(&test.values)
        .map(|(&k, &v)| (k as f64, v))
        .collect();
    let (lo, hi) = (
        pts.first().map_or(0.0, |p| p.0),
        pts.last().map_or(1.0, |p| p.0),
    );
    LineChart::new(
        format!(
            "{title} ({} of {} lags outside the 99% band)",
            test.outside,
            test.lags.len()
        ),
        "lag (samples)",
        y_label,
    )
    .with(Series::line("r(k)", pts))
    .with(Series::reference(
        "±2.58/√N (99%)",
        vec![(lo, test.band), (hi, test.band)],
    ))
    .with(Series::reference(
        "",
        vec![(lo, -test.band), (hi, -test.band)],
    ))
}

/// Measured output and the model's simulated output (inputs only) over time.
pub fn simulation_chart(
    time: &[f64],
    measured: &[f64],
    simulated: &[f64],
    fit_percent: f64,
    y_label: &str,
) -> LineChart {
    let stride = (time.len() / 4000).max(1);
    let pick = |v: &[f64]| -> Vec<(f64, f64)> {
        time.iter()
            .zip(v)
            .step_by(stride)
            .map(|(&t, &y)| (t, y))
            .collect()
    };
    LineChart::new(
        format!("Simulation against data (fit {fit_percent:.1} %)"),
        "time (s)",
        y_label,
    )
    .with(Series::line("measured", pick(measured)))
    .with(Series::line("simulated (input only)", pick(simulated)))
}

/// Poles (and zeros) in the z-plane with the unit circle.
pub fn pole_zero_chart(poles: &[Complex64], zeros: &[Complex64], title: &str) -> LineChart {
    let circle: Vec<(f64, f64)> = (0..=180)
        .map(|i| {
            let a = 2.0 * std::f64::consts::PI * i as f64 / 180.0;
            (a.cos(), a.sin())
        })
        .collect();
    let mut chart = LineChart::new(title, "real part", "imaginary part")
        .with(Series::reference("unit circle", circle))
        .with(Series::points(
            "poles",
            poles.iter().map(|p| (p.re, p.im)).collect(),
        ));
    if !zeros.is_empty() {
        chart = chart.with(Series::points(
            "zeros",
            zeros.iter().map(|z| (z.re, z.im)).collect(),
        ));
    }
    let r = poles
        .iter()
        .chain(zeros)
        .map(|p| p.norm())
        .fold(1.0f64, f64::max)
        * 1.1;
    chart.x_range = Some((-r, r));
    chart.y_range = Some((-r, r));
    chart.size = (520, 520);
    chart
}

/// Magnitude of the model's frequency response against a non-parametric estimate, in dB.
pub fn frequency_response_chart(
    frequencies_hz: &[f64],
    model: &[Complex64],
    estimate: &[Complex64],
) -> LineChart {
    let db = |h: &Complex64| 20.0 * h.norm().max(1e-300).log10();
    let skip_dc = |v: &[Complex64]| -> Vec<(f64, f64)> {
        frequencies_hz
            .iter()
            .zip(v)
            .skip(1)
            .map(|(&f, h)| (f, db(h)))
            .collect()
    };
    LineChart::new(
        "Frequency response: model against the H1 estimate",
        "frequency (Hz)",
        "|G| (dB)",
    )
    .with(Series::line("model", skip_dc(model)))
    .with(Series::line("H1 = G_uy/G_uu (Welch)", skip_dc(estimate)))
}

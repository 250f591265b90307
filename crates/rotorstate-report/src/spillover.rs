//! The spillover bias gain of one accelerometer along the span (docs/model.md §4).

use rotorstate::blade::BladeModes;

use crate::plot::{LineChart, PlotError, Series};

/// Harmonics drawn at most on the gain-along-span chart (more curves would not be legible).
pub const SPAN_CHART_HARMONICS: usize = 4;

/// Stations, root to tip, at which the gain-along-span chart is computed.
pub const SPAN_CHART_STATIONS: usize = 120;

/// The worst-case bias gain of one accelerometer along the span of `modes` as SVG
/// ([`rotorstate::spillover::gain_along_span`] at [`SPAN_CHART_STATIONS`] stations, for the
/// harmonics `1..=harmonics` but at most [`SPAN_CHART_HARMONICS`]; [`gain_along_span_chart`]).
pub fn gain_along_span_svg(modes: &BladeModes, harmonics: usize) -> Result<String, PlotError> {
    let h = harmonics.min(SPAN_CHART_HARMONICS);
    let gains = rotorstate::spillover::gain_along_span(modes, h, SPAN_CHART_STATIONS);
    let gains = gains.map_err(|e| PlotError::Data {
        title: "spillover bias gain along the span".into(),
        reason: e.to_string(),
    })?;
    gain_along_span_chart(gains).to_svg()
}

/// A chart of `log10` of the worst-case bias gain against the station `x/R`, one curve per
/// harmonic: `per_harmonic[n − 1]` holds the `(x/R, gain)` pairs of `n/rev`, as
/// `rotorstate::spillover::gain_along_span` returns them (gain in rad per unit spillover
/// coordinate, finite and positive).
pub fn gain_along_span_chart(per_harmonic: Vec<Vec<(f64, f64)>>) -> LineChart {
    let mut chart = LineChart::new(
        "Spillover bias gain of a single accelerometer estimating flapping",
        "sensor station x/R",
        "log10 worst-case bias gain (rad per unit spillover coordinate)",
    );
    for (h, pts) in per_harmonic.into_iter().enumerate() {
        let pts = pts.into_iter().map(|(x, g)| (x, g.log10())).collect();
        chart = chart.with(Series::line(format!("{}/rev", h + 1), pts));
    }
    chart
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_span_svg_draws_at_most_four_harmonics_and_refuses_none() {
        let setup = rotorstate::scenario::Config::preset("bittanti-lovera").unwrap();
        let setup = setup.check().unwrap();
        let modes = setup.blade.modes_at(setup.rotor.speed()).unwrap();
        let svg = gain_along_span_svg(&modes, 8).unwrap();
        assert!(svg.contains("4/rev") && !svg.contains("5/rev"));
        assert!(gain_along_span_svg(&modes, 0).is_err());
    }

    /// Gains 10 and 0.01 plot at 1 and −2; curves are labelled `n/rev` from 1.
    #[test]
    fn gains_are_plotted_as_decades_per_harmonic() {
        let chart = gain_along_span_chart(vec![vec![(0.2, 10.0)], vec![(0.5, 0.01)]]);
        assert_eq!(chart.series.len(), 2);
        assert_eq!(chart.series[1].label, "2/rev");
        assert_eq!(chart.series[0].points, vec![(0.2, 1.0)]);
        assert!((chart.series[1].points[0].1 + 2.0).abs() < 1e-12);
    }
}

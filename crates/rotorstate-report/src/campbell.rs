//! The Campbell diagram: blade frequencies (Hz) against rotor speed (rpm) with the labelled
//! `n/rev` lines, the crossings marked, and the operating speed with its margin
//! (docs/model.md §1.3).

use rotorstate::blade::{CampbellSweep, NearCrossing};

use crate::plot::{LineChart, PlotError, Series};

/// The operating point a Campbell diagram is read against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Operating {
    /// Operating rotor speed `Ω_op`, rad/s.
    pub speed: f64,
    /// Margin about it, a fraction of `Ω_op` (e.g. 0.1 for ±10 %): crossings inside are marked
    /// apart and noted ([`CampbellSweep::near_operating`]).
    pub margin: f64,
}

fn hz(w: f64) -> f64 {
    w / (2.0 * std::f64::consts::PI)
}

/// A margin (a fraction) in percent, to 3 decimals without trailing zeros: `10`, `7.5`.
pub fn percent(margin: f64) -> String {
    let p = (margin * 1e5).round() / 1e3;
    format!("{p}")
}

fn rpm(w: f64) -> f64 {
    w * 30.0 / std::f64::consts::PI
}

/// A Campbell diagram: each mode's frequency (Hz) over rotor speed (rpm); the `1/rev …
/// n_max/rev` lines dashed, each labelled at its end; every crossing of a mode with a line
/// marked at its interpolated speed (docs/model.md §1.3); and, when `operating` is given, the
/// operating speed as a labelled vertical line with its margin dashed either side, the
/// crossings inside the margin marked apart and named on the plot, and the title saying how
/// many there are. The frequency axis stops a little above the highest mode.
///
/// # Errors
/// None as the code stands (the `Result` is kept for charts that cannot be drawn).
///
/// # Panics
/// If `operating` has a speed that is not finite and positive or a negative or non-finite
/// margin ([`CampbellSweep::near_operating`]).
pub fn campbell_chart(
    sweep: &CampbellSweep,
    title: &str,
    n_max: u32,
    operating: Option<Operating>,
) -> Result<LineChart, PlotError> {
    let data = &sweep.data;
    let speeds: Vec<f64> = data.speeds.iter().map(|&s| rpm(s)).collect();
    let near: Vec<NearCrossing> = operating.map_or_else(Vec::new, |o| {
        let mut near = sweep.near_operating(o.speed, o.margin);
        near.retain(|c| c.crossing.per_rev <= n_max);
        near
    });
    let title = match (near.len(), operating) {
        (0, _) | (_, None) => title.to_string(),
        (n, Some(o)) => format!(
            "{title}: {n} crossing{} within ±{} % of the operating speed",
            if n == 1 { "" } else { "s" },
            percent(o.margin)
        ),
    };
    let mut chart = LineChart::new(title, "rotor speed Ω (rpm)", "frequency (Hz)");
    let top = data
        .frequencies
        .iter()
        .flatten()
        .fold(0.0f64, |m, &w| m.max(hz(w)))
        .max(1e-9)
        * 1.08;
    for (j, f) in data.frequencies.iter().enumerate() {
        chart = chart.with(Series::line(
            format!("mode {}", j + 1),
            speeds.iter().zip(f).map(|(&s, &w)| (s, hz(w))).collect(),
        ));
    }
    let (s0, s1) = (
        speeds.first().copied().unwrap_or(0.0),
        speeds.last().copied().unwrap_or(1.0),
    );
    chart = per_rev_lines(chart, n_max, (s0, s1), top);
    let is_near = |c: &rotorstate::blade::Crossing| near.iter().any(|m| m.crossing == *c);
    let marks = |near: bool| -> Vec<(f64, f64)> {
        (sweep.crossings.iter())
            .filter(|c| c.per_rev <= n_max && is_near(c) == near)
            .map(|c| (rpm(c.speed), hz(c.frequency())))
            .collect()
    };
    chart = chart.with(Series::points("n/rev crossings", marks(false)));
    if let Some(o) = operating {
        chart = chart.with(Series::reference(
            format!("operating speed {:.0} rpm", rpm(o.speed)),
            vec![(rpm(o.speed), 0.0), (rpm(o.speed), top)],
        ));
        for side in [-1.0, 1.0] {
            let s = rpm(o.speed * (1.0 + side * o.margin));
            chart = chart.with(Series::reference("", vec![(s, 0.0), (s, 0.5 * top)]));
        }
        chart = chart.annotate(
            (rpm(o.speed), 0.5 * top),
            format!("±{} %", percent(o.margin)),
        );
        if !near.is_empty() {
            let label = format!("within ±{} % of the operating speed", percent(o.margin));
            chart = chart.with(Series::points(label, marks(true)));
        }
        for m in &near {
            let c = m.crossing;
            chart = chart.annotate(
                (rpm(c.speed), hz(c.frequency())),
                format!(
                    "mode {} × {}/rev, {:.0} rpm",
                    c.mode + 1,
                    c.per_rev,
                    rpm(c.speed)
                ),
            );
        }
    }
    chart.y_range = Some((0.0, top));
    chart.x_range = Some((s0, s1.max(s0 + 1e-9)));
    Ok(chart)
}

/// The `1/rev … n_max/rev` lines dashed over the speeds `s0..s1` (rpm), each labelled where it
/// leaves a plot `top` Hz high: at its right end, or just below the top.
fn per_rev_lines(mut chart: LineChart, n_max: u32, (s0, s1): (f64, f64), top: f64) -> LineChart {
    for n in 1..=n_max {
        // f = n Ω: in Hz against rpm, f = n · rpm / 60.
        let line = |s: f64| n as f64 * s / 60.0;
        chart = chart.with(Series::reference("", vec![(s0, line(s0)), (s1, line(s1))]));
        let end = if line(s1) <= 0.97 * top {
            (s1, line(s1))
        } else {
            (60.0 * 0.97 * top / n as f64, 0.97 * top)
        };
        chart = chart.annotate(end, format!("{n}/rev"));
    }
    chart
}

/// The Campbell diagram of `sweep` as SVG, titled `Campbell diagram`, with its `1..=per_rev`
/// lines and `operating` marked ([`campbell_chart`]).
///
/// # Errors
/// [`PlotError`] when the sweep cannot be drawn (no points, a value not finite).
pub fn campbell_svg(
    sweep: &CampbellSweep,
    per_rev: u32,
    operating: Operating,
) -> Result<String, PlotError> {
    campbell_chart(sweep, "Campbell diagram", per_rev, Some(operating))?.to_svg()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rotorstate::blade::{CampbellSpec, DEFAULT_CROSSING_MARGIN};
    use rotorstate::scenario::Config;

    #[test]
    fn the_campbell_svg_is_titled_and_marks_the_lines_and_the_operating_speed() {
        let setup = Config::preset("prdl").unwrap().check().unwrap();
        let speed = setup.rotor.speed();
        let spec = CampbellSpec {
            top: 1.5 * speed,
            points: 20,
            per_rev: 3,
        };
        let sweep = spec.run(&setup.blade).unwrap();
        let operating = Operating {
            speed,
            margin: DEFAULT_CROSSING_MARGIN,
        };
        let svg = campbell_svg(&sweep, 3, operating).unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..40]);
        for text in [
            "Campbell diagram",
            "1/rev",
            "2/rev",
            "3/rev",
            "mode 1",
            "rotor speed Ω (rpm)",
            "frequency (Hz)",
            "±10 %",
        ] {
            assert!(svg.contains(text), "missing {text}");
        }
        assert!(svg.contains(&format!("operating speed {:.0} rpm", rpm(speed))));
    }

    /// The chart's points are the sweep in rpm and Hz; a crossing is marked at `(Ω_c, nΩ_c)`;
    /// one inside the margin is marked apart, named beside its marker and counted in the title.
    #[test]
    fn crossings_are_marked_where_the_sweep_puts_them() {
        let setup = Config::preset("prdl").unwrap().check().unwrap();
        let spec = CampbellSpec {
            top: 150.0,
            points: 61,
            per_rev: 3,
        };
        let sweep = spec.run(&setup.blade).unwrap();
        let c = *sweep
            .crossings
            .iter()
            .find(|c| c.mode == 1 && c.per_rev == 3)
            .expect("mode 2 crosses 3/rev");
        // An operating speed 5 % above the crossing: inside ±10 %.
        let operating = Operating {
            speed: c.speed / 0.95,
            margin: 0.1,
        };
        let chart = campbell_chart(&sweep, "Campbell diagram", 3, Some(operating)).unwrap();
        assert!(
            chart.title.contains("1 crossing within ±10 %"),
            "{}",
            chart.title
        );
        let near = chart
            .series
            .iter()
            .find(|s| s.label.starts_with("within"))
            .expect("near crossings");
        assert_eq!(near.points.len(), 1);
        let (x, y) = near.points[0];
        assert!((x - c.speed * 30.0 / std::f64::consts::PI).abs() < 1e-9);
        assert!((y - 3.0 * c.speed / (2.0 * std::f64::consts::PI)).abs() < 1e-9);
        assert!(chart
            .annotations
            .iter()
            .any(|a| a.text.starts_with("mode 2 × 3/rev")));
        let others = chart.series.iter().find(|s| s.label == "n/rev crossings");
        assert_eq!(
            others.map(|s| s.points.len()),
            Some(sweep.crossings.len() - 1)
        );
        let svg = chart.to_svg().unwrap();
        assert!(svg.contains("mode 2 × 3/rev"));
    }
}

//! The Campbell diagram: blade frequencies against rotor speed with the n/rev lines.

use rotorstate::blade::{CampbellData, CampbellSweep};

use crate::plot::{LineChart, PlotError, Series};

/// A Campbell diagram in Hz over rotor speed in Hz, with the `1/rev … n_max/rev` lines dashed
/// and, when given, the operating speed (rad/s) as a vertical line. The frequency axis stops a
/// little above the highest mode.
pub fn campbell_chart(
    data: &CampbellData,
    title: &str,
    n_max: u32,
    operating_speed: Option<f64>,
) -> Result<LineChart, PlotError> {
    let hz = |w: f64| w / (2.0 * std::f64::consts::PI);
    let speeds: Vec<f64> = data.speeds.iter().map(|&s| hz(s)).collect();
    let mut chart = LineChart::new(title, "rotor speed Ω (Hz)", "natural frequency (Hz)");
    let top = data
        .frequencies
        .iter()
        .flatten()
        .fold(0.0f64, |m, &w| m.max(hz(w)))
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
    for n in 1..=n_max {
        let label = if n == 1 {
            "n/rev".to_string()
        } else {
            String::new()
        };
        chart = chart.with(Series::reference(
            label,
            vec![(s0, n as f64 * s0), (s1, n as f64 * s1)],
        ));
    }
    if let Some(w) = operating_speed {
        chart = chart.with(Series::reference(
            format!("operating speed {:.2} Hz", hz(w)),
            vec![(hz(w), 0.0), (hz(w), top)],
        ));
    }
    chart.y_range = Some((0.0, top.max(1e-9)));
    chart.x_range = Some((s0, s1));
    Ok(chart)
}

/// The Campbell diagram of `sweep` as SVG, titled `Campbell diagram`: its `1..=per_rev` n/rev
/// lines and the operating speed `operating_speed` (rad/s) marked ([`campbell_chart`]).
pub fn campbell_svg(
    sweep: &CampbellSweep,
    per_rev: u32,
    operating_speed: f64,
) -> Result<String, PlotError> {
    campbell_chart(
        &sweep.data,
        "Campbell diagram",
        per_rev,
        Some(operating_speed),
    )?
    .to_svg()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rotorstate::blade::CampbellSpec;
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
        let svg = campbell_svg(&sweep, 3, speed).unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..40]);
        assert!(svg.contains("Campbell diagram"));
        assert!(svg.contains("n/rev") && svg.contains("mode 1"));
        let hz = speed / (2.0 * std::f64::consts::PI);
        assert!(svg.contains(&format!("operating speed {hz:.2} Hz")));
    }
}

//! Line charts rendered to SVG with plotters.

use plotters::prelude::*;
use thiserror::Error;

/// A chart that could not be drawn.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PlotError {
    /// Nothing to draw, or the data are not finite.
    #[error("plot \"{title}\": {reason}")]
    Data {
        /// Chart title.
        title: String,
        /// What is wrong.
        reason: String,
    },
    /// The drawing backend failed.
    #[error("plot \"{title}\": drawing failed: {reason}")]
    Draw {
        /// Chart title.
        title: String,
        /// Backend message.
        reason: String,
    },
}

/// One line on a chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text (empty: not in the legend).
    pub label: String,
    /// Points `(x, y)` in axis units.
    pub points: Vec<(f64, f64)>,
    /// Draw dashed and grey (reference lines such as n/rev).
    pub reference: bool,
    /// Draw the points as circles, not joined (scatter: pole-zero maps, measured points).
    pub markers: bool,
}

impl Series {
    /// A data line.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            label: label.into(),
            points,
            reference: false,
            markers: false,
        }
    }
    /// Points drawn as circles, not joined.
    pub fn points(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            label: label.into(),
            points,
            reference: false,
            markers: true,
        }
    }
    /// A dashed grey reference line.
    pub fn reference(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            label: label.into(),
            points,
            reference: true,
            markers: false,
        }
    }
}

/// A line chart with labelled axes (the labels carry the units).
#[derive(Debug, Clone, PartialEq)]
pub struct LineChart {
    /// Title above the plot.
    pub title: String,
    /// X-axis label with unit, e.g. `rotor speed (Hz)`.
    pub x_label: String,
    /// Y-axis label with unit.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// Fixed x range; from the data when `None`.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; from the data (with 5% margin) when `None`.
    pub y_range: Option<(f64, f64)>,
    /// Size in pixels.
    pub size: (u32, u32),
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

impl LineChart {
    /// A chart with no lines yet, 720 × 420 px.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        LineChart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            x_range: None,
            y_range: None,
            size: (720, 420),
        }
    }

    /// Add a line.
    pub fn with(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    fn ranges(&self) -> Result<[(f64, f64); 2], PlotError> {
        let data: Vec<(f64, f64)> = self
            .series
            .iter()
            .filter(|s| !s.reference)
            .flat_map(|s| s.points.iter().copied())
            .collect();
        let all: Vec<(f64, f64)> = if data.is_empty() {
            self.series
                .iter()
                .flat_map(|s| s.points.iter().copied())
                .collect()
        } else {
            data
        };
        if all.is_empty() {
            return Err(PlotError::Data {
                title: self.title.clone(),
                reason: "no points to draw".into(),
            });
        }
        if all.iter().any(|(x, y)| !x.is_finite() || !y.is_finite()) {
            return Err(PlotError::Data {
                title: self.title.clone(),
                reason: "a point is not finite".into(),
            });
        }
        let span = |v: &mut dyn Iterator<Item = f64>| {
            let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            });
            if hi - lo <= 0.0 {
                let pad = if lo.abs() > 0.0 { 0.1 * lo.abs() } else { 1.0 };
                (lo - pad, hi + pad)
            } else {
                (lo, hi)
            }
        };
        let x = self
            .x_range
            .unwrap_or_else(|| span(&mut all.iter().map(|p| p.0)));
        let y = self.y_range.unwrap_or_else(|| {
            let (lo, hi) = span(&mut all.iter().map(|p| p.1));
            let m = 0.05 * (hi - lo);
            (lo - m, hi + m)
        });
        Ok([x, y])
    }

    /// Render to an SVG document. The drawing is made at twice the nominal size and scaled down
    /// by the SVG `viewBox`, so lines are placed to half a pixel (plotters works in whole pixels).
    pub fn to_svg(&self) -> Result<String, PlotError> {
        let [(x0, x1), (y0, y1)] = self.ranges()?;
        let k = 2u32;
        let font = |px: u32| ("sans-serif", (px * k) as f64);
        let draw_err = |e: &dyn std::fmt::Display| PlotError::Draw {
            title: self.title.clone(),
            reason: e.to_string(),
        };
        let mut out = String::new();
        {
            let root = SVGBackend::with_string(&mut out, (self.size.0 * k, self.size.1 * k))
                .into_drawing_area();
            root.fill(&WHITE).map_err(|e| draw_err(&e))?;
            let mut chart = ChartBuilder::on(&root)
                .caption(&self.title, font(17))
                .margin(12 * k)
                .x_label_area_size(44 * k)
                .y_label_area_size(68 * k)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(|e| draw_err(&e))?;
            chart
                .configure_mesh()
                .x_desc(&self.x_label)
                .y_desc(&self.y_label)
                .light_line_style(RGBColor(240, 240, 240))
                .bold_line_style(RGBColor(215, 215, 215))
                .label_style(font(12))
                .axis_desc_style(font(13))
                .draw()
                .map_err(|e| draw_err(&e))?;
            let mut colour = 0;
            let legend_len = 20 * k as i32;
            for s in &self.series {
                if s.markers {
                    let c = PALETTE[colour % PALETTE.len()];
                    colour += 1;
                    let inside: Vec<(f64, f64)> = s
                        .points
                        .iter()
                        .copied()
                        .filter(|&(x, y)| x >= x0 && x <= x1 && y >= y0 && y <= y1)
                        .collect();
                    let radius = 4 * k as i32;
                    let anno = chart
                        .draw_series(
                            inside
                                .into_iter()
                                .map(|p| Circle::new(p, radius, c.stroke_width(2 * k))),
                        )
                        .map_err(|e| draw_err(&e))?;
                    if !s.label.is_empty() {
                        anno.label(&s.label).legend(move |(x, y)| {
                            Circle::new((x + legend_len / 2, y), radius, c.stroke_width(2 * k))
                        });
                    }
                    continue;
                }
                let pieces = clip_polyline(&s.points, (x0, x1), (y0, y1));
                let (style, dashed) = if s.reference {
                    (RGBColor(140, 140, 140).stroke_width(k), true)
                } else {
                    let c = PALETTE[colour % PALETTE.len()];
                    colour += 1;
                    (c.stroke_width(2 * k), false)
                };
                for (n, piece) in pieces.into_iter().enumerate() {
                    let anno = if dashed {
                        chart.draw_series(DashedLineSeries::new(piece, 7 * k, 5 * k, style))
                    } else {
                        chart.draw_series(LineSeries::new(piece, style))
                    }
                    .map_err(|e| draw_err(&e))?;
                    if n == 0 && !s.label.is_empty() {
                        anno.label(&s.label).legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + legend_len, y)], style)
                        });
                    }
                }
            }
            if self.series.iter().any(|s| !s.label.is_empty()) {
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.85))
                    .border_style(RGBColor(200, 200, 200))
                    .label_font(font(12))
                    .legend_area_size(26 * k)
                    .position(SeriesLabelPosition::UpperLeft)
                    .draw()
                    .map_err(|e| draw_err(&e))?;
            }
            root.present().map_err(|e| draw_err(&e))?;
        }
        // Show at the nominal size; the viewBox keeps the doubled drawing coordinates.
        let (w, h) = self.size;
        let out = out.replacen(
            &format!("width=\"{}\" height=\"{}\"", w * k, h * k),
            &format!("width=\"{w}\" height=\"{h}\""),
            1,
        );
        Ok(out)
    }
}

/// Clip a polyline to a rectangle (Liang–Barsky per segment), returning the visible pieces.
fn clip_polyline(
    points: &[(f64, f64)],
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Vec<Vec<(f64, f64)>> {
    let mut pieces: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let inside = |(x, y): (f64, f64)| x >= x0 && x <= x1 && y >= y0 && y <= y1;
    if points.len() == 1 && inside(points[0]) {
        return vec![points.to_vec()];
    }
    for w in points.windows(2) {
        let ((ax, ay), (bx, by)) = (w[0], w[1]);
        if !(ax.is_finite() && ay.is_finite() && bx.is_finite() && by.is_finite()) {
            if current.len() > 1 {
                pieces.push(std::mem::take(&mut current));
            }
            current.clear();
            continue;
        }
        let (dx, dy) = (bx - ax, by - ay);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let mut visible = true;
        for (p, q) in [(-dx, ax - x0), (dx, x1 - ax), (-dy, ay - y0), (dy, y1 - ay)] {
            if p == 0.0 {
                if q < 0.0 {
                    visible = false;
                }
            } else {
                let t = q / p;
                if p < 0.0 {
                    t0 = t0.max(t);
                } else {
                    t1 = t1.min(t);
                }
            }
        }
        if !visible || t0 > t1 {
            if current.len() > 1 {
                pieces.push(std::mem::take(&mut current));
            }
            current.clear();
            continue;
        }
        let a = (ax + t0 * dx, ay + t0 * dy);
        let b = (ax + t1 * dx, ay + t1 * dy);
        if current.is_empty() || t0 > 0.0 {
            if current.len() > 1 {
                pieces.push(std::mem::take(&mut current));
            }
            current = vec![a];
        }
        current.push(b);
        if t1 < 1.0 {
            pieces.push(std::mem::take(&mut current));
        }
    }
    if current.len() > 1 {
        pieces.push(current);
    }
    pieces
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_labelled_axes_and_lines() {
        let chart = LineChart::new("Campbell diagram", "rotor speed (Hz)", "frequency (Hz)")
            .with(Series::line(
                "mode 1",
                vec![(0.0, 2.3), (4.0, 5.6), (8.0, 10.3)],
            ))
            .with(Series::reference("1/rev", vec![(0.0, 0.0), (8.0, 8.0)]));
        let svg = chart.to_svg().unwrap();
        assert!(svg.starts_with("<svg"));
        for text in [
            "Campbell diagram",
            "rotor speed (Hz)",
            "frequency (Hz)",
            "mode 1",
            "1/rev",
        ] {
            assert!(svg.contains(text), "missing {text}");
        }
        assert!(
            svg.contains("<polyline") || svg.contains("<path"),
            "no line drawn"
        );
    }

    #[test]
    fn clipping_keeps_what_is_inside_and_cuts_at_the_edges() {
        let pieces = clip_polyline(&[(-1.0, 0.5), (2.0, 0.5)], (0.0, 1.0), (0.0, 1.0));
        assert_eq!(pieces, vec![vec![(0.0, 0.5), (1.0, 0.5)]]);
        // A line leaving and re-entering gives two pieces.
        let pieces = clip_polyline(
            &[(0.1, 0.5), (0.5, 2.0), (0.9, 0.5)],
            (0.0, 1.0),
            (0.0, 1.0),
        );
        assert_eq!(pieces.len(), 2);
        assert!(clip_polyline(&[(2.0, 2.0), (3.0, 3.0)], (0.0, 1.0), (0.0, 1.0)).is_empty());
    }

    #[test]
    fn refuses_nan_and_empty_data() {
        let e = LineChart::new("t", "x", "y")
            .to_svg()
            .unwrap_err()
            .to_string();
        assert_eq!(e, "plot \"t\": no points to draw");
        let e = LineChart::new("t", "x", "y")
            .with(Series::line("a", vec![(0.0, f64::NAN)]))
            .to_svg()
            .unwrap_err();
        assert_eq!(e.to_string(), "plot \"t\": a point is not finite");
    }
}

//! Line charts rendered to SVG with plotters: linear or logarithmic frequency axes, legends
//! placed in the corner that covers the fewest data points (or above the data when every
//! corner is covered), and figures of charts stacked on a common page (Bode magnitude over
//! phase).

use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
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

/// A text placed on a chart at a point in axis units (a line's label at its end, a note beside
/// a marker); drawn with its left end at the point, raised a little, and not drawn when the
/// point is outside the axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Annotation {
    /// The point, axis units.
    pub at: (f64, f64),
    /// The text.
    pub text: String,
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
    /// Logarithmic x axis (frequency responses); points at `x ≤ 0` are not drawn.
    pub x_log: bool,
    /// Texts on the plot.
    pub annotations: Vec<Annotation>,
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
            x_log: false,
            annotations: Vec::new(),
        }
    }

    /// Add a text at `at` (axis units).
    pub fn annotate(mut self, at: (f64, f64), text: impl Into<String>) -> Self {
        self.annotations.push(Annotation {
            at,
            text: text.into(),
        });
        self
    }

    /// The same chart with a logarithmic x axis.
    pub fn log_x(mut self) -> Self {
        self.x_log = true;
        self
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
        let all: Vec<(f64, f64)> = if self.x_log {
            all.into_iter().filter(|p| p.0 > 0.0).collect()
        } else {
            all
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
        let x = self.x_range.unwrap_or_else(|| {
            let (lo, hi) = span(&mut all.iter().map(|p| p.0));
            if self.x_log && lo <= 0.0 {
                (hi / 2.0, hi * 2.0)
            } else {
                (lo, hi)
            }
        });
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
        stacked_svg(std::slice::from_ref(self))
    }

    /// The legend's corner and the y range that leaves it clear of the data: the corner whose
    /// box (45 % of the width, a line per label) holds the fewest data points; when every
    /// corner holds some, the upper left above the data, the y range raised to make room.
    fn legend_layout(&self, [x, y]: [(f64, f64); 2]) -> (SeriesLabelPosition, (f64, f64)) {
        let labels = self.series.iter().filter(|s| !s.label.is_empty()).count();
        let height = (0.06 + 0.07 * labels as f64).min(0.9);
        let fx = |v: f64| {
            if self.x_log {
                (v.max(f64::MIN_POSITIVE).ln() - x.0.ln()) / (x.1.ln() - x.0.ln())
            } else {
                (v - x.0) / (x.1 - x.0)
            }
        };
        let fy = |v: f64| (v - y.0) / (y.1 - y.0);
        // Points along every data line (segments sampled, so a sparse line still counts).
        let mut pts: Vec<(f64, f64)> = Vec::new();
        for s in self.series.iter().filter(|s| !s.reference) {
            pts.extend(s.points.iter().map(|&(a, b)| (fx(a), fy(b))));
            if !s.markers {
                for w in s.points.windows(2) {
                    let (a, b) = ((fx(w[0].0), fy(w[0].1)), (fx(w[1].0), fy(w[1].1)));
                    pts.extend((1..8).map(|i| {
                        let t = i as f64 / 8.0;
                        (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
                    }));
                }
            }
        }
        let corners = [
            (
                SeriesLabelPosition::UpperLeft,
                (0.0, 0.45),
                (1.0 - height, 1.0),
            ),
            (
                SeriesLabelPosition::UpperRight,
                (0.55, 1.0),
                (1.0 - height, 1.0),
            ),
            (SeriesLabelPosition::LowerLeft, (0.0, 0.45), (0.0, height)),
            (SeriesLabelPosition::LowerRight, (0.55, 1.0), (0.0, height)),
        ];
        let count = |(x0, x1): (f64, f64), (y0, y1): (f64, f64)| {
            pts.iter()
                .filter(|p| p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1)
                .count()
        };
        let (best, n) = corners
            .into_iter()
            .map(|(pos, bx, by)| (pos, count(bx, by)))
            .min_by_key(|c| c.1)
            .expect("four corners");
        if n == 0 || self.y_range.is_some() {
            return (best, y);
        }
        let raised = y.0 + (y.1 - y.0) / (1.0 - height);
        (SeriesLabelPosition::UpperLeft, (y.0, raised))
    }

    /// Draw the chart on `area`.
    fn draw_on<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
        k: u32,
    ) -> Result<(), PlotError> {
        let ranges = self.ranges()?;
        let has_legend = self.series.iter().any(|s| !s.label.is_empty());
        let (legend, (y0, y1)) = if has_legend {
            self.legend_layout(ranges)
        } else {
            (SeriesLabelPosition::UpperLeft, ranges[1])
        };
        let (x0, x1) = ranges[0];
        let draw_err = |e: &dyn std::fmt::Display| PlotError::Draw {
            title: self.title.clone(),
            reason: e.to_string(),
        };
        let mut builder = ChartBuilder::on(area);
        builder
            .caption(&self.title, ("sans-serif", (17 * k) as f64))
            .margin(12 * k)
            .x_label_area_size(44 * k)
            .y_label_area_size(68 * k);
        let frame = Frame {
            chart: self,
            x: (x0, x1),
            y: (y0, y1),
            legend,
            k,
        };
        if self.x_log {
            let chart = builder
                .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
                .map_err(|e| draw_err(&e))?;
            frame.draw(chart)
        } else {
            let chart = builder
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(|e| draw_err(&e))?;
            frame.draw(chart)
        }
    }
}

/// Render charts one above the other on one SVG page (a Bode diagram: magnitude over phase).
/// Drawn at twice the nominal size and scaled down by the `viewBox`.
pub fn stacked_svg(charts: &[LineChart]) -> Result<String, PlotError> {
    let first = charts.first().ok_or_else(|| PlotError::Data {
        title: String::new(),
        reason: "no charts to draw".into(),
    })?;
    let k = 2u32;
    let w = charts
        .iter()
        .map(|c| c.size.0)
        .max()
        .unwrap_or(first.size.0);
    let h: u32 = charts.iter().map(|c| c.size.1).sum();
    let draw_err = |e: &dyn std::fmt::Display| PlotError::Draw {
        title: first.title.clone(),
        reason: e.to_string(),
    };
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (w * k, h * k)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(&e))?;
        let mut rest = root.clone();
        for c in charts {
            let (top, bottom) = rest.split_vertically(c.size.1 * k);
            c.draw_on(&top, k)?;
            rest = bottom;
        }
        root.present().map_err(|e| draw_err(&e))?;
    }
    // Show at the nominal size; the viewBox keeps the doubled drawing coordinates.
    Ok(out.replacen(
        &format!("width=\"{}\" height=\"{}\"", w * k, h * k),
        &format!("width=\"{w}\" height=\"{h}\""),
        1,
    ))
}

/// A chart with its ranges and legend corner, ready to draw on a coordinate system.
struct Frame<'a> {
    chart: &'a LineChart,
    x: (f64, f64),
    y: (f64, f64),
    legend: SeriesLabelPosition,
    k: u32,
}

/// A tick label: 4 significant digits, no trailing zeros (`0.001`, `2.5`, `200`).
fn tick(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let decimals = (3 - v.abs().log10().floor() as i32).clamp(0, 12) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

impl Frame<'_> {
    fn draw<'a, DB, X>(
        &self,
        mut chart: ChartContext<'a, DB, Cartesian2d<X, RangedCoordf64>>,
    ) -> Result<(), PlotError>
    where
        DB: DrawingBackend + 'a,
        X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        let c = self.chart;
        let k = self.k;
        let font = |px: u32| ("sans-serif", (px * k) as f64);
        let draw_err = |e: &dyn std::fmt::Display| PlotError::Draw {
            title: c.title.clone(),
            reason: e.to_string(),
        };
        let ((x0, x1), (y0, y1)) = (self.x, self.y);
        let log_ticks = |v: &f64| tick(*v);
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(&c.x_label)
            .y_desc(&c.y_label)
            .light_line_style(RGBColor(240, 240, 240))
            .bold_line_style(RGBColor(215, 215, 215))
            .label_style(font(12))
            .axis_desc_style(font(13));
        if c.x_log {
            mesh.x_label_formatter(&log_ticks);
        }
        mesh.draw().map_err(|e| draw_err(&e))?;
        let x0 = if c.x_log {
            x0.max(f64::MIN_POSITIVE)
        } else {
            x0
        };
        let mut colour = 0;
        let legend_len = 20 * k as i32;
        for s in &c.series {
            if s.markers {
                let col = PALETTE[colour % PALETTE.len()];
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
                            .map(|p| Circle::new(p, radius, col.stroke_width(2 * k))),
                    )
                    .map_err(|e| draw_err(&e))?;
                if !s.label.is_empty() {
                    anno.label(&s.label).legend(move |(x, y)| {
                        Circle::new((x + legend_len / 2, y), radius, col.stroke_width(2 * k))
                    });
                }
                continue;
            }
            let pieces = if c.x_log {
                // Clip in log10(x), where the drawn segments are straight.
                let logged: Vec<(f64, f64)> = s
                    .points
                    .iter()
                    .map(|&(x, y)| (if x > 0.0 { x.log10() } else { f64::NAN }, y))
                    .collect();
                clip_polyline(&logged, (x0.log10(), x1.log10()), (y0, y1))
                    .into_iter()
                    .map(|p| p.into_iter().map(|(x, y)| (10f64.powf(x), y)).collect())
                    .collect()
            } else {
                clip_polyline(&s.points, (x0, x1), (y0, y1))
            };
            let (style, dashed) = if s.reference {
                (RGBColor(140, 140, 140).stroke_width(k), true)
            } else {
                let col = PALETTE[colour % PALETTE.len()];
                colour += 1;
                (col.stroke_width(2 * k), false)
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
        self.draw_annotations(&mut chart)?;
        if c.series.iter().any(|s| !s.label.is_empty()) {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(200, 200, 200))
                .label_font(font(12))
                .legend_area_size(26 * k)
                .position(self.legend.clone())
                .draw()
                .map_err(|e| draw_err(&e))?;
        }
        Ok(())
    }
}

impl Frame<'_> {
    /// The chart's texts inside the axes: left-aligned at their point, or right-aligned when
    /// the point is in the right fifth of the x range (so a label at a line's end stays inside).
    fn draw_annotations<'a, DB, X>(
        &self,
        chart: &mut ChartContext<'a, DB, Cartesian2d<X, RangedCoordf64>>,
    ) -> Result<(), PlotError>
    where
        DB: DrawingBackend + 'a,
        X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        use plotters::style::text_anchor::{HPos, Pos, VPos};
        let c = self.chart;
        let k = self.k as i32;
        let ((x0, x1), (y0, y1)) = (self.x, self.y);
        let right = |x: f64| {
            if c.x_log {
                x.ln() > x1.ln() - 0.2 * (x1.ln() - x0.max(f64::MIN_POSITIVE).ln())
            } else {
                x > x1 - 0.2 * (x1 - x0)
            }
        };
        let notes = c.annotations.iter().filter(|a| {
            let (x, y) = a.at;
            x >= x0 && x <= x1 && y >= y0 && y <= y1
        });
        chart
            .draw_series(notes.map(|a| {
                let (h, dx) = if right(a.at.0) {
                    (HPos::Right, -3 * k)
                } else {
                    (HPos::Left, 3 * k)
                };
                let style = ("sans-serif", (11 * k) as f64)
                    .into_font()
                    .color(&RGBColor(60, 60, 60))
                    .pos(Pos::new(h, VPos::Bottom));
                EmptyElement::at(a.at) + Text::new(a.text.clone(), (dx, -2 * k), style)
            }))
            .map_err(|e| PlotError::Draw {
                title: c.title.clone(),
                reason: e.to_string(),
            })?;
        Ok(())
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

#[cfg(test)]
mod legend_tests {
    use super::*;

    #[test]
    fn the_legend_goes_to_a_corner_the_data_leave_free() {
        // A line rising from the lower left to the upper right: both of those corners are
        // covered, the upper left is free.
        let rising: Vec<(f64, f64)> = (0..=100).map(|i| (i as f64, i as f64)).collect();
        let chart = LineChart::new("t", "x", "y").with(Series::line("a", rising));
        let r = chart.ranges().unwrap();
        let (pos, y) = chart.legend_layout(r);
        assert!(matches!(pos, SeriesLabelPosition::UpperLeft));
        assert_eq!(y, r[1]);
        // A band filling the whole plot: the y range is raised to leave room above the data.
        let band: Vec<(f64, f64)> = (0..=400)
            .map(|i| (i as f64, if i % 2 == 0 { 0.0 } else { 1.0 }))
            .collect();
        let chart = LineChart::new("t", "x", "y").with(Series::line("a", band));
        let r = chart.ranges().unwrap();
        let (_, (lo, hi)) = chart.legend_layout(r);
        assert_eq!(lo.to_bits(), r[1].0.to_bits());
        assert!(hi > r[1].1 + 0.1);
    }
}

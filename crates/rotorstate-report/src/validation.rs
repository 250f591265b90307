//! Plots of model validation (docs/model.md §6.5): residual correlations with their 99% bands,
//! simulated against measured output (a readable window of a few revolutions or seconds beside
//! whole-record statistics), pole-zero maps, the model's frequency response as a Bode diagram
//! (magnitude in dB and phase in degrees over a logarithmic frequency axis) against a
//! non-parametric estimate. [`identification_plots`] draws them all from an
//! [`IdentReport`].

use std::ops::Range;

use num_complex::Complex64;
use rotorstate::ident::{AzimuthSource, CorrelationTest, FittedModel, IdentReport, RotorAzimuth};
use rotorstate::record::Record;
use rotorstate::spectral::{excited_lines, steady_revolutions, WelchSpec};
use std::f64::consts::TAU;

use crate::plot::{stacked_svg, LineChart, PlotError, Series};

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

/// A frequency response as a Bode diagram's data.
#[derive(Debug, Clone, PartialEq)]
pub struct Bode {
    /// Frequencies, Hz.
    pub frequencies_hz: Vec<f64>,
    /// Magnitude `20 log10 |G|`, dB.
    pub magnitude_db: Vec<f64>,
    /// Phase `arg G`, degrees, unwrapped along frequency (no jumps of more than 180°), starting
    /// in (−180°, 180°].
    pub phase_deg: Vec<f64>,
}

impl Bode {
    /// The Bode data of a response `g` at `frequencies_hz` (same length; the shorter wins). A
    /// value that is not finite (an estimate undefined at a bin) gives NaN magnitude and phase
    /// there, and the unwrapping carries on from the last finite phase.
    pub fn of(frequencies_hz: &[f64], g: &[Complex64]) -> Bode {
        let mut phase_deg: Vec<f64> = Vec::with_capacity(g.len());
        let mut last: Option<f64> = None;
        for h in g {
            let p = h.arg().to_degrees();
            let p = match last {
                Some(prev) => p + 360.0 * ((prev - p) / 360.0).round(),
                None => p,
            };
            if p.is_finite() {
                last = Some(p);
            }
            phase_deg.push(p);
        }
        let n = frequencies_hz.len().min(g.len());
        let db = |h: &Complex64| {
            let m = h.norm();
            if m.is_nan() {
                f64::NAN
            } else {
                20.0 * m.max(1e-300).log10()
            }
        };
        Bode {
            frequencies_hz: frequencies_hz[..n].to_vec(),
            magnitude_db: g[..n].iter().map(db).collect(),
            phase_deg: phase_deg[..n].to_vec(),
        }
    }

    fn magnitude_points(&self) -> Vec<(f64, f64)> {
        pairs(&self.frequencies_hz, &self.magnitude_db)
    }

    fn phase_points(&self) -> Vec<(f64, f64)> {
        pairs(&self.frequencies_hz, &self.phase_deg)
    }
}

/// The points `(f, v)` at positive frequencies with a finite value: a bin where an estimate is
/// undefined (an FRF or coherence where the input has no power: 0/0) is left out of the line.
fn pairs(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    x.iter()
        .zip(y)
        .filter(|(f, v)| **f > 0.0 && f.is_finite() && v.is_finite())
        .map(|(&a, &b)| (a, b))
        .collect()
}

/// `n` frequencies spaced evenly in `log10 f` from `lo` to `hi` (Hz, `0 < lo < hi`).
pub fn log_frequencies(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let (a, b) = (lo.log10(), hi.log10());
    (0..n)
        .map(|i| 10f64.powf(a + (b - a) * i as f64 / (n.max(2) - 1) as f64))
        .collect()
}

/// The Bode diagram of a model's response against an estimate: magnitude (dB) above phase
/// (degrees), both over a logarithmic frequency axis (Hz).
pub fn bode_charts(model: &Bode, estimate: Option<(&Bode, &str)>) -> [LineChart; 2] {
    let mut mag = LineChart::new(
        "Frequency response (Bode): model against the H1 estimate",
        "frequency (Hz)",
        "|G| (dB)",
    )
    .log_x()
    .with(Series::line("model", model.magnitude_points()));
    let mut phase = LineChart::new("Phase", "frequency (Hz)", "arg G (deg)")
        .log_x()
        .with(Series::line("model", model.phase_points()));
    if let Some((e, label)) = estimate {
        mag = mag.with(Series::line(label, e.magnitude_points()));
        phase = phase.with(Series::line(label, e.phase_points()));
    }
    mag.size = (720, 360);
    phase.size = (720, 300);
    [mag, phase]
}

/// The magnitude-squared coherence `γ² = |G_uy|²/(G_uu G_yy)` (docs/model.md §7.1) over a
/// logarithmic frequency axis (Hz), on 0..1: the panel below a Bode diagram, saying where the
/// H1 estimate can be trusted (near 1) and where noise or nonlinearity dominate (near 0).
pub fn coherence_chart(frequencies_hz: &[f64], coherence: &[f64], segments: usize) -> LineChart {
    let mut chart = LineChart::new(
        format!("Coherence γ² (Welch, {segments} segments)"),
        "frequency (Hz)",
        "γ²",
    )
    .log_x()
    .with(Series::line(
        "γ² = |G_uy|²/(G_uu G_yy)",
        pairs(frequencies_hz, coherence),
    ));
    chart.y_range = Some((0.0, 1.05));
    chart.size = (720, 240);
    chart
}

/// Mark the excited lines `lines_hz` (Hz) of a multisine input on every chart of a figure as
/// dashed vertical lines, labelled on the first chart in Hz, or per rev when the rotor speed
/// `rotor_speed` (rad/s) is known (docs/model.md §7.1). The y extent of each mark is the
/// chart's fixed range, or that of its data lines.
pub fn mark_lines(charts: &mut [LineChart], lines_hz: &[f64], rotor_speed: Option<f64>) {
    for (k, chart) in charts.iter_mut().enumerate() {
        let ys = chart
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1));
        let (lo, hi) = chart.y_range.unwrap_or_else(|| {
            ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| {
                (lo.min(y), hi.max(y))
            })
        });
        if !(lo.is_finite() && hi.is_finite()) {
            continue;
        }
        for (i, &f) in lines_hz.iter().enumerate() {
            let label = if k == 0 && i == 0 {
                "excited lines (input)"
            } else {
                ""
            };
            chart
                .series
                .push(Series::reference(label, vec![(f, lo), (f, hi)]));
            if k == 0 {
                let text = match rotor_speed {
                    Some(w) => format!("{}/rev", crate::render::format::num(f * TAU / w, 2)),
                    None => format!("{} Hz", crate::render::format::num(f, 2)),
                };
                chart.annotations.push(crate::plot::Annotation {
                    at: (f, lo + 0.04 * (hi - lo)),
                    text,
                });
            }
        }
    }
}

/// The samples of a readable window of a record of `n` samples every `ts` s: four whole
/// revolutions from the first revolution after the middle ([`steady_revolutions`]) when the
/// unwrapped azimuth `psi` is known; otherwise five seconds (at most 1000 samples, at least
/// 50) from the middle of the record.
pub fn readable_window(n: usize, ts: f64, psi: Option<&[f64]>) -> Range<usize> {
    if let Some(psi) = psi.filter(|p| p.len() == n && n > 1) {
        let steady = steady_revolutions(psi);
        let start = steady.start.min(n - 1);
        let end_psi = psi[start] + 4.0 * std::f64::consts::TAU;
        let end = (start..n).find(|&i| psi[i] >= end_psi).unwrap_or(n);
        if end > start + 1 {
            return start..end;
        }
    }
    let len = ((5.0 / ts).round() as usize).clamp(50, 1000).min(n);
    let start = (n / 2).min(n - len);
    start..start + len
}

/// Simulated against measured output: the samples `window` drawn as lines a reader can follow,
/// above the whole record's statistics (rms of the output and of the simulation error per block
/// of the record), with the window marked.
pub fn simulation_charts(
    time: &[f64],
    measured: &[f64],
    simulated: &[f64],
    fit_percent: f64,
    y_label: &str,
    window: Range<usize>,
) -> [LineChart; 2] {
    let n = time.len().min(measured.len()).min(simulated.len());
    let w = window.start.min(n)..window.end.min(n);
    let pick = |v: &[f64]| -> Vec<(f64, f64)> {
        time[w.clone()]
            .iter()
            .zip(&v[w.clone()])
            .map(|(&t, &y)| (t, y))
            .collect()
    };
    let rms = |v: &mut dyn Iterator<Item = f64>| {
        let (s, c) = v.fold((0.0, 0usize), |(s, c), x| (s + x * x, c + 1));
        (s / c.max(1) as f64).sqrt()
    };
    let error = |i: usize| measured[i] - simulated[i];
    let (t0, t1) = (
        time[w.start.min(n.saturating_sub(1))],
        time[w.end.saturating_sub(1)],
    );
    let window_chart = LineChart::new(
        format!(
            "Simulation against data (fit {fit_percent:.1} % over the record), {:.3} s to {:.3} s",
            t0, t1
        ),
        "time (s)",
        y_label,
    )
    .with(Series::line("measured", pick(measured)))
    .with(Series::line("simulated (input only)", pick(simulated)));
    let blocks = 200.min(n.max(1));
    let block = n.div_ceil(blocks).max(1);
    let mut out_rms = Vec::new();
    let mut err_rms = Vec::new();
    for b in (0..n).step_by(block) {
        let e = (b + block).min(n);
        let mid = 0.5 * (time[b] + time[e - 1]);
        out_rms.push((mid, rms(&mut measured[b..e].iter().copied())));
        err_rms.push((mid, rms(&mut (b..e).map(error))));
    }
    let total_out = rms(&mut measured[..n].iter().copied());
    let total_err = rms(&mut (0..n).map(error));
    let top = out_rms.iter().map(|p| p.1).fold(0.0, f64::max);
    let mut stats = LineChart::new(
        format!(
            "Whole record ({:.1} s): rms of the output {total_out:.4}, of the simulation error {total_err:.4}",
            time[n.saturating_sub(1)] - time[0]
        ),
        "time (s)",
        format!("rms per block of {block} samples"),
    )
    .with(Series::line("output", out_rms))
    .with(Series::line("measured − simulated", err_rms))
    .with(Series::reference(
        "window above",
        vec![(t0, 0.0), (t0, top), (t1, top), (t1, 0.0)],
    ));
    stats.size = (720, 300);
    [window_chart, stats]
}

/// Every validation plot of an identified model as `(file name, SVG text)`: residual
/// autocorrelation and residual–input cross-correlations, simulation (window and whole-record
/// statistics), poles and zeros, and the Bode diagram against the Welch H1 estimate above the
/// coherence, the excited lines of a multisine input marked ([`mark_lines`]; per rev at
/// `rotor_speed` rad/s when given, else at the report's or the record's azimuth speed) — for
/// the polynomial models; the simulation for PARX; nothing for the periodic coefficients.
///
/// # Errors
/// [`PlotError::Data`] for data that cannot be drawn (a column absent, too short a record for
/// a spectral estimate).
pub fn identification_plots(
    report: &IdentReport,
    record: &Record,
    rotor_speed: Option<f64>,
) -> Result<Vec<(String, String)>, PlotError> {
    let data_err = |reason: String| PlotError::Data {
        title: "identification plots".into(),
        reason,
    };
    let mut out = Vec::new();
    let Some(simulated) = &report.simulation else {
        return Ok(out);
    };
    let y_name = &report.outputs[0];
    let y = record.column(y_name).map_err(|e| data_err(e.to_string()))?;
    let ts = report.sample_time_s;
    let time: Vec<f64> = (0..y.len()).map(|k| k as f64 * ts).collect();
    let psi = RotorAzimuth::from_record(record, &AzimuthSource::default(), ts).ok();
    let window = readable_window(y.len(), ts, psi.as_ref().map(|p| p.unwrapped.as_slice()));
    let fit = report
        .figures
        .fit_simulation_percent
        .unwrap_or(report.figures.fit_one_step_percent);
    out.push((
        "simulation.svg".to_string(),
        stacked_svg(&simulation_charts(&time, y, simulated, fit, y_name, window))?,
    ));
    let (FittedModel::Poly { model, .. }, Some(v)) = (&report.model, &report.validation) else {
        return Ok(out);
    };
    out.push((
        "residual_autocorrelation.svg".into(),
        correlation_chart(&v.autocorrelation, "Residual autocorrelation", "r_εε(k)").to_svg()?,
    ));
    for (i, (t, u_name)) in v.cross_correlation.iter().zip(&report.inputs).enumerate() {
        out.push((
            format!("residual_input_correlation_{}.svg", i + 1),
            correlation_chart(
                t,
                &format!("Residual–input cross-correlation, {u_name}"),
                "r_εu(k)",
            )
            .to_svg()?,
        ));
    }
    out.push((
        "poles_zeros.svg".into(),
        pole_zero_chart(
            &v.poles[0],
            &v.zeros[0],
            "Poles and zeros of B/(A F), z-plane",
        )
        .to_svg()?,
    ));
    let u = record
        .column(&report.inputs[0])
        .map_err(|e| data_err(e.to_string()))?;
    let nperseg = (y.len() / 8).clamp(16, 1024);
    let spectra = WelchSpec::new(1.0 / ts, nperseg)
        .plan()
        .and_then(|mut plan| plan.cross_spectra(u, y))
        .map_err(|e| data_err(e.to_string()))?;
    let nyquist = 0.5 / ts;
    let lo = spectra
        .frequencies
        .get(1)
        .copied()
        .unwrap_or(nyquist / 1000.0);
    let f = log_frequencies(lo, nyquist, 400);
    let model_bode = Bode::of(&f, &model.frequency_response(0, &f));
    let h1 = Bode::of(&spectra.frequencies, &spectra.h1());
    let mut charts = bode_charts(&model_bode, Some((&h1, "H1 = G_uy/G_uu (Welch)"))).to_vec();
    // A single segment's coherence is 1 whatever the data: drawn only from two segments on.
    if spectra.segments >= 2 {
        let coherence = spectra.coherence();
        charts.push(coherence_chart(
            &spectra.frequencies,
            &coherence,
            spectra.segments,
        ));
    }
    let rotor_speed = (rotor_speed.or(report.rotor.map(|r| r.speed_rad_s)))
        .or(psi.as_ref().map(|p| p.mean_speed))
        .filter(|w| w.is_finite() && *w > 0.0);
    let lines = excited_lines(&spectra.frequencies, &spectra.guu);
    mark_lines(&mut charts, &lines, rotor_speed);
    out.push(("frequency_response.svg".into(), stacked_svg(&charts)?));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rotorstate::ident::PolyModel;
    use std::f64::consts::PI;

    /// `G(z) = 0.5 z⁻¹/(1 − 0.8 z⁻¹)` at Ts = 0.01 s: `|G| = 0.5/√(1 − 1.6 cos ωT + 0.64)`,
    /// `arg G = −ωT − atan2(0.8 sin ωT, 1 − 0.8 cos ωT)` (continuous from 0 at DC to −180° at
    /// Nyquist).
    #[test]
    fn bode_data_are_the_analytic_first_order_response_at_the_plotted_frequencies() {
        let ts = 0.01;
        let model = PolyModel {
            a: vec![1.0, -0.8],
            b: vec![vec![0.5]],
            nk: vec![1],
            c: vec![1.0],
            d: vec![1.0],
            f: vec![vec![1.0]],
            ts,
        };
        let f = log_frequencies(0.05, 50.0, 200);
        let bode = Bode::of(&f, &model.frequency_response(0, &f));
        let [mag, phase] = bode_charts(&bode, None);
        assert!(mag.x_log && phase.x_label == "frequency (Hz)");
        let (m, p) = (&mag.series[0].points, &phase.series[0].points);
        assert_eq!((m.len(), p.len()), (200, 200));
        for (&(fm, db), &(fp, deg)) in m.iter().zip(p) {
            assert_eq!(fm.to_bits(), fp.to_bits());
            let w = 2.0 * PI * fm * ts;
            let want_db = 20.0 * (0.5 / (1.0 - 1.6 * w.cos() + 0.64).sqrt()).log10();
            let want_deg = (-w - (0.8 * w.sin()).atan2(1.0 - 0.8 * w.cos())).to_degrees();
            assert!(
                (db - want_db).abs() < 1e-9,
                "{fm} Hz: {db} dB, want {want_db}"
            );
            assert!(
                (deg - want_deg).abs() < 1e-9,
                "{fm} Hz: {deg}°, want {want_deg}"
            );
        }
        // Log spacing: a constant ratio between neighbours, 0.05 Hz to Nyquist.
        assert!((f[0] - 0.05).abs() < 1e-12 && (f[199] - 50.0).abs() < 1e-9);
        assert!((f[1] / f[0] - f[199] / f[198]).abs() < 1e-9);
        let svg = stacked_svg(&[mag, phase]).unwrap();
        assert!(svg.contains("arg G (deg)") && svg.contains("|G| (dB)"));
    }

    /// A second-order resonance: the phase passes −180° without a jump of 360°.
    #[test]
    fn phase_is_unwrapped_through_minus_180_degrees() {
        let ts = 0.001;
        let r: f64 = 0.99;
        let th = 2.0 * PI * 20.0 * ts;
        let model = PolyModel {
            a: vec![1.0, -2.0 * r * th.cos(), r * r],
            b: vec![vec![1.0]],
            nk: vec![2],
            c: vec![1.0],
            d: vec![1.0],
            f: vec![vec![1.0]],
            ts,
        };
        let f = log_frequencies(1.0, 400.0, 500);
        let b = Bode::of(&f, &model.frequency_response(0, &f));
        for w in b.phase_deg.windows(2) {
            assert!((w[1] - w[0]).abs() < 90.0, "{w:?}");
        }
        assert!(b.phase_deg[499] < -180.0);
    }

    /// Excited lines at 4 and 12 Hz on a 4 Hz rotor are labelled 1.00/rev and 3.00/rev on the
    /// first chart (Hz without a rotor speed) and drawn on every chart across its y extent; the
    /// coherence panel is fixed to 0..1.05 and draws the given values.
    #[test]
    fn excited_lines_are_marked_per_rev_or_in_hz_and_the_coherence_is_on_0_to_1() {
        let f = [1.0, 2.0, 4.0, 8.0, 12.0];
        let coherence = [0.2, 0.5, 0.99, 0.4, 0.98];
        let model = Bode::of(&f, &[Complex64::new(1.0, 1.0); 5]);
        let mut charts = bode_charts(&model, None).to_vec();
        charts.push(coherence_chart(&f, &coherence, 7));
        assert_eq!(charts[2].y_range, Some((0.0, 1.05)));
        assert_eq!(charts[2].series[0].points[2], (4.0, 0.99));
        assert!(charts[2].title.contains("7 segments"));
        mark_lines(&mut charts, &[4.0, 12.0], Some(2.0 * PI * 4.0));
        let texts: Vec<&str> = charts[0]
            .annotations
            .iter()
            .map(|a| a.text.as_str())
            .collect();
        assert_eq!(texts, ["1.00/rev", "3.00/rev"]);
        for c in &charts {
            let marks: Vec<&Series> = c.series.iter().filter(|s| s.reference).collect();
            assert_eq!(marks.len(), 2, "{}", c.title);
            assert_eq!(marks[1].points[0].0.to_bits(), 12f64.to_bits());
        }
        assert_eq!(charts[2].series[1].points, vec![(4.0, 0.0), (4.0, 1.05)]);
        let mut plain = bode_charts(&model, None).to_vec();
        mark_lines(&mut plain, &[12.0], None);
        assert_eq!(plain[0].annotations[0].text, "12.00 Hz");
        let svg = stacked_svg(&charts).unwrap();
        assert!(svg.contains("excited lines (input)") && svg.contains("3.00/rev"));
        assert!(svg.contains("Coherence γ²"));
    }

    /// An FRF with undefined bins (NaN where the input has no power) is drawn without them,
    /// rather than refused.
    #[test]
    fn bins_that_are_not_finite_are_left_out_of_the_bode_lines() {
        let f = [0.0, 1.0, 2.0, 3.0];
        let g = [
            Complex64::new(1.0, 0.0),
            Complex64::new(f64::NAN, f64::NAN),
            Complex64::new(2.0, 0.0),
            Complex64::new(1.0, 1.0),
        ];
        let bode = Bode::of(&f, &g);
        // The phase after the undefined bin is unwrapped from the last finite one: 45°.
        assert!(
            (bode.phase_deg[3] - 45.0).abs() < 1e-12,
            "{:?}",
            bode.phase_deg
        );
        let [mag, phase] = bode_charts(&bode, None);
        assert_eq!(mag.series[0].points.len(), 2);
        assert_eq!(phase.series[0].points.len(), 2);
        let coherence = coherence_chart(&f, &[1.0, f64::NAN, 0.5, 0.2], 3);
        assert_eq!(coherence.series[0].points.len(), 2);
        assert!(stacked_svg(&[mag, phase, coherence]).is_ok());
    }

    #[test]
    fn the_window_is_four_revolutions_or_five_seconds() {
        // 2 Hz rotor at 100 Hz for 60 s, ψ = 1 rad at t = 0: 200 samples (4 revolutions) from
        // the first whole revolution after the middle, ψ = 61·2π at k = (61·2π − 1)/(0.04π),
        // so sample 3043.
        let psi: Vec<f64> = (0..6000)
            .map(|k| 1.0 + 2.0 * PI * 2.0 * k as f64 * 0.01)
            .collect();
        let w = readable_window(6000, 0.01, Some(&psi));
        assert_eq!(w.start, 3043, "{w:?}");
        assert!((200..=201).contains(&w.len()), "{w:?}");
        // No rotor: 5 s at 100 Hz from the middle.
        assert_eq!(readable_window(6000, 0.01, None), 3000..3500);
        // A short record is shown whole.
        assert_eq!(readable_window(30, 0.01, None), 0..30);
    }
}

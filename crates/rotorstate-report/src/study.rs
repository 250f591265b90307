//! The study report: one self-contained HTML page (inline CSS and SVG, no scripts, no network)
//! from a [`BittantiLoveraStudy`] or a [`PrdlStudy`].

use rotorstate::study::{BittantiLoveraStudy, IdentRow, PrdlStudy, TimeSeries};

use crate::plot::{LineChart, PlotError, Series};

const CSS: &str = "body{font-family:Georgia,serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222;background:#fff}\
h1{font-size:1.8em;border-bottom:2px solid #1f77b4}h2{margin-top:2em;color:#1f4e79;border-bottom:1px solid #ccc}\
table{border-collapse:collapse;margin:1em 0;font-family:Menlo,monospace;font-size:.85em}\
td,th{border:1px solid #bbb;padding:.25em .6em;text-align:right}th{background:#eef3f8}\
td:first-child,th:first-child{text-align:left}.verdict{background:#f3f8ee;border-left:4px solid #2ca02c;padding:.5em 1em;margin:1em 0}\
pre{background:#f6f6f6;padding:1em;font-size:.8em;overflow:auto;max-height:30em}.figs{display:flex;flex-wrap:wrap;gap:8px}\
.figs svg{border:1px solid #eee}";

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn e(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.4e}")
    } else {
        "—".into()
    }
}

fn f4(v: f64) -> String {
    format!("{v:.4}")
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

fn verdict(v: &str) -> String {
    format!("<p class=\"verdict\"><b>Verdict.</b> {}</p>", esc(v))
}

fn pairs(x: &[f64], y: &[f64], step: usize) -> Vec<(f64, f64)> {
    x.iter()
        .zip(y)
        .step_by(step.max(1))
        .map(|(a, b)| (*a, *b))
        .collect()
}

fn series_chart(
    ts: &TimeSeries,
    title: &str,
    y_label: &str,
    cols: &[(&str, &str)],
) -> Result<String, PlotError> {
    let t = ts.column("time_s").unwrap_or(&[]);
    let step = (t.len() / 1500).max(1);
    let mut c = LineChart::new(title, "time (s)", y_label);
    c.size = (540, 320);
    for (col, label) in cols {
        if let Some(v) = ts.column(col) {
            c = c.with(Series::line(*label, pairs(t, v, step)));
        }
    }
    c.to_svg()
}

fn page(title: &str, body: &str) -> String {
    format!(
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title><style>{CSS}</style></head><body>{body}</body></html>\n",
        esc(title)
    )
}

fn ident_rows(rows: &[&IdentRow]) -> Vec<Vec<String>> {
    rows.iter()
        .map(|r| {
            let coef = |v: &[f64], n: usize| -> Vec<String> {
                (0..n)
                    .map(|i| v.get(i).map(|x| f4(*x)).unwrap_or_default())
                    .collect()
            };
            let mut row = vec![
                r.case.clone(),
                r.model.clone(),
                r.snr_db
                    .map(|s| format!("{s} dB"))
                    .unwrap_or("noise-free".into()),
            ];
            if r.a.is_empty() {
                row.extend(coef(&r.f, 4));
            } else {
                row.extend(coef(&r.a, 4));
            }
            row.extend(coef(&r.b, 2));
            row.push(e(r.fpe));
            row.push(e(r.error_covariance));
            row.push(e(r.error_covariance_noise_free_estimate));
            row.push(
                r.fit_simulation_percent
                    .map(|f| format!("{f:.1}"))
                    .unwrap_or_default(),
            );
            row
        })
        .collect()
}

const IDENT_HEAD: [&str; 13] = [
    "case",
    "model",
    "SNR",
    "a1 / f1",
    "a2 / f2",
    "a3 / f3",
    "a4 / f4",
    "b1",
    "b2",
    "FPE (rad²)",
    "Cov[ŷ−y] (rad²)",
    "Cov[ŷ−y₀] (rad²)",
    "sim. fit (%)",
];

/// The bittanti-lovera report; `config_toml` is the merged configuration, `files` the data files
/// written beside it.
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
        "<p>A {}-mode articulated blade (frequencies {} /rev at Ω = {:.2} rad/s) simulated with quasi-steady strip aerodynamics; accelerometers on blade 1; estimators, spillover, placement and identification from the <code>rotorstate</code> library. Records: §VI {} s, Table 1 {} s, identification {} s{}.</p>",
        s.frequencies_per_rev.len(),
        s.frequencies_per_rev.iter().map(|f| format!("{f:.2}")).collect::<Vec<_>>().join(", "),
        s.rotor_speed,
        s.options.transient_s,
        s.options.steady_s,
        s.options.ident_s,
        if s.options.quick { " (quick run)" } else { "" }
    );
    // §VI
    let t = &s.transients;
    b += &format!(
        "<h2>§VI Estimators from non-zero initial conditions (forward flight, μ = {})</h2>",
        t.advance_ratio
    );
    b += "<div class=\"figs\">";
    for r in &t.runs {
        if let Some(ts) = s
            .series
            .iter()
            .find(|x| x.name == format!("transient_{}", r.key))
        {
            b += &series_chart(
                ts,
                &r.label,
                "flapping q1 (rad)",
                &[("q1_true", "true"), ("q1_estimated", "estimated")],
            )?;
        }
    }
    b += "</div>";
    let rows: Vec<Vec<String>> = t
        .runs
        .iter()
        .map(|r| {
            vec![
                r.label.clone(),
                r.stations
                    .iter()
                    .map(|x| format!("{x:.2}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                r.alpha_per_rev.map(f4).unwrap_or("—".into()),
                r.rms_error
                    .iter()
                    .map(|v| e(*v))
                    .collect::<Vec<_>>()
                    .join(" / "),
                r.rms_error_steady
                    .iter()
                    .map(|v| e(*v))
                    .collect::<Vec<_>>()
                    .join(" / "),
                e(r.harmonics.get(1).map(|h| h.error).unwrap_or(f64::NAN)),
            ]
        })
        .collect();
    b += &table(
        &[
            "estimator",
            "stations (x/R)",
            "α (/rev)",
            "RMS error, whole record (q1 / q2)",
            "RMS error, steady (q1 / q2)",
            "|β̂1 − β1| 1/rev (rad)",
        ],
        &rows,
    );
    let mut hc = LineChart::new(
        "Steady-state flapping harmonics, |estimate − truth|",
        "harmonic n (/rev)",
        "log10 |error| (rad)",
    );
    hc.size = (540, 320);
    for r in &t.runs {
        hc = hc.with(Series::line(
            r.label.clone(),
            r.harmonics
                .iter()
                .map(|h| (h.harmonic as f64, h.error.max(1e-16).log10()))
                .collect(),
        ));
    }
    b += &hc.to_svg()?;
    b += &verdict(&t.verdict);
    // Table 1
    let t1 = &s.table1;
    b += &format!("<h2>Table 1 — first-harmonic flapping from one sensor (harmonic estimator, K = 1, N = 4, μ = {})</h2>", t1.advance_ratio);
    let c = |v: &rotorstate::estimate::ComplexValue| format!("{:.5} {:+.5}i", v.re, v.im);
    b += &table(
        &["", "β1 (rad)", "|error| (rad)", "paper"],
        &[
            vec!["true".into(), c(&t1.truth), "".into(), c(&t1.paper[0])],
            vec![
                "sensor at 10% R".into(),
                c(&t1.root),
                e(t1.root_error),
                c(&t1.paper[1]),
            ],
            vec![
                "sensor at 90% R".into(),
                c(&t1.tip),
                e(t1.tip_error),
                c(&t1.paper[2]),
            ],
        ],
    );
    b += &verdict(&t1.verdict);
    // Placement
    let p = &s.placement;
    b += "<h2>Sensor-location rationale</h2>";
    b += &format!("<p>Objective: {}.</p>", esc(&p.objective));
    let mut pc = LineChart::new(
        "Spillover objective of one sensor along the span (K = 1)",
        "sensor station x/R",
        "log10 J",
    );
    pc.size = (720, 340);
    pc = pc.with(Series::line(
        "J(x)",
        p.profile_k1
            .iter()
            .map(|(x, j)| (*x, j.max(1e-300).log10()))
            .collect(),
    ));
    b += &pc.to_svg()?;
    let mut prow = vec![
        vec![
            "K = 1 best".into(),
            p.best_k1
                .stations
                .iter()
                .map(|x| f4(*x))
                .collect::<Vec<_>>()
                .join(", "),
            e(p.best_k1.objective),
        ],
        vec!["K = 1 at 10% R".into(), "0.1".into(), e(p.objective_root)],
        vec!["K = 1 at 90% R".into(), "0.9".into(), e(p.objective_tip)],
        vec![
            "K = 2 best".into(),
            p.best_k2
                .stations
                .iter()
                .map(|x| f4(*x))
                .collect::<Vec<_>>()
                .join(", "),
            e(p.best_k2.objective),
        ],
    ];
    for (i, r) in p.runners_up_k2.iter().take(3).enumerate() {
        prow.push(vec![
            format!("K = 2 runner-up {}", i + 1),
            r.stations
                .iter()
                .map(|x| f4(*x))
                .collect::<Vec<_>>()
                .join(", "),
            e(r.objective),
        ]);
    }
    b += &table(&["placement", "stations (x/R)", "J"], &prow);
    b += &verdict(&p.verdict);
    // §VII
    let id = &s.identification;
    b += "<h2>§VII Identification of flapping dynamics from estimated flapping (Tables 2–3)</h2>";
    b += &format!(
        "<p>Hover; multiharmonic collective perturbation (components at {} Hz, {:.2}° each, Schroeder phases); accelerations recorded at 1000 Hz, {}-Hz anti-alias filter, resampled to {} Hz; flapping estimated by the K = 2 inverse filter at {} R (α = {:.4}/rev); ARX(4,2) by least squares, Box–Jenkins(2,2,4,4) by prediction error. ŷ: the model's output simulated from the pitch. Cov[ŷ−y]: against the true flapping y recorded through the same anti-alias filter and resampler (the paper's column). Cov[ŷ−y₀]: against y₀, the flapping the same filter estimates from the same run's noise-free accelerations — the error the noise makes the identification commit. The filter's own error on noise-free data, Cov[y₀−y] = {}, is under every row of the first column: its complex error at 1/rev is {:.0}% under the paper's magnitude-only design rule.</p>",
        id.input_frequencies_hz.iter().map(|f| format!("{f:.2}")).collect::<Vec<_>>().join(", "),
        id.input_amplitude_rad.to_degrees(),
        id.anti_alias_hz,
        id.sample_rate_hz,
        id.stations.iter().map(|x| format!("{x:.2}")).collect::<Vec<_>>().join(", "),
        id.alpha_per_rev,
        e(id.estimator_error_covariance),
        100.0 * id.first_harmonic_filter_error
    );
    b += &table(
        &IDENT_HEAD,
        &ident_rows(&id.rows.iter().collect::<Vec<_>>()),
    );
    b += "<div class=\"figs\">";
    const TRUE_VS_ESTIMATED: [(&str, &str); 2] = [
        ("q1_true_rad", "true"),
        ("q1_estimated_rad", "estimated (K = 2)"),
    ];
    const MODELS: [(&str, &str); 3] = [
        ("q1_noise_free_estimate_rad", "noise-free estimate y₀"),
        ("arx_simulated_rad", "ARX(4,2)"),
        ("bj_simulated_rad", "BJ(2,2,4,4)"),
    ];
    for (name, title, cols) in [
        (
            "identification_A",
            "Case A (noise-free): flapping",
            &TRUE_VS_ESTIMATED[..],
        ),
        (
            "identification_C",
            "Case C (10 dB): flapping",
            &TRUE_VS_ESTIMATED[..],
        ),
        (
            "identification_C",
            "Case C (10 dB): the models' simulated flapping",
            &MODELS[..],
        ),
    ] {
        if let Some(ts) = s.series.iter().find(|x| x.name == name) {
            // The first two seconds (350 samples at 175 Hz).
            let n = ts.column("time_s").map_or(0, |t| t.len().min(350));
            let short = TimeSeries {
                name: ts.name.clone(),
                columns: ts.columns.clone(),
                values: ts.values.iter().map(|v| v[..n].to_vec()).collect(),
            };
            b += &series_chart(&short, title, "flapping, mean removed (rad)", cols)?;
        }
    }
    b += "</div>";
    b += &verdict(&id.verdict);
    // §VIII
    let rb = &s.robustness;
    b += "<h2>§VIII Robustness: filter designed with approximate shapes or wrong stations (Table 4)</h2>";
    let rows: Vec<&IdentRow> = rb.rows.iter().map(|r| &r.arx).collect();
    // Noise-free cases: the column against the noise-free estimate is the model's own misfit.
    let noise_col = IDENT_HEAD
        .iter()
        .position(|h| h.starts_with("Cov[ŷ−y₀]"))
        .expect("column");
    let mut head = IDENT_HEAD.to_vec();
    head[0] = "condition";
    head.remove(noise_col);
    let mut tr = ident_rows(&rows);
    for (row, r) in tr.iter_mut().zip(&rb.rows) {
        row[0] = r.condition.clone();
        row.remove(noise_col);
    }
    b += &table(&head, &tr);
    if let Some(m) = &rb.monte_carlo {
        b += &format!("<p>Monte Carlo: {} runs (seed {}), SNR {} dB, station error σ = {} R, approximate shapes in {:.0}% of runs.</p>", m.runs, m.seed, m.snr_db, m.station_error_std, 100.0 * m.approximate_shape_fraction);
        b += &table(
            &["quantity", "5%", "50%", "95%"],
            &[
                vec![
                    "Cov[ŷ−y] (rad²)".into(),
                    e(m.error_covariance.p5),
                    e(m.error_covariance.p50),
                    e(m.error_covariance.p95),
                ],
                vec!["FPE (rad²)".into(), e(m.fpe.p5), e(m.fpe.p50), e(m.fpe.p95)],
                vec![
                    "flap RMS error (rad)".into(),
                    e(m.flap_rms_error.p5),
                    e(m.flap_rms_error.p50),
                    e(m.flap_rms_error.p95),
                ],
            ],
        );
    }
    b += &verdict(&rb.verdict);
    b += &footer(config_toml, files);
    Ok(page("rotorstate study — bittanti-lovera", &b))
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

/// The prdl report.
///
/// # Errors
/// [`PlotError`] when a figure cannot be drawn.
pub fn prdl_html(s: &PrdlStudy, config_toml: &str, files: &[String]) -> Result<String, PlotError> {
    let mut b = String::new();
    b += "<h1>rotorstate study — PRDL model rotor (thesis chapter 5)</h1>";
    b += &format!(
        "<p>3-bladed hingeless Froude-scaled rotor, Ω = {:.2} rad/s, frequency ratios {} /rev; hover with a multisine collective, {} s at 1000 Hz through the 25 Hz pre-filter.</p>",
        s.rotor_speed,
        s.frequencies_per_rev.iter().map(|f| format!("{f:.3}")).collect::<Vec<_>>().join(", "),
        s.duration_s
    );
    b += "<h2>Four accelerometers</h2>";
    b += &table(
        &[
            "set",
            "stations (x/R)",
            "cond (non-dimensional)",
            "cond (SI)",
            "observer RMS error q1 (noisy)",
            "observer RMS error q2 (noisy)",
        ],
        &s.sensor_sets
            .iter()
            .map(|x| {
                vec![
                    x.name.clone(),
                    x.stations
                        .iter()
                        .map(|v| format!("{v:.3}"))
                        .collect::<Vec<_>>()
                        .join(", "),
                    format!("{:.2}", x.condition_number),
                    e(x.condition_number_dimensional),
                    x.observer_rms_error
                        .first()
                        .map(|v| e(*v))
                        .unwrap_or_default(),
                    x.observer_rms_error
                        .get(1)
                        .map(|v| e(*v))
                        .unwrap_or_default(),
                ]
            })
            .collect::<Vec<_>>(),
    );
    b += &format!(
        "<p>Observer errors: the kinematic observer designed for each set, on the same run with accelerometer noise at {} dB, against the true modal coordinates seen through the same pre-filter (modal units).</p><p>{}</p><p>Placement objective: {}.</p>",
        rotorstate::study::SENSOR_COMPARISON_SNR_DB,
        esc(&s.printed_matrix_note),
        esc(&s.placement_objective)
    );
    b += &verdict(&s.verdicts[0]);
    b += "<h2>Kinematic observer, thesis gains</h2>";
    b += &format!(
        "<p>Gains per rev: {}.</p>",
        s.gains_per_rev
            .iter()
            .map(|(a, c)| format!("({a}, {c})"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    if let Some(ts) = s.series.first() {
        b += "<div class=\"figs\">";
        b += &series_chart(
            ts,
            "Flap mode q1",
            "q1 (modal coordinate)",
            &[("q1_true", "true"), ("q1_estimated", "observer")],
        )?;
        b += &series_chart(
            ts,
            "First bending q2",
            "q2 (tip deflection / R)",
            &[("q2_true", "true"), ("q2_estimated", "observer")],
        )?;
        b += "</div>";
    }
    b += &verdict(&s.verdicts[1]);
    b += "<h2>UDU' periodic coefficients (constant terms, hover)</h2>";
    b += &table(
        &[
            "mode",
            "coefficient",
            "expected",
            "from true states",
            "from observer",
        ],
        &s.coefficients
            .iter()
            .map(|c| {
                vec![
                    c.mode.to_string(),
                    c.coefficient.clone(),
                    f4(c.expected),
                    f4(c.from_true_states),
                    f4(c.from_observer),
                ]
            })
            .collect::<Vec<_>>(),
    );
    b += &format!("<p>{}</p>", esc(&s.expectation_note));
    b += &verdict(&s.verdicts[2]);
    b += &footer(config_toml, files);
    Ok(page("rotorstate study — prdl", &b))
}

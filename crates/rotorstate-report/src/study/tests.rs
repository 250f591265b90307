//! Every number a report table shows is the metrics.json value at its place, rounded to nearest
//! at the last printed digit; every verdict shown is the one metrics.json holds.
//!
//! The rule is checked from the printed text alone: a cell token such as `1.2345e-5` or
//! `0.6951` is parsed back, its last printed place (`10^(x−4)` for a 4-decimal mantissa and
//! exponent `x`, `10^−d` for `d` decimals) gives the rounding unit, and the metrics.json value
//! must lie within half a unit of it. The printed precision itself is checked too ([`Fmt`]).

use rotorstate::scenario::Config;
use rotorstate::study::{self, Study, StudyKind, StudyOptions, ESTIMATED, TRUE};
use serde_json::Value;

use super::{html, leave_room_for_legend, metrics_json};
use crate::plot::{LineChart, Series};

/// How a number is printed: `{:.Ne}` or `{:.N}`.
#[derive(Debug, Clone, Copy)]
enum Fmt {
    Sci(usize),
    Fixed(usize),
}

/// Whether the printed `token` is `value` printed as `fmt` (rounded to nearest at its last
/// place); `—` stands for a value that is not a finite number.
fn shows(token: &str, value: &Value, fmt: Fmt) -> Result<(), String> {
    let v = value.as_f64();
    if token == "—" {
        return match v {
            None => Ok(()),
            Some(x) if !x.is_finite() => Ok(()),
            Some(x) => Err(format!("— shown for {x}")),
        };
    }
    let v = v.ok_or_else(|| format!("{token} shown for {value}"))?;
    let shown: f64 = token
        .parse()
        .map_err(|_| format!("{token} is not a number"))?;
    let (mantissa, exponent) = match token.split_once('e') {
        Some((m, x)) => (
            m,
            x.parse::<i32>().map_err(|_| format!("{token}: exponent"))?,
        ),
        None => (token, 0),
    };
    let decimals = mantissa.split_once('.').map_or(0, |(_, d)| d.len());
    match fmt {
        Fmt::Sci(d) if token.contains('e') && decimals == d => {}
        Fmt::Fixed(d) if !token.contains('e') && decimals == d => {}
        _ => return Err(format!("{token} is not printed as {fmt:?}")),
    }
    let unit = 10f64.powi(exponent - decimals as i32);
    if (shown - v).abs() <= 0.5 * unit * (1.0 + 1e-9) {
        Ok(())
    } else {
        Err(format!("{token} shown for {v} (unit {unit})"))
    }
}

/// The cells of every `<table>` of a page, unescaped, in order: tables → rows → cells.
fn tables(html: &str) -> Vec<Vec<Vec<String>>> {
    let unescape = |s: &str| {
        s.replace("&lt;", "<")
            .replace("&gt;", ">")
            .replace("&amp;", "&")
    };
    html.split("<table>")
        .skip(1)
        .map(|t| {
            let t = &t[..t.find("</table>").expect("closed table")];
            t.split("<tr>")
                .skip(1)
                .map(|row| {
                    row.split("<td>")
                        .skip(1)
                        .map(|c| unescape(&c[..c.find("</td>").expect("closed cell")]))
                        .collect::<Vec<String>>()
                })
                .filter(|cells| !cells.is_empty()) // the head row has <th> cells only
                .collect()
        })
        .collect()
}

/// Check one cell: `values` printed as `fmt`, joined by `sep`.
fn cell(got: &str, values: &[Value], sep: &str, fmt: Fmt, at: &str) {
    let tokens: Vec<&str> = if values.is_empty() {
        Vec::new()
    } else {
        got.split(sep).collect()
    };
    assert_eq!(
        tokens.len(),
        values.len(),
        "{at}: {got:?} against {values:?}"
    );
    for (t, v) in tokens.iter().zip(values) {
        if let Err(e) = shows(t.trim(), v, fmt) {
            panic!("{at}: {e}");
        }
    }
}

fn one(v: &Value) -> Vec<Value> {
    vec![v.clone()]
}

fn all(v: &Value) -> Vec<Value> {
    v.as_array().expect("array").clone()
}

/// A complex `re ±im i` cell.
fn complex(got: &str, v: &Value, at: &str) {
    let parts: Vec<&str> = got.split_whitespace().collect();
    assert_eq!(parts.len(), 2, "{at}: {got}");
    let im = parts[1].strip_suffix('i').expect("imaginary unit");
    shows(parts[0], &v["re"], Fmt::Fixed(5)).unwrap_or_else(|e| panic!("{at}: {e}"));
    shows(im, &v["im"], Fmt::Fixed(5)).unwrap_or_else(|e| panic!("{at}: {e}"));
}

fn run(preset: &str) -> (Study, Value, String) {
    let setup = Config::preset(preset).unwrap().check().unwrap();
    let kind = StudyKind::for_setup(&setup, Some(preset));
    let s = study::run(kind, &setup, &StudyOptions::quick(), &mut |_, _| {}).unwrap();
    let m = metrics_json(&s, &format!("preset {preset}"), 1.0, &[]).unwrap();
    let page = html(&s, "[config]", &["metrics.json".into()]).unwrap();
    (s, m, page)
}

/// Rows of identified models: case, model, SNR, four a (or f), two b, FPE, Cov[ŷ−y],
/// (Cov[ŷ−y₀]), fit.
fn ident_rows(rows: &[Vec<String>], json: &[Value], with_noise_free: bool, at: &str) {
    assert_eq!(rows.len(), json.len(), "{at}: rows");
    for (i, (r, j)) in rows.iter().zip(json).enumerate() {
        let at = format!("{at} row {i}");
        assert_eq!(r[1], j["model"].as_str().unwrap(), "{at}");
        match j["snr_db"].as_f64() {
            None => assert_eq!(r[2], "noise-free", "{at}"),
            Some(s) => assert_eq!(r[2], format!("{s} dB"), "{at}"),
        }
        let poles = if all(&j["a"]).is_empty() {
            &j["f"]
        } else {
            &j["a"]
        };
        for (k, c) in r[3..7].iter().enumerate() {
            let v = all(poles)
                .get(k)
                .map(|v| vec![v.clone()])
                .unwrap_or_default();
            cell(c, &v, ",", Fmt::Fixed(4), &at);
        }
        for (k, c) in r[7..9].iter().enumerate() {
            let v = all(&j["b"])
                .get(k)
                .map(|v| vec![v.clone()])
                .unwrap_or_default();
            cell(c, &v, ",", Fmt::Fixed(4), &at);
        }
        cell(&r[9], &one(&j["fpe"]), ",", Fmt::Sci(4), &at);
        cell(&r[10], &one(&j["error_covariance"]), ",", Fmt::Sci(4), &at);
        let mut next = 11;
        if with_noise_free {
            let e0 = one(&j["error_covariance_noise_free_estimate"]);
            cell(&r[11], &e0, ",", Fmt::Sci(4), &at);
            next = 12;
        }
        let fit = j["fit_simulation_percent"]
            .as_f64()
            .map(|_| j["fit_simulation_percent"].clone());
        cell(
            &r[next],
            &fit.into_iter().collect::<Vec<_>>(),
            ",",
            Fmt::Fixed(1),
            &at,
        );
        assert_eq!(r.len(), next + 1, "{at}: cells");
    }
}

/// Placement rows: best K = 1, the paper's root and tip stations (those of the §VI K = 2 run,
/// `stations_k2`), best K = 2, runners-up.
fn check_placement(rows: &[Vec<String>], p: &Value, stations_k2: &Value) {
    let mut expected = vec![
        (
            all(&p["best_k1"]["stations"]),
            Fmt::Fixed(4),
            &p["best_k1"]["objective"],
        ),
        (one(&stations_k2[0]), Fmt::Fixed(1), &p["objective_root"]),
        (one(&stations_k2[1]), Fmt::Fixed(1), &p["objective_tip"]),
        (
            all(&p["best_k2"]["stations"]),
            Fmt::Fixed(4),
            &p["best_k2"]["objective"],
        ),
    ];
    let runners = all(&p["runners_up_k2"]);
    for ru in runners.iter().take(3) {
        expected.push((all(&ru["stations"]), Fmt::Fixed(4), &ru["objective"]));
    }
    assert_eq!(rows.len(), expected.len(), "placement rows");
    for (i, (row, (stations, fmt, objective))) in rows.iter().zip(&expected).enumerate() {
        let at = format!("placement row {i}");
        cell(&row[1], stations, ", ", *fmt, &at);
        cell(&row[2], &one(objective), ",", Fmt::Sci(4), &at);
    }
}

#[test]
fn every_number_in_the_bittanti_lovera_report_tables_is_the_one_in_metrics_json() {
    let (_, m, page) = run("bittanti-lovera");
    let r = &m["results"];
    let t = tables(&page);
    assert_eq!(t.len(), 5, "transients, Table 1, placement, §VII, §VIII");

    // §VI.
    let runs = all(&r["transients"]["runs"]);
    assert_eq!(t[0].len(), runs.len());
    for (i, (row, run)) in t[0].iter().zip(&runs).enumerate() {
        let at = format!("§VI row {i}");
        assert_eq!(row[0], run["label"].as_str().unwrap(), "{at}");
        cell(&row[1], &all(&run["stations"]), ", ", Fmt::Fixed(2), &at);
        cell(
            &row[2],
            &one(&run["alpha_per_rev"]),
            ",",
            Fmt::Fixed(4),
            &at,
        );
        cell(&row[3], &all(&run["rms_error"]), " / ", Fmt::Sci(4), &at);
        cell(
            &row[4],
            &all(&run["rms_error_steady"]),
            " / ",
            Fmt::Sci(4),
            &at,
        );
        cell(
            &row[5],
            &one(&run["harmonics"][1]["error"]),
            ",",
            Fmt::Sci(4),
            &at,
        );
    }

    // Table 1.
    let t1 = &r["table1"];
    for (row, (value, error, paper)) in t[1].iter().zip([
        ("truth", None, 0),
        ("root", Some("root_error"), 1),
        ("tip", Some("tip_error"), 2),
    ]) {
        complex(&row[1], &t1[value], value);
        match error {
            Some(e) => cell(&row[2], &one(&t1[e]), ",", Fmt::Sci(4), e),
            None => assert_eq!(row[2], ""),
        }
        complex(&row[3], &t1["paper"][paper], "paper");
    }

    check_placement(&t[2], &r["placement"], &runs[3]["stations"]);

    // §VII and §VIII.
    let id_rows = all(&r["identification"]["rows"]);
    ident_rows(&t[3], &id_rows, true, "§VII");
    for (row, j) in t[3].iter().zip(&id_rows) {
        assert_eq!(row[0], j["case"].as_str().unwrap());
    }
    let rob = all(&r["robustness"]["rows"]);
    let arx: Vec<Value> = rob.iter().map(|x| x["arx"].clone()).collect();
    ident_rows(&t[4], &arx, false, "§VIII");
    for (row, j) in t[4].iter().zip(&rob) {
        assert_eq!(row[0], j["condition"].as_str().unwrap());
    }

    // The verdicts shown are metrics.json's.
    for section in [
        "transients",
        "table1",
        "placement",
        "identification",
        "robustness",
    ] {
        let words = r[section]["verdict"].as_str().unwrap();
        assert!(!words.is_empty());
        assert!(
            page.contains(&super::esc(words)),
            "{section} verdict not shown"
        );
    }
}

#[test]
fn every_number_in_the_prdl_report_tables_is_the_one_in_metrics_json_or_its_record() {
    let (s, m, page) = run("prdl");
    let r = &m["results"];
    let t = tables(&page);
    assert_eq!(t.len(), 3, "sensor sets, observer statistics, coefficients");

    let sets = all(&r["sensor_sets"]);
    assert_eq!(t[0].len(), sets.len());
    for (i, (row, set)) in t[0].iter().zip(&sets).enumerate() {
        let at = format!("sensor set {i}");
        assert_eq!(row[0], set["name"].as_str().unwrap());
        cell(&row[1], &all(&set["stations"]), ", ", Fmt::Fixed(3), &at);
        cell(
            &row[2],
            &one(&set["condition_number"]),
            ",",
            Fmt::Fixed(2),
            &at,
        );
        let dimensional = one(&set["condition_number_dimensional"]);
        cell(&row[3], &dimensional, ",", Fmt::Sci(4), &at);
        let rms = all(&set["observer_rms_error"]);
        cell(&row[4], &rms[..1], ",", Fmt::Sci(4), &at);
        cell(&row[5], &rms[1..2], ",", Fmt::Sci(4), &at);
    }

    // The whole-record statistics come from the written record (not metrics.json): RMS and
    // peak recomputed here from its columns.
    let Study::Prdl(p) = &s else { panic!("prdl") };
    let rec = &p.records[0].record;
    assert_eq!(t[1].len(), 2);
    for (j, row) in t[1].iter().enumerate() {
        assert_eq!(row[0], format!("q{}", j + 1));
        let mut expected = Vec::new();
        for stat in [0, 1] {
            for col in [TRUE[j], ESTIMATED[j]] {
                let x = rec.get(col).unwrap();
                expected.push(if stat == 0 {
                    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
                } else {
                    x.iter().map(|v| v.abs()).fold(0.0, f64::max)
                });
            }
        }
        for (c, v) in row[1..].iter().zip(&expected) {
            cell(c, &[Value::from(*v)], ",", Fmt::Sci(4), "statistics");
        }
    }

    let coefficients = all(&r["coefficients"]);
    assert_eq!(t[2].len(), coefficients.len());
    for (i, (row, c)) in t[2].iter().zip(&coefficients).enumerate() {
        let at = format!("coefficient {i}");
        assert_eq!(row[0], c["mode"].to_string());
        assert_eq!(row[1], c["coefficient"].as_str().unwrap());
        for (k, key) in ["expected", "from_true_states", "from_observer"]
            .iter()
            .enumerate()
        {
            cell(&row[2 + k], &one(&c[*key]), ",", Fmt::Fixed(4), &at);
        }
    }

    let verdicts = all(&r["verdicts"]);
    assert_eq!(verdicts.len(), 3);
    for v in &verdicts {
        assert!(page.contains(&super::esc(v.as_str().unwrap())), "{v}");
    }
}

#[test]
fn the_prdl_time_histories_show_the_last_three_revolutions() {
    let (s, _, page) = run("prdl");
    let Study::Prdl(p) = &s else { panic!("prdl") };
    let rec = &p.records[0];
    let window = super::prdl::last_revolutions(rec, p.rotor_speed);
    // 3 revolutions at Ω: 3·2π/Ω seconds at 1000 samples/s, ending with the record.
    let expected = (3.0 * std::f64::consts::TAU / p.rotor_speed * 1000.0).round() as usize;
    assert_eq!(window.len(), expected);
    assert_eq!(window.end, rec.record.rows());
    assert!(page.contains("Flap mode q1, last 3 revolutions"));
    assert!(page.contains("First bending q2, last 3 revolutions"));
}

#[test]
fn the_legend_room_keeps_every_point_below_the_legend_box() {
    let mut c = LineChart::new("t", "x", "y");
    c.size = (540, 360);
    for k in 0..4 {
        let pts = (0..50)
            .map(|i| (i as f64, (i as f64 * 0.3 + k as f64).sin()))
            .collect();
        c = c.with(Series::line(format!("series {k}"), pts));
    }
    leave_room_for_legend(&mut c);
    let (y0, y1) = c.y_range.unwrap();
    // The legend: 4 entries of 20 px and 14 px of padding from the top of a plot area 100 px
    // shorter than the chart.
    let legend_bottom = y1 - (4.0 * 20.0 + 14.0) / (360.0 - 100.0) * (y1 - y0);
    let top = c
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .fold(f64::MIN, f64::max);
    let bottom = c
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .fold(f64::MAX, f64::min);
    assert!(top < legend_bottom, "{top} vs {legend_bottom}");
    assert!(bottom > y0);
    assert!(c.to_svg().is_ok());
}

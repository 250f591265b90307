//! The prdl report: sensor sets, the kinematic observer, the UDU' periodic coefficients.

use rotorstate::study::{
    CoefficientsVerdict, ObserverVerdict, PrdlStudy, SensorsVerdict, SignalStats, StudyRecord,
    ESTIMATED, SENSOR_COMPARISON_SNR_DB, TRUE,
};

use super::{e, esc, f4, join, series_chart, table, verdict};
use crate::plot::PlotError;

/// The sensor verdict's words (`verdicts[0]` in metrics.json).
pub fn sensors_words(v: &SensorsVerdict) -> String {
    format!(
        "Thesis stations: condition number {:.1} (non-dimensional), {:.3e} (SI); the condition-number placement {} R reaches {:.1}.",
        v.thesis_condition,
        v.thesis_condition_dimensional,
        join(&v.recommended_stations, ", ", |x| format!("{x:.3}")),
        v.recommended_condition
    )
}

/// The observer verdict's words (`verdicts[1]` in metrics.json).
pub fn observer_words(v: &ObserverVerdict) -> String {
    format!(
        "Kinematic observer with the thesis gains behind the 25 Hz pre-filter, against the true modes seen through the same filter: noise-free, flap {:.2e} and bending {:.2e} (modal units); with {} dB accelerometer noise, flap {:.2e} and bending {:.2e} at the thesis stations, {:.2e} and {:.2e} at the recommended ones.",
        v.noise_free[0],
        v.noise_free[1],
        v.snr_db,
        v.thesis_noisy[0],
        v.thesis_noisy[1],
        v.recommended_noisy[0],
        v.recommended_noisy[1],
    )
}

/// The coefficient verdict's words (`verdicts[2]` in metrics.json).
pub fn coefficients_words(v: &CoefficientsVerdict) -> String {
    format!(
        "UDU' periodic regression: within {:.2}% of the strip-theory expectations from the true states, within {:.2}% from the observer's (coupled regression: each mode's equation has both modes' q and q̇, as the strip theory couples them; the pitch regressed on goes through the same 25 Hz pre-filter as the accelerations).",
        100.0 * v.worst_from_true_states,
        100.0 * v.worst_from_observer
    )
}

/// The sensor-set table's heads.
pub(super) const SENSOR_HEAD: [&str; 6] = [
    "set",
    "stations (x/R)",
    "cond (non-dimensional)",
    "cond (SI)",
    "observer RMS error q1 (noisy)",
    "observer RMS error q2 (noisy)",
];

/// Revolutions shown in the observer's time histories (the end of the record).
pub const SHOWN_REVOLUTIONS: f64 = 3.0;

/// The samples of the last [`SHOWN_REVOLUTIONS`] revolutions of a record at `rotor_speed`
/// rad/s (the whole record if it is shorter or has no uniform `time_s`).
pub fn last_revolutions(record: &StudyRecord, rotor_speed: f64) -> std::ops::Range<usize> {
    let n = record.record.rows();
    let Ok(dt) = record.record.sample_time() else {
        return 0..n;
    };
    let samples = (SHOWN_REVOLUTIONS * std::f64::consts::TAU / rotor_speed / dt).round();
    let samples = if samples.is_finite() && samples >= 2.0 {
        (samples as usize).min(n)
    } else {
        n
    };
    n - samples..n
}

/// The observer's whole-record statistics: per mode, RMS and peak of the true and the observed
/// coordinate (`{:.4e}`, modal units).
fn statistics(record: &StudyRecord, duration_s: f64) -> String {
    let rows: Vec<Vec<String>> = (0..2)
        .map(|j| {
            let stats = |c: &str| SignalStats::of(record.column(c).unwrap_or(&[]));
            let (t, o) = (stats(TRUE[j]), stats(ESTIMATED[j]));
            vec![
                format!("q{}", j + 1),
                e(t.rms),
                e(o.rms),
                e(t.peak),
                e(o.peak),
            ]
        })
        .collect();
    format!(
        "<p>Whole record ({duration_s} s, from <code>{}.parquet</code>):</p>",
        esc(&record.name)
    ) + &table(
        &[
            "mode",
            "RMS true",
            "RMS observer",
            "peak true",
            "peak observer",
        ],
        &rows,
    )
}

/// The observer section's figures: the last revolutions of each mode, beside the whole-record
/// statistics.
fn observer_figures(s: &PrdlStudy) -> Result<String, PlotError> {
    let Some(rec) = s.records.first() else {
        return Ok(String::new());
    };
    let window = last_revolutions(rec, s.rotor_speed);
    let shown = format!("last {SHOWN_REVOLUTIONS} revolutions");
    let mut b = String::from("<div class=\"figs\">");
    b += &series_chart(
        rec,
        window.clone(),
        &format!("Flap mode q1, {shown}"),
        "q1 (modal coordinate)",
        &[(TRUE[0], "true"), (ESTIMATED[0], "observer")],
    )?;
    b += &series_chart(
        rec,
        window,
        &format!("First bending q2, {shown}"),
        "q2 (tip deflection / R)",
        &[(TRUE[1], "true"), (ESTIMATED[1], "observer")],
    )?;
    b += "</div>";
    Ok(b + &statistics(rec, s.duration_s))
}

/// The whole prdl report body (without the footer).
pub(super) fn html(s: &PrdlStudy) -> Result<String, PlotError> {
    let mut b = String::from("<h1>rotorstate study — PRDL model rotor (thesis chapter 5)</h1>");
    b += &format!(
        "<p>3-bladed hingeless Froude-scaled rotor, Ω = {:.2} rad/s, frequency ratios {} /rev; hover with a multisine collective, {} s at {} Hz through the 25 Hz pre-filter.</p>",
        s.rotor_speed,
        join(&s.frequencies_per_rev, ", ", |f| format!("{f:.3}")),
        s.duration_s,
        s.sample_rate_hz
    );
    b += "<h2>Four accelerometers</h2>";
    let rows: Vec<Vec<String>> = s
        .sensor_sets
        .iter()
        .map(|x| {
            let rms = |i: usize| {
                x.observer_rms_error
                    .get(i)
                    .map(|v| e(*v))
                    .unwrap_or_default()
            };
            vec![
                x.name.clone(),
                join(&x.stations, ", ", |v| format!("{v:.3}")),
                format!("{:.2}", x.condition_number),
                e(x.condition_number_dimensional),
                rms(0),
                rms(1),
            ]
        })
        .collect();
    b += &table(&SENSOR_HEAD, &rows);
    b += &format!(
        "<p>Observer errors: the kinematic observer designed for each set, on the same run with accelerometer noise at {} dB, against the true modal coordinates seen through the same pre-filter (modal units).</p><p>{}</p><p>Placement objective: {}.</p>",
        SENSOR_COMPARISON_SNR_DB,
        esc(&s.printed_matrix_note),
        esc(&s.placement_objective)
    );
    let v = &s.verdict;
    b += &verdict(&sensors_words(&v.sensors), v.sensors.reproduced);
    b += "<h2>Kinematic observer, thesis gains</h2>";
    b += &format!(
        "<p>Gains per rev: {}.</p>",
        s.gains_per_rev
            .iter()
            .map(|(a, c)| format!("({a}, {c})"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    b += &observer_figures(s)?;
    b += &verdict(&observer_words(&v.observer), v.observer.reproduced);
    b += "<h2>UDU' periodic coefficients (constant terms, hover)</h2>";
    let rows: Vec<Vec<String>> = s
        .coefficients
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
        .collect();
    b += &table(
        &[
            "mode",
            "coefficient",
            "expected",
            "from true states",
            "from observer",
        ],
        &rows,
    );
    b += &format!("<p>{}</p>", esc(&s.expectation_note));
    b += &verdict(
        &coefficients_words(&v.coefficients),
        v.coefficients.reproduced,
    );
    Ok(b)
}

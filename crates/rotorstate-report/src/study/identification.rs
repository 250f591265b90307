//! §VII: identification from estimated flapping (Tables 2–3).

use rotorstate::study::{
    IdentRow, Identification, IdentificationVerdict, StudyRecord, ARX_SIMULATED, BJ_SIMULATED,
    IDENT_COLUMNS,
};

use super::{e, f4, join, series_chart, table, verdict};
use crate::plot::PlotError;

/// The verdict's words (also `identification.verdict` in metrics.json).
pub fn words(v: &IdentificationVerdict) -> String {
    let [ea, eb, ec] = v.arx_noise_free_covariance;
    let [fa, fb, fc] = v.arx_fpe;
    format!(
        "ARX(4,2) {} with noise: against the noise-free estimate y₀ its error covariance goes {:.2e} → {:.2e} → {:.2e} rad² (A → B → C), FPE {:.2e} → {:.2e} → {:.2e}. At 10 dB Box–Jenkins {} ({:.2e} rad² against y₀, FPE {:.2e}). Against the true flapping every row sits near the K = 2 filter's own error on noise-free data, Cov[y₀ − y] = {:.2e} rad² (the paper's magnitude-only design rule leaves a {:.0}% complex error at 1/rev), so that column does not rank the models: ARX at 10 dB is {:.2e} there because the noise biases its poles in the direction that happens to cancel part of the filter's phase error.",
        if v.arx_degrades { "degrades" } else { "does NOT degrade monotonically" },
        ea, eb, ec, fa, fb, fc,
        if v.bj_better { "does better" } else { "does NOT do better" },
        v.bj_noise_free_covariance,
        v.bj_fpe,
        v.estimator_error_covariance,
        100.0 * v.first_harmonic_filter_error,
        v.arx_c_error_covariance,
    )
}

/// Column heads of the identification tables.
pub(super) const HEAD: [&str; 13] = [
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

/// Table rows of identified models: coefficients `{:.4}` (a, or f for BJ), FPE and covariances
/// `{:.4e}`, simulation fit `{:.1}`.
pub(super) fn rows(rows: &[&IdentRow]) -> Vec<Vec<String>> {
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
            row.extend(coef(if r.a.is_empty() { &r.f } else { &r.a }, 4));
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

/// Samples of the identification records drawn: the first two seconds at 175 Hz.
const SHOWN_SAMPLES: usize = 350;

/// The section: the experiment, the table, the flapping and the models' output, the verdict.
pub(super) fn html(id: &Identification, records: &[StudyRecord]) -> Result<String, PlotError> {
    let mut b = String::from(
        "<h2>§VII Identification of flapping dynamics from estimated flapping (Tables 2–3)</h2>",
    );
    b += &format!(
        "<p>Hover; multiharmonic collective perturbation (components at {} Hz, {:.2}° each, Schroeder phases); accelerations recorded at 1000 Hz, {}-Hz anti-alias filter, resampled to {} Hz; flapping estimated by the K = 2 inverse filter at {} R (α = {:.4}/rev); ARX(4,2) by least squares, Box–Jenkins(2,2,4,4) by prediction error. ŷ: the model's output simulated from the pitch. Cov[ŷ−y]: against the true flapping y recorded through the same anti-alias filter and resampler (the paper's column). Cov[ŷ−y₀]: against y₀, the flapping the same filter estimates from the same run's noise-free accelerations — the error the noise makes the identification commit. The filter's own error on noise-free data, Cov[y₀−y] = {}, is under every row of the first column: its complex error at 1/rev is {:.0}% under the paper's magnitude-only design rule.</p>",
        join(&id.input_frequencies_hz, ", ", |f| format!("{f:.2}")),
        id.input_amplitude_rad.to_degrees(),
        id.anti_alias_hz,
        id.sample_rate_hz,
        join(&id.stations, ", ", |x| format!("{x:.2}")),
        id.alpha_per_rev,
        e(id.estimator_error_covariance),
        100.0 * id.first_harmonic_filter_error
    );
    b += &table(&HEAD, &rows(&id.rows.iter().collect::<Vec<_>>()));
    let [_, truth, estimated, noise_free] = IDENT_COLUMNS;
    let true_vs_estimated = [(truth, "true"), (estimated, "estimated (K = 2)")];
    let models = [
        (noise_free, "noise-free estimate y₀"),
        (ARX_SIMULATED, "ARX(4,2)"),
        (BJ_SIMULATED, "BJ(2,2,4,4)"),
    ];
    b += "<div class=\"figs\">";
    for (name, title, cols) in [
        (
            "identification_A",
            "Case A (noise-free): flapping",
            &true_vs_estimated[..],
        ),
        (
            "identification_C",
            "Case C (10 dB): flapping",
            &true_vs_estimated[..],
        ),
        (
            "identification_C",
            "Case C (10 dB): the models' simulated flapping",
            &models[..],
        ),
    ] {
        if let Some(rec) = records.iter().find(|x| x.name == name) {
            b += &series_chart(
                rec,
                0..SHOWN_SAMPLES,
                title,
                "flapping, mean removed (rad)",
                cols,
            )?;
        }
    }
    b += "</div>";
    b += &verdict(&words(&id.verdict), id.verdict.reproduced);
    Ok(b)
}

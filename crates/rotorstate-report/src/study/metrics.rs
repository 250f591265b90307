//! `metrics.json`: the library's numbers as they serialise, with each section's verdict in
//! words beside them (the words are the report's, so they are written here).

use rotorstate::study::Study;
use serde_json::{json, Value};

/// Why the metrics could not be assembled.
#[derive(Debug, thiserror::Error)]
#[error("metrics.json: {0}")]
pub struct MetricsError(#[from] serde_json::Error);

/// The contents of `metrics.json`: `{"study", "source", "wall_s", "settings_not_used",
/// "results"}` (`settings_not_used`: `notes`, [`rotorstate::study::unused_settings`]), `results` the
/// study as it serialises plus the verdicts' words — `verdict` in each bittanti-lovera section,
/// `verdicts` (sensors, observer, coefficients) for prdl. `wall_s` is the run's wall-clock
/// time, s.
///
/// # Errors
/// [`MetricsError`] if the study cannot be serialised.
pub fn metrics_json(
    study: &Study,
    source: &str,
    wall_s: f64,
    notes: &[String],
) -> Result<Value, MetricsError> {
    let results = match study {
        Study::BittantiLovera(s) => {
            let mut r = serde_json::to_value(s)?;
            r["transients"]["verdict"] = super::transients::words(&s.transients.verdict).into();
            r["table1"]["verdict"] = super::table1::words(&s.table1.verdict).into();
            r["placement"]["verdict"] = super::placement::words(&s.placement.verdict).into();
            r["identification"]["verdict"] =
                super::identification::words(&s.identification.verdict).into();
            r["robustness"]["verdict"] = super::robustness::words(&s.robustness).into();
            r
        }
        Study::Prdl(s) => {
            let mut r = serde_json::to_value(s)?;
            let v = &s.verdict;
            r["verdicts"] = json!([
                super::prdl::sensors_words(&v.sensors),
                super::prdl::observer_words(&v.observer),
                super::prdl::coefficients_words(&v.coefficients),
            ]);
            r
        }
    };
    Ok(json!({
        "study": study.kind().name(),
        "source": source,
        "wall_s": wall_s,
        "settings_not_used": notes,
        "results": results,
    }))
}

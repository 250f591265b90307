//! §VIII: robustness to a mis-designed filter (Table 4), and the Monte Carlo summary.

use rotorstate::study::{IdentRow, Robustness};

use super::identification::{rows as ident_rows, HEAD as IDENT_HEAD};
use super::{e, table, verdict};

/// The verdict's words, with the Monte Carlo's spread when it ran (also
/// `robustness.verdict` in metrics.json).
pub fn words(r: &Robustness) -> String {
    let v = &r.verdict;
    format!(
        "Mis-designed filters degrade the identified model (error covariance up to {:.2e} rad² against {:.2e} for the exact design), worst with {}{}.",
        v.worst_error_covariance,
        v.exact_error_covariance,
        v.worst_condition,
        r.monte_carlo
            .as_ref()
            .map(|m| format!(
                "; over {} random runs the error covariance spans {:.2e}–{:.2e} rad² (5–95%)",
                m.runs, m.error_covariance.p5, m.error_covariance.p95
            ))
            .unwrap_or_default()
    )
}

/// The Table 4 heads: the identification heads with `condition` first and without
/// `Cov[ŷ−y₀]` (the cases are noise-free: that column is the model's own misfit).
pub(super) fn head() -> Vec<&'static str> {
    let mut head = IDENT_HEAD.to_vec();
    head[0] = "condition";
    head.remove(NOISE_FREE_COLUMN);
    head
}

/// Index of `Cov[ŷ−y₀]` in the identification heads.
const NOISE_FREE_COLUMN: usize = 11;

/// The section: Table 4, the Monte Carlo percentiles when run, the verdict.
pub(super) fn html(rb: &Robustness) -> String {
    debug_assert!(IDENT_HEAD[NOISE_FREE_COLUMN].starts_with("Cov[ŷ−y₀]"));
    let mut b = String::from(
        "<h2>§VIII Robustness: filter designed with approximate shapes or wrong stations (Table 4)</h2>",
    );
    let rows: Vec<&IdentRow> = rb.rows.iter().map(|r| &r.arx).collect();
    let mut cells = ident_rows(&rows);
    for (row, r) in cells.iter_mut().zip(&rb.rows) {
        row[0] = r.condition.clone();
        row.remove(NOISE_FREE_COLUMN);
    }
    b += &table(&head(), &cells);
    if let Some(m) = &rb.monte_carlo {
        b += &format!("<p>Monte Carlo: {} runs (seed {}), SNR {} dB, station error σ = {} R, approximate shapes in {:.0}% of runs.</p>", m.runs, m.seed, m.snr_db, m.station_error_std, 100.0 * m.approximate_shape_fraction);
        let p = |name: &str, q: &rotorstate::study::Percentiles| {
            vec![name.to_string(), e(q.p5), e(q.p50), e(q.p95)]
        };
        b += &table(
            &["quantity", "5%", "50%", "95%"],
            &[
                p("Cov[ŷ−y] (rad²)", &m.error_covariance),
                p("FPE (rad²)", &m.fpe),
                p("flap RMS error (rad)", &m.flap_rms_error),
            ],
        );
    }
    b += &verdict(&words(rb), rb.verdict.reproduced);
    b
}

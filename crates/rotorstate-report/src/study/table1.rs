//! Table 1: first-harmonic flapping from one sensor.

use rotorstate::estimate::ComplexValue;
use rotorstate::study::{Table1, Table1Verdict};

use super::{e, table, verdict};

/// The verdict's words (also `table1.verdict` in metrics.json).
pub fn words(v: &Table1Verdict) -> String {
    format!(
        "{}: the 90% R sensor's first-harmonic flapping is {:.1}x further from the truth than the 10% R sensor's ({:.2e} vs {:.2e} rad) — bending spillover dominates at the tip, as in the paper.",
        if v.reproduced { "Reproduced" } else { "Not reproduced" },
        v.tip_to_root,
        v.tip_error,
        v.root_error
    )
}

/// A complex value as `{:.5} {:+.5}i`.
fn c(v: &ComplexValue) -> String {
    format!("{:.5} {:+.5}i", v.re, v.im)
}

/// The section: the table against the paper's, the verdict.
pub(super) fn html(t1: &Table1) -> String {
    let mut b = format!("<h2>Table 1 — first-harmonic flapping from one sensor (harmonic estimator, K = 1, N = 4, μ = {})</h2>", t1.advance_ratio);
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
    b += &verdict(&words(&t1.verdict), t1.verdict.reproduced);
    b
}

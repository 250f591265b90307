//! `rotorstate modal-test` (docs/model.md §7.3, §7.4): the impact test's hits, modes
//! (frequency Hz, damping ratio, shape, polynomial fit) as JSON and as tables.

use std::fmt::Write;

use rotorstate::modal_test::{blade_shape_toml, HitCheck, ModalTestResult};
use serde_json::{json, Value};

use super::finite;

/// A processed impact test with what it was processed from.
#[derive(Debug, Clone, Copy)]
pub struct ImpactTest<'a> {
    /// The result.
    pub result: &'a ModalTestResult,
    /// The input file, for the summary.
    pub file: &'a std::path::Path,
    /// Sample rate of the records, Hz.
    pub sample_rate: f64,
    /// Exponential window time constant used, s.
    pub exp_window: f64,
    /// Files written (shapes TOML, FRF UFF).
    pub written: &'a [String],
}

/// The hits not used, with why.
fn flagged(r: &ModalTestResult) -> Vec<(&HitCheck, String)> {
    r.hits
        .iter()
        .filter_map(|h| h.reason().map(|r| (h, r)))
        .collect()
}

/// The `--json` output.
pub fn json(t: &ImpactTest<'_>) -> Value {
    let r = t.result;
    json!({
        "sample_rate_hz": t.sample_rate,
        "hits": r.hits.len(),
        "hits_used": r.hits.iter().filter(|h| h.used()).count(),
        "flagged": flagged(r).iter().map(|(h, why)| json!({
            "hit": h.hit, "label": h.label, "station_xi": h.station, "reason": why,
            "double_hit_s": h.double_hit, "overload": h.overload,
        })).collect::<Vec<_>>(),
        "stations_xi": r.station_xi(),
        "hits_per_station": r.stations.iter().map(|s| s.hits_used).collect::<Vec<_>>(),
        "force_band_hz": r.force_band,
        "exp_window_s": t.exp_window,
        "modes": r.modes.iter().map(|m| json!({
            "frequency_hz": m.frequency,
            "damping_ratio": m.damping_ratio.map(finite),
            "shape": m.shape,
            "phase_deg": m.phase_deg,
            "fit_order": m.fit.order,
            "fit_first_power": m.fit.powers.first(),
            "fit_coefficients": m.fit.coefficients,
            "fit_table": m.fit.table.iter().map(|s| json!({
                "order": s.order,
                "residual_sum_squares": s.residual_sum_squares,
                "f_statistic": s.f_statistic.map(finite),
            })).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "files_written": t.written,
    })
}

/// The tables printed: hits, modes, shapes at the stations ξ, and the `[[blade.shape]]` TOML
/// when no file was written.
pub fn text(t: &ImpactTest<'_>) -> String {
    let (r, mut s) = (t.result, String::new());
    let xi = r.station_xi();
    let flagged = flagged(r);
    let _ = writeln!(
        s,
        "{} hits at {} stations from {} ({:.1} Hz sampling); {} used, {} flagged",
        r.hits.len(),
        xi.len(),
        t.file.display(),
        t.sample_rate,
        r.hits.iter().filter(|h| h.used()).count(),
        flagged.len()
    );
    for (h, why) in &flagged {
        let _ = writeln!(
            s,
            "  hit {} (ξ = {}, label {}): {why}",
            h.hit, h.station, h.label
        );
    }
    let _ = writeln!(
        s,
        "Exponential window τ = {} s; peaks searched up to {:.2} Hz (force spectrum −20 dB).",
        t.exp_window, r.force_band
    );
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "{:>5} {:>14} {:>10} {:>10}",
        "mode", "frequency Hz", "damping", "F order"
    );
    for (k, m) in r.modes.iter().enumerate() {
        let z = m
            .damping_ratio
            .map_or("—".to_string(), |z| format!("{z:.4}"));
        let _ = writeln!(
            s,
            "{:>5} {:>14.4} {:>10} {:>10}",
            k + 1,
            m.frequency,
            z,
            m.fit.order
        );
    }
    let _ = writeln!(s);
    let _ = write!(s, "{:>8}", "ξ");
    for k in 0..r.modes.len() {
        let _ = write!(s, " {:>10}", format!("η{}", k + 1));
    }
    let _ = writeln!(s);
    for (i, x) in xi.iter().enumerate() {
        let _ = write!(s, "{x:>8.4}");
        for m in &r.modes {
            let _ = write!(s, " {:>10.4}", m.shape[i]);
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s);
    if t.written.is_empty() {
        let _ = writeln!(s, "As modal-blade modes (paste into a configuration):");
        s.push_str(&blade_shape_toml(r));
    } else {
        let _ = writeln!(s, "Wrote {}", t.written.join(", "));
    }
    s
}

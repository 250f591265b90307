//! What `rotorstate resample` prints (docs/model.md §7.6).

use std::fmt::Write;
use std::path::Path;

use rotorstate::spectral::ResampleReport;

/// The summary of resampling `input` into `out`.
pub fn text(input: &str, r: &ResampleReport, out: &Path) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{input}: {} rows at {} Hz → {} rows at {} Hz",
        r.rows_in, r.source_rate_hz, r.rows_out, r.rate_hz
    );
    let _ = writeln!(
        s,
        "anti-alias: zero-phase Butterworth, order {} per pass, cut-off {} Hz (−6 dB); {:.1} dB down at the new Nyquist frequency {} Hz",
        r.order,
        r.cutoff_hz,
        r.nyquist_attenuation_db,
        0.5 * r.rate_hz
    );
    if !r.unfiltered.is_empty() {
        let _ = writeln!(s, "interpolated unfiltered: {}", r.unfiltered.join(", "));
    }
    if !r.held.is_empty() {
        let _ = writeln!(s, "held (flags): {}", r.held.join(", "));
    }
    let _ = writeln!(s, "wrote {}", out.display());
    s
}

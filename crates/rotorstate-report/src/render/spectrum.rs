//! `rotorstate spectrum` (docs/model.md §7.1): a Welch spectrum as CSV, JSON and a text
//! summary with its strongest peaks, and the library's errors worded with the column names.

use std::fmt::Write;
use std::path::Path;

use rotorstate::spectral::{peaks, Quantity, Scaling, SpectralError, SpectrumColumn, WelchSpec};
use serde_json::{json, Value};

/// A computed spectrum with what it was computed from.
#[derive(Debug, Clone, Copy)]
pub struct Spectrum<'a> {
    /// Which estimate.
    pub what: Quantity,
    /// The first (input) column's name.
    pub x: &'a str,
    /// The second (output) column's name, if any.
    pub y: Option<&'a str>,
    /// The input file, for the summary.
    pub file: &'a Path,
    /// The estimate's settings: sample rate `fs` (Hz), segment length `nperseg`, scaling.
    pub spec: &'a WelchSpec,
    /// Segments averaged.
    pub segments: usize,
    /// Frequencies, Hz.
    pub f: &'a [f64],
    /// The quantity's columns, a value per frequency.
    pub columns: &'a [SpectrumColumn],
}

/// Lower-case name of a quantity (`psd`, `csd`, `frf`, `coherence`).
fn name(q: Quantity) -> String {
    format!("{q:?}").to_lowercase()
}

/// The spectrum as CSV: `frequency_hz` and one column per quantity (shortest round-trip
/// decimals).
pub fn csv(s: &Spectrum<'_>) -> String {
    let mut text = String::from("frequency_hz");
    for c in s.columns {
        text.push(',');
        text.push_str(c.name);
    }
    text.push('\n');
    for (i, fi) in s.f.iter().enumerate() {
        let _ = write!(text, "{fi}");
        for c in s.columns {
            let _ = write!(text, ",{}", c.values[i]);
        }
        text.push('\n');
    }
    text
}

/// The `--json` output: `what`, `sample_rate_hz`, `nperseg`, `frequency_hz` and the columns.
pub fn json(s: &Spectrum<'_>) -> Value {
    let mut out = json!({
        "what": name(s.what),
        "sample_rate_hz": s.spec.fs,
        "nperseg": s.spec.nperseg,
        "frequency_hz": s.f,
    });
    for c in s.columns {
        out[c.name] = json!(c.values);
    }
    out
}

/// The text summary (bins, Δf = fs/nperseg Hz, segments) and, of a PSD, its 8 strongest peaks;
/// `out` is the CSV written, if any.
pub fn text(s: &Spectrum<'_>, out: Option<&Path>) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "{:?} of {}{} from {}: {} bins, Δf = {:.4} Hz, fs = {} Hz, {} segments of {} samples ({} window)",
        s.what,
        s.x,
        s.y.map(|y| format!(" and {y}")).unwrap_or_default(),
        s.file.display(),
        s.f.len(),
        s.spec.fs / s.spec.nperseg as f64,
        s.spec.fs,
        s.segments,
        s.spec.nperseg,
        s.spec.window.name()
    );
    if s.what == Quantity::Psd {
        let first = &s.columns[0].values;
        let unit = match s.spec.scaling {
            Scaling::Density => "unit²/Hz",
            Scaling::Spectrum => "unit²",
        };
        let _ = writeln!(t, "strongest peaks ({unit}):");
        for &i in peaks(first).iter().take(8) {
            let _ = writeln!(t, "  {:>10.4} Hz   {:.4e}", s.f[i], first[i]);
        }
    }
    if let Some(out) = out {
        let _ = writeln!(t, "Wrote {}", out.display());
    }
    t
}

/// The library's error about a channel (named by its role `x`, `y` or `u`) worded with the
/// column names `x`, `y` and the `file`, and its refusal of the segment sizes worded with the
/// options (`--nperseg` longer than the record, `--overlap` not below `--nperseg`, `--x` and
/// `--y` of different lengths); other errors are given back.
pub fn named_error(
    e: SpectralError,
    x: &str,
    y: &str,
    file: &str,
) -> Result<String, SpectralError> {
    let column = |role: &str| match role {
        "x" | "u" => x.to_string(),
        _ => y.to_string(),
    };
    Ok(match e {
        SpectralError::ZeroPower { channel, role } => format!(
            "{role} column {} has zero power in {file} (every segment is constant after detrending): H1, H2 and the coherence are undefined",
            column(channel)
        ),
        SpectralError::OutOfRange { channel, max } => format!(
            "the spectrum of column {} is outside the range of f64 in {file} (its largest |value| is {max:e}): express the data in another unit",
            column(channel)
        ),
        SpectralError::NotFinite { channel, index, value } => format!(
            "column {} of {file} row {} = {value} is not finite",
            column(channel),
            index + 1
        ),
        SpectralError::SegmentLongerThanData { len, nperseg, .. } => {
            format!("--nperseg = {nperseg} is longer than the record of {len} samples in {file}")
        }
        SpectralError::Field { field: "noverlap", value, expected } => {
            format!("--overlap = {value} {}", expected.replace("nperseg", "--nperseg"))
        }
        SpectralError::LengthMismatch { len_first, len_second, .. } => {
            format!("--x {x} has {len_first} samples but --y {y} has {len_second}")
        }
        SpectralError::TooFewSegments { segments, len, nperseg } => format!(
            "the coherence needs at least 2 segments, but the {len} samples of {file} hold {segments} of --nperseg = {nperseg}: give a smaller --nperseg (a single segment's coherence is 1 whatever the data)"
        ),
        e => return Err(e),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn size_errors_are_worded_with_the_options() {
        let spec = WelchSpec {
            noverlap: Some(300),
            ..WelchSpec::new(100.0, 256)
        };
        let e = spec.plan_for(1000).unwrap_err();
        let m = named_error(e, "u", "y", "io.csv").unwrap();
        assert_eq!(m, "--overlap = 300 must be smaller than --nperseg = 256");
        let e = WelchSpec::new(100.0, 256).plan_for(100).unwrap_err();
        let m = named_error(e, "u", "y", "io.csv").unwrap();
        assert_eq!(
            m,
            "--nperseg = 256 is longer than the record of 100 samples in io.csv"
        );
        let mut plan = WelchSpec::new(100.0, 4).plan().unwrap();
        let e = plan
            .quantity(Quantity::Csd, &[0.0; 8], Some(&[0.0; 6]))
            .unwrap_err();
        let m = named_error(e, "u", "y", "io.csv").unwrap();
        assert_eq!(m, "--x u has 8 samples but --y y has 6");
        let other = SpectralError::Field {
            field: "fs",
            value: "0 Hz".into(),
            expected: "must be finite and positive".into(),
        };
        assert_eq!(named_error(other.clone(), "u", "y", "f"), Err(other));
    }
}

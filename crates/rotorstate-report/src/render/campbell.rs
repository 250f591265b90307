//! `rotorstate campbell`: a [`CampbellSweep`] (docs/model.md §1.3) as JSON and as a table of
//! frequencies with the resonance crossings.

use std::fmt::{self, Write};

use rotorstate::blade::{CampbellSpec, CampbellSweep};
use serde_json::{json, Value};

use super::format::{hz, rpm};

/// The sweep as JSON: the speeds (Hz), each mode's frequencies (Hz) and the crossings
/// `ω_j(Ω) = nΩ` (speed in Hz and rpm).
pub fn json(sweep: &CampbellSweep) -> Value {
    let data = &sweep.data;
    json!({
        "speeds_hz": data.speeds.iter().map(|&s| hz(s)).collect::<Vec<_>>(),
        "modes": data.frequencies.iter().enumerate().map(|(j, f)| json!({
            "index": j + 1,
            "frequency_hz": f.iter().map(|&w| hz(w)).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "crossings": sweep.crossings.iter().map(|c| json!({
            "mode": c.mode + 1, "per_rev": c.per_rev, "speed_hz": hz(c.speed), "speed_rpm": rpm(c.speed),
        })).collect::<Vec<_>>(),
    })
}

/// The sweep as text: about a dozen rows of the frequencies (Hz) against the speed (Hz), the
/// last speed always, then the crossings of the `1..per_rev` lines.
pub fn text(spec: &CampbellSpec, sweep: &CampbellSweep) -> String {
    let mut s = String::new();
    // Writing into a String cannot fail.
    let _ = write_text(&mut s, spec, sweep);
    s
}

fn write_text(o: &mut String, spec: &CampbellSpec, sweep: &CampbellSweep) -> fmt::Result {
    let data = &sweep.data;
    let last = data.speeds.len().saturating_sub(1);
    let step = (data.speeds.len() / 12).max(1);
    write!(o, "{:>12}", "Ω (Hz)")?;
    for j in 1..=data.mode_count() {
        write!(o, " {:>12}", format!("mode {j} (Hz)"))?;
    }
    writeln!(o)?;
    let rows = (0..last).step_by(step).chain(std::iter::once(last));
    for k in rows.filter(|&k| k < data.speeds.len()) {
        write!(o, "{:>12.3}", hz(data.speeds[k]))?;
        for f in &data.frequencies {
            write!(o, " {:>12.3}", hz(f[k]))?;
        }
        writeln!(o)?;
    }
    writeln!(o)?;
    if sweep.crossings.is_empty() {
        return writeln!(
            o,
            "No mode crosses a 1..{}/rev line below {:.3} Hz.",
            spec.per_rev,
            hz(spec.top)
        );
    }
    writeln!(o, "Resonance crossings (mode frequency = n Ω):")?;
    for c in &sweep.crossings {
        writeln!(
            o,
            "  mode {} crosses {}/rev at Ω = {:.3} Hz ({:.0} rpm)",
            c.mode + 1,
            c.per_rev,
            hz(c.speed),
            rpm(c.speed)
        )?;
    }
    Ok(())
}

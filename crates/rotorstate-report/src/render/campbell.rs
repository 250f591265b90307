//! `rotorstate campbell`: a [`CampbellSweep`] (docs/model.md §1.3) as JSON and as a table of
//! frequencies with the resonance crossings and a warning for each crossing within the margin
//! of the operating speed.

use std::fmt::{self, Write};

use rotorstate::blade::{CampbellSpec, CampbellSweep, NearCrossing};
use serde_json::{json, Value};

use super::format::{hz, rpm};
use crate::campbell::Operating;

/// The warning for a crossing near the operating speed: `mode 3 crosses 7/rev at 1108 rpm,
/// 7.7 % below the operating speed 1200 rpm (inside the ±10 % margin)`.
pub fn warning(near: &NearCrossing, margin: f64) -> String {
    let c = near.crossing;
    format!(
        "mode {} crosses {}/rev at {:.0} rpm, {:.1} % {} the operating speed {:.0} rpm (inside the ±{} % margin)",
        c.mode + 1,
        c.per_rev,
        rpm(c.speed),
        100.0 * near.offset.abs(),
        if near.offset < 0.0 { "below" } else { "above" },
        rpm(near.operating_speed),
        percent(margin)
    )
}

pub use crate::campbell::percent;

/// The warnings of every crossing within `operating.margin` of the operating speed.
pub fn warnings(sweep: &CampbellSweep, operating: Operating) -> Vec<String> {
    (sweep
        .near_operating(operating.speed, operating.margin)
        .iter())
    .map(|n| warning(n, operating.margin))
    .collect()
}

/// The sweep as JSON: the speeds (Hz and rpm), each mode's frequencies (Hz), the crossings
/// `ω_j(Ω) = nΩ` (speed in Hz and rpm, frequency in Hz, offset from the operating speed in %),
/// the operating speed (rpm), the margin (%) and the `warnings` (one per crossing inside it).
pub fn json(sweep: &CampbellSweep, operating: Operating) -> Value {
    let data = &sweep.data;
    let near = sweep.near_operating(operating.speed, operating.margin);
    let offset = |s: f64| 100.0 * (s - operating.speed) / operating.speed;
    json!({
        "operating_speed_rpm": rpm(operating.speed),
        "operating_speed_hz": hz(operating.speed),
        "margin_percent": 100.0 * operating.margin,
        "speeds_hz": data.speeds.iter().map(|&s| hz(s)).collect::<Vec<_>>(),
        "speeds_rpm": data.speeds.iter().map(|&s| rpm(s)).collect::<Vec<_>>(),
        "modes": data.frequencies.iter().enumerate().map(|(j, f)| json!({
            "index": j + 1,
            "frequency_hz": f.iter().map(|&w| hz(w)).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "crossings": sweep.crossings.iter().map(|c| json!({
            "mode": c.mode + 1, "per_rev": c.per_rev, "speed_hz": hz(c.speed), "speed_rpm": rpm(c.speed),
            "frequency_hz": hz(c.frequency()), "offset_percent": offset(c.speed),
            "near_operating": near.iter().any(|n| n.crossing == *c),
        })).collect::<Vec<_>>(),
        "warnings": near.iter().map(|n| warning(n, operating.margin)).collect::<Vec<_>>(),
    })
}

/// The sweep as text: about a dozen rows of the frequencies (Hz) against the speed (Hz and
/// rpm), the last speed always, then the crossings of the `1..per_rev` lines and a `warning:`
/// line for each crossing within the margin of the operating speed.
pub fn text(spec: &CampbellSpec, sweep: &CampbellSweep, operating: Operating) -> String {
    let mut s = String::new();
    // Writing into a String cannot fail.
    let _ = write_text(&mut s, spec, sweep);
    for w in warnings(sweep, operating) {
        let _ = writeln!(s, "warning: {w}");
    }
    s
}

fn write_text(o: &mut String, spec: &CampbellSpec, sweep: &CampbellSweep) -> fmt::Result {
    let data = &sweep.data;
    let last = data.speeds.len().saturating_sub(1);
    let step = (data.speeds.len() / 12).max(1);
    write!(o, "{:>12} {:>12}", "Ω (Hz)", "Ω (rpm)")?;
    for j in 1..=data.mode_count() {
        write!(o, " {:>12}", format!("mode {j} (Hz)"))?;
    }
    writeln!(o)?;
    let rows = (0..last).step_by(step).chain(std::iter::once(last));
    for k in rows.filter(|&k| k < data.speeds.len()) {
        write!(
            o,
            "{:>12.3} {:>12.1}",
            hz(data.speeds[k]),
            rpm(data.speeds[k])
        )?;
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

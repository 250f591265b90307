//! `rotorstate simulate` (docs/model.md §5): the run's summary as text.

use std::fmt::Write;

use rotorstate::sim::RunSummary;

/// The text summary of a run of `source` (blades, modes, sensors, step; mode frequencies per
/// rev; inflow, thrust coefficient and controls in degrees; peaks; noise; speed against real
/// time from `wall` s), then the files written (`out` and its sidecar); `notes` (how the
/// configuration's bare-number frequencies were read, [`rotorstate::scenario::Config::unit_notes`])
/// as `note:` lines after the first.
pub fn text(
    s: &RunSummary,
    source: &str,
    wall: f64,
    written: &[String],
    notes: &[String],
) -> String {
    let mut t = String::new();
    let _ = writeln!(t, "simulated {source}");
    for n in notes {
        let _ = writeln!(t, "  note: {n}");
    }
    let _ = writeln!(
        t,
        "  {} blades x {} modes, {} sensors per blade; {:.3} s at {} Hz ({} rows), record {} Hz, {} x {:?} step{} of {:.3} ms",
        s.blades,
        s.modes,
        s.sensors,
        s.duration_s,
        s.rate_hz,
        s.samples,
        s.record_rate_hz,
        s.substeps,
        s.integrator,
        if s.substeps == 1 { "" } else { "s" },
        s.step_s * 1e3
    );
    let freqs: Vec<String> = s
        .frequencies_per_rev
        .iter()
        .map(|f| format!("{f:.3}"))
        .collect();
    let _ = writeln!(t, "  mode frequencies {} /rev", freqs.join(", "));
    let [c0, c1c, c1s] = s.controls_rad.map(f64::to_degrees);
    let _ = writeln!(
        t,
        "  inflow ratio {:.5}, C_T {:.6}, controls θ0 {c0:.3}°, θ1c {c1c:.3}°, θ1s {c1s:.3}°",
        s.inflow_ratio, s.thrust_coefficient
    );
    for (j, p) in s.peak_q.iter().enumerate() {
        let _ = writeln!(t, "  peak |q{}| {:.6}", j + 1, p);
    }
    if let Some((lo, hi)) = s.achieved_snr_range_db() {
        let seed = s.seed;
        let _ = writeln!(
            t,
            "  noise: SNR achieved {lo:.2} to {hi:.2} dB (seed {seed})"
        );
    }
    if s.saturated_samples > 0 {
        let _ = writeln!(t, "  ADC saturated {} samples", s.saturated_samples);
    }
    if s.mass_coupling > 0.05 {
        let _ = writeln!(
            t,
            "  note: the mode shapes are not mass-orthogonal (coupling {:.3}); the model neglects that coupling",
            s.mass_coupling
        );
    }
    let speed = s.duration_s / wall.max(1e-9);
    let _ = writeln!(t, "  {speed:.0}x real time ({wall:.2} s wall)");
    for w in written {
        let _ = writeln!(t, "wrote {w}");
    }
    t
}

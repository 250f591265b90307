//! `rotorstate estimate`: what an [`EstimateRun`] did (docs/model.md §3, §3.4) as the design
//! recorded in the output's metadata, as JSON and as the error table.

use std::collections::BTreeMap;
use std::fmt::{self, Write};
use std::path::Path;

use rotorstate::estimate::{AlphaSpec, ErrorMetric, EstimateRun, EstimatorSpec, Method};
use rotorstate::record::{META_CONFIG, META_VERSION};
use serde_json::{json, Value};

/// The metadata an estimate output carries besides the input's (docs/model.md §3.4): this
/// version (`rotorstate.version`), the nominal configuration's TOML text (`rotorstate.config`),
/// the design ([`EstimateSummary::design_json`], `rotorstate.estimate`) and the input file
/// (`rotorstate.estimate.input`).
pub fn output_metadata(design: String, config: String, input: String) -> BTreeMap<String, String> {
    BTreeMap::from([
        (
            META_VERSION.to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
        (META_CONFIG.to_string(), config),
        ("rotorstate.estimate".to_string(), design),
        ("rotorstate.estimate.input".to_string(), input),
    ])
}

/// What one `rotorstate estimate` run was asked; its methods show an [`EstimateRun`] of it.
#[derive(Debug, Clone, Copy)]
pub struct EstimateSummary<'a> {
    /// The estimator run.
    pub spec: &'a EstimatorSpec,
    /// Rotor radius `R`, m (stations are shown as `x/R`).
    pub radius_m: f64,
    /// Nominal rotor speed `Ω`, rad/s (α is shown per rev, `α/Ω`).
    pub rotor_speed_rad_s: f64,
    /// Sample rate of the input, Hz.
    pub sample_rate_hz: f64,
    /// The error the inverse filter's bound applies to (recorded for every method).
    pub metric: ErrorMetric,
    /// The output file.
    pub out: &'a Path,
}

impl EstimateSummary<'_> {
    fn fractions(&self, run: &EstimateRun) -> Vec<f64> {
        run.stations.iter().map(|x| x / self.radius_m).collect()
    }

    fn alpha_per_rev(&self, run: &EstimateRun) -> Option<f64> {
        run.alpha.map(|x| x / self.rotor_speed_rad_s)
    }

    /// The design as JSON (the output's `rotorstate.estimate` metadata): method, modes, sensors
    /// (from 1), stations `x/R`, harmonics, α in rad/s and per rev, the error bound (inverse
    /// filter by the design rule), the metric and the sample rate in Hz (docs/model.md §3.2).
    pub fn design_json(&self, run: &EstimateRun) -> Value {
        let error_bound = match &self.spec.method {
            Method::Inverse {
                alpha: AlphaSpec::ErrorBound { bound, .. },
            } => Some(*bound),
            _ => None,
        };
        json!({
            "method": self.spec.method.name(),
            "modes": self.spec.modes,
            "sensors": run.sensors,
            "stations_radius_fraction": self.fractions(run),
            "harmonics": self.spec.harmonics,
            "alpha_rad_s": run.alpha,
            "alpha_per_rev": self.alpha_per_rev(run),
            "error_bound": error_bound,
            "metric": self.metric.name(),
            "sample_rate_hz": self.sample_rate_hz,
        })
    }

    /// One warning per blade whose stream flagged samples or reset (docs/model.md §3.4).
    pub fn warnings(&self, run: &EstimateRun) -> Vec<String> {
        let flagged = run.diagnostics.iter().enumerate();
        flagged
            .filter(|(_, d)| d.flagged_samples > 0 || d.resets > 0)
            .map(|(blade, d)| {
                format!(
                    "blade {}: {} samples flagged, {} estimator resets (bad-sample policy); \
                     see the b{}_valid column",
                    blade + 1,
                    d.flagged_samples,
                    d.resets,
                    blade + 1
                )
            })
            .collect()
    }

    /// The `--json` report: method, modes, stations `x/R`, α per rev, the errors against the
    /// true states (`ModeError`, dimensionless) and the output file.
    pub fn json(&self, run: &EstimateRun) -> Value {
        json!({
            "method": self.spec.method.name(),
            "modes": self.spec.modes,
            "stations_radius_fraction": self.fractions(run),
            "alpha_per_rev": self.alpha_per_rev(run),
            "errors": run.errors,
            "out": self.out,
        })
    }

    /// The report as text: what was estimated and, when the input holds the truth, the RMS and
    /// per-harmonic errors over whole revolutions of the second half.
    pub fn text(&self, run: &EstimateRun) -> String {
        let mut s = String::new();
        // Writing into a String cannot fail.
        let _ = self.write_text(&mut s, run);
        s
    }

    fn write_text(&self, o: &mut String, run: &EstimateRun) -> fmt::Result {
        let st: Vec<String> = self
            .fractions(run)
            .iter()
            .map(|f| format!("{f:.3}"))
            .collect();
        writeln!(
            o,
            "{} estimator, K = {}, sensors at [{}] R, {} blades, {} samples at {} Hz",
            self.spec.method.name(),
            self.spec.modes,
            st.join(", "),
            run.diagnostics.len(),
            run.record.rows(),
            self.sample_rate_hz
        )?;
        if run.errors.is_empty() {
            writeln!(
                o,
                "(the input holds no true states, so no errors are reported)"
            )?;
        } else {
            let shown = run.errors[0].harmonic_errors.len().min(4);
            writeln!(
                o,
                "Errors against the true states over whole revolutions of the second half:"
            )?;
            write!(
                o,
                "{:>5} {:>5} {:>13} {:>13}",
                "blade", "mode", "RMS error", "RMS truth"
            )?;
            for n in 1..=shown {
                write!(o, " {:>11}", format!("|e| {n}/rev"))?;
            }
            writeln!(o)?;
            for e in &run.errors {
                write!(
                    o,
                    "{:>5} {:>5} {:>13.4e} {:>13.4e}",
                    e.blade, e.mode, e.rms_error, e.rms_truth
                )?;
                for h in e.harmonic_errors.iter().take(shown) {
                    write!(o, " {:>11.3e}", h.abs)?;
                }
                writeln!(o)?;
            }
        }
        writeln!(o, "wrote {}", self.out.display())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_output_metadata_names_version_configuration_design_and_input() {
        let m = output_metadata("{}".into(), "[rotor]".into(), "sim.csv".into());
        let keys: Vec<&str> = m.keys().map(String::as_str).collect();
        let expected = [
            "rotorstate.config",
            "rotorstate.estimate",
            "rotorstate.estimate.input",
            "rotorstate.version",
        ];
        assert_eq!(keys, expected);
        assert_eq!(m["rotorstate.config"], "[rotor]");
        assert_eq!(m["rotorstate.estimate"], "{}");
        assert_eq!(m["rotorstate.estimate.input"], "sim.csv");
        assert_eq!(m["rotorstate.version"], env!("CARGO_PKG_VERSION"));
    }
}

//! A filter designed and inspected with `design-filter`, read back from its JSON so that it is
//! the one `estimate` runs (docs/model.md §3.2): the modes, stations, rotor speed, `α` and
//! harmonics of the [`super::InverseFilterReport`] it printed.

use serde::Deserialize;

use super::inverse::AlphaSpec;

/// The part of a `design-filter --json` output that fixes the filter.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct FilterDesign {
    /// Modes `K`.
    pub modes: usize,
    /// Stations, radius fractions `x/R` (K of them).
    pub stations: Vec<f64>,
    /// Rotor speed the filter was designed at, rad/s.
    pub rotor_speed: f64,
    /// `α/Ω`, per rev.
    pub alpha_per_rev: f64,
    /// The errors at harmonics `1..H` (their count is `H`).
    errors: Vec<serde_json::Value>,
}

/// Tolerance of a station (in x/R) or a speed (relative) "being" the designed one: the JSON
/// prints every digit, so anything coarser than rounding is another design.
const SAME: f64 = 1e-9;

impl FilterDesign {
    /// Parse the JSON text of `design-filter --json`.
    ///
    /// # Errors
    /// A message naming what is missing or malformed.
    pub fn from_json(text: &str) -> Result<FilterDesign, String> {
        let d: FilterDesign = serde_json::from_str(text)
            .map_err(|e| format!("not a design-filter --json output: {e}"))?;
        if d.modes == 0 || d.stations.len() != d.modes {
            return Err(format!(
                "modes = {} with {} stations: expected one station per mode",
                d.modes,
                d.stations.len()
            ));
        }
        if !(d.alpha_per_rev.is_finite() && d.alpha_per_rev > 0.0) {
            return Err(format!("alpha_per_rev = {} must be > 0", d.alpha_per_rev));
        }
        Ok(d)
    }

    /// Harmonics `H` the design was checked at.
    pub fn harmonics(&self) -> usize {
        self.errors.len()
    }

    /// The design's `α` on a rotor turning at `rotor_speed` rad/s, which must be the speed it
    /// was designed at.
    ///
    /// # Errors
    /// A message naming both speeds.
    pub fn alpha(&self, rotor_speed: f64) -> Result<AlphaSpec, String> {
        if (rotor_speed - self.rotor_speed).abs() > SAME * self.rotor_speed {
            return Err(format!(
                "designed at Ω = {} rad/s, but the rotor turns at {rotor_speed} rad/s: design the filter for this rotor",
                self.rotor_speed
            ));
        }
        Ok(AlphaSpec::Given(self.alpha_per_rev * rotor_speed))
    }

    /// The sensors (numbered from 1) of a file whose sensors stand at `sensors` (radii, m, on a
    /// rotor of radius `radius` m) at the design's stations, in the design's order.
    ///
    /// # Errors
    /// A message naming a design station no sensor stands at, and the sensors there are.
    pub fn sensors_in(&self, sensors: &[f64], radius: f64) -> Result<Vec<usize>, String> {
        self.stations
            .iter()
            .map(|x| {
                sensors
                    .iter()
                    .position(|s| (s / radius - x).abs() <= SAME)
                    .map(|i| i + 1)
                    .ok_or_else(|| {
                        let have: Vec<String> =
                            sensors.iter().map(|s| format!("{}", s / radius)).collect();
                        format!(
                            "no sensor stands at the design's station {x} R; the sensors are at [{}] R",
                            have.join(", ")
                        )
                    })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DESIGN: &str = r#"{"modes": 2, "stations": [0.25, 0.9], "rotor_speed": 125.66370614359172,
        "alpha": 12.0, "alpha_per_rev": 0.0954929658551372, "errors": [{}, {}, {}, {}],
        "sample_rate": 1000.0}"#;

    #[test]
    fn a_design_names_its_alpha_harmonics_and_sensors_or_says_why_not() {
        let d = FilterDesign::from_json(DESIGN).unwrap();
        assert_eq!(d.harmonics(), 4);
        let omega = 125.66370614359172;
        assert_eq!(
            d.alpha(omega).unwrap(),
            AlphaSpec::Given(0.0954929658551372 * omega)
        );
        assert!(d
            .alpha(120.0)
            .unwrap_err()
            .starts_with("designed at Ω = 125.66"));
        // Sensors at 0.1, 0.25, 0.5, 0.9 R of a 2 m rotor: the design's are the 2nd and 4th.
        assert_eq!(d.sensors_in(&[0.2, 0.5, 1.0, 1.8], 2.0).unwrap(), [2, 4]);
        let e = d.sensors_in(&[0.2, 1.0], 2.0).unwrap_err();
        assert_eq!(
            e,
            "no sensor stands at the design's station 0.25 R; the sensors are at [0.1, 0.5] R"
        );
        assert!(FilterDesign::from_json("{}")
            .unwrap_err()
            .starts_with("not a design-filter"));
        let one = DESIGN.replace("[0.25, 0.9]", "[0.25]");
        assert!(FilterDesign::from_json(&one)
            .unwrap_err()
            .contains("one station per mode"));
    }
}

//! The `[sensors]` configuration section: accelerometer stations on the blade.

use serde::Deserialize;

use crate::config::units::Length;
use crate::config::{field, ConfigError};

/// One station as written: a radius fraction `x/R` (a bare number) or a radius with a unit
/// (`"0.36 m"`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum StationConfig {
    /// Radius fraction `x/R`.
    Fraction(f64),
    /// A radius with a unit, from the rotation axis.
    Radius(String),
}

/// The `[sensors]` section.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SensorConfig {
    /// Accelerometer stations: radius fractions `x/R`, or radii with a unit (`"0.36 m"`).
    pub stations: Option<Vec<StationConfig>>,
    /// Alternatively, span fractions `ξ = (x − e)/(R − e)` from the blade root.
    pub span_fractions: Option<Vec<f64>>,
}

impl StationConfig {
    /// Parse a command-line station: `0.9` (radius fraction) or `"0.36 m"`.
    pub fn parse(text: &str) -> StationConfig {
        match text.trim().parse::<f64>() {
            Ok(v) => StationConfig::Fraction(v),
            Err(_) => StationConfig::Radius(text.trim().to_string()),
        }
    }
}

/// Check stations against the blade (`radius` `R`, root `e`, m) and return radii `x` in m.
/// Every station must lie on the blade, outboard of the root: `e < x ≤ R`.
pub fn check_stations(
    stations: &[StationConfig],
    name: &str,
    radius: f64,
    root: f64,
) -> Result<Vec<f64>, ConfigError> {
    stations
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let f = format!("{name}[{}]", i + 1);
            let (x, written) = match s {
                StationConfig::Fraction(v) => (v * radius, format!("{v}")),
                StationConfig::Radius(t) => {
                    let l = Length::parse(t).map_err(|e| field(&f, format!("\"{t}\""), format!("is not a station: {e}")))?;
                    (l.value(), format!("\"{t}\""))
                }
            };
            if !(x > root && x <= radius * (1.0 + 1e-12)) {
                return Err(field(
                    &f,
                    written,
                    format!(
                        "is off the blade: a station must lie between the root at {:.4} R ({:.4} m) and the tip at 1.0 R ({:.4} m)",
                        root / radius,
                        root,
                        radius
                    ),
                ));
            }
            Ok(x.min(radius))
        })
        .collect()
}

/// The stations a command names in `given` (radius fractions `x/R` or radii with a unit, read
/// by [`StationConfig::parse`] and checked by [`check_stations`] against `radius` `R` and root
/// `e`, m), or the configuration's `configured` radii (m) when it names none; radii in m
/// (docs/model.md §2).
///
/// # Errors
/// As [`check_stations`], with `field` (the option, `--sensors`) naming the station; and
/// [`ConfigError::Parse`] when neither `given` nor `configured` holds a station.
pub fn stations_or_configured(
    given: &[String],
    field: &str,
    configured: &[f64],
    radius: f64,
    root: f64,
) -> Result<Vec<f64>, ConfigError> {
    if !given.is_empty() {
        let parsed: Vec<StationConfig> = given.iter().map(|s| StationConfig::parse(s)).collect();
        return check_stations(&parsed, field, radius, root);
    }
    if configured.is_empty() {
        return Err(ConfigError::Parse(format!(
            "no sensor stations: give {field} or [sensors] stations in the configuration"
        )));
    }
    Ok(configured.to_vec())
}

impl SensorConfig {
    /// Checked stations (radii in m), or an empty list when none are configured.
    pub fn check(&self, radius: f64, root: f64) -> Result<Vec<f64>, ConfigError> {
        match (&self.stations, &self.span_fractions) {
            (Some(_), Some(_)) => Err(field(
                "sensors.span_fractions",
                "(given)",
                "cannot be given together with sensors.stations",
            )),
            (Some(s), None) => check_stations(s, "sensors.stations", radius, root),
            (None, Some(xi)) => xi
                .iter()
                .enumerate()
                .map(|(i, &x)| {
                    if x > 0.0 && x <= 1.0 {
                        Ok(root + x * (radius - root))
                    } else {
                        Err(field(
                            &format!("sensors.span_fractions[{}]", i + 1),
                            x,
                            "is off the blade: a span fraction must be in (0, 1]",
                        ))
                    }
                })
                .collect(),
            (None, None) => Ok(Vec::new()),
        }
    }
}

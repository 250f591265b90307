//! The rotor azimuth and speed that the periodic models (PARX, the periodic coefficients) need,
//! taken from a [`Record`]: an azimuth column (rad, wrapped or not) or a 1/rev pulse column
//! ([`crate::spectral::azimuth_from_pulses`], azimuth 0 at each pulse). docs/model.md §6.3–6.4.

use std::f64::consts::TAU;

use super::IdentError;
use crate::record::{Column, Record};
use crate::spectral::azimuth_from_pulses;

/// Where a periodic model's azimuth comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum AzimuthSource {
    /// A column of azimuth of the reference blade, rad, wrapped to [0, 2π) or unwrapped.
    Column(String),
    /// A 1/rev pulse column: azimuth 0 at each pulse, linear between pulses, extrapolated at
    /// the ends at the neighbouring revolution's speed.
    Pulses {
        /// The pulse column.
        column: String,
        /// Detection threshold in the column's unit (default: halfway between its extremes).
        threshold: Option<f64>,
    },
}

impl Default for AzimuthSource {
    /// The project's azimuth column `azimuth_rad` (docs/model.md §11).
    fn default() -> Self {
        AzimuthSource::Column(Column::Azimuth.name())
    }
}

impl AzimuthSource {
    /// The 1/rev pulse column `pulses` when one is named (threshold halfway between its
    /// extremes), else the azimuth column `column` (docs/model.md §7.2).
    pub fn column_or_pulses(column: &str, pulses: Option<&str>) -> AzimuthSource {
        match pulses {
            Some(c) => AzimuthSource::Pulses {
                column: c.to_string(),
                threshold: None,
            },
            None => AzimuthSource::Column(column.to_string()),
        }
    }
}

/// The azimuth of every sample with the rotor speed derived from it.
#[derive(Debug, Clone, PartialEq)]
pub struct RotorAzimuth {
    /// Azimuth of the reference blade, rad, as the column holds it (wrapped or not) or as
    /// derived from the pulses (unwrapped).
    pub psi: Vec<f64>,
    /// The same azimuth unwrapped (increasing by 2π a revolution), rad.
    pub unwrapped: Vec<f64>,
    /// Rotor speed `dψ/dt` of every sample, rad/s (central differences of the unwrapped
    /// azimuth, one-sided at the ends).
    pub omega: Vec<f64>,
    /// Mean rotor speed over the record, rad/s.
    pub mean_speed: f64,
    /// Revolutions the record spans.
    pub revolutions: f64,
}

impl RotorAzimuth {
    /// The azimuth of `source` in `record`, sampled every `ts` s.
    ///
    /// # Errors
    /// [`IdentError::Record`] for a missing column, [`IdentError::NotFinite`] for a NaN
    /// azimuth, [`IdentError::Spectral`] for pulses that cannot be found.
    pub fn from_record(
        record: &Record,
        source: &AzimuthSource,
        ts: f64,
    ) -> Result<RotorAzimuth, IdentError> {
        let (psi, unwrapped) = match source {
            AzimuthSource::Column(name) => {
                let psi = column(record, name)?.to_vec();
                if let Some(index) = psi.iter().position(|v| !v.is_finite()) {
                    return Err(IdentError::NotFinite {
                        channel: name.clone(),
                        index,
                        value: psi[index],
                    });
                }
                let u = unwrap(&psi);
                (psi, u)
            }
            AzimuthSource::Pulses {
                column: c,
                threshold,
            } => {
                let psi = azimuth_from_pulses(column(record, c)?, 1.0 / ts, *threshold)?;
                (psi.clone(), psi)
            }
        };
        let n = unwrapped.len();
        let omega: Vec<f64> = (0..n)
            .map(|i| {
                let (i0, i1) = (i.saturating_sub(1), (i + 1).min(n.saturating_sub(1)));
                if i1 == i0 {
                    return 0.0;
                }
                (unwrapped[i1] - unwrapped[i0]) / ((i1 - i0) as f64 * ts)
            })
            .collect();
        let span = if n > 1 {
            unwrapped[n - 1] - unwrapped[0]
        } else {
            0.0
        };
        let duration = n.saturating_sub(1) as f64 * ts;
        Ok(RotorAzimuth {
            psi,
            unwrapped,
            omega,
            mean_speed: if duration > 0.0 { span / duration } else { 0.0 },
            revolutions: span.abs() / TAU,
        })
    }
}

/// A record's column, or an error naming it and the columns present.
pub(crate) fn column<'a>(record: &'a Record, name: &str) -> Result<&'a [f64], IdentError> {
    record
        .column(name)
        .map_err(|e| IdentError::Record(e.to_string()))
}

use crate::spectral::unwrap_azimuth as unwrap;

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn pulses_when_named_else_the_column() {
        let pulses = AzimuthSource::column_or_pulses("psi", Some("tacho"));
        let expected = AzimuthSource::Pulses {
            column: "tacho".into(),
            threshold: None,
        };
        assert_eq!(pulses, expected);
        let column = AzimuthSource::column_or_pulses("psi", None);
        assert_eq!(column, AzimuthSource::Column("psi".into()));
    }
    use crate::record::Series;
    use approx::assert_relative_eq;

    #[test]
    fn speed_and_revolutions_of_a_wrapped_azimuth_are_the_generating_ones() {
        // 2 Hz rotor at 100 Hz for 3 s: 6 revolutions, Ω = 4π rad/s.
        let ts = 0.01;
        let psi: Vec<f64> = (0..301)
            .map(|k| (4.0 * PI * k as f64 * ts).rem_euclid(TAU))
            .collect();
        let r = Record::new(vec![Series::new("azimuth_rad", psi)]).unwrap();
        let a = RotorAzimuth::from_record(&r, &AzimuthSource::default(), ts).unwrap();
        assert_relative_eq!(a.mean_speed, 4.0 * PI, epsilon = 1e-9);
        assert_relative_eq!(a.revolutions, 6.0, epsilon = 1e-9);
        for w in &a.omega {
            assert_relative_eq!(*w, 4.0 * PI, epsilon = 1e-9);
        }
    }
}

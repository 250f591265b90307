//! Spillover amplitudes read off a simulated record, and the single-sensor bias gain along the
//! span (docs/model.md §4): the two inputs of `rotorstate spillover` that come from data rather
//! than from the sensor model.

use std::ops::Range;

use num_complex::Complex64;

use super::{spillover_report, SpilloverArrangement, SpilloverError};
use crate::blade::BladeModes;
use crate::estimate::fit_harmonics;
use crate::numerics::{check_harmonics, check_revolutions};
use crate::record::{blade_azimuth, Column, Derivative, Record};
use crate::sensor::SensorArray;

/// Spillover amplitudes `q̄_{S,n}` of one blade, fitted from its true modal coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredAmplitudes {
    /// `amplitudes[s][n − 1]`: harmonic `n` of spillover mode `K + 1 + s` (dimensionless
    /// modal coordinate), as [`spillover_report`] takes them.
    pub amplitudes: Vec<Vec<Complex64>>,
    /// Rows fitted: the whole revolutions of the record's second half, or the whole record.
    pub window: Range<usize>,
    /// Revolutions the azimuth spans.
    pub revolutions: f64,
    /// Set when the record spans one to two revolutions and is fitted whole, start-up transient
    /// included (the amplitudes are rough).
    pub whole_record: bool,
}

/// Harmonics `1..=h` of the spillover modes `K+1..N` of blade `blade` (1-based, of `blades`) in
/// a record holding `azimuth_rad` and the true `b{k}_q{j}`: a least-squares fit
/// `q(ψ_k) = Re Σ q̄_n e^{jnψ_k}` at the blade's own azimuth `ψ_k = ψ + 2π(k−1)/b`
/// (docs/model.md §4), over the whole revolutions of the second half of the record (after the
/// start-up transient). A record of one to two revolutions is fitted whole
/// ([`MeasuredAmplitudes::whole_record`]); a shorter one is refused.
///
/// # Errors
/// [`SpilloverError::Count`] for `blade` or `h` out of range, [`SpilloverError::Record`] for a
/// missing column, [`SpilloverError::Short`] for a record under one revolution.
pub fn amplitudes_from_record(
    record: &Record,
    blade: usize,
    blades: usize,
    k: usize,
    n_modes: usize,
    h: usize,
) -> Result<MeasuredAmplitudes, SpilloverError> {
    crate::numerics::check_count("blade", blade, 1, blades)?;
    check_harmonics("harmonics", h)?;
    let azimuth = record.quantity(Column::Azimuth)?;
    let (window, revolutions, whole_record) =
        match check_revolutions(azimuth, "spillover amplitudes") {
            Ok(revolutions) => (
                crate::spectral::steady_revolutions(azimuth),
                revolutions,
                false,
            ),
            Err(short) if short.revolutions >= 1.0 => (0..azimuth.len(), short.revolutions, true),
            Err(short) => return Err(short.into()),
        };
    let psi: Vec<f64> = azimuth[window.clone()]
        .iter()
        .map(|&p| blade_azimuth(p, blade, blades))
        .collect();
    let amplitudes = (k + 1..=n_modes)
        .map(|mode| {
            let q = record.quantity(Column::Modal {
                blade,
                mode,
                derivative: Derivative::Position,
            })?;
            Ok(fit_harmonics(&q[window.clone()], &psi, h)[1..=h].to_vec())
        })
        .collect::<Result<_, SpilloverError>>()?;
    Ok(MeasuredAmplitudes {
        amplitudes,
        window,
        revolutions,
        whole_record,
    })
}

/// Worst-case bias gain of one accelerometer estimating the flap mode (K = 1, inverse
/// arrangement) at `points` stations evenly spread over the span from the root `e/R` to the
/// tip: per harmonic `n = 1..=h`, the `(x/R, gain)` pairs where the gain is finite and positive
/// (a station where `D_K` is singular is left out).
///
/// # Errors
/// [`SpilloverError::Count`] for `h` out of range.
pub fn gain_along_span(
    modes: &BladeModes,
    h: usize,
    points: usize,
) -> Result<Vec<Vec<(f64, f64)>>, SpilloverError> {
    check_harmonics("harmonics", h)?;
    let root = modes.root / modes.radius;
    let mut per_harmonic = vec![Vec::with_capacity(points); h];
    for i in 0..points {
        let x = root + (1.0 - root) * (i as f64 + 0.5) / points as f64;
        let Ok(one) = SensorArray::new(modes, &[x * modes.radius]) else {
            continue;
        };
        let Ok(report) = spillover_report(&one, 1, SpilloverArrangement::Inverse, h, None) else {
            continue;
        };
        for (line, harmonic) in per_harmonic.iter_mut().zip(&report.harmonics) {
            let gain = harmonic.gain.first().copied().unwrap_or(f64::NAN);
            if gain.is_finite() && gain > 0.0 {
                line.push((x, gain));
            }
        }
    }
    Ok(per_harmonic)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::Series;
    use crate::testing::zip_eq;
    use num_complex::Complex64;
    use std::f64::consts::TAU;

    /// A record of `revolutions` turns where blade `blade`'s mode `mode` is the known periodic
    /// signal `Re(a1 e^{jψ_k} + a3 e^{3jψ_k})` of its own azimuth, other modes zero.
    fn record(
        revolutions: f64,
        blade: usize,
        blades: usize,
        a1: Complex64,
        a3: Complex64,
    ) -> Record {
        let n = (revolutions * 200.0) as usize + 1;
        let psi: Vec<f64> = (0..n).map(|i| TAU * i as f64 / 200.0).collect();
        let mut series = vec![Series::new("azimuth_rad", psi.clone())];
        for mode in 1..=3 {
            let q = psi
                .iter()
                .map(|&p| {
                    let pk = p + TAU * (blade - 1) as f64 / blades as f64;
                    let v = a1 * Complex64::from_polar(1.0, pk)
                        + a3 * Complex64::from_polar(1.0, 3.0 * pk);
                    if mode == 3 {
                        v.re
                    } else {
                        0.0
                    }
                })
                .collect();
            series.push(Series::new(format!("b{blade}_q{mode}"), q));
        }
        Record::new(series).unwrap()
    }

    #[test]
    fn amplitudes_of_a_known_periodic_signal_at_the_blades_own_azimuth() {
        let (a1, a3) = (Complex64::new(0.3, -0.2), Complex64::new(-0.05, 0.01));
        let r = record(6.0, 2, 5, a1, a3);
        let m = amplitudes_from_record(&r, 2, 5, 1, 3, 4).unwrap();
        assert!(!m.whole_record);
        assert_eq!(m.amplitudes.len(), 2, "spillover modes 2 and 3");
        assert_eq!(m.amplitudes[1].len(), 4);
        // Exact up to the least-squares solve's rounding on 600 samples.
        let expected = [a1, Complex64::new(0.0, 0.0), a3, Complex64::new(0.0, 0.0)];
        for (got, want) in zip_eq(&m.amplitudes[1], &expected) {
            assert!((got - want).norm() < 1e-12, "{got} vs {want}");
        }
        assert!(m.amplitudes[0].iter().all(|c| c.norm() < 1e-14));
    }

    #[test]
    fn a_short_record_is_fitted_whole_with_the_flag_and_a_very_short_one_refused() {
        let r = record(
            1.5,
            1,
            3,
            Complex64::new(0.1, 0.0),
            Complex64::new(0.0, 0.0),
        );
        let m = amplitudes_from_record(&r, 1, 3, 1, 3, 2).unwrap();
        assert!(m.whole_record && (m.revolutions - 1.5).abs() < 1e-9);
        let r = record(
            0.5,
            1,
            3,
            Complex64::new(0.1, 0.0),
            Complex64::new(0.0, 0.0),
        );
        assert!(matches!(
            amplitudes_from_record(&r, 1, 3, 1, 3, 2),
            Err(SpilloverError::Short(_))
        ));
        assert!(matches!(
            amplitudes_from_record(&r, 4, 3, 1, 3, 2),
            Err(SpilloverError::Count(_))
        ));
    }
}

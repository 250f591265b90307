//! The spectral quantities `rotorstate spectrum` writes, as named columns over the plan's
//! frequencies (docs/model.md §7), and the strongest peaks of a spectrum.

use super::{SpectralError, WelchPlan};

/// Which Welch estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// Power spectral density of `x`: column `psd` (unit²/Hz, or unit² with
    /// [`super::Scaling::Spectrum`]).
    Psd,
    /// Cross spectral density `conj(X)·Y`: columns `csd_re`, `csd_im`.
    Csd,
    /// Frequency response from `x` (input) to `y` (output): `h1_magnitude`, `h1_phase_deg`,
    /// `h2_magnitude`, `h2_phase_deg` (degrees) and `coherence`.
    Frf,
    /// Magnitude-squared coherence of `x` and `y`: column `coherence`.
    Coherence,
}

/// One named column of a spectrum, a value per frequency of the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct SpectrumColumn {
    /// Column name (`psd`, `csd_re`, `h1_magnitude`, …).
    pub name: &'static str,
    /// Values at [`WelchPlan::frequencies`].
    pub values: Vec<f64>,
}

fn column(name: &'static str, values: Vec<f64>) -> SpectrumColumn {
    SpectrumColumn { name, values }
}

impl WelchPlan {
    /// The columns of `quantity` for channels `x` and `y` (`y` is not read for
    /// [`Quantity::Psd`]; the other quantities read it, an empty one when `None`).
    ///
    /// # Errors
    /// As [`WelchPlan::psd`], [`WelchPlan::csd`], [`WelchPlan::coherence`] and
    /// [`WelchPlan::cross_spectra`].
    pub fn quantity(
        &mut self,
        quantity: Quantity,
        x: &[f64],
        y: Option<&[f64]>,
    ) -> Result<Vec<SpectrumColumn>, SpectralError> {
        let y = y.unwrap_or_default();
        Ok(match quantity {
            Quantity::Psd => vec![column("psd", self.psd(x)?)],
            Quantity::Csd => {
                let g = self.csd(x, y)?;
                vec![
                    column("csd_re", g.iter().map(|c| c.re).collect()),
                    column("csd_im", g.iter().map(|c| c.im).collect()),
                ]
            }
            Quantity::Coherence => vec![column("coherence", self.coherence(x, y)?)],
            Quantity::Frf => {
                let s = self.cross_spectra(x, y)?;
                let (h1, h2) = (s.h1(), s.h2());
                let magnitude = |h: &[num_complex::Complex64]| h.iter().map(|h| h.norm()).collect();
                let phase =
                    |h: &[num_complex::Complex64]| h.iter().map(|h| h.arg().to_degrees()).collect();
                vec![
                    column("h1_magnitude", magnitude(&h1)),
                    column("h1_phase_deg", phase(&h1)),
                    column("h2_magnitude", magnitude(&h2)),
                    column("h2_phase_deg", phase(&h2)),
                    column("coherence", s.coherence()),
                ]
            }
        })
    }
}

/// Indices of the local maxima of `values` (`v[i] > v[i−1]` and `v[i] ≥ v[i+1]`, the end
/// points excluded), largest value first.
pub fn peaks(values: &[f64]) -> Vec<usize> {
    let mut out: Vec<usize> = (1..values.len().saturating_sub(1))
        .filter(|&i| values[i] > values[i - 1] && values[i] >= values[i + 1])
        .collect();
    out.sort_by(|&a, &b| values[b].total_cmp(&values[a]));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectral::WelchSpec;
    use approx::assert_relative_eq;

    /// A plateau counts once, at its first sample; the ends never count.
    #[test]
    fn peaks_are_local_maxima_largest_first() {
        assert_eq!(
            peaks(&[0.0, 3.0, 1.0, 5.0, 5.0, 2.0, 4.0, 1.0]),
            vec![3, 6, 1]
        );
        assert!(peaks(&[1.0, 2.0]).is_empty());
    }

    /// `y = 2x` through a pure gain: H1 = H2 = 2 at phase 0 and coherence 1 wherever `x` has
    /// power (the definition of the FRF estimates, docs/model.md §7).
    #[test]
    fn frf_of_a_pure_gain_is_the_gain() {
        let x: Vec<f64> = (0..4096)
            .map(|i| ((i * 7919) % 101) as f64 / 101.0 - 0.5)
            .collect();
        let y: Vec<f64> = x.iter().map(|v| 2.0 * v).collect();
        let mut plan = WelchSpec::new(100.0, 256).plan().unwrap();
        let cols = plan.quantity(Quantity::Frf, &x, Some(&y)).unwrap();
        let names: Vec<&str> = cols.iter().map(|c| c.name).collect();
        assert_eq!(
            names,
            [
                "h1_magnitude",
                "h1_phase_deg",
                "h2_magnitude",
                "h2_phase_deg",
                "coherence"
            ]
        );
        for k in 1..cols[0].values.len() {
            assert_relative_eq!(cols[0].values[k], 2.0, max_relative = 1e-9);
            assert_relative_eq!(cols[2].values[k], 2.0, max_relative = 1e-9);
            assert!(cols[1].values[k].abs() < 1e-6);
            assert_relative_eq!(cols[4].values[k], 1.0, max_relative = 1e-9);
        }
        let csd = plan.quantity(Quantity::Csd, &x, Some(&y)).unwrap();
        let psd = plan.quantity(Quantity::Psd, &x, None).unwrap();
        for k in 0..psd[0].values.len() {
            assert_relative_eq!(
                csd[0].values[k],
                2.0 * psd[0].values[k],
                max_relative = 1e-9
            );
        }
    }
}

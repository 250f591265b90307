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

/// Half-width, in bins, of the band around a line that counts as the line's power: the Hann
/// window's main lobe is ±2 bins.
const LINE_HALF_WIDTH: usize = 2;

/// The lines an input's energy sits on — the excited frequencies of a multisine
/// (docs/model.md §7.1): the local maxima of the input auto-spectrum `guu` at least 20 dB
/// (a factor 100) above its median over the bins above DC, returned as their bin frequencies
/// (Hz, from `frequencies`, so to within half a bin `Δf/2`), increasing — provided those lines
/// with `±2` bins around each hold at least 90 % of the power above DC. A broadband input (noise,
/// PRBS, a chirp) leaves most of its power outside any lines, and gives none.
///
/// # Panics
/// If `frequencies` and `guu` differ in length.
#[track_caller]
pub fn excited_lines(frequencies: &[f64], guu: &[f64]) -> Vec<f64> {
    assert_eq!(frequencies.len(), guu.len(), "a frequency per bin");
    if guu.len() < 4 {
        return Vec::new();
    }
    let mut sorted: Vec<f64> = guu[1..].to_vec();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let mut lines: Vec<usize> = peaks(guu)
        .into_iter()
        .filter(|&i| guu[i] >= 100.0 * median && guu[i] > 0.0)
        .collect();
    lines.sort_unstable();
    let mut in_lines = vec![false; guu.len()];
    for &i in &lines {
        let lo = i.saturating_sub(LINE_HALF_WIDTH).max(1);
        let hi = (i + LINE_HALF_WIDTH).min(guu.len() - 1);
        in_lines[lo..=hi].iter_mut().for_each(|b| *b = true);
    }
    let total: f64 = guu[1..].iter().sum();
    let held: f64 = (1..guu.len())
        .filter(|&i| in_lines[i])
        .map(|i| guu[i])
        .sum();
    if lines.is_empty() || !(held >= 0.9 * total) {
        return Vec::new();
    }
    lines.into_iter().map(|i| frequencies[i]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectral::WelchSpec;
    use approx::assert_relative_eq;

    /// A multisine on 3, 7.5 and 12.25 Hz (bins of Δf = 0.25 Hz, each cosine of its own
    /// amplitude) over white noise 40 dB below it: the excited lines are those three
    /// frequencies; the noise alone, and a chirp, have none.
    #[test]
    fn the_lines_of_a_multisine_are_its_frequencies_and_broadband_input_has_none() {
        let fs = 64.0;
        let n = 16384;
        let mut rng = 0x2545_f491_4f6c_dd1du64;
        let mut noise = || {
            // xorshift64*: uniform in (−0.5, 0.5), deterministic.
            rng ^= rng >> 12;
            rng ^= rng << 25;
            rng ^= rng >> 27;
            (rng.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let tones = [(3.0, 1.0), (7.5, 0.6), (12.25, 0.8)];
        let u: Vec<f64> = (0..n)
            .map(|k| {
                let t = k as f64 / fs;
                let s: f64 = (tones.iter().enumerate())
                    .map(|(m, (f, a))| a * (2.0 * std::f64::consts::PI * f * t + m as f64).cos())
                    .sum();
                s + 0.01 * noise()
            })
            .collect();
        let mut plan = WelchSpec::new(fs, 256).plan().unwrap();
        let f = plan.frequencies();
        let lines = excited_lines(&f, &plan.psd(&u).unwrap());
        assert_eq!(lines, vec![3.0, 7.5, 12.25]);
        let white: Vec<f64> = (0..n).map(|_| noise()).collect();
        assert!(excited_lines(&f, &plan.psd(&white).unwrap()).is_empty());
        let chirp: Vec<f64> = (0..n)
            .map(|k| {
                let t = k as f64 / fs;
                (2.0 * std::f64::consts::PI * (0.5 + 0.05 * t) * t).sin()
            })
            .collect();
        assert!(excited_lines(&f, &plan.psd(&chirp).unwrap()).is_empty());
    }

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

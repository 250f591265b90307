//! Window functions (docs/model.md §7).

use std::f64::consts::PI;

/// A data window of length `n`, sampled at `k = 0..n`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Window {
    /// Periodic Hann, `w_k = ½ − ½ cos(2πk/n)`, as `scipy.signal.get_window('hann', n)`
    /// (`[1]` for `n = 1`).
    Hann,
    /// Rectangular, `w_k = 1` (`'boxcar'`).
    Boxcar,
    /// Force window for impact tests: `1` for the first `width` samples (the hammer pulse),
    /// `0` afterwards, removing noise on the force channel after the hit.
    Force {
        /// Samples kept at unit weight.
        width: usize,
    },
    /// Exponential window for impact responses, `w_k = exp(−k/τ)`, as
    /// `scipy.signal.windows.exponential(n, center=0, tau=τ, sym=False)`. It adds a known
    /// damping `1/(τ T)` (1/s, T the sample time) to every mode, to be subtracted afterwards.
    Exponential {
        /// Decay constant `τ` in samples (> 0).
        tau: f64,
    },
}

impl Window {
    /// The window's `n` coefficients.
    pub fn coefficients(&self, n: usize) -> Vec<f64> {
        match *self {
            Window::Hann => {
                if n <= 1 {
                    vec![1.0; n]
                } else {
                    (0..n)
                        .map(|k| 0.5 - 0.5 * (2.0 * PI * k as f64 / n as f64).cos())
                        .collect()
                }
            }
            Window::Boxcar => vec![1.0; n],
            Window::Force { width } => (0..n).map(|k| if k < width { 1.0 } else { 0.0 }).collect(),
            Window::Exponential { tau } => (0..n).map(|k| (-(k as f64) / tau).exp()).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Window;

    #[test]
    fn force_and_exponential_windows() {
        assert_eq!(
            Window::Force { width: 3 }.coefficients(6),
            [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]
        );
        let w = Window::Exponential { tau: 2.0 }.coefficients(3);
        assert!((w[0] - 1.0).abs() < 1e-15 && (w[2] - (-1.0f64).exp()).abs() < 1e-15);
        assert_eq!(Window::Hann.coefficients(1), [1.0]);
        let h = Window::Hann.coefficients(4);
        assert!((h[0]).abs() < 1e-15 && (h[2] - 1.0).abs() < 1e-15);
    }
}

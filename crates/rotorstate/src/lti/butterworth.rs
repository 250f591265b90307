//! Digital Butterworth low-pass filters as cascaded second-order sections: the anti-alias filter
//! of the measurement chain (docs/model.md §2.1) and of resampling (docs/model.md §7.4), run
//! forward, or forward and backward for zero phase.
//!
//! Design: the analog Butterworth prototype of order `n` (poles `e^{iπ(2k+n−1)/(2n)}`), scaled to
//! the pre-warped cut-off `W = tan(π f_c/f_s)` and mapped by the bilinear transform, so the
//! digital magnitude is exactly `|H(e^{iωT})|² = 1/(1 + (tan(ωT/2)/W)^{2n})`: −3 dB at `f_c`,
//! unit gain at DC. Sections are run in transposed direct form II.

/// One second-order section `H(z) = (b0 + b1 z⁻¹ + b2 z⁻²)/(1 + a1 z⁻¹ + a2 z⁻²)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Biquad {
    /// Numerator `[b0, b1, b2]`.
    pub b: [f64; 3],
    /// Denominator `[a1, a2]` (`a0 = 1`).
    pub a: [f64; 2],
}

/// A Butterworth low-pass filter: its sections and the rate it runs at.
#[derive(Debug, Clone, PartialEq)]
pub struct Butterworth {
    sections: Vec<Biquad>,
    order: usize,
    cutoff: f64,
    sample_rate: f64,
}

impl Butterworth {
    /// Low-pass of `order` (≥ 1) with −3 dB cut-off `cutoff` Hz at `sample_rate` Hz
    /// (`0 < cutoff < sample_rate/2`, checked by the caller).
    ///
    /// # Panics
    /// If the order is 0 or the cut-off is not below Nyquist.
    #[track_caller]
    pub fn lowpass(order: usize, cutoff: f64, sample_rate: f64) -> Self {
        assert!(order >= 1 && cutoff > 0.0 && cutoff < 0.5 * sample_rate);
        let w = (std::f64::consts::PI * cutoff / sample_rate).tan();
        let w2 = w * w;
        let mut sections = Vec::with_capacity(order.div_ceil(2));
        for k in 1..=order / 2 {
            // Pair of poles with damping ζ = sin(π(2k − 1)/(2n)): s² + 2ζ s + 1 (normalised).
            let zeta = (std::f64::consts::PI * (2 * k - 1) as f64 / (2 * order) as f64).sin();
            let a0 = 1.0 + 2.0 * zeta * w + w2;
            sections.push(Biquad {
                b: [w2 / a0, 2.0 * w2 / a0, w2 / a0],
                a: [(2.0 * w2 - 2.0) / a0, (1.0 - 2.0 * zeta * w + w2) / a0],
            });
        }
        if order % 2 == 1 {
            let a0 = 1.0 + w;
            sections.push(Biquad {
                b: [w / a0, w / a0, 0.0],
                a: [(w - 1.0) / a0, 0.0],
            });
        }
        Butterworth {
            sections,
            order,
            cutoff,
            sample_rate,
        }
    }

    /// The sections.
    pub fn sections(&self) -> &[Biquad] {
        &self.sections
    }
    /// Order `n`.
    pub fn order(&self) -> usize {
        self.order
    }
    /// Cut-off, Hz.
    pub fn cutoff(&self) -> f64 {
        self.cutoff
    }

    /// Magnitude of the frequency response at `f` Hz, evaluated from the sections.
    pub fn magnitude(&self, f: f64) -> f64 {
        let wt = std::f64::consts::TAU * f / self.sample_rate;
        let z1 = num_complex::Complex64::from_polar(1.0, -wt);
        let z2 = z1 * z1;
        self.sections
            .iter()
            .map(|s| {
                ((s.b[0] + s.b[1] * z1 + s.b[2] * z2) / (1.0 + s.a[0] * z1 + s.a[1] * z2)).norm()
            })
            .product()
    }

    /// The analytic magnitude `1/sqrt(1 + (tan(πf/f_s)/tan(πf_c/f_s))^{2n})` of the design.
    pub fn analytic_magnitude(&self, f: f64) -> f64 {
        let pi = std::f64::consts::PI;
        let x = (pi * f / self.sample_rate).tan() / (pi * self.cutoff / self.sample_rate).tan();
        1.0 / (1.0 + x.powi(2 * self.order as i32)).sqrt()
    }
}

/// The state of one filtered channel.
#[derive(Debug, Clone, PartialEq)]
pub struct FilterState {
    z: Vec<[f64; 2]>,
}

impl FilterState {
    /// A state at rest.
    pub fn new(filter: &Butterworth) -> Self {
        FilterState {
            z: vec![[0.0; 2]; filter.sections.len()],
        }
    }

    /// Set the state to the steady state for a constant input `x` (no start-up transient).
    pub fn settle(&mut self, filter: &Butterworth, x: f64) {
        let mut v = x;
        for (s, z) in filter.sections.iter().zip(&mut self.z) {
            let gain = (s.b[0] + s.b[1] + s.b[2]) / (1.0 + s.a[0] + s.a[1]);
            let y = gain * v;
            z[1] = s.b[2] * v - s.a[1] * y;
            z[0] = s.b[1] * v - s.a[0] * y + z[1];
            v = y;
        }
    }

    /// Filter one sample.
    #[inline]
    pub fn process(&mut self, filter: &Butterworth, x: f64) -> f64 {
        let mut v = x;
        for (s, z) in filter.sections.iter().zip(&mut self.z) {
            let y = s.b[0] * v + z[0];
            z[0] = s.b[1] * v - s.a[0] * y + z[1];
            z[1] = s.b[2] * v - s.a[1] * y;
            v = y;
        }
        v
    }
}

impl Butterworth {
    /// Zero-phase filtering of a whole signal: forward, then backward over the result, each
    /// pass started settled on its first sample ([`FilterState::settle`]), so a constant passes
    /// unchanged and there is no start-up step. The response is `|H(e^{jωT})|²` with no phase
    /// — scipy's `sosfiltfilt(sos, x, padtype=None)`. Units are those of `x`.
    pub fn forward_backward(&self, x: &[f64]) -> Vec<f64> {
        let pass = |input: &mut dyn Iterator<Item = f64>, first: f64| -> Vec<f64> {
            let mut state = FilterState::new(self);
            state.settle(self, first);
            input.map(|v| state.process(self, v)).collect()
        };
        let Some(&first) = x.first() else {
            return Vec::new();
        };
        let forward = pass(&mut x.iter().copied(), first);
        let last = forward[forward.len() - 1];
        let mut out = pass(&mut forward.iter().rev().copied(), last);
        out.reverse();
        out
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn butterworth_response_is_the_analytic_one() {
        for order in [1, 2, 3, 4, 7] {
            let f = Butterworth::lowpass(order, 25.0, 1000.0);
            assert_relative_eq!(f.magnitude(0.0), 1.0, epsilon = 1e-12);
            assert_relative_eq!(f.magnitude(25.0), 0.5f64.sqrt(), epsilon = 1e-12);
            for freq in [1.0, 10.0, 20.0, 30.0, 60.0, 200.0, 450.0] {
                assert_relative_eq!(
                    f.magnitude(freq),
                    f.analytic_magnitude(freq),
                    max_relative = 1e-9
                );
            }
            // Well below Nyquist the bilinear design follows the analog 1/sqrt(1 + (f/fc)^2n).
            let analog = 1.0 / (1.0 + (10.0f64 / 25.0).powi(2 * order as i32)).sqrt();
            assert_relative_eq!(f.magnitude(10.0), analog, max_relative = 2e-3);
        }
    }

    #[test]
    fn filtering_a_sine_gives_the_designed_gain_and_settle_removes_the_start_transient() {
        let f = Butterworth::lowpass(4, 25.0, 1000.0);
        let mut st = FilterState::new(&f);
        st.settle(&f, 2.0);
        assert_relative_eq!(st.process(&f, 2.0), 2.0, epsilon = 1e-12);
        let mut st = FilterState::new(&f);
        let freq = 30.0;
        let n = 20000;
        let (mut c, mut s) = (0.0, 0.0);
        for i in 0..n {
            let t = i as f64 / 1000.0;
            let y = st.process(&f, (std::f64::consts::TAU * freq * t).sin());
            if i >= 10000 {
                c += y * (std::f64::consts::TAU * freq * t).cos();
                s += y * (std::f64::consts::TAU * freq * t).sin();
            }
        }
        let amp = 2.0 * (c * c + s * s).sqrt() / 10000.0;
        assert_relative_eq!(amp, f.analytic_magnitude(freq), max_relative = 1e-6);
    }
}

//! Second-order sections (biquads) in cascade, `H(z) = Π_s (b0 + b1 z⁻¹ + b2 z⁻²) / (1 + a1 z⁻¹ +
//! a2 z⁻²)` (scipy's `sos` layout `[b0, b1, b2, 1, a1, a2]`, the overall gain folded into the
//! first section), run in direct form II transposed:
//! `y = b0 x + z1`, `z1 ← b1 x − a1 y + z2`, `z2 ← b2 x − a2 y` — the same recursion as
//! `scipy.signal.sosfilt`.

use nalgebra::DMatrix;
use num_complex::Complex64;

use super::{DiscreteStateSpace, LtiError};
use crate::numerics::simd::avx_dispatch;

/// One biquad, normalised so that `a0 = 1`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Section {
    /// Numerator `[b0, b1, b2]`.
    pub b: [f64; 3],
    /// Denominator `[1, a1, a2]`.
    pub a: [f64; 3],
}

/// A cascade of second-order sections.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Sos {
    /// The sections, applied in order.
    pub sections: Vec<Section>,
}

impl Sos {
    /// From scipy-style rows `[b0, b1, b2, a0, a1, a2]`, each normalised by its `a0`.
    pub fn from_rows(rows: &[[f64; 6]]) -> Result<Sos, LtiError> {
        rows.iter()
            .enumerate()
            .map(|(i, r)| {
                if r[3] == 0.0 {
                    return Err(LtiError::ZeroLeadingCoefficient { index: i + 1 });
                }
                Ok(Section {
                    b: [r[0] / r[3], r[1] / r[3], r[2] / r[3]],
                    a: [1.0, r[4] / r[3], r[5] / r[3]],
                })
            })
            .collect::<Result<Vec<_>, _>>()
            .map(|sections| Sos { sections })
    }

    /// Rows `[b0, b1, b2, 1, a1, a2]` (scipy's layout).
    pub fn rows(&self) -> Vec<[f64; 6]> {
        self.sections
            .iter()
            .map(|s| [s.b[0], s.b[1], s.b[2], 1.0, s.a[1], s.a[2]])
            .collect()
    }

    /// `H(e^{jθ})` at the normalised frequency `θ = ωT` (rad per sample).
    pub fn frequency_response(&self, theta: f64) -> Complex64 {
        let w = Complex64::from_polar(1.0, -theta);
        self.sections.iter().fold(Complex64::new(1.0, 0.0), |h, s| {
            h * (s.b[0] + w * (s.b[1] + w * s.b[2])) / (1.0 + w * (s.a[1] + w * s.a[2]))
        })
    }

    /// The single-input single-output channel `input → output` of a discrete state-space model,
    /// as sections. The poles are given (each section's pair, `(z − p1)(z − p2)` real), which is
    /// how the estimators know them exactly (`z = e^{pT}` of the continuous poles); the numerator
    /// follows from the Markov parameters, `b_k = Σ_{i ≤ k} d_i h_{k−i}`, `k = 0..n`, with `d` the
    /// denominator in `z⁻¹`, and is factored by the eigenvalues of its companion matrix (conjugate
    /// zeros together, then real zeros and pure delays in pairs). The caller guarantees that the
    /// pairs hold every pole of the channel (`2 × pairs = states` for a minimal block).
    ///
    /// # Panics
    /// If `input` or `output` is out of range.
    #[track_caller]
    pub fn from_state_space(
        sys: &DiscreteStateSpace,
        input: usize,
        output: usize,
        pole_pairs: &[(Complex64, Complex64)],
    ) -> Sos {
        assert!(
            input < sys.b.ncols() && output < sys.c.nrows(),
            "channel out of range"
        );
        let n = 2 * pole_pairs.len();
        let dens: Vec<[f64; 3]> = pole_pairs
            .iter()
            .map(|(p1, p2)| [1.0, -(p1 + p2).re, (p1 * p2).re])
            .collect();
        // Denominator in w = z⁻¹.
        let mut d = vec![1.0];
        for q in &dens {
            let mut next = vec![0.0; d.len() + 2];
            for (i, di) in d.iter().enumerate() {
                for (j, qj) in q.iter().enumerate() {
                    next[i + j] += di * qj;
                }
            }
            d = next;
        }
        let h: Vec<f64> = sys
            .markov_parameters(n + 1)
            .iter()
            .map(|m| m[(output, input)])
            .collect();
        let b: Vec<f64> = (0..=n)
            .map(|k| (0..=k).map(|i| d[i] * h[k - i]).sum())
            .collect();
        let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut factors: Vec<[f64; 3]> = Vec::new();
        let gain;
        if scale == 0.0 {
            gain = 0.0;
        } else {
            let tiny = 1e-13 * scale;
            let delays = b.iter().take_while(|v| v.abs() <= tiny).count();
            let mut top = n;
            while top > delays && b[top].abs() <= tiny {
                top -= 1;
            }
            gain = b[delays];
            // Polynomial in z: b_delays z^m + … + b_top z^{m−(top−delays)}, m = n − delays; its
            // nonzero roots are those of the degree (top − delays) part; the rest sit at z = 0.
            let deg = top - delays;
            let roots = poly_roots_companion(&b[delays..=top]);
            let mut real: Vec<f64> = Vec::new();
            let mut used = vec![false; roots.len()];
            for i in 0..roots.len() {
                if used[i] {
                    continue;
                }
                let r = roots[i];
                if r.im.abs() <= 1e-9 * (1.0 + r.norm()) {
                    used[i] = true;
                    real.push(r.re);
                } else {
                    // Pair with the nearest conjugate.
                    let j = (0..roots.len())
                        .filter(|&j| j != i && !used[j])
                        .min_by(|&a, &b2| {
                            (roots[a] - r.conj())
                                .norm()
                                .total_cmp(&(roots[b2] - r.conj()).norm())
                        })
                        .expect("complex roots of a real polynomial come in pairs");
                    used[i] = true;
                    used[j] = true;
                    factors.push([1.0, -(r + roots[j]).re, (r * roots[j]).re]);
                }
            }
            // Zeros at z = 0 (trailing) and delays: factors w⁰ (·1) and w¹.
            let zeros_at_origin = n - delays - deg;
            let mut singles: Vec<[f64; 2]> = real.iter().map(|&r| [1.0, -r]).collect();
            singles.extend(std::iter::repeat_n([1.0, 0.0], zeros_at_origin));
            singles.extend(std::iter::repeat_n([0.0, 1.0], delays));
            for pair in singles.chunks(2) {
                let q = if pair.len() == 2 {
                    [
                        pair[0][0] * pair[1][0],
                        pair[0][0] * pair[1][1] + pair[0][1] * pair[1][0],
                        pair[0][1] * pair[1][1],
                    ]
                } else {
                    [pair[0][0], pair[0][1], 0.0]
                };
                factors.push(q);
            }
        }
        factors.resize(pole_pairs.len(), [1.0, 0.0, 0.0]);
        let sections = dens
            .iter()
            .zip(&factors)
            .enumerate()
            .map(|(i, (a, bq))| {
                let g = if i == 0 { gain } else { 1.0 };
                Section {
                    b: [g * bq[0], g * bq[1], g * bq[2]],
                    a: *a,
                }
            })
            .collect();
        Sos { sections }
    }

    /// A streaming runner with zero state.
    pub fn runner(&self) -> SectionRunner {
        SectionRunner {
            sections: self.sections.clone(),
            state: vec![[0.0; 2]; self.sections.len()],
        }
    }

    /// Filter several channels at once (each from zero state): `outputs[c] = H * inputs[c]`.
    ///
    /// Channels are processed eight at a time as SIMD-friendly lanes (a group with fewer
    /// channels is padded with silent lanes), in blocks of samples, one section at a time per
    /// block so that its state stays in registers: a single channel's recursion is bound by its
    /// latency, eight independent ones overlap. Same arithmetic, in the same order per channel,
    /// as [`SectionRunner`], so the results are identical.
    ///
    /// # Panics
    /// If the channel counts differ or a channel's output is not as long as its input.
    #[track_caller]
    pub fn filter_channels(&self, inputs: &[&[f64]], outputs: &mut [&mut [f64]]) {
        assert_eq!(inputs.len(), outputs.len(), "one output per input channel");
        for (i, o) in inputs.iter().zip(outputs.iter()) {
            assert_eq!(i.len(), o.len(), "output length must equal input length");
        }
        let mut start = 0;
        while start < inputs.len() {
            let end = (start + LANES).min(inputs.len());
            let len = inputs[start..end]
                .iter()
                .map(|x| x.len())
                .min()
                .unwrap_or(0);
            if inputs[start..end].iter().all(|x| x.len() == len) {
                filter_lanes(
                    &self.sections,
                    &inputs[start..end],
                    &mut outputs[start..end],
                    len,
                );
            } else {
                for c in start..end {
                    self.runner().run(inputs[c], outputs[c]);
                }
            }
            start = end;
        }
    }
}

const LANES: usize = 8;
const BLOCK: usize = 128;

avx_dispatch! {
    /// [`filter_lanes_body`], with AVX when the CPU has it (only wider vectors, no FMA, so the
    /// same results).
    fn filter_lanes(sections: &[Section], x: &[&[f64]], y: &mut [&mut [f64]], len: usize)
        => filter_lanes_body
}

#[inline(always)]
fn filter_lanes_body(sections: &[Section], x: &[&[f64]], y: &mut [&mut [f64]], len: usize) {
    let used = x.len();
    let mut z = vec![[[0.0f64; LANES]; 2]; sections.len()];
    let mut buf = [[0.0f64; LANES]; BLOCK];
    let mut k0 = 0;
    while k0 < len {
        let nb = BLOCK.min(len - k0);
        for (k, row) in buf[..nb].iter_mut().enumerate() {
            for l in 0..used {
                row[l] = x[l][k0 + k];
            }
        }
        for (sec, zs) in sections.iter().zip(z.iter_mut()) {
            let (b0, b1, b2, a1, a2) = (sec.b[0], sec.b[1], sec.b[2], sec.a[1], sec.a[2]);
            let [mut z1, mut z2] = *zs;
            for row in buf[..nb].iter_mut() {
                for l in 0..LANES {
                    let xin = row[l];
                    let out = b0 * xin + z1[l];
                    z1[l] = b1 * xin - a1 * out + z2[l];
                    z2[l] = b2 * xin - a2 * out;
                    row[l] = out;
                }
            }
            *zs = [z1, z2];
        }
        for (k, row) in buf[..nb].iter().enumerate() {
            for l in 0..used {
                y[l][k0 + k] = row[l];
            }
        }
        k0 += nb;
    }
}

/// Streaming direct-form-II-transposed runner of a [`Sos`]; no allocation per sample.
#[derive(Debug, Clone)]
pub struct SectionRunner {
    sections: Vec<Section>,
    state: Vec<[f64; 2]>,
}

impl SectionRunner {
    /// Zero the state.
    pub fn reset(&mut self) {
        self.state.iter_mut().for_each(|s| *s = [0.0; 2]);
    }
    /// One sample through the cascade.
    #[inline]
    pub fn step(&mut self, x: f64) -> f64 {
        let mut v = x;
        for (sec, z) in self.sections.iter().zip(self.state.iter_mut()) {
            let out = sec.b[0] * v + z[0];
            z[0] = sec.b[1] * v - sec.a[1] * out + z[1];
            z[1] = sec.b[2] * v - sec.a[2] * out;
            v = out;
        }
        v
    }
    /// Filter a whole record, continuing from the current state.
    ///
    /// # Panics
    /// If the lengths differ.
    #[track_caller]
    pub fn run(&mut self, input: &[f64], output: &mut [f64]) {
        assert_eq!(
            input.len(),
            output.len(),
            "output length must equal input length"
        );
        for (x, y) in input.iter().zip(output.iter_mut()) {
            *y = self.step(*x);
        }
    }
}

/// Roots of `c_0 z^m + c_1 z^{m−1} + … + c_m` (descending coefficients, `c_0 ≠ 0`) as the
/// eigenvalues of the companion matrix.
fn poly_roots_companion(c: &[f64]) -> Vec<Complex64> {
    let m = c.len() - 1;
    if m == 0 {
        return Vec::new();
    }
    let mut comp = DMatrix::zeros(m, m);
    for j in 0..m {
        comp[(0, j)] = -c[j + 1] / c[0];
    }
    for i in 1..m {
        comp[(i, i - 1)] = 1.0;
    }
    comp.complex_eigenvalues().iter().copied().collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::{discretise, Discretisation, StateSpace};
    use approx::assert_relative_eq;

    #[test]
    fn sections_run_like_scipy_sosfilt() {
        // A stable two-section low-pass (coefficients rounded from a 4th-order Butterworth at
        // 0.2 Nyquist); the reference is the textbook difference equation of the product
        // transfer function, an independent recursion.
        let sos = Sos::from_rows(&[
            [
                4.165992044065786e-03,
                8.331984088131572e-03,
                4.165992044065786e-03,
                1.0,
                -1.0837995,
                0.3088082,
            ],
            [1.0, 2.0, 1.0, 1.0, -1.3171947, 0.6850830],
        ])
        .unwrap();
        // Independent check: the direct recursion of the product transfer function.
        let (b, a) = product(&sos);
        let mut x = vec![0.0; 30];
        x[0] = 1.0;
        x[7] = -0.5;
        let mut y = vec![0.0; 30];
        sos.runner().run(&x, &mut y);
        let direct = lfilter_oracle(&b, &a, &x);
        for (u, v) in crate::testing::zip_eq(&y, &direct) {
            assert_relative_eq!(*u, *v, epsilon = 1e-15);
        }
        // Batch across channels equals the streaming runner.
        let chans: Vec<Vec<f64>> = (0..11)
            .map(|c| x.iter().map(|v| v * (c as f64 + 1.0)).collect())
            .collect();
        let ins: Vec<&[f64]> = chans.iter().map(|c| c.as_slice()).collect();
        let mut outs_v = vec![vec![0.0; 30]; 11];
        let mut outs: Vec<&mut [f64]> = outs_v.iter_mut().map(|c| c.as_mut_slice()).collect();
        sos.filter_channels(&ins, &mut outs);
        for (c, o) in outs_v.iter().enumerate() {
            let mut single = vec![0.0; 30];
            sos.runner().run(&chans[c], &mut single);
            assert_eq!(
                o, &single,
                "channel {c}: lanes and the runner do the same arithmetic"
            );
            for (u, v) in crate::testing::zip_eq(o, &y) {
                assert_relative_eq!(*u, v * (c as f64 + 1.0), epsilon = 1e-14);
            }
        }
    }

    fn product(sos: &Sos) -> (Vec<f64>, Vec<f64>) {
        let mut b = vec![1.0];
        let mut a = vec![1.0];
        for s in &sos.sections {
            b = conv(&b, &s.b);
            a = conv(&a, &s.a);
        }
        (b, a)
    }
    fn conv(x: &[f64], y: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; x.len() + y.len() - 1];
        for (i, a) in x.iter().enumerate() {
            for (j, b) in y.iter().enumerate() {
                out[i + j] += a * b;
            }
        }
        out
    }
    /// `a[0] y[k] = Σ b_i x[k−i] − Σ_{i≥1} a_i y[k−i]`: the textbook difference equation.
    fn lfilter_oracle(b: &[f64], a: &[f64], x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; x.len()];
        for k in 0..x.len() {
            let mut acc = 0.0;
            for (i, bi) in b.iter().enumerate() {
                if k >= i {
                    acc += bi * x[k - i];
                }
            }
            for (i, ai) in a.iter().enumerate().skip(1) {
                if k >= i {
                    acc -= ai * y[k - i];
                }
            }
            y[k] = acc / a[0];
        }
        y
    }

    #[test]
    fn sections_from_a_state_space_reproduce_its_frequency_response() {
        // Two lightly damped modes in cascade, FOH at T = 0.05.
        let a = DMatrix::from_row_slice(
            4,
            4,
            &[
                0.0, 1.0, 0.0, 0.0, -4.0, -0.4, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, -36.0, -1.2,
            ],
        );
        let b = DMatrix::from_row_slice(4, 1, &[0.0, 1.0, 0.0, 0.0]);
        let c = DMatrix::from_row_slice(1, 4, &[0.3, 0.1, 2.0, -0.7]);
        let sys = StateSpace::new(a, b, c, DMatrix::zeros(1, 1)).unwrap();
        let t = 0.05;
        let d = discretise(&sys, t, Discretisation::FirstOrderHold).unwrap();
        let pole = |z: f64, w: f64| {
            let p = Complex64::new(-z * w, w * (1.0 - z * z).sqrt());
            ((p * t).exp(), (p.conj() * t).exp())
        };
        let pairs = [pole(0.1, 2.0), pole(0.1, 6.0)];
        let sos = Sos::from_state_space(&d, 0, 0, &pairs);
        for w in [0.5, 2.0, 5.9, 20.0] {
            let h1 = d.frequency_response(w)[(0, 0)];
            let h2 = sos.frequency_response(w * t);
            assert_relative_eq!(h1.re, h2.re, epsilon = 1e-9 * h1.norm().max(1.0));
            assert_relative_eq!(h1.im, h2.im, epsilon = 1e-9 * h1.norm().max(1.0));
        }
    }
}

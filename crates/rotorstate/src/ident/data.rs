//! Input/output data for identification (docs/model.md §6).

use super::IdentError;

/// Sampled output(s) `y` and input(s) `u` on a common uniform time grid `t_k = k·ts`, with
/// channel names. Checked at construction: positive sample time, equal lengths, finite samples.
#[derive(Debug, Clone, PartialEq)]
pub struct IoData {
    y: Vec<Vec<f64>>,
    u: Vec<Vec<f64>>,
    ts: f64,
    y_names: Vec<String>,
    u_names: Vec<String>,
}

/// Largest sum of squares `Σ x²` of a channel: the regression's Gram entries, R factor and
/// loss are bounded by it (Cauchy–Schwarz) times the number of regressors and coefficients, so
/// this leaves eight decades of headroom below `f64::MAX ≈ 1.8e308`.
pub const MAX_SUM_SQUARES: f64 = 1e300;

/// The sum of squares `Σ x²` in four interleaved partial sums (one pass the compiler
/// vectorises); not finite when any sample is not.
fn sum_squares(x: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let mut chunks = x.chunks_exact(4);
    for c in &mut chunks {
        for (a, v) in acc.iter_mut().zip(c) {
            *a += v * v;
        }
    }
    let tail: f64 = chunks.remainder().iter().map(|v| v * v).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// A channel's samples are finite and its sum of squares is at most [`MAX_SUM_SQUARES`]; one
/// pass over the samples when they are (a non-finite sample makes the sum non-finite, and only
/// then is the first one looked for).
fn check_finite(name: &str, x: &[f64]) -> Result<(), IdentError> {
    let sum_squares = sum_squares(x);
    if sum_squares <= MAX_SUM_SQUARES {
        return Ok(());
    }
    if let Some(index) = x.iter().position(|v| !v.is_finite()) {
        return Err(IdentError::NotFinite {
            channel: name.to_string(),
            index,
            value: x[index],
        });
    }
    Err(IdentError::Overflow {
        channel: name.to_string(),
        sum_squares,
        max: x.iter().fold(0.0, |m, v| m.max(v.abs())),
        limit: MAX_SUM_SQUARES,
    })
}

impl IoData {
    /// Data with several channels; `y_names`/`u_names` name them (one name per channel).
    ///
    /// # Errors
    /// [`IdentError::Field`] for `ts` not finite and positive, [`IdentError::Channels`] for no
    /// output or a wrong number of names, [`IdentError::LengthMismatch`],
    /// [`IdentError::NotFinite`] naming the channel and sample, [`IdentError::Overflow`] when a
    /// channel's sum of squares is above [`MAX_SUM_SQUARES`].
    pub fn new(
        y: Vec<Vec<f64>>,
        u: Vec<Vec<f64>>,
        ts: f64,
        y_names: Vec<String>,
        u_names: Vec<String>,
    ) -> Result<Self, IdentError> {
        if !(ts.is_finite() && ts > 0.0) {
            return Err(IdentError::Field {
                field: "ts".into(),
                value: format!("{ts} s"),
                expected: "must be finite and positive".into(),
            });
        }
        if y.is_empty() {
            return Err(IdentError::Channels {
                what: "outputs".into(),
                got: 0,
                expected: "at least 1".into(),
            });
        }
        if y_names.len() != y.len() {
            return Err(IdentError::Channels {
                what: "output names".into(),
                got: y_names.len(),
                expected: y.len().to_string(),
            });
        }
        if u_names.len() != u.len() {
            return Err(IdentError::Channels {
                what: "input names".into(),
                got: u_names.len(),
                expected: u.len().to_string(),
            });
        }
        let n = y[0].len();
        for (x, name) in y.iter().zip(&y_names).chain(u.iter().zip(&u_names)) {
            if x.len() != n {
                return Err(IdentError::LengthMismatch {
                    channel: name.clone(),
                    len: x.len(),
                    expected: n,
                });
            }
            check_finite(name, x)?;
        }
        Ok(IoData {
            y,
            u,
            ts,
            y_names,
            u_names,
        })
    }

    /// Single output `y` and single input `u`, named `"y"` and `"u"`.
    ///
    /// # Errors
    /// As [`IoData::new`].
    pub fn siso(y: Vec<f64>, u: Vec<f64>, ts: f64) -> Result<Self, IdentError> {
        Self::new(vec![y], vec![u], ts, vec!["y".into()], vec!["u".into()])
    }

    /// Single output `y`, several inputs named `u1, u2, …`.
    ///
    /// # Errors
    /// As [`IoData::new`].
    pub fn miso(y: Vec<f64>, u: Vec<Vec<f64>>, ts: f64) -> Result<Self, IdentError> {
        let names = (1..=u.len()).map(|i| format!("u{i}")).collect();
        Self::new(vec![y], u, ts, vec!["y".into()], names)
    }

    /// Output channel `i`.
    pub fn y(&self, i: usize) -> &[f64] {
        &self.y[i]
    }

    /// Input channel `i`.
    pub fn u(&self, i: usize) -> &[f64] {
        &self.u[i]
    }

    /// All inputs as slices.
    pub fn inputs(&self) -> Vec<&[f64]> {
        self.u.iter().map(|v| v.as_slice()).collect()
    }

    /// Number of samples `N`.
    pub fn len(&self) -> usize {
        self.y[0].len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Number of outputs.
    pub fn n_outputs(&self) -> usize {
        self.y.len()
    }

    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.u.len()
    }

    /// Sample time `ts` in s.
    pub fn ts(&self) -> f64 {
        self.ts
    }

    /// Output names.
    pub fn y_names(&self) -> &[String] {
        &self.y_names
    }

    /// Input names.
    pub fn u_names(&self) -> &[String] {
        &self.u_names
    }

    /// Require exactly one output (the polynomial models here are single-output).
    pub(crate) fn require_single_output(&self) -> Result<(), IdentError> {
        if self.n_outputs() != 1 {
            return Err(IdentError::Channels {
                what: "outputs".into(),
                got: self.n_outputs(),
                expected: "1 (single-output models)".into(),
            });
        }
        Ok(())
    }

    /// Error if an input channel is exactly constant.
    pub(crate) fn require_nonconstant_inputs(&self) -> Result<(), IdentError> {
        for (x, name) in self.u.iter().zip(&self.u_names) {
            if let Some(&first) = x.first() {
                if x.iter().all(|&v| v.to_bits() == first.to_bits()) {
                    return Err(IdentError::ConstantInput {
                        channel: name.clone(),
                        value: first,
                    });
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_channel_whose_squares_overflow_is_refused_by_name() {
        // Values near 1e200 overflowed the Gram entries and R factor to inf/NaN, and the SVD
        // of the condition check then never returned.
        let u: Vec<f64> = (0..100).map(|i| ((i * 7) % 11) as f64 - 5.0).collect();
        let y: Vec<f64> = u.iter().map(|v| 1e200 * v).collect();
        match IoData::siso(y, u.clone(), 0.01).unwrap_err() {
            IdentError::Overflow {
                channel,
                sum_squares,
                max,
                limit,
            } => {
                assert_eq!(channel, "y");
                assert!(sum_squares.is_infinite());
                approx::assert_relative_eq!(max, 5e200, max_relative = 1e-15);
                approx::assert_relative_eq!(limit, MAX_SUM_SQUARES);
            }
            e => panic!("{e}"),
        }
        // 1e140 is fine: Σ y² ≈ 1e282.
        let y: Vec<f64> = u.iter().map(|v| 1e140 * v).collect();
        assert!(IoData::siso(y, u, 0.01).is_ok());
    }

    #[test]
    fn a_non_finite_factor_is_an_error_not_a_hang() {
        use crate::ident::qr::QrAccumulator;
        let mut acc = QrAccumulator::new(2);
        for k in 0..10 {
            let x = k as f64;
            let mut row = [x, 1.0, 2.0 * x + 1.0];
            acc.add_row(&mut row);
        }
        // y = 2x + 1 exactly: θ = [2, 1].
        let s = acc.solve(1e10).unwrap();
        assert!((s.theta[0] - 2.0).abs() < 1e-12 && (s.theta[1] - 1.0).abs() < 1e-12);
        let mut row = [f64::MAX, f64::MAX, 1.0];
        acc.add_row(&mut row);
        assert_eq!(acc.solve(1e10).unwrap_err(), IdentError::NotFiniteFactor);
    }
}

//! Azimuth from 1/rev pulses, resampling to uniform azimuth and harmonics per revolution
//! (docs/model.md §7, §0 for `ψ = Ωt`).

use super::{first_non_finite, SpectralError};
use num_complex::Complex64;
use std::f64::consts::PI;

const TAU: f64 = 2.0 * PI;

/// Times (s) of the rising crossings of `threshold` by a 1/rev pulse signal sampled at `fs` Hz,
/// each interpolated linearly between the two samples that straddle the threshold:
/// `t = (k − 1 + (thr − s_{k−1})/(s_k − s_{k−1}))/fs` for `s_{k−1} < thr ≤ s_k`.
///
/// # Errors
/// [`SpectralError::NotFinite`] for NaN or ∞ in the signal, [`SpectralError::Field`] for
/// `fs ≤ 0`.
pub fn pulse_times(signal: &[f64], fs: f64, threshold: f64) -> Result<Vec<f64>, SpectralError> {
    if !(fs.is_finite() && fs > 0.0) {
        return Err(SpectralError::Field {
            field: "fs",
            value: format!("{fs} Hz"),
            expected: "must be finite and positive".into(),
        });
    }
    if let Some((index, value)) = first_non_finite(signal) {
        return Err(SpectralError::NotFinite {
            channel: "pulse",
            index,
            value,
        });
    }
    let mut out = Vec::new();
    for k in 1..signal.len() {
        let (a, b) = (signal[k - 1], signal[k]);
        if a < threshold && b >= threshold {
            let frac = (threshold - a) / (b - a);
            out.push((k as f64 - 1.0 + frac) / fs);
        }
    }
    Ok(out)
}

/// Azimuth of the reference blade from 1/rev pulse times: pulse `i` marks `ψ = ψ₀ + 2πi`, and
/// between pulses the phase grows linearly in time (constant speed within a revolution).
#[derive(Debug, Clone, PartialEq)]
pub struct AzimuthTrack {
    times: Vec<f64>,
    psi0: f64,
    speed: Vec<f64>,
}

/// Unwrapped azimuth of consecutive samples, from the first sample at or after the first pulse
/// to the last at or before the last pulse.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledAzimuth {
    /// Index of the first sample covered.
    pub first: usize,
    /// `ψ` (rad, unwrapped) of samples `first, first + 1, …`.
    pub psi: Vec<f64>,
}

impl AzimuthTrack {
    /// Build the track from pulse times (s) and the azimuth `psi0` (rad) the reference blade has
    /// at a pulse (the pulse sensor's position).
    ///
    /// # Errors
    /// [`SpectralError::Pulses`] for fewer than two pulses, non-finite or non-increasing times.
    pub fn from_pulses(times: Vec<f64>, psi0: f64) -> Result<Self, SpectralError> {
        if times.len() < 2 {
            return Err(SpectralError::Pulses(format!(
                "{} pulse(s) found, at least 2 are needed for one revolution",
                times.len()
            )));
        }
        for i in 1..times.len() {
            if !(times[i].is_finite() && times[i - 1].is_finite() && times[i] > times[i - 1]) {
                return Err(SpectralError::Pulses(format!(
                    "times[{i}] = {} s must be finite and greater than times[{}] = {} s",
                    times[i],
                    i - 1,
                    times[i - 1]
                )));
            }
        }
        let speed = times.windows(2).map(|w| TAU / (w[1] - w[0])).collect();
        Ok(AzimuthTrack { times, psi0, speed })
    }

    /// The pulse times (s).
    pub fn pulse_times(&self) -> &[f64] {
        &self.times
    }

    /// Mean rotor speed `Ω_i = 2π/(t_{i+1} − t_i)` of each revolution (rad/s).
    pub fn rotor_speed(&self) -> &[f64] {
        &self.speed
    }

    /// Unwrapped azimuth at time `t` (rad), `None` outside the first and last pulse.
    pub fn azimuth(&self, t: f64) -> Option<f64> {
        let n = self.times.len();
        if !(t >= self.times[0] && t <= self.times[n - 1]) {
            return None;
        }
        let i = self.times.partition_point(|&ti| ti <= t).saturating_sub(1);
        let i = i.min(n - 2);
        let frac = (t - self.times[i]) / (self.times[i + 1] - self.times[i]);
        Some(self.psi0 + TAU * (i as f64 + frac))
    }

    /// Azimuth of the samples `t_k = t0 + k/fs`, `k = 0..n`, within the pulse span.
    pub fn sample(&self, fs: f64, t0: f64, n: usize) -> SampledAzimuth {
        let mut first = None;
        let mut psi = Vec::new();
        for k in 0..n {
            if let Some(p) = self.azimuth(t0 + k as f64 / fs) {
                first.get_or_insert(k);
                psi.push(p);
            } else if first.is_some() {
                break;
            }
        }
        SampledAzimuth {
            first: first.unwrap_or(n),
            psi,
        }
    }
}

/// A signal resampled at `N` equally spaced azimuths per revolution.
#[derive(Debug, Clone, PartialEq)]
pub struct AzimuthResampled {
    /// Samples per revolution `N`.
    pub samples_per_rev: usize,
    /// Index `r` of the first whole revolution: its samples sit at `ψ = 2π(r + m/N)`.
    pub first_revolution: i64,
    /// Row-major `revolutions × N` values.
    pub values: Vec<f64>,
}

impl AzimuthResampled {
    /// Number of whole revolutions.
    pub fn revolutions(&self) -> usize {
        self.values.len() / self.samples_per_rev
    }

    /// The `N` samples of revolution `i` (counted from `first_revolution`).
    pub fn revolution(&self, i: usize) -> &[f64] {
        &self.values[i * self.samples_per_rev..(i + 1) * self.samples_per_rev]
    }

    /// Azimuth (rad, unwrapped) of every resampled value.
    pub fn azimuths(&self) -> Vec<f64> {
        let n = self.samples_per_rev;
        (0..self.values.len())
            .map(|k| TAU * (self.first_revolution as f64 + k as f64 / n as f64))
            .collect()
    }
}

/// Resample `x`, known at increasing unwrapped azimuths `psi` (rad), to `N = samples_per_rev`
/// points per revolution at `ψ = 2π(r + m/N)`, `m = 0..N`, for every whole revolution `r`
/// inside `[psi[0], psi[last]]`, by linear interpolation in `ψ`.
///
/// # Errors
/// [`SpectralError::LengthMismatch`], [`SpectralError::NotFinite`],
/// [`SpectralError::Field`] for `N = 0` or non-increasing azimuth,
/// [`SpectralError::NoWholeRevolution`].
pub fn resample_uniform_azimuth(
    x: &[f64],
    psi: &[f64],
    samples_per_rev: usize,
) -> Result<AzimuthResampled, SpectralError> {
    if x.len() != psi.len() {
        return Err(SpectralError::LengthMismatch {
            first: "x",
            len_first: x.len(),
            second: "psi",
            len_second: psi.len(),
        });
    }
    if samples_per_rev == 0 {
        return Err(SpectralError::Field {
            field: "samples_per_rev",
            value: "0".into(),
            expected: "must be at least 1".into(),
        });
    }
    for (name, v) in [("x", x), ("psi", psi)] {
        if let Some((index, value)) = first_non_finite(v) {
            return Err(SpectralError::NotFinite {
                channel: name,
                index,
                value,
            });
        }
    }
    if let Some(i) = (1..psi.len()).find(|&i| psi[i] <= psi[i - 1]) {
        return Err(SpectralError::Field {
            field: "psi",
            value: format!(
                "psi[{i}] = {} rad after psi[{}] = {} rad",
                psi[i],
                i - 1,
                psi[i - 1]
            ),
            expected: "must increase strictly (unwrapped azimuth)".into(),
        });
    }
    if psi.is_empty() {
        return Err(SpectralError::NoWholeRevolution { span_rad: 0.0 });
    }
    let r0 = (psi[0] / TAU).ceil() as i64;
    let r1 = (psi[psi.len() - 1] / TAU).floor() as i64; // exclusive end of whole revolutions
    if r1 <= r0 {
        return Err(SpectralError::NoWholeRevolution {
            span_rad: psi[psi.len() - 1] - psi[0],
        });
    }
    let n = samples_per_rev;
    let count = (r1 - r0) as usize * n;
    let mut values = Vec::with_capacity(count);
    let mut j = 0usize;
    for k in 0..count {
        let target = TAU * (r0 as f64 + k as f64 / n as f64);
        while j + 2 < psi.len() && psi[j + 1] < target {
            j += 1;
        }
        let frac = (target - psi[j]) / (psi[j + 1] - psi[j]);
        values.push(x[j] + frac * (x[j + 1] - x[j]));
    }
    Ok(AzimuthResampled {
        samples_per_rev: n,
        first_revolution: r0,
        values,
    })
}

/// Harmonic coefficients of every revolution of a resampled signal.
///
/// Convention: within a revolution `x(ψ) = a_0 + Σ_{n=1..H} Re(a_n e^{jnψ})`, so with
/// `x = x_0 + Σ (x_nc cos nψ + x_ns sin nψ)`, `a_0 = x_0` (real) and `a_n = x_nc − j x_ns`;
/// `|a_n|` is the n/rev amplitude. Computed as `a_0 = (1/N) Σ_m x_m`,
/// `a_n = (2/N) Σ_m x_m e^{−jnψ_m}` with `ψ_m = 2πm/N` (exact for `n < N/2`). Returns one
/// vector `[a_0, …, a_H]` per revolution.
///
/// # Errors
/// [`SpectralError::Field`] if `H ≥ N/2` (the n/rev content aliases).
pub fn harmonics_per_revolution(
    resampled: &AzimuthResampled,
    harmonics: usize,
) -> Result<Vec<Vec<Complex64>>, SpectralError> {
    let n = resampled.samples_per_rev;
    if 2 * harmonics >= n {
        return Err(SpectralError::Field {
            field: "harmonics",
            value: harmonics.to_string(),
            expected: format!("must be below samples_per_rev / 2 = {}", n as f64 / 2.0),
        });
    }
    let basis: Vec<Complex64> = (0..n)
        .map(|m| Complex64::from_polar(1.0, -TAU * m as f64 / n as f64))
        .collect();
    Ok((0..resampled.revolutions())
        .map(|r| {
            let x = resampled.revolution(r);
            (0..=harmonics)
                .map(|h| {
                    let s: Complex64 = x
                        .iter()
                        .enumerate()
                        .map(|(m, &v)| basis[(h * m) % n] * v)
                        .sum();
                    if h == 0 {
                        s / n as f64
                    } else {
                        s * (2.0 / n as f64)
                    }
                })
                .collect()
        })
        .collect())
}

/// Azimuth ψ (rad) at every sample of a 1/rev pulse channel sampled at `fs` Hz — the one azimuth
/// of the project's pipelines (docs/model.md §7.2). Rising crossings of `threshold` (default:
/// halfway between the channel's minimum and maximum) are ψ = 0 (mod 2π); between pulses ψ is
/// linear in time; **before the first pulse and after the last it continues at the speed of the
/// nearest revolution** (so an estimator sees no gap at either end of the record). Not wrapped.
///
/// # Errors
/// Those of [`pulse_times`] and [`AzimuthTrack::from_pulses`] (non-finite samples, fewer than
/// two pulses).
pub fn azimuth_from_pulses(
    signal: &[f64],
    fs: f64,
    threshold: Option<f64>,
) -> Result<Vec<f64>, SpectralError> {
    let (lo, hi) = signal
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    let threshold = threshold.unwrap_or(0.5 * (lo + hi));
    let times = pulse_times(signal, fs, threshold)?;
    let track = AzimuthTrack::from_pulses(times, 0.0)?;
    let t = track.pulse_times();
    let speed = track.rotor_speed();
    let (t0, t1) = (t[0], t[t.len() - 1]);
    let psi1 = track.azimuth(t1).unwrap_or(0.0);
    Ok((0..signal.len())
        .map(|k| {
            let time = k as f64 / fs;
            match track.azimuth(time) {
                Some(p) => p,
                None if time < t0 => (time - t0) * speed[0],
                None => psi1 + (time - t1) * speed[speed.len() - 1],
            }
        })
        .collect())
}

/// An azimuth record (rad) made continuous: every sample-to-sample step of more than π either
/// way is a wrap, undone by a whole turn, so each increment lies in `[−π, π]` (the policy of
/// [`crate::numerics::check_revolutions`]). Each sample keeps its value plus a whole number of
/// turns, 2π exactly, so an unwrapped increasing record is exact.
pub fn unwrap_azimuth(psi: &[f64]) -> Vec<f64> {
    let tau = std::f64::consts::TAU;
    let mut turns = 0.0;
    let mut out = Vec::with_capacity(psi.len());
    for (i, &p) in psi.iter().enumerate() {
        if i > 0 {
            let step = p - psi[i - 1];
            if step < -std::f64::consts::PI {
                turns += tau;
            } else if step > std::f64::consts::PI {
                turns -= tau;
            }
        }
        out.push(p + turns);
    }
    out
}

/// The samples of the whole revolutions in the second half of a record with unwrapped azimuth
/// `psi` (rad): from the first sample at a multiple of 2π after the middle, over as many whole
/// revolutions as follow. The window over which estimator errors and steady-state harmonics are
/// read (after the estimator's transient). Falls back to the plain second half when it holds
/// less than one revolution.
pub fn steady_revolutions(psi: &[f64]) -> std::ops::Range<usize> {
    let n = psi.len();
    let half = n / 2;
    if n < 4 {
        return half..n;
    }
    let first_rev = (psi[half] / TAU).ceil();
    let start = (half..n)
        .find(|&i| psi[i] >= first_rev * TAU)
        .unwrap_or(half);
    let revs = ((psi[n - 1] - psi[start]) / TAU).floor();
    if !(revs >= 1.0) {
        return half..n;
    }
    let end_psi = psi[start] + revs * TAU;
    let end = (start..n).find(|&i| psi[i] >= end_psi - 1e-12).unwrap_or(n);
    start..end
}

#[cfg(test)]
mod pipeline_azimuth_tests {
    use super::*;

    #[test]
    fn the_azimuth_from_pulses_is_linear_and_extrapolated_at_both_ends() {
        // 10 Hz rotor, 1 kHz sampling, a pulse of 3 samples at every revolution starting at
        // t = 0.0505 s: ψ(t) = 2π·10·(t − 0.0505) exactly, also before the first pulse and after
        // the last.
        let fs = 1000.0;
        let n = 1000;
        let signal: Vec<f64> = (0..n)
            .map(|k| {
                let phase = (k as f64 / fs - 0.0505) * 10.0;
                let frac = phase - phase.floor();
                if frac < 0.03 && phase >= 0.0 {
                    1.0
                } else {
                    0.0
                }
            })
            .collect();
        let psi = azimuth_from_pulses(&signal, fs, Some(0.5)).unwrap();
        assert_eq!(psi.len(), n);
        for (k, p) in psi.iter().enumerate() {
            let expected = TAU * 10.0 * (k as f64 / fs - 0.0505);
            // Pulses are located to within the linear interpolation of a step: ±half a sample.
            assert!(
                (p - expected).abs() < TAU * 10.0 * 0.5 / fs + 1e-9,
                "k = {k}"
            );
        }
    }

    #[test]
    fn the_steady_window_is_whole_revolutions_of_the_second_half() {
        // ψ = 2π(k + ½)/100: 100 samples a revolution, 10 revolutions. The middle (k = 500) is
        // at 5.005 rev, so the window starts at the next whole revolution, k = 600 (6.005 rev),
        // and holds the 3 whole revolutions that follow before the record ends at 9.995 rev.
        let psi: Vec<f64> = (0..1000).map(|k| TAU * (k as f64 + 0.5) / 100.0).collect();
        assert_eq!(steady_revolutions(&psi), 600..900);
        // Less than a revolution after the middle: the plain second half.
        let short: Vec<f64> = (0..100).map(|k| TAU * k as f64 / 150.0).collect();
        assert_eq!(steady_revolutions(&short), 50..100);
    }
}

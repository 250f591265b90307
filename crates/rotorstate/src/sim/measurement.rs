//! The measurement chain of every accelerometer channel (docs/model.md §2), in this order:
//!
//! 1. the true acceleration `a = R Σ_j [η_j(x) q̈_j + xΩ² η_j'(x) q_j]` from all N modes at the
//!    *true* station (nominal station plus `measurement.station_error`), by
//!    [`crate::sensor::SensorArray`], sampled at the record rate;
//! 2. the anti-alias Butterworth low-pass at the record rate (settled on the first sample, so
//!    there is no start-up step);
//! 3. resampling to the output rate by quadratic (3-point Lagrange) interpolation of the filtered
//!    record — exact where an output instant falls on a record instant, so an integer rate ratio
//!    is plain decimation;
//! 4. additive white Gaussian noise at `SNR = 10 log10(E[s²]/E[n²])`, `s` the channel's
//!    filtered, resampled signal over the whole record (the simulator makes a first pass without
//!    noise to measure `E[s²]`), `n` drawn from a ChaCha8 generator seeded with `simulation.seed`;
//! 5. the ADC: voltage `v = g a`, code `c = clamp(⌊(v + V_fs)/Δ⌋, 0, 2^bits − 1)` with
//!    `Δ = 2V_fs/2^bits` (saturation at the ends), reconstructed at the code centre
//!    `v̂ = −V_fs + (c + ½)Δ` and divided by the gain back to m/s².

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::params::{AdcSpec, MeasurementSpec};
use crate::lti::{Butterworth, FilterState};

/// Quantise an acceleration `a` (m/s²) through the ADC; returns the reconstructed acceleration
/// and whether the voltage was outside `[−V_fs, V_fs)` (saturated).
pub fn quantise(a: f64, adc: &AdcSpec) -> (f64, bool) {
    let levels = 2f64.powi(adc.bits as i32);
    let delta = 2.0 * adc.full_scale / levels;
    let v = adc.gain * a;
    let raw = ((v + adc.full_scale) / delta).floor();
    let saturated = !(raw >= 0.0 && raw < levels);
    let code = raw.clamp(0.0, levels - 1.0);
    (
        (-adc.full_scale + (code + 0.5) * delta) / adc.gain,
        saturated,
    )
}

/// The chain for a set of channels (`b × sensors`, blade-major).
#[derive(Debug, Clone)]
pub struct MeasurementChain {
    channels: usize,
    filter: Option<Butterworth>,
    states: Vec<FilterState>,
    /// Filtered record history `[y_{n−2}, y_{n−1}, y_n]`, `3 × channels`.
    history: Vec<f64>,
    recorded: u64,
    sigma: Vec<f64>,
    seed: u64,
    rng: ChaCha8Rng,
    adc: Option<AdcSpec>,
    saturated: Vec<u64>,
    clean_power: Vec<f64>,
    noise_power: Vec<f64>,
    measured: u64,
}

impl MeasurementChain {
    /// A chain for `channels` channels recorded at `record_rate` Hz.
    pub fn new(channels: usize, spec: &MeasurementSpec, record_rate: f64, seed: u64) -> Self {
        let filter = spec
            .anti_alias
            .map(|(fc, order)| Butterworth::lowpass(order, fc, record_rate));
        let states = filter
            .as_ref()
            .map(|f| (0..channels).map(|_| FilterState::new(f)).collect())
            .unwrap_or_default();
        MeasurementChain {
            channels,
            filter,
            states,
            history: vec![0.0; 3 * channels],
            recorded: 0,
            sigma: vec![0.0; channels],
            seed,
            rng: ChaCha8Rng::seed_from_u64(seed),
            adc: spec.adc,
            saturated: vec![0; channels],
            clean_power: vec![0.0; channels],
            noise_power: vec![0.0; channels],
            measured: 0,
        }
    }

    /// Start a new pass: filters and history cleared, the generator re-seeded, statistics
    /// zeroed, noise standard deviations (m/s², one per channel) set (`None`: no noise).
    pub fn reset(&mut self, sigma: Option<&[f64]>) {
        if let Some(f) = &self.filter {
            self.states = (0..self.channels).map(|_| FilterState::new(f)).collect();
        }
        self.history.iter_mut().for_each(|v| *v = 0.0);
        self.recorded = 0;
        match sigma {
            Some(s) => self.sigma.copy_from_slice(s),
            None => self.sigma.iter_mut().for_each(|v| *v = 0.0),
        }
        self.rng = ChaCha8Rng::seed_from_u64(self.seed);
        self.saturated.iter_mut().for_each(|v| *v = 0);
        self.clean_power.iter_mut().for_each(|v| *v = 0.0);
        self.noise_power.iter_mut().for_each(|v| *v = 0.0);
        self.measured = 0;
    }

    /// The anti-alias filter, if any.
    pub fn filter(&self) -> Option<&Butterworth> {
        self.filter.as_ref()
    }

    /// Take one record sample of true accelerations (m/s²): filter and keep the history.
    ///
    /// # Panics
    /// If `raw` does not have one value per channel.
    #[track_caller]
    pub fn record(&mut self, raw: &[f64]) {
        let c = self.channels;
        assert_eq!(raw.len(), c, "one raw sample per channel");
        self.history.copy_within(c.., 0);
        let newest = &mut self.history[2 * c..];
        match &self.filter {
            Some(f) => {
                for ((y, &x), st) in newest.iter_mut().zip(raw).zip(&mut self.states) {
                    if self.recorded == 0 {
                        st.settle(f, x);
                    }
                    *y = st.process(f, x);
                }
            }
            None => newest.copy_from_slice(raw),
        }
        self.recorded += 1;
    }

    /// The filtered record at `u` record intervals from the newest sample (`−1 < u ≤ 0`), by
    /// quadratic interpolation through the last three samples (linear with only two).
    pub fn resample(&self, u: f64, clean: &mut [f64]) {
        let c = self.channels;
        let (y2, y1, y0) = (
            &self.history[..c],
            &self.history[c..2 * c],
            &self.history[2 * c..],
        );
        if u.abs() <= 1e-12 || self.recorded < 2 {
            clean.copy_from_slice(y0);
        } else if self.recorded == 2 {
            for i in 0..c {
                clean[i] = y0[i] * (1.0 + u) - y1[i] * u;
            }
        } else {
            let [l2, l1, l0] = crate::spectral::lagrange3(u);
            for i in 0..c {
                clean[i] = l2 * y2[i] + l1 * y1[i] + l0 * y0[i];
            }
        }
    }

    /// Measure one output sample: accumulate the clean signal power, add noise, quantise.
    ///
    /// # Panics
    /// If `clean` or `out` does not have one value per channel.
    #[track_caller]
    pub fn measure(&mut self, clean: &[f64], out: &mut [f64]) {
        let c = self.channels;
        assert!(clean.len() == c && out.len() == c, "one value per channel");
        if self.adc.is_none() && self.sigma.iter().all(|s| !(*s > 0.0)) {
            // No noise and no ADC: the general loop below with `n = 0` (whose `n²` leaves the
            // noise power at +0), without its branches.
            for ((p, &s), o) in self.clean_power.iter_mut().zip(clean).zip(out) {
                *p += s * s;
                *o = s + 0.0;
            }
            self.measured += 1;
            return;
        }
        for i in 0..c {
            let s = clean[i];
            self.clean_power[i] += s * s;
            let n = if self.sigma[i] > 0.0 {
                let z: f64 = StandardNormal.sample(&mut self.rng);
                self.sigma[i] * z
            } else {
                0.0
            };
            self.noise_power[i] += n * n;
            let mut v = s + n;
            if let Some(adc) = &self.adc {
                let (q, sat) = quantise(v, adc);
                v = q;
                self.saturated[i] += sat as u64;
            }
            out[i] = v;
        }
        self.measured += 1;
    }

    /// Mean square of each channel's clean (filtered, resampled) signal so far, (m/s²)².
    pub fn clean_power(&self) -> Vec<f64> {
        let n = self.measured.max(1) as f64;
        self.clean_power.iter().map(|p| p / n).collect()
    }

    /// Achieved SNR per channel, dB, from the noise actually drawn (infinite without noise).
    pub fn achieved_snr_db(&self) -> Vec<f64> {
        self.clean_power
            .iter()
            .zip(&self.noise_power)
            .map(|(s, n)| 10.0 * (s / n).log10())
            .collect()
    }

    /// Saturated samples per channel.
    pub fn saturated(&self) -> &[u64] {
        &self.saturated
    }
}

/// Steps 2–3 of the chain (anti-alias filter at `record_rate` Hz, then resampling onto the
/// output grid `t_m = m / rate`, `m = 0..samples`) applied to whole signals sampled on the record
/// grid `t_n = n / record_rate` — what a data system that filters every channel alike records
/// for a non-accelerometer channel (the blade pitch, or a reference such as the true modal
/// coordinate). No noise, no ADC. The output instants are handled exactly as in
/// [`crate::sim::Simulation::run`], so a signal passed through here lines up sample for sample
/// with the simulator's measured accelerations. Units are those of the input.
///
/// # Panics
/// If the signals differ in length, or are too short for `samples` output instants.
#[track_caller]
pub fn record_through_chain(
    spec: &MeasurementSpec,
    record_rate: f64,
    rate: f64,
    samples: usize,
    signals: &[&[f64]],
) -> Vec<Vec<f64>> {
    let c = signals.len();
    let n_rec = signals.first().map(|s| s.len()).unwrap_or(0);
    assert!(
        signals.iter().all(|s| s.len() == n_rec),
        "signals of one length"
    );
    let spec = MeasurementSpec {
        snr_db: None,
        adc: None,
        ..spec.clone()
    };
    let mut chain = MeasurementChain::new(c, &spec, record_rate, 0);
    let dt = 1.0 / record_rate;
    let mut out = vec![Vec::with_capacity(samples); c];
    let (mut raw, mut clean) = (vec![0.0; c], vec![0.0; c]);
    let mut m = 0;
    for n in 0..n_rec {
        for (r, s) in raw.iter_mut().zip(signals) {
            *r = s[n];
        }
        chain.record(&raw);
        let tn = n as f64 * dt;
        while m < samples {
            let tm = m as f64 / rate;
            if tm > tn + 1e-9 * dt {
                break;
            }
            let u = if (tm - tn).abs() <= 1e-9 * dt {
                0.0
            } else {
                (tm - tn) / dt
            };
            chain.resample(u, &mut clean);
            for (o, v) in out.iter_mut().zip(&clean) {
                o.push(*v);
            }
            m += 1;
        }
    }
    assert_eq!(m, samples, "record long enough for the output grid");
    out
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn ten_bit_adc_over_five_volts_quantises_and_saturates_as_specified() {
        let adc = AdcSpec {
            bits: 10,
            full_scale: 5.0,
            gain: 0.5,
        };
        let delta = 10.0 / 1024.0;
        // Every value inside the range comes back at a code centre within Δ/2 V.
        for i in 0..1000 {
            let a = -9.99 + 0.01998 * i as f64; // v in (−5, 5)
            let (q, sat) = quantise(a, &adc);
            assert!(!sat);
            assert!((0.5 * q - 0.5 * a).abs() <= 0.5 * delta + 1e-12);
            let code = (0.5 * q + 5.0) / delta - 0.5;
            assert_relative_eq!(code, code.round(), epsilon = 1e-9);
        }
        // Saturation at the ends: the extreme codes.
        let (q, sat) = quantise(100.0, &adc);
        assert!(sat);
        assert_relative_eq!(0.5 * q, 5.0 - 0.5 * delta, epsilon = 1e-12);
        let (q, sat) = quantise(-100.0, &adc);
        assert!(sat);
        assert_relative_eq!(0.5 * q, -5.0 + 0.5 * delta, epsilon = 1e-12);
        // The top of the range is already saturated (codes stop at 1023).
        assert!(quantise(10.0, &adc).1);
        assert!(!quantise(10.0 - 1e-9, &adc).1);
    }

    #[test]
    fn resampling_falls_on_record_samples_and_interpolates_quadratics_exactly() {
        let spec = MeasurementSpec::default();
        let mut ch = MeasurementChain::new(1, &spec, 1000.0, 1);
        let f = |n: f64| 1.0 + 0.3 * n - 0.05 * n * n;
        for n in 0..5 {
            ch.record(&[f(n as f64)]);
        }
        let mut out = [0.0];
        ch.resample(0.0, &mut out);
        assert_relative_eq!(out[0], f(4.0));
        ch.resample(-0.37, &mut out);
        assert_relative_eq!(out[0], f(3.63), epsilon = 1e-13);
    }

    #[test]
    fn a_channel_recorded_through_the_chain_lines_up_with_the_simulated_accelerations() {
        use crate::scenario::Config;
        // The same run twice: once measured at 175 Hz from a 1 kHz record through the 80 Hz
        // anti-alias filter, once raw at 1 kHz. The raw accelerations passed through
        // `record_through_chain` must equal the simulator's measured ones.
        let base = [
            "simulation.duration=0.5".to_string(),
            "flight.advance_ratio=0.2".to_string(),
        ];
        let run = |extra: &[&str]| {
            let mut o = base.to_vec();
            o.extend(extra.iter().map(|s| s.to_string()));
            let setup = Config::preset_with_overrides("bittanti-lovera", &o)
                .unwrap()
                .check()
                .unwrap();
            (
                super::super::tests::run(&setup),
                setup.simulation.measurement.clone(),
            )
        };
        let (measured, spec) = run(&[
            "simulation.rate=175",
            "measurement.record_rate=1000",
            "measurement.anti_alias=80",
        ]);
        let (raw, _) = run(&["simulation.rate=1000"]);
        let channels = ["b1_acc1_mps2", "b2_acc2_mps2"];
        let signals: Vec<Vec<f64>> = channels.iter().map(|c| raw.column(c).unwrap()).collect();
        let refs: Vec<&[f64]> = signals.iter().map(|s| s.as_slice()).collect();
        let n = measured.rows();
        let out = record_through_chain(&spec, 1000.0, 175.0, n, &refs);
        for (c, o) in crate::testing::zip_eq(&channels, &out) {
            let m = measured.column(c).unwrap();
            let scale = m.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            for (a, b) in crate::testing::zip_eq(o, &m) {
                assert!((a - b).abs() <= 1e-12 * scale, "{c}: {a} vs {b}");
            }
        }
    }
}

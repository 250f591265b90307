//! Periodic modal motion given by its harmonics: the analytic truth the estimators are checked
//! against, and the input of the robustness evaluation.

use num_complex::Complex64;

use crate::sensor::SensorArray;

/// Modal coordinates periodic in the azimuth `ψ = Ω t + ψ0`:
/// `q_j(ψ) = Re Σ_{n=0..H} c_{j,n} e^{jnψ}` — so `c_{j,n} = q^c_{j,n} − j q^s_{j,n}` for
/// `q_j = Σ_n (q^c cos nψ + q^s sin nψ)`, the harmonic convention of the whole crate
/// (docs/model.md §3.3; `a_n = D(jnΩ) q_n`).
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicMotion {
    /// Rotor speed `Ω`, rad/s.
    pub rotor_speed: f64,
    /// Azimuth at `t = 0`, rad.
    pub azimuth0: f64,
    /// `harmonics[j][n] = c_{j,n}` for mode `j` and harmonic `n = 0..`; `c_{j,0}` should be real.
    pub harmonics: Vec<Vec<Complex64>>,
}

impl PeriodicMotion {
    /// Number of modes.
    pub fn modes(&self) -> usize {
        self.harmonics.len()
    }

    /// Azimuth `ψ = Ω t + ψ0` at time `t` (s).
    pub fn azimuth(&self, t: f64) -> f64 {
        self.rotor_speed * t + self.azimuth0
    }

    /// `q`, `q̇` (1/s) and `q̈` (1/s²) of every mode at time `t` (s), written into the slices.
    ///
    /// # Panics
    /// If a slice is not one per mode.
    #[track_caller]
    pub fn state(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let n = self.modes();
        assert!(
            q.len() == n && qd.len() == n && qdd.len() == n,
            "one value per mode"
        );
        let psi = self.azimuth(t);
        let w = self.rotor_speed;
        for j in 0..n {
            let (mut a, mut b, mut c) = (0.0, 0.0, 0.0);
            for (h, cn) in self.harmonics[j].iter().enumerate() {
                let hf = h as f64;
                let e = cn * Complex64::from_polar(1.0, hf * psi);
                a += e.re;
                b += (e * Complex64::new(0.0, hf * w)).re;
                c += -(hf * w) * (hf * w) * e.re;
            }
            q[j] = a;
            qd[j] = b;
            qdd[j] = c;
        }
    }

    /// Sample the record: `(azimuth[k], channels[i][k], q[j][k], qd[j][k])` at `t_k = k/fs` for
    /// `samples` samples, accelerations from `array` (which must model every mode of the motion).
    ///
    /// # Panics
    /// If `array` has fewer modes than the motion.
    #[track_caller]
    pub fn sample(&self, array: &SensorArray, sample_rate: f64, samples: usize) -> SampledMotion {
        let n = self.modes();
        assert!(
            array.mode_count() >= n,
            "the array must model every mode of the motion"
        );
        let m = array.mode_count();
        let (mut q, mut qd, mut qdd) = (vec![0.0; m], vec![0.0; m], vec![0.0; m]);
        let mut a = vec![0.0; array.sensor_count()];
        let mut out = SampledMotion {
            azimuth: Vec::with_capacity(samples),
            channels: vec![Vec::with_capacity(samples); array.sensor_count()],
            position: vec![Vec::with_capacity(samples); n],
            velocity: vec![Vec::with_capacity(samples); n],
        };
        for k in 0..samples {
            let t = k as f64 / sample_rate;
            self.state(t, &mut q[..n], &mut qd[..n], &mut qdd[..n]);
            array.accelerations(&q, &qdd, &mut a);
            out.azimuth.push(self.azimuth(t));
            for (c, v) in out.channels.iter_mut().zip(&a) {
                c.push(*v);
            }
            for j in 0..n {
                out.position[j].push(q[j]);
                out.velocity[j].push(qd[j]);
            }
        }
        out
    }
}

/// A sampled [`PeriodicMotion`]: azimuth, sensor channels and the true modal states.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledMotion {
    /// Unwrapped azimuth, rad.
    pub azimuth: Vec<f64>,
    /// `channels[i][k]`, m/s².
    pub channels: Vec<Vec<f64>>,
    /// True `q_j`.
    pub position: Vec<Vec<f64>>,
    /// True `q̇_j`, 1/s.
    pub velocity: Vec<Vec<f64>>,
}

impl SampledMotion {
    /// Channels as slices, for [`crate::estimate::estimate_batch`].
    pub fn channel_slices(&self) -> Vec<&[f64]> {
        self.channels.iter().map(|c| c.as_slice()).collect()
    }
}

//! McKillip's kinematic observer (docs/model.md §3.1; thesis §3.3.1): two or more sensors per mode.
//!
//! Per sample the "measured" modal positions and accelerations are
//! `[q_1, q̈_1, …, q_K, q̈_K]_m = M⁺ a`, with `M` the modal sensitivity matrix
//! ([`SensorArray::sensitivity_matrix`]) and `M⁺` its pseudo-inverse (least squares with more
//! than 2K sensors), computed once at construction. Then per mode the two-state observer
//! `q̂˙ = v̂ + l1 (q_m − q̂)`, `v̂˙ = q̈_m + l2 (q_m − q̂)`, i.e.
//! `ẋ = [[−l1, 1], [−l2, 0]] x + [[l1, 0], [l2, 1]] [q_m, q̈_m]ᵀ`, with steady-state response
//! `q̂ = ((l1 s + l2) q_m + q̈_m) / (s² + l1 s + l2)` (= `q` when `q̈_m = s² q_m`).
//! Gains (in time `t`): given per rev (time `ψ`; `l1 Ω`, `l2 Ω²` in `t`) — the thesis's `(3, 4)`
//! and `(30, 10)` — or given in 1/s and 1/s², or the steady-state Kalman gains of the double
//! integrator with acceleration-noise intensity `Q` and position-noise intensity `Rv`,
//! `l1 = √2 (Q/Rv)^{1/4}`, `l2 = (Q/Rv)^{1/2}`.
//!
//! Discretisation: exact, by the matrix exponential of the 2×2 observer with the measured
//! `(q_m, q̈_m)` as a first-order-hold input by default (exact when they are linear between
//! samples; for a sinusoid at `ω` the error is `O((ωT)²)`, reported per harmonic).
//! Sample-rate rule as for the inverse filter: at least `min_samples_per_period` samples per
//! period of `max(H Ω, max |observer pole|)`.

use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::Serialize;

use super::stream::{
    BadSamplePolicy, Estimator, Guarded, ModalEstimate, SampleGuard, StreamDiagnostics,
};
use super::EstimateError;
use crate::blade::BladeModes;
use crate::lti::{discretise, DiscreteStateSpace, Discretisation, StateSpace};
use crate::sensor::SensorArray;

/// Observer gains, one `(l1, l2)` per estimated mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum ObserverGains {
    /// Per rev (time `ψ`): `(l1, l2)` dimensionless.
    PerRev(Vec<(f64, f64)>),
    /// In time `t`: `l1` in 1/s, `l2` in 1/s².
    Time(Vec<(f64, f64)>),
    /// Steady-state Kalman gains from noise intensities per mode: acceleration noise `Q`
    /// (1/s⁴·s = (1/s²)²/Hz) and position noise `Rv` (1/Hz), only their ratio matters.
    Kalman {
        /// `Q_j`.
        acceleration_noise: Vec<f64>,
        /// `Rv_j`.
        position_noise: Vec<f64>,
    },
}

impl ObserverGains {
    /// The thesis's gains (§3.3.1): `(3, 4)` per rev for mode 1, `(30, 10)` for mode 2.
    pub fn thesis() -> Self {
        ObserverGains::PerRev(vec![(3.0, 4.0), (30.0, 10.0)])
    }
    /// Steady-state Kalman gains of the double integrator, `l1 = √2 (Q/Rv)^{1/4}`,
    /// `l2 = (Q/Rv)^{1/2}` (docs/model.md §3.1), in time `t`.
    pub fn kalman(q: f64, rv: f64) -> (f64, f64) {
        let r = q / rv;
        (std::f64::consts::SQRT_2 * r.powf(0.25), r.sqrt())
    }
    fn in_time(&self, k: usize, omega: f64) -> Result<Vec<(f64, f64)>, EstimateError> {
        let g: Vec<(f64, f64)> = match self {
            ObserverGains::PerRev(v) => v
                .iter()
                .map(|&(a, b)| (a * omega, b * omega * omega))
                .collect(),
            ObserverGains::Time(v) => v.clone(),
            ObserverGains::Kalman {
                acceleration_noise,
                position_noise,
            } => {
                if acceleration_noise.len() != position_noise.len() {
                    return Err(EstimateError::Field {
                        field: "gains",
                        value: format!(
                            "{} and {} noise intensities",
                            acceleration_noise.len(),
                            position_noise.len()
                        ),
                        expected: "need one acceleration and one position noise intensity per mode"
                            .into(),
                    });
                }
                acceleration_noise
                    .iter()
                    .zip(position_noise)
                    .map(|(&q, &r)| ObserverGains::kalman(q, r))
                    .collect()
            }
        };
        if g.len() < k {
            return Err(EstimateError::Field {
                field: "gains",
                value: format!("{} pairs", g.len()),
                expected: format!("need one (l1, l2) pair per mode: {k}"),
            });
        }
        for &(l1, l2) in &g[..k] {
            if !(l1 > 0.0 && l2 > 0.0 && l1.is_finite() && l2.is_finite()) {
                return Err(EstimateError::Field {
                    field: "gains",
                    value: format!("({l1}, {l2})"),
                    expected: "must be positive and finite (a stable observer)".into(),
                });
            }
        }
        Ok(g[..k].to_vec())
    }
}

/// Specification of a kinematic observer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KinematicObserverSpec {
    /// Modes to estimate `K`.
    pub modes: usize,
    /// Sensor radii, m (at least 2K).
    pub stations: Vec<f64>,
    /// Gains.
    pub gains: ObserverGains,
    /// Harmonics `1..H` for the discretisation report and the sample-rate rule.
    pub harmonics: usize,
    /// Sample rate, Hz.
    pub sample_rate: f64,
    /// Discretisation of each mode's observer.
    pub discretisation: Discretisation,
    /// Samples per period of the fastest frequency of interest required.
    pub min_samples_per_period: f64,
    /// Bad-sample policy.
    pub policy: BadSamplePolicy,
}

impl KinematicObserverSpec {
    /// A specification with the defaults (first-order hold, 8 samples per period, default policy).
    pub fn new(
        modes: usize,
        stations: Vec<f64>,
        gains: ObserverGains,
        harmonics: usize,
        sample_rate: f64,
    ) -> Self {
        KinematicObserverSpec {
            modes,
            stations,
            gains,
            harmonics,
            sample_rate,
            discretisation: Discretisation::FirstOrderHold,
            min_samples_per_period: 8.0,
            policy: BadSamplePolicy::default(),
        }
    }

    /// Design on the (nominal) blade.
    pub fn design(&self, nominal: &BladeModes) -> Result<KinematicObserver, EstimateError> {
        let k = self.modes;
        if k == 0 {
            return Err(EstimateError::Field {
                field: "modes",
                value: "0".into(),
                expected: "must be at least 1".into(),
            });
        }
        if !(self.sample_rate > 0.0 && self.sample_rate.is_finite()) {
            return Err(EstimateError::Field {
                field: "sample_rate",
                value: format!("{} Hz", self.sample_rate),
                expected: "must be positive and finite".into(),
            });
        }
        crate::numerics::check_harmonics("harmonics", self.harmonics)?;
        let array = SensorArray::new(nominal, &self.stations)?;
        array.check_kinematic(k)?;
        let omega = array.rotor_speed();
        let gains = self.gains.in_time(k, omega)?;
        let pole = gains
            .iter()
            .map(|&(l1, l2)| observer_pole_magnitude(l1, l2))
            .fold(0.0, f64::max);
        let harmonic = self.harmonics as f64 * omega;
        let fastest = pole.max(harmonic);
        let required = self.min_samples_per_period * fastest / std::f64::consts::TAU;
        if self.sample_rate < required {
            return Err(EstimateError::SampleRateTooLow {
                sample_rate: self.sample_rate,
                required,
                frequency_hz: fastest / std::f64::consts::TAU,
                fastest: super::error::fastest_name(pole >= harmonic, "observer", self.harmonics),
                samples_per_period: self.min_samples_per_period,
                what: "the kinematic observer",
            });
        }
        let m = array.sensitivity_matrix(k);
        let pinv = m
            .clone()
            .svd(true, true)
            .pseudo_inverse(0.0)
            .expect("SVD computed with U and V");
        let t = 1.0 / self.sample_rate;
        let mut observers = Vec::with_capacity(k);
        for &(l1, l2) in &gains {
            let sys = observer_system(l1, l2);
            observers.push(discretise(&sys, t, self.discretisation)?);
        }
        let n = array.sensor_count();
        let flat = |m: &DMatrix<f64>| -> Vec<f64> {
            (0..m.nrows())
                .flat_map(|i| (0..m.ncols()).map(move |j| (i, j)))
                .map(|(i, j)| m[(i, j)])
                .collect()
        };
        let coeffs: Vec<[f64; 16]> = observers
            .iter()
            .map(|d| {
                let mut c = [0.0; 16];
                c[..4].copy_from_slice(&flat(&d.a));
                c[4..8].copy_from_slice(&flat(&d.b));
                c[8..12].copy_from_slice(&flat(&d.c));
                c[12..].copy_from_slice(&flat(&d.d));
                c
            })
            .collect();
        let slowest = gains
            .iter()
            .map(|&(l1, _)| l1 / 2.0)
            .fold(f64::INFINITY, f64::min);
        let settle = (5.0 / slowest * self.sample_rate).ceil() as usize;
        let mut obs = KinematicObserver {
            report: KinematicReport {
                modes: k,
                stations: array
                    .stations()
                    .iter()
                    .map(|x| x / array.radius())
                    .collect(),
                gains: gains.clone(),
                gains_per_rev: gains
                    .iter()
                    .map(|&(a, b)| (a / omega, b / (omega * omega)))
                    .collect(),
                condition_number: array.condition_number(k),
                condition_number_dimensional: array.condition_number_dimensional(k),
                discretisation_error: Vec::new(),
            },
            omega,
            gains,
            observers,
            k,
            n,
            pinv: flat(&pinv),
            coeffs,
            measured: vec![0.0; 2 * k],
            x: vec![0.0; 2 * k],
            guard: SampleGuard::new(self.policy, n, settle),
        };
        obs.report.discretisation_error = (1..=self.harmonics)
            .map(|h| {
                (0..k)
                    .map(|j| obs.discretisation_error(j, h as f64 * omega))
                    .fold(0.0, f64::max)
            })
            .collect();
        Ok(obs)
    }
}

fn observer_pole_magnitude(l1: f64, l2: f64) -> f64 {
    let disc = l1 * l1 - 4.0 * l2;
    if disc < 0.0 {
        l2.sqrt()
    } else {
        (l1 + disc.sqrt()) / 2.0
    }
}

/// The continuous observer of one mode: inputs `(q_m, q̈_m)`, outputs `(q̂, v̂)`.
fn observer_system(l1: f64, l2: f64) -> StateSpace {
    StateSpace::new(
        DMatrix::from_row_slice(2, 2, &[-l1, 1.0, -l2, 0.0]),
        DMatrix::from_row_slice(2, 2, &[l1, 0.0, l2, 1.0]),
        DMatrix::identity(2, 2),
        DMatrix::zeros(2, 2),
    )
    .expect("2×2 observer")
}

/// Design report of a kinematic observer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KinematicReport {
    /// Modes estimated.
    pub modes: usize,
    /// Stations, radius fractions.
    pub stations: Vec<f64>,
    /// `(l1, l2)` per mode in time `t` (1/s, 1/s²).
    pub gains: Vec<(f64, f64)>,
    /// `(l1, l2)` per mode per rev.
    pub gains_per_rev: Vec<(f64, f64)>,
    /// Condition number of the non-dimensional sensitivity matrix (docs/model.md §3.1).
    pub condition_number: f64,
    /// Condition number of the SI sensitivity matrix (depends on the unit of time).
    pub condition_number_dimensional: f64,
    /// Largest over modes of `|G_d(e^{jnΩT}) − G(jnΩ)|/|G(jnΩ)|` (position from `(q_m, q̈_m)`
    /// consistent with a harmonic) at harmonics `1..H`.
    pub discretisation_error: Vec<f64>,
}

/// A designed kinematic observer (implements [`Estimator`]).
#[derive(Debug, Clone)]
pub struct KinematicObserver {
    report: KinematicReport,
    omega: f64,
    gains: Vec<(f64, f64)>,
    observers: Vec<DiscreteStateSpace>,
    k: usize,
    n: usize,
    pinv: Vec<f64>,
    /// Per mode: a (2×2), b (2×2), c (2×2), d (2×2), row-major.
    coeffs: Vec<[f64; 16]>,
    measured: Vec<f64>,
    x: Vec<f64>,
    guard: SampleGuard,
}

impl KinematicObserver {
    /// The design report.
    pub fn report(&self) -> &KinematicReport {
        &self.report
    }
    /// The gains in time `t`.
    pub fn gains(&self) -> &[(f64, f64)] {
        &self.gains
    }
    /// The last measured `[q_1, q̈_1, …]_m = M⁺ a`.
    pub fn measured(&self) -> &[f64] {
        &self.measured
    }
    /// Steady-state response of mode `j`'s analog observer from `(q_m, q̈_m)` to `q̂` at `ω` (rad/s):
    /// `[(l1 s + l2), 1] / (s² + l1 s + l2)`.
    pub fn continuous_response(&self, j: usize, omega: f64) -> [Complex64; 2] {
        let (l1, l2) = self.gains[j];
        let s = Complex64::new(0.0, omega);
        let den = s * s + l1 * s + l2;
        [(l1 * s + l2) / den, 1.0 / den]
    }
    /// The same for the digital observer.
    pub fn discrete_response(&self, j: usize, omega: f64) -> [Complex64; 2] {
        let h = self.observers[j].frequency_response(omega);
        [h[(0, 0)], h[(0, 1)]]
    }
    /// Relative discretisation error of mode `j`'s observer for a consistent harmonic input
    /// (`q̈_m = −ω² q_m`) at `ω` rad/s.
    pub fn discretisation_error(&self, j: usize, omega: f64) -> f64 {
        let c = self.continuous_response(j, omega);
        let d = self.discrete_response(j, omega);
        let w2 = omega * omega;
        let gc = c[0] - c[1] * w2;
        let gd = d[0] - d[1] * w2;
        (gd - gc).norm() / gc.norm()
    }
    /// Rotor speed, rad/s.
    pub fn rotor_speed(&self) -> f64 {
        self.omega
    }
}

impl Estimator for KinematicObserver {
    fn modes(&self) -> usize {
        self.k
    }
    fn sensors(&self) -> usize {
        self.n
    }
    #[track_caller]
    fn step(&mut self, accelerations: &[f64], azimuth: f64, out: &mut ModalEstimate) {
        self.guarded_step(accelerations, azimuth, out);
    }
    fn reset(&mut self) {
        self.guarded_reset();
    }
    fn diagnostics(&self) -> &StreamDiagnostics {
        &self.guard.diagnostics
    }
}

impl Guarded for KinematicObserver {
    fn guard_mut(&mut self) -> &mut SampleGuard {
        &mut self.guard
    }
    fn advance(&mut self, _azimuth: f64, out: &mut ModalEstimate) {
        let n = self.n;
        for (r, m) in self.measured.iter_mut().enumerate() {
            *m = crate::lti::dot(&self.pinv[r * n..(r + 1) * n], &self.guard.clean);
        }
        for j in 0..self.k {
            let c = &self.coeffs[j];
            let (u0, u1) = (self.measured[2 * j], self.measured[2 * j + 1]);
            let (x0, x1) = (self.x[2 * j], self.x[2 * j + 1]);
            out.position[j] = c[8] * x0 + c[9] * x1 + c[12] * u0 + c[13] * u1;
            out.velocity[j] = c[10] * x0 + c[11] * x1 + c[14] * u0 + c[15] * u1;
            self.x[2 * j] = c[0] * x0 + c[1] * x1 + c[4] * u0 + c[5] * u1;
            self.x[2 * j + 1] = c[2] * x0 + c[3] * x1 + c[6] * u0 + c[7] * u1;
        }
    }
    fn clear_filter(&mut self) {
        self.x.fill(0.0);
    }
}

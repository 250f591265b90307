//! What a blade-mounted accelerometer measures (docs/model.md §2) and the matrices built from it:
//! the modal sensitivity matrix of the kinematic observer (§3.1) and the sensor polynomial
//! matrix `D(s)` of the inverse-model filter (§3.2).

use nalgebra::DMatrix;
use num_complex::Complex64;

use super::SensorError;
use crate::blade::BladeModes;

/// Accelerometers at stations `x_i` on a blade whose modes are known at one rotor speed.
///
/// With `z = R Σ_j η_j q_j`, the sensor normal to the blade at radius `x` reads
/// `a(x, t) = R Σ_j [η_j(x) q̈_j + x Ω² η_j'(x) q_j]` (docs/model.md §2): an inertial part and the
/// centrifugal acceleration along the tilted sensitive axis. Both coefficient matrices are
/// computed once here:
/// `inertial[i, j] = R η_j(x_i)` (m) and `centrifugal[i, j] = R x_i Ω² η_j'(x_i)` (m/s²), so that
/// `a = inertial · q̈ + centrifugal · q` and `D(s) = inertial s² + centrifugal`.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorArray {
    stations: Vec<f64>,
    radius: f64,
    rotor_speed: f64,
    inertial: DMatrix<f64>,
    centrifugal: DMatrix<f64>,
}

impl SensorArray {
    /// Sensors at radii `stations` (m, from the rotation axis) on a blade with `modes`.
    /// Every station must lie on the blade, `e < x ≤ R`.
    pub fn new(modes: &BladeModes, stations: &[f64]) -> Result<SensorArray, SensorError> {
        if stations.is_empty() {
            return Err(SensorError::NoSensors);
        }
        let (r, e, omega) = (modes.radius, modes.root, modes.rotor_speed);
        for (i, &x) in stations.iter().enumerate() {
            if !(x > e && x <= r * (1.0 + 1e-12)) {
                return Err(SensorError::OffBlade {
                    index: i + 1,
                    station: x,
                    fraction: x / r,
                    root: e,
                    radius: r,
                });
            }
        }
        let n = modes.count();
        let inertial = DMatrix::from_fn(stations.len(), n, |i, j| {
            r * modes.modes[j].shape.value(stations[i])
        });
        let centrifugal = DMatrix::from_fn(stations.len(), n, |i, j| {
            r * stations[i] * omega * omega * modes.modes[j].shape.slope(stations[i])
        });
        Ok(SensorArray {
            stations: stations.to_vec(),
            radius: r,
            rotor_speed: omega,
            inertial,
            centrifugal,
        })
    }

    /// Stations `x_i`, m.
    pub fn stations(&self) -> &[f64] {
        &self.stations
    }
    /// Number of sensors.
    pub fn sensor_count(&self) -> usize {
        self.stations.len()
    }
    /// Number of modes in the model.
    pub fn mode_count(&self) -> usize {
        self.inertial.ncols()
    }
    /// Rotor speed `Ω` the matrices hold at, rad/s.
    pub fn rotor_speed(&self) -> f64 {
        self.rotor_speed
    }
    /// Rotor radius `R`, m.
    pub fn radius(&self) -> f64 {
        self.radius
    }
    /// `R η_j(x_i)`, m (rows sensors, columns modes).
    pub fn inertial(&self) -> &DMatrix<f64> {
        &self.inertial
    }
    /// `R x_i Ω² η_j'(x_i)`, m/s².
    pub fn centrifugal(&self) -> &DMatrix<f64> {
        &self.centrifugal
    }

    /// Accelerations (m/s²) at every sensor for modal coordinates `q` and their second time
    /// derivatives `qdd` (1/s²), written into `out`: `a_i = Σ_j inertial[i,j] q̈_j + centrifugal[i,j] q_j`.
    ///
    /// # Panics
    /// If `q` or `qdd` does not have one entry per mode, or `out` one per sensor.
    #[track_caller]
    pub fn accelerations(&self, q: &[f64], qdd: &[f64], out: &mut [f64]) {
        let n = self.mode_count();
        assert!(
            q.len() == n && qdd.len() == n,
            "need {n} modal coordinates and accelerations"
        );
        assert_eq!(out.len(), self.sensor_count(), "need one output per sensor");
        for (i, a) in out.iter_mut().enumerate() {
            let mut sum = 0.0;
            for j in 0..n {
                sum += self.inertial[(i, j)] * qdd[j] + self.centrifugal[(i, j)] * q[j];
            }
            *a = sum;
        }
    }

    /// Characteristic parameter `Ω_j(x_i)² = x_i Ω² η_j'(x_i) / η_j(x_i)`, rad²/s² (docs/model.md §2):
    /// in the Laplace domain sensor `i` sees mode `j` through `R η_j(x_i) (s² + Ω_j(x_i)²)`.
    /// Negative when `η` and `η'` have opposite signs; infinite at a node of the mode.
    pub fn characteristic_parameter_squared(&self, i: usize, j: usize) -> f64 {
        self.centrifugal[(i, j)] / self.inertial[(i, j)]
    }

    /// Characteristic frequency per rev, `Ω_j(x_i)/Ω`, with the sign of `Ω_j(x_i)²`: a negative
    /// value `−w` means `Ω_j(x_i)² = −(wΩ)²` (roots of `s² + Ω_j²` on the real axis).
    pub fn characteristic_frequency_per_rev(&self, i: usize, j: usize) -> f64 {
        let w2 =
            self.characteristic_parameter_squared(i, j) / (self.rotor_speed * self.rotor_speed);
        w2.signum() * w2.abs().sqrt()
    }

    /// The modal sensitivity matrix `M` of the kinematic observer (docs/model.md §3.1) for the first
    /// `modes` modes: columns `[q_1, q̈_1, …, q_K, q̈_K]`, row `i` holding `R x_i Ω² η_j'(x_i)` (m/s²)
    /// and `R η_j(x_i)` (m), so that `a = M [q_1, q̈_1, …]ᵀ` in SI.
    ///
    /// # Panics
    /// If `modes` exceeds the modes of the model.
    #[track_caller]
    pub fn sensitivity_matrix(&self, modes: usize) -> DMatrix<f64> {
        assert!(
            modes <= self.mode_count(),
            "{modes} modes requested, the model has {}",
            self.mode_count()
        );
        DMatrix::from_fn(self.sensor_count(), 2 * modes, |i, c| {
            let j = c / 2;
            if c % 2 == 0 {
                self.centrifugal[(i, j)]
            } else {
                self.inertial[(i, j)]
            }
        })
    }

    /// The non-dimensional sensitivity matrix: accelerations over `Ω²R`, time `ψ = Ωt`, rows
    /// `[r̄ dη_j/dr̄, η_j]` with `r̄ = x/R` (docs/model.md §3.1). This is the form whose condition number
    /// rotorstate reports, since the dimensional one depends on the units of time.
    ///
    /// # Panics
    /// If `modes` exceeds the modes of the model.
    #[track_caller]
    pub fn sensitivity_matrix_nondimensional(&self, modes: usize) -> DMatrix<f64> {
        let w2 = self.rotor_speed * self.rotor_speed;
        let mut m = self.sensitivity_matrix(modes);
        for c in 0..2 * modes {
            // centrifugal / (Ω² R) = x η' = r̄ dη/dr̄; inertial / R = η.
            let scale = if c % 2 == 0 {
                1.0 / (w2 * self.radius)
            } else {
                1.0 / self.radius
            };
            for i in 0..self.sensor_count() {
                m[(i, c)] *= scale;
            }
        }
        m
    }

    /// Condition number `σ_max/σ_min` of the non-dimensional sensitivity matrix for `modes` modes
    /// (2-norm; infinite when singular or when there are fewer sensors than columns).
    pub fn condition_number(&self, modes: usize) -> f64 {
        condition_number(&self.sensitivity_matrix_nondimensional(modes))
    }

    /// Condition number of the dimensional (SI) sensitivity matrix; depends on the unit of time.
    pub fn condition_number_dimensional(&self, modes: usize) -> f64 {
        condition_number(&self.sensitivity_matrix(modes))
    }

    /// The sensor polynomial matrix `D(s)` for the modes `modes` (a range of mode indices from 0):
    /// `[D(s)]_{ij} = R η_j(x_i) (s² + Ω_j(x_i)²) = inertial[i,j] s² + centrifugal[i,j]`, with `s`
    /// in rad/s (docs/model.md §3.2). Rows are the sensors.
    pub fn polynomial_matrix(
        &self,
        s: Complex64,
        modes: std::ops::Range<usize>,
    ) -> DMatrix<Complex64> {
        let s2 = s * s;
        DMatrix::from_fn(self.sensor_count(), modes.len(), |i, c| {
            let j = modes.start + c;
            s2 * self.inertial[(i, j)] + self.centrifugal[(i, j)]
        })
    }

    /// Check that the sensors can separate `modes` modes with the kinematic arrangement (two per
    /// mode): enough sensors and a non-singular sensitivity matrix.
    pub fn check_kinematic(&self, modes: usize) -> Result<(), SensorError> {
        if modes > self.mode_count() {
            return Err(SensorError::TooFewModes {
                requested: modes,
                available: self.mode_count(),
            });
        }
        if self.sensor_count() < 2 * modes {
            return Err(SensorError::TooFewSensors {
                method: "the kinematic observer",
                needed: 2 * modes,
                modes,
                given: self.sensor_count(),
            });
        }
        let c = self.condition_number(modes);
        if !(c < 1e10) {
            return Err(SensorError::Singular {
                stations: self.stations_text(),
                condition_number: c,
            });
        }
        Ok(())
    }

    /// The modes `modes` asked of [`SensorArray::sensitivity_report`], or its default
    /// ([`SensorArray::default_kinematic_modes`]) when none are asked; it must be 1 to the
    /// blade's modes.
    ///
    /// # Errors
    /// [`ConfigError::Field`](crate::config::ConfigError::Field) `modes` outside that range.
    pub fn report_modes(&self, modes: Option<usize>) -> Result<usize, crate::config::ConfigError> {
        let k = modes.unwrap_or_else(|| self.default_kinematic_modes());
        let n = self.mode_count();
        if k == 0 || k > n {
            // The count as given, every digit.
            return Err(crate::config::ConfigError::Field {
                field: "modes".into(),
                value: k.to_string(),
                expected: format!("must be between 1 and the blade's {n} modes"),
            });
        }
        Ok(k)
    }

    /// The kinematic observer's default number of modes: as many as the sensors can separate
    /// (two sensors per mode, docs/model.md §3.1), at least 1 and at most the blade's modes.
    pub fn default_kinematic_modes(&self) -> usize {
        (self.sensor_count() / 2).clamp(1, self.mode_count().max(1))
    }

    /// The sensitivity matrices of the first `modes` modes (both forms, as rows), their
    /// condition numbers, and the characteristic frequency of every sensor and mode
    /// (docs/model.md §2, §3.1).
    ///
    /// # Panics
    /// If `modes` exceeds the modes of the model.
    #[track_caller]
    pub fn sensitivity_report(&self, modes: usize) -> SensitivityReport {
        let rows = |m: DMatrix<f64>| -> Vec<Vec<f64>> {
            (0..m.nrows())
                .map(|i| m.row(i).iter().copied().collect())
                .collect()
        };
        SensitivityReport {
            modes,
            characteristic_frequency_per_rev: (0..self.sensor_count())
                .map(|i| {
                    (0..self.mode_count())
                        .map(|j| self.characteristic_frequency_per_rev(i, j))
                        .collect()
                })
                .collect(),
            matrix: rows(self.sensitivity_matrix_nondimensional(modes)),
            matrix_dimensional: rows(self.sensitivity_matrix(modes)),
            condition_number: self.condition_number(modes),
            condition_number_dimensional: self.condition_number_dimensional(modes),
        }
    }

    /// Stations as radius fractions, `[0.100, 0.900] R`.
    pub fn stations_text(&self) -> String {
        let s: Vec<String> = self
            .stations
            .iter()
            .map(|x| format!("{:.3}", x / self.radius))
            .collect();
        format!("[{}] R", s.join(", "))
    }
}

/// What a sensor set sees of the first `modes` modes, from [`SensorArray::sensitivity_report`].
#[derive(Debug, Clone, PartialEq)]
pub struct SensitivityReport {
    /// Modes K in the matrices.
    pub modes: usize,
    /// `[i][j]`: `Ω_j(x_i)/Ω` of sensor `i` and mode `j` (every mode of the blade), with the
    /// sign of `Ω_j(x_i)²` ([`SensorArray::characteristic_frequency_per_rev`]).
    pub characteristic_frequency_per_rev: Vec<Vec<f64>>,
    /// The non-dimensional sensitivity matrix by rows, columns `[r̄ dη_j/dr̄, η_j]` per mode
    /// ([`SensorArray::sensitivity_matrix_nondimensional`]).
    pub matrix: Vec<Vec<f64>>,
    /// The dimensional (SI) matrix by rows, m/s² and m ([`SensorArray::sensitivity_matrix`]).
    pub matrix_dimensional: Vec<Vec<f64>>,
    /// Condition number of the non-dimensional matrix (infinite when singular or wide).
    pub condition_number: f64,
    /// Condition number of the dimensional matrix (depends on the unit of time).
    pub condition_number_dimensional: f64,
}

/// 2-norm condition number `σ_max/σ_min` by SVD; infinite when rank-deficient or wide.
pub fn condition_number(m: &DMatrix<f64>) -> f64 {
    if m.nrows() < m.ncols() || m.is_empty() {
        return f64::INFINITY;
    }
    let Some(svd) = crate::numerics::bounded_svd(m, false, false) else {
        return f64::INFINITY; // non-finite entries, or no convergence: nothing to separate
    };
    let sv = svd.singular_values;
    let max = sv.max();
    let min = sv.min();
    if min <= max * f64::EPSILON {
        f64::INFINITY
    } else {
        max / min
    }
}

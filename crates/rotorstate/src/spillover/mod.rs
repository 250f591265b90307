//! Spillover transfer matrices and bias at the harmonics (docs/model.md §4).
//!
//! With `a = D_K(s) q_K + D_S(s) q_S` (estimated modes `1..K`, spillover modes `K+1..N`, both
//! from the *true* sensor array), an estimator that inverts the sensor model is biased at
//! harmonic `n` by `b_n = T(jnΩ) q_{S,n}`:
//! - inverse arrangement (harmonic estimator, ideal inverse filter):
//!   `T = D_K(jnΩ)⁺ D_S(jnΩ)` (the inverse with K sensors);
//! - kinematic arrangement: `[b_q, b_q̈] = M⁺ D_S(jnΩ) q_S,n` (the spillover sensitivity
//!   `M_S [q_S; q̈_S] = D_S(jnΩ) q_S` at a harmonic); the position rows are `T`. Through the
//!   observer the bias of `q̂` is `G_q(jnΩ) b_q + G_q̈(jnΩ) b_q̈` per mode.
//! - the *designed* inverse filter: `T = F(jnΩ, α) D_S(jnΩ)` (analog) or with the digital
//!   response `F_d(e^{jnΩT})`.
//!
//! Spillover amplitudes `q̄_{S,n}` are supplied by the user (from a simulation); with none,
//! the worst-case gain of estimated mode `j` at harmonic `n` for unit amplitudes of every
//! spillover mode (any phases) is `Σ_s |T_js|`, reported as `gain`.

use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::Serialize;
use thiserror::Error;

use crate::estimate::{ComplexValue, InverseFilter, KinematicObserver};
use crate::sensor::{SensorArray, SensorError};

mod measured;
pub use measured::{amplitudes_from_record, gain_along_span, MeasuredAmplitudes};

/// Why a spillover matrix cannot be computed.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SpilloverError {
    /// The sensor set is unusable.
    #[error(transparent)]
    Sensor(#[from] SensorError),
    /// `D_K(jnΩ)` is singular.
    #[error("D_K(jnΩ) of the sensors at {stations} is singular at harmonic {harmonic} (condition number {condition_number:.3e}): the spillover matrix is unbounded there")]
    Singular {
        /// Stations as radius fractions.
        stations: String,
        /// Harmonic.
        harmonic: usize,
        /// Condition number (may be infinite).
        condition_number: f64,
    },
    /// A count (harmonics, modes, blade) outside its range.
    #[error(transparent)]
    Count(#[from] crate::numerics::CountError),
    /// A record without a column the amplitudes need.
    #[error(transparent)]
    Record(#[from] crate::record::RecordError),
    /// A record too short to fit the amplitudes' harmonics.
    #[error(transparent)]
    Short(#[from] crate::numerics::ShortRecord),
    /// Amplitudes that do not fit the spillover modes and harmonics.
    #[error(
        "spillover amplitudes: need {modes} spillover modes × {harmonics} harmonics, got {given}"
    )]
    Amplitudes {
        /// Spillover modes `N − K`.
        modes: usize,
        /// Harmonics `H`.
        harmonics: usize,
        /// What was given, as text.
        given: String,
    },
}

/// `inverse` or `kinematic` ([`SpilloverArrangement::name`]); anything else is refused with
/// the names ([`crate::config::choice`]).
impl std::str::FromStr for SpilloverArrangement {
    type Err = crate::config::ConfigError;
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        crate::config::choice(text, &Self::NAMED)
    }
}

/// Which estimator's spillover.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum SpilloverArrangement {
    /// `T = D_K⁺ D_S`.
    Inverse,
    /// `T = [M⁺ D_S]_q` (position rows).
    Kinematic,
}

impl SpilloverArrangement {
    /// The name used on the command line and in reports: `inverse` or `kinematic`.
    pub fn name(self) -> &'static str {
        match self {
            SpilloverArrangement::Inverse => "inverse",
            SpilloverArrangement::Kinematic => "kinematic",
        }
    }

    /// Both arrangements, by [`SpilloverArrangement::name`].
    const NAMED: [(&'static str, SpilloverArrangement); 2] = [
        ("inverse", SpilloverArrangement::Inverse),
        ("kinematic", SpilloverArrangement::Kinematic),
    ];

    /// The modes K that `sensors` accelerometers estimate: one sensor per mode for the inverse
    /// filter (docs/model.md §3.2), two for the kinematic observer (§3.1).
    pub fn modes_for(self, sensors: usize) -> usize {
        match self {
            SpilloverArrangement::Inverse => sensors,
            SpilloverArrangement::Kinematic => sensors / 2,
        }
    }
}

fn pinv_c(m: &DMatrix<Complex64>) -> Option<(DMatrix<Complex64>, f64)> {
    let svd = crate::numerics::bounded_svd(m, true, true)?;
    let sv = &svd.singular_values;
    let cond = sv.max() / sv.min();
    if !(cond < 1e12) {
        return None;
    }
    svd.pseudo_inverse(0.0).ok().map(|p| (p, cond))
}

/// `D_S(jnΩ)` of the true array for spillover modes `K..N`.
pub fn spillover_polynomial(array: &SensorArray, k: usize, n: usize) -> DMatrix<Complex64> {
    let w = n as f64 * array.rotor_speed();
    array.polynomial_matrix(Complex64::new(0.0, w), k..array.mode_count())
}

/// Inverse arrangement: `T(jnΩ) = D_K(jnΩ)⁺ D_S(jnΩ)` (K × (N − K)), docs/model.md §4.
pub fn inverse_spillover_matrix(
    array: &SensorArray,
    k: usize,
    n: usize,
) -> Result<DMatrix<Complex64>, SpilloverError> {
    if array.sensor_count() < k {
        return Err(SensorError::TooFewSensors {
            method: "the inverse arrangement",
            needed: k,
            modes: k,
            given: array.sensor_count(),
        }
        .into());
    }
    let w = n as f64 * array.rotor_speed();
    let dk = array.polynomial_matrix(Complex64::new(0.0, w), 0..k);
    let (p, _) = pinv_c(&dk).ok_or_else(|| SpilloverError::Singular {
        stations: array.stations_text(),
        harmonic: n,
        condition_number: f64::INFINITY,
    })?;
    Ok(p * spillover_polynomial(array, k, n))
}

/// Kinematic arrangement: `M⁺ D_S(jnΩ)` (2K × (N − K), rows `[q_1, q̈_1, …]`), docs/model.md §4.
pub fn kinematic_measured_spillover(
    array: &SensorArray,
    k: usize,
    n: usize,
) -> Result<DMatrix<Complex64>, SpilloverError> {
    array.check_kinematic(k)?;
    let pinv = crate::numerics::bounded_svd(&array.sensitivity_matrix(k), true, true)
        .ok_or_else(|| SpilloverError::Singular {
            stations: array.stations_text(),
            harmonic: n,
            condition_number: f64::NAN,
        })?
        .pseudo_inverse(0.0)
        .expect("U and V computed");
    Ok(pinv.map(|v| Complex64::new(v, 0.0)) * spillover_polynomial(array, k, n))
}

/// Kinematic arrangement, positions: `T = [M⁺ D_S(jnΩ)]_q` (K × (N − K)).
pub fn kinematic_spillover_matrix(
    array: &SensorArray,
    k: usize,
    n: usize,
) -> Result<DMatrix<Complex64>, SpilloverError> {
    let full = kinematic_measured_spillover(array, k, n)?;
    Ok(DMatrix::from_fn(k, full.ncols(), |j, s| full[(2 * j, s)]))
}

/// Through the digital kinematic observer: bias of `q̂_j` per unit spillover amplitude,
/// `G_q,d(e^{jnΩT}) [M⁺D_S]_{q_j} + G_q̈,d(e^{jnΩT}) [M⁺D_S]_{q̈_j}`.
pub fn observer_spillover_matrix(
    observer: &KinematicObserver,
    true_array: &SensorArray,
    n: usize,
) -> Result<DMatrix<Complex64>, SpilloverError> {
    let k = observer.report().modes;
    let full = kinematic_measured_spillover(true_array, k, n)?;
    let w = n as f64 * true_array.rotor_speed();
    Ok(DMatrix::from_fn(k, full.ncols(), |j, s| {
        let g = observer.discrete_response(j, w);
        g[0] * full[(2 * j, s)] + g[1] * full[(2 * j + 1, s)]
    }))
}

/// The designed inverse filter on the true array: `F(jnΩ, α) D_S(jnΩ)` (analog, `digital =
/// false`) or `F_d(e^{jnΩT}) D_S(jnΩ)` (the filter actually run), K × (N − K).
pub fn filter_spillover_matrix(
    filter: &InverseFilter,
    true_array: &SensorArray,
    n: usize,
    digital: bool,
) -> DMatrix<Complex64> {
    let k = filter.report().modes;
    let w = n as f64 * true_array.rotor_speed();
    let f = if digital {
        filter.discrete_response(w)
    } else {
        filter.continuous_response(w)
    };
    f.rows(0, k).into_owned() * spillover_polynomial(true_array, k, n)
}

/// `b = T q_S`.
///
/// # Panics
/// If `q_s` does not have one amplitude per spillover mode.
#[track_caller]
pub fn bias(t: &DMatrix<Complex64>, q_s: &[Complex64]) -> Vec<Complex64> {
    assert_eq!(q_s.len(), t.ncols(), "one amplitude per spillover mode");
    (0..t.nrows())
        .map(|j| (0..t.ncols()).map(|s| t[(j, s)] * q_s[s]).sum())
        .collect()
}

/// Spillover at one harmonic.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HarmonicSpillover {
    /// Harmonic `n`.
    pub harmonic: usize,
    /// Worst-case gain per estimated mode, `Σ_s |T_js|`.
    pub gain: Vec<f64>,
    /// `T_js` (estimated mode j, spillover mode s).
    pub matrix: Vec<Vec<ComplexValue>>,
    /// Bias per estimated mode for the supplied amplitudes (absent without amplitudes).
    pub bias: Option<Vec<ComplexValue>>,
}

/// Spillover report over harmonics `1..H` (serialisable for the CLI's `spillover --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpilloverReport {
    /// Arrangement analysed.
    pub arrangement: SpilloverArrangement,
    /// Stations, radius fractions.
    pub stations: Vec<f64>,
    /// Estimated modes K.
    pub modes: usize,
    /// Spillover modes N − K.
    pub spillover_modes: usize,
    /// Per harmonic.
    pub harmonics: Vec<HarmonicSpillover>,
    /// `J = Σ_n ‖b_n‖²` with the amplitudes (or `Σ_n Σ_j gain²` without), docs/model.md §4.
    pub objective: f64,
}

/// Spillover of an arrangement over harmonics `1..=h`; `amplitudes[s][n − 1]` is `q̄_{S,n}` of
/// spillover mode `s` (optional).
///
/// # Errors
/// [`SpilloverError::Count`] for `h` outside `1..=`[`crate::numerics::MAX_HARMONICS`] or `k`
/// outside `1..N` (at least one mode must spill over); [`SpilloverError::Amplitudes`],
/// [`SpilloverError::Singular`], [`SpilloverError::Sensor`].
pub fn spillover_report(
    array: &SensorArray,
    k: usize,
    arrangement: SpilloverArrangement,
    h: usize,
    amplitudes: Option<&[Vec<Complex64>]>,
) -> Result<SpilloverReport, SpilloverError> {
    crate::numerics::check_harmonics("harmonics", h)?;
    crate::numerics::check_count("modes", k, 1, array.mode_count().saturating_sub(1)).map_err(
        |mut e| {
            e.why = format!(
                ": the blade model has {} modes and at least one must spill over",
                array.mode_count()
            );
            e
        },
    )?;
    let s = array.mode_count() - k;
    if let Some(a) = amplitudes {
        if a.len() != s || a.iter().any(|v| v.len() != h) {
            return Err(SpilloverError::Amplitudes {
                modes: s,
                harmonics: h,
                given: format!(
                    "{} modes × {:?} harmonics",
                    a.len(),
                    a.iter().map(|v| v.len()).collect::<Vec<_>>()
                ),
            });
        }
    }
    let mut objective = 0.0;
    let mut out = Vec::with_capacity(h);
    for n in 1..=h {
        let t = match arrangement {
            SpilloverArrangement::Inverse => inverse_spillover_matrix(array, k, n)?,
            SpilloverArrangement::Kinematic => kinematic_spillover_matrix(array, k, n)?,
        };
        let gain: Vec<f64> = (0..k)
            .map(|j| (0..s).map(|c| t[(j, c)].norm()).sum())
            .collect();
        let b = amplitudes.map(|a| {
            let q: Vec<Complex64> = a.iter().map(|v| v[n - 1]).collect();
            bias(&t, &q)
        });
        objective += match &b {
            Some(b) => b.iter().map(|v| v.norm_sqr()).sum::<f64>(),
            None => gain.iter().map(|g| g * g).sum::<f64>(),
        };
        out.push(HarmonicSpillover {
            harmonic: n,
            gain,
            matrix: (0..k)
                .map(|j| (0..s).map(|c| t[(j, c)].into()).collect())
                .collect(),
            bias: b.map(|v| v.into_iter().map(Into::into).collect()),
        });
    }
    Ok(SpilloverReport {
        arrangement,
        stations: array
            .stations()
            .iter()
            .map(|x| x / array.radius())
            .collect(),
        modes: k,
        spillover_modes: s,
        harmonics: out,
        objective,
    })
}

#[cfg(test)]
mod tests;

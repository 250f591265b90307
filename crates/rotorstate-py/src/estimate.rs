//! The estimators of docs/model.md §3 as Python objects: `InverseFilter`, `KinematicObserver`
//! and `HarmonicEstimator`, designed from a configuration by the core's specifications
//! (`InverseFilterSpec`, `KinematicObserverSpec`, `HarmonicEstimatorSpec`) and stepped through
//! the core's `Estimator` trait; and `estimate`, the pipeline of `rotorstate estimate`
//! (`EstimatorSpec::run`) on a table.
//!
//! `.step` takes one scan (one acceleration per sensor, m/s², and the azimuth, rad); `.run`
//! takes a batch (samples × sensors, read in place when C-contiguous float64) and steps the
//! same estimator sample after sample with the interpreter released, so a batch and the same
//! samples streamed give the same numbers bit for bit.

use num_complex::Complex64;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyComplex, PyDict};
use rotorstate::blade::BladeModes;
use rotorstate::config::units::{format_number, positive_at_most, toml_float};
use rotorstate::estimate::{
    AlphaSpec, Arrangement, ErrorMetric, Estimator, EstimatorSpec, HarmonicEstimatorSpec,
    InverseFilterSpec, KinematicObserverSpec, Method, MethodKind, ModalEstimate, ObserverGains,
    StreamDiagnostics,
};
use rotorstate::scenario::Setup;

use rotorstate_report::render::estimate::{output_metadata, EstimateSummary};

use crate::config::{speed_arg, Config, Context};
use crate::errors::{error, raise, Kind, OrRaise};
use crate::table::Table;

/// Largest degree of stability accepted for `alpha`, per rev (as the command line's `--alpha`).
const MAX_ALPHA_PER_REV: f64 = 1e3;

/// Largest sample rate, Hz (the simulator's and `design-filter --rate`'s limit).
const MAX_RATE: f64 = rotorstate::sim::params::MAX_RATE;

/// One of the core's named choices (`metric`, `method`), or an `EstimateError` naming the
/// argument.
pub(crate) fn named<T: std::str::FromStr<Err = rotorstate::config::ConfigError>>(
    what: &str,
    text: &str,
) -> PyResult<T> {
    text.parse::<T>().map_err(|e| {
        raise(
            Kind::Estimate,
            format!(
                "{what} = {text:?}: {}",
                rotorstate_report::render::one_line(&e)
            ),
        )
    })
}

/// Sensor stations given from Python as the command line's `--sensors`: radius fractions
/// (numbers) or lengths with a unit (`"4.2 m"`).
pub(crate) fn station_texts(sensors: Option<Vec<Bound<'_, PyAny>>>) -> PyResult<Vec<String>> {
    sensors
        .unwrap_or_default()
        .iter()
        .map(|s| match s.cast::<pyo3::types::PyString>() {
            Ok(t) => Ok(t.to_str()?.to_string()),
            Err(_) => Ok(toml_float(s.extract::<f64>()?)),
        })
        .collect()
}

/// The checked configuration, the rotor speed (rad/s: `omega`, else `rotor.speed`) and the
/// nominal blade modes at that speed, as the design commands compute them (`nominal`).
pub(crate) fn nominal(
    config: &Config,
    omega: Option<&Bound<'_, PyAny>>,
) -> PyResult<(Setup, f64, BladeModes)> {
    let setup = config.setup_with(&[]).or_raise()?;
    let (omega, key) = match omega {
        Some(v) => (speed_arg(v, "omega")?, "omega"),
        None => (setup.rotor.speed(), "rotor.speed"),
    };
    let modes = setup.blade.modes_at(omega).map_err(|e| {
        let what = format!(
            "computing blade modes at {key} = {} rad/s",
            format_number(omega)
        );
        error(Kind::Model, &Context { what, error: e })
    })?;
    Ok((setup, omega, modes))
}

/// The design rule's α: `alpha` per rev (times Ω) or the error bound with its metric.
fn alpha_spec(
    alpha: Option<f64>,
    error_bound: f64,
    metric: &str,
    omega: f64,
) -> PyResult<AlphaSpec> {
    let metric: ErrorMetric = named("metric", metric)?;
    Ok(match alpha {
        Some(per_rev) => AlphaSpec::Given(
            positive_at_most(per_rev, "alpha", "per rev", MAX_ALPHA_PER_REV).or_raise()? * omega,
        ),
        None => AlphaSpec::ErrorBound {
            bound: error_bound,
            metric,
        },
    })
}

/// The stations (m) of a design: the given ones, else the configuration's first `needed`.
fn design_stations(
    setup: &Setup,
    sensors: Option<Vec<Bound<'_, PyAny>>>,
    needed: usize,
) -> PyResult<Vec<f64>> {
    let given = station_texts(sensors)?;
    let mut x = setup.stations_or_configured(&given, "sensors").or_raise()?;
    if given.is_empty() {
        x.truncate(needed);
    }
    Ok(x)
}

/// Checked harmonics and sample rate of a design.
fn check_design(harmonics: usize, rate: f64) -> PyResult<f64> {
    rotorstate::numerics::check_harmonics("harmonics", harmonics)
        .map_err(|e| error(Kind::Estimate, &e))?;
    positive_at_most(rate, "rate", "Hz", MAX_RATE).or_raise()
}

/// A design error as the command line words it (`designing …: cause`).
fn design_error(what: &str, e: rotorstate::estimate::EstimateError) -> PyErr {
    error(
        Kind::Estimate,
        &Context {
            what: format!("designing the {what}"),
            error: e,
        },
    )
}

/// A serialisable report as a Python object (through JSON: dicts, lists, floats).
fn to_python<'py>(
    py: Python<'py>,
    value: Result<serde_json::Value, serde_json::Error>,
) -> PyResult<Bound<'py, PyAny>> {
    let text = value
        .map_err(|e| raise(Kind::Estimate, format!("report: {e}")))?
        .to_string();
    py.import("json")?.call_method1("loads", (text,))
}

/// The stream counts as a dict of ints.
fn diagnostics_dict<'py>(py: Python<'py>, d: &StreamDiagnostics) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("samples", d.samples)?;
    out.set_item("flagged_samples", d.flagged_samples)?;
    out.set_item("non_finite_values", d.non_finite_values)?;
    out.set_item("saturated_values", d.saturated_values)?;
    out.set_item("held_samples", d.held_samples)?;
    out.set_item("gaps", d.gaps)?;
    out.set_item("resets", d.resets)?;
    out.set_item("invalid_samples", d.invalid_samples)?;
    Ok(out)
}

/// Complex poles of a report (rad/s) as a numpy array.
fn poles_array<'py>(
    py: Python<'py>,
    poles: &[rotorstate::estimate::PoleReport],
) -> Bound<'py, PyArray1<Complex64>> {
    PyArray1::from_vec(
        py,
        poles.iter().map(|p| Complex64::new(p.re, p.im)).collect(),
    )
}

/// The state every estimator object keeps besides its core estimator.
struct Common {
    /// The estimate of the last step (allocated once).
    out: ModalEstimate,
    /// Rotor speed Ω of the design, rad/s.
    rotor_speed: f64,
    /// Rotor radius R, m.
    radius: f64,
    /// Sensor stations, m from the axis.
    stations: Vec<f64>,
    /// Sample rate, Hz.
    rate: f64,
    /// Harmonics 1..H of the design.
    harmonics: usize,
}

/// One scan: the sensors' accelerations (m/s²) checked against the estimator's sensors.
fn scan<'a>(
    a: &'a PyReadonlyArray1<'_, f64>,
    sensors: usize,
    copy: &'a mut Vec<f64>,
) -> PyResult<&'a [f64]> {
    let s: &[f64] = match a.as_slice() {
        Ok(s) => s,
        Err(_) => {
            *copy = a.as_array().to_vec();
            copy
        }
    };
    if s.len() != sensors {
        return Err(raise(
            Kind::Estimate,
            format!(
                "accelerations: {} value(s) given, the estimator has {sensors} sensor(s) (one acceleration per sensor, m/s²)",
                s.len()
            ),
        ));
    }
    Ok(s)
}

/// Stream `est` over a batch: `acc` samples × sensors (m/s², row-major), `azimuth` (rad).
/// Returns positions and velocities, samples × modes, and the validity per sample.
fn run_batch<E: Estimator + ?Sized>(
    est: &mut E,
    out: &mut ModalEstimate,
    acc: &[f64],
    azimuth: &[f64],
) -> (Vec<f64>, Vec<f64>, Vec<bool>) {
    let (m, k) = (est.sensors(), est.modes());
    let n = azimuth.len();
    let (mut q, mut qd) = (Vec::with_capacity(n * k), Vec::with_capacity(n * k));
    let mut valid = Vec::with_capacity(n);
    for (row, &psi) in acc.chunks_exact(m).zip(azimuth) {
        est.step(row, psi, out);
        q.extend_from_slice(&out.position);
        qd.extend_from_slice(&out.velocity);
        valid.push(out.valid);
    }
    (q, qd, valid)
}

/// A batch checked and run; see the `run` methods.
#[allow(clippy::type_complexity)]
fn batch<'py, E: Estimator + Send>(
    py: Python<'py>,
    est: &mut E,
    out: &mut ModalEstimate,
    accelerations: PyReadonlyArray2<'py, f64>,
    azimuth: PyReadonlyArray1<'py, f64>,
    return_valid: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let (n, m) = accelerations.as_array().dim();
    if m != est.sensors() {
        return Err(raise(
            Kind::Estimate,
            format!(
                "accelerations: {m} column(s), the estimator has {} sensor(s) (samples × sensors, m/s²)",
                est.sensors()
            ),
        ));
    }
    let samples = azimuth.as_array().len();
    if samples != n {
        return Err(raise(
            Kind::Estimate,
            format!("the azimuth has {samples} samples but the accelerations have {n}"),
        ));
    }
    let copy_acc;
    let acc: &[f64] = match accelerations.as_slice() {
        Ok(s) => s,
        Err(_) => {
            copy_acc = accelerations
                .as_array()
                .iter()
                .copied()
                .collect::<Vec<f64>>();
            &copy_acc
        }
    };
    let copy_psi;
    let psi: &[f64] = match azimuth.as_slice() {
        Ok(s) => s,
        Err(_) => {
            copy_psi = azimuth.as_array().to_vec();
            &copy_psi
        }
    };
    let k = est.modes();
    let (q, qd, valid) = py.detach(|| run_batch(est, out, acc, psi));
    let shape2 = |v: Vec<f64>| Array2::from_shape_vec((n, k), v).expect("n × k estimates");
    let q = shape2(q).into_pyarray(py);
    let qd = shape2(qd).into_pyarray(py);
    if return_valid {
        let valid = PyArray1::from_vec(py, valid);
        Ok((q, qd, valid).into_pyobject(py)?.into_any())
    } else {
        Ok((q, qd).into_pyobject(py)?.into_any())
    }
}

/// The methods every estimator class shares (`step`, `run`, `reset`, the design's numbers).
macro_rules! estimator_class {
    ($class:ident { $($extra:tt)* }) => {
        #[pymethods]
        impl $class {
            $($extra)*

            /// One scan: `accelerations` (one per sensor, m/s², in the order of the stations)
            /// and the blade's `azimuth` (rad). Returns `(q, qd)`: modal positions
            /// (dimensionless) and velocities (1/s), one per mode.
            fn step<'py>(
                &mut self,
                py: Python<'py>,
                accelerations: PyReadonlyArray1<'py, f64>,
                azimuth: f64,
            ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)> {
                let mut copy = Vec::new();
                let a = scan(&accelerations, self.inner.sensors(), &mut copy)?;
                self.inner.step(a, azimuth, &mut self.common.out);
                let out = &self.common.out;
                Ok((
                    PyArray1::from_slice(py, &out.position),
                    PyArray1::from_slice(py, &out.velocity),
                ))
            }

            /// A batch: `accelerations` samples × sensors (m/s²; read in place when
            /// C-contiguous float64) and `azimuth` one per sample (rad), streamed on from the
            /// current state with the interpreter released. Returns `(q, qd)`, samples × modes
            /// (dimensionless, 1/s), and with `return_valid` also the validity per sample.
            #[pyo3(signature = (accelerations, azimuth, return_valid=false))]
            fn run<'py>(
                &mut self,
                py: Python<'py>,
                accelerations: PyReadonlyArray2<'py, f64>,
                azimuth: PyReadonlyArray1<'py, f64>,
                return_valid: bool,
            ) -> PyResult<Bound<'py, PyAny>> {
                batch(
                    py,
                    &mut self.inner,
                    &mut self.common.out,
                    accelerations,
                    azimuth,
                    return_valid,
                )
            }

            /// Forget all state (filter memory, held samples, counts), and the last estimate:
            /// until its first valid estimate the estimator reports zeros, as when designed.
            fn reset(&mut self) {
                self.inner.reset();
                self.common.out = ModalEstimate::new(self.inner.modes());
            }

            /// Whether the last step's estimate is valid (false while settling).
            #[getter]
            fn valid(&self) -> bool {
                self.common.out.valid
            }

            /// Counts of samples, flagged values, gaps and resets since the design or `reset`.
            #[getter]
            fn diagnostics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
                diagnostics_dict(py, self.inner.diagnostics())
            }

            /// Modes estimated, K.
            #[getter]
            fn modes(&self) -> usize {
                self.inner.modes()
            }

            /// Sensors (accelerations per scan).
            #[getter]
            fn sensors(&self) -> usize {
                self.inner.sensors()
            }

            /// Sensor stations, m from the rotation axis.
            #[getter]
            fn stations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
                PyArray1::from_slice(py, &self.common.stations)
            }

            /// Sensor stations as radius fractions x/R.
            #[getter]
            fn stations_fraction<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
                let r = self.common.radius;
                PyArray1::from_vec(py, self.common.stations.iter().map(|x| x / r).collect())
            }

            /// Rotor speed Ω of the design, rad/s.
            #[getter]
            fn rotor_speed(&self) -> f64 {
                self.common.rotor_speed
            }

            /// Sample rate, Hz.
            #[getter]
            fn rate(&self) -> f64 {
                self.common.rate
            }

            /// Harmonics 1..H of the design.
            #[getter]
            fn harmonics(&self) -> usize {
                self.common.harmonics
            }

            fn __repr__(&self) -> String {
                format!(
                    "{}(modes={}, sensors={}, stations_m={:?}, rate={} Hz)",
                    stringify!($class),
                    self.inner.modes(),
                    self.inner.sensors(),
                    self.common.stations,
                    self.common.rate
                )
            }
        }
    };
}

/// The inverse-model filter of Bittanti & Lovera (docs/model.md §3.2): K sensors, K modes.
#[pyclass(module = "rotorstate", name = "InverseFilter")]
pub struct InverseFilter {
    inner: rotorstate::estimate::InverseFilter,
    common: Common,
}

/// The kinematic observer (docs/model.md §3.1): 2K sensors, K modes.
#[pyclass(module = "rotorstate", name = "KinematicObserver")]
pub struct KinematicObserver {
    inner: rotorstate::estimate::KinematicObserver,
    common: Common,
}

/// The harmonic estimator of the periodic steady state (docs/model.md §3.3).
#[pyclass(module = "rotorstate", name = "HarmonicEstimator")]
pub struct HarmonicEstimator {
    inner: rotorstate::estimate::HarmonicEstimator,
    common: Common,
}

impl Common {
    fn new(
        modes: usize,
        modes_info: &BladeModes,
        stations: Vec<f64>,
        rate: f64,
        h: usize,
    ) -> Common {
        Common {
            out: ModalEstimate::new(modes),
            rotor_speed: modes_info.rotor_speed,
            radius: modes_info.radius,
            stations,
            rate,
            harmonics: h,
        }
    }
}

estimator_class!(InverseFilter {
    /// Design the filter on the nominal blade of `config` at `omega` (rad/s or a text with a
    /// unit; default `rotor.speed`), as `rotorstate design-filter` does: `modes` K, `sensors`
    /// K stations (radius fractions or lengths with a unit; default the configuration's
    /// first K), α by the design rule (the largest α with the `metric` error within
    /// `error_bound` at harmonics 1..`harmonics`) or given as `alpha` per rev, digital at
    /// `rate` Hz.
    #[staticmethod]
    #[pyo3(signature = (config, modes=2, sensors=None, error_bound=0.05, metric="magnitude", alpha=None, harmonics=8, rate=1000.0, omega=None))]
    #[allow(clippy::too_many_arguments)]
    fn design(
        py: Python<'_>,
        config: &Config,
        modes: usize,
        sensors: Option<Vec<Bound<'_, PyAny>>>,
        error_bound: f64,
        metric: &str,
        alpha: Option<f64>,
        harmonics: usize,
        rate: f64,
        omega: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<InverseFilter> {
        let (setup, w, nominal_modes) = nominal(config, omega)?;
        let rate = check_design(harmonics, rate)?;
        let x = design_stations(&setup, sensors, modes)?;
        let alpha = alpha_spec(alpha, error_bound, metric, w)?;
        let spec = InverseFilterSpec::new(modes, x.clone(), alpha, harmonics, rate);
        let inner = py
            .detach(|| spec.design(&nominal_modes))
            .map_err(|e| design_error("inverse-model filter", e))?;
        Ok(InverseFilter {
            inner,
            common: Common::new(modes, &nominal_modes, x, rate, harmonics),
        })
    }

    /// The degree of stability α of the filter, rad/s.
    #[getter]
    fn alpha(&self) -> f64 {
        self.inner.report().alpha
    }

    /// α/Ω, per rev (what `estimate --alpha` takes).
    #[getter]
    fn alpha_per_rev(&self) -> f64 {
        self.inner.report().alpha_per_rev
    }

    /// The error bound of the design rule, or None for a given α.
    #[getter]
    fn error_bound(&self) -> Option<f64> {
        self.inner.report().error_bound
    }

    /// Filter poles (roots of d_α), rad/s, complex (2K).
    #[getter]
    fn poles<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Complex64>> {
        poles_array(py, &self.inner.report().poles)
    }

    /// Roots of det D_K(s), rad/s, complex (2K).
    #[getter]
    fn det_roots<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Complex64>> {
        poles_array(py, &self.inner.report().det_roots)
    }

    /// Condition number of the mode-shape matrix [η_j(x_i)].
    #[getter]
    fn condition_number(&self) -> f64 {
        self.inner.report().condition_number
    }

    /// The paper's magnitude error ε(α, n) = 1 − |g(jnΩ)| at harmonics n = 1..H (signed).
    #[getter]
    fn magnitude_error<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let e = &self.inner.report().errors;
        PyArray1::from_vec(py, e.iter().map(|h| h.magnitude_error).collect())
    }

    /// The digital filter's complex error ‖F_d(e^{jnΩT}) D_K(jnΩ) − I‖₂ at n = 1..H.
    #[getter]
    fn complex_error<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let e = &self.inner.report().errors;
        PyArray1::from_vec(py, e.iter().map(|h| h.discrete_complex_error).collect())
    }

    /// The whole design report, as `rotorstate design-filter --json` prints it (dict).
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, serde_json::to_value(self.inner.report()))
    }
});

estimator_class!(KinematicObserver {
    /// Design the observer (the thesis's gains) on the nominal blade of `config` at `omega`:
    /// `modes` K from `sensors` 2K stations (radius fractions or lengths with a unit; default
    /// the configuration's first 2K), digital at `rate` Hz, discretisation reported at
    /// harmonics 1..`harmonics`.
    #[staticmethod]
    #[pyo3(signature = (config, modes=1, sensors=None, harmonics=8, rate=1000.0, omega=None))]
    fn design(
        py: Python<'_>,
        config: &Config,
        modes: usize,
        sensors: Option<Vec<Bound<'_, PyAny>>>,
        harmonics: usize,
        rate: f64,
        omega: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<KinematicObserver> {
        let (setup, _, nominal_modes) = nominal(config, omega)?;
        let rate = check_design(harmonics, rate)?;
        let x = design_stations(&setup, sensors, 2 * modes)?;
        let spec =
            KinematicObserverSpec::new(modes, x.clone(), ObserverGains::thesis(), harmonics, rate);
        let inner = py
            .detach(|| spec.design(&nominal_modes))
            .map_err(|e| design_error("kinematic observer", e))?;
        Ok(KinematicObserver {
            inner,
            common: Common::new(modes, &nominal_modes, x, rate, harmonics),
        })
    }

    /// Observer gains (l1 in 1/s, l2 in 1/s²) per mode, modes × 2.
    #[getter]
    fn gains<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let g = self.inner.gains();
        let flat: Vec<f64> = g.iter().flat_map(|&(a, b)| [a, b]).collect();
        Array2::from_shape_vec((g.len(), 2), flat)
            .expect("modes × 2 gains")
            .into_pyarray(py)
    }

    /// Condition number of the non-dimensional sensitivity matrix.
    #[getter]
    fn condition_number(&self) -> f64 {
        self.inner.report().condition_number
    }

    /// The design report (dict: gains, gains per rev, condition numbers, discretisation error).
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, serde_json::to_value(self.inner.report()))
    }
});

estimator_class!(HarmonicEstimator {
    /// Design the harmonic estimator on the nominal blade of `config` at `omega`: `modes` K,
    /// harmonics 1..`harmonics`, the `arrangement` "inverse" (K sensors) or "kinematic" (2K),
    /// `sensors` (radius fractions or lengths with a unit; default the configuration's first
    /// K or 2K), at `rate` Hz (at least 2H + 2 samples per revolution).
    #[staticmethod]
    #[pyo3(signature = (config, modes=1, sensors=None, harmonics=8, rate=1000.0, arrangement="inverse", omega=None))]
    #[allow(clippy::too_many_arguments)]
    fn design(
        py: Python<'_>,
        config: &Config,
        modes: usize,
        sensors: Option<Vec<Bound<'_, PyAny>>>,
        harmonics: usize,
        rate: f64,
        arrangement: &str,
        omega: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<HarmonicEstimator> {
        let (setup, _, nominal_modes) = nominal(config, omega)?;
        let rate = check_design(harmonics, rate)?;
        let arrangement = match arrangement {
            "inverse" => Arrangement::Inverse,
            "kinematic" => Arrangement::Kinematic,
            other => {
                return Err(raise(
                    Kind::Estimate,
                    format!("arrangement = {other:?}: expected one of inverse, kinematic"),
                ))
            }
        };
        let needed = match arrangement {
            Arrangement::Inverse => modes,
            Arrangement::Kinematic => 2 * modes,
        };
        let x = design_stations(&setup, sensors, needed)?;
        let spec = HarmonicEstimatorSpec::new(modes, x.clone(), arrangement, harmonics, rate);
        let inner = py
            .detach(|| spec.design(&nominal_modes))
            .map_err(|e| design_error("harmonic estimator", e))?;
        Ok(HarmonicEstimator {
            inner,
            common: Common::new(modes, &nominal_modes, x, rate, harmonics),
        })
    }

    /// Complete revolutions seen so far.
    #[getter]
    fn revolutions(&self) -> u64 {
        self.inner.revolutions()
    }

    /// The last revolution's complex harmonic `n` (1..H) of mode `j` (1..K), or None before
    /// the first complete revolution.
    fn last_harmonic<'py>(&self, py: Python<'py>, j: usize, n: usize) -> Option<Bound<'py, PyComplex>> {
        let z = (j >= 1).then(|| self.inner.last_harmonic(j - 1, n)).flatten()?;
        Some(PyComplex::from_doubles(py, z.re, z.im))
    }
});

/// The estimate pipeline of `rotorstate estimate` on `table` (accelerations `b{k}_acc{i}_mps2`
/// and `azimuth_rad`, every blade), returning the table `estimate --out` writes: `time_s`,
/// `azimuth_rad`, per blade `b{k}_q{j}_est`, `b{k}_qd{j}_est` (1/s) and `b{k}_valid`, then the
/// input's other columns (with `keep`), and its metadata (the configuration, the design under
/// `rotorstate.estimate`). With `return_summary`, also what `estimate --json` prints (without
/// `out`), with the errors against the true states when the table holds them.
#[pyfunction]
#[pyo3(signature = (table, method="inverse", config=None, modes=1, sensors=None, error_bound=0.05, metric="magnitude", alpha=None, harmonics=8, keep=true, return_summary=false))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn estimate<'py>(
    py: Python<'py>,
    table: &Table,
    method: &str,
    config: Option<&Config>,
    modes: usize,
    sensors: Option<Vec<usize>>,
    error_bound: f64,
    metric: &str,
    alpha: Option<f64>,
    harmonics: usize,
    keep: bool,
    return_summary: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let input = table.to_record()?;
    let (setup, config_text) = match config {
        Some(c) => (
            c.setup_with(&[]).or_raise()?,
            c.merged_with(&[]).or_raise()?,
        ),
        None => {
            let text = input
                .metadata
                .get(rotorstate::record::META_CONFIG)
                .ok_or_else(|| {
                    raise(
                        Kind::Config,
                        "the table carries no configuration; give config= for the nominal blade"
                            .into(),
                    )
                })?;
            let (cfg, text) = rotorstate_io::config::embedded(text, &[]).or_raise()?;
            let setup = cfg.check().map_err(|e| {
                error(
                    Kind::Config,
                    &Context {
                        what: "nominal configuration".into(),
                        error: e,
                    },
                )
            })?;
            (setup, text)
        }
    };
    let omega = setup.rotor.speed();
    let metric_kind: ErrorMetric = named("metric", metric)?;
    let kind: MethodKind = named("method", method)?;
    let method = match kind {
        MethodKind::Inverse => Method::Inverse {
            alpha: alpha_spec(alpha, error_bound, metric, omega)?,
        },
        MethodKind::Kinematic => Method::Kinematic {
            gains: ObserverGains::thesis(),
        },
        MethodKind::Harmonic => Method::Harmonic {
            arrangement: Arrangement::Inverse,
        },
    };
    let spec = EstimatorSpec {
        method,
        modes,
        sensors: sensors.unwrap_or_default(),
        harmonics,
    };
    if let Err(e @ rotorstate::estimate::PipelineError::Sensor { .. }) =
        spec.sensors_used(setup.sensors.len())
    {
        return Err(error(
            Kind::Estimate,
            &Context {
                what: "sensors".into(),
                error: e,
            },
        ));
    }
    let (mut run, fs) = py.detach(|| {
        let ts = input
            .sample_time()
            .map_err(|e| raise(Kind::Record, rotorstate_report::render::one_line(&e)))?;
        let fs = 1.0 / ts;
        let nominal_modes = setup.blade.modes_at(omega).map_err(|e| {
            error(
                Kind::Model,
                &Context {
                    what: "computing the nominal blade modes".into(),
                    error: e,
                },
            )
        })?;
        let azimuth = rotorstate::estimate::record_azimuth(&input, None, None, fs)
            .map_err(|e| error(Kind::Record, &e))?;
        let rotor = setup.estimation_rotor(&nominal_modes);
        let run = spec.run(rotor, &input, &azimuth, fs).map_err(|e| {
            error(
                Kind::Estimate,
                &Context {
                    what: "estimating from the table".into(),
                    error: e,
                },
            )
        })?;
        Ok::<_, PyErr>((run, fs))
    })?;
    if keep {
        let names: Vec<String> = input.names().map(str::to_string).collect();
        (run.record.copy_missing_from(&input, &names)).map_err(|e| error(Kind::Record, &e))?;
    }
    let out = std::path::Path::new("");
    let summary = EstimateSummary {
        spec: &spec,
        radius_m: setup.rotor.radius(),
        rotor_speed_rad_s: omega,
        sample_rate_hz: fs,
        metric: metric_kind,
        out,
    };
    let design = summary.design_json(&run).to_string();
    let json = summary.json(&run);
    let metadata = output_metadata(design, config_text, "a Python table".into());
    run.record.metadata.extend(metadata);
    let table = Table::from_record(run.record);
    if !return_summary {
        return Ok(Py::new(py, table)?.into_bound(py).into_any());
    }
    let mut json = json;
    if let Some(o) = json.as_object_mut() {
        o.remove("out");
    }
    let summary = to_python(py, Ok(json))?;
    Ok((Py::new(py, table)?, summary).into_pyobject(py)?.into_any())
}

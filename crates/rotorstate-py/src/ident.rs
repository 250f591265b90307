//! Identification (docs/model.md §6) from numpy arrays, through the pipeline `rotorstate
//! identify` runs: the arrays become a Record (columns `y`, `u` or `u1`, `u2`, …, and
//! `azimuth_rad` for PARX), an `IdentSpec` is fitted to it (`Fit::fit`) and the `IdentReport`
//! comes back as a `Model`. The fit runs with the interpreter released.

use num_complex::Complex64;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::OnceLock;

use rotorstate::ident::{
    validate, AzimuthSource, CorrelationTest, Family, Fit, FitFigures, FittedModel, IdentError,
    IdentModel, IdentReport, Identified, IoData, Parameter, ParxForm, PemOptions, PeriodicBlade,
    PeriodicSpec, Pole, PolyModel, Signals, Validation, VALIDATION_LAGS,
};
use rotorstate::record::{Record, Series};

use crate::config::Context;
use crate::errors::{error, raise, Kind};
use crate::table::Table;

/// An identification error raised as `IdentError` with the core's message.
fn ident_error(e: IdentError) -> PyErr {
    error(Kind::Ident, &e)
}

/// `x` as a float64 numpy array (`numpy.asarray(x, dtype=float64)`: no copy when it is one).
fn float_array<'py>(x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let py = x.py();
    py.import("numpy")?
        .call_method1("asarray", (x, py.import("numpy")?.getattr("float64")?))
}

/// The columns of `u`: a 1-D array (one input) or samples × inputs, copied out of the array
/// (a Record owns its columns).
fn columns(u: &Bound<'_, PyAny>) -> PyResult<Vec<Vec<f64>>> {
    let u = float_array(u)?;
    if let Ok(a) = u.extract::<PyReadonlyArray1<'_, f64>>() {
        return Ok(vec![vector(&a)]);
    }
    match u.extract::<PyReadonlyArray2<'_, f64>>() {
        Ok(a) => Ok(a
            .as_array()
            .columns()
            .into_iter()
            .map(|c| c.to_vec())
            .collect()),
        Err(_) => Err(ident_error(IdentError::Channels {
            what: "dimensions of u".into(),
            got: u.getattr("ndim")?.extract()?,
            expected: "1 (one input) or 2 (samples × inputs)".into(),
        })),
    }
}

/// The samples of a 1-D signal given as anything numpy reads.
fn signal(name: &str, x: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let x = float_array(x)?;
    match x.extract::<PyReadonlyArray1<'_, f64>>() {
        Ok(a) => Ok(vector(&a)),
        Err(_) => Err(ident_error(IdentError::Channels {
            what: format!("dimensions of {name}"),
            got: x.getattr("ndim")?.extract()?,
            expected: "1".into(),
        })),
    }
}

/// The input names: `u` for one input, `u1`, `u2`, … for several.
fn input_names(m: usize) -> Vec<String> {
    if m == 1 {
        vec!["u".to_string()]
    } else {
        (1..=m).map(|i| format!("u{i}")).collect()
    }
}

/// The samples of a 1-D array (read in place when contiguous).
fn vector(x: &PyReadonlyArray1<'_, f64>) -> Vec<f64> {
    match x.as_slice() {
        Ok(s) => s.to_vec(),
        Err(_) => x.as_array().to_vec(),
    }
}

/// The output `y` and inputs `u` (samples × inputs) checked to have one length, as the
/// identification data's own check words it.
fn same_length(n: usize, name: &str, len: usize) -> PyResult<()> {
    if len != n {
        return Err(ident_error(IdentError::LengthMismatch {
            channel: name.to_string(),
            len,
            expected: n,
        }));
    }
    Ok(())
}

/// A record of `y`, the inputs and optionally the azimuth.
fn io_record(
    y: Vec<f64>,
    u: Vec<Vec<f64>>,
    azimuth: Option<Vec<f64>>,
) -> PyResult<(Record, Vec<String>)> {
    let names = input_names(u.len());
    let n = y.len();
    for (name, c) in names.iter().zip(&u) {
        same_length(n, name, c.len())?;
    }
    if let Some(psi) = &azimuth {
        same_length(n, "azimuth", psi.len())?;
    }
    let mut series = vec![Series::new("y", y)];
    series.extend(names.iter().zip(u).map(|(n, c)| Series::new(n.clone(), c)));
    if let Some(psi) = azimuth {
        series.push(Series::new("azimuth_rad", psi));
    }
    let record = Record::new(series).map_err(|e| error(Kind::Record, &e))?;
    Ok((record, names))
}

/// Fit `model` to `record` at sample time `ts` (s), as `identify` does, interpreter released.
fn fit(
    py: Python<'_>,
    model: IdentModel,
    record: &Record,
    ts: Option<f64>,
    rotor_speed: Option<f64>,
    remove_means: bool,
) -> PyResult<IdentReport> {
    let spec = rotorstate::ident::IdentSpec {
        model,
        sample_time_s: ts,
        rotor_speed_rad_s: rotor_speed,
        remove_means,
    };
    py.detach(|| spec.fit(record)).map_err(|e| {
        let what = format!(
            "identifying {}",
            rotorstate_report::render::identify::what(&spec.model)
        );
        error(Kind::Ident, &Context { what, error: e })
    })
}

/// Fit a polynomial model (`family` arx, bj, oe, armax) of output `y` from inputs `u`
/// (samples × inputs) with the orders as the command line's `--orders`, sample time `ts` (s).
#[pyfunction]
#[pyo3(signature = (family, y, u, orders, ts=1.0, transient_samples=0, detrend=false, rotor_speed=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn fit_poly(
    py: Python<'_>,
    family: &str,
    y: &Bound<'_, PyAny>,
    u: &Bound<'_, PyAny>,
    orders: Vec<i64>,
    ts: f64,
    transient_samples: usize,
    detrend: bool,
    rotor_speed: Option<f64>,
) -> PyResult<Model> {
    let family = match family {
        "arx" => Family::Arx,
        "bj" => Family::BoxJenkins,
        "oe" => Family::OutputError,
        "armax" => Family::Armax,
        other => {
            return Err(raise(
                Kind::Ident,
                format!("family = {other:?}: expected one of arx, bj, oe, armax"),
            ))
        }
    };
    let (mut y, mut u) = (signal("y", y)?, columns(u)?);
    let names = input_names(u.len());
    for (name, c) in names.iter().zip(&u) {
        same_length(y.len(), name, c.len())?;
    }
    let options = PemOptions {
        transient_samples,
        ..PemOptions::default()
    };
    let model = IdentModel::poly(family, &orders, Signals::new("y", &names), options)
        .map_err(ident_error)?;
    let IdentModel::Poly { spec, .. } = &model else {
        unreachable!("IdentModel::poly gives a polynomial model")
    };
    let spec = spec.clone();
    let what = rotorstate_report::render::identify::what(&model);
    // The arrays as they were, for the whole report, when the fit's data will differ from them.
    let record = if detrend {
        Some(io_record(y.clone(), u.clone(), None)?.0)
    } else {
        None
    };
    let fit = py.detach(|| -> Result<PolyFit, IdentError> {
        // The data as the pipeline (`IdentSpec::fit`) makes them from the columns, each mean
        // removed when asked; then the same `Fit` of the same `ModelSpec`. The residual tests
        // and the whole report (`identify --json`) are computed when asked for.
        let means = if detrend {
            let all = std::iter::once(&mut y).chain(u.iter_mut());
            all.map(|x| rotorstate::numerics::remove_mean(x)).collect()
        } else {
            Vec::new()
        };
        let data = IoData::new(vec![y], u, ts, vec!["y".into()], names)?;
        // The least squares alone; the simulation fit is made when it is read.
        let fitted = spec.fit_one_step(&data)?;
        Ok(PolyFit {
            fitted,
            data,
            means,
            record,
            model,
            rotor_speed,
            detrend,
            report: OnceLock::new(),
            simulation_fit: OnceLock::new(),
        })
    });
    let fit = fit.map_err(|e| {
        error(
            Kind::Ident,
            &Context {
                what: format!("identifying {what}"),
                error: e,
            },
        )
    })?;
    Ok(Model {
        inner: Inner::Poly(Box::new(fit)),
    })
}

/// Fit a periodic ARX model (docs/model.md §6.3): `orders` (na, nb, nk), the azimuth `azimuth`
/// (rad, one per sample), and the Fourier form with `harmonics` or the per-phase form with
/// `per_phase` samples per revolution.
#[pyfunction]
#[pyo3(signature = (y, u, orders, azimuth, harmonics=None, per_phase=None, ts=1.0, detrend=false))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn fit_parx(
    py: Python<'_>,
    y: &Bound<'_, PyAny>,
    u: &Bound<'_, PyAny>,
    orders: Vec<i64>,
    azimuth: &Bound<'_, PyAny>,
    harmonics: Option<usize>,
    per_phase: Option<usize>,
    ts: f64,
    detrend: bool,
) -> PyResult<Model> {
    let form = match (harmonics, per_phase) {
        (Some(h), None) => ParxForm::Fourier { harmonics: h },
        (None, Some(n)) => ParxForm::PerPhase { period: n },
        _ => {
            return Err(raise(
                Kind::Ident,
                "give harmonics=H (Fourier form) or per_phase=N (samples per revolution)".into(),
            ))
        }
    };
    let (record, names) = io_record(
        signal("y", y)?,
        columns(u)?,
        Some(signal("azimuth", azimuth)?),
    )?;
    let model = IdentModel::parx(
        &orders,
        form,
        Signals::new("y", &names),
        AzimuthSource::column_or_pulses("azimuth_rad", None),
    )
    .map_err(ident_error)?;
    let report = fit(py, model, &record, Some(ts), None, detrend)?;
    Ok(Model {
        inner: Inner::Report(Box::new(report)),
    })
}

/// The thesis's periodic flap/bending coefficients of one blade (docs/model.md §6.4) from a
/// table holding its states (`b{k}_q{j}`, `b{k}_qd{j}`, `b{k}_qdd{j}` with `suffix`,
/// `b{k}_pitch_rad`, `azimuth_rad`, `time_s`), by recursive UDUᵀ least squares, as
/// `rotorstate identify periodic` fits them.
#[pyfunction]
#[pyo3(signature = (table, blade=1, modes=1, harmonics=2, forgetting=1.0, coupled=false, suffix="", blades=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn fit_periodic(
    py: Python<'_>,
    table: &Table,
    blade: usize,
    modes: usize,
    harmonics: usize,
    forgetting: f64,
    coupled: bool,
    suffix: &str,
    blades: Option<usize>,
) -> PyResult<Model> {
    let record = table.to_record()?;
    let model = IdentModel::Periodic(PeriodicBlade {
        spec: PeriodicSpec {
            coupled,
            lambda: forgetting,
            ..PeriodicSpec::new(modes, harmonics)
        },
        blade,
        blades,
        suffix: suffix.to_string(),
        azimuth: AzimuthSource::column_or_pulses("azimuth_rad", None),
    });
    let report = fit(py, model, &record, None, None, false)?;
    Ok(Model {
        inner: Inner::Report(Box::new(report)),
    })
}

/// A correlation test as a dict of numpy arrays and numbers.
fn correlation<'py>(py: Python<'py>, t: &CorrelationTest) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("lags", PyArray1::from_slice(py, &t.lags))?;
    d.set_item("values", PyArray1::from_slice(py, &t.values))?;
    d.set_item("band", t.band)?;
    d.set_item("outside", t.outside)?;
    d.set_item("samples", t.n)?;
    d.set_item("passed", t.outside == 0)?;
    Ok(d)
}

/// The residual tests as a dict.
fn validation_dict<'py>(py: Python<'py>, v: &Validation) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("autocorrelation", correlation(py, &v.autocorrelation)?)?;
    let cross: Vec<_> = (v.cross_correlation.iter())
        .map(|t| correlation(py, t))
        .collect::<PyResult<_>>()?;
    d.set_item("cross_correlation", cross)?;
    d.set_item("fit_one_step_percent", v.fit_one_step_percent)?;
    d.set_item("fit_simulation_percent", v.fit_simulation_percent)?;
    Ok(d)
}

/// Polynomials of several inputs as one array: a row per input, zero-padded at the end (the
/// highest powers of q⁻¹), or 1-D for one input.
fn rows<'py>(py: Python<'py>, p: Vec<Vec<f64>>) -> Bound<'py, PyAny> {
    if p.len() == 1 {
        return PyArray1::from_vec(py, p.into_iter().next().unwrap_or_default()).into_any();
    }
    let width = p.iter().map(Vec::len).max().unwrap_or(0);
    let flat: Vec<f64> = (p.iter())
        .flat_map(|r| r.iter().copied().chain(std::iter::repeat(0.0)).take(width))
        .collect();
    Array2::from_shape_vec((p.len(), width), flat)
        .expect("inputs × width")
        .into_pyarray(py)
        .into_any()
}

/// A polynomial fit (ARX, BJ, OE, ARMAX): the core's `Identified` on the data it was fitted
/// to; the pipeline's whole report is made when first asked for.
struct PolyFit {
    fitted: Identified,
    /// The data fitted (means removed with `detrend`).
    data: IoData,
    /// The means removed (output, then inputs), empty without `detrend`.
    means: Vec<f64>,
    /// The arrays as given, for the whole report, when `data` differs from them (`detrend`).
    record: Option<Record>,
    /// The model asked for, for the whole report.
    model: IdentModel,
    rotor_speed: Option<f64>,
    detrend: bool,
    /// The pipeline's report (`identify --json`), made on first use.
    report: OnceLock<IdentReport>,
    /// The simulation fit, %, made on first use when the fit left it out (ARX, whose least
    /// squares alone is `ModelSpec::fit_one_step`).
    simulation_fit: OnceLock<Option<f64>>,
}

impl PolyFit {
    /// The simulation fit, %, over the rows the fit used (`t ≥` the largest lag for ARX).
    fn simulation_fit_percent(&self) -> Option<f64> {
        if let Some(v) = self.fitted.report.fit_simulation_percent {
            return Some(v);
        }
        *self.simulation_fit.get_or_init(|| {
            let from = self.data.len() - self.fitted.report.n_samples;
            let u = self.data.inputs();
            self.fitted
                .model
                .simulation_fit_percent(self.data.y(0), &u, from)
                .ok()
        })
    }
}

/// What a `Model` holds.
enum Inner {
    /// ARX, BJ, OE, ARMAX.
    Poly(Box<PolyFit>),
    /// PARX and the periodic coefficients: the pipeline's report.
    Report(Box<IdentReport>),
}

/// An identified model: the report `rotorstate identify --json` prints, and the model's
/// polynomials or periodic coefficients.
#[pyclass(module = "rotorstate.identify", name = "Model", frozen)]
pub struct Model {
    inner: Inner,
}

/// The parameter values of a polynomial model in the order of its names (`a…, b_i…, c…, d…,
/// f_i…`, docs/model.md §6.1).
fn poly_values(m: &PolyModel) -> Vec<f64> {
    let mut v: Vec<f64> = m.a[1..].to_vec();
    m.b.iter().for_each(|b| v.extend_from_slice(b));
    v.extend_from_slice(&m.c[1..]);
    v.extend_from_slice(&m.d[1..]);
    m.f.iter().for_each(|f| v.extend_from_slice(&f[1..]));
    v
}

impl Model {
    fn poly(&self) -> PyResult<&PolyModel> {
        match &self.inner {
            Inner::Poly(p) => Ok(&p.fitted.model),
            Inner::Report(r) => Err(raise(
                Kind::Ident,
                format!(
                    "a {} model has no polynomials A, B, C, D, F",
                    r.family.label()
                ),
            )),
        }
    }

    fn family_of(&self) -> Family {
        match &self.inner {
            Inner::Poly(p) => p.fitted.family,
            Inner::Report(r) => r.family,
        }
    }

    fn inputs_count(&self) -> usize {
        match &self.inner {
            Inner::Poly(p) => p.fitted.model.n_inputs(),
            Inner::Report(r) => r.inputs.len(),
        }
    }

    fn sample_time(&self) -> f64 {
        match &self.inner {
            Inner::Poly(p) => p.data.ts(),
            Inner::Report(r) => r.sample_time_s,
        }
    }

    fn parameter_list(&self) -> Vec<Parameter> {
        match &self.inner {
            Inner::Poly(p) => {
                let r = &p.fitted.report;
                let se = r.std_errors();
                (r.parameter_names
                    .iter()
                    .zip(poly_values(&p.fitted.model))
                    .enumerate())
                .map(|(i, (name, value))| Parameter {
                    name: name.clone(),
                    value,
                    std_error: se.get(i).copied(),
                })
                .collect()
            }
            Inner::Report(r) => r.parameters.clone(),
        }
    }

    fn figures(&self) -> FitFigures {
        match &self.inner {
            Inner::Poly(p) => {
                let r = &p.fitted.report;
                FitFigures {
                    loss: r.loss,
                    fpe: r.fpe,
                    aic: r.aic,
                    samples: r.n_samples,
                    parameters: r.n_params,
                    fit_one_step_percent: r.fit_one_step_percent,
                    fit_simulation_percent: p.simulation_fit_percent(),
                    condition_number: Some(r.condition_number),
                }
            }
            Inner::Report(r) => r.figures,
        }
    }

    fn pole_list(&self) -> PyResult<Vec<Pole>> {
        match &self.inner {
            Inner::Poly(p) => {
                let m = &p.fitted.model;
                let mut out = Vec::new();
                for i in 0..m.n_inputs() {
                    for z in m.poles(i).map_err(ident_error)? {
                        out.push(Pole::discrete(z, m.ts, p.rotor_speed));
                    }
                }
                Ok(out)
            }
            Inner::Report(r) => Ok(r.poles.clone()),
        }
    }

    /// The pipeline's whole report (for a polynomial model made on first use: the same fit
    /// with the residual tests, the simulation and the data's warnings).
    fn full_report(&self, py: Python<'_>) -> PyResult<&IdentReport> {
        match &self.inner {
            Inner::Report(r) => Ok(r),
            Inner::Poly(p) => {
                if let Some(r) = p.report.get() {
                    return Ok(r);
                }
                let rebuilt;
                let record = match &p.record {
                    Some(r) => r,
                    None => {
                        let u = p.data.inputs().iter().map(|c| c.to_vec()).collect();
                        rebuilt = io_record(p.data.y(0).to_vec(), u, None)?.0;
                        &rebuilt
                    }
                };
                let r = fit(
                    py,
                    p.model.clone(),
                    record,
                    Some(p.data.ts()),
                    p.rotor_speed,
                    p.detrend,
                )?;
                Ok(p.report.get_or_init(|| r))
            }
        }
    }

    /// The inputs of a prediction or simulation: samples × inputs, one column per input.
    fn inputs(&self, u: &Bound<'_, PyAny>, n: Option<usize>) -> PyResult<Vec<Vec<f64>>> {
        let u = columns(u)?;
        let expected = self.inputs_count();
        if u.len() != expected {
            return Err(ident_error(IdentError::Channels {
                what: "inputs".into(),
                got: u.len(),
                expected: expected.to_string(),
            }));
        }
        if let Some(n) = n {
            for (name, c) in input_names(u.len()).iter().zip(&u) {
                same_length(n, name, c.len())?;
            }
        }
        Ok(u)
    }
}

#[pymethods]
impl Model {
    /// The family: `arx`, `bj`, `oe`, `armax`, `parx` or `periodic`.
    #[getter]
    fn family(&self) -> &'static str {
        self.family_of().name()
    }

    /// Sample time, s.
    #[getter]
    fn ts(&self) -> f64 {
        self.sample_time()
    }

    /// A(q⁻¹) = 1 + a1 q⁻¹ + … (monic; `[1.0]` for BJ and OE).
    #[getter]
    fn a<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_slice(py, &self.poly()?.a))
    }

    /// B(q⁻¹) with the delay's leading zeros (`b[nk]` is the first coefficient), as
    /// `scipy.signal.lfilter` takes it; inputs × coefficients for several inputs.
    #[getter]
    fn b<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let p = self.poly()?;
        Ok(rows(py, (0..p.n_inputs()).map(|i| p.b_full(i)).collect()))
    }

    /// C(q⁻¹), monic (`[1.0]` when the family has none).
    #[getter]
    fn c<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_slice(py, &self.poly()?.c))
    }

    /// D(q⁻¹), monic (`[1.0]` when the family has none).
    #[getter]
    fn d<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_slice(py, &self.poly()?.d))
    }

    /// F(q⁻¹), monic, one per input (`[1.0]` when the family has none).
    #[getter]
    fn f<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(rows(py, self.poly()?.f.clone()))
    }

    /// Input delays nk, samples, one per input.
    #[getter]
    fn nk(&self) -> PyResult<Vec<usize>> {
        Ok(self.poly()?.nk.clone())
    }

    /// Parameter names in estimator order (`a1…, b1…, c…, d…, f…`; `b1_2` for input 2).
    #[getter]
    fn parameter_names(&self) -> Vec<String> {
        self.parameter_list().into_iter().map(|p| p.name).collect()
    }

    /// Parameter values in the order of `parameter_names`.
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.parameter_list().iter().map(|p| p.value).collect())
    }

    /// Standard errors √diag(covariance) of the parameters (NaN where the estimator gives
    /// none: the recursive periodic regression).
    #[getter]
    fn std_errors<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(
            py,
            (self.parameter_list().iter())
                .map(|p| p.std_error.unwrap_or(f64::NAN))
                .collect(),
        )
    }

    /// Loss V = (1/N) Σ ε², output unit².
    #[getter]
    fn loss(&self) -> f64 {
        self.figures().loss
    }

    /// Akaike's final prediction error V (1 + d/N)/(1 − d/N), output unit².
    #[getter]
    fn fpe(&self) -> f64 {
        self.figures().fpe
    }

    /// AIC = N ln V + 2d.
    #[getter]
    fn aic(&self) -> f64 {
        self.figures().aic
    }

    /// Samples (regression rows) N of the criterion.
    #[getter]
    fn samples(&self) -> usize {
        self.figures().samples
    }

    /// One-step prediction fit, %.
    #[getter]
    fn fit_one_step_percent(&self) -> f64 {
        self.figures().fit_one_step_percent
    }

    /// Simulation fit (inputs only), % (None for the periodic coefficients).
    #[getter]
    fn fit_simulation_percent(&self) -> Option<f64> {
        self.figures().fit_simulation_percent
    }

    /// Whether every pole (Floquet multiplier for the periodic models) is stable.
    #[getter]
    fn stable(&self) -> bool {
        match &self.inner {
            Inner::Poly(p) => p.fitted.is_stable(),
            Inner::Report(r) => r.stable,
        }
    }

    /// The model's own doubts (unstable, a search that did not converge), one sentence each;
    /// `report["warnings"]` adds those about the data (an output on a large offset).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        match &self.inner {
            Inner::Poly(p) => p.fitted.warnings(),
            Inner::Report(r) => r.warnings.clone(),
        }
    }

    /// Poles of the input-to-output dynamics in the z-plane (complex; NaN for the periodic
    /// coefficients, which are continuous in azimuth).
    #[getter]
    fn poles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
        let nan = Complex64::new(f64::NAN, f64::NAN);
        let z = self
            .pole_list()?
            .iter()
            .map(|p| p.z.unwrap_or(nan))
            .collect();
        Ok(PyArray1::from_vec(py, z))
    }

    /// The poles' natural frequencies |s|/2π, Hz (s = ln(z)/ts).
    #[getter]
    fn pole_frequency_hz<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let f = self.pole_list()?.iter().map(|p| p.frequency_hz).collect();
        Ok(PyArray1::from_vec(py, f))
    }

    /// The poles' damping ratios −Re(s)/|s| (NaN for a pole at s = 0).
    #[getter]
    fn pole_damping_ratio<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let z = self.pole_list()?;
        let d = z
            .iter()
            .map(|p| p.damping_ratio.unwrap_or(f64::NAN))
            .collect();
        Ok(PyArray1::from_vec(py, d))
    }

    /// The poles' frequencies per rev (needs the rotor speed; NaN without).
    #[getter]
    fn pole_per_rev<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let z = self.pole_list()?;
        let r = z.iter().map(|p| p.per_rev.unwrap_or(f64::NAN)).collect();
        Ok(PyArray1::from_vec(py, r))
    }

    /// The model's output simulated from the fit's inputs, in the output's unit (a removed mean
    /// added back); None for the periodic coefficients.
    #[getter]
    fn simulation<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray1<f64>>>> {
        match &self.inner {
            Inner::Poly(p) => {
                let u = p.data.inputs();
                let mut y = py
                    .detach(|| p.fitted.model.simulate(&u))
                    .map_err(ident_error)?;
                if let Some(&m) = p.means.first() {
                    y.iter_mut().for_each(|v| *v += m);
                }
                Ok(Some(PyArray1::from_vec(py, y)))
            }
            Inner::Report(r) => Ok((r.simulation.as_ref()).map(|s| PyArray1::from_slice(py, s))),
        }
    }

    /// The whole report as `rotorstate identify --json` prints it (dict; for a polynomial model
    /// made on first use: the residual tests and simulation over the fit's data).
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = rotorstate_report::render::identify::json(self.full_report(py)?).to_string();
        py.import("json")?.call_method1("loads", (text,))
    }

    /// Noise-free simulation from rest, `Σ_i B_i/(A F_i) u_i` (polynomial models) or the PARX
    /// recursion on its own outputs (with `azimuth`, rad): `u` 1-D or samples × inputs.
    #[pyo3(signature = (u, azimuth=None))]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        u: &Bound<'py, PyAny>,
        azimuth: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let u = self.inputs(u, None)?;
        let refs: Vec<&[f64]> = u.iter().map(Vec::as_slice).collect();
        let y = match &self.inner {
            Inner::Report(r) => {
                let FittedModel::Parx(fit) = &r.model else {
                    return Err(raise(
                        Kind::Ident,
                        "the periodic coefficients do not simulate from inputs".into(),
                    ));
                };
                let psi = azimuth
                    .map(|a| signal("azimuth", a))
                    .transpose()?
                    .ok_or_else(|| {
                        raise(
                            Kind::Ident,
                            "a PARX model simulates with the azimuth (azimuth=, rad)".into(),
                        )
                    })?;
                same_length(u.first().map_or(0, Vec::len), "azimuth", psi.len())?;
                py.detach(|| fit.simulate(&refs, &psi))
            }
            Inner::Poly(p) => py
                .detach(|| p.fitted.model.simulate(&refs))
                .map_err(ident_error)?,
        };
        Ok(PyArray1::from_vec(py, y))
    }

    /// k-step-ahead prediction ŷ(t|t−k) from inputs `u` (1-D or samples × inputs) and measured
    /// outputs `y` (polynomial models; PARX: one step, with `azimuth`, rad).
    #[pyo3(signature = (u, y, k=1, azimuth=None))]
    fn predict<'py>(
        &self,
        py: Python<'py>,
        u: &Bound<'py, PyAny>,
        y: &Bound<'py, PyAny>,
        k: usize,
        azimuth: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let y = signal("y", y)?;
        let u = self.inputs(u, Some(y.len()))?;
        let refs: Vec<&[f64]> = u.iter().map(Vec::as_slice).collect();
        let p = match &self.inner {
            Inner::Report(r) => {
                let FittedModel::Parx(fit) = &r.model else {
                    return Err(raise(
                        Kind::Ident,
                        "the periodic coefficients do not predict from inputs".into(),
                    ));
                };
                if k != 1 {
                    return Err(raise(
                        Kind::Ident,
                        format!("k = {k}: a PARX model predicts one step ahead (k = 1)"),
                    ));
                }
                let psi = azimuth
                    .map(|a| signal("azimuth", a))
                    .transpose()?
                    .ok_or_else(|| {
                        raise(
                            Kind::Ident,
                            "a PARX model predicts with the azimuth (azimuth=, rad)".into(),
                        )
                    })?;
                same_length(y.len(), "azimuth", psi.len())?;
                py.detach(|| fit.predict(&y, &refs, &psi))
            }
            Inner::Poly(p) => {
                let m = &p.fitted.model;
                py.detach(|| m.predict(&y, &refs, k)).map_err(ident_error)?
            }
        };
        Ok(PyArray1::from_vec(py, p))
    }

    /// One-step prediction errors ε(t) = (D/C)(A y − Σ (B_i/F_i) u_i) from rest.
    fn residuals<'py>(
        &self,
        py: Python<'py>,
        u: &Bound<'py, PyAny>,
        y: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let y = signal("y", y)?;
        let u = self.inputs(u, Some(y.len()))?;
        let refs: Vec<&[f64]> = u.iter().map(Vec::as_slice).collect();
        let m = self.poly()?;
        let e = py.detach(|| m.residuals(&y, &refs)).map_err(ident_error)?;
        Ok(PyArray1::from_vec(py, e))
    }

    /// The residual tests (docs/model.md §6.5): the residuals' autocorrelation (whiteness) and
    /// their correlation with each input at lags up to `lags`, each against the 99 % band
    /// 2.58/√N — on the fit's data, or on `u`, `y` when given (validation data).
    #[pyo3(signature = (u=None, y=None, lags=VALIDATION_LAGS))]
    fn residual_tests<'py>(
        &self,
        py: Python<'py>,
        u: Option<&Bound<'py, PyAny>>,
        y: Option<&Bound<'py, PyAny>>,
        lags: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let data = match (u, y) {
            (None, None) => match &self.inner {
                Inner::Poly(_) => None,
                Inner::Report(r) => {
                    return match (&r.validation, lags == VALIDATION_LAGS) {
                        (Some(v), true) => validation_dict(py, v),
                        _ => Err(raise(
                            Kind::Ident,
                            format!("a {} model has no residual tests", r.family.label()),
                        )),
                    }
                }
            },
            (Some(u), Some(y)) => {
                let y = signal("y", y)?;
                let u = self.inputs(u, Some(y.len()))?;
                let names = input_names(u.len());
                let data = IoData::new(vec![y], u, self.sample_time(), vec!["y".into()], names)
                    .map_err(ident_error)?;
                Some(data)
            }
            _ => return Err(raise(Kind::Ident, "give both u and y (or neither)".into())),
        };
        let Inner::Poly(p) = &self.inner else {
            return Err(raise(
                Kind::Ident,
                format!("a {} model has no residual tests", self.family_of().label()),
            ));
        };
        let data = data.as_ref().unwrap_or(&p.data);
        let v = py
            .detach(|| validate(&p.fitted.model, data, lags))
            .map_err(ident_error)?;
        validation_dict(py, &v)
    }

    fn __repr__(&self) -> String {
        let params = self.parameter_list();
        let names: Vec<String> = (params.iter())
            .take(8)
            .map(|p| format!("{}={}", p.name, p.value))
            .collect();
        format!(
            "Model({}, loss={}, {}{})",
            self.family_of().name(),
            self.figures().loss,
            names.join(", "),
            if params.len() > 8 { ", …" } else { "" }
        )
    }
}

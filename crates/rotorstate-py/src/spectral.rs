//! Welch spectra over the core's plans (`rotorstate::spectral::WelchSpec`, docs/model.md §7),
//! with scipy.signal's conventions; the Python wrappers in `rotorstate.spectral` give them
//! scipy's signatures.
//!
//! The samples are read in place when the array is contiguous float64 (else copied once), and
//! the interpreter is released while the spectrum is computed.

use num_complex::Complex64;
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use rotorstate::spectral::{Detrend, Scaling, SpectralError, WelchPlan, WelchSpec, Window};

use crate::errors::{error, raise, Kind};

/// One of the core's named choices, or the one-line error naming the argument.
fn named<T: std::str::FromStr<Err = rotorstate::config::ConfigError>>(
    what: &str,
    text: &str,
) -> PyResult<T> {
    text.parse::<T>().map_err(|e| {
        raise(
            Kind::Spectral,
            format!(
                "{what} = {text:?}: {}",
                rotorstate_report::render::one_line(&e)
            ),
        )
    })
}

/// The specification from the arguments: `window` `hann` or `boxcar`, or `exponential` with
/// `tau` (samples); `detrend` `constant` or `none`; `scaling` `density` or `spectrum`.
fn spec(
    fs: f64,
    window: &str,
    tau: Option<f64>,
    nperseg: i64,
    noverlap: Option<i64>,
    detrend: &str,
    scaling: &str,
) -> PyResult<WelchSpec> {
    let samples = |name: &str, n: i64| {
        usize::try_from(n).map_err(|_| {
            raise(
                Kind::Spectral,
                format!("{name} = {n} must be a number of samples (≥ 0)"),
            )
        })
    };
    let nperseg = samples("nperseg", nperseg)?;
    let noverlap = noverlap.map(|n| samples("noverlap", n)).transpose()?;
    let window = match (window, tau) {
        ("exponential", Some(tau)) => Window::Exponential { tau },
        ("exponential", None) => {
            return Err(raise(
                Kind::Spectral,
                "window = \"exponential\" needs its decay constant tau (samples)".into(),
            ))
        }
        (w, _) => named::<Window>("window", w)?,
    };
    Ok(WelchSpec {
        fs,
        nperseg,
        noverlap,
        window,
        detrend: named::<Detrend>("detrend", detrend)?,
        scaling: named::<Scaling>("scaling", scaling)?,
    })
}

/// Frequencies (Hz) and one value per frequency.
type Spectrum<'py, T> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<T>>);

/// The samples of `x`: borrowed when contiguous, else a copy.
fn samples<'a>(x: &'a PyReadonlyArray1<'_, f64>, copy: &'a mut Vec<f64>) -> &'a [f64] {
    match x.as_slice() {
        Ok(s) => s,
        Err(_) => {
            *copy = x.as_array().to_vec();
            copy
        }
    }
}

/// `compute` on a plan of `spec` for `len` samples, with the interpreter released: the plan's
/// frequencies (Hz) and the values, as numpy arrays.
fn spectrum<'py, T: numpy::Element + Send>(
    py: Python<'py>,
    spec: &WelchSpec,
    len: usize,
    compute: impl FnOnce(&mut WelchPlan) -> Result<Vec<T>, SpectralError> + Send,
) -> PyResult<Spectrum<'py, T>> {
    let (f, v) = py
        .detach(|| {
            let mut plan = spec.plan_for(len)?;
            let v = compute(&mut plan)?;
            Ok::<_, SpectralError>((plan.frequencies(), v))
        })
        .map_err(|e| error(Kind::Spectral, &e))?;
    Ok((PyArray1::from_vec(py, f), PyArray1::from_vec(py, v)))
}

/// `(f, Pxx)`: one-sided PSD of `x` by Welch's method (`x`'s unit²/Hz for `density`, unit² for
/// `spectrum`), frequencies in Hz.
#[pyfunction]
#[pyo3(signature = (x, fs, window, tau, nperseg, noverlap, detrend, scaling))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn welch<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    fs: f64,
    window: &str,
    tau: Option<f64>,
    nperseg: i64,
    noverlap: Option<i64>,
    detrend: &str,
    scaling: &str,
) -> PyResult<Spectrum<'py, f64>> {
    let spec = spec(fs, window, tau, nperseg, noverlap, detrend, scaling)?;
    let mut copy = Vec::new();
    let x = samples(&x, &mut copy);
    spectrum(py, &spec, x.len(), |plan| plan.psd(x))
}

/// `(f, Pxy)`: one-sided cross spectral density `⟨conj(X)·Y⟩` of `x` and `y` (unit_x·unit_y/Hz
/// or unit_x·unit_y), complex, frequencies in Hz.
#[pyfunction]
#[pyo3(signature = (x, y, fs, window, tau, nperseg, noverlap, detrend, scaling))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn csd<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    y: PyReadonlyArray1<'py, f64>,
    fs: f64,
    window: &str,
    tau: Option<f64>,
    nperseg: i64,
    noverlap: Option<i64>,
    detrend: &str,
    scaling: &str,
) -> PyResult<Spectrum<'py, Complex64>> {
    let spec = spec(fs, window, tau, nperseg, noverlap, detrend, scaling)?;
    let (mut cx, mut cy) = (Vec::new(), Vec::new());
    let (x, y) = (samples(&x, &mut cx), samples(&y, &mut cy));
    spectrum(py, &spec, x.len(), |plan| plan.csd(x, y))
}

/// `(f, Cxy)`: magnitude-squared coherence `|Pxy|²/(Pxx Pyy)` of `x` and `y`, in [0, 1],
/// frequencies in Hz.
#[pyfunction]
#[pyo3(signature = (x, y, fs, window, tau, nperseg, noverlap, detrend))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn coherence<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    y: PyReadonlyArray1<'py, f64>,
    fs: f64,
    window: &str,
    tau: Option<f64>,
    nperseg: i64,
    noverlap: Option<i64>,
    detrend: &str,
) -> PyResult<Spectrum<'py, f64>> {
    let spec = spec(fs, window, tau, nperseg, noverlap, detrend, "density")?;
    let (mut cx, mut cy) = (Vec::new(), Vec::new());
    let (x, y) = (samples(&x, &mut cx), samples(&y, &mut cy));
    spectrum(py, &spec, x.len(), |plan| plan.coherence(x, y))
}

/// `(f, H)`: the frequency response of `y` to `x` by Welch's method (unit_y/unit_x, complex),
/// `H1 = Pxy/Pxx` (unbiased by output noise) or, with `estimator = "H2"`, `H2 = Pyy/Pyx`
/// (unbiased by input noise); frequencies in Hz (docs/model.md §7.1). A channel without power
/// is refused (the ratio is 0/0).
#[pyfunction]
#[pyo3(signature = (x, y, fs, window, tau, nperseg, noverlap, detrend, estimator))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn frf<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    y: PyReadonlyArray1<'py, f64>,
    fs: f64,
    window: &str,
    tau: Option<f64>,
    nperseg: i64,
    noverlap: Option<i64>,
    detrend: &str,
    estimator: &str,
) -> PyResult<Spectrum<'py, Complex64>> {
    let h2 = match estimator {
        "H1" | "h1" => false,
        "H2" | "h2" => true,
        other => {
            return Err(raise(
                Kind::Spectral,
                format!("estimator = {other:?}: expected \"H1\" or \"H2\""),
            ))
        }
    };
    let spec = spec(fs, window, tau, nperseg, noverlap, detrend, "density")?;
    let (mut cx, mut cy) = (Vec::new(), Vec::new());
    let (x, y) = (samples(&x, &mut cx), samples(&y, &mut cy));
    spectrum(py, &spec, x.len(), |plan| {
        let s = plan.cross_spectra(x, y)?;
        Ok(if h2 { s.h2() } else { s.h1() })
    })
}

//! The exceptions of the Python package: `RotorstateError(ValueError)` and one subclass per
//! kind of fault, each carrying the one-line message the command line prints after `error: `
//! (`rotorstate_report::render::one_line`: the error and its causes on one line).

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

create_exception!(
    rotorstate,
    RotorstateError,
    PyValueError,
    "Any error rotorstate reports about its input: the message is the one line the command line prints after `error: `."
);
create_exception!(
    rotorstate,
    ConfigError,
    RotorstateError,
    "A configuration (preset, TOML file or override) is wrong: the message names the source, the key, the value and what was expected."
);
create_exception!(
    rotorstate,
    ModelError,
    RotorstateError,
    "The rotor, blade or sensor model cannot be built from a checked configuration (modes, sensors, filters)."
);
create_exception!(
    rotorstate,
    SimulationError,
    RotorstateError,
    "A simulation cannot be built or run."
);
create_exception!(
    rotorstate,
    RecordError,
    RotorstateError,
    "A table or its file is unusable: unreadable, ragged, non-finite, a missing column, or a write that failed."
);
create_exception!(
    rotorstate,
    SpectralError,
    RotorstateError,
    "A spectral specification or its data is wrong (segment longer than the data, non-finite sample, zero power)."
);
create_exception!(
    rotorstate,
    IdentError,
    RotorstateError,
    "An identification problem or its data is wrong."
);
create_exception!(
    rotorstate,
    EstimateError,
    RotorstateError,
    "An estimator, spillover analysis or placement search cannot be done."
);
create_exception!(
    rotorstate,
    DaqError,
    RotorstateError,
    "Telemetry, tagged words, a channel map, calibration or impact-test data are unusable."
);

/// The exception class an error is raised as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// [`RotorstateError`] itself.
    Any,
    /// [`ConfigError`].
    Config,
    /// [`ModelError`].
    Model,
    /// [`SimulationError`].
    Simulation,
    /// [`RecordError`].
    Record,
    /// [`SpectralError`].
    Spectral,
    /// [`IdentError`].
    Ident,
    /// [`EstimateError`].
    Estimate,
    /// [`DaqError`].
    Daq,
}

/// `message` raised as the exception of `kind`.
pub(crate) fn raise(kind: Kind, message: String) -> PyErr {
    match kind {
        Kind::Any => RotorstateError::new_err(message),
        Kind::Config => ConfigError::new_err(message),
        Kind::Model => ModelError::new_err(message),
        Kind::Simulation => SimulationError::new_err(message),
        Kind::Record => RecordError::new_err(message),
        Kind::Spectral => SpectralError::new_err(message),
        Kind::Ident => IdentError::new_err(message),
        Kind::Estimate => EstimateError::new_err(message),
        Kind::Daq => DaqError::new_err(message),
    }
}

/// The error `e` raised as `kind`, with the command line's one-line message.
pub(crate) fn error(kind: Kind, e: &(dyn std::error::Error + 'static)) -> PyErr {
    raise(kind, rotorstate_report::render::one_line(e))
}

/// The kind of a core error, by the module that reported it.
pub(crate) fn core_kind(e: &rotorstate::Error) -> Kind {
    use rotorstate::Error as E;
    match e {
        E::Config(_) => Kind::Config,
        E::Blade(_) | E::Sensor(_) | E::Lti(_) | E::Rotor(_) => Kind::Model,
        E::Spectral(_) => Kind::Spectral,
        E::Ident(_) => Kind::Ident,
        E::Sim(_) => Kind::Simulation,
        E::Estimate(_) | E::Spillover(_) | E::Placement(_) => Kind::Estimate,
        E::Daq(_) | E::ModalTest(_) => Kind::Daq,
        _ => Kind::Any,
    }
}

/// Errors of the libraries turned into the package's exceptions.
pub(crate) trait IntoPyErr {
    /// The exception, with the command line's message.
    fn into_py_err(self) -> PyErr;
}

macro_rules! kind_of {
    ($($t:ty => $k:expr),* $(,)?) => {
        $(impl IntoPyErr for $t {
            fn into_py_err(self) -> PyErr {
                error($k, &self)
            }
        })*
    };
}

kind_of! {
    rotorstate::config::ConfigError => Kind::Config,
    rotorstate_io::config::LoadError => Kind::Config,
    rotorstate::blade::BladeError => Kind::Model,
    rotorstate::spectral::SpectralError => Kind::Spectral,
    rotorstate::record::RecordError => Kind::Record,
    rotorstate_io::record::RecordIoError => Kind::Record,
    rotorstate_io::InputError => Kind::Record,
    rotorstate::sim::SimError => Kind::Simulation,
}

impl IntoPyErr for rotorstate::Error {
    fn into_py_err(self) -> PyErr {
        error(core_kind(&self), &self)
    }
}

impl IntoPyErr for rotorstate_io::simulate::SimulateFileError {
    fn into_py_err(self) -> PyErr {
        use rotorstate_io::simulate::SimulateFileError as E;
        let kind = match &self {
            E::Record(_) => Kind::Record,
            _ => Kind::Simulation,
        };
        error(kind, &self)
    }
}

/// `Result` of a library call as a Python result.
pub(crate) trait OrRaise<T> {
    /// The value, or the error as the package's exception.
    fn or_raise(self) -> PyResult<T>;
}

impl<T, E: IntoPyErr> OrRaise<T> for Result<T, E> {
    fn or_raise(self) -> PyResult<T> {
        self.map_err(IntoPyErr::into_py_err)
    }
}

/// Add the exception classes to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("RotorstateError", py.get_type::<RotorstateError>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("ModelError", py.get_type::<ModelError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("RecordError", py.get_type::<RecordError>())?;
    m.add("SpectralError", py.get_type::<SpectralError>())?;
    m.add("IdentError", py.get_type::<IdentError>())?;
    m.add("EstimateError", py.get_type::<EstimateError>())?;
    m.add("DaqError", py.get_type::<DaqError>())?;
    Ok(())
}

/// The exception class of a study's error, by the module that reported it.
pub(crate) fn study_error(e: &rotorstate::study::StudyError) -> Kind {
    use rotorstate::study::StudyError as S;
    match e {
        S::Sim(_) => Kind::Simulation,
        S::Estimate(_) | S::Placement(_) => Kind::Estimate,
        S::Ident(_) => Kind::Ident,
        S::Blade(_) | S::Sensor(_) => Kind::Model,
        S::Options(_) | S::Setup(_) => Kind::Config,
        _ => Kind::Any,
    }
}

"""Type stubs of the native module ``rotorstate._rotorstate`` (built from crates/rotorstate-py).

Units are SI unless a name says otherwise; see docs/model.md of the repository.
"""

from os import PathLike
from typing import Any, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, PathLike[str]]
_Value = Union[str, int, float, bool, Sequence[Union[str, int, float, bool]]]

class RotorstateError(ValueError):
    """Any error rotorstate reports about its input, with the command line's one-line message."""

class ConfigError(RotorstateError):
    """A configuration (preset, TOML file or override) is wrong."""

class ModelError(RotorstateError):
    """The rotor, blade or sensor model cannot be built (modes, sensors, filters)."""

class SimulationError(RotorstateError):
    """A simulation cannot be built or run."""

class RecordError(RotorstateError):
    """A table or its file is unusable (unreadable, ragged, non-finite, a missing column)."""

class SpectralError(RotorstateError):
    """A spectral specification or its data is wrong."""

class IdentError(RotorstateError):
    """An identification problem or its data is wrong."""

class EstimateError(RotorstateError):
    """An estimator, spillover analysis or placement search cannot be done."""

class DaqError(RotorstateError):
    """Telemetry, a channel map, calibration or impact-test data are unusable."""

class Config:
    """A configuration: its source (``preset NAME`` or a file), its TOML text as read, and the
    ``key=value`` overrides applied to it, in order (the command line's ``--set``)."""

    @staticmethod
    def preset(name: str) -> Config:
        """An embedded configuration: ``"bittanti-lovera"`` or ``"prdl"``."""
    @staticmethod
    def from_toml(path: _Path) -> Config:
        """A TOML configuration file, read once and parsed (errors located as ``file:line:col``)."""
    def set(self, key: str, value: _Value) -> Config:
        """Override one key as ``--set key=value`` does (``set("rotor.speed", "8 Hz")``); the
        configuration is checked with it and left unchanged if the check fails. Returns self."""
    def update(self, values: Mapping[str, _Value]) -> Config:
        """Override several keys at once, checked together. Returns self."""
    def check(self) -> None:
        """Check the whole configuration as a run does; raises :class:`ConfigError`."""
    def to_toml(self) -> str:
        """The TOML text after the overrides (what a simulated table carries)."""
    @property
    def source(self) -> str:
        """``preset NAME`` or the file's path."""
    @property
    def overrides(self) -> list[str]:
        """The overrides applied, as ``key=value`` texts."""

class Table:
    """Named float64 columns of equal length with units and metadata (a Record). Read by
    pyarrow, pandas, polars and DuckDB through ``__arrow_c_stream__``."""

    @property
    def columns(self) -> list[str]:
        """The column names, in order (the unit is the last part of each name)."""
    @property
    def units(self) -> dict[str, str]:
        """``{name: unit}`` (``""`` unknown, ``"1"`` dimensionless)."""
    @property
    def metadata(self) -> dict[str, str]:
        """Key-value metadata: ``rotorstate.config`` (TOML), ``rotorstate.seed``,
        ``rotorstate.source``, ``rotorstate.version``, ``rotorstate.units`` (JSON), …"""
    @property
    def config(self) -> Optional[str]:
        """The configuration's TOML text the table was made with, if any."""
    @property
    def num_rows(self) -> int:
        """The number of rows (samples)."""
    def __len__(self) -> int: ...
    def __contains__(self, name: str) -> bool: ...
    def __getitem__(self, name: str) -> npt.NDArray[np.float64]:
        """A column as a new float64 array, in its unit (``units[name]``)."""
    def to_numpy(self) -> npt.NDArray[np.float64]:
        """The table as a new rows × columns float64 array."""
    def __arrow_c_stream__(self, requested_schema: Optional[object] = None) -> object:
        """The table as an Arrow C stream PyCapsule (``arrow_array_stream``)."""
    def __arrow_c_schema__(self) -> object:
        """The table's Arrow schema as a PyCapsule (``arrow_schema``)."""
    @staticmethod
    def from_arrow(data: Any) -> Table:
        """A table from any object with ``__arrow_c_stream__`` of float64 columns, no nulls."""

def blade_modes(
    config: Config, omega: Optional[Union[float, str]] = None, points: int = 101
) -> dict[str, Any]:
    """The blade's modes at ``omega`` (rad/s or a text with a unit) as a dict; see
    ``rotorstate.BladeModes`` for the keys and their units."""

def simulate(
    config: Config,
    duration: Optional[Union[float, str]] = None,
    rate: Optional[float] = None,
    snr: Optional[float] = None,
    seed: Optional[int] = 0,
    sensors: Optional[Sequence[Union[float, str]]] = None,
) -> Table:
    """Run the rotor simulator into a Table: ``duration`` s (or a text with a unit), ``rate``
    Hz, ``snr`` dB, ``seed``, ``sensors`` radius fractions or lengths with a unit; ``None``
    keeps the configuration's value."""

def read(path: _Path) -> Table:
    """Read one of the project's CSV or Parquet tables (by extension)."""

def write(table: Any, path: _Path) -> None:
    """Write a Table (or any Arrow table of float64 columns) to CSV or Parquet, atomically."""

def welch(
    x: npt.NDArray[np.float64],
    fs: float,
    window: str,
    tau: Optional[float],
    nperseg: int,
    noverlap: Optional[int],
    detrend: str,
    scaling: str,
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """``(f Hz, Pxx unit²/Hz or unit²)``; see ``rotorstate.spectral.welch``."""

def csd(
    x: npt.NDArray[np.float64],
    y: npt.NDArray[np.float64],
    fs: float,
    window: str,
    tau: Optional[float],
    nperseg: int,
    noverlap: Optional[int],
    detrend: str,
    scaling: str,
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.complex128]]:
    """``(f Hz, Pxy)`` complex; see ``rotorstate.spectral.csd``."""

def coherence(
    x: npt.NDArray[np.float64],
    y: npt.NDArray[np.float64],
    fs: float,
    window: str,
    tau: Optional[float],
    nperseg: int,
    noverlap: Optional[int],
    detrend: str,
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """``(f Hz, Cxy)`` in [0, 1]; see ``rotorstate.spectral.coherence``."""

def frf(
    x: npt.NDArray[np.float64],
    y: npt.NDArray[np.float64],
    fs: float,
    window: str,
    tau: Optional[float],
    nperseg: int,
    noverlap: Optional[int],
    detrend: str,
    estimator: str,
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.complex128]]:
    """``(f Hz, H)`` complex, unit_y/unit_x; see ``rotorstate.spectral.frf``."""

def campbell(
    config: Config,
    omega_max: Optional[Union[float, str]] = None,
    points: int = 100,
    per_rev: int = 8,
    margin: float = 10.0,
) -> dict:
    """What ``rotorstate campbell --json`` prints; see ``rotorstate.campbell``."""

def sensitivity(
    config: Config,
    stations: Optional[List[Union[float, str]]] = None,
    modes: Optional[int] = None,
    omega: Optional[Union[float, str]] = None,
    dimensional: bool = False,
) -> dict:
    """What ``rotorstate sensors --json`` prints; see ``rotorstate.sensitivity``."""

# ---- Estimators, spillover and placement, identification (issue #14, part 2) ----

_F64 = npt.NDArray[np.float64]
_Station = Union[float, str]
_Speed = Union[float, str]

class _Estimator:
    """What every estimator shares: streaming ``step``, batch ``run``, ``reset``."""

    def step(self, accelerations: _F64, azimuth: float) -> Tuple[_F64, _F64]:
        """One scan: ``accelerations`` one per sensor (m/s², in the stations' order) and the
        blade's ``azimuth`` (rad). Returns ``(q, qd)``, one per mode (dimensionless, 1/s)."""
    def run(
        self, accelerations: _F64, azimuth: _F64, return_valid: bool = False
    ) -> Any:
        """A batch: ``accelerations`` samples × sensors (m/s²; C-contiguous float64 read in
        place), ``azimuth`` one per sample (rad), streamed on from the current state with the
        GIL released. ``(q, qd)`` samples × modes, plus the validity per sample when
        ``return_valid``."""
    def reset(self) -> None:
        """Forget all state (filter memory, held samples, counts)."""
    @property
    def valid(self) -> bool:
        """Whether the last step's estimate is valid (false while settling)."""
    @property
    def diagnostics(self) -> dict[str, int]:
        """Stream counts: samples, flagged samples, non-finite and saturated values, gaps, resets."""
    @property
    def modes(self) -> int:
        """Modes K estimated."""
    @property
    def sensors(self) -> int:
        """Sensors (accelerations per scan)."""
    @property
    def stations(self) -> _F64:
        """Sensor stations, m from the rotation axis."""
    @property
    def stations_fraction(self) -> _F64:
        """Sensor stations, radius fractions x/R."""
    @property
    def rotor_speed(self) -> float:
        """Rotor speed Ω of the design, rad/s."""
    @property
    def rate(self) -> float:
        """Sample rate, Hz."""
    @property
    def harmonics(self) -> int:
        """Harmonics 1..H of the design."""

class InverseFilter(_Estimator):
    """The inverse-model filter of Bittanti & Lovera (docs/model.md §3.2): K sensors, K modes."""

    @staticmethod
    def design(
        config: Config, modes: int = 2, sensors: Optional[Sequence[_Station]] = None,
        error_bound: float = 0.05, metric: str = "magnitude", alpha: Optional[float] = None,
        harmonics: int = 8, rate: float = 1000.0, omega: Optional[_Speed] = None,
    ) -> InverseFilter:
        """Design as ``rotorstate design-filter``: stations as radius fractions or lengths with
        a unit (default the configuration's first K); α by the design rule (``error_bound`` on
        the ``metric`` error, magnitude or complex) or ``alpha`` per rev; ``rate`` Hz."""
    @property
    def alpha(self) -> float:
        """Degree of stability α, rad/s."""
    @property
    def alpha_per_rev(self) -> float:
        """α/Ω, per rev."""
    @property
    def error_bound(self) -> Optional[float]:
        """The design rule's bound, or None for a given α."""
    @property
    def poles(self) -> npt.NDArray[np.complex128]:
        """Filter poles (roots of d_α), rad/s."""
    @property
    def det_roots(self) -> npt.NDArray[np.complex128]:
        """Roots of det D_K(s), rad/s."""
    @property
    def condition_number(self) -> float:
        """Condition number of the mode-shape matrix [η_j(x_i)]."""
    @property
    def magnitude_error(self) -> _F64:
        """ε(α, n) = 1 − |g(jnΩ)| at n = 1..H (signed)."""
    @property
    def complex_error(self) -> _F64:
        """‖F_d D_K − I‖₂ of the digital filter at n = 1..H."""
    @property
    def report(self) -> dict[str, Any]:
        """The design report, as ``design-filter --json`` prints it."""

class KinematicObserver(_Estimator):
    """The kinematic observer (docs/model.md §3.1): 2K sensors, K modes."""

    @staticmethod
    def design(
        config: Config, modes: int = 1, sensors: Optional[Sequence[_Station]] = None,
        harmonics: int = 8, rate: float = 1000.0, omega: Optional[_Speed] = None,
    ) -> KinematicObserver:
        """Design with the thesis's gains (default stations: the configuration's first 2K)."""
    @property
    def gains(self) -> _F64:
        """Gains per mode, modes × 2: l1 (1/s), l2 (1/s²)."""
    @property
    def condition_number(self) -> float:
        """Condition number of the non-dimensional sensitivity matrix."""
    @property
    def report(self) -> dict[str, Any]:
        """The design report."""

class HarmonicEstimator(_Estimator):
    """The harmonic estimator of the periodic steady state (docs/model.md §3.3)."""

    @staticmethod
    def design(
        config: Config, modes: int = 1, sensors: Optional[Sequence[_Station]] = None,
        harmonics: int = 8, rate: float = 1000.0, arrangement: str = "inverse",
        omega: Optional[_Speed] = None,
    ) -> HarmonicEstimator:
        """Design (``arrangement`` inverse: K sensors, kinematic: 2K)."""
    @property
    def revolutions(self) -> int:
        """Complete revolutions seen."""
    def last_harmonic(self, j: int, n: int) -> Optional[complex]:
        """The last revolution's harmonic n of mode j (both from 1), or None."""

def estimate(
    table: Table, method: str, config: Optional[Config], modes: int,
    sensors: Optional[Sequence[int]], error_bound: float, metric: str,
    alpha: Optional[float], harmonics: int, keep: bool, return_summary: bool,
) -> Any:
    """``rotorstate estimate`` on a table; see ``rotorstate.estimate``."""

def spillover(
    config: Config, modes: int = 1, sensors: Optional[Sequence[_Station]] = None,
    method: str = "inverse", harmonics: int = 8, omega: Optional[_Speed] = None,
) -> dict[str, Any]:
    """``rotorstate spillover --json`` as a dict; see ``rotorstate.spillover``."""

def place_sensors(
    config: Config, count: int, modes: Optional[int] = None, objective: str = "spillover",
    method: str = "inverse", bounds: Optional[Tuple[float, float]] = None,
    min_spacing: float = 0.05, fixed: Optional[Sequence[float]] = None,
    candidates: Optional[Sequence[float]] = None, grid: int = 50, harmonics: int = 8,
    max_evaluations: int = ..., omega: Optional[_Speed] = None,
) -> dict[str, Any]:
    """``rotorstate place --json`` as a dict; see ``rotorstate.place``."""

class Model:
    """An identified model (``rotorstate.identify``): the report of ``identify --json`` and the
    polynomials in q⁻¹ (monic ones with their leading 1)."""

    @property
    def family(self) -> str:
        """``arx``, ``bj``, ``oe``, ``armax``, ``parx`` or ``periodic``."""
    @property
    def ts(self) -> float:
        """Sample time, s."""
    @property
    def a(self) -> _F64:
        """A(q⁻¹), monic (``[1]`` for BJ, OE)."""
    @property
    def b(self) -> _F64:
        """B(q⁻¹) with the delay's leading zeros (inputs × coefficients for several inputs)."""
    @property
    def c(self) -> _F64:
        """C(q⁻¹), monic."""
    @property
    def d(self) -> _F64:
        """D(q⁻¹), monic."""
    @property
    def f(self) -> _F64:
        """F(q⁻¹), monic (inputs × coefficients for several inputs)."""
    @property
    def nk(self) -> list[int]:
        """Input delays, samples."""
    @property
    def parameter_names(self) -> list[str]:
        """Parameter names in estimator order (a…, b…, c…, d…, f…)."""
    @property
    def parameters(self) -> _F64:
        """Parameter values."""
    @property
    def std_errors(self) -> _F64:
        """Standard errors √diag(covariance) (NaN where the estimator gives none)."""
    @property
    def loss(self) -> float:
        """V = (1/N) Σ ε², output unit²."""
    @property
    def fpe(self) -> float:
        """Akaike's final prediction error, output unit²."""
    @property
    def aic(self) -> float:
        """N ln V + 2d."""
    @property
    def samples(self) -> int:
        """Samples N of the criterion."""
    @property
    def fit_one_step_percent(self) -> float:
        """One-step prediction fit, %."""
    @property
    def fit_simulation_percent(self) -> Optional[float]:
        """Simulation fit, %."""
    @property
    def stable(self) -> bool:
        """Whether every pole is inside the unit circle (Floquet multipliers for periodic models)."""
    @property
    def warnings(self) -> list[str]:
        """Doubts a reader must see."""
    @property
    def poles(self) -> npt.NDArray[np.complex128]:
        """Poles of the input-to-output dynamics, z-plane."""
    @property
    def pole_frequency_hz(self) -> _F64:
        """|ln(z)/ts| / 2π, Hz."""
    @property
    def pole_damping_ratio(self) -> _F64:
        """−Re(s)/|s|."""
    @property
    def pole_per_rev(self) -> _F64:
        """Frequencies per rev (NaN without a rotor speed)."""
    @property
    def simulation(self) -> Optional[_F64]:
        """The output simulated from the fit's inputs."""
    @property
    def report(self) -> dict[str, Any]:
        """The report as ``identify --json`` prints it."""
    def simulate(self, u: Any, azimuth: Optional[Any] = None) -> _F64:
        """Noise-free simulation from rest, Σ B_i/(A F_i) u_i (PARX: with ``azimuth``, rad)."""
    def predict(self, u: Any, y: Any, k: int = 1, azimuth: Optional[Any] = None) -> _F64:
        """k-step-ahead prediction ŷ(t|t−k)."""
    def residuals(self, u: Any, y: Any) -> _F64:
        """One-step prediction errors (D/C)(A y − Σ (B_i/F_i) u_i)."""
    def residual_tests(
        self, u: Optional[Any] = None, y: Optional[Any] = None, lags: int = 25
    ) -> dict[str, Any]:
        """Residual whiteness and residual–input correlation against the 99 % band 2.58/√N."""

def fit_poly(
    family: str, y: Any, u: Any, orders: Sequence[int], ts: float = 1.0,
    transient_samples: int = 0, detrend: bool = False, rotor_speed: Optional[float] = None,
) -> Model:
    """A polynomial model; see ``rotorstate.identify``."""

def fit_parx(
    y: Any, u: Any, orders: Sequence[int], azimuth: Any, harmonics: Optional[int] = None,
    per_phase: Optional[int] = None, ts: float = 1.0, detrend: bool = False,
) -> Model:
    """A PARX model; see ``rotorstate.identify.parx``."""

def fit_periodic(
    table: Table, blade: int = 1, modes: int = 1, harmonics: int = 2, forgetting: float = 1.0,
    coupled: bool = False, suffix: str = "", blades: Optional[int] = None,
) -> Model:
    """The periodic flap/bending coefficients; see ``rotorstate.identify.periodic``."""
class MonteCarlo:
    """The robustness Monte Carlo of the bittanti-lovera study (``rotorstate study
    --monte-carlo``): run ``i`` depends only on the configuration, ``record_s`` and the seed
    ``seed·1000003 + i``. Picklable (rebuilt from its configuration where it is unpickled)."""

    def __init__(self, config: Config, record_s: float = 40.0, seed: int = 1) -> None:
        """``record_s``: each run's identification record, s; ``seed``: the master seed."""
    def run_one(self, index: int) -> dict[str, Any]:
        """Run ``index``: ``index``, ``seed``, ``station_error`` (x/R), ``approximate_shapes``,
        ``error_covariance`` (rad²), ``fpe`` (rad²), ``flap_rms_error`` (rad)."""
    def run(self, runs: int) -> dict[str, Any]:
        """Runs ``0..runs`` in parallel in this process (rayon) and their summary."""
    def summarise(self, rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
        """The summary of rows from ``run_one``: ``runs``, ``seed``, ``snr_db`` (dB),
        ``station_error_std`` (x/R), ``approximate_shape_fraction``, ``error_covariance`` and
        ``fpe`` (rad²), ``flap_rms_error`` (rad) as ``{"p5", "p50", "p95"}``, and ``rows``
        sorted by index."""
    def check_runs(self, runs: int) -> int:
        """``runs`` checked (0 to 10000, else :class:`ConfigError`)."""
    @property
    def config(self) -> Config: ...
    @property
    def record_s(self) -> float:
        """Each run's identification record, s."""
    @property
    def seed(self) -> int:
        """The master seed."""

def _config_state(config: Config) -> Tuple[str, str, list[str], str]: ...
def _config_from_state(source: str, text: str, overrides: Sequence[str], base: _Path) -> Config: ...
def _table_state(
    table: Table,
) -> Tuple[list[str], list[str], list[npt.NDArray[np.float64]], dict[str, str]]: ...
def _table_from_state(
    names: Sequence[str],
    units: Sequence[str],
    columns: Sequence[npt.NDArray[np.float64]],
    metadata: Mapping[str, str],
) -> Table: ...

def study(
    config: Config,
    out: Optional[_Path] = None,
    quick: bool = False,
    monte_carlo: Optional[int] = None,
    seed: Optional[int] = None,
) -> dict[str, Any]:
    """``rotorstate study``: its ``metrics.json`` as a dict; ``out`` also writes the report
    directory. See ``rotorstate.study``."""

def daq_decode(
    path: _Path, format: str, max_sync_errors: int, check: int, flywheel: int, frame_rate: float
) -> Table:
    """``rotorstate daq decode --out``; see ``rotorstate.daq.decode``."""

def daq_channels(
    path: _Path, format: str, map: Optional[_Path], rate: float, mask: Optional[str]
) -> Table:
    """``rotorstate daq channels --out``; see ``rotorstate.daq.channels``."""

def calibrate_balance(
    cases: _Path, apply: Optional[_Path] = None, zero_row: int = 1
) -> dict[str, Any]:
    """The sting-balance calibration ``y = H x`` by least squares from a load-case CSV
    (``rotorstate calibrate balance``): ``components``, ``h`` (6×6, load unit per V),
    ``standard_errors``, ``residual_std`` and ``residual_rms`` (loads' units), ``samples``,
    ``condition_number``, ``cases``, and ``loads`` (samples × 6) of the run ``apply`` zeroed at
    its row ``zero_row`` (from 1), else None."""

def import_elastodyn(path: _Path) -> str:
    """An OpenFAST ElastoDyn blade file as the ``[blade]`` section of a configuration (TOML
    text, what ``rotorstate import elastodyn`` prints): mass per length kg/m, flap stiffness
    N·m², damping ratios, the shape coefficients as commented ``[[blade.shape]]`` entries."""

def modal_test(
    input: _Path,
    format: Optional[str] = None,
    force_window: Optional[Union[float, str]] = None,
    exp_window: Optional[Union[float, str]] = None,
    modes: int = 2,
    critical_f: float = 4.7,
    max_power: int = 8,
    double_hit_fraction: float = 0.1,
    force_full_scale: Optional[float] = None,
    response_full_scale: Optional[float] = None,
    max_frequency: Optional[float] = None,
) -> dict[str, Any]:
    """Impact-test processing as ``rotorstate modal-test --json``: hits, FRFs, natural
    frequencies (Hz), damping ratios, shapes and their fits, and ``blade_shape_toml``."""

"""rotorstate: blade modal states of a spinning rotor, from Python.

A thin layer over the Rust crates of the same name (the numerics stay in Rust):

- :class:`Config` — a configuration (``Config.preset("bittanti-lovera")``,
  ``Config.from_toml(path)``) with the command line's ``--set`` overrides
  (``config.set("rotor.speed", "8 Hz")``) and ``config.to_toml()``;
- :func:`blade_modes` — the blade's modes at a rotor speed (``rotorstate blade``);
- :func:`simulate` — the rotor simulator into a :class:`Table`, which pyarrow, pandas, polars and
  DuckDB read through the Arrow PyCapsule interface (``pyarrow.table(t)``, ``polars.DataFrame(t)``);
- :func:`read`, :func:`write` — the project's CSV and Parquet files;
- :mod:`rotorstate.spectral` — ``welch``, ``csd``, ``coherence`` with scipy.signal's signatures;
- :mod:`rotorstate.estimators` — :class:`InverseFilter`, :class:`KinematicObserver`,
  :class:`HarmonicEstimator` (``.step``, ``.run``), :func:`estimate`, :func:`spillover`,
  :func:`place`;
- :mod:`rotorstate.identify` — ``arx``, ``bj``, ``oe``, ``armax``, ``parx``, ``periodic``;
- :func:`campbell`, :func:`sensitivity` — the Campbell diagram and what accelerometers see;
- :mod:`rotorstate.daq` — telemetry (``decode``, ``channels``); :func:`calibrate_balance` (the
  sting balance); :func:`modal_test` (impact testing); :func:`import_elastodyn` (an OpenFAST
  blade file as a ``[blade]`` section);
  :func:`study` — what ``rotorstate study`` runs, its ``metrics.json`` as a dict;
- :class:`MonteCarlo` — the study's robustness Monte Carlo, run by run or in parallel, and
  :mod:`rotorstate.campaign` — it, placement searches and recordings on Dask.

Units are SI throughout (docs/model.md of the repository); every column's unit is in its name
(``time_s``, ``b1_acc1_mps2``) and in ``Table.units``.

Errors are raised as :class:`RotorstateError` (a :class:`ValueError`) or one of its subclasses,
with the one-line message the command line prints.
"""

from __future__ import annotations

from dataclasses import dataclass
import os
from typing import Optional, Sequence, Union

import numpy as np

from . import _rotorstate
from ._rotorstate import (
    Config,
    ConfigError,
    DaqError,
    EstimateError,
    IdentError,
    ModelError,
    MonteCarlo,
    RecordError,
    RotorstateError,
    SimulationError,
    SpectralError,
    Table,
    calibrate_balance,
    import_elastodyn,
    modal_test,
    read,
    simulate,
    write,
)
from . import daq, spectral

# Campaigns: a Config is pickled as its source, TOML text and overrides, a Table as its names,
# units, float64 columns and metadata (for Dask workers).
import copyreg as _copyreg

_copyreg.pickle(Config, lambda c: (_rotorstate._config_from_state, _rotorstate._config_state(c)))
_copyreg.pickle(Table, lambda t: (_rotorstate._table_from_state, _rotorstate._table_state(t)))

# Estimators, spillover and placement, identification (issue #14, part 2).
from . import estimators, identify
from .estimators import (
    HarmonicEstimator,
    InverseFilter,
    KinematicObserver,
    estimate,
    place,
    spillover,
)

__version__: str = _rotorstate.__version__

__all__ = [
    "BladeModes",
    "Config",
    "ConfigError",
    "DaqError",
    "EstimateError",
    "IdentError",
    "ModelError",
    "MonteCarlo",
    "RecordError",
    "RotorstateError",
    "SimulationError",
    "SpectralError",
    "Table",
    "blade_modes",
    "calibrate_balance",
    "daq",
    "import_elastodyn",
    "modal_test",
    "read",
    "simulate",
    "spectral",
    "study",
    "write",
    # Estimators, spillover and placement, identification (issue #14, part 2).
    "HarmonicEstimator",
    "InverseFilter",
    "KinematicObserver",
    "estimate",
    "estimators",
    "identify",
    "place",
    "spillover",
    # Campbell diagram and sensor sensitivity.
    "campbell",
    "sensitivity",
]


@dataclass(frozen=True)
class BladeModes:
    """The blade's out-of-plane modes at one rotor speed, and the rotor's design numbers
    (docs/model.md §1), as ``rotorstate blade`` computes them.

    Per-mode arrays have one entry per mode, lowest first (mode ``j + 1`` at index ``j``).
    """

    rotor_speed: float
    """Rotor speed ``Ω`` at which the frequencies hold, rad/s."""
    radius: float
    """Rotor radius ``R``, m."""
    root: float
    """Blade root ``e`` (hinge or point of fixity), m."""
    frequency: np.ndarray
    """Rotating natural frequencies ``ω_j``, rad/s."""
    frequency_hz: np.ndarray
    """Rotating natural frequencies ``ω_j / 2π``, Hz."""
    nonrotating_frequency: np.ndarray
    """Non-rotating natural frequencies ``ω_NR,j``, rad/s (0 for a rigid flap)."""
    frequency_ratio: np.ndarray
    """Frequency ratios ``ν_j = ω_j / Ω``, per rev."""
    southwell: np.ndarray
    """Southwell coefficients ``K_j`` (given, or the Rayleigh quotient of the non-rotating
    shape), dimensionless."""
    southwell_at_speed: np.ndarray
    """``K_j(Ω) = (ω_j² − ω_NR,j²) / Ω²``, dimensionless (NaN at ``Ω = 0``)."""
    generalised_mass: np.ndarray
    """Generalised masses ``M_j = ∫ m η_j² dr``, kg."""
    damping_ratio: np.ndarray
    """Viscous damping ratios ``ζ_j``, dimensionless."""
    span: np.ndarray
    """Radii ``r`` at which the shapes are sampled, from root to tip, m."""
    shapes: np.ndarray
    """Mode shapes ``η_j(r)``, modes × span points, dimensionless (``z = R η q``)."""
    elastodyn: np.ndarray
    """OpenFAST ElastoDyn coefficients of each shape (x² … x⁶, summing to 1), modes × 5;
    NaN for a mode whose tip value is zero."""
    lock_number: float
    """Lock number ``γ = ρ a c R⁴ / I_b``, dimensionless."""
    flap_inertia: float
    """Flap inertia ``I_b``, kg·m²."""
    solidity: float
    """Solidity ``σ = b c / (π R)``, dimensionless."""
    tip_speed: float
    """Tip speed ``Ω R``, m/s."""

    @property
    def count(self) -> int:
        """The number of modes."""
        return int(self.frequency.shape[0])


def study(
    preset_or_config: Union[str, Config],
    out: Optional[Union[str, "os.PathLike[str]"]] = None,
    quick: bool = False,
    monte_carlo: int = 0,
    seed: int = 1,
) -> dict:
    """Run a study as ``rotorstate study`` does and return its ``metrics.json`` as a dict:
    ``study`` (``"bittanti-lovera"`` or ``"prdl"``), ``source``, ``wall_s`` (s),
    ``settings_not_used``, ``results`` (the typed results of the core's study, every number of
    the report; keys and units in the README's metrics.json section; NaN is ``None``, as in the
    file).

    ``preset_or_config``: a preset's name or a :class:`Config` (the bittanti-lovera study for a
    hinged blade, the prdl study for a cantilever one, or by the preset's name); ``out``: also
    write the report directory (``report.html``, ``metrics.json``, Parquet time series),
    created or replaced atomically, only when it is empty or holds an earlier report;
    ``quick``: short records; ``monte_carlo``: robustness runs, 0 to 10000; ``seed``: the noise
    seed (Monte Carlo run ``i`` uses ``seed·1000003 + i``).

    Raises :class:`ConfigError` for a bad configuration or option, :class:`RecordError` when
    ``out`` cannot be written, and the study's error as its :class:`RotorstateError` subclass.
    """
    config = Config.preset(preset_or_config) if isinstance(preset_or_config, str) else preset_or_config
    return _rotorstate.study(config, out, quick, monte_carlo, seed)


def blade_modes(
    config: Config, omega: Optional[Union[float, str]] = None, points: int = 101
) -> BladeModes:
    """The blade's modes of ``config`` at rotor speed ``omega`` (rad/s, or a text with a unit:
    ``"8 Hz"``, ``"480 rpm"``; default ``rotor.speed``), as ``rotorstate blade`` computes them;
    each shape sampled at ``points`` radii from root to tip.

    Raises :class:`ConfigError` for a configuration or speed that is wrong, :class:`ModelError`
    when the blade has no modes at that speed.
    """
    return BladeModes(**_rotorstate.blade_modes(config, omega, points))


def campbell(
    config: Config,
    omega_max: Optional[Union[float, str]] = None,
    points: int = 100,
    per_rev: int = 8,
    margin: float = 10.0,
) -> dict:
    """The Campbell diagram of the configuration's blade, as ``rotorstate campbell --json``
    (docs/model.md §1.3): ``speeds_hz`` / ``speeds_rpm`` (``points`` rotor speeds from rest to
    ``omega_max``, rad/s or ``"10 Hz"``; default 1.5 × ``rotor.speed``), ``modes`` (each with its
    ``frequency_hz`` at every speed), the ``crossings`` of the ``1..per_rev`` lines (``mode``,
    ``per_rev``, ``speed_hz``, ``speed_rpm``, ``frequency_hz``, ``offset_percent`` from the
    operating speed, ``near_operating``) — interpolated between sweep points — and a
    ``warnings`` line for each crossing within ``margin`` percent of ``rotor.speed``. Numeric
    lists are numpy arrays.
    """
    from .estimators import _arrays

    return _arrays(_rotorstate.campbell(config, omega_max, points, per_rev, margin))


def sensitivity(
    config: Config,
    stations: Optional[Sequence[Union[float, str]]] = None,
    modes: Optional[int] = None,
    omega: Optional[Union[float, str]] = None,
    dimensional: bool = False,
) -> dict:
    """What accelerometers at ``stations`` see (``rotorstate sensors --json``, docs/model.md §2,
    §3.1): radius fractions x/R or lengths with a unit (default the configuration's
    ``[sensors]``), the first ``modes`` modes (default as many as the sensors can separate), at
    ``omega`` (default ``rotor.speed``). Keys: ``stations`` (``radius_fraction``, ``radius_m``,
    ``span_fraction``), ``characteristic_frequency_per_rev`` (Ω_j(x)/Ω, sensors × modes,
    negative where Ω_j(x)² < 0), ``sensitivity_matrix`` (non-dimensional: accelerations over
    Ω²R, time ψ = Ωt; row pairs ``[r̄ dη_j/dr̄, η_j]`` per sensor and mode, columns in
    ``sensitivity_matrix_columns``), ``condition_number`` (None when the set cannot separate the
    modes); with ``dimensional`` also the SI matrix and its condition number.
    """
    from .estimators import _arrays

    given = None if stations is None else list(stations)
    return _arrays(_rotorstate.sensitivity(config, given, modes, omega, dimensional))

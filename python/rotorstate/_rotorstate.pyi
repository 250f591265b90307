"""Type stubs of the native module ``rotorstate._rotorstate`` (built from crates/rotorstate-py).

Units are SI unless a name says otherwise; see docs/model.md of the repository.
"""

from os import PathLike
from typing import Any, Mapping, Optional, Sequence, Tuple, Union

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

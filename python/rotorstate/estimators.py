"""Estimators, spillover and sensor placement (docs/model.md §3, §4).

- :class:`InverseFilter`, :class:`KinematicObserver`, :class:`HarmonicEstimator` — designed from
  a configuration (``InverseFilter.design(config, modes=2, sensors=[0.1, 0.9])``), with
  ``.step(accelerations, azimuth) -> (q, qd)`` for live use (one scan: one acceleration per
  sensor, m/s²; azimuth rad) and ``.run(accelerations, azimuth) -> (q, qd)`` for a batch
  (samples × sensors; contiguous float64 read in place, the interpreter released). ``q`` is
  dimensionless (rad for a rigid flap), ``qd`` in 1/s.
- :func:`estimate` — ``rotorstate estimate`` on a simulated or recorded :class:`Table`.
- :func:`spillover`, :func:`place` — what ``rotorstate spillover --json`` and ``place --json``
  report, as dicts whose numeric lists are numpy arrays.
"""

from __future__ import annotations

from typing import Any, Optional, Sequence, Tuple, Union

import numpy as np

from . import _rotorstate
from ._rotorstate import Config, HarmonicEstimator, InverseFilter, KinematicObserver, Table

__all__ = [
    "HarmonicEstimator",
    "InverseFilter",
    "KinematicObserver",
    "estimate",
    "place",
    "spillover",
]

_Station = Union[float, str]


def _arrays(value: Any) -> Any:
    """A JSON document with its lists of numbers (or of lists of numbers) as numpy arrays."""
    if isinstance(value, dict):
        return {k: _arrays(v) for k, v in value.items()}
    if isinstance(value, list):
        items = [_arrays(v) for v in value]
        numeric = all(
            (isinstance(v, (int, float)) and not isinstance(v, bool))
            or (isinstance(v, np.ndarray) and v.dtype.kind == "f")
            for v in items
        )
        if items and numeric:
            integral = all(isinstance(v, int) for v in items)
            try:
                return np.asarray(items, dtype=np.int64 if integral else np.float64)
            except ValueError:  # ragged rows
                return items
        return items
    if value is None:
        return None
    return value


def estimate(
    table: Table, method: str = "inverse", config: Optional[Config] = None, modes: int = 1,
    sensors: Optional[Sequence[int]] = None, error_bound: float = 0.05,
    metric: str = "magnitude", alpha: Optional[float] = None, harmonics: int = 8,
    keep: bool = True, return_summary: bool = False,
) -> Union[Table, Tuple[Table, dict]]:
    """``rotorstate estimate`` on ``table`` (accelerations ``b{k}_acc{i}_mps2``, ``azimuth_rad``;
    every blade), with the nominal blade of ``config`` (default: the configuration the table
    carries). ``method`` inverse, kinematic or harmonic; ``modes`` K; ``sensors`` numbered
    from 1 (default the first K, or 2K for the kinematic observer); ``alpha`` per rev, or the
    design rule's ``error_bound`` on the ``metric`` error.

    Returns the table ``estimate --out`` writes: ``time_s``, ``azimuth_rad``, per blade
    ``b{k}_q{j}_est`` (dimensionless), ``b{k}_qd{j}_est`` (1/s), ``b{k}_valid`` (1 valid, 0
    settling), then the input's other columns (``keep=False``: none), with the design in its
    metadata (``rotorstate.estimate``, JSON). With ``return_summary``, ``(table, summary)``:
    what ``estimate --json`` prints (α per rev, stations, and the RMS and per-harmonic errors
    against the true states when the table holds them)."""
    result = _rotorstate.estimate(
        table, method, config, modes, None if sensors is None else list(sensors),
        error_bound, metric, alpha, harmonics, keep, return_summary,
    )
    if return_summary:
        out, summary = result
        return out, _arrays(summary)
    return result


def spillover(
    config: Config, modes: int = 1, sensors: Optional[Sequence[_Station]] = None,
    method: str = "inverse", harmonics: int = 8, omega: Optional[Union[float, str]] = None,
) -> dict:
    """The bias of the first ``modes`` estimated modes from the blade's other modes (what
    ``rotorstate spillover --json`` prints): ``sensors`` radius fractions or lengths with a
    unit (default the configuration's), ``method`` inverse or kinematic, harmonics
    1..``harmonics``, at ``omega`` (rad/s or ``"8 Hz"``; default ``rotor.speed``)."""
    return _arrays(
        _rotorstate.spillover(
            config, modes, None if sensors is None else list(sensors), method, harmonics, omega
        )
    )


def place(
    config: Config, count: int, modes: Optional[int] = None, objective: str = "spillover",
    method: str = "inverse", bounds: Optional[Tuple[float, float]] = None,
    min_spacing: float = 0.05, fixed: Optional[Sequence[float]] = None,
    candidates: Optional[Sequence[float]] = None, grid: int = 50, harmonics: int = 8,
    max_evaluations: Optional[int] = None, omega: Optional[Union[float, str]] = None,
) -> dict:
    """The best ``count`` sensor stations (what ``rotorstate place --json`` prints; stations
    as radius fractions x/R): ``objective`` spillover (Σ_n ‖T(jnΩ)‖² over harmonics
    1..``harmonics``), condition or efi; ``method`` inverse or kinematic; ``bounds``
    (low, high) radius fractions; ``min_spacing`` radius fraction; ``fixed`` stations;
    ``candidates`` or a grid of ``grid`` points; at most ``max_evaluations`` evaluations."""
    args = dict(
        modes=modes, objective=objective, method=method, bounds=bounds,
        min_spacing=min_spacing, fixed=None if fixed is None else list(fixed),
        candidates=None if candidates is None else list(candidates), grid=grid,
        harmonics=harmonics, omega=omega,
    )
    if max_evaluations is not None:
        args["max_evaluations"] = max_evaluations
    return _arrays(_rotorstate.place_sensors(config, count, **args))

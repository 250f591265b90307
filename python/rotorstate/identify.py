"""System identification (docs/model.md §6), as ``rotorstate identify`` fits it.

Every function takes the output first, then the input(s), as SIPPY does: ``y`` a 1-D array,
``u`` a 1-D array (one input) or samples × inputs, and the orders as the command line's
``--orders``:

=========  ==========================  =====================================
function   ``orders``                  model
=========  ==========================  =====================================
``arx``    ``(na, nb, nk)``            ``A y = B u + e`` (QR least squares)
``bj``     ``(nb, nc, nd, nf, nk)``    ``y = (B/F) u + (C/D) e`` (prediction error)
``oe``     ``(nb, nf, nk)``            ``y = (B/F) u + e``
``armax``  ``(na, nb, nc, nk)``        ``A y = B u + C e``
``parx``   ``(na, nb, nk)``            ARX with coefficients periodic in azimuth
=========  ==========================  =====================================

``ts`` is the sample time, s (the poles' frequencies in Hz use it). ARX takes the same ``nb``,
``nk`` for every input; the prediction-error families take one input. Each returns a
:class:`Model`: polynomials ``.a .b .c .d .f`` in q⁻¹ (monic ones with their leading 1; ``.b``
with the delay's leading zeros, as ``scipy.signal.lfilter(b, a, u)`` takes it), ``.parameters``
and ``.std_errors``, ``.loss`` (output unit²), ``.fpe``, ``.aic``, ``.predict(u, y, k=1)``,
``.simulate(u)``, ``.residual_tests()`` and ``.poles`` (z) with ``.pole_frequency_hz``.

Bad input raises :class:`rotorstate.IdentError` with the command line's message (``orders =
4,2 gives 2 number(s); expected 3: na,nb,nk``; ``y[5] = NaN is not finite``).
"""

from __future__ import annotations

from typing import Optional, Sequence

from . import _rotorstate
from ._rotorstate import Model, Table

__all__ = ["Model", "arx", "armax", "bj", "oe", "parx", "periodic"]


def _poly(family, y, u, orders, ts, transient_samples, detrend, rotor_speed) -> Model:
    return _rotorstate.fit_poly(
        family, y, u, list(orders), ts, transient_samples, detrend, rotor_speed
    )


def arx(
    y, u, orders: Sequence[int], ts: float = 1.0, detrend: bool = False,
    rotor_speed: Optional[float] = None,
) -> Model:
    """ARX ``A(q⁻¹) y = B(q⁻¹) u(t − nk) + e`` by QR least squares; ``orders = (na, nb, nk)``
    (the paper's 4, 2, 1). ``ts`` s; ``detrend`` removes each signal's mean first;
    ``rotor_speed`` (rad/s) gives the poles per rev."""
    return _poly("arx", y, u, orders, ts, 0, detrend, rotor_speed)


def bj(
    y, u, orders: Sequence[int], ts: float = 1.0, transient_samples: int = 0,
    detrend: bool = False, rotor_speed: Optional[float] = None,
) -> Model:
    """Box–Jenkins ``y = (B/F) u + (C/D) e`` by prediction error (Levenberg–Marquardt);
    ``orders = (nb, nc, nd, nf, nk)`` (the paper's 2, 2, 4, 4, 1). ``transient_samples``
    prediction errors are left out at the start (the predictor starts from rest)."""
    return _poly("bj", y, u, orders, ts, transient_samples, detrend, rotor_speed)


def oe(
    y, u, orders: Sequence[int], ts: float = 1.0, transient_samples: int = 0,
    detrend: bool = False, rotor_speed: Optional[float] = None,
) -> Model:
    """Output error ``y = (B/F) u + e`` by prediction error; ``orders = (nb, nf, nk)``."""
    return _poly("oe", y, u, orders, ts, transient_samples, detrend, rotor_speed)


def armax(
    y, u, orders: Sequence[int], ts: float = 1.0, transient_samples: int = 0,
    detrend: bool = False, rotor_speed: Optional[float] = None,
) -> Model:
    """ARMAX ``A y = B u + C e`` by prediction error; ``orders = (na, nb, nc, nk)``."""
    return _poly("armax", y, u, orders, ts, transient_samples, detrend, rotor_speed)


def parx(
    y, u, orders: Sequence[int], azimuth, harmonics: Optional[int] = None,
    per_phase: Optional[int] = None, ts: float = 1.0, detrend: bool = False,
) -> Model:
    """Periodic ARX (docs/model.md §6.3), as ``identify parx``: ``orders = (na, nb, nk)``,
    ``azimuth`` the rotor azimuth of each sample (rad), and either ``harmonics=H`` (each
    coefficient a Fourier series in ψ) or ``per_phase=N`` (one coefficient set per phase, N
    samples per revolution). ``.simulate(u, azimuth=…)`` and ``.predict(u, y, azimuth=…)``."""
    return _rotorstate.fit_parx(y, u, list(orders), azimuth, harmonics, per_phase, ts, detrend)


def periodic(
    table: Table, blade: int = 1, modes: int = 1, harmonics: int = 2, forgetting: float = 1.0,
    coupled: bool = False, suffix: str = "", blades: Optional[int] = None,
) -> Model:
    """The thesis's periodic flap/bending coefficients of ``blade`` (docs/model.md §6.4) from a
    table with its states (``b{k}_q{j}``, ``b{k}_qd{j}``, ``b{k}_qdd{j}`` followed by
    ``suffix`` — ``"_est"`` for estimated states —, ``b{k}_pitch_rad``, ``azimuth_rad``,
    ``time_s``), by recursive UDUᵀ least squares with forgetting factor ``forgetting``, as
    ``identify periodic``. ``.parameters`` holds the Fourier coefficients (``.parameter_names``
    names them), ``.report`` the whole report."""
    return _rotorstate.fit_periodic(
        table, blade, modes, harmonics, forgetting, coupled, suffix, blades
    )

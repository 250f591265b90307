"""Welch spectra with scipy.signal's signatures and conventions (docs/model.md §7.1).

``welch``, ``csd`` and ``coherence`` take the arguments of their namesakes in
:mod:`scipy.signal` and return the same arrays (one-sided, ``density`` scaling ``1/(fs Σw²)`` in
unit²/Hz or ``spectrum`` scaling ``1/(Σw)²`` in unit², frequencies in Hz, ``csd(x, y) =
⟨conj(X)·Y⟩``). The work is done by the Rust core's Welch plans with the interpreter released;
a contiguous float64 array is read in place, anything else is converted once.

What scipy offers and the core does not is refused with a :class:`~rotorstate.SpectralError`
rather than computed differently: windows other than ``"hann"``, ``"boxcar"`` and
``("exponential", 0, tau)``; ``detrend="linear"`` or a callable; ``nfft`` other than
``nperseg``; two-sided spectra; ``average="median"``; arrays of more than one dimension. A
segment longer than the data is an error when ``nperseg`` is given (scipy shortens it with a
warning); with ``nperseg=None`` it is ``min(256, len(x))`` as in scipy.
"""

from __future__ import annotations

import warnings
from typing import Optional, Tuple, Union

import numpy as np

from . import _rotorstate
from ._rotorstate import SpectralError

__all__ = ["welch", "csd", "coherence", "frf"]

WindowArg = Union[str, Tuple[str, float, float]]

# scipy.signal.get_window's names of the two windows the core has.
_WINDOW_NAMES = {
    "hann": "hann",
    "hanning": "hann",
    "han": "hann",
    "boxcar": "boxcar",
    "box": "boxcar",
    "ones": "boxcar",
    "rect": "boxcar",
    "rectangular": "boxcar",
}


def _window(window: WindowArg) -> Tuple[str, Optional[float]]:
    """The core's window name and the exponential window's ``tau`` (samples)."""
    if isinstance(window, str):
        return _WINDOW_NAMES.get(window.lower(), window), None
    if isinstance(window, tuple) and len(window) == 3 and window[0] in ("exponential", "poisson"):
        _, center, tau = window
        if center not in (0, 0.0):
            raise SpectralError(
                f"window = {window!r}: the exponential window starts at its peak (center = 0)"
            )
        return "exponential", float(tau)
    raise SpectralError(
        f"window = {window!r}: expected hann, boxcar or ('exponential', 0, tau)"
    )


def _detrend(detrend: Union[str, bool]) -> str:
    if detrend is False:
        return "none"
    if isinstance(detrend, str):
        return detrend
    raise SpectralError(f"detrend = {detrend!r}: expected constant or none")


def _samples(x, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 1:
        raise SpectralError(f"{name} has {a.ndim} dimensions; give one channel (1-D) at a time")
    return a


def _segment(n: int, nperseg: Optional[int]) -> int:
    if nperseg is not None:
        return int(nperseg)
    if n < 256:
        warnings.warn(
            f"nperseg = 256 is greater than input length  = {n}, using nperseg = {n}",
            UserWarning,
            stacklevel=3,
        )
        return n
    return 256


def _unsupported(nfft, return_onesided, axis, average) -> None:
    if nfft is not None:
        raise SpectralError(f"nfft = {nfft}: only nfft = nperseg (None) is supported")
    if not return_onesided:
        raise SpectralError("return_onesided = False: only one-sided spectra are computed")
    if axis not in (-1, 0):
        raise SpectralError(f"axis = {axis}: give one channel (1-D) at a time")
    if average != "mean":
        raise SpectralError(f"average = {average!r}: only 'mean' is supported")


def welch(
    x,
    fs: float = 1.0,
    window: WindowArg = "hann",
    nperseg: Optional[int] = None,
    noverlap: Optional[int] = None,
    nfft: Optional[int] = None,
    detrend: Union[str, bool] = "constant",
    return_onesided: bool = True,
    scaling: str = "density",
    axis: int = -1,
    average: str = "mean",
) -> Tuple[np.ndarray, np.ndarray]:
    """Power spectral density of ``x`` by Welch's method, as ``scipy.signal.welch``.

    ``fs`` is the sampling frequency in Hz; ``nperseg`` the segment length in samples (256, or
    the length of ``x`` when shorter); ``noverlap`` the overlap in samples (``nperseg // 2``).
    Returns ``(f, Pxx)``: frequencies in Hz and the PSD in unit²/Hz (``scaling="density"``) or
    the power spectrum in unit² (``"spectrum"``).
    """
    _unsupported(nfft, return_onesided, axis, average)
    a = _samples(x, "x")
    w, tau = _window(window)
    n = _segment(a.shape[0], nperseg)
    return _rotorstate.welch(a, float(fs), w, tau, n, noverlap, _detrend(detrend), scaling)


def csd(
    x,
    y,
    fs: float = 1.0,
    window: WindowArg = "hann",
    nperseg: Optional[int] = None,
    noverlap: Optional[int] = None,
    nfft: Optional[int] = None,
    detrend: Union[str, bool] = "constant",
    return_onesided: bool = True,
    scaling: str = "density",
    axis: int = -1,
    average: str = "mean",
) -> Tuple[np.ndarray, np.ndarray]:
    """Cross spectral density ``Pxy = ⟨conj(X)·Y⟩`` of ``x`` and ``y``, as ``scipy.signal.csd``.

    Returns ``(f, Pxy)``: frequencies in Hz and the complex CSD in unit_x·unit_y/Hz
    (``density``) or unit_x·unit_y (``spectrum``).
    """
    _unsupported(nfft, return_onesided, axis, average)
    a, b = _samples(x, "x"), _samples(y, "y")
    w, tau = _window(window)
    n = _segment(min(a.shape[0], b.shape[0]), nperseg)
    return _rotorstate.csd(a, b, float(fs), w, tau, n, noverlap, _detrend(detrend), scaling)


def coherence(
    x,
    y,
    fs: float = 1.0,
    window: WindowArg = "hann",
    nperseg: Optional[int] = None,
    noverlap: Optional[int] = None,
    nfft: Optional[int] = None,
    detrend: Union[str, bool] = "constant",
    axis: int = -1,
) -> Tuple[np.ndarray, np.ndarray]:
    """Magnitude-squared coherence ``|Pxy|² / (Pxx Pyy)`` of ``x`` and ``y``, as
    ``scipy.signal.coherence``.

    Returns ``(f, Cxy)``: frequencies in Hz and the coherence, dimensionless in [0, 1]. A record
    holding a single segment is refused (its coherence is 1 whatever the data), and so is a
    channel without power.
    """
    _unsupported(nfft, True, axis, "mean")
    a, b = _samples(x, "x"), _samples(y, "y")
    w, tau = _window(window)
    n = _segment(min(a.shape[0], b.shape[0]), nperseg)
    return _rotorstate.coherence(a, b, float(fs), w, tau, n, noverlap, _detrend(detrend))


def frf(
    x,
    y,
    fs: float = 1.0,
    window: WindowArg = "hann",
    nperseg: Optional[int] = None,
    noverlap: Optional[int] = None,
    detrend: Union[str, bool] = "constant",
    estimator: str = "H1",
) -> Tuple[np.ndarray, np.ndarray]:
    """Frequency response of ``y`` to ``x`` by Welch's method, with the conventions of
    :func:`csd` and :func:`welch` (``rotorstate spectrum frf``).

    ``estimator="H1"`` gives ``H1 = Pxy / Pxx`` (unbiased by noise on the output), ``"H2"``
    gives ``H2 = Pyy / Pyx`` (unbiased by noise on the input), ``Pyx = conj(Pxy)``. Returns
    ``(f, H)``: frequencies in Hz and the complex response in unit_y/unit_x. A channel without
    power is refused (the ratio is 0/0).
    """
    a, b = _samples(x, "x"), _samples(y, "y")
    w, tau = _window(window)
    n = _segment(min(a.shape[0], b.shape[0]), nperseg)
    return _rotorstate.frf(a, b, float(fs), w, tau, n, noverlap, _detrend(detrend), estimator)

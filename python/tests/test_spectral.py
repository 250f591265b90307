"""rotorstate.spectral against scipy.signal on the same arrays (the reference), to 1e-10."""

import numpy as np
import pytest
import scipy.signal as ss

import rotorstate
from rotorstate import spectral

RTOL = 1e-10


@pytest.fixture(scope="module")
def signals():
    rng = np.random.default_rng(14)
    n = 5000
    t = np.arange(n) / 250.0
    x = np.sin(2 * np.pi * 12.5 * t) + 0.5 * rng.standard_normal(n) + 3.0
    y = np.convolve(x, [0.5, 0.3, 0.2], mode="same") + 0.1 * rng.standard_normal(n)
    return x, y


CASES = [
    dict(),
    dict(fs=250.0),
    dict(fs=250.0, nperseg=512),
    dict(fs=250.0, nperseg=300, noverlap=100),
    dict(fs=250.0, nperseg=301, noverlap=0),
    dict(fs=1000.0, nperseg=128, window="boxcar"),
    dict(fs=250.0, nperseg=256, scaling="spectrum"),
    dict(fs=250.0, nperseg=256, detrend=False),
    dict(fs=250.0, nperseg=200, window=("exponential", 0, 40.0)),
]


def assert_same(ours, theirs):
    """Equal to scipy to RTOL on every bin. Bins whose exact value is zero — the DC bin of a
    boxcar-windowed, mean-removed segment — hold rounding noise in both (1e-31 against a peak
    of 1e-2 here), so an absolute 1e-14 of the spectrum's peak is allowed as well."""
    for a, b in zip(ours, theirs):
        assert a.shape == b.shape
        assert a.dtype == b.dtype
        np.testing.assert_allclose(a, b, rtol=RTOL, atol=1e-14 * np.max(np.abs(b)))


@pytest.mark.parametrize("kw", CASES)
def test_welch_equals_scipy(signals, kw):
    x, _ = signals
    assert_same(spectral.welch(x, **kw), ss.welch(x, **kw))


@pytest.mark.parametrize("kw", CASES)
def test_csd_equals_scipy(signals, kw):
    x, y = signals
    assert_same(spectral.csd(x, y, **kw), ss.csd(x, y, **kw))


@pytest.mark.parametrize("kw", [k for k in CASES if "scaling" not in k])
def test_coherence_equals_scipy(signals, kw):
    x, y = signals
    f, c = spectral.coherence(x, y, **kw)
    f_ref, c_ref = ss.coherence(x, y, **kw)
    np.testing.assert_allclose(f, f_ref, rtol=RTOL, atol=0)
    if kw.get("window") == "boxcar" and kw.get("detrend", "constant") == "constant":
        # The DC bin of a boxcar window after removing each segment's mean is 0/0: both
        # libraries divide rounding noise by rounding noise there. Every other bin is compared.
        c, c_ref = c[1:], c_ref[1:]
    np.testing.assert_allclose(c, c_ref, rtol=RTOL, atol=0)
    assert np.all((c >= 0) & (c <= 1 + 1e-12))


def test_non_contiguous_and_other_dtypes_equal_scipy(signals):
    x, y = signals
    view = x[::2]
    assert not view.flags.c_contiguous
    assert_same(spectral.welch(view, fs=125.0), ss.welch(view, fs=125.0))
    as_list = list(x[:1000])
    assert_same(spectral.welch(as_list, nperseg=100), ss.welch(np.asarray(as_list), nperseg=100))
    f32 = x.astype(np.float32)
    # scipy computes in float32 for float32 input; rotorstate reads it as float64.
    f, p = spectral.welch(f32, nperseg=100)
    _, p_ref = ss.welch(f32.astype(np.float64), nperseg=100)
    np.testing.assert_allclose(p, p_ref, rtol=RTOL, atol=0)
    assert_same(spectral.csd(x[::3], y[::3]), ss.csd(x[::3], y[::3]))


def test_short_record_default_segment_is_the_record_as_in_scipy():
    x = np.random.default_rng(1).standard_normal(100)
    with pytest.warns(UserWarning):
        ours = spectral.welch(x)
    with pytest.warns(UserWarning):
        theirs = ss.welch(x)
    assert_same(ours, theirs)


def test_bad_input_is_a_spectral_error_with_the_core_message():
    x = np.ones(1000)
    x[3] = np.nan
    with pytest.raises(rotorstate.SpectralError) as e:
        spectral.welch(x, nperseg=64)
    assert str(e.value) == "x[3] = NaN is not finite"
    assert isinstance(e.value, rotorstate.RotorstateError)
    assert isinstance(e.value, ValueError)
    with pytest.raises(rotorstate.SpectralError) as e:
        spectral.welch(np.ones(10), nperseg=64)
    assert str(e.value) == "the record has 10 samples, fewer than one segment of nperseg = 64"
    with pytest.raises(rotorstate.SpectralError) as e:
        spectral.welch(np.ones(100), nperseg=10, noverlap=10)
    assert str(e.value) == "noverlap = 10 must be smaller than nperseg = 10"
    with pytest.raises(rotorstate.SpectralError) as e:
        spectral.welch(np.ones(100), fs=-1.0, nperseg=10)
    assert str(e.value) == "fs = -1 Hz must be finite and positive"
    with pytest.raises(rotorstate.SpectralError) as e:
        spectral.welch(np.ones(100), nperseg=-5)
    assert str(e.value) == "nperseg = -5 must be a number of samples (≥ 0)"
    with pytest.raises(rotorstate.SpectralError) as e:
        spectral.welch(np.ones(100), nperseg=1)
    assert str(e.value) == "nperseg = 1 must be at least 2 (one sample has only the DC bin)"
    with pytest.raises(rotorstate.SpectralError, match="expected hann or boxcar"):
        spectral.welch(np.ones(100), window="blackman", nperseg=10)
    with pytest.raises(rotorstate.SpectralError, match="expected constant or none"):
        spectral.welch(np.ones(100), detrend="linear", nperseg=10)
    with pytest.raises(rotorstate.SpectralError, match="expected density or spectrum"):
        spectral.welch(np.ones(100), scaling="psd", nperseg=10)
    with pytest.raises(rotorstate.SpectralError, match="2 dimensions"):
        spectral.welch(np.ones((2, 100)), nperseg=10)
    with pytest.raises(rotorstate.SpectralError, match="nfft"):
        spectral.welch(np.ones(100), nperseg=10, nfft=20)
    with pytest.raises(rotorstate.SpectralError) as e:
        spectral.csd(np.ones(100), np.ones(90), nperseg=10)
    assert str(e.value) == "x has 100 samples but y has 90"
    with pytest.raises(rotorstate.SpectralError, match="at least 2 segments"):
        spectral.coherence(np.arange(100.0), np.arange(100.0) ** 2, nperseg=100)
    with pytest.raises(rotorstate.SpectralError, match="zero power"):
        spectral.coherence(np.ones(100), np.arange(100.0), nperseg=10)


def test_the_interpreter_is_free_during_a_long_spectrum():
    """Another Python thread runs while welch computes (the GIL is released)."""
    import threading
    import time

    x = np.random.default_rng(2).standard_normal(4_000_000)
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=tick)
    t.start()
    try:
        start = time.perf_counter()
        spectral.welch(x, nperseg=64, noverlap=32)
        end = time.perf_counter()
    finally:
        stop.set()
        t.join()
    during = [s for s in ticks if start < s < end]
    # Without releasing the GIL the ticker would be stopped for the whole call (one tick at
    # most, at the switch interval); it ticks throughout.
    assert end - start > 0.02
    assert len(during) >= 3

"""rotorstate.campbell, rotorstate.sensitivity and rotorstate.spectral.frf against closed forms
and scipy.signal."""

import math
import tomllib

import numpy as np
import pytest
import scipy.signal

import rotorstate
from rotorstate import Config, spectral


def prdl_shapes():
    """The prdl preset's modal blade as written: polynomial coefficients (powers 2..5),
    non-rotating frequencies (rad/s), Southwell coefficients, and R, e (m)."""
    c = Config.preset("prdl")
    doc = tomllib.loads(c.to_toml())
    shapes = doc["blade"]["shape"]
    coefficients = [np.array(s["coefficients"], dtype=float) for s in shapes]
    w0 = [2 * math.pi * float(s["nonrotating_frequency"].split()[0]) for s in shapes]
    k = [float(s["southwell"]) for s in shapes]
    return c, coefficients, w0, k


def test_campbell_of_a_modal_blade_follows_the_southwell_form_and_its_crossings():
    # For a modal blade the Southwell form is the rotating frequency at every speed
    # (docs/model.md §1.3): ω_j² = ω_0j² + K_j Ω², and mode j crosses n/rev at
    # Ω* = ω_0j / √(n² − K_j) for n² > K_j. The crossing is the root of a linear interpolant
    # between sweep speeds a step h apart: its error is at most h² K / (8 ω_0 (n − √K)).
    c, _, w0, k = prdl_shapes()
    top = 2 * math.pi * 25.0  # 25 Hz: mode 2 crosses 3/rev at 16.7 Hz
    points = 401
    d = rotorstate.campbell(c, omega_max=top, points=points, per_rev=8)
    speeds = 2 * math.pi * d["speeds_hz"]
    assert speeds.shape == (points,) and speeds[0] == 0.0
    assert speeds[-1] == pytest.approx(top, rel=1e-12)
    np.testing.assert_allclose(d["speeds_rpm"], 60 * d["speeds_hz"], rtol=1e-12)
    for j, mode in enumerate(d["modes"]):
        w = 2 * math.pi * mode["frequency_hz"]
        np.testing.assert_allclose(w, np.sqrt(w0[j] ** 2 + k[j] * speeds**2), rtol=1e-12)
    h = top / (points - 1)
    expected = {
        (j + 1, n): w0[j] / math.sqrt(n * n - k[j])
        for j in range(2)
        for n in range(1, 9)
        if n * n > k[j] and w0[j] / math.sqrt(n * n - k[j]) < top
    }
    found = {(x["mode"], x["per_rev"]): 2 * math.pi * x["speed_hz"] for x in d["crossings"]}
    assert set(found) == set(expected), (found, expected)
    for (mode, n), speed in expected.items():
        j = mode - 1
        bound = h * h * k[j] / (8 * w0[j] * (n - math.sqrt(k[j])))
        assert abs(found[(mode, n)] - speed) <= bound + 1e-12 * speed, (mode, n)
    # The operating speed 4.05 Hz and its ±10 % margin: the warnings name the crossings inside.
    assert d["operating_speed_hz"] == pytest.approx(4.05, rel=1e-12)
    near = [x for x in d["crossings"] if x["near_operating"]]
    for x in near:
        assert abs(x["speed_hz"] - 4.05) <= 0.1 * 4.05
    assert len(d["warnings"]) == len(near)


def test_campbell_refuses_bad_arguments_with_the_cli_messages():
    c = Config.preset("prdl")
    with pytest.raises(rotorstate.ModelError, match=r"points = 1 must be between 2 and 10000"):
        rotorstate.campbell(c, points=1)
    with pytest.raises(rotorstate.ModelError, match=r"margin = NaN must be a percentage"):
        rotorstate.campbell(c, margin=float("nan"))
    with pytest.raises(rotorstate.ConfigError, match=r"omega_max"):
        rotorstate.campbell(c, omega_max="fast")


def test_sensitivity_matrix_is_the_polynomial_shapes_evaluated_at_the_stations():
    # docs/model.md §2: a/(Ω²R) = Σ_j [η_j q_j'' + r̄ dη_j/dr̄ q_j] in ψ = Ωt, with the user
    # shapes η_j(ξ) = Σ_p c_p ξ^p as written (powers 2..5), ξ = (r − e)/(R − e), so
    # r̄ dη/dr̄ = (r/(R − e)) dη/dξ; characteristic frequency Ω_j(x)/Ω = √(r̄ η'/η), signed.
    c, coefficients, _, _ = prdl_shapes()
    doc = tomllib.loads(c.to_toml())
    xi = np.array(doc["sensors"]["span_fractions"])
    d = rotorstate.sensitivity(c, modes=2)
    R = d["stations"][0]["radius_m"] / d["stations"][0]["radius_fraction"]
    r = np.array([s["radius_m"] for s in d["stations"]])
    np.testing.assert_allclose([s["span_fraction"] for s in d["stations"]], xi, rtol=1e-12)
    e = float(((r - xi * R) / (1 - xi))[0])  # r = e + ξ (R − e)
    powers = np.arange(2, 6)
    eta = np.array([[np.sum(cj * x**powers) for cj in coefficients] for x in xi])
    deta = np.array([[np.sum(cj * powers * x ** (powers - 1)) for cj in coefficients] for x in xi])
    stiffness = (r / (R - e))[:, None] * deta
    m = np.array(d["sensitivity_matrix"])
    assert m.shape == (len(xi), 4), d["sensitivity_matrix_columns"]
    # Columns: per mode j, [r̄ dη_j/dr̄ (multiplies q_j), η_j (multiplies q_j'')].
    assert d["sensitivity_matrix_columns"] == [
        "r̄ dη1/dr̄ (q1)", "η1 (q1'')", "r̄ dη2/dr̄ (q2)", "η2 (q2'')"
    ]
    for j in range(2):
        np.testing.assert_allclose(m[:, 2 * j], stiffness[:, j], rtol=1e-10)
        np.testing.assert_allclose(m[:, 2 * j + 1], eta[:, j], rtol=1e-10)
    ratio = stiffness / eta
    expected = np.sign(ratio) * np.sqrt(np.abs(ratio))
    np.testing.assert_allclose(d["characteristic_frequency_per_rev"], expected, rtol=1e-10)
    assert d["condition_number"] == pytest.approx(np.linalg.cond(m), rel=1e-10)


def test_sensitivity_refuses_a_station_off_the_blade():
    with pytest.raises(rotorstate.RotorstateError, match=r"1\.5"):
        rotorstate.sensitivity(Config.preset("prdl"), stations=[0.5, 1.5])


@pytest.mark.parametrize("estimator", ["H1", "H2"])
def test_frf_equals_the_ratio_of_scipy_spectra(estimator):
    rng = np.random.default_rng(3)
    fs = 500.0
    x = rng.standard_normal(20_000)
    y = scipy.signal.lfilter([0.2, 0.1], [1.0, -1.2, 0.5], x) + 0.05 * rng.standard_normal(x.size)
    f, h = spectral.frf(x, y, fs=fs, nperseg=512, estimator=estimator)
    fr, pxy = scipy.signal.csd(x, y, fs=fs, nperseg=512)
    if estimator == "H1":
        _, pxx = scipy.signal.welch(x, fs=fs, nperseg=512)
        ref = pxy / pxx
    else:
        _, pyy = scipy.signal.welch(y, fs=fs, nperseg=512)
        ref = pyy / np.conj(pxy)
    np.testing.assert_allclose(f, fr, rtol=1e-15)
    # The 0 Hz bin after mean removal is 0/0 in both (rounding noise over rounding noise).
    np.testing.assert_allclose(h[1:], ref[1:], rtol=1e-10)


def test_frf_refuses_an_unknown_estimator_and_a_silent_input():
    x = np.random.default_rng(0).standard_normal(4096)
    with pytest.raises(rotorstate.SpectralError, match=r'estimator = "H3"'):
        spectral.frf(x, x, nperseg=256, estimator="H3")
    with pytest.raises(rotorstate.SpectralError):
        spectral.frf(np.zeros(4096), x, nperseg=256)

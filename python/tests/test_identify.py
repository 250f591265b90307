"""Identification from numpy arrays against independent references: ARX against
numpy.linalg.lstsq on the same regressors, Box–Jenkins against scipy.optimize.least_squares on
the prediction error written here with scipy.signal.lfilter, simulation against lfilter; and
the command line's messages for bad input."""

import pathlib
import shutil
import subprocess

import numpy as np
import pytest
from scipy import optimize, signal

import rotorstate
from rotorstate import identify

REPO = pathlib.Path(__file__).resolve().parents[2]
TS = 0.01


def cli_error(*args):
    exe = None
    for profile in ("debug", "release"):
        if (REPO / "target" / profile / "rotorstate").exists():
            exe = str(REPO / "target" / profile / "rotorstate")
            break
    exe = exe or shutil.which("rotorstate")
    if exe is None:
        pytest.skip("the rotorstate binary is not built")
    r = subprocess.run([exe, *args], capture_output=True, text=True, timeout=120)
    assert r.returncode != 0
    line = r.stderr.strip().splitlines()[-1]
    assert line.startswith("error: ")
    return line[len("error: "):]


def arx_data(n=5000, seed=0, inputs=1):
    """A stable ARX(4, 2, 1) system driven by white inputs, with white equation noise."""
    rng = np.random.default_rng(seed)
    a = np.poly([0.9 * np.exp(0.3j), 0.9 * np.exp(-0.3j), 0.7 * np.exp(1.1j), 0.7 * np.exp(-1.1j)]).real
    u = rng.standard_normal((n, inputs))
    y = signal.lfilter([1.0], a, rng.standard_normal(n) * 0.1)
    for i in range(inputs):
        y += signal.lfilter([0.0, 1.0 + i, 0.5], a, u[:, i])
    return y, (u[:, 0] if inputs == 1 else u), a


def arx_regressors(y, u, na, nb, nk):
    """Rows [−y(t−1)…−y(t−na), u_i(t−nk)…u_i(t−nk−nb+1)] for t ≥ max(na, nk+nb−1)
    (docs/model.md §6.1), built with numpy."""
    u = u.reshape(len(y), -1)
    start = max(na, nk + nb - 1)
    t = np.arange(start, len(y))
    cols = [-y[t - k] for k in range(1, na + 1)]
    for i in range(u.shape[1]):
        cols += [u[t - nk - j, i] for j in range(nb)]
    return np.column_stack(cols), y[start:]


@pytest.mark.parametrize("inputs", [1, 2])
def test_arx_equals_numpy_lstsq_on_the_same_regressors(inputs):
    y, u, _ = arx_data(inputs=inputs)
    m = identify.arx(y, u, orders=(4, 2, 1), ts=TS)
    phi, target = arx_regressors(y, u, 4, 2, 1)
    theta, *_ = np.linalg.lstsq(phi, target, rcond=None)
    np.testing.assert_allclose(m.parameters, theta, rtol=1e-10, atol=1e-12)
    assert m.a[0] == 1.0 and np.allclose(m.a[1:], theta[:4], rtol=1e-10)
    e = target - phi @ theta
    n, d = phi.shape
    v = e @ e / n
    assert m.loss == pytest.approx(v, rel=1e-10)
    assert m.samples == n
    assert m.fpe == pytest.approx(v * (1 + d / n) / (1 - d / n), rel=1e-10)
    assert m.aic == pytest.approx(n * np.log(v) + 2 * d, rel=1e-10)
    # Standard errors: √diag(V (ΦᵀΦ)⁻¹) (docs/model.md §6.1).
    se = np.sqrt(np.diag(v * np.linalg.inv(phi.T @ phi)))
    np.testing.assert_allclose(m.std_errors, se, rtol=1e-8)
    # The model is the pipeline's: the report identify --json prints holds the same numbers.
    r = m.report
    assert [p["value"] for p in r["parameters"]] == m.parameters.tolist()
    assert [p["name"] for p in r["parameters"]] == m.parameter_names
    assert r["loss"] == m.loss and r["aic"] == m.aic
    b = m.b if inputs == 2 else m.b[None, :]
    assert b.shape == (inputs, 3) and np.all(b[:, 0] == 0.0)  # nk = 1: a leading zero
    # The simulation fit (made when first read): scipy.signal.lfilter's noise-free simulation
    # Σ_i (B_i/A) u_i, over the rows the fit used (t ≥ the largest lag).
    uu = u if u.ndim == 2 else u[:, None]
    ys = sum(signal.lfilter(b[i], m.a, uu[:, i]) for i in range(inputs))
    first = len(y) - m.samples
    tail, err = y[first:], y[first:] - ys[first:]
    expected = 100 * (1 - np.linalg.norm(err) / np.linalg.norm(tail - tail.mean()))
    assert m.fit_simulation_percent == pytest.approx(expected, rel=1e-10)
    assert m.fit_simulation_percent == r["fit_simulation_percent"]


def test_simulate_and_predict_equal_lfilter():
    y, u, _ = arx_data()
    m = identify.arx(y, u, orders=(4, 2, 1), ts=TS)
    ys = signal.lfilter(m.b, m.a, u)
    np.testing.assert_allclose(m.simulate(u), ys, rtol=1e-12, atol=1e-12 * np.abs(ys).max())
    # One step ahead: ŷ = y − ε, ε = A y − B u (the ARX noise model 1/A).
    eps = signal.lfilter(m.a, [1.0], y) - signal.lfilter(m.b, [1.0], u)
    np.testing.assert_allclose(m.predict(u, y, k=1), y - eps, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(m.residuals(u, y), eps, rtol=1e-12, atol=1e-12)
    # Poles: the roots of A, with their frequencies in Hz from the sample time.
    z = np.sort_complex(np.roots(m.a))
    np.testing.assert_allclose(np.sort_complex(m.poles), z, rtol=1e-9)
    hz = np.sort(np.abs(np.log(z)) / TS / (2 * np.pi))
    np.testing.assert_allclose(np.sort(m.pole_frequency_hz), hz, rtol=1e-9)


def test_residual_tests_against_numpy_correlations():
    y, u, _ = arx_data()
    m = identify.arx(y, u, orders=(4, 2, 1), ts=TS)
    t = m.residual_tests()
    e = m.residuals(u, y)
    n = len(e)
    assert t["autocorrelation"]["band"] == pytest.approx(2.58 / np.sqrt(n), rel=1e-12)
    ec = e - e.mean()
    lags = t["autocorrelation"]["lags"]
    r = np.array([ec[: n - k] @ ec[k:] for k in lags]) / (ec @ ec)
    np.testing.assert_allclose(t["autocorrelation"]["values"], r, atol=1e-12)
    # A white equation error fitted by the true structure passes whiteness and independence.
    assert t["autocorrelation"]["passed"] and t["cross_correlation"][0]["passed"]
    # The same tests on validation data given explicitly.
    y2, u2, _ = arx_data(seed=3)
    v = m.residual_tests(u2, y2)
    assert v["autocorrelation"]["samples"] == len(y2)


def bj_prediction_error(theta, y, u, nb, nc, nd, nf, nk):
    """ε = (D/C)(y − (B/F) u) from rest (docs/model.md §6.2), with scipy.signal.lfilter."""
    b = np.concatenate([np.zeros(nk), theta[:nb]])
    c = np.concatenate([[1.0], theta[nb:nb + nc]])
    d = np.concatenate([[1.0], theta[nb + nc:nb + nc + nd]])
    f = np.concatenate([[1.0], theta[nb + nc + nd:]])
    w = y - signal.lfilter(b, f, u)
    return signal.lfilter(d, c, w)


def bj_data(n=4000, seed=5):
    rng = np.random.default_rng(seed)
    b, f = [0.0, 0.5, 0.3], [1.0, -1.5, 0.7]
    c, d = [1.0, 0.5], [1.0, -0.8]
    u = rng.standard_normal(n)
    y = signal.lfilter(b, f, u) + signal.lfilter(c, d, 0.2 * rng.standard_normal(n))
    truth = np.array([0.5, 0.3, 0.5, -0.8, -1.5, 0.7])
    return y, u, truth


def test_bj_reaches_the_prediction_error_optimum_of_scipy_least_squares():
    y, u, truth = bj_data()
    orders = (2, 1, 1, 2, 1)  # nb, nc, nd, nf, nk
    m = identify.bj(y, u, orders=orders, ts=TS)
    n = len(y)
    fun = lambda th: bj_prediction_error(th, y, u, *orders) / np.sqrt(n)  # cost = V/2
    # scipy from the true system, independent of rotorstate's start, to its own optimum.
    ref = optimize.least_squares(fun, truth, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15)
    v_ref = 2 * ref.cost
    names = m.parameter_names
    assert names == ["b1", "b2", "c1", "d1", "f1", "f2"]
    # The loss the model reports is the criterion written here at its own parameters.
    v_own = np.mean(bj_prediction_error(m.parameters, y, u, *orders) ** 2)
    assert m.loss == pytest.approx(v_own, rel=1e-9)
    # Why these tolerances: the search stops when an accepted step lowers V by less than a
    # relative 1e-10. Near the optimum V(θ) ≈ V*(1 + Δθᵀ JᵀJ Δθ/(N V*)), and the standard
    # errors are σ² = diag(V* (JᵀJ)⁻¹), so a relative excess δ of the loss is an offset of
    # about √(N δ) standard errors: 1e-10 at N = 4000 is 6e-4 σ. Allow a relative 1e-8 on the
    # loss and 0.01 σ on each parameter.
    assert m.loss <= v_ref * (1 + 1e-8)
    assert v_ref <= m.loss * (1 + 1e-8)
    assert np.all(np.abs(m.parameters - ref.x) <= 0.01 * m.std_errors), (m.parameters - ref.x) / m.std_errors
    # Polynomials as numpy arrays, monic where they should be.
    np.testing.assert_allclose(m.f, np.concatenate([[1.0], m.parameters[4:]]))
    assert m.a.tolist() == [1.0] and m.c[0] == 1.0 and m.d[0] == 1.0
    np.testing.assert_allclose(
        m.simulate(u), signal.lfilter(m.b, np.convolve(m.a, m.f), u), rtol=1e-12, atol=1e-12
    )


def test_oe_and_armax_fit_their_own_structures():
    y, u, _ = bj_data()
    oe = identify.oe(y, u, orders=(2, 2, 1), ts=TS)
    np.testing.assert_allclose(oe.f, [1.0, -1.5, 0.7], atol=0.05)
    assert oe.c.tolist() == [1.0] and oe.d.tolist() == [1.0]
    y, u, a = arx_data()
    am = identify.armax(y, u, orders=(4, 2, 1, 1), ts=TS)
    np.testing.assert_allclose(am.a, a, atol=0.05)


def test_parx_with_constant_coefficients_is_arx():
    # A time-invariant system seen by PARX: the azimuth-dependent terms are near zero and the
    # constant ones are the ARX parameters.
    y, u, _ = arx_data()
    psi = np.arange(len(y)) * 2 * np.pi / 50
    p = identify.parx(y, u, orders=(4, 2, 1), azimuth=psi, harmonics=1, ts=TS)
    arx = identify.arx(y, u, orders=(4, 2, 1), ts=TS)
    c0 = [v for name, v in zip(p.parameter_names, p.parameters) if name.endswith("[c0]")]
    np.testing.assert_allclose(c0, arx.parameters, atol=0.02)
    assert p.simulate(u, azimuth=psi).shape == y.shape
    with pytest.raises(rotorstate.IdentError, match="harmonics=H"):
        identify.parx(y, u, orders=(4, 2, 1), azimuth=psi)


def test_bad_input_raises_ident_errors_with_the_command_line_messages(tmp_path):
    y, u, _ = arx_data(n=200)
    # Wrong number of orders: the command line's message, word for word.
    csv = tmp_path / "io.csv"
    with open(csv, "w") as f:
        f.write("time_s,y,u\n")
        for t in range(len(y)):
            f.write(f"{t * TS!r},{float(y[t])!r},{float(u[t])!r}\n")
    with pytest.raises(rotorstate.IdentError) as e:
        identify.arx(y, u, orders=(4, 2))
    assert str(e.value) == "orders = 4,2 gives 2 number(s); expected 3: na,nb,nk"
    assert str(e.value) == cli_error(
        "identify", "arx", "--input", str(csv), "--y", "y", "--u", "u", "--orders", "4,2"
    )
    with pytest.raises(rotorstate.IdentError) as e:
        identify.bj(y, u, orders=(2, 2, 1))
    assert str(e.value).startswith("orders = 2,2,1 gives 3 number(s); expected 5: nb,nc,nd,nf,nk")
    # A NaN: the command line's reader refuses it in the file; the identification data's own
    # check names the channel and the sample.
    bad = y.copy()
    bad[5] = np.nan
    with pytest.raises(rotorstate.IdentError) as e:
        identify.arx(bad, u, orders=(4, 2, 1))
    assert str(e.value) == "identifying an ARX model of y: y[5] = NaN is not finite"
    # Lengths that differ.
    with pytest.raises(rotorstate.IdentError) as e:
        identify.arx(y, u[:-1], orders=(4, 2, 1))
    assert str(e.value) == "channel `u` has 199 samples, expected 200 like the first output"
    with pytest.raises(rotorstate.IdentError, match="dimensions of u"):
        identify.arx(y, np.zeros((200, 1, 1)), orders=(4, 2, 1))
    with pytest.raises(rotorstate.IdentError, match="inputs: got 2, expected 1"):
        identify.arx(y, u, orders=(4, 2, 1)).simulate(np.zeros((10, 2)))
    assert isinstance(e.value, rotorstate.RotorstateError) and isinstance(e.value, ValueError)


def cli_json(*args):
    import json
    exe = None
    for profile in ("debug", "release"):
        if (REPO / "target" / profile / "rotorstate").exists():
            exe = str(REPO / "target" / profile / "rotorstate")
            break
    exe = exe or shutil.which("rotorstate")
    if exe is None:
        pytest.skip("the rotorstate binary is not built")
    r = subprocess.run([exe, *args], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def test_periodic_and_parx_give_what_identify_prints(tmp_path):
    config = rotorstate.Config.preset("bittanti-lovera")
    config.update({"flight.advance_ratio": 0.2, "flight.cyclic_cos": "2 deg"})
    table = rotorstate.simulate(config, duration=8.0, rate=500.0, snr=None, seed=2)
    path = tmp_path / "run.parquet"
    rotorstate.write(table, path)
    m = identify.periodic(table, blade=1, modes=1, harmonics=2)
    expected = cli_json("identify", "periodic", "--input", str(path), "--blade", "1",
                        "--modes", "1", "--harmonics", "2", "--json")
    assert m.parameter_names == [p["name"] for p in expected["parameters"]]
    np.testing.assert_array_equal(m.parameters, [p["value"] for p in expected["parameters"]])
    assert m.loss == expected["loss"] and m.family == "periodic"
    # PARX on a white input (the simulated pitch, one cyclic harmonic, excites too little).
    y, u, _ = arx_data(n=3000)
    psi = np.mod(np.arange(len(y)) * 2 * np.pi / 40, 2 * np.pi)
    csv = tmp_path / "parx.csv"
    with open(csv, "w") as f:
        f.write("time_s,y,u,azimuth_rad\n")
        for t in range(len(y)):
            f.write(f"{t * TS!r},{float(y[t])!r},{float(u[t])!r},{float(psi[t])!r}\n")
    p = identify.parx(y, u, orders=(2, 2, 1), azimuth=psi, harmonics=1, ts=TS)
    expected = cli_json("identify", "parx", "--input", str(csv), "--y", "y", "--u", "u",
                        "--orders", "2,2,1", "--harmonics", "1", "--json")
    assert p.parameter_names == [q["name"] for q in expected["parameters"]]
    np.testing.assert_allclose(p.parameters, [q["value"] for q in expected["parameters"]],
                               rtol=1e-9, atol=1e-12)  # the file's time_s gives ts to rounding
    assert p.predict(u, y, azimuth=psi).shape == y.shape


def test_detrend_fits_the_motion_about_the_means():
    # MATLAB's detrend(data, 0): each signal's mean removed, then the same least squares.
    y, u, _ = arx_data()
    y, u = y + 10 * y.std(), u - 0.5  # an output on an offset of 10 standard deviations
    m = identify.arx(y, u, orders=(4, 2, 1), ts=TS, detrend=True)
    phi, target = arx_regressors(y - y.mean(), u - u.mean(), 4, 2, 1)
    theta, *_ = np.linalg.lstsq(phi, target, rcond=None)
    np.testing.assert_allclose(m.parameters, theta, rtol=1e-10, atol=1e-12)
    r = m.report
    assert r["removed_means"] == pytest.approx([y.mean(), u.mean()], rel=1e-12)
    assert [p["value"] for p in r["parameters"]] == m.parameters.tolist()
    # Without: the offset is fitted, and the report says so.
    plain = identify.arx(y, u, orders=(4, 2, 1), ts=TS)
    assert any("mean" in w for w in plain.report["warnings"])

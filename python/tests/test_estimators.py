"""Estimators, estimate, spillover and place: streaming against batches, the inverse filter
against a simulated rotor's true modal states within its own reported error, the command
line's results and messages."""

import json
import math
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

import rotorstate
from rotorstate import Config, HarmonicEstimator, InverseFilter, KinematicObserver

REPO = pathlib.Path(__file__).resolve().parents[2]
RATE = 1000.0


def cli():
    for profile in ("debug", "release"):
        exe = REPO / "target" / profile / "rotorstate"
        if exe.exists():
            return str(exe)
    return shutil.which("rotorstate")


def cli_run(*args):
    exe = cli()
    if exe is None:
        pytest.skip("the rotorstate binary is not built")
    return subprocess.run([exe, *args], capture_output=True, text=True, timeout=300)


def cli_error(*args):
    r = cli_run(*args)
    assert r.returncode != 0
    line = r.stderr.strip().splitlines()[-1]
    assert line.startswith("error: ")
    return line[len("error: "):]


def two_mode_config():
    """The paper's rotor with two blade modes (so two sensors see every mode: no spillover) in
    forward flight with cyclic pitch, so that the steady state has harmonics 1..H."""
    c = Config.preset("bittanti-lovera")
    c.update({"blade.modes": 2, "flight.advance_ratio": 0.2, "flight.cyclic_cos": "2 deg"})
    return c


@pytest.fixture(scope="module")
def record():
    return rotorstate.simulate(two_mode_config(), duration=20.0, rate=RATE, snr=None, seed=1)


def accelerations(table, blade, sensors):
    return np.column_stack([table[f"b{blade}_acc{i}_mps2"] for i in sensors])


def test_step_equals_run_bit_for_bit(record):
    # `.run` steps the same core estimator (the `Estimator` trait's `step`) sample after sample
    # as `.step` does, with the same arithmetic in the same order: the numbers are identical,
    # not merely close.
    acc = accelerations(record, 1, [1, 4])[:3000]
    psi = record["azimuth_rad"][:3000]
    for make in (
        lambda: InverseFilter.design(two_mode_config(), modes=2, sensors=[0.1, 0.9]),
        lambda: KinematicObserver.design(two_mode_config(), modes=1, sensors=[0.1, 0.9]),
        lambda: HarmonicEstimator.design(two_mode_config(), modes=2, sensors=[0.1, 0.9]),
    ):
        streamed, batch = make(), make()
        steps = [streamed.step(a, p) for a, p in zip(acc, psi)]
        q_s = np.array([s[0] for s in steps])
        qd_s = np.array([s[1] for s in steps])
        q_b, qd_b = batch.run(acc, psi)
        assert q_b.shape == (3000, batch.modes)
        assert np.array_equal(q_s, q_b) and np.array_equal(qd_s, qd_b)
        # A batch in two pieces continues from the state the first left.
        again = make()
        q1, _ = again.run(acc[:1234], psi[:1234])
        q2, _ = again.run(acc[1234:], psi[1234:])
        assert np.array_equal(np.vstack([q1, q2]), q_b)
        # reset forgets: the same batch again gives the same numbers.
        batch.reset()
        assert np.array_equal(batch.run(acc, psi)[0], q_b)


def test_run_reads_a_non_contiguous_array_and_rejects_wrong_shapes(record):
    f = InverseFilter.design(two_mode_config(), modes=2, sensors=[0.1, 0.9])
    acc = accelerations(record, 1, [1, 2, 3, 4])[:500]
    psi = record["azimuth_rad"][:500]
    q_strided, _ = f.run(acc[:, ::3], psi)  # columns 1 and 4, a strided view
    f.reset()
    q_copy, _ = f.run(np.ascontiguousarray(acc[:, ::3]), psi)
    assert np.array_equal(q_strided, q_copy)
    with pytest.raises(rotorstate.EstimateError, match="4 column"):
        f.run(acc, psi)
    with pytest.raises(rotorstate.EstimateError, match="azimuth has 499 samples"):
        f.run(acc[:, ::3], psi[:-1])
    with pytest.raises(rotorstate.EstimateError, match="3 value"):
        f.step(np.zeros(3), 0.0)


def harmonics(x, psi, h):
    """Complex harmonics x_n (n = 0..h) of x(ψ) = Σ x_n e^{jnψ} + c.c. by least squares
    (numpy), over samples that need not span whole revolutions."""
    cols = [np.ones_like(psi)]
    for n in range(1, h + 1):
        cols += [np.cos(n * psi), np.sin(n * psi)]
    c, *_ = np.linalg.lstsq(np.column_stack(cols), x, rcond=None)
    out = [complex(c[0])]
    for n in range(1, h + 1):
        out.append(complex(c[2 * n - 1], -c[2 * n]) / 2)
    return np.array(out)


def test_the_inverse_filter_estimates_the_true_flap_within_its_reported_error(record):
    config = two_mode_config()
    f = InverseFilter.design(config, modes=2, sensors=[0.1, 0.9], error_bound=0.05, rate=RATE)
    assert f.alpha > 0 and math.isclose(f.alpha_per_rev, f.alpha / f.rotor_speed)
    assert np.all(np.abs(f.magnitude_error) <= 0.05 + 1e-9)  # the design rule holds
    assert np.allclose(f.stations_fraction, [0.1, 0.9])
    assert np.all(f.poles.real < 0)
    psi = record["azimuth_rad"]
    q, qd = f.run(accelerations(record, 1, [1, 4]), psi)
    truth = np.column_stack([record["b1_q1"], record["b1_q2"]])
    steady = slice(len(psi) // 2, None)  # the filter's transient (poles at −α) is long gone
    h = f.harmonics
    est = harmonics(q[steady, 0], psi[steady], h)
    true = np.array([harmonics(truth[steady, j], psi[steady], h) for j in range(2)])
    # Why this tolerance: with two modes and two sensors nothing spills over, and the filter
    # gives q̂_n = F_d(e^{jnΩT}) D_K(jnΩ) q_n at each harmonic n, so the error of mode 1 at n is
    # at most ‖F_d D_K − I‖₂ ‖q_n‖₂ — the digital complex error the design reports for
    # n = 1..H (`complex_error`; it is not the bound E itself, which constrains only the
    # magnitude |g|). At n = 0 the analog and FOH-digital filters agree (the hold keeps the DC
    # gain) and F D_K = g I with g(0) = det D_K(0)/d_α(0) = Π roots / Π poles (both monic
    # with the leading coefficient det A2): the coning's error is |g(0) − 1| q_0.
    g0 = np.prod(f.det_roots) / np.prod(f.poles)
    err = np.concatenate([[abs(g0 - 1)], f.complex_error])
    norm = np.linalg.norm(true, axis=0)
    floor = 1e-6 * np.abs(true[0]).max()  # the least-squares fit of a sampled record
    assert np.all(np.abs(est - true[0]) <= 1.02 * err * norm + floor), (est - true[0], err * norm)
    # And the estimate is close, not just bounded: within the largest error anywhere.
    rms_err = np.sqrt(np.mean((q[steady, 0] - truth[steady, 0]) ** 2))
    rms = np.sqrt(np.mean(truth[steady, 0] ** 2))
    assert rms_err <= err.max() * rms * 1.5


def test_estimate_gives_the_table_the_command_line_writes(record, tmp_path):
    out = rotorstate.estimate(record, method="inverse", modes=2, sensors=[1, 4])
    assert "b5_q2_est" in out.columns and out.units["b1_qd1_est"] == "1/s"
    f = InverseFilter.design(two_mode_config(), modes=2, sensors=[0.1, 0.9])
    q, _ = f.run(accelerations(record, 1, [1, 4]), record["azimuth_rad"])
    assert np.array_equal(out["b1_q1_est"], q[:, 0])  # blade 1: the same filter, the same data
    design = json.loads(out.metadata["rotorstate.estimate"])
    assert design["alpha_rad_s"] == pytest.approx(f.alpha, rel=1e-15)
    # The same table as `rotorstate estimate` writes: every column, bit for bit, and the design.
    path = tmp_path / "run.parquet"
    rotorstate.write(record, path)
    est = tmp_path / "est.parquet"
    r = cli_run("estimate", "--method", "inverse", "--input", str(path), "--out", str(est),
                "--modes", "2", "--use-sensors", "1,4", "--json")
    assert r.returncode == 0, r.stderr
    cli_out = rotorstate.read(est)
    assert cli_out.columns == out.columns
    for c in out.columns:
        assert np.array_equal(cli_out[c], out[c]), c
    assert json.loads(cli_out.metadata["rotorstate.estimate"]) == design
    _, summary = rotorstate.estimate(record, modes=2, sensors=[1, 4], return_summary=True)
    printed = json.loads(r.stdout)
    assert summary["alpha_per_rev"] == printed["alpha_per_rev"]
    rms = [e["rms_error"] for e in summary["errors"]]
    assert rms == [e["rms_error"] for e in printed["errors"]]


def test_estimate_errors_carry_the_command_line_message(record, tmp_path):
    path = tmp_path / "run.parquet"
    rotorstate.write(record, path)
    with pytest.raises(rotorstate.EstimateError) as e:
        rotorstate.estimate(record, modes=1, sensors=[9])
    message = cli_error("estimate", "--method", "inverse", "--input", str(path), "--out",
                        str(tmp_path / "e.parquet"), "--use-sensors", "9")
    assert str(e.value) == message.replace("--use-sensors", "sensors")


def test_design_errors(record):
    c = two_mode_config()
    with pytest.raises(rotorstate.EstimateError, match="metric"):
        InverseFilter.design(c, modes=2, sensors=[0.1, 0.9], metric="phase")
    with pytest.raises(rotorstate.EstimateError, match="designing the inverse-model filter"):
        InverseFilter.design(c, modes=2, sensors=[0.1])
    with pytest.raises(rotorstate.ConfigError, match="alpha"):
        InverseFilter.design(c, modes=2, sensors=[0.1, 0.9], alpha=-1.0)


def test_spillover_and_place_report_what_the_command_line_prints():
    c = Config.preset("bittanti-lovera")
    s = rotorstate.spillover(c, modes=1, sensors=[0.5], harmonics=4)
    r = cli_run("spillover", "--preset", "bittanti-lovera", "--modes", "1", "--sensors", "0.5",
                "--harmonics", "4", "--json")
    assert r.returncode == 0, r.stderr
    expected = json.loads(r.stdout)
    assert set(s) == set(expected)
    assert isinstance(s["stations"], np.ndarray)
    assert np.allclose(s["stations"], expected["stations"], rtol=1e-12)
    assert s["objective"] == pytest.approx(expected["objective"], rel=1e-12)
    p = rotorstate.place(c, 2, objective="condition", grid=20)
    r = cli_run("place", "--preset", "bittanti-lovera", "--count", "2", "--objective",
                "condition", "--grid", "20", "--json")
    assert r.returncode == 0, r.stderr
    expected = json.loads(r.stdout)
    assert np.allclose(p["best"]["stations"], expected["best"]["stations"], rtol=1e-12)
    assert p["best"]["objective"] == pytest.approx(expected["best"]["objective"], rel=1e-12)
    with pytest.raises(rotorstate.EstimateError, match="objective"):
        rotorstate.place(c, 2, objective="cheapest")

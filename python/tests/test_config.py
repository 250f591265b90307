"""Config and blade_modes: the command line's --set overrides and messages, TOML round trips,
and the blade's modes against closed-form results."""

import math
import os
import pathlib
import shutil
import subprocess
import tomllib

import numpy as np
import pytest

import rotorstate
from rotorstate import Config

REPO = pathlib.Path(__file__).resolve().parents[2]


def cli():
    """The workspace's `rotorstate` binary when it has been built (run-tests.sh builds it
    before the Python suite), else None."""
    for profile in ("debug", "release"):
        exe = REPO / "target" / profile / "rotorstate"
        if exe.exists():
            return str(exe)
    return shutil.which("rotorstate")


def cli_error(*args):
    """The one line the command line prints for a bad run, without `error: `."""
    exe = cli()
    if exe is None:
        pytest.skip("the rotorstate binary is not built")
    r = subprocess.run([exe, *args], capture_output=True, text=True, timeout=120)
    assert r.returncode != 0
    line = r.stderr.strip().splitlines()[-1]
    assert line.startswith("error: ")
    return line[len("error: "):]


BAD_SPEED = (
    'preset bittanti-lovera: --set rotor.speed=fast: "fast" is not a rotational speed or '
    'frequency: expected a number in rad/s or a string such as "27 rad/s", "480 rpm", "4.05 Hz"'
)


def test_a_bad_value_raises_a_config_error_with_the_command_line_message(tmp_path):
    c = Config.preset("bittanti-lovera")
    with pytest.raises(rotorstate.ConfigError) as e:
        c.set("rotor.speed", "fast")
    assert isinstance(e.value, rotorstate.RotorstateError)
    assert isinstance(e.value, ValueError)
    message = str(e.value)
    assert message == BAD_SPEED
    # The same text as `rotorstate simulate --set rotor.speed=fast` prints after `error: `.
    out = tmp_path / "run.parquet"
    assert message == cli_error(
        "simulate", "--preset", "bittanti-lovera", "--set", "rotor.speed=fast",
        "--duration", "0.1", "--out", str(out),
    )
    # The configuration is left as it was.
    assert c.overrides == []
    c.check()


def test_other_bad_configurations_match_the_command_line(tmp_path):
    with pytest.raises(rotorstate.ConfigError) as e:
        Config.preset("nope")
    assert str(e.value) == cli_error("blade", "--preset", "nope")
    c = Config.preset("bittanti-lovera")
    with pytest.raises(rotorstate.ConfigError) as e:
        c.set("rotor.hinge_offset", 9.0)
    assert str(e.value) == cli_error(
        "simulate", "--preset", "bittanti-lovera", "--set", "rotor.hinge_offset=9.0",
        "--out", str(tmp_path / "x.csv"),
    )
    with pytest.raises(rotorstate.ConfigError) as e:
        c.set("rotor.nonsense", 1)
    assert str(e.value) == cli_error(
        "simulate", "--preset", "bittanti-lovera", "--set", "rotor.nonsense=1",
        "--out", str(tmp_path / "x.csv"),
    )
    assert str(e.value).startswith("preset bittanti-lovera: --set rotor.nonsense=1: unknown field")
    bad = tmp_path / "bad.toml"
    bad.write_text("[rotor]\nblades = \"three\"\n")
    with pytest.raises(rotorstate.ConfigError) as e:
        Config.from_toml(bad)
    assert str(e.value) == f"{bad}:2:10: rotor.blades: invalid type: string \"three\", expected usize"
    assert str(e.value) == cli_error("blade", "--config", str(bad))
    with pytest.raises(rotorstate.ConfigError) as e:
        Config.from_toml(tmp_path / "missing.toml")
    assert str(e.value) == cli_error("blade", "--config", str(tmp_path / "missing.toml"))


def test_set_and_to_toml_round_trip(tmp_path):
    c = Config.preset("bittanti-lovera")
    assert c.source == "preset bittanti-lovera"
    same = c.set("rotor.speed", "8 Hz")
    assert same is c
    c.set("sensors.stations", [0.2, 0.8]).set("simulation.seed", 7)
    c.update({"rotor.radius": "9 m", "rotor.hinge_offset": 0.4})
    c.set("blade.modes", 2).set("measurement.snr_db", 40.0).set("initial.from", "rest")
    assert c.overrides == [
        "rotor.speed=8 Hz",
        "sensors.stations=[0.2, 0.8]",
        "simulation.seed=7",
        "rotor.radius=9 m",
        "rotor.hinge_offset=0.4",
        "blade.modes=2",
        "measurement.snr_db=40.0",
        "initial.from=rest",
    ]
    text = c.to_toml()
    doc = tomllib.loads(text)
    assert doc["rotor"]["speed"] == "8 Hz"
    assert doc["rotor"]["radius"] == "9 m"
    assert doc["rotor"]["hinge_offset"] == 0.4
    assert doc["sensors"]["stations"] == [0.2, 0.8]
    assert doc["simulation"]["seed"] == 7
    assert doc["blade"]["modes"] == 2
    assert doc["measurement"]["snr_db"] == 40.0
    assert doc["initial"]["from"] == "rest"
    # Untouched keys keep the preset's values.
    assert doc["rotor"]["blades"] == 5
    f = tmp_path / "run.toml"
    f.write_text(text)
    back = Config.from_toml(f)
    assert back.source == str(f)
    assert back.to_toml() == text
    assert tomllib.loads(back.to_toml()) == doc


def test_blade_modes_of_a_hinged_uniform_blade_match_the_closed_form():
    # A rigid uniform blade hinged at e flaps at ν² = 1 + (3/2) e / (R − e) per rev with a shape
    # linear from the hinge; an elastic blade's first mode is below it (Rayleigh's quotient of the
    # linear shape is an upper bound) and tends to it as the flap stiffness grows.
    c = Config.preset("bittanti-lovera")
    doc = tomllib.loads(c.to_toml())
    R, e = doc["rotor"]["radius"], doc["rotor"]["hinge_offset"]
    omega = doc["rotor"]["speed"]
    nu = math.sqrt(1 + 1.5 * e / (R - e))
    m = rotorstate.blade_modes(c)
    assert isinstance(m, rotorstate.BladeModes)
    assert m.count == doc["blade"]["modes"] == 4
    assert m.rotor_speed == omega and m.radius == R and m.root == e
    assert nu * (1 - 1e-4) < m.frequency_ratio[0] < nu
    stiff = rotorstate.blade_modes(c.set("blade.flap_stiffness", 1e8))
    assert stiff.frequency_ratio[0] == pytest.approx(nu, rel=1e-6)
    assert stiff.frequency[0] == pytest.approx(nu * omega, rel=1e-6)
    eta = stiff.shapes[0]
    np.testing.assert_allclose(eta, eta[-1] * (stiff.span - e) / (R - e), atol=1e-4)
    np.testing.assert_allclose(m.frequency_hz, m.frequency / (2 * np.pi), rtol=1e-15)
    assert m.nonrotating_frequency[0] == 0.0
    assert m.span[0] == e and m.span[-1] == pytest.approx(R) and m.span.shape == (101,)
    assert m.shapes.shape == (4, 101)
    assert np.all(np.diff(m.frequency) > 0)
    # Tip speed and solidity from the preset's numbers.
    assert m.tip_speed == pytest.approx(omega * R, rel=1e-15)
    b, chord = doc["rotor"]["blades"], doc["rotor"]["chord"]
    assert m.solidity == pytest.approx(b * chord / (math.pi * R), rel=1e-12)
    assert m.elastodyn.shape == (4, 5)
    np.testing.assert_allclose(m.elastodyn.sum(axis=1), 1.0, rtol=1e-9)


def test_a_blade_without_modes_is_a_model_error_in_context():
    c = Config.preset("bittanti-lovera").set("blade.flap_stiffness", 1e12)
    with pytest.raises(rotorstate.ModelError) as e:
        rotorstate.blade_modes(c)
    assert str(e.value).startswith(
        "computing blade modes at rotor.speed = 27 rad/s: blade modes could not be computed"
    )
    assert str(e.value) == cli_error(
        "blade", "--preset", "bittanti-lovera", "--set", "blade.flap_stiffness=1e12"
    )


def test_blade_modes_at_another_speed():
    c = Config.preset("bittanti-lovera")
    m = rotorstate.blade_modes(c, omega="8 Hz", points=11)
    assert m.rotor_speed == pytest.approx(16 * math.pi, rel=1e-15)
    assert m.span.shape == (11,)
    # A (nearly) rigid flap's ratio does not depend on the speed.
    stiff = Config.preset("bittanti-lovera").set("blade.flap_stiffness", 1e8)
    at_8_hz = rotorstate.blade_modes(stiff, omega="8 Hz").frequency_ratio[0]
    assert at_8_hz == pytest.approx(rotorstate.blade_modes(stiff).frequency_ratio[0], rel=1e-6)
    assert rotorstate.blade_modes(c, omega=30.0).rotor_speed == 30.0
    with pytest.raises(rotorstate.ConfigError) as e:
        rotorstate.blade_modes(c, omega="-3 Hz")
    assert str(e.value) == cli_error("blade", "--preset", "bittanti-lovera", "--omega=-3 Hz").replace(
        "--omega", "omega"
    )


def test_blade_modes_equal_the_command_line_json():
    exe = cli()
    if exe is None:
        pytest.skip("the rotorstate binary is not built")
    import json

    r = subprocess.run(
        [exe, "blade", "--preset", "prdl", "--omega", "500 rpm", "--json"],
        capture_output=True, text=True, check=True, timeout=120,
    )
    j = json.loads(r.stdout)
    m = rotorstate.blade_modes(Config.preset("prdl"), omega="500 rpm")
    hz = [mode["frequency_hz"] for mode in j["modes"]]
    np.testing.assert_allclose(m.frequency_hz, hz, rtol=1e-12)


def test_a_configuration_pickles_with_its_overrides(tmp_path):
    import pickle

    c = Config.preset("bittanti-lovera").set("rotor.speed", "8 Hz")
    back = pickle.loads(pickle.dumps(c))
    assert back.source == c.source and back.overrides == c.overrides
    assert back.to_toml() == c.to_toml()
    f = tmp_path / "run.toml"
    f.write_text(c.to_toml())
    from_file = pickle.loads(pickle.dumps(Config.from_toml(f)))
    assert from_file.source == str(f) and from_file.to_toml() == Config.from_toml(f).to_toml()

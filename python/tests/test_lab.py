"""The study, the telemetry readers, the balance calibration and the ElastoDyn import, each
against an independent reference: the command line's own output for the same run, the record a
synthesised recording was made from (within the 10-bit quantisation), numpy's least squares,
and the numbers of the ElastoDyn file read by a parser written here."""

import json
import pathlib
import re
import shutil
import subprocess
import tomllib

import numpy as np
import pyarrow.parquet as pq
import pytest

import rotorstate
from rotorstate import Config, MonteCarlo, daq

REPO = pathlib.Path(__file__).resolve().parents[2]


def cli():
    for profile in ("debug", "release"):
        exe = REPO / "target" / profile / "rotorstate"
        if exe.exists():
            return str(exe)
    return shutil.which("rotorstate")


def run_cli(*args, check=True):
    exe = cli()
    if exe is None:
        pytest.skip("the rotorstate binary is not built (run-tests.sh builds it first)")
    r = subprocess.run([exe, *map(str, args)], capture_output=True, text=True, timeout=300)
    if check:
        assert r.returncode == 0, r.stderr
    return r


def cli_error(*args):
    r = run_cli(*args, check=False)
    assert r.returncode != 0
    line = r.stderr.strip().splitlines()[-1]
    assert line.startswith("error: ")
    return line[len("error: "):]


def assert_same(a, b, path="results"):
    """Equal JSON values; floats to 1e-12 relative (one side may be a debug build)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), path
        for k in a:
            assert_same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, f"{path}[{i}]")
    elif isinstance(a, float) and isinstance(b, (int, float)) and not isinstance(b, bool):
        assert a == pytest.approx(b, rel=1e-12, abs=1e-300), path
    else:
        assert a == b, path


# --- study -----------------------------------------------------------------------------------


def test_study_returns_what_the_command_line_writes_to_metrics_json(tmp_path):
    got = rotorstate.study("bittanti-lovera", out=tmp_path / "py", quick=True, seed=3)
    run_cli("study", "--preset", "bittanti-lovera", "--quick", "--seed", "3", "--out", tmp_path / "cli")
    cli_metrics = json.loads((tmp_path / "cli" / "metrics.json").read_text())
    assert got["study"] == "bittanti-lovera" and got["source"] == "preset bittanti-lovera"
    assert got["wall_s"] > 0
    assert_same(got["results"], cli_metrics["results"])
    assert got["settings_not_used"] == cli_metrics["settings_not_used"]
    # The directory written from Python is the command line's: the same files, its own
    # metrics.json the dict returned, Parquet files pyarrow reads.
    assert sorted(p.name for p in (tmp_path / "py").iterdir()) == sorted(
        p.name for p in (tmp_path / "cli").iterdir()
    )
    assert json.loads((tmp_path / "py" / "metrics.json").read_text()) == got
    t = pq.read_table(tmp_path / "py" / "identification_A.parquet")
    assert "q1_true" in t.column_names and t.num_rows > 100


def test_the_study_monte_carlo_is_the_monte_carlo_object():
    cfg = Config.preset("bittanti-lovera")
    got = rotorstate.study(cfg, quick=True, monte_carlo=3, seed=5)
    mc = got["results"]["robustness"]["monte_carlo"]
    # --quick uses 12 s identification records.
    ref = MonteCarlo(cfg, record_s=12.0, seed=5).run(3)
    for key in ("runs", "seed", "snr_db", "station_error_std"):
        assert mc[key] == ref[key]
    for key in ("error_covariance", "fpe", "flap_rms_error"):
        assert mc[key] == ref[key]


def test_study_bad_input_is_the_command_lines_error(tmp_path):
    with pytest.raises(rotorstate.ConfigError) as e:
        rotorstate.study("bittanti-lovera", monte_carlo=10001)
    assert str(e.value) == "monte_carlo = 10001 must be an integer from 0 to 10000"
    with pytest.raises(rotorstate.ConfigError) as e:
        rotorstate.study("nope")
    assert str(e.value) == cli_error("study", "--preset", "nope", "--out", tmp_path / "x")
    # An output directory holding other files is refused before any work.
    busy = tmp_path / "busy"
    busy.mkdir()
    (busy / "keep.txt").write_text("mine")
    with pytest.raises(rotorstate.RecordError):
        rotorstate.study("bittanti-lovera", out=busy, quick=True)
    assert (busy / "keep.txt").read_text() == "mine"


# --- telemetry -------------------------------------------------------------------------------

LSB_V = 10.0 / 1024  # a 10-bit code over -5..+5 V
ACC_GAIN, PITCH_GAIN = 2.0, 0.01  # (m/s²)/V, rad/V


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """A simulated prdl run (1 s at 1000 Hz), a channel map placing blade 1's pitch and first
    accelerometer on channels 7 and 10, and the run synthesised by `rotorstate daq synthesise`
    as tagged words and as a PCM stream."""
    d = tmp_path_factory.mktemp("lab")
    table = rotorstate.simulate(Config.preset("prdl"), 1.0, 1000.0, seed=1)
    rotorstate.write(table, d / "run.parquet")
    acc, pitch = table["b1_acc1_mps2"], table["b1_pitch_rad"]
    acc_offset, pitch_offset = float(acc.mean()), float(pitch.mean())
    assert np.max(np.abs(acc - acc_offset)) / ACC_GAIN < 4.5  # inside full scale
    (d / "map.toml").write_text(
        f"""
[[channel]]
id = 2
name = "one_per_rev"
role = "one-per-rev"

[[channel]]
id = 3
name = "ramp"
role = "ramp"

[[channel]]
id = 7
name = "pitch_1"
role = "blade-pitch"
unit = "rad"
gain = {PITCH_GAIN}
offset = {pitch_offset!r}
blade = 1

[[channel]]
id = 10
name = "acc_1"
role = "blade-acceleration"
unit = "m/s^2"
gain = {ACC_GAIN}
offset = {acc_offset!r}
blade = 1
sensor = 1
"""
    )
    for kind, name in (("tagged", "run.tag"), ("pcm", "run.pcm")):
        run_cli("daq", "synthesise", d / "run.parquet", "--as", kind, "--map", d / "map.toml", "--out", d / name)
    return d, table, acc_offset


def test_channels_of_a_synthesised_tagged_recording_are_the_record_that_made_it(lab):
    d, table, _ = lab
    got = daq.channels(d / "run.tag", map=d / "map.toml", rate=1000.0)
    assert got.num_rows == table.num_rows
    assert {"time_s", "azimuth_rad", "b1_acc1_mps2", "b1_pitch_rad"} <= set(got.columns)
    assert got.units["b1_acc1_mps2"] == "m/s^2"
    np.testing.assert_allclose(got["time_s"], table["time_s"], atol=1e-12)
    # Within half a 10-bit step of the calibration (and not better than chance: it is quantised).
    err = got["b1_acc1_mps2"] - table["b1_acc1_mps2"]
    assert np.max(np.abs(err)) <= ACC_GAIN * LSB_V / 2 * (1 + 1e-9)
    assert np.max(np.abs(err)) > ACC_GAIN * LSB_V / 10
    perr = got["b1_pitch_rad"] - table["b1_pitch_rad"]
    assert np.max(np.abs(perr)) <= PITCH_GAIN * LSB_V / 2 * (1 + 1e-9)
    # The command line's own extraction of the same file, read by pyarrow.
    run_cli("daq", "channels", d / "run.tag", "--map", d / "map.toml", "--out", d / "cli.parquet")
    ref = pq.read_table(d / "cli.parquet")
    assert ref.column_names == got.columns
    for name in got.columns:
        np.testing.assert_array_equal(got[name], ref.column(name).to_numpy(), err_msg=name)


def test_decode_of_a_synthesised_pcm_stream_gives_the_volts_of_the_record(lab):
    d, table, acc_offset = lab
    got = daq.decode(d / "run.pcm", frame_rate=1000.0)
    # The last frame has no sync after it to confirm it: the decoder counts it lost (as
    # `rotorstate daq decode` does), so the table holds the first n − 1 frames.
    n = table.num_rows - 1
    assert got.num_rows == n
    summary = json.loads(got.metadata["rotorstate.daq.summary"])
    assert (summary["frames"], summary["lost_frames"]) == (n, 1)
    assert summary["lost"][0]["first_frame"] == n
    assert got.units["ch10_v"] == "V"
    np.testing.assert_array_equal(got["frame"], np.arange(n))
    np.testing.assert_allclose(got["time_s"], np.arange(n) / 1000.0, atol=1e-12)
    volts = (table["b1_acc1_mps2"][:n] - acc_offset) / ACC_GAIN
    assert np.max(np.abs(got["ch10_v"] - volts)) <= LSB_V / 2 * (1 + 1e-9)
    # The same stream through the channel map (format="prdl"): the calibrated channels.
    mapped = daq.channels(d / "run.pcm", format="prdl", map=d / "map.toml", rate=1000.0)
    assert mapped.num_rows >= n
    err = mapped["b1_acc1_mps2"][:n] - table["b1_acc1_mps2"][:n]
    assert np.max(np.abs(err)) <= ACC_GAIN * LSB_V / 2 * (1 + 1e-9)


def test_telemetry_bad_input_is_the_command_lines_error(lab, tmp_path):
    d, _, _ = lab
    missing = tmp_path / "none.tag"
    with pytest.raises(rotorstate.RotorstateError) as e:
        daq.channels(missing)
    assert str(e.value) == cli_error("daq", "channels", missing)
    with pytest.raises(rotorstate.DaqError) as e:
        daq.channels(d / "run.tag", rate=-1.0)
    assert "rate" in str(e.value) and "-1" in str(e.value)
    with pytest.raises(rotorstate.DaqError) as e:
        daq.channels(d / "run.pcm", format="prdl", mask="2,3")
    assert str(e.value).startswith("mask = 2,3: a PCM frame carries every channel")


# --- balance calibration ---------------------------------------------------------------------


def test_balance_calibration_is_numpy_least_squares(tmp_path):
    rng = np.random.default_rng(4)
    h_true = np.diag([100.0, 20.0, 30.0, 400.0, 90.0, 15.0]) + rng.normal(0, 3.0, (6, 6))
    rows = []
    for case in range(1, 9):
        x0 = rng.normal(0, 0.01, 6)
        y0 = rng.normal(0, 1.0, 6)
        rows.append([case, 1, *y0, *x0])
        for _ in range(5):
            x = x0 + rng.normal(0, 0.5, 6)
            y = y0 + h_true @ (x - x0) + rng.normal(0, 0.05, 6)
            rows.append([case, 0, *y, *x])
    names = ["case", "zero", "X", "L", "M", "Z", "Y", "N"] + [f"v{i}" for i in range(1, 7)]
    path = tmp_path / "cases.csv"
    with open(path, "w") as f:
        f.write(",".join(names) + "\n")
        for r in rows:
            f.write(",".join(repr(float(v)) for v in r) + "\n")
    run = tmp_path / "run.csv"
    volts = rng.normal(0, 0.3, (10, 6))
    with open(run, "w") as f:
        f.write(",".join(f"v{i}" for i in range(1, 7)) + "\n")
        for r in volts:
            f.write(",".join(repr(float(v)) for v in r) + "\n")

    got = rotorstate.calibrate_balance(path, apply=run, zero_row=1)

    # Reference: zero-differenced samples, H from numpy's lstsq.
    a = np.array(rows)
    xs, ys = [], []
    for case in np.unique(a[:, 0]):
        c = a[a[:, 0] == case]
        z, l = c[c[:, 1] > 0.5], c[c[:, 1] <= 0.5]
        xs.append(l[:, 8:] - z[:, 8:].mean(axis=0))
        ys.append(l[:, 2:8] - z[:, 2:8].mean(axis=0))
    x, y = np.vstack(xs), np.vstack(ys)
    ht, *_ = np.linalg.lstsq(x, y, rcond=None)
    np.testing.assert_allclose(got["h"], ht.T, rtol=1e-9, atol=1e-9)
    e = y - x @ ht
    n = x.shape[0]
    np.testing.assert_allclose(got["residual_std"], np.sqrt((e**2).sum(axis=0) / (n - 6)), rtol=1e-9)
    np.testing.assert_allclose(got["residual_rms"], np.sqrt((e**2).mean(axis=0)), rtol=1e-9)
    p = np.linalg.inv(x.T @ x)
    se = np.sqrt(np.outer(np.diag(e.T @ e / (n - 6)), np.diag(p)))
    np.testing.assert_allclose(got["standard_errors"], se, rtol=1e-8)
    assert got["samples"] == n and got["cases"] == 8
    assert got["components"] == ["X", "L", "M", "Z", "Y", "N"]
    s = np.linalg.svd(x, compute_uv=False)
    assert got["condition_number"] == pytest.approx(s[0] / s[-1], rel=1e-9)
    # The run's loads: y = H (x − x_zero), the zero reading its first row.
    np.testing.assert_allclose(got["loads"], (volts - volts[0]) @ got["h"].T, rtol=1e-12, atol=1e-12)
    assert np.allclose(got["h"], h_true, rtol=0.05, atol=0.5)
    assert rotorstate.calibrate_balance(path)["loads"] is None

    with pytest.raises(rotorstate.ConfigError, match="zero_row = 11 must be between 1 and the run's 10 rows"):
        rotorstate.calibrate_balance(path, apply=run, zero_row=11)
    short = tmp_path / "short.csv"
    short.write_text("\n".join(path.read_text().splitlines()[:5]) + "\n")
    with pytest.raises(rotorstate.DaqError) as err:
        rotorstate.calibrate_balance(short)
    assert str(err.value) == cli_error("calibrate", "balance", short)


# --- ElastoDyn -------------------------------------------------------------------------------

ELASTODYN = REPO / "crates/rotorstate-io/tests/data/elastodyn/NRELOffshrBsline5MW_Blade_v1.dat"


def parse_elastodyn(path):
    """The scalars (`value Label - …`) and the distributed-properties table of an ElastoDyn
    blade file with the PitchAxis column (OpenFAST 1–4)."""
    lines = path.read_text().splitlines()
    scalars, table = {}, []
    for i, line in enumerate(lines):
        m = re.match(r"\s*(\S+)\s+([A-Za-z]\w*(?:\(\d\))?)\s+-", line)
        if m:
            try:
                scalars[m.group(2).replace("(", "").replace(")", "")] = float(m.group(1))
            except ValueError:
                pass
        if line.split()[:1] == ["BlFract"]:
            for row in lines[i + 2 : i + 2 + int(scalars["NBlInpSt"])]:
                table.append([float(v) for v in row.split()])
    return scalars, np.array(table)


def test_import_elastodyn_is_the_files_blade(tmp_path):
    text = rotorstate.import_elastodyn(ELASTODYN)
    assert text == run_cli("import", "elastodyn", ELASTODYN).stdout
    blade = tomllib.loads(text)["blade"]
    s, t = parse_elastodyn(ELASTODYN)
    frac, mass, flap = t[:, 0], t[:, 3] * s["AdjBlMs"], t[:, 4] * s["AdjFlSt"]
    m, k = blade["mass_per_length"], blade["flap_stiffness"]
    assert m["span_fraction"] == k["span_fraction"]
    for f, mv, kv in zip(m["span_fraction"], m["values"], k["values"]):
        at = np.flatnonzero(frac == f)
        assert at.size >= 1, f
        assert mv == pytest.approx(mass[at[0]], rel=1e-12)
        assert kv == pytest.approx(flap[at[0]], rel=1e-12)
    assert set(m["span_fraction"]) == set(frac)
    assert blade["damping_ratio"] == pytest.approx([s["BldFlDmp1"] / 100, s["BldFlDmp2"] / 100])
    assert blade["root"] == "cantilever"
    with pytest.raises(rotorstate.RecordError) as e:
        rotorstate.import_elastodyn(tmp_path / "none.dat")
    assert str(e.value) == cli_error("import", "elastodyn", tmp_path / "none.dat")


# --- impact test -----------------------------------------------------------------------------

MODES_HZ, ZETA = (6.0, 21.0), (0.01, 0.01)
STATIONS = (0.25, 0.5, 0.75, 1.0)


def shape(j, xi):
    # Two shapes of a cantilever-like blade, 1 at the tip; the second has a node at ξ = 0.6.
    return xi**2 if j == 0 else xi**2 * (xi - 0.6) / 0.4


def test_modal_test_finds_the_modes_of_a_synthesised_two_mode_blade(tmp_path):
    """Hits of a roving hammer (3 per station) on a two-mode system with a fixed accelerometer
    at the tip, the responses computed here by scipy.signal.lsim of each mode's acceleration
    over force s²/(s² + 2ζωs + ω²) (unit modal masses)."""
    from scipy import signal

    fs, n = 1000.0, 4000
    t = np.arange(n) / fs
    pulse = np.where(t < 0.003, 100.0 * np.sin(np.pi * t / 0.003), 0.0)
    rng = np.random.default_rng(2)
    lines = ["time_s,force_n,response_mps2,station_xi,hit"]
    hit = 0
    for xi in STATIONS:
        for _ in range(3):
            hit += 1
            f = np.roll(pulse, 100) * (1 + 0.05 * rng.standard_normal())
            a = np.zeros(n)
            for j, (fn, z) in enumerate(zip(MODES_HZ, ZETA)):
                w = 2 * np.pi * fn
                sys = signal.lti([1.0, 0.0, 0.0], [1.0, 2 * z * w, w * w])
                _, y, _ = signal.lsim(sys, f, t)
                a += shape(j, 1.0) * shape(j, xi) * y
            a += 1e-4 * rng.standard_normal(n)
            lines += [
                f"{float(t[k])!r},{float(f[k])!r},{float(a[k])!r},{xi},{hit}" for k in range(n)
            ]
    path = tmp_path / "hits.csv"
    path.write_text("\n".join(lines) + "\n")

    got = rotorstate.modal_test(path, modes=2, max_frequency=60.0)
    assert got["hits"] == got["hits_used"] == 12
    assert got["stations_xi"] == list(STATIONS)
    assert len(got["modes"]) == 2
    for m, fn in zip(got["modes"], MODES_HZ):
        # Within the FRF's line spacing (fs / n = 0.25 Hz) of the truth.
        assert abs(m["frequency_hz"] - fn) < 0.25, (m["frequency_hz"], fn)
        assert m["damping_ratio"] is not None and m["damping_ratio"] > 0
    for j, m in enumerate(got["modes"]):
        s = np.array(m["shape"])
        ref = np.array([shape(j, xi) for xi in STATIONS])
        s = s / s[-1]
        np.testing.assert_allclose(s, ref / ref[-1], atol=0.05, err_msg=f"mode {j + 1}")
    assert got["blade_shape_toml"].count("[[blade.shape]]") >= 2
    # The command line's JSON of the same file.
    ref = json.loads(run_cli("modal-test", "--input", path, "--modes", 2, "--max-frequency", 60, "--json").stdout)
    ref["blade_shape_toml"] = got["blade_shape_toml"]
    assert_same(got, ref, "modal_test")

    with pytest.raises(rotorstate.ConfigError) as e:
        rotorstate.modal_test(path, force_window="-1s")
    assert str(e.value) == cli_error("modal-test", "--input", path, "--force-window=-1s").replace(
        "--force-window", "force_window"
    )

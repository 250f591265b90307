"""examples/python/tour.py runs as written, and what it prints means what it says."""

import pathlib
import re
import subprocess
import sys

import pyarrow.parquet as pq

import rotorstate

REPO = pathlib.Path(__file__).resolve().parents[2]


def test_the_python_tour_runs_as_written(tmp_path):
    script = REPO / "examples" / "python" / "tour.py"
    r = subprocess.run(
        [sys.executable, str(script), str(tmp_path)],
        capture_output=True, text=True, timeout=300, cwd=tmp_path,
    )
    assert r.returncode == 0, r.stderr
    out = r.stdout
    # The Campbell warning of the rig (as day.sh prints it from the command line).
    assert "warning: mode 2 crosses 5/rev at 1132 rpm" in out
    # The identified flap pair sits at the blade's first mode (1.32/rev at 1200 rpm; its
    # aerodynamic damping moves it by percents): an independent physical check of the chain.
    poles = [float(v) for v in re.search(r"ARX poles per rev: \[([^\]]*)\]", out).group(1).split()]
    first = rotorstate.blade_modes(
        rotorstate.Config.from_toml(REPO / "examples" / "day-at-the-rig" / "rotor.toml")
    ).frequency_ratio[0]
    assert min(abs(p - first) for p in poles) < 0.05 * first, (poles, first)
    fit = float(re.search(r"simulation fit ([0-9.]+) %", out).group(1))
    assert fit > 70.0, out
    # The multisine lines are excited: coherence near 1 at 1..4/rev.
    for c in re.findall(r"coherence ([0-9.]+)", out):
        assert float(c) > 0.95, out
    # The file it writes is standard Parquet with the simulator's columns.
    t = pq.read_table(tmp_path / "run.parquet")
    assert {"time_s", "azimuth_rad", "b1_acc1_mps2", "b1_q1", "b1_pitch_rad"} <= set(t.column_names)

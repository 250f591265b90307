"""A notebook-style tour of rotorstate from Python: the day at the rig of
``examples/day-at-the-rig`` (a 4-bladed hingeless model rotor, R = 1 m, 1200 rpm, a 1..4/rev
multisine on the collective) — the rotor's modes and Campbell diagram, what its accelerometers
see, a simulated run, the blade states estimated from the accelerometers, a model identified from
the estimate and the spectra that check it. Each step is one call into the Rust core.

Run it as ``python examples/python/tour.py [OUT_DIR]`` after ``pip install .`` in the repository
(it also uses scipy to decimate); ``python/tests/test_examples.py`` runs it as written. Units are
SI (docs/model.md).
"""

import pathlib
import sys
import tempfile

import numpy as np
import scipy.signal

import rotorstate
from rotorstate import identify, spectral

HERE = pathlib.Path(__file__).resolve().parent

# %% The rig file: rotor, blade, sensors at 0.15 R and the tip, the multisine, the channel map.
config = rotorstate.Config.from_toml(HERE.parent / "day-at-the-rig" / "rotor.toml")
modes = rotorstate.blade_modes(config)
rev_hz = modes.rotor_speed / (2 * np.pi)
print(f"rotor speed {rev_hz:.1f} Hz; modes at", np.round(modes.frequency_ratio, 2), "per rev")

# %% The Campbell diagram: crossings of the n/rev lines and those near the operating speed.
campbell = rotorstate.campbell(config, points=80)
print(len(campbell["crossings"]), "crossings of 1..8/rev below", round(campbell["speeds_rpm"][-1]), "rpm")
for warning in campbell["warnings"]:
    print("warning:", warning)

# %% What the two accelerometers see of the blade's modes: Ω_j(x)/Ω at each station.
seen = rotorstate.sensitivity(config, modes=2)
print("characteristic frequencies per rev (sensor × mode):")
print(np.round(seen["characteristic_frequency_per_rev"], 3))

# %% A simulated run: 6 s at 2 kHz, as a table pandas, polars and pyarrow read directly.
rate = 2000.0
table = rotorstate.simulate(config, duration=6.0, rate=rate, seed=7)
print(len(table.columns), "columns; b1_acc1_mps2 in", table.units["b1_acc1_mps2"])

# %% The inverse-model filter for two modes from the two sensors, designed on the nominal blade.
inverse = rotorstate.InverseFilter.design(config, modes=2, sensors=[0.15, 1.0], harmonics=4, rate=rate)
accelerations = np.column_stack([table["b1_acc1_mps2"], table["b1_acc2_mps2"]])
q, qd = inverse.run(accelerations, table["azimuth_rad"])
later = slice(q.shape[0] // 3, None)  # after the filter and the multisine have settled
truth = table["b1_q1"][later]
print(f"α = {inverse.alpha_per_rev:.3f}/rev; flap estimate rms error "
      f"{np.std(q[later, 0] - truth):.2e} against the flap's rms {np.std(truth):.2e}")

# %% A model of the estimated flap's response to the pitch: ARX(4, 4, 1) at 400 Hz (higher orders
# fit unstable poles on this short record: check `model.poles` before trusting a model).
factor = 5
y = scipy.signal.decimate(q[later, 0], factor, ftype="fir")
u = scipy.signal.decimate(table["b1_pitch_rad"][later], factor, ftype="fir")
fs = rate / factor
model = identify.arx(y, u, orders=(4, 4, 1), ts=1 / fs, detrend=True, rotor_speed=modes.rotor_speed)
assert np.all(np.abs(model.poles) < 1), "unstable model"
print("ARX poles per rev:", np.round(model.pole_per_rev, 2), "damping", np.round(model.pole_damping_ratio, 2))
fit = 100 * (1 - np.std((y - y.mean()) - model.simulate(u - u.mean())) / np.std(y))
print(f"simulation fit {fit:.1f} %")

# %% The spectra that check it: the estimate's response to the pitch at the excited lines.
f, h = spectral.frf(u, y, fs=fs, nperseg=400)
_, coherence = spectral.coherence(u, y, fs=fs, nperseg=400)
for n in range(1, 5):
    k = int(np.argmin(np.abs(f - n * rev_hz)))
    print(f"{n}/rev ({f[k]:.0f} Hz): |H| = {abs(h[k]):.3f}, coherence {coherence[k]:.3f}")

# %% The run to a file the command line reads as it is (`rotorstate estimate --input ...`).
out = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path(tempfile.mkdtemp())
rotorstate.write(table, out / "run.parquet")
print("wrote", out / "run.parquet")

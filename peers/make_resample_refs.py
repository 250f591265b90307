"""Reference resampling for rotorstate's `spectral::ResampleSpec` from scipy.signal.

Each case: a record at `fs` Hz (two tones on an offset, plus a tone above
the new Nyquist frequency that the anti-alias filter must remove), filtered by
scipy.signal.sosfiltfilt(butter(order, cutoff, fs=fs, output='sos'), x, padtype=None) —
forward and backward, each pass started at the steady state of its first sample, as rotorstate
does — then read at the new instants m/rate by 3-point Lagrange interpolation through the two
samples before ceil(p) and ceil(p) itself (p the instant in input samples), written here from
its formula. Writes crates/rotorstate/tests/data/resample_refs.json.
Run: .venv-peers/bin/python peers/make_resample_refs.py
"""
import json, pathlib
import numpy as np
import scipy
import scipy.signal as sig


def lagrange3(x, p):
    n = int(np.ceil(p - 1e-9))
    u = p - n
    if abs(u) <= 1e-9:
        return x[n]
    if n < 2:
        return x[n] * (1 + u) - x[n - 1] * u
    return (0.5 * u * (u + 1)) * x[n - 2] - u * (u + 2) * x[n - 1] + 0.5 * (u + 1) * (u + 2) * x[n]


cases = []
for fs, rate, order, cutoff in [(500.0, 175.0, 4, None), (1000.0, 250.0, 6, 80.0), (500.0, 100.0, 3, None)]:
    n = int(fs * 4) + 1
    t = np.arange(n) / fs
    x = 0.7 + np.sin(2 * np.pi * 4.3 * t) + 0.4 * np.cos(2 * np.pi * 17.2 * t + 0.3) \
        + 0.2 * np.sin(2 * np.pi * (0.75 * rate) * t)
    fc = cutoff if cutoff is not None else 0.4 * rate
    sos = sig.butter(order, fc, fs=fs, output='sos')
    y = sig.sosfiltfilt(sos, x, padtype=None)
    rows_out = int(np.floor((n - 1) / fs * rate * (1 + 1e-12))) + 1
    pos = [min(m / rate * fs, n - 1) for m in range(rows_out)]
    out = [float(lagrange3(y, p)) for p in pos]
    cases.append({"fs": fs, "rate": rate, "order": order, "cutoff": cutoff, "x": x.tolist(),
                  "y": out})

path = pathlib.Path(__file__).resolve().parent.parent / "crates/rotorstate/tests/data/resample_refs.json"
path.write_text(json.dumps({"scipy": scipy.__version__, "numpy": np.__version__, "cases": cases}))
print(f"wrote {path} ({len(cases)} cases)")

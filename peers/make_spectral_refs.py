"""Reference Welch PSD / CSD / coherence from scipy.signal for rotorstate's spectral tests.

Writes crates/rotorstate/tests/data/spectral_refs.json:
inputs x, y (seeded numpy), and for each case the scipy outputs.
Run: .venv-peers/bin/python peers/make_spectral_refs.py
"""
import json, pathlib
import numpy as np
import scipy
import scipy.signal as sig

rng = np.random.default_rng(20240505)
n = 3000
fs = 175.0
x = rng.standard_normal(n)
# y: a second-order filter of x plus independent noise, so coherence is between 0 and 1
b, a = [0.2, 0.1], [1.0, -1.2, 0.6]
y = sig.lfilter(b, a, x) + 0.3 * rng.standard_normal(n) + 0.7

cases = [
    dict(name="hann256_default_density", window="hann", nperseg=256, noverlap=None, detrend="constant", scaling="density"),
    dict(name="hann255_odd_spectrum", window="hann", nperseg=255, noverlap=100, detrend="constant", scaling="spectrum"),
    dict(name="boxcar127_nodetrend_density", window="boxcar", nperseg=127, noverlap=0, detrend=False, scaling="density"),
    dict(name="exp200_tau40_spectrum", window=("exponential", 0, 40.0), nperseg=200, noverlap=50, detrend="constant", scaling="spectrum"),
]
out = dict(
    script="peers/make_spectral_refs.py",
    numpy=np.__version__,
    scipy=scipy.__version__,
    fs=fs,
    x=x.tolist(),
    y=y.tolist(),
    cases=[],
)
for c in cases:
    kw = dict(fs=fs, window=c["window"], nperseg=c["nperseg"], noverlap=c["noverlap"],
              detrend=c["detrend"], scaling=c["scaling"])
    f, pxx = sig.welch(x, **kw)
    _, pyy = sig.welch(y, **kw)
    _, pxy = sig.csd(x, y, **kw)
    kwc = {k: v for k, v in kw.items() if k != "scaling"}
    _, cxy = sig.coherence(x, y, **kwc)
    w = c["window"]
    out["cases"].append(dict(
        name=c["name"], window=w if isinstance(w, str) else list(w), nperseg=c["nperseg"],
        noverlap=c["noverlap"], detrend=c["detrend"] or "none", scaling=c["scaling"],
        f=f.tolist(), pxx=pxx.tolist(), pyy=pyy.tolist(),
        pxy_re=pxy.real.tolist(), pxy_im=pxy.imag.tolist(), cxy=cxy.tolist()))

path = pathlib.Path(__file__).resolve().parent.parent / "crates/rotorstate/tests/data/spectral_refs.json"
path.write_text(json.dumps(out))
print("wrote", path, "numpy", np.__version__, "scipy", scipy.__version__)

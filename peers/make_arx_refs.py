"""Reference ARX least-squares solutions from numpy.linalg.lstsq for rotorstate's ARX tests.

The regression is built exactly as rotorstate's ARX: rows t = max_lag..N-1 of
[-y(t-1) .. -y(t-na), u_i(t-nk_i) .. u_i(t-nk_i-nb_i+1) ...] against y(t).
Writes crates/rotorstate/tests/data/arx_refs.json.
Run: .venv-peers/bin/python peers/make_arx_refs.py
"""
import json, pathlib
import numpy as np
import scipy
import scipy.signal as sig

rng = np.random.default_rng(7)


def regression(y, us, na, nbs, nks):
    lag = max([na] + [nk + nb - 1 for nb, nk in zip(nbs, nks) if nb > 0])
    rows = []
    for t in range(lag, len(y)):
        r = [-y[t - k] for k in range(1, na + 1)]
        for u, nb, nk in zip(us, nbs, nks):
            r += [u[t - nk - k] for k in range(nb)]
        rows.append(r)
    return np.array(rows), y[lag:]


cases = []
n = 1500
# SISO: ARX(4,2,1) with coloured (not white) equation noise, so the fit is not exact
u = rng.standard_normal(n)
e = 0.1 * rng.standard_normal(n)
a = [1.0, -1.5, 0.7, -0.1, 0.05]
b = [0.0, 1.0, 0.5]
y = sig.lfilter(b, a, u) + sig.lfilter([1.0, 0.5], [1.0], e)
phi, rhs = regression(y, [u], 4, [2], [1])
theta, *_ = np.linalg.lstsq(phi, rhs, rcond=None)
cases.append(dict(name="siso_4_2_1", na=4, nb=[2], nk=[1], y=y.tolist(), u=[u.tolist()], theta=theta.tolist(),
                  rss=float(np.sum((rhs - phi @ theta) ** 2))))
# MISO: two inputs, nb = [2, 3], nk = [1, 0]
u1 = rng.standard_normal(n)
u2 = np.sign(rng.standard_normal(n))
e = 0.2 * rng.standard_normal(n)
y = (sig.lfilter([0.0, 0.8, -0.3], [1.0, -0.9, 0.2], u1) + sig.lfilter([0.4, 0.2, 0.1], [1.0, -0.9, 0.2], u2)
     + sig.lfilter([1.0], [1.0, -0.9, 0.2], e))
phi, rhs = regression(y, [u1, u2], 2, [2, 3], [1, 0])
theta, *_ = np.linalg.lstsq(phi, rhs, rcond=None)
cases.append(dict(name="miso_2_23_10", na=2, nb=[2, 3], nk=[1, 0], y=y.tolist(), u=[u1.tolist(), u2.tolist()],
                  theta=theta.tolist(), rss=float(np.sum((rhs - phi @ theta) ** 2))))
out = dict(script="peers/make_arx_refs.py", numpy=np.__version__, scipy=scipy.__version__, cases=cases)
path = pathlib.Path(__file__).resolve().parent.parent / "crates/rotorstate/tests/data/arx_refs.json"
path.write_text(json.dumps(out))
print("wrote", path, "numpy", np.__version__, "scipy", scipy.__version__)

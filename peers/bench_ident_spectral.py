"""Side-by-side timing of rotorstate's identification and spectral work against numpy/scipy
(and SIPPY's BJ if `sippy_unipi` is installed), on the same deterministic data.

Both sides generate the data with the same 64-bit LCG, so the records are identical.
Run from the worktree root:
    .venv-peers/bin/python peers/bench_ident_spectral.py [--skip-sippy]
It builds and runs `cargo run --release -p rotorstate --example bench_ident_spectral` for the
Rust figures, then prints medians (s) and ratios (peer / rotorstate).

Timing is in-process on both sides (no interpreter or process start): one warm-up call, then
the median of 7 for the Box–Jenkins fits. The scipy BJ fit runs in a child process of this
script with `OPENBLAS_NUM_THREADS=1`, like the single-threaded Rust fit: with the default BLAS
threads (and worse, right after the multi-threaded 10⁶-sample `numpy.linalg.lstsq`) it was up to
2.5× slower on this shared 2-core machine, which would flatter the ratio.
"""
import json, os, statistics, subprocess, sys, time
import numpy as np
import scipy
import scipy.signal as sig
from scipy.optimize import least_squares

M64 = (1 << 64) - 1


def lcg(n, seed):
    s = seed
    out = np.empty(n)
    for k in range(n):
        s = (s * 6364136223846793005 + 1442695040888963407) & M64
        out[k] = ((s >> 11) / float(1 << 53) - 0.5) * np.sqrt(12.0)
    return out


F = np.convolve([1.0, -1.5, 0.7], [1.0, -0.4, 0.3])
D = np.convolve([1.0, -1.2, 0.6], [1.0, 0.3, 0.4])
B = [0.0, 1.0, 0.5]
C = [1.0, 0.5, 0.2]
TRUTH = np.concatenate([[1.0, 0.5], C[1:], D[1:], F[1:]])


def bj_data(n):
    u = lcg(n, 1)
    e = 0.5 * lcg(n, 2)
    y = sig.lfilter(B, F, u) + sig.lfilter(C, D, e)
    return y, u


def median(reps, f):
    t = []
    for _ in range(reps):
        s = time.perf_counter()
        f()
        t.append(time.perf_counter() - s)
    return statistics.median(t)


def arx_lstsq(y, u, na=4, nb=2, nk=1):
    lag = max(na, nk + nb - 1)
    n = len(y)
    cols = [-y[lag - k:n - k] for k in range(1, na + 1)] + [u[lag - nk - k:n - nk - k] for k in range(nb)]
    phi = np.column_stack(cols)
    theta, *_ = np.linalg.lstsq(phi, y[lag:], rcond=None)
    return theta


def bj_residual(th, y, u):
    b = np.concatenate([[0.0], th[0:2]])
    c = np.concatenate([[1.0], th[2:4]])
    d = np.concatenate([[1.0], th[4:8]])
    f = np.concatenate([[1.0], th[8:12]])
    v = y - sig.lfilter(b, f, u)
    return sig.lfilter(d, c, v)


def bj_scipy(y, u):
    # initial guess: ARX(4,2,1) for B/F, no noise model (C = D = 1)
    a = arx_lstsq(y, u, 4, 2, 1)
    th0 = np.concatenate([a[4:6], np.zeros(2), np.zeros(4), a[0:4]])
    res = least_squares(bj_residual, th0, args=(y, u), method="lm", xtol=1e-10, ftol=1e-10)
    return res


def main():
    # ROTORSTATE_BENCH_BIN: a prebuilt example binary instead (e.g. to compare two builds)
    cmd = os.environ.get("ROTORSTATE_BENCH_BIN")
    cmd = [cmd] if cmd else ["cargo", "run", "--release", "-q", "-p", "rotorstate", "--example",
                             "bench_ident_spectral"]
    rust = subprocess.run(cmd, capture_output=True, text=True, check=True)
    r = json.loads(rust.stdout.strip().splitlines()[-1])
    print(f"numpy {np.__version__}, scipy {scipy.__version__}, python {sys.version.split()[0]}")
    # Box–Jenkins in a child process with one BLAS thread (see the module docstring)
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    child = subprocess.run([sys.executable, __file__, "--bj-child"], env=env,
                           capture_output=True, text=True, check=True)
    c = json.loads(child.stdout.strip().splitlines()[-1])
    yb, ub = bj_data(10_000)
    t_bj = c["t"]
    res_x = np.array(c["x"])
    loss_py = float(np.mean(bj_residual(res_x, yb, ub) ** 2))
    err_py = float(np.linalg.norm(res_x - TRUTH))
    th_rs = np.array(r["bj_theta"])
    # the Rust estimate's loss through scipy's own residual function
    loss_rs_py = float(np.mean(bj_residual(th_rs, yb, ub) ** 2))
    # the minimiser itself, to tolerances far tighter than either fit's (not timed)
    tight = least_squares(bj_residual, res_x, args=(yb, ub), method="lm",
                          xtol=1e-15, ftol=1e-15, gtol=1e-15)
    loss_tight = float(np.mean(tight.fun ** 2))
    y, u = bj_data(1_000_000)
    rows = []
    t_arx = median(7, lambda: arx_lstsq(y, u))
    theta = arx_lstsq(y, u)
    diff = np.max(np.abs(theta - np.array(r["arx_theta"])))
    rows.append(("ARX(4,2) 1e6 samples: build Φ + numpy.linalg.lstsq", t_arx, r["arx_4_2_1e6_s"]))
    kw = dict(fs=175.0, nperseg=1024)
    rows.append(("Welch PSD 1e6 (scipy.signal.welch)", median(7, lambda: sig.welch(y, **kw)), r["welch_1e6_s"]))
    rows.append(("CSD 1e6 (scipy.signal.csd)", median(7, lambda: sig.csd(u, y, **kw)), r["csd_1e6_s"]))
    rows.append(("coherence 1e6 (scipy.signal.coherence)", median(7, lambda: sig.coherence(u, y, **kw)), r["coherence_1e6_s"]))
    rows.append(("BJ(2,2,4,4) 1e4 (scipy.optimize.least_squares, lm)", t_bj, r["bj_1e4_s"]))
    print(f"{'task':58s} {'peer s':>10s} {'rotorstate s':>13s} {'ratio':>8s}")
    for name, tp, tr in rows:
        print(f"{name:58s} {tp:10.4g} {tr:13.4g} {tp / tr:8.1f}")
    print(f"ARX max |θ_numpy − θ_rotorstate| = {diff:.3e}")
    print(f"BJ loss: scipy {loss_py:.15f} (nfev {c['nfev']}, {c['calls']} residual calls with the "
          f"finite-difference Jacobian), rotorstate "
          f"{r['bj_loss']:.15f} ({r['bj_iterations']} iterations); rotorstate θ through scipy's "
          f"residual {loss_rs_py:.15f}; minimiser {loss_tight:.15f}")
    print(f"BJ ‖θ − θ_true‖: scipy {err_py:.6e}, rotorstate {r['bj_param_error']:.6e}, minimiser "
          f"{np.linalg.norm(tight.x - TRUTH):.6e}; ‖θ − θ_minimiser‖: scipy "
          f"{np.linalg.norm(res_x - tight.x):.3e}, rotorstate {np.linalg.norm(th_rs - tight.x):.3e}")
    print(f"UDU RLS updates/s: n=6 {r['udu_rls_updates_per_s']['6']:.3e}, n=20 {r['udu_rls_updates_per_s']['20']:.3e}")
    if "--skip-sippy" in sys.argv[1:]:
        return
    try:
        from sippy_unipi import system_identification
        import warnings
        warnings.filterwarnings("ignore")
        t0 = time.perf_counter()
        s = system_identification(yb, ub, "BJ", BJ_orders=[2, 2, 4, 4, 1], max_iterations=200)
        t_s = time.perf_counter() - t0
        h_den = np.asarray(s.H.den[0][0], dtype=float)
        g_den = np.asarray(s.G.den[0][0], dtype=float)
        hr = max(abs(np.roots(h_den)))
        gr = max(abs(np.roots(g_den)))
        vn = float(np.mean((yb - np.ravel(s.Yid)) ** 2))
        print(f"SIPPY BJ (sippy_unipi): {t_s:.3g} s once, ratio {t_s / r['bj_1e4_s']:.1f}; "
              f"max |root| of H denominator {hr:.4f}, of G denominator {gr:.4f}; mean (y − Yid)² {vn:.6f}")
    except Exception as ex:  # noqa: BLE001 - optional peer
        print(f"SIPPY BJ not run: {type(ex).__name__}: {ex}")


def bj_child():
    """Time the scipy BJ fit alone (one warm-up, median of 7); print JSON."""
    global bj_residual
    yb, ub = bj_data(10_000)
    plain, calls = bj_residual, [0]

    def counted(th, y, u):
        calls[0] += 1
        return plain(th, y, u)

    bj_residual = counted
    res = bj_scipy(yb, ub)
    bj_residual = plain
    t = median(7, lambda: bj_scipy(yb, ub))
    print(json.dumps({"t": t, "x": res.x.tolist(), "nfev": int(res.nfev), "calls": calls[0]}))


if __name__ == "__main__":
    if "--bj-child" in sys.argv[1:]:
        bj_child()
    else:
        main()

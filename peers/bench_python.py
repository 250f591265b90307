"""Side-by-side timing of the Python bindings (`rotorstate` installed in the running
interpreter) against numpy/scipy and against the Rust library, in one run.

Run by hand from the worktree root, in the test environment (the package and scipy installed):
    .venv-test/bin/python peers/bench_python.py [--rust]

- ARX(4,2,1) on 10⁶ samples: `rotorstate.identify.arx` vs building Φ + `numpy.linalg.lstsq`.
- Box–Jenkins (2,2,4,4,1) on 10⁴ samples: `rotorstate.identify.bj` vs
  `scipy.optimize.least_squares` (method lm, ARX start; one BLAS thread, in a child process).
  Both on the records of peers/bench_ident_spectral.py (same LCG, same system).
- `InverseFilter.step`: per-call time from Python (K = 2 at 20 kHz, α = 5 rad/s, H = 4, the
  configuration of the criterion bench `stream_per_sample`), against the Rust library's
  per-sample cost.
- `InverseFilter.run` on 10⁶ samples against the Rust library's time for the same work (10⁶
  times its per-sample `Estimator::step` cost).
- `rotorstate.spectral.welch` vs `scipy.signal.welch` on 10⁶ samples (Hann, 1024, 50 %), the
  same array, results equal to 1e-10.

The Rust figures: with `--rust PROFILE` (`release`: fat LTO, as the criterion benches;
`python-release`: the profile the package is built in) the script builds and runs the examples
`bench_inverse_run` (the same filter, the same loop as `.run`, over 10⁶ samples) and
`bench_ident_spectral` (ARX's streaming QR accumulator and BJ) of that profile, the former also timing the
binding's identification work (`IoData::new` + `ModelSpec::fit_one_step`, ARX and BJ on the same records); without it the Rust
step is ROTORSTATE_STEP_NS (default 51 ns: BENCHMARKS.md, "Streaming cost per sample", K = 2)
and the Rust ARX/BJ columns are left out. Times are medians.
"""
import json, os, re, statistics, subprocess, sys, time
import pathlib

import numpy as np
import scipy
import scipy.signal

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import bench_ident_spectral as ref  # noqa: E402  (data, numpy/scipy peers)

import rotorstate  # noqa: E402
from rotorstate import identify, spectral  # noqa: E402


def median(reps, f):
    return ref.median(reps, f)


def rust_profile():
    args = sys.argv[1:]
    return args[args.index("--rust") + 1] if "--rust" in args else None


def rust_examples():
    """The Rust figures of the examples built in `--rust PROFILE`, or None."""
    profile = rust_profile()
    if profile is None:
        return None
    root = HERE.parent
    subprocess.run(["nice", "-n", "19", "cargo", "build", "-q", "--profile", profile, "-p",
                    "rotorstate", "--example", "bench_inverse_run", "--example",
                    "bench_ident_spectral"], check=True, cwd=root)
    out = {}
    for name in ("bench_inverse_run", "bench_ident_spectral"):
        exe = root / "target" / profile / "examples" / name
        r = subprocess.run([str(exe)], capture_output=True, text=True, check=True)
        out.update(json.loads(r.stdout.strip().splitlines()[-1]))
    return out


def main():
    print(f"rotorstate {rotorstate.__version__}, numpy {np.__version__}, scipy {scipy.__version__}, "
          f"python {sys.version.split()[0]}")
    rows = []
    # ARX(4,2,1), 10⁶ samples.
    y, u = ref.bj_data(1_000_000)
    t_np = median(7, lambda: ref.arx_lstsq(y, u))
    t_py = median(7, lambda: identify.arx(y, u, orders=(4, 2, 1)))
    d_arx = np.max(np.abs(identify.arx(y, u, orders=(4, 2, 1)).parameters - ref.arx_lstsq(y, u)))
    rows.append(("ARX(4,2,1) 1e6: numpy build Φ + lstsq / identify.arx", t_np, t_py))
    # BJ(2,2,4,4,1), 10⁴ samples; scipy in a child with one BLAS thread.
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    child = subprocess.run([sys.executable, str(HERE / "bench_ident_spectral.py"), "--bj-child"],
                           env=env, capture_output=True, text=True, check=True)
    c = json.loads(child.stdout.strip().splitlines()[-1])
    yb, ub = ref.bj_data(10_000)
    identify.bj(yb, ub, orders=(2, 2, 4, 4, 1))  # warm-up
    t_bj = median(7, lambda: identify.bj(yb, ub, orders=(2, 2, 4, 4, 1)))
    m = identify.bj(yb, ub, orders=(2, 2, 4, 4, 1))
    loss_scipy = float(np.mean(ref.bj_residual(np.array(c["x"]), yb, ub) ** 2))
    rows.append(("BJ(2,2,4,4,1) 1e4: scipy least_squares (lm) / identify.bj", c["t"], t_bj))
    # The inverse filter: per-call overhead of .step, and .run on 10⁶ samples.
    config = rotorstate.Config.preset("bittanti-lovera")
    omega = 27.0  # rotor.speed of the preset, rad/s
    make = lambda: rotorstate.InverseFilter.design(
        config, modes=2, sensors=[0.3, 0.8], alpha=5.0 / omega, harmonics=4, rate=20_000.0)
    f = make()
    n_step = 200_000
    rng = np.random.default_rng(0)
    scans = rng.standard_normal((1024, 2))
    rows_ = [scans[i] for i in range(1024)]

    def steps():
        step = f.step
        for t in range(n_step):
            step(rows_[t & 1023], t * 0.01)

    def empty():
        g = lambda a, p: None
        for t in range(n_step):
            g(rows_[t & 1023], t * 0.01)

    t_step = median(5, steps) / n_step
    t_loop = median(5, empty) / n_step
    r = rust_examples()
    if r is None:
        rust_ns, source = float(os.environ.get("ROTORSTATE_STEP_NS", "51")), "BENCHMARKS.md"
    else:
        rust_ns, source = r["step_ns"], f"bench_inverse_run, profile {rust_profile()}, this run"
    n_run = 1_000_000
    acc = rng.standard_normal((n_run, 2))
    psi = np.arange(n_run) * 0.01

    def run():
        f.reset()
        f.run(acc, psi)

    t_run = median(7, run)
    rust_run = rust_ns * 1e-9 * n_run
    x = rng.standard_normal(1_000_000)
    t_sw = median(7, lambda: scipy.signal.welch(x, fs=1000.0, nperseg=1024))
    t_rw = median(7, lambda: spectral.welch(x, fs=1000.0, nperseg=1024))
    np.testing.assert_allclose(spectral.welch(x, fs=1000.0, nperseg=1024)[1],
                               scipy.signal.welch(x, fs=1000.0, nperseg=1024)[1], rtol=1e-10)
    rows.append(("welch 1e6 samples, Hann 1024, 50 % (scipy.signal.welch)", t_sw, t_rw))
    print(f"{'task':62s} {'peer s':>10s} {'python s':>10s} {'ratio':>7s}")
    for name, tp, tr in rows:
        print(f"{name:62s} {tp:10.4g} {tr:10.4g} {tp / tr:7.1f}")
    if r is not None:
        print(f"Rust library ({rust_profile()}): ARX streaming QR accumulator {r['arx_4_2_1e6_s']:.4g} s, "
              f"ARX fit_one_step (the binding's work: checks, least squares, covariance, one-step fit) "
              f"{r['arx_fit_1e6_s']:.4g} s (python/rust {t_py / r['arx_fit_1e6_s']:.2f}); "
              f"BJ Fit::fit {r['bj_fit_1e4_s']:.4g} s (python/rust {t_bj / r['bj_fit_1e4_s']:.2f})")
    print(f"ARX max |θ_numpy − θ_rotorstate| = {d_arx:.3e}; BJ loss scipy {loss_scipy:.15f}, "
          f"rotorstate {m.loss:.15f}")
    print(f"InverseFilter.step (K = 2): {t_step * 1e6:.3f} µs per call from Python "
          f"(a Python loop calling an empty function with the same arguments: {t_loop * 1e6:.3f} µs; "
          f"the Rust step: {rust_ns:.0f} ns, {source}); overhead over Rust "
          f"{(t_step - rust_ns * 1e-9) * 1e6:.3f} µs")
    print(f"InverseFilter.run 1e6 samples (K = 2): {t_run:.4g} s, Rust library {rust_run:.4g} s "
          f"(10⁶ × {rust_ns:.0f} ns), ratio python/rust {t_run / rust_run:.2f}")


if __name__ == "__main__":
    main()

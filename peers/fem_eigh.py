#!/usr/bin/env python3
"""Side-by-side timing of the blade FEM eigen-solve: rotorstate's banded Sturm/inverse-iteration
solver against scipy.linalg.eigh on the same matrices (BENCHMARKS.md).

    python3 -m venv .venv-peers && .venv-peers/bin/pip install numpy scipy
    .venv-peers/bin/python peers/fem_eigh.py

It runs the Rust example `export_fem_matrices` (release build), which writes K(Omega) and M of
the bittanti-lovera blade (uniform, hinged, 27 rad/s) for 50, 100 and 200 elements and times
its own solve of the 6 lowest modes; then it loads the matrices, times
scipy.linalg.eigh(K, M, subset_by_index=[0, 5]) and the full eigh, checks the eigenvalues
agree, and prints medians and ratios.
"""
import os

# One BLAS thread: the Rust solver is single-threaded and the machine is shared.
for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import re  # noqa: E402
import subprocess  # noqa: E402
import sys
import time
from pathlib import Path

import numpy as np  # noqa: E402
import scipy  # noqa: E402
import scipy.linalg  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
OUT = Path("/tmp/rotorstate-fem")
SIZES = [50, 100, 200]


def median_time(f, repeats):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def main():
    cmd = ["cargo", "run", "--release", "-q", "-p", "rotorstate", "--example",
           "export_fem_matrices", "--", str(OUT)] + [str(n) for n in SIZES]
    print("$", " ".join(cmd), file=sys.stderr)
    run = subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True)
    rust = {}
    for line in run.stdout.splitlines():
        m = re.match(r"n=(\d+) dofs=(\d+) rust_median_s=(\S+)", line)
        if m:
            rust[int(m.group(1))] = (int(m.group(2)), float(m.group(3)))
    print(f"numpy {np.__version__}, scipy {scipy.__version__}")
    print(f"{'elements':>8} {'dofs':>5} {'rust 6 modes':>14} {'scipy subset':>14} "
          f"{'scipy full':>12} {'subset/rust':>12} {'full/rust':>10} {'max rel diff':>13}")
    for n in SIZES:
        k = np.loadtxt(OUT / f"K_{n}.txt")
        m = np.loadtxt(OUT / f"M_{n}.txt")
        lam_rust = np.loadtxt(OUT / f"eig_{n}.txt")
        lam = scipy.linalg.eigh(k, m, subset_by_index=[0, 5], eigvals_only=True)
        rel = np.abs(lam - lam_rust) / np.abs(lam)
        diff = np.max(rel)
        worst = int(np.argmax(rel)) + 1
        t_subset = median_time(lambda: scipy.linalg.eigh(k, m, subset_by_index=[0, 5]), 51)
        t_full = median_time(lambda: scipy.linalg.eigh(k, m), 21)
        dofs, t_rust = rust[n]
        print(f"{n:>8} {dofs:>5} {t_rust * 1e3:>11.4f} ms {t_subset * 1e3:>11.4f} ms "
              f"{t_full * 1e3:>9.3f} ms {t_subset / t_rust:>12.1f} {t_full / t_rust:>10.1f} "
              f"{diff:>13.2e} (mode {worst})")


if __name__ == "__main__":
    main()

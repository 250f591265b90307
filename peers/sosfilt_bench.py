#!/usr/bin/env python3
"""scipy.signal.sosfilt on the same sections and data as the Rust benchmark
`cargo bench -p rotorstate --bench estimate -- sos_batch` (crates/rotorstate/benches/estimate.rs),
8 channels x 1,000,000 samples; prints both medians and the ratio.

Setup (git-ignored venv):
    python3 -m venv .venv-peers && .venv-peers/bin/pip install numpy scipy
Run (after the Rust benchmark, whose criterion estimate it reads):
    .venv-peers/bin/python peers/sosfilt_bench.py
"""
import json
import pathlib
import statistics
import time

import numpy as np
import scipy
from scipy import signal

N, CH = 1_000_000, 8
# Section s (0..4): poles at radius 0.99 - 0.01 s, angle 0.05 (s + 1); numerator [1, 0.5, 0.25].
sos = []
for s in range(4):
    rho, th = 0.99 - 0.01 * s, 0.05 * (s + 1)
    sos.append([1.0, 0.5, 0.25, 1.0, -2.0 * rho * np.cos(th), rho * rho])
sos = np.array(sos)
k = np.arange(N, dtype=float)
x = np.array([np.sin(0.001 * (c + 1) * k) + 0.5 * np.cos(0.0037 * k + c) for c in range(CH)])

times = []
for _ in range(7):
    t0 = time.perf_counter()
    y = signal.sosfilt(sos, x, axis=-1)
    times.append(time.perf_counter() - t0)
med = statistics.median(times)
print(f"scipy {scipy.__version__} numpy {np.__version__}")
print(f"scipy.signal.sosfilt: median {med * 1e3:.2f} ms, {CH * N / med:.3e} channel-samples/s")
print(f"checksum channel 0: {y[0].sum():.12e} (the Rust bench prints its own)")

est = pathlib.Path(__file__).resolve().parent.parent / "target/criterion/sos_batch_8x1e6/rotorstate/new/estimates.json"
if est.exists():
    rust = json.loads(est.read_text())["median"]["point_estimate"] * 1e-9
    print(f"rotorstate Sos::filter_channels: median {rust * 1e3:.2f} ms, {CH * N / rust:.3e} channel-samples/s")
    print(f"ratio scipy/rotorstate = {med / rust:.2f}x")
else:
    print(f"no Rust estimate at {est}: run the cargo bench first")

#!/usr/bin/env python3
"""The rotorstate simulator's equations integrated by scipy.integrate.solve_ivp, side by side with
rotorstate on the same configuration (crates/rotorstate/benches/bittanti-modal.toml: 5 blades x 4
modes, hover, 1 kHz output).

Same model (docs/model.md §5, crates/rotorstate/src/sim/model.rs): per blade and mode
R M_j (q''_j + 2 zeta_j w_j q'_j + w_j^2 q_j) = Q_j, Q_j = int_{r0}^R eta_j L dr,
L = 1/2 rho c a (U_T^2 theta - U_P U_T), U_T = Omega (r + mu R sin psi_k),
U_P = lambda Omega R + R sum eta_i q'_i + mu Omega R^2 cos psi_k sum eta_i' q_i,
with the spanwise integrals precomputed by Gauss-Legendre quadrature as in the Rust code. The
inflow ratio is taken from the Rust run (its summary) so both integrate the same equations.

Three timings, each repeated (--repeat) and reported as median [min, max]:
- rotorstate's core loop: the criterion bench binary of crates/rotorstate/benches/sim.rs in its
  fixed-work mode (ROTORSTATE_SIM_SECONDS), rows assembled, in wall and in thread CPU time;
- `rotorstate simulate --config ... --out run.parquet` end to end (process start, steady state,
  Parquet writing and its fsync), wall time seen from here;
- scipy solve_ivp RK45 (rtol 1e-8, atol 1e-10) with t_eval at 1 kHz, wall and process CPU time,
  numpy's BLAS held to one thread (one core, as the Rust runs).
and the ratios of the simulated seconds per second.

Usage: .venv-peers/bin/python peers/simulate_scipy.py [--rust-seconds 60] [--scipy-seconds 2]
       [--repeat 5]
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
import tomllib

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np
from scipy.integrate import solve_ivp

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFIG = os.path.join(ROOT, "crates", "rotorstate", "benches", "bittanti-modal.toml")


def model(cfg, inflow):
    rot, blade = cfg["rotor"], cfg["blade"]
    b, R, e, r0 = rot["blades"], rot["radius"], rot["hinge_offset"], rot["root_cutout"]
    c, a, tw, omega = rot["chord"], rot["lift_slope"], rot["twist"], rot["speed"]
    rho, m = cfg["air"]["density"], blade["mass_per_length"]
    zeta = blade["damping_ratio"]
    shapes = []
    for s in blade["shape"]:
        if s.get("rigid"):
            shapes.append(([1], [(R - e) / R], None))
        else:
            p0 = s.get("first_power", 2)
            co = s["coefficients"]
            shapes.append((list(range(p0, p0 + len(co))), co, s["rotating_frequency"]))
    L = R - e

    def eta(j, r):
        p, co, _ = shapes[j]
        xi = (r - e) / L
        return sum(ci * xi**pi for pi, ci in zip(p, co))

    def slope(j, r):
        p, co, _ = shapes[j]
        xi = (r - e) / L
        return sum(ci * pi * xi ** (pi - 1) for pi, ci in zip(p, co) if pi >= 1) / L

    n = len(shapes)
    x, w = np.polynomial.legendre.leggauss(8)
    edges = np.linspace(r0, R, 65)
    rr = np.concatenate([0.5 * (e1 - e0) * x + 0.5 * (e1 + e0) for e0, e1 in zip(edges[:-1], edges[1:])])
    ww = np.concatenate([0.5 * (e1 - e0) * w for e0, e1 in zip(edges[:-1], edges[1:])])
    er = np.array([eta(j, rr) for j in range(n)])  # n x points
    sr = np.array([slope(j, rr) for j in range(n)])
    A = np.array([[np.sum(ww * er[i] * rr**p) for p in range(4)] for i in range(n)])
    B0 = (er * ww) @ er.T
    B1 = (er * ww * rr) @ er.T
    C0 = (er * ww) @ sr.T
    C1 = (er * ww * rr) @ sr.T
    # Mass over [e, R], generalised masses, Southwell of the rigid flap by the Rayleigh quotient.
    xe = np.concatenate([0.5 * (e1 - e0) * x + 0.5 * (e1 + e0) for e0, e1 in zip(np.linspace(e, R, 49)[:-1], np.linspace(e, R, 49)[1:])])
    we = np.concatenate([0.5 * (e1 - e0) * w for e0, e1 in zip(np.linspace(e, R, 49)[:-1], np.linspace(e, R, 49)[1:])])
    M = np.array([np.sum(we * m * eta(j, xe) ** 2) for j in range(n)])
    freqs = []
    for j, (_, _, f) in enumerate(shapes):
        if f is None:
            tension = m * (R**2 - xe**2) / 2.0
            k = np.sum(we * tension * slope(j, xe) ** 2) / M[j]
            freqs.append(math.sqrt(k) * omega)
        else:
            freqs.append(f)
    freqs = np.array(freqs)
    zetas = np.array([0.0 if (j == 0 and blade["root"] == "hinged") else zeta for j in range(n)])
    theta0 = cfg["flight"]["collective"]
    mu = cfg["flight"].get("advance_ratio", 0.0)
    k_a = 0.5 * rho * c * a * omega**2
    tau = tw / R
    offsets = 2 * np.pi * np.arange(b) / b

    def rhs(t, y):
        y = y.reshape(b, 2, n)
        q, qd = y[:, 0, :], y[:, 1, :]
        psi = omega * t + offsets
        s, co = np.sin(psi), np.cos(psi)
        th = np.full(b, theta0)
        mrs = mu * R * s
        c0 = th * mrs * mrs - inflow * R * mrs
        c1 = 2 * mrs * th + tau * mrs * mrs - inflow * R
        c2 = th + 2 * tau * mrs
        c3 = np.full(b, tau)
        cvec = np.stack([c0, c1, c2, c3], axis=1)  # b x 4
        d = (R / omega) * qd
        f = (mu * R * R * co)[:, None] * q
        forces = cvec @ A.T - d @ B1.T - mrs[:, None] * (d @ B0.T) - f @ C1.T - mrs[:, None] * (f @ C0.T)
        qdd = k_a * forces / (R * M) - 2 * zetas * freqs * qd - freqs**2 * q
        return np.stack([qd, qdd], axis=1).ravel()

    return rhs, b, n


def spread(values):
    """median [min, max] of simulated seconds per second."""
    return f"{statistics.median(values):.0f}x [{min(values):.0f}x, {max(values):.0f}x]"


def bench_binary():
    """The criterion bench binary of crates/rotorstate/benches/sim.rs (built if needed)."""
    out = subprocess.run(
        ["cargo", "bench", "-p", "rotorstate", "--bench", "sim", "--no-run", "--message-format=json"],
        cwd=ROOT, check=True, capture_output=True, text=True,
    ).stdout
    for line in out.splitlines():
        msg = json.loads(line)
        if msg.get("reason") == "compiler-artifact" and msg.get("executable") and msg["target"]["name"] == "sim":
            return msg["executable"]
    raise RuntimeError("no sim bench executable in cargo's output")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rust-seconds", type=float, default=60.0)
    ap.add_argument("--scipy-seconds", type=float, default=2.0)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--binary", default=os.path.join(ROOT, "target", "release", "rotorstate"))
    ap.add_argument("--bench-binary", default=None)
    args = ap.parse_args()
    with open(CONFIG, "rb") as fh:
        cfg = tomllib.load(fh)
    if not os.path.exists(args.binary):
        subprocess.run(["cargo", "build", "--release", "-p", "rotorstate-cli"], cwd=ROOT, check=True)
    bench = args.bench_binary or bench_binary()

    # rotorstate, core loop (rows assembled, not written).
    core_wall, core_cpu = [], []
    env = dict(os.environ, ROTORSTATE_SIM_SECONDS=str(args.rust_seconds), ROTORSTATE_SIM_ROWS="1")
    for _ in range(args.repeat):
        line = subprocess.run([bench], env=env, check=True, capture_output=True, text=True).stdout
        wall = float(line.split(" s wall")[0].split()[-1])
        cpu = float(line.split(" s CPU")[0].split()[-1])
        core_wall.append(args.rust_seconds / wall)
        core_cpu.append(args.rust_seconds / cpu)

    # rotorstate simulate, end to end with Parquet.
    e2e = []
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "run.parquet")
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            subprocess.run(
                [args.binary, "simulate", "--config", CONFIG, "--duration", f"{args.rust_seconds}s", "--rate", "1000", "--out", out],
                check=True, capture_output=True, text=True,
            )
            e2e.append(args.rust_seconds / (time.perf_counter() - t0))
        with open(out + ".json") as fh:
            summary = json.load(fh)["rotorstate.summary"]
        if isinstance(summary, str):
            summary = json.loads(summary)
        mbytes = os.path.getsize(out) / 1e6

    # scipy.
    inflow = summary["inflow_ratio"]
    rhs, b, n = model(cfg, inflow)
    y0 = np.zeros(2 * b * n)
    t_eval = np.arange(0.0, args.scipy_seconds + 1e-12, 1e-3)
    sp_wall, sp_cpu = [], []
    for _ in range(args.repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        sol = solve_ivp(rhs, (0.0, args.scipy_seconds), y0, method="RK45", t_eval=t_eval, rtol=1e-8, atol=1e-10)
        sp_wall.append(args.scipy_seconds / (time.perf_counter() - t0))
        sp_cpu.append(args.scipy_seconds / (time.process_time() - c0))
        assert sol.success, sol.message

    med = statistics.median
    print(f"numpy {np.__version__}, python {sys.version.split()[0]}; {args.repeat} runs each, median [min, max]")
    print(f"rotorstate core loop, {args.rust_seconds:.0f} s simulated, rows assembled: {spread(core_wall)} real time (wall), {spread(core_cpu)} (thread CPU)")
    print(f"rotorstate simulate end to end, {args.rust_seconds:.0f} s to Parquet ({mbytes:.0f} MB, fsync'd): {spread(e2e)} real time (wall)")
    print(f"scipy solve_ivp RK45 rtol 1e-8, {args.scipy_seconds:.1f} s simulated ({sol.nfev} RHS evaluations): {med(sp_wall):.2f}x [{min(sp_wall):.2f}x, {max(sp_wall):.2f}x] real time (wall), {med(sp_cpu):.2f}x (process CPU)")
    print(f"ratio, core loop: rotorstate is {med(core_wall) / med(sp_wall):.0f}x faster (wall), {med(core_cpu) / med(sp_cpu):.0f}x (CPU)")
    print(f"ratio, end to end with the Parquet file (scipy writes none): {med(e2e) / med(sp_wall):.0f}x")
    print(f"final coning from rest (scipy): {sol.y[0, -1]:.6f} rad; Rust steady coning: see summary peak_q[0] = {summary['peak_q'][0]:.6f}")


if __name__ == "__main__":
    main()

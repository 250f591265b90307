#!/usr/bin/env python3
"""The rotorstate simulator's equations integrated by scipy.integrate.solve_ivp, side by side with
`rotorstate simulate`, on the same configuration (crates/rotorstate/benches/bittanti-modal.toml:
5 blades x 4 modes, hover, 1 kHz output).

Same model (MODEL.md §5, crates/rotorstate/src/sim/model.rs): per blade and mode
R M_j (q''_j + 2 zeta_j w_j q'_j + w_j^2 q_j) = Q_j, Q_j = int_{r0}^R eta_j L dr,
L = 1/2 rho c a (U_T^2 theta - U_P U_T), U_T = Omega (r + mu R sin psi_k),
U_P = lambda Omega R + R sum eta_i q'_i + mu Omega R^2 cos psi_k sum eta_i' q_i,
with the spanwise integrals precomputed by Gauss-Legendre quadrature as in the Rust code. The
inflow ratio is taken from the Rust run (its summary) so both integrate the same equations.

Usage: .venv-peers/bin/python peers/simulate_scipy.py [--rust-seconds 60] [--scipy-seconds 2]
Prints both wall times, simulated seconds per wall second, and the ratio.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import tomllib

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


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rust-seconds", type=float, default=60.0)
    ap.add_argument("--scipy-seconds", type=float, default=2.0)
    ap.add_argument("--binary", default=os.path.join(ROOT, "target", "release", "rotorstate"))
    args = ap.parse_args()
    with open(CONFIG, "rb") as fh:
        cfg = tomllib.load(fh)
    if not os.path.exists(args.binary):
        subprocess.run(["cargo", "build", "--release", "-p", "rotorstate-cli"], cwd=ROOT, check=True)
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "run.parquet")
        t0 = time.perf_counter()
        res = subprocess.run(
            [args.binary, "simulate", "--config", CONFIG, "--duration", f"{args.rust_seconds}s", "--rate", "1000", "--out", out],
            check=True, capture_output=True, text=True,
        )
        rust_wall = time.perf_counter() - t0
        with open(out + ".json") as fh:
            summary = json.load(fh)["rotorstate.summary"]
        if isinstance(summary, str):
            summary = json.loads(summary)
    inflow = summary["inflow_ratio"]
    rhs, b, n = model(cfg, inflow)
    y0 = np.zeros(2 * b * n)
    t_eval = np.arange(0.0, args.scipy_seconds + 1e-12, 1e-3)
    t0 = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, args.scipy_seconds), y0, method="RK45", t_eval=t_eval, rtol=1e-8, atol=1e-10)
    scipy_wall = time.perf_counter() - t0
    assert sol.success, sol.message
    rust_rate = args.rust_seconds / rust_wall
    scipy_rate = args.scipy_seconds / scipy_wall
    print(f"numpy {np.__version__}, python {sys.version.split()[0]}")
    print(f"rotorstate simulate (incl. process start, Parquet writing): {args.rust_seconds:.0f} s simulated in {rust_wall:.3f} s wall = {rust_rate:.0f}x real time")
    print(f"scipy solve_ivp RK45 rtol 1e-8: {args.scipy_seconds:.1f} s simulated in {scipy_wall:.3f} s wall = {scipy_rate:.2f}x real time ({sol.nfev} RHS evaluations)")
    print(f"ratio: rotorstate is {rust_rate / scipy_rate:.0f}x faster")
    print(f"final coning from rest (scipy): {sol.y[0, -1]:.6f} rad; Rust steady coning: see summary peak_q[0] = {summary['peak_q'][0]:.6f}")


if __name__ == "__main__":
    main()

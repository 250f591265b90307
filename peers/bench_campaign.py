"""Benchmark of rotorstate.campaign.monte_carlo (run by hand; BENCHMARKS.md, "Python bindings:
campaigns on Dask"): the study's robustness Monte Carlo of 32 runs (40 s records, as
`rotorstate study --monte-carlo 32`) on a Dask LocalCluster of 2 worker processes against one
of 1 worker, and against the in-process Rust run (rayon, MonteCarlo.run).

    .venv-test/bin/python peers/bench_campaign.py [--runs 32] [--record-s 40] [--repeat 5]

Both clusters are started first (timed apart); then the in-process run, the 1-worker and the
2-worker call are interleaved --repeat times, so that a burst of other work on the shared
machine falls on all three alike, and each figure is the best of its calls; every result is
checked equal to the in-process one.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import time

import distributed

import rotorstate
from rotorstate import campaign


def best(f, repeat):
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t)
    return min(times), out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=32)
    ap.add_argument("--record-s", type=float, default=40.0)
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    config = rotorstate.Config.preset("bittanti-lovera")
    spec = rotorstate.MonteCarlo(config, record_s=a.record_s, seed=1)
    print(f"rotorstate {rotorstate.__version__}, {os.cpu_count()} cores, load {os.getloadavg()}")
    print(f"Monte Carlo: {a.runs} runs of {a.record_s} s records, best of {a.repeat}")

    t_one, _ = best(lambda: spec.run_one(0), a.repeat)
    print(f"one run in this process:               {t_one:8.3f} s")

    # Both clusters up at once, and the three ways interleaved call by call, so that a burst of
    # other work on the machine falls on all of them alike; the best call of each is kept.
    with contextlib.ExitStack() as stack:
        clients = {}
        for workers in (1, 2):
            t = time.perf_counter()
            cluster = stack.enter_context(
                distributed.LocalCluster(
                    n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0"
                )
            )
            client = stack.enter_context(distributed.Client(cluster))
            client.wait_for_workers(workers)
            clients[workers] = client
            print(f"LocalCluster of {workers} worker(s) started in {time.perf_counter() - t:.2f} s")
        reference = spec.run(a.runs)
        walls = {"rust": [], 1: [], 2: []}
        cpus = {1: [], 2: []}
        for _ in range(a.repeat):
            t = time.perf_counter()
            assert spec.run(a.runs) == reference
            walls["rust"].append(time.perf_counter() - t)
            for workers, client in clients.items():
                cpu0 = sum(client.run(time.process_time).values())
                t = time.perf_counter()
                got = campaign.monte_carlo(
                    config, a.runs, seed=1, client=client, record_s=a.record_s, progress=False
                )
                walls[workers].append(time.perf_counter() - t)
                cpus[workers].append(sum(client.run(time.process_time).values()) - cpu0)
                assert got == reference, "the Dask result differs from the in-process one"
    t_rust = min(walls["rust"])
    print(f"in-process Rust (rayon, MonteCarlo.run): {t_rust:8.3f} s   (all: "
          + ", ".join(f"{w:.2f}" for w in walls["rust"]) + ")")
    figures = {}
    for workers in (1, 2):
        figures[workers] = min(walls[workers])
        cpu = min(cpus[workers])
        tasks = len(campaign.chunks_for(a.runs, workers))
        print(
            f"Dask, {workers} worker(s), {tasks} tasks:         {figures[workers]:8.3f} s"
            f"   (all: {', '.join(f'{w:.2f}' for w in walls[workers])}; workers' CPU"
            f" {cpu:.2f} s a call, {cpu / (figures[workers] * workers):.0%} of {workers} core(s))"
        )
    t = time.perf_counter()
    got = campaign.monte_carlo(config, a.runs, seed=1, record_s=a.record_s, progress=False)
    t_default = time.perf_counter() - t
    assert got == reference
    print(f"client=None (start a LocalCluster, run, close): {t_default:8.3f} s")
    print(f"speed-up, 2 workers over 1:            {figures[1] / figures[2]:8.2f}x")
    print(f"2 workers over the in-process Rust run: {t_rust / figures[2]:8.2f}x")
    print(f"serial estimate, {a.runs} x one run:        {a.runs * t_one:8.3f} s")
    print(f"load after: {os.getloadavg()}")


if __name__ == "__main__":
    main()

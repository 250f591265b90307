"""Campaigns on Dask: the robustness Monte Carlo, placement searches and a set of recordings
spread over the processes of this machine or the workers of a cluster.

Every function takes ``client``:

- ``None`` (the default): a :class:`distributed.LocalCluster` is started on this machine — worker
  processes, one thread each, as many workers as the cores this process may use
  (``os.sched_getaffinity``) — used for the call and closed after it;
- a :class:`distributed.Client` you made: it is used as it is and left open, so one cluster
  serves many calls. For a cluster, start a scheduler (``dask scheduler``, port 8786) and workers
  (``dask worker tcp://scheduler:8786 --nthreads 1`` on each machine; one thread per worker
  process, since each task is one core's work in Rust), then
  ``client = distributed.Client("tcp://scheduler:8786")``;
- a scheduler address (``"tcp://scheduler:8786"``): a client is connected for the call and
  closed after it (the cluster itself is left running).

The workers must have the same ``rotorstate`` installed as the client (``pip install`` of the same
checkout or wheel, so that they compute the same numbers) and ``distributed``; what a task needs
travels with it (a :class:`~rotorstate.Config` is pickled as its TOML text and overrides), except
files: :func:`map_records` reads its paths on the workers, so they must see them at the same
paths (a shared file system). A worker's configuration file names (pitch series) are read
relative to the configuration file's directory, as on the client.

Progress is shown with :func:`distributed.progress` (a text bar on a terminal, a widget in a
notebook; ``progress=False`` turns it off); a client's dashboard shows the tasks too.
"""

from __future__ import annotations

import contextlib
import math
import os
from typing import Any, Callable, Iterable, Iterator, Optional, Sequence, Union

import rotorstate
from ._rotorstate import Config, MonteCarlo, RotorstateError

__all__ = ["monte_carlo", "placement_search", "map_records", "chunks_for"]

ClientArg = Union[None, str, Any]

# Tasks per worker thread a Monte Carlo is cut into (see chunks_for).
_TASKS_PER_THREAD = 4


def _distributed():
    try:
        import distributed
    except ImportError as e:  # pragma: no cover - the test venv has it
        raise ImportError(
            "rotorstate.campaign needs Dask's distributed scheduler: pip install 'dask[distributed]'"
        ) from e
    return distributed


@contextlib.contextmanager
def _client(client: ClientArg) -> Iterator[Any]:
    """The client to use: ``client`` itself, one connected to an address, or one of a new
    LocalCluster of this machine's cores (closed, with its cluster, on exit)."""
    distributed = _distributed()
    if client is None:
        # The cores this process may run on (an affinity mask or a container's cpuset), else all.
        try:
            workers = len(os.sched_getaffinity(0))
        except AttributeError:  # pragma: no cover - not on Linux
            workers = os.cpu_count() or 1
        with distributed.LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",
        ) as cluster, distributed.Client(cluster) as c:
            yield c
    elif isinstance(client, str):
        with distributed.Client(client) as c:
            yield c
    else:
        yield client


def _config(config: Union[Config, str]) -> Config:
    """A Config, or a preset's name as ``Config.preset`` takes it."""
    return Config.preset(config) if isinstance(config, str) else config


def _show(futures: list, progress: bool) -> None:
    if progress and futures:
        _distributed().progress(futures)


def chunks_for(runs: int, threads: int, chunk: Optional[int] = None) -> list[range]:
    """The run indices ``0..runs`` cut into tasks: ``chunk`` runs each when given, else
    ``ceil(runs / (4 × threads))``, so every worker thread gets about four tasks.

    Why that size: a Monte Carlo run is seconds of one core's work (40 s records: about 1 s on
    this machine's cores; BENCHMARKS.md), and a Dask task costs about a millisecond of scheduling
    and transfer, so even one run per task keeps the overhead far below 1 %; what chunking buys is
    fewer tasks for large campaigns (10000 runs on 2 workers are 8 tasks of 1250 runs, not 10000
    tasks), while four tasks per thread keep the end of the campaign balanced (no worker idles
    for more than about a quarter of its share) and the progress bar moving.
    """
    if chunk is None:
        chunk = max(1, math.ceil(runs / (_TASKS_PER_THREAD * max(1, threads))))
    elif isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise rotorstate.ConfigError(f"chunk = {chunk!r} must be an integer of at least 1 run")
    return [range(i, min(i + chunk, runs)) for i in range(0, runs, chunk)]


def _run_chunk(spec: MonteCarlo, indices: range) -> list[dict]:
    return [spec.run_one(i) for i in indices]


def monte_carlo(
    config: Union[Config, str],
    runs: int,
    seed: int = 1,
    client: ClientArg = None,
    record_s: float = 40.0,
    chunk: Optional[int] = None,
    progress: bool = True,
) -> dict:
    """The robustness Monte Carlo of the bittanti-lovera study (``rotorstate study
    --monte-carlo runs --seed seed``) with its runs spread over Dask workers: identical to
    ``rotorstate.MonteCarlo(config, record_s, seed).run(runs)`` (run ``i`` uses the seed
    ``seed·1000003 + i`` wherever it runs).

    ``config`` is a bittanti-lovera-like :class:`~rotorstate.Config` (or a preset's name);
    ``runs`` 0 to 10000;
    ``record_s`` the length of each identification record, s (the study's 40 s; 12 s with
    ``--quick``); ``client`` as in the module's description (``None``: a LocalCluster of this
    machine's cores); ``chunk`` runs per task (default: see :func:`chunks_for`).

    Returns the summary dict of :meth:`rotorstate.MonteCarlo.summarise`: ``runs``, ``seed``,
    ``snr_db`` (dB), ``station_error_std`` (x/R), ``approximate_shape_fraction``,
    ``error_covariance`` and ``fpe`` (rad²), ``flap_rms_error`` (rad) as ``{"p5", "p50", "p95"}``,
    and ``rows``: each run's ``index``, ``seed``, ``station_error`` (x/R),
    ``approximate_shapes``, ``error_covariance``, ``fpe``, ``flap_rms_error``.

    Raises :class:`~rotorstate.ConfigError` for a bad ``runs``, ``seed``, ``record_s``, ``chunk``
    or configuration (before any cluster is started), and the first failing run's error (in
    index order, as ``MonteCarlo.run``) as its :class:`~rotorstate.RotorstateError` subclass,
    naming the run.
    """
    spec = MonteCarlo(_config(config), record_s=record_s, seed=seed)
    n = spec.check_runs(runs)
    if chunk is not None:
        chunks_for(0, 1, chunk)  # checked before any cluster starts
    if n == 0:
        return spec.summarise([])
    with _client(client) as c:
        threads = sum(c.nthreads().values()) or 1
        # The spec goes to every worker once (it is rebuilt there from its configuration).
        [remote] = c.scatter([spec], broadcast=True, hash=False)
        tasks = chunks_for(n, threads, chunk)
        futures = c.map(_run_chunk, [remote] * len(tasks), tasks, pure=False)
        _show(futures, progress)
        # In index order, so that a failure is the first failing run's, as in MonteCarlo.run.
        rows = []
        for f in futures:
            try:
                rows.extend(f.result())
            except BaseException:
                c.cancel(futures)
                raise
    return spec.summarise(rows)


def _place(config: Config, problem: dict) -> Any:
    return rotorstate.place(config, **problem)


def placement_search(
    config: Union[Config, str],
    problems: Sequence[dict],
    client: ClientArg = None,
    progress: bool = True,
) -> list:
    """``rotorstate.place(config, **problem)`` for each problem (a dict of its keyword
    arguments: ``{"count": 2, "objective": "spillover", "modes": 2}``), one Dask task each, the
    results in the order of ``problems``. A placement search is an exhaustive search of
    ``grid``-point candidates (seconds to minutes of work), so one problem is one task.

    ``client`` as in the module's description. Raises :class:`ImportError` when this build of
    rotorstate has no ``place``, and a problem's error as its
    :class:`~rotorstate.RotorstateError` subclass with the problem's position and arguments
    before the message.
    """
    if not hasattr(rotorstate, "place"):
        raise ImportError(
            "rotorstate.place is not in this build of rotorstate (the placement bindings); "
            "placement_search maps it over problems"
        )
    config = _config(config)
    problems = [dict(p) for p in problems]
    if not problems:
        return []
    with _client(client) as c:
        futures = c.map(_place, [config] * len(problems), problems, pure=False)
        _show(futures, progress)
        return _gather_in_order(c, futures, [f"problem {i} {p!r}" for i, p in enumerate(problems)])


def _apply(fn: Callable[[Any], Any], path: str) -> Any:
    return fn(rotorstate.read(path))


def map_records(
    paths: Iterable[Union[str, os.PathLike]],
    fn: Callable[[Any], Any],
    client: ClientArg = None,
    progress: bool = True,
) -> list:
    """``fn(rotorstate.read(path))`` for each path, on the workers, one task per recording; the
    results in the order of ``paths``.

    ``paths`` are the project's CSV or Parquet files (as :func:`rotorstate.read` takes them),
    read on the workers, so every worker must see them at the same paths (a shared file system
    on a cluster). ``fn`` takes a :class:`~rotorstate.Table` and returns anything picklable (a
    number, a dict, a numpy array, a Table); it is shipped to the workers with cloudpickle,
    so a lambda or a notebook function will do.

    ``client`` as in the module's description. An error — the file's or ``fn``'s — is re-raised
    for the first failing path in path order, with the path: a
    :class:`~rotorstate.RotorstateError` subclass as the same class with the message
    ``"<path>: <message>"``, any other exception as it is with a note naming the path.
    """
    paths = [os.fspath(p) for p in paths]
    if not paths:
        return []
    with _client(client) as c:
        futures = c.map(_apply, [fn] * len(paths), paths, pure=False)
        _show(futures, progress)
        return _gather_in_order(c, futures, paths)


def _gather_in_order(c: Any, futures: list, names: list[str]) -> list:
    """The futures' results in order; the first failure re-raised naming its item (the rest
    cancelled)."""
    out = []
    for name, f in zip(names, futures):
        try:
            out.append(f.result())
        except RotorstateError as e:
            c.cancel(futures)
            raise type(e)(f"{name}: {e}") from e
        except Exception as e:
            c.cancel(futures)
            e.add_note(f"rotorstate.campaign: in {name}")
            raise
    return out

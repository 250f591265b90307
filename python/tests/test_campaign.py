"""Campaigns on Dask (rotorstate.campaign) against the in-process Rust Monte Carlo, numpy's
percentiles, pyarrow's and pandas' own readers, and the errors of the same calls made in this
process. Records are short (RECORD_S) so the module runs in well under a minute on 2 cores."""

import pickle

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

import rotorstate
from rotorstate import Config, MonteCarlo

distributed = pytest.importorskip("distributed")
from rotorstate import campaign  # noqa: E402

RECORD_S = 6.0
RUNS = 6
SEED = 7


@pytest.fixture(scope="module")
def config():
    return Config.preset("bittanti-lovera")


@pytest.fixture(scope="module")
def client():
    # The cluster: 2 worker processes of one thread each on this machine.
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    ) as cluster, distributed.Client(cluster) as c:
        yield c


@pytest.fixture(scope="module")
def spec(config):
    return MonteCarlo(config, record_s=RECORD_S, seed=SEED)


@pytest.fixture(scope="module")
def in_process(spec):
    # The Rust Monte Carlo in this process (rayon), as `rotorstate study --monte-carlo` runs it.
    return spec.run(RUNS)


def test_the_dask_monte_carlo_equals_the_in_process_rust_one(client, config, in_process):
    got = campaign.monte_carlo(
        config, RUNS, seed=SEED, client=client, record_s=RECORD_S, progress=False
    )
    # Exactly: the same per-run numbers and the same percentiles.
    assert got == in_process
    assert [r["index"] for r in got["rows"]] == list(range(RUNS))
    assert [r["seed"] for r in got["rows"]] == [SEED * 1000003 + i for i in range(RUNS)]
    assert got["runs"] == RUNS and got["seed"] == SEED
    # Both draws vary over the runs (the seeds are not all the same).
    assert len({r["station_error"] for r in got["rows"]}) == RUNS
    # Another cut into tasks (one run each, through the scheduler's address) gives the same.
    again = campaign.monte_carlo(
        config,
        RUNS,
        seed=SEED,
        client=client.scheduler.address,
        record_s=RECORD_S,
        chunk=1,
        progress=False,
    )
    assert again == in_process


def test_the_percentiles_are_numpy_linear_percentiles_of_the_runs(in_process):
    rows = in_process["rows"]
    for key in ("error_covariance", "fpe", "flap_rms_error"):
        v = np.array([r[key] for r in rows])
        assert np.all(np.isfinite(v)) and np.all(v > 0)
        expected = np.percentile(v, [5, 50, 95], method="linear")
        got = [in_process[key][p] for p in ("p5", "p50", "p95")]
        np.testing.assert_allclose(got, expected, rtol=1e-14, atol=0)
    assert in_process["snr_db"] == 20.0
    assert in_process["station_error_std"] == 0.01


def test_run_one_anywhere_is_the_same_row(spec, in_process):
    # A run in this process, one at a time, and one of a spec that went through pickle.
    assert spec.run_one(3) == in_process["rows"][3]
    clone = pickle.loads(pickle.dumps(spec))
    assert (clone.record_s, clone.seed, clone.config.to_toml()) == (
        RECORD_S,
        SEED,
        spec.config.to_toml(),
    )
    assert clone.run_one(4) == in_process["rows"][4]
    # summarise takes the rows in any order.
    assert spec.summarise(list(reversed(in_process["rows"]))) == in_process


def test_a_config_pickles_as_its_source_text_and_overrides(tmp_path):
    c = Config.preset("bittanti-lovera").set("rotor.speed", "4.3 Hz")
    d = pickle.loads(pickle.dumps(c))
    assert (d.source, d.overrides, d.to_toml()) == (c.source, c.overrides, c.to_toml())
    path = tmp_path / "rotor.toml"
    path.write_text(c.to_toml())
    f = Config.from_toml(path)
    g = pickle.loads(pickle.dumps(f))
    assert (g.source, g.to_toml()) == (str(path), f.to_toml())


def test_with_no_client_a_local_cluster_of_this_machine_runs_it(config, spec):
    got = campaign.monte_carlo(config, 2, seed=SEED, record_s=RECORD_S, progress=False)
    assert got["rows"] == [spec.run_one(0), spec.run_one(1)]


def test_chunks_cover_every_run_once():
    for runs, threads in [(32, 2), (32, 1), (5, 2), (1, 8), (10000, 2)]:
        tasks = campaign.chunks_for(runs, threads)
        assert [i for t in tasks for i in t] == list(range(runs))
        assert len(tasks) <= 4 * threads
    assert [len(t) for t in campaign.chunks_for(10, 2, chunk=3)] == [3, 3, 3, 1]


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"runs": -1}, "runs = -1 must be an integer from 0 to 10000"),
        ({"runs": 10001}, "runs = 10001 must be an integer from 0 to 10000"),
        ({"runs": 2, "seed": -3}, "seed = -3 must be an integer from 0 to"),
        ({"runs": 2, "record_s": 0.0}, "record_s = 0"),
        ({"runs": 2, "record_s": float("nan")}, "record_s = NaN"),
        ({"runs": 2, "chunk": 0}, "chunk = 0 must be an integer of at least 1 run"),
    ],
)
def test_bad_input_is_a_config_error_before_any_cluster_starts(config, kwargs, message):
    # client=... an address nobody listens on: the input is refused before it is used.
    with pytest.raises(rotorstate.ConfigError) as e:
        campaign.monte_carlo(config, client="tcp://127.0.0.1:9", progress=False, **kwargs)
    assert str(e.value).startswith(message), str(e.value)
    assert isinstance(e.value, rotorstate.RotorstateError) and isinstance(e.value, ValueError)


def test_an_unknown_preset_is_a_config_error():
    # A preset is named as Config.preset names it, and refused with its message.
    with pytest.raises(rotorstate.ConfigError) as here:
        Config.preset("nope")
    with pytest.raises(rotorstate.ConfigError) as there:
        campaign.monte_carlo("nope", 2, client="tcp://127.0.0.1:9")
    assert str(there.value) == str(here.value) and "nope" in str(here.value)


def test_a_run_that_fails_on_a_worker_raises_what_it_raises_here(client, config):
    # A record too short to identify a model: the error of the same run in this process.
    short = MonteCarlo(config, record_s=0.01, seed=1)
    with pytest.raises(rotorstate.RotorstateError) as here:
        short.run_one(0)
    with pytest.raises(type(here.value)) as there:
        campaign.monte_carlo(config, 2, seed=1, client=client, record_s=0.01, progress=False)
    assert str(there.value) == str(here.value)
    assert str(here.value).startswith("Monte Carlo run 0 of preset bittanti-lovera: ")


@pytest.fixture(scope="module")
def recordings(tmp_path_factory, config):
    d = tmp_path_factory.mktemp("records")
    paths = []
    for i, ext in enumerate(["parquet", "csv", "parquet"]):
        t = rotorstate.simulate(config, 0.3, 1000.0, snr=30.0, seed=i + 1)
        p = d / f"run{i}.{ext}"
        rotorstate.write(t, p)
        paths.append(p)
    return paths


def _rms_of_first_accelerometer(table):
    return float(np.sqrt(np.mean(table["b1_acc1_mps2"] ** 2)))


def test_map_records_applies_fn_on_the_workers_in_path_order(client, recordings):
    got = campaign.map_records(recordings, _rms_of_first_accelerometer, client=client, progress=False)
    # The files read by pyarrow and pandas on this side.
    expected = []
    for p in recordings:
        col = (
            pq.read_table(p).column("b1_acc1_mps2").to_numpy()
            if p.suffix == ".parquet"
            else pd.read_csv(p)["b1_acc1_mps2"].to_numpy()
        )
        expected.append(float(np.sqrt(np.mean(col**2))))
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    assert len(set(got)) == 3
    # A lambda travels too, and a Table comes back (pickled as its columns, units, metadata).
    rows = campaign.map_records(recordings, lambda t: t.num_rows, client=client, progress=False)
    assert rows == [301, 301, 301]
    tables = campaign.map_records(recordings, lambda t: t, client=client, progress=False)
    for p, t in zip(recordings, tables):
        here = rotorstate.read(p)
        assert (t.columns, t.units, t.metadata) == (here.columns, here.units, here.metadata)
        np.testing.assert_array_equal(t.to_numpy(), here.to_numpy())


def test_a_table_pickles_as_its_columns_units_and_metadata(recordings):
    t = rotorstate.read(recordings[0])
    u = pickle.loads(pickle.dumps(t))
    assert (u.columns, u.units, u.metadata, u.config) == (t.columns, t.units, t.metadata, t.config)
    np.testing.assert_array_equal(u.to_numpy(), t.to_numpy())
    # What pyarrow sees is the same too.
    import pyarrow as pa

    assert pa.table(u).equals(pa.table(t), check_metadata=True)


def test_map_records_names_the_path_that_failed(client, recordings, tmp_path):
    missing = tmp_path / "missing.parquet"
    paths = [recordings[0], missing, recordings[1]]
    with pytest.raises(rotorstate.RecordError) as here:
        rotorstate.read(missing)
    with pytest.raises(rotorstate.RecordError) as there:
        campaign.map_records(paths, _rms_of_first_accelerometer, client=client, progress=False)
    assert str(there.value) == f"{missing}: {here.value}"

    def needs_a_column(t):
        return t["no_such_column_v"]

    with pytest.raises(rotorstate.RecordError) as e:
        campaign.map_records(recordings, needs_a_column, client=client, progress=False)
    assert str(e.value).startswith(f"{recordings[0]}: ")
    assert "no_such_column_v" in str(e.value)

    def fails(t):
        raise KeyError("boom")

    with pytest.raises(KeyError) as k:
        campaign.map_records(recordings[1:], fails, client=client, progress=False)
    assert f"rotorstate.campaign: in {recordings[1]}" in k.value.__notes__


def test_placement_search_maps_place_over_the_problems(client, config):
    if not hasattr(rotorstate, "place"):
        pytest.skip("rotorstate.place (the placement bindings, branch h-py2) is not in this build")
    problems = [
        {"count": 1, "modes": 1, "grid": 20},
        {"count": 2, "modes": 2, "grid": 20},
    ]
    got = campaign.placement_search(config, problems, client=client, progress=False)
    # Each problem's result on a worker equals the same call in this process (dicts of numpy
    # arrays, compared element by element).
    np.testing.assert_equal(got, [rotorstate.place(config, **p) for p in problems])


def test_progress_is_dasks_progress_bar(client, config, capsys, in_process):
    got = campaign.monte_carlo(config, RUNS, seed=SEED, client=client, record_s=RECORD_S)
    assert got == in_process
    assert "100% Completed" in capsys.readouterr().out

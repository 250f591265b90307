"""simulate → Table, read by pyarrow, pandas and polars with the right columns, units and
metadata; read / write round trips checked with pyarrow's own Parquet reader and pandas' CSV
reader."""

import json
import tomllib

import numpy as np
import pandas as pd
import polars as pl
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import rotorstate
from rotorstate import Config

DURATION, RATE = 0.5, 1000.0


@pytest.fixture(scope="module")
def table():
    return rotorstate.simulate(Config.preset("bittanti-lovera"), DURATION, RATE, snr=30.0, seed=3)


def expected_columns(blades=5, modes=4, sensors=4):
    names = ["time_s", "azimuth_rad"]
    names += [f"b{k}_pitch_rad" for k in range(1, blades + 1)]
    for k in range(1, blades + 1):
        names += [f"b{k}_q{j}" for j in range(1, modes + 1)]
        names += [f"b{k}_qd{j}" for j in range(1, modes + 1)]
        names += [f"b{k}_qdd{j}" for j in range(1, modes + 1)]
    names += [f"b{k}_acc{i}_mps2" for k in range(1, blades + 1) for i in range(1, sensors + 1)]
    names += ["hub_fz_n", "hub_mx_nm", "hub_my_nm"]
    return names


def test_the_simulated_table_has_the_documented_columns_and_units(table):
    # docs/model.md §11: the columns and their units.
    assert sorted(table.columns) == sorted(expected_columns())
    # Samples at 0, 1/rate, …, duration: both ends included.
    assert table.num_rows == len(table) == int(DURATION * RATE) + 1
    np.testing.assert_allclose(table["time_s"], np.arange(table.num_rows) / RATE, rtol=0, atol=1e-12)
    u = table.units
    assert u["time_s"] == "s"
    assert u["azimuth_rad"] == "rad"
    assert u["b1_acc1_mps2"] == "m/s^2"
    assert u["hub_fz_n"] == "N"
    assert u["hub_mx_nm"] == "N m" or u["hub_mx_nm"] == "N·m" or u["hub_mx_nm"].startswith("N")
    assert json.loads(table.metadata["rotorstate.units"]) == {k: v for k, v in u.items() if v}
    doc = tomllib.loads(table.config)
    assert doc["simulation"]["rate"] == RATE
    assert doc["measurement"]["snr_db"] == 30.0
    assert doc["simulation"]["seed"] == 3
    assert table.metadata["rotorstate.seed"] == "3"
    assert table.metadata["rotorstate.source"] == "preset bittanti-lovera"
    assert json.loads(table.metadata["rotorstate.summary"])
    assert "b1_q1" in table and "nope" not in table
    # The azimuth advances at the rotor speed (27 rad/s in the preset). It is written wrapped to
    # [0, 2π) — as `rotorstate simulate` writes it, though docs/model.md §11 says "not wrapped".
    psi = table["azimuth_rad"]
    assert psi.min() >= 0 and psi.max() < 2 * np.pi
    np.testing.assert_allclose(np.diff(np.unwrap(psi)), 27.0 / RATE, rtol=1e-9)
    a = table.to_numpy()
    assert a.shape == (table.num_rows, len(table.columns))
    for j, name in enumerate(table.columns):
        np.testing.assert_array_equal(a[:, j], table[name])


def test_pyarrow_reads_the_table_with_units_and_configuration(table):
    t = pa.table(table)
    assert t.column_names == table.columns
    assert t.num_rows == table.num_rows
    for f in t.schema:
        assert f.type == pa.float64()
        assert not f.nullable
        unit = table.units[f.name]
        assert (f.metadata or {}).get(b"unit", b"").decode() == unit
    meta = {k.decode(): v.decode() for k, v in t.schema.metadata.items()}
    assert meta == table.metadata
    assert tomllib.loads(meta["rotorstate.config"])["rotor"]["blades"] == 5
    for name in ("time_s", "b2_q1", "b5_acc4_mps2", "hub_my_nm"):
        np.testing.assert_array_equal(t.column(name).to_numpy(), table[name])
    # A stream can be taken more than once.
    assert pa.table(table).equals(t)
    reader = pa.RecordBatchReader.from_stream(table)
    assert reader.schema == t.schema


def test_pandas_reads_the_table(table):
    df = pa.table(table).to_pandas()
    assert list(df.columns) == table.columns
    assert len(df) == table.num_rows
    np.testing.assert_array_equal(df["b3_qd2"].to_numpy(), table["b3_qd2"])
    assert all(str(d) == "float64" for d in df.dtypes)
    if hasattr(pd.DataFrame, "from_arrow"):
        direct = pd.DataFrame.from_arrow(table)
        pd.testing.assert_frame_equal(direct, df)


def test_polars_reads_the_table(table):
    df = pl.DataFrame(table)
    assert df.columns == table.columns
    assert df.height == table.num_rows
    assert all(d == pl.Float64 for d in df.dtypes)
    np.testing.assert_array_equal(df["b4_acc2_mps2"].to_numpy(), table["b4_acc2_mps2"])
    again = pl.from_arrow(pa.table(table))
    assert again.equals(df)


def test_duckdb_queries_the_table_in_place(table):
    # DuckDB scans any object with __arrow_c_stream__ by its Python name; the answer is numpy's.
    import duckdb

    t = table  # noqa: F841 (DuckDB finds it by name)
    [(rows, mean, peak)] = duckdb.sql(
        "select count(*), avg(b1_q1), max(abs(b1_acc1_mps2)) from t"
    ).fetchall()
    assert rows == len(table["time_s"])
    assert mean == pytest.approx(np.mean(table["b1_q1"]), rel=1e-12)
    assert peak == np.max(np.abs(table["b1_acc1_mps2"]))


def test_a_seed_repeats_a_run_and_another_seed_changes_the_noise():
    c = Config.preset("bittanti-lovera")
    a = rotorstate.simulate(c, 0.1, 500.0, snr=20.0, seed=5)
    b = rotorstate.simulate(c, 0.1, 500.0, snr=20.0, seed=5)
    d = rotorstate.simulate(c, 0.1, 500.0, snr=20.0, seed=6)
    np.testing.assert_array_equal(a["b1_acc1_mps2"], b["b1_acc1_mps2"])
    assert not np.array_equal(a["b1_acc1_mps2"], d["b1_acc1_mps2"])
    np.testing.assert_array_equal(a["b1_q1"], d["b1_q1"])  # the noise is on the sensors only
    # A duration with a unit and the configuration's overrides carry into the run.
    e = rotorstate.simulate(c.set("rotor.speed", "4 Hz"), "200 ms", 500.0)
    assert e.num_rows == 101
    np.testing.assert_allclose(np.diff(np.unwrap(e["azimuth_rad"])), 8 * np.pi / 500.0, rtol=1e-9)


def test_parquet_round_trip_and_pyarrow_reads_the_file(table, tmp_path):
    path = tmp_path / "run.parquet"
    rotorstate.write(table, path)
    back = rotorstate.read(path)
    assert back.columns == table.columns
    for name in table.columns:
        np.testing.assert_array_equal(back[name], table[name])
    assert back.metadata == table.metadata
    # pyarrow's own Parquet reader sees the same values and the footer's metadata.
    f = pq.read_table(path)
    assert f.column_names == table.columns
    for name in ("time_s", "b1_acc3_mps2", "hub_fz_n"):
        np.testing.assert_array_equal(f.column(name).to_numpy(), table[name])
    footer = {k.decode(): v.decode() for k, v in f.schema.metadata.items()}
    assert footer["rotorstate.config"] == table.config
    assert json.loads(footer["rotorstate.units"]) == json.loads(table.metadata["rotorstate.units"])
    assert (tmp_path / "run.parquet.json").exists()


def test_csv_round_trip_and_pandas_reads_the_file(table, tmp_path):
    path = tmp_path / "run.csv"
    rotorstate.write(table, path)
    df = pd.read_csv(path)
    assert list(df.columns) == table.columns
    for name in table.columns:
        np.testing.assert_array_equal(df[name].to_numpy(), table[name])
    back = rotorstate.read(path)
    # The sidecar <file>.json holds the metadata as JSON (the summary as an object, the seed as
    # a number) and adds the data file's name and row count.
    side = json.loads((tmp_path / "run.csv.json").read_text())
    assert side["data_file"] == "run.csv" and side["rows"] == table.num_rows
    assert side["rotorstate.config"] == table.config
    # The writer puts the summary in the sidecar as a JSON object, parsed from its text by
    # serde_json without `float_roundtrip`, which may land one ulp off: equal to 1e-15.
    summary = json.loads(table.metadata["rotorstate.summary"])
    assert side["rotorstate.summary"].keys() == summary.keys()
    assert np.allclose(flat(side["rotorstate.summary"]), flat(summary), rtol=1e-15, atol=0)
    same = {k: v for k, v in back.metadata.items() if k not in ("data_file", "rows")}
    assert same.keys() == table.metadata.keys()
    for k, v in same.items():
        if k == "rotorstate.summary":
            # Re-serialised from the sidecar's JSON object (above).
            assert json.loads(v).keys() == side[k].keys()
            assert np.allclose(flat(json.loads(v)), flat(side[k]), rtol=1e-15, atol=0)
        else:
            assert v == table.metadata[k], k


def flat(obj):
    """The numbers of a JSON value, depth first."""
    if isinstance(obj, dict):
        return [x for k in sorted(obj) for x in flat(obj[k])]
    if isinstance(obj, list):
        return [x for v in obj for x in flat(v)]
    if isinstance(obj, bool) or obj is None:
        return [float(bool(obj))]
    if isinstance(obj, (int, float)):
        return [float(obj)]
    return []
    np.testing.assert_array_equal(back.to_numpy(), table.to_numpy())


def test_arrow_tables_from_other_libraries_are_written(tmp_path):
    t = pa.table(
        {"time_s": pa.array([0.0, 0.5, 1.0]), "u_v": pa.array([1.0, -2.0, 3.5])},
        metadata={"note": "from pyarrow"},
    )
    rotorstate.write(t, tmp_path / "a.parquet")
    back = rotorstate.read(tmp_path / "a.parquet")
    assert back.columns == ["time_s", "u_v"]
    np.testing.assert_array_equal(back["u_v"], [1.0, -2.0, 3.5])
    assert back.metadata["note"] == "from pyarrow"
    assert back.units["u_v"] == "V"
    df = pl.DataFrame({"time_s": [0.0, 1.0], "x": [2.0, 3.0]})
    rotorstate.write(df, tmp_path / "b.csv")
    np.testing.assert_array_equal(rotorstate.read(tmp_path / "b.csv")["x"], [2.0, 3.0])
    t2 = rotorstate.Table.from_arrow(pa.table({"a": [1.0, 2.0]}))
    assert t2.columns == ["a"] and len(t2) == 2


def test_bad_tables_raise_record_errors(table, tmp_path):
    with pytest.raises(rotorstate.RecordError) as e:
        table["nope"]
    assert str(e.value).startswith("no column nope (the record has time_s, azimuth_rad,")
    with pytest.raises(rotorstate.RecordError, match="column n is Int64; a rotorstate table holds float64 columns"):
        rotorstate.write(pa.table({"n": pa.array([1, 2])}), tmp_path / "n.parquet")
    with pytest.raises(rotorstate.RecordError, match="null at row 1"):
        rotorstate.write(pa.table({"x": pa.array([1.0, None])}), tmp_path / "n.parquet")
    with pytest.raises(rotorstate.RecordError) as e:
        rotorstate.read(tmp_path / "missing.parquet")
    assert "missing.parquet" in str(e.value)
    with pytest.raises(rotorstate.RecordError):
        rotorstate.write(table, tmp_path / "run.txt")
    (tmp_path / "bad.csv").write_text("a,b\n1,2\n3\n")
    with pytest.raises(rotorstate.RecordError):
        rotorstate.read(tmp_path / "bad.csv")
    with pytest.raises(TypeError):
        rotorstate.write({"a": [1.0]}, tmp_path / "d.csv")
    assert not (tmp_path / "n.parquet").exists()


def test_simulation_errors_are_rotorstate_errors():
    c = Config.preset("bittanti-lovera")
    with pytest.raises(rotorstate.ConfigError):
        rotorstate.simulate(c, -1.0, 1000.0)
    with pytest.raises(rotorstate.ConfigError):
        rotorstate.simulate(c, 0.1, 0.0)
    with pytest.raises(rotorstate.RotorstateError):
        rotorstate.simulate(c.set("rotor.speed", 1e-4), 0.1, 1000.0)


def test_arrow_exports_share_the_table_memory(table):
    """Two exports of one column point at the same buffer: the stream hands the table's own
    samples to pyarrow (no copy per export)."""
    a = pa.table(table).column("b1_q1").chunk(0).buffers()[1]
    b = pa.table(table).column("b1_q1").chunk(0).buffers()[1]
    assert a.address == b.address
    assert a.size == 8 * table.num_rows
    # __getitem__ returns a copy the caller owns.
    x = table["b1_q1"]
    x[0] = 1e9
    assert table["b1_q1"][0] != 1e9


def test_update_checks_its_keys_together():
    c = Config.preset("bittanti-lovera")
    with pytest.raises(rotorstate.ConfigError) as e:
        c.set("rotor.root_cutout", "0.2 m")  # inside the 0.3 m hinge offset, alone
    assert str(e.value).startswith('preset bittanti-lovera: rotor.root_cutout = "0.2 m" must be at least')
    c.update({"rotor.hinge_offset": "0.1 m", "rotor.root_cutout": "0.2 m"})
    assert c.overrides == ["rotor.hinge_offset=0.1 m", "rotor.root_cutout=0.2 m"]
    with pytest.raises(rotorstate.ConfigError):
        c.update({"rotor.radius": "7 m", "rotor.speed": "fast"})
    assert c.overrides == ["rotor.hinge_offset=0.1 m", "rotor.root_cutout=0.2 m"]

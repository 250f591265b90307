"""Reference Parquet files for rotorstate-io's Parquet reader, written by pyarrow as a user's
tools write them: nullable (OPTIONAL) columns, dictionary encoding, and each standard codec.

    python3 -m venv .venv-peers && .venv-peers/bin/pip install pyarrow
    .venv-peers/bin/python peers/make_parquet_refs.py crates/rotorstate-io/tests/data/parquet

Values are small integers and dyadic rationals (k / 2^n), exact in float32 and float64, so the
Rust tests rebuild them from the same formulas and compare exactly. Made with pyarrow 26.0.1.
"""
import os
import sys

import pyarrow as pa
import pyarrow.parquet as pq

ROWS = 200


def columns(rows=ROWS):
    i = range(rows)
    return {
        "time_s": pa.array([k / 64.0 for k in i], pa.float64()),
        "a": pa.array([((k * 37) % 101 - 50) / 64.0 for k in i], pa.float64()),
        "f": pa.array([((k * 13) % 29 - 14) / 32.0 for k in i], pa.float32()),
        "n": pa.array([k * 3 - 100 for k in i], pa.int64()),
        "m": pa.array([k - 50 for k in i], pa.int32()),
    }


def main(out):
    os.makedirs(out, exist_ok=True)
    table = pa.table(columns())
    # Row groups of 64 rows: the reader's row numbering across groups is checked too.
    for codec in ["snappy", "zstd", "gzip", "lz4", "none"]:
        pq.write_table(
            table,
            os.path.join(out, f"codec_{codec}.parquet"),
            compression=codec,
            row_group_size=64,
        )
    # A null in row 71 (from 1) of column `a`, in the second row group.
    cols = columns()
    a = cols["a"].to_pylist()
    a[70] = None
    cols["a"] = pa.array(a, pa.float64())
    pq.write_table(
        pa.table(cols),
        os.path.join(out, "null_in_row_71.parquet"),
        compression="snappy",
        row_group_size=64,
    )
    # A timestamp column: its numbers mean something else, the reader refuses it.
    ts = pa.table(
        {
            "time_s": pa.array([k / 64.0 for k in range(4)], pa.float64()),
            "when": pa.array([1_700_000_000_000 + k for k in range(4)], pa.timestamp("ms")),
        }
    )
    pq.write_table(ts, os.path.join(out, "timestamp.parquet"), compression="none")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "crates/rotorstate-io/tests/data/parquet")

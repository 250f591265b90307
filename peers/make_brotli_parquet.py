"""The record of make_dataframe_parquet.py written by pyarrow with brotli compression, for the
CLI test crates/rotorstate-cli/tests/dataframes.rs (rotorstate reads brotli-compressed Parquet):

    .venv-peers/bin/python peers/make_brotli_parquet.py crates/rotorstate-cli/tests/data/dataframes

Needs pyarrow and numpy only (made with pyarrow 26.0.1, numpy 2.4.6). Writes
pyarrow_brotli.parquet — `pyarrow.parquet.write_table(table, path, compression="brotli")`
with pyarrow's defaults otherwise (dictionary pages, OPTIONAL columns, the `ARROW:schema`
footer key) — and adds its name to the `files` of expected.json, leaving every other file and
every other byte of expected.json as make_dataframe_parquet.py wrote them; the test checks
every listed file against the same closed-form answers.
"""
import json
import os
import sys

import pyarrow as pa
import pyarrow.parquet as pq

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from make_dataframe_parquet import ROWS, record  # noqa: E402

NAME = "pyarrow_brotli.parquet"


def main(out):
    table = pa.table(record(ROWS, 0))
    pq.write_table(table, os.path.join(out, NAME), compression="brotli")
    codecs = {
        pq.ParquetFile(os.path.join(out, NAME)).metadata.row_group(0).column(i).compression
        for i in range(table.num_columns)
    }
    assert codecs == {"BROTLI"}, codecs
    path = os.path.join(out, "expected.json")
    with open(path) as f:
        expected = json.load(f)
    expected["files"] = sorted(set(expected["files"]) | {NAME})
    with open(path, "w") as f:
        json.dump(expected, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "crates/rotorstate-cli/tests/data/dataframes")

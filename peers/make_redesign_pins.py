#!/usr/bin/env python3
"""Pin the results of the commit before the #12 redesign, so the redesign can prove it kept them.

Run with the `rotorstate` binary built at the pinned commit:

    python3 -m venv .venv-peers && .venv-peers/bin/pip install pyarrow numpy
    .venv-peers/bin/python peers/make_redesign_pins.py --bin target/debug/rotorstate --commit <hash>

It writes, in crates/rotorstate-cli/tests/data/redesign/:
  * `<preset>.quick.metrics.json` — `rotorstate study --preset <preset> --quick` metrics, as written;
  * `<preset>.60s.columns.json` — for `rotorstate simulate --preset <preset> --duration 60s
    --out x.parquet`: the Arrow schema (names, types, nullability) and, per column, the row count
    and the SHA-256 of the float64 values as little-endian bytes, read by pyarrow (a reader
    independent of the project's own), plus the sidecar minus nothing.

The test `crates/rotorstate-cli/tests/redesign_pin.rs` runs the same commands with today's binary
and asserts equality (metrics exactly as JSON values; Parquet column by column, bit for bit).
"""
import argparse
import hashlib
import json
import pathlib
import shutil
import subprocess
import tempfile

import numpy as np
import pyarrow.parquet as pq

OUT = pathlib.Path(__file__).resolve().parent.parent / "crates/rotorstate-cli/tests/data/redesign"
PRESETS = ["bittanti-lovera", "prdl"]


def column_digests(path):
    table = pq.read_table(path)
    columns = []
    for field, column in zip(table.schema, table.columns, strict=True):
        values = column.to_numpy()
        assert values.dtype == np.float64, f"{field.name}: {values.dtype}"
        columns.append({
            "name": field.name,
            "type": str(field.type),
            "nullable": field.nullable,
            "rows": len(values),
            "sha256": hashlib.sha256(values.astype("<f8").tobytes()).hexdigest(),
        })
    return columns


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--bin", required=True, help="rotorstate binary of the pinned commit")
    parser.add_argument("--commit", required=True, help="commit the binary was built from")
    args = parser.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        for preset in PRESETS:
            study = tmp / f"study-{preset}"
            subprocess.run([args.bin, "study", "--preset", preset, "--quick", "--out", study],
                           check=True, stdout=subprocess.DEVNULL)
            shutil.copyfile(study / "metrics.json", OUT / f"{preset}.quick.metrics.json")
            sim = tmp / f"{preset}.parquet"
            subprocess.run([args.bin, "simulate", "--preset", preset, "--duration", "60s",
                            "--out", sim], check=True, stdout=subprocess.DEVNULL)
            sidecar = json.loads((tmp / f"{preset}.parquet.json").read_text())
            pin = {
                "commit": args.commit,
                "command": f"rotorstate simulate --preset {preset} --duration 60s --out x.parquet",
                "columns": column_digests(sim),
                "sidecar": sidecar,
            }
            (OUT / f"{preset}.60s.columns.json").write_text(json.dumps(pin, indent=1) + "\n")
    (OUT / "COMMIT").write_text(args.commit + "\n")


if __name__ == "__main__":
    main()

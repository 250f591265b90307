"""Read a `rotorstate daq decode --out x.parquet` file with pyarrow (a reader that is not
rotorstate's) and check it holds what it says:

    python3 -m venv .venv-peers && .venv-peers/bin/pip install pyarrow numpy
    .venv-peers/bin/python peers/check_decoded_parquet.py x.parquet [--seed 2026]

- the schema: `time_s` double, `frame` int64, `ch1_v ... chN_v` double;
- the code scale stated in the key-value metadata (`rotorstate.daq.codes`: bits, volts per
  code, offset): every volt value equals `offset + code * volts_per_code` exactly, for an
  integer code in 0 .. 2^bits - 1; each data column chunk is dictionary-encoded (the stored
  bytes are the codes; pyarrow reads doubles through the dictionary, it cannot hand out the
  indices of a non-string column);
- `time_s == frame / frame_rate_hz` (the rate from `rotorstate.daq.summary`), frames increasing;
- with `--seed S` (a recording of `daq_recording write`, whose seed is 2026): every code equals
  the word `SyntheticRecording::word(frame, i)` the generator sent (SplitMix64 of
  `seed ^ (frame << 14 | i)`, masked to the word), except at most `data_flips` words, each
  differing by one bit (a flipped data bit is delivered as it was received: PCM has no
  checksum). The count of flips comes from `<raw>.truth.json` beside the raw file named in
  `rotorstate.source`, when it is there.

Reads one row group at a time (memory bounded by a row group, about 17 MB of raw stream).
Prints one line and exits 0 when every check passes, 1 with the first failure otherwise.
"""
import argparse
import json
import os
import sys

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

M64 = np.uint64(0xFFFFFFFFFFFFFFFF)


def splitmix(z):
    """SplitMix64 on a numpy uint64 array (wrapping arithmetic), as in synthetic.rs."""
    with np.errstate(over="ignore"):
        z = z + np.uint64(0x9E3779B97F4A7C15)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        return z ^ (z >> np.uint64(31))


def fail(msg):
    print(f"FAIL: {msg}")
    sys.exit(1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("file")
    ap.add_argument("--seed", type=int, default=None)
    args = ap.parse_args()

    f = pq.ParquetFile(args.file)
    meta = {k.decode(): v.decode() for k, v in (f.metadata.metadata or {}).items()}
    codes = json.loads(meta["rotorstate.daq.codes"])
    summary = json.loads(meta["rotorstate.daq.summary"])
    bits, vpc, off = codes["bits"], codes["volts_per_code"], codes["offset_v"]
    rate = summary["frame_rate_hz"]
    schema = f.schema_arrow
    names = schema.names
    data = [n for n in names if n.startswith("ch")]
    if names[:2] != ["time_s", "frame"] or data != [f"ch{i}_v" for i in range(1, len(data) + 1)]:
        fail(f"columns {names}")
    if schema.field("time_s").type != pa.float64() or schema.field("frame").type != pa.int64():
        fail(f"types {schema}")
    if any(schema.field(n).type != pa.float64() for n in data):
        fail("data columns are not double")

    flips_allowed = None
    truth = meta.get("rotorstate.source", "") + ".truth.json"
    if args.seed is not None and os.path.exists(truth):
        flips_allowed = json.load(open(truth))["data_flips"]
    mismatches = 0
    rows = 0
    last_frame = -1
    mask = np.uint64((1 << bits) - 1)
    for g in range(f.num_row_groups):
        plain = f.read_row_group(g)
        rg = f.metadata.row_group(g)
        frame = plain.column("frame").to_numpy()
        time = plain.column("time_s").to_numpy()
        if len(frame) and (frame[0] <= last_frame or np.any(np.diff(frame) <= 0)):
            fail(f"row group {g}: frames do not increase")
        if not np.array_equal(time, frame / rate):
            fail(f"row group {g}: time_s is not frame / {rate}")
        for i, name in enumerate(data):
            chunk = rg.column(2 + i)
            if not chunk.has_dictionary_page or "RLE_DICTIONARY" not in chunk.encodings:
                fail(f"row group {g} {name}: not dictionary-encoded ({chunk.encodings})")
            volts = plain.column(name).to_numpy()
            real = (volts - off) / vpc
            code = np.rint(real).astype(np.int64)
            if np.any(code < 0) or np.any(code >= 2**bits) or not np.array_equal(volts, off + code * vpc):
                fail(f"row group {g} {name}: volts are not offset + code * volts_per_code")
            if args.seed is not None:
                key = np.uint64(args.seed) ^ ((frame.astype(np.uint64) << np.uint64(14)) | np.uint64(i))
                sent = (splitmix(key) & mask).astype(np.int64)
                diff = code ^ sent
                bad = np.nonzero(diff)[0]
                if len(bad) and np.any((diff[bad] & (diff[bad] - 1)) != 0):
                    k = bad[np.nonzero(diff[bad] & (diff[bad] - 1))[0][0]]
                    fail(f"frame {frame[k]} {name}: code {code[k]}, sent {sent[k]} (more than one bit)")
                mismatches += len(bad)
        rows += len(frame)
        if len(frame):
            last_frame = frame[-1]
    if rows != summary["frames"]:
        fail(f"{rows} rows, the summary says {summary['frames']} frames")
    if flips_allowed is not None and mismatches > flips_allowed:
        fail(f"{mismatches} words differ from the generator's, {flips_allowed} data flips sent")
    check = "" if args.seed is None else f"; {mismatches} words differ from the generator's by one bit ({flips_allowed} data flips sent)"
    print(
        f"ok: pyarrow {pa.__version__} read {rows} rows x {len(data)} channels in "
        f"{f.num_row_groups} row groups; volts = {off} + code * {vpc} for every value{check}"
    )


if __name__ == "__main__":
    main()

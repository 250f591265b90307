"""Parquet files written by pandas and by polars with their default settings, for the CLI test
crates/rotorstate-cli/tests/dataframes.rs: a record a rotor engineer holds in a DataFrame, read
by every `rotorstate` subcommand that reads a Parquet record.

    python3 -m venv .venv-peers && .venv-peers/bin/pip install pandas polars pyarrow numpy
    .venv-peers/bin/python peers/make_dataframe_parquet.py crates/rotorstate-cli/tests/data/dataframes

Made with pandas 3.1.2, polars 2.2.0, pyarrow 26.0.1, numpy 2.4.6 (the versions are written
into expected.json too).

The files (one record, 1022 rows at 500 Hz, 2.044 s, the bittanti-lovera rotor's 27 rad/s):

- pandas_default.parquet: `DataFrame.to_parquet(path)` — pyarrow engine, snappy, OPTIONAL
  columns, dictionary pages, the `pandas` and `ARROW:schema` footer keys, a RangeIndex (kept
  in the pandas metadata only).
- pandas_indexed.parquet: the same record cut out of a longer one (`df[df.time_s >= 0]`) and
  indexed by its int64 sample counter (200, 201, …), which is not a RangeIndex, so pandas
  writes it as an INT64 column `__index_level_0__`; `b1_q2` has the nullable `Float64` dtype
  (no nulls).
- pandas_time_index.parquet: `df.set_index("time_s").to_parquet(path)`: `time_s` is the
  index, written as the file's last column.
- polars_default.parquet: `polars.DataFrame.write_parquet(path)` — zstd, OPTIONAL columns,
  polars' own page and row-group layout.
- pyarrow_brotli.parquet: the same record by `pyarrow.parquet.write_table(...,
  compression="brotli")`, written by the sibling script make_brotli_parquet.py (pyarrow and
  numpy only), which also lists it in expected.json.

The signals have answers known in closed form (expected.json), so the test checks rotorstate
against them, not against rotorstate:

- `b1_pitch_rad` = θ0 ± 0.02 rad, θ0 = 8°, a ±1 maximum-length sequence (period 511 samples,
  repeated): two distinct values, so writers use dictionary pages.
- `b1_q1` = 7.5 θ0 + x, x the periodic steady state of the ARX(2,2,1) recursion
  x(t) = 1.5 x(t−1) − 0.7 x(t−2) + δ(t−1) + 0.5 δ(t−2), δ = θ − θ0 (warm-up discarded after
  the transient has decayed below 1e-17). 7.5 = 1.5 / (1 − 1.5 + 0.7) is the DC gain, so the
  recursion holds on `b1_pitch_rad` → `b1_q1` exactly: `identify arx --orders 2,2,1` must give
  A = [1, −1.5, 0.7], B = [1, 0.5]. The record holds exactly two periods of the input, so the
  means of `b1_q1` and `b1_pitch_rad` satisfy the same DC relation and `identify arx --detrend`
  must give the same coefficients, after removing the means 7.5 θ̄ and θ̄ = θ0 + 0.02/511.
- `b1_qd1` = (x(t+1) − x(t−1)) · fs/2, and `b1_qdd1` = Ω² (−Mk q − Mc q̇/Ω + Mθ θ + C) with
  constant Mk, Mc, Mθ, C: the hover form of the thesis's periodic flap equation, so
  `identify periodic` must give those constants and zero harmonics.
- `b1_q2` = A cos ψ + B sin ψ, a pure 1/rev tone (27/2π Hz): `spectrum psd` peaks at the bin
  nearest 27/2π Hz; the spillover amplitude of mode 2 at 1/rev is A − jB, at 2..H/rev zero.
- `b1_q3` = `b1_q4` = 0.
- `b{k}_acc1_mps2` (float32), k = 1..5: 30 + 5 cos ψ_k m/s², ψ_k = ψ + 2π(k−1)/5, rounded
  to the 100/4096 m/s² step of a 12-bit converter over ±50 m/s², for `estimate` (which needs
  the first sensor of every blade).
"""
import json
import math
import os
import sys

import numpy as np
import pyarrow as pa

FS = 500.0
ROWS = 1022  # two periods of the input sequence
OMEGA = 27.0  # rad/s, the bittanti-lovera preset
PSI0 = 0.3  # rad, azimuth at t = 0
THETA0 = math.radians(8.0)
DTHETA = 0.02
DC_GAIN = 1.5 / (1.0 - 1.5 + 0.7)
MK, MC, MTHETA, C = 1.08, 0.9, 0.9, -0.05
A_TONE, B_TONE = 0.02, -0.01
BLADES = 5
ADC_LSB = 100.0 / 4096  # m/s², a 12-bit converter over ±50 m/s² (dyadic: exact in float32)
WARMUP = 400  # samples of the recursion's transient (|pole| = 0.837: 0.837^400 < 1e-30)
LEAD = 200  # rows before time 0 in the longer record pandas_indexed.parquet is cut from


def mls(n):
    """±1 maximum-length sequence of period 511 (x^9 + x^5 + 1), n samples."""
    state = [1] * 9
    out = []
    for _ in range(n):
        bit = state[8] ^ state[4]
        out.append(1.0 if state[8] else -1.0)
        state = [bit] + state[:8]
    return np.array(out)


def record(rows, first):
    """The record's columns for sample numbers first..first+rows-1 (time 0 at sample 0)."""
    total = WARMUP + LEAD + rows + 1
    delta = DTHETA * mls(total)
    x = np.zeros(total)
    for t in range(2, total):
        x[t] = 1.5 * x[t - 1] - 0.7 * x[t - 2] + delta[t - 1] + 0.5 * delta[t - 2]
    k = np.arange(first, first + rows)
    at = k + WARMUP + LEAD  # index into the warm recursion
    time = k / FS
    psi_open = PSI0 + OMEGA * time
    psi = np.mod(psi_open, 2 * math.pi)
    theta = THETA0 + delta[at]
    q = DC_GAIN * THETA0 + x[at]
    qd = (x[at + 1] - x[at - 1]) * FS / 2.0
    qdd = OMEGA**2 * (-MK * q - MC * qd / OMEGA + MTHETA * theta + C)
    cols = {
        "time_s": time,
        "azimuth_rad": psi,
        "b1_pitch_rad": theta,
        "b1_q1": q,
        "b1_qd1": qd,
        "b1_qdd1": qdd,
        "b1_q2": A_TONE * np.cos(psi_open) + B_TONE * np.sin(psi_open),
        "b1_q3": np.zeros(rows),
        "b1_q4": np.zeros(rows),
    }
    for b in range(1, BLADES + 1):
        pk = psi_open + 2 * math.pi * (b - 1) / BLADES
        acc = 30.0 + 5.0 * np.cos(pk)
        cols[f"b{b}_acc1_mps2"] = (np.round(acc / ADC_LSB) * ADC_LSB).astype(np.float32)
    return cols


def main(out):
    # Imported here so that the sibling scripts (make_brotli_parquet.py) can take `record` with
    # pyarrow and numpy alone.
    import pandas as pd
    import polars as pl

    os.makedirs(out, exist_ok=True)
    cols = record(ROWS, 0)
    df = pd.DataFrame(cols)
    df.to_parquet(os.path.join(out, "pandas_default.parquet"))

    longer = pd.DataFrame(record(ROWS + LEAD, -LEAD))
    cut = longer[longer.time_s >= 0.0].copy()
    # pandas keeps a RangeIndex for a contiguous cut (written as metadata only); the index of a
    # frame indexed by its DAQ sample counter is an ordinary int64 Index, written as a column.
    cut.index = pd.Index(cut.index.to_numpy(dtype=np.int64))
    assert len(cut) == ROWS and cut.index[0] == LEAD
    cut["b1_q2"] = cut["b1_q2"].astype("Float64")
    cut.to_parquet(os.path.join(out, "pandas_indexed.parquet"))

    df.set_index("time_s").to_parquet(os.path.join(out, "pandas_time_index.parquet"))

    pl.DataFrame(cols).write_parquet(os.path.join(out, "polars_default.parquet"))

    f_tone = OMEGA / (2 * math.pi)
    # A maximum-length sequence holds one +1 more than −1 per period: the record's mean pitch.
    assert mls(ROWS).sum() == ROWS / 511
    mean_pitch = THETA0 + DTHETA / 511
    expected = {
        "made_with": {
            "pandas": pd.__version__,
            "polars": pl.__version__,
            "pyarrow": pa.__version__,
            "numpy": np.__version__,
        },
        "files": sorted(f for f in os.listdir(out) if f.endswith(".parquet")),
        "rows": ROWS,
        "sample_rate_hz": FS,
        "rotor_speed_rad_s": OMEGA,
        "azimuth_at_0_rad": PSI0,
        "arx": {"y": "b1_q1", "u": "b1_pitch_rad", "orders": [2, 2, 1],
                "a": [1.0, -1.5, 0.7], "b": [1.0, 0.5], "tolerance": 1e-9,
                "removed_means": [DC_GAIN * mean_pitch, mean_pitch]},
        "periodic": {"mk": MK, "mc": MC, "mtheta": MTHETA, "c": C},
        "tone": {"column": "b1_q2", "frequency_hz": f_tone, "nperseg": 500,
                 "peak_hz": round(f_tone * 500 / FS) * FS / 500},
        "spillover": {"mode": 2, "harmonic": 1, "re": A_TONE, "im": -B_TONE},
        "resample": {"rate_hz": 100.0, "rows": (ROWS + 4) // 5,
                     "note": "b1_q2 at t = 1 s is A cos(psi0 + 27) + B sin(psi0 + 27)",
                     "b1_q2_at_1s": A_TONE * math.cos(PSI0 + OMEGA) + B_TONE * math.sin(PSI0 + OMEGA)},
    }
    with open(os.path.join(out, "expected.json"), "w") as f:
        json.dump(expected, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "crates/rotorstate-cli/tests/data/dataframes")

"""Reference UFF files for rotorstate-io's UFF 58 reader, written by pyuff.

    python3 -m venv .venv-peers && .venv-peers/bin/pip install pyuff numpy
    .venv-peers/bin/python peers/make_uff_refs.py crates/rotorstate-io/tests/data

Values are dyadic rationals (k / 2^n), exact in binary and in the 12 significant digits of
pyuff's ASCII double format, so the Rust tests rebuild them from the same formulas and compare
exactly. Made with pyuff 2.5.8, numpy 2.4.6.
"""
import os
import sys

import numpy as np
import pyuff


def real_data(n):
    i = np.arange(n)
    return ((i * 37) % 101 - 50) / 64.0


def complex_data(n):
    i = np.arange(n)
    return ((i * 13) % 29 - 14) / 32.0 + 1j * (((i * 7) % 31 - 15) / 16.0)


def sets():
    n1, n2 = 37, 25
    time = {
        "type": 58,
        "func_type": 1,  # time response
        "id1": "rotorstate reference: blade accelerometer 3, time response",
        "id2": "made by peers/make_uff_refs.py",
        "id3": "01-Jan-24 00:00:00",
        "id4": "run 7",
        "id5": "NONE",
        "func_id": 1,
        "rsp_node": 3,
        "rsp_dir": 3,
        "ref_node": 0,
        "ref_dir": 0,
        "rsp_ent_name": "blade1",
        "ref_ent_name": "NONE",
        "abscissa_spacing": 1,
        "abscissa_spec_data_type": 17,
        "abscissa_axis_lab": "Time",
        "abscissa_axis_units_lab": "s",
        "ordinate_spec_data_type": 12,
        "ordinate_axis_lab": "Acceleration",
        "ordinate_axis_units_lab": "m/s^2",
        "orddenom_spec_data_type": 0,
        "x": np.arange(n1) * 0.5,
        "data": real_data(n1),
    }
    frf = {
        "type": 58,
        "func_type": 4,  # frequency response function
        "id1": "rotorstate reference: FRF station 5 / hammer station 2",
        "id2": "made by peers/make_uff_refs.py",
        "id3": "01-Jan-24 00:00:00",
        "id4": "impact test",
        "id5": "NONE",
        "func_id": 2,
        "load_case_id": 1,
        "rsp_node": 5,
        "rsp_dir": 3,
        "ref_node": 2,
        "ref_dir": -3,
        "rsp_ent_name": "blade1",
        "ref_ent_name": "hammer",
        "abscissa_spacing": 1,
        "abscissa_spec_data_type": 18,
        "abscissa_axis_lab": "Frequency",
        "abscissa_axis_units_lab": "Hz",
        "ordinate_spec_data_type": 12,
        "ordinate_axis_lab": "Accelerance",
        "ordinate_axis_units_lab": "m/s^2/N",
        "orddenom_spec_data_type": 13,
        "orddenom_axis_lab": "Force",
        "orddenom_axis_units_lab": "N",
        "x": np.arange(n2) * 0.25,
        "data": complex_data(n2),
    }
    return [time, frf]


def main(out):
    os.makedirs(out, exist_ok=True)
    for name, binary in [("ref_58_ascii.uff", 0), ("ref_58b_binary.uff", 1)]:
        path = os.path.join(out, name)
        if os.path.exists(path):
            os.remove(path)
        uff = pyuff.UFF(path)
        data = sets()
        for d in data:
            d["binary"] = binary
        uff.write_sets(data, mode="add")
    path = os.path.join(out, "ref_15_nodes.uff")
    if os.path.exists(path):
        os.remove(path)
    pyuff.UFF(path).write_sets(
        [{
            "type": 15,
            "node_nums": np.array([1.0, 2.0]),
            "def_cs": np.array([0.0, 0.0]),
            "disp_cs": np.array([0.0, 0.0]),
            "color": np.array([1.0, 1.0]),
            "x": np.array([0.0, 0.5]),
            "y": np.array([0.0, 0.0]),
            "z": np.array([0.0, 0.0]),
        }],
        mode="add",
    )
    # Read back with pyuff as a check of the files themselves.
    for name in ["ref_58_ascii.uff", "ref_58b_binary.uff"]:
        back = pyuff.UFF(os.path.join(out, name)).read_sets()
        assert np.array_equal(back[0]["data"], real_data(37)), name
        assert np.array_equal(back[1]["data"], complex_data(25)), name
    print("pyuff", pyuff.__version__, "numpy", np.__version__, "->", out)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "crates/rotorstate-io/tests/data")

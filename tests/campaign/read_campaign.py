#!/usr/bin/python3
"""Reads a campaign.h5 with h5py + numpy only and checks it against the schema in docs/campaign.md.
Usage: read_campaign.py CAMPAIGN_H5 N PARAMETER:WIDTH ...   Prints 'ok' and exits 0 when every check passes."""
import sys

import h5py
import numpy as np

path, n, parameters = sys.argv[1], int(sys.argv[2]), [p.split(":") for p in sys.argv[3:]]
with h5py.File(path, "r") as f:
    a = f.attrs
    assert a["schema_version"] == 1, a["schema_version"]
    assert a["rng"].decode() == "philox4x32-10"
    assert a["run_count"] == n
    assert len(a["campaign_sha256"].decode()) == 64 and len(a["case_sha256"].decode()) == 64
    for key in ("seed", "design", "campaign_text", "case_text", "code_version", "campaign_name"):
        assert key in a, key
    runs = f["runs"]
    assert np.array_equal(runs["run_id"][:], np.arange(n)), runs["run_id"][:]
    assert runs["run_id"].dtype == np.int64 and runs["status"].dtype == np.int32
    assert runs["attempts"].dtype == np.int32 and runs["wall_s"].dtype == np.float64
    codes = dict(item.split("=") for item in runs["status"].attrs["codes"].decode().split(","))
    assert codes["0"] == "completed" and codes["14"] == "missing", codes
    assert runs["message"].shape == (n,)
    assert codes["4"] == "failed_interpenetration", codes
    for name, unit in (("max_interpenetration_m", "m"), ("deepest_interpenetration_t_s", "s")):
        assert runs[name].shape == (n,) and runs[name].dtype == np.float64, name
        assert runs[name].attrs["unit"].decode() == unit, name
    for name in ("deepest_interpenetration_body_inside", "deepest_interpenetration_body_solid"):
        assert runs[name].shape == (n,) and h5py.check_string_dtype(runs[name].dtype).length is not None, name
    depth = runs["max_interpenetration_m"][:]
    assert np.all(depth[runs["status"][:] <= 4] >= 0.0), "every run with a run file has a depth >= 0"
    for name, width in parameters:
        width = int(width)
        shape = (n,) if width == 1 else (n, width)
        assert f["inputs"][name].shape == shape, (name, f["inputs"][name].shape)
        assert f["inputs_standard"][name].shape[0] == n
        assert "unit" in f["inputs"][name].attrs
    if "initial_attitude" in f["inputs"]:
        q = f["inputs"]["initial_attitude"][:]
        assert np.allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-15), "quaternions are unit (wxyz)"
    completed = runs["status"][:] == 0
    for body in f["bodies"]:
        group = f["bodies"][body]
        offset = group["run_offset"][:]
        assert offset.shape == (n + 1,) and offset[0] == 0 and np.all(np.diff(offset) >= 0)
        rows = group["t_s"].shape[0]
        assert offset[-1] == rows, (offset[-1], rows)
        assert group["q_FB_wxyz"].shape == (rows, 4) and group["r_BF_F_m"].shape == (rows, 3)
        for k in range(n):
            t = group["t_s"][offset[k]:offset[k + 1]]
            assert completed[k] or len(t) == 0, "only completed runs have trajectory rows"
            assert np.all(np.diff(t) > 0), "time increases within a run"
    events = f["events"]
    e = events["run_id"].shape[0]
    for column in ("t_s", "altitude_m", "kind", "body", "detail"):
        assert events[column].shape == (e,), column
    for name in f["scalars"]:
        values = f["scalars"][name][:]
        assert values.shape == (n,) and values.dtype == np.float64
        assert np.all(np.isnan(values[~completed])), name + ": NaN where a run did not complete"
print("ok")

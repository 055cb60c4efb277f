"""Atomic, deterministic writers: no temp files left, .npz bytes independent of the clock, JSON floats fixed."""
from __future__ import annotations

import json
import time

import numpy as np

from simradar.export.files import (
    TEMP_SUFFIX,
    json_bytes,
    npz_bytes,
    remove_temp_files,
    write_bytes_atomic,
)


def test_atomic_write_replaces_and_leaves_no_temp(tmp_path):
    target = tmp_path / "a" / "b.bin"
    write_bytes_atomic(target, b"one")
    write_bytes_atomic(target, b"two")
    assert target.read_bytes() == b"two"
    assert [p.name for p in target.parent.iterdir()] == ["b.bin"]
    (target.parent / f".c.bin{TEMP_SUFFIX}").write_bytes(b"half")  # what a killed run leaves
    assert remove_temp_files(tmp_path) == 1 and [p.name for p in target.parent.iterdir()] == ["b.bin"]


def test_npz_is_loadable_without_pickles_and_clock_independent(tmp_path, monkeypatch):
    arrays = {"x": np.arange(6.0).reshape(2, 3), "s": np.array(["ab", ""], dtype="<U8"), "t": np.asarray("tok")}
    monkeypatch.setattr(time, "time", lambda: 1.0e9)
    first = npz_bytes(arrays)
    monkeypatch.setattr(time, "time", lambda: 1.5e9)  # a clock read would change the zip entry dates
    assert npz_bytes(arrays) == first
    path = tmp_path / "t.npz"
    path.write_bytes(first)
    with np.load(path, allow_pickle=False) as z:
        assert list(z.keys()) == ["x", "s", "t"]
        np.testing.assert_array_equal(z["x"], arrays["x"])
        assert z["s"].tolist() == ["ab", ""] and str(z["t"]) == "tok"


def test_json_rounds_floats_and_sorts_keys():
    text = json_bytes({"b": 1.23456789, "a": [np.float32(0.1), -0.0, np.int64(3), np.bool_(True)]})
    assert text == json.dumps({"a": [0.1, 0.0, 3, True], "b": 1.234568}, indent=1, sort_keys=True).encode() + b"\n"

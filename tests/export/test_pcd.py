"""Radar pcd files round-trip through the official nuScenes devkit reader, with and without its default filters."""
from __future__ import annotations

import struct

import numpy as np
import pytest
from nuscenes.utils.data_classes import RadarPointCloud

from simradar.export.pcd import PCD_DTYPE, PcdError, decode_pcd, encode_pcd

FIELD_NAMES = [n for n in PCD_DTYPE.names]


def _points(n: int, rng: np.random.Generator) -> np.ndarray:
    pts = np.zeros(n, dtype=PCD_DTYPE)
    for name in FIELD_NAMES:
        if PCD_DTYPE[name].kind == "f":
            pts[name] = rng.uniform(-50, 50, n).astype(np.float32)
    pts["z"] = 0.0
    pts["dyn_prop"] = np.arange(n) % 8
    pts["id"] = np.arange(n)
    pts["is_quality_valid"] = 1
    pts["ambig_state"] = np.arange(n) % 5
    pts["invalid_state"] = np.where(np.arange(n) % 3 == 0, 1, 0)
    pts["pdh0"] = 1
    for name in ("x_rms", "y_rms", "vx_rms", "vy_rms"):
        pts[name] = rng.integers(0, 30, n)
    return pts


@pytest.fixture
def devkit_filters():
    yield RadarPointCloud
    RadarPointCloud.default_filters()


def test_header_and_record_layout(tmp_path):
    pts = _points(3, np.random.default_rng(0))
    data = encode_pcd(pts)
    lines = data.split(b"\n")
    assert len(data) == len(b"\n".join(lines[:11])) + 1 + 3 * 43 + 1  # 11 header lines, 43-byte records, 1 byte
    assert lines[1] == b"VERSION 0.7" and lines[10] == b"DATA binary"
    assert lines[6] == b"WIDTH 3" and lines[9] == b"POINTS 3"
    body = data[len(b"\n".join(lines[:11])) + 1:]
    first = struct.unpack("<fffbhfffffbbbbbbbb", body[:43])
    assert first[0] == pytest.approx(float(pts["x"][0])) and first[4] == 0 and first[3] == 0


def test_round_trip_without_filters(tmp_path, devkit_filters):
    pts = _points(40, np.random.default_rng(1))
    path = tmp_path / "sweep.pcd"
    path.write_bytes(encode_pcd(pts))
    devkit_filters.disable_filters()
    cloud = RadarPointCloud.from_file(str(path))
    assert cloud.points.shape == (18, 40)
    for row, name in enumerate(FIELD_NAMES):
        np.testing.assert_array_equal(cloud.points[row], pts[name].astype(np.float64))
    np.testing.assert_array_equal(decode_pcd(path.read_bytes()), pts)


def test_round_trip_with_default_filters(tmp_path, devkit_filters):
    pts = _points(40, np.random.default_rng(2))
    path = tmp_path / "sweep.pcd"
    path.write_bytes(encode_pcd(pts))
    devkit_filters.default_filters()
    cloud = RadarPointCloud.from_file(str(path))
    keep = (pts["invalid_state"] == 0) & (pts["dyn_prop"] < 7) & (pts["ambig_state"] == 3)
    assert keep.sum() > 0
    np.testing.assert_array_equal(cloud.points[0], pts["x"][keep].astype(np.float64))
    np.testing.assert_array_equal(cloud.points[4], pts["id"][keep])


def test_empty_sweep_is_one_nan_point(tmp_path, devkit_filters):
    path = tmp_path / "empty.pcd"
    path.write_bytes(encode_pcd(np.zeros(0, dtype=PCD_DTYPE)))
    assert b"POINTS 1" in path.read_bytes()
    for filters in (devkit_filters.disable_filters, devkit_filters.default_filters):
        filters()
        assert RadarPointCloud.from_file(str(path)).points.shape == (18, 0)
    assert len(decode_pcd(path.read_bytes())) == 0


def test_wrong_fields_are_rejected():
    with pytest.raises(PcdError, match="fields"):
        encode_pcd(np.zeros(2, dtype=[("x", "<f4"), ("y", "<f4")]))

"""Radar pcd files round-trip through the official nuScenes devkit reader, with and without its default filters."""
from __future__ import annotations

import struct
from pathlib import Path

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


REAL_RADAR_DIR = Path(__file__).resolve().parents[3] / "shared" / "reference" / "real-nuscenes" / "radar"
REAL_FILES = sorted(REAL_RADAR_DIR.glob("*.pcd"))
needs_real = pytest.mark.skipif(not REAL_FILES, reason=f"real nuScenes radar files not at {REAL_RADAR_DIR}")


def _header_lines(data: bytes) -> list[bytes]:
    return data.split(b"\n")[:11]


def test_header_and_record_layout(tmp_path):
    pts = _points(3, np.random.default_rng(0))
    data = encode_pcd(pts)
    lines = _header_lines(data)
    header_bytes = len(b"\n".join(lines)) + 1
    assert len(data) == 4096 + 3 * 43  # the real files' size rule
    assert lines[1] == b"VERSION 0.7" and lines[10] == b"DATA binary"
    assert lines[6] == b"WIDTH 3" and lines[9] == b"POINTS 3"
    body = data[header_bytes:]
    first = struct.unpack("<fffbhfffffbbbbbbbb", body[:43])
    assert first[0] == pytest.approx(float(pts["x"][0])) and first[4] == 0 and first[3] == 0
    assert body[3 * 43:] == bytes(4096 - header_bytes)  # zero padding after the records


@needs_real
@pytest.mark.parametrize("n_points", [0, 1, 125])
def test_sim_file_has_the_real_layout(n_points):
    real = REAL_FILES[0].read_bytes()
    real_lines = _header_lines(real)
    real_n = int(real_lines[9].split()[1])
    assert len(real) == 4096 + 43 * real_n  # the rule itself, on a real file
    sim = encode_pcd(_points(n_points, np.random.default_rng(3)))
    sim_n = max(n_points, 1)  # an empty sweep is one NaN point, as in real files
    assert len(sim) == 4096 + 43 * sim_n
    sim_lines = _header_lines(sim)
    for k, (a, b) in enumerate(zip(sim_lines, real_lines, strict=True)):
        if k in (6, 9):  # WIDTH, POINTS: the counts
            assert a.split()[0] == b.split()[0] and int(a.split()[1]) == sim_n
        else:
            assert a == b
    header = len(b"\n".join(sim_lines)) + 1
    assert sim[header + 43 * sim_n:] == bytes(len(sim) - header - 43 * sim_n)


@needs_real
@pytest.mark.parametrize("path", REAL_FILES, ids=lambda p: p.name.split("__")[1])
def test_real_files_read_identically_by_project_and_devkit(path, devkit_filters):
    from star_vlm.data.pcd import read_radar_pcd

    devkit_filters.disable_filters()
    cloud = RadarPointCloud.from_file(str(path)).points  # (18, N) float64
    ours, rows = read_radar_pcd(path, "all")
    assert cloud.shape[1] > 0
    np.testing.assert_array_equal(ours, cloud.T)
    np.testing.assert_array_equal(rows, np.arange(cloud.shape[1]))
    # the raw count from the file size equals what both readers decoded
    assert (path.stat().st_size - 4096) / 43 == cloud.shape[1]
    devkit_filters.default_filters()
    np.testing.assert_array_equal(read_radar_pcd(path, "default")[0], RadarPointCloud.from_file(str(path)).points.T)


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

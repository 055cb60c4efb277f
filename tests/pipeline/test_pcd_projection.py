"""The fast pcd reader equals the devkit's reader; the projection equals the devkit's map_pointcloud_to_image."""
import contextlib
import io
from pathlib import Path

import numpy as np
import pytest
from nuscenes.nuscenes import NuScenes
from nuscenes.utils.data_classes import RadarPointCloud

import tinyroot
from star_vlm.config import BenchConfig
from star_vlm.data.loader import iter_keyframes
from star_vlm.data.pcd import RADAR_FILTERS, read_radar_pcd
from star_vlm.data.records import KeyframeRecord
from star_vlm.errors import StarVLMError
from devkit_checks import assert_projection_matches_devkit


def open_devkit(root: Path, version: str) -> NuScenes:
    with contextlib.redirect_stdout(io.StringIO()):
        return NuScenes(version=version, dataroot=str(root), verbose=False)


def _devkit_read(path, name):
    inv, dyn, amb = RADAR_FILTERS[name]
    return RadarPointCloud.from_file(str(path), list(inv), list(dyn), list(amb)).points.T


@pytest.mark.parametrize("name", list(RADAR_FILTERS))
def test_reader_equals_devkit(tiny_root, name):
    for path in sorted((tiny_root / "samples" / "RADAR_FRONT").glob("*.pcd")):
        points, rows = read_radar_pcd(path, name)
        np.testing.assert_array_equal(points, _devkit_read(path, name))
        everything, all_rows = read_radar_pcd(path, "all")
        assert all_rows.tolist() == list(range(len(everything)))
        np.testing.assert_array_equal(everything[rows], points)


def test_filters_keep_the_expected_rows(tiny_root):
    path = next((tiny_root / "samples" / "RADAR_FRONT").glob("*.pcd"))
    assert read_radar_pcd(path, "default")[1].tolist() == [0, 1, 2, 3]
    assert read_radar_pcd(path, "all")[1].tolist() == [0, 1, 2, 3, 4, 5]
    assert read_radar_pcd(path, "moving")[1].tolist() == [0, 2]


def test_empty_sweep_nan_point_reads_as_empty(tmp_path):
    nan_row = np.array([[np.nan, np.nan, 0, np.nan, np.nan, 0, 3]])
    path = tmp_path / "empty.pcd"
    path.write_bytes(tinyroot.pcd_bytes(nan_row))
    points, rows = read_radar_pcd(path)
    assert points.shape == (0, 18) and rows.shape == (0,)
    assert RadarPointCloud.from_file(str(path)).points.shape[1] == 0


def test_truncated_pcd_and_nan_point_name_the_file(tmp_path):
    good = tinyroot.pcd_bytes(tinyroot.RADAR_POINTS)
    cut = tmp_path / "cut.pcd"
    cut.write_bytes(good[:-60])
    with pytest.raises(StarVLMError, match=r"cut\.pcd: truncated"):
        read_radar_pcd(cut)
    rows = tinyroot.RADAR_POINTS.copy()
    rows[2, 3] = np.nan  # vx of the third point
    bad = tmp_path / "nan.pcd"
    bad.write_bytes(tinyroot.pcd_bytes(rows))
    with pytest.raises(StarVLMError, match=r"nan\.pcd: field 'vx' is not finite in pcd row 2"):
        read_radar_pcd(bad)


def test_projection_equals_devkit_on_every_tiny_keyframe(tiny_root):
    nusc = open_devkit(tiny_root, tinyroot.VERSION)
    cfg = BenchConfig.model_validate({"frames": {"count": 1}})
    records = [r for r in iter_keyframes(nusc, cfg) if isinstance(r, KeyframeRecord)]
    assert len(records) == 3
    assert_projection_matches_devkit(nusc, records)


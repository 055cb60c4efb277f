"""`star_vlm.data.lidar`: LIDAR_TOP sweeps read through the tables and projected into the keyframe camera, against
hand computations on a hand-built dataroot (tests/filters/lidar_root.py), and the real scene-0061 file format."""
from pathlib import Path

import numpy as np
import pytest

import lidar_root
import tinyroot
from star_vlm.config import BenchConfig
from star_vlm.data.batch_loader import load_batch
from star_vlm.data import lidar as lidar_module
from star_vlm.data.lidar import LidarSource, read_lidar_bin
from star_vlm.data.loader import ordered_samples
from star_vlm.data.tables import open_nuscenes
from star_vlm.errors import StarVLMError

REAL = Path("/work/shared/reference/real-nuscenes/scene-0061-keyframe/"
            "n015-2018-07-24-11-22-45+0800__LIDAR_TOP__1532402927647951.pcd.bin")


@pytest.fixture(scope="module")
def loaded(tmp_path_factory):
    root = lidar_root.build(tmp_path_factory.mktemp("lidar") / "root")
    nusc = open_nuscenes(root, tinyroot.VERSION)
    cfg = BenchConfig.model_validate({"frames": {"count": 1}})
    batch, skipped = load_batch(nusc, ordered_samples(nusc), cfg)
    assert not skipped and len(batch) == 3
    return LidarSource(nusc), batch


def test_keyframe_sweep_lands_where_the_camera_sees_it(loaded):
    source, batch = loaded
    lidar = source.project(batch, sweeps=1)
    assert lidar.has_lidar.tolist() == [True, True, True]
    u, v, depth = lidar_root.camera_pixel(lidar_root.STATIC_EGO_M)
    assert depth == pytest.approx(20.0)
    for b in range(3):
        rows = np.flatnonzero(lidar.keyframe == b)
        assert len(rows) == 2  # the point behind the camera is dropped
        assert lidar.uv_px[rows[0]] == pytest.approx([u, v], abs=1e-3)  # float32 file coordinates
        assert lidar.depth_m[rows[0]] == pytest.approx(depth, abs=1e-4)
        assert lidar.height_ego_m[rows[0]] == pytest.approx(lidar_root.STATIC_EGO_M[2], abs=1e-4)


def test_earlier_sweep_static_points_agree_and_moving_ones_are_carried(loaded):
    source, batch = loaded
    still, moved = source.project(batch, sweeps=2), source.project(batch, sweeps=2, move_with_boxes=True)
    b = 1  # keyframe 1: its own sweep (static, car) then the one 50 ms before (static, car)
    rows = np.flatnonzero(still.keyframe == b)
    assert len(rows) == 4
    static_key, car_key, static_old, car_old = rows
    assert still.uv_px[static_old] == pytest.approx(still.uv_px[static_key], abs=1e-3)  # same world point
    # the car drives 12 m/s along the ego heading, the camera looks along it: 0.6 m nearer 50 ms earlier
    assert still.depth_m[car_key] - still.depth_m[car_old] == pytest.approx(12.0 * 0.05, abs=1e-3)
    rows = np.flatnonzero(moved.keyframe == b)
    assert moved.depth_m[rows[3]] == pytest.approx(moved.depth_m[rows[1]], abs=1e-3)  # carried to camera time
    assert moved.uv_px[rows[2]] == pytest.approx(still.uv_px[static_old], abs=1e-6)  # static: not moved
    # the chain stops at the first sweep: keyframe 0 has 2 sweeps; keyframe 2 reaches 5 (2 points in front each)
    assert (still.keyframe == 0).sum() == 4 and (source.project(batch, sweeps=5).keyframe == 2).sum() == 10
    assert (source.project(batch, sweeps=20).keyframe == 0).sum() == 4


def test_lidar_bin_reader_checks_the_size(tmp_path):
    path = tmp_path / "bad.pcd.bin"
    np.zeros(7, "<f4").tofile(path)
    with pytest.raises(StarVLMError, match="bad.pcd.bin: 28 bytes is not a whole number of 5-float32"):
        read_lidar_bin(path)


@pytest.mark.skipif(not REAL.is_file(), reason="real nuScenes reference file not present")
def test_real_scene_0061_sweep_reads_as_five_columns():
    points = read_lidar_bin(REAL)
    assert points.shape == (34688, 5)
    assert set(np.unique(points[:, 4]).astype(int)) == set(range(32))  # HDL-32E ring index


@pytest.mark.parametrize("reach_m", [0.0, 8.0])
def test_the_sweep_pre_cull_keeps_every_point_the_exact_view_test_keeps(reach_m):
    rng = np.random.default_rng(11)
    raw = np.column_stack([rng.uniform(-80, 80, (50000, 3)), rng.uniform(0, 1, (50000, 2))]).astype(np.float32)
    raw[:, 2] /= 8.0
    yaw = 0.7
    cam_from_lidar = np.array([[-np.sin(yaw), np.cos(yaw), 0.0, 0.3], [0.0, 0.0, -1.0, 1.2],
                               [np.cos(yaw), np.sin(yaw), 0.0, -0.5], [0.0, 0.0, 0.0, 1.0]], dtype=np.float32)
    intrinsic = np.array([[1266.4, 0.0, 816.3], [0.0, 1266.4, 491.5], [0.0, 0.0, 1.0]], dtype=np.float32)
    kept = lidar_module._near_view(raw, cam_from_lidar, intrinsic, 1600.0, 900.0, reach_m)
    cam = lidar_module._transform(cam_from_lidar, raw[:, :3])
    if reach_m:
        want = lidar_module._in_frustum(cam, intrinsic, 1600.0, 900.0, reach_m)
    else:
        front = cam[:, 2] > lidar_module.MIN_DEPTH_M
        u = (cam[:, 0] * intrinsic[0, 0] + cam[:, 2] * intrinsic[0, 2]) / np.where(front, cam[:, 2], 1.0)
        v = (cam[:, 1] * intrinsic[1, 1] + cam[:, 2] * intrinsic[1, 2]) / np.where(front, cam[:, 2], 1.0)
        want = front & (u >= 0) & (u < 1600.0) & (v >= 0) & (v < 900.0)
    rows = {r.tobytes() for r in kept}
    assert all(r.tobytes() in rows for r in raw[want]) and want.sum() > 1000
    assert len(kept) < 0.5 * len(raw)  # the points behind and beside the camera are gone
    np.testing.assert_array_equal(lidar_module._transform(cam_from_lidar, kept[:, :3]),
                                  cam[np.isin([r.tobytes() for r in raw], list(rows))])  # the same bits

"""The lidar against the camera's exact depth map where both see the same surface, and the `.pcd.bin` through the
nuScenes devkit's own reader."""
from __future__ import annotations

import numpy as np
import pytest
from nuscenes.utils.data_classes import LidarPointCloud

import lidar_scenes as ls
from simradar.camera.render import render_frame
from simradar.config import DEFAULT_CONFIG, load_sim_config
from simradar.export.pcd_bin import decode_pcd_bin, encode_pcd_bin
from simradar.lidar.model import simulate_sweep
from simradar.world import KIND_GROUND, KIND_NO_RETURN
from typedyaml import ConfigError, validate

CONFIG = load_sim_config(DEFAULT_CONFIG)


def test_lidar_ranges_agree_with_the_camera_depth_map_on_shared_surfaces():
    cars = ls.boxes([dict(id="car0", center=(9.0, -1.0, 0.65), size=(1.8, 4.5, 1.3), yaw=0.2),
                     dict(id="car1", center=(14.0, 3.0, 0.95), size=(1.9, 4.8, 1.9), yaw=-0.4),
                     dict(id="truck", center=(18.0, -4.0, 1.8), size=(2.5, 3.0, 3.6))])
    snap = ls.snapshot(vehicles=cars, scenery=ls.room())
    index = {b: i + 1 for i, b in enumerate(snap.all_boxes.ids)}
    camera = CONFIG.rig.camera
    frame = render_frame(snap, camera, np.random.default_rng(0), index)
    lidar = ls.quiet(CONFIG.rig.lidar)
    sweep = simulate_sweep(snap, lidar, np.random.default_rng(0))
    rot, origin = ls.lidar_to_ego(lidar)
    ego_xyz = sweep.points[:, :3].astype(float) @ rot.T + origin
    cam = camera.extrinsic
    cam_xyz = (ego_xyz - cam.translation_m) @ cam.rotation  # ego -> camera: R^T (p - t)
    k = camera.intrinsic
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.floor(k[0, 0] * cam_xyz[:, 0] / cam_xyz[:, 2] + k[0, 2] + 0.5)
        v = np.floor(k[1, 1] * cam_xyz[:, 1] / cam_xyz[:, 2] + k[1, 2] + 0.5)
    inside = (cam_xyz[:, 2] > 1.0) & (u >= 0) & (u < camera.width_px) & (v >= 0) & (v < camera.height_px)
    inside &= sweep.kind != KIND_NO_RETURN
    ui, vi = u[inside].astype(int), v[inside].astype(int)
    # The same surface: a box point whose pixel belongs to its box, or a ground point on a ground pixel.
    want = np.where(sweep.body[inside] >= 0, sweep.body[inside] + 1, 0)
    same = frame.instance[vi, ui] == want
    same &= ((sweep.kind[inside] == KIND_GROUND) | (sweep.body[inside] >= 0)) & (frame.depth_m[vi, ui] > 0)
    depth_map = frame.depth_m[vi, ui].astype(float)[same]
    depth_lidar = cam_xyz[inside, 2][same]
    assert same.sum() > 2000 and np.isin(want[same], [1, 2, 3]).sum() > 300  # ground, walls and the cars
    error = depth_lidar - depth_map
    assert np.median(np.abs(error)) < 0.005
    # The lidar point is not at the pixel centre: on a slanted surface (the ground, a roof seen at grazing angle)
    # the depth changes across a pixel, so every point must lie within the depths of its 3 x 3 pixels (same body).
    rows = np.clip(vi[same][:, None] + np.repeat([-1, 0, 1], 3)[None], 0, camera.height_px - 1)
    cols = np.clip(ui[same][:, None] + np.tile([-1, 0, 1], 3)[None], 0, camera.width_px - 1)
    near = frame.depth_m[rows, cols].astype(float)
    mine = (frame.instance[rows, cols] == want[same][:, None]) & (near > 0)
    lo = np.where(mine, near, np.inf).min(axis=1)
    hi = np.where(mine, near, -np.inf).max(axis=1)
    outside = np.maximum(lo - depth_lidar, depth_lidar - hi)
    assert np.mean(outside > 0.01) < 0.005, np.sort(outside)[-10:]


def test_pcd_bin_round_trip_through_the_devkit(tmp_path):
    sweep = simulate_sweep(ls.snapshot(scenery=ls.room()), CONFIG.rig.lidar, np.random.default_rng(0))
    path = tmp_path / "sweep.pcd.bin"
    path.write_bytes(encode_pcd_bin(sweep.points))
    assert path.stat().st_size == 20 * len(sweep)  # 5 float32 per point, no header
    cloud = LidarPointCloud.from_file(str(path))  # (4, N): x, y, z, intensity (the devkit drops the ring)
    np.testing.assert_array_equal(cloud.points, sweep.points[:, :4].T)
    np.testing.assert_array_equal(decode_pcd_bin(path.read_bytes()), sweep.points)
    with pytest.raises(ValueError, match="multiple of 20"):
        decode_pcd_bin(b"\0" * 21)
    with pytest.raises(ValueError, match=r"\(N, 5\)"):
        encode_pcd_bin(np.zeros((3, 4), np.float32))


def test_lidar_config_rejects_impossible_values():
    from simradar.lidar.config import LidarConfig

    with pytest.raises(ConfigError, match="rotation_ego_wxyz must be a unit quaternion"):
        validate(LidarConfig, {"rotation_ego_wxyz": [1.0, 1.0, 0.0, 0.0]}, "rig.yaml")
    with pytest.raises(ConfigError, match="elevation_min_deg"):
        validate(LidarConfig, {"elevation_min_deg": 20.0, "elevation_max_deg": 10.0}, "rig.yaml")
    with pytest.raises(ConfigError, match="unknown key 'beam_count'"):
        validate(LidarConfig, {"beam_count": 32}, "rig.yaml")

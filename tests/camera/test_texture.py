"""The ground grain is anchored to the world: a ground point keeps its grain value when the ego moves."""
import numpy as np

from simradar.camera.config import CameraConfig
from simradar.camera.pinhole import project_global_points
from simradar.camera.texture import add_ground_grain, ground_grain
from simradar.world import EgoState


def _grain_image(ego: EgoState, camera: CameraConfig) -> np.ndarray:
    rgb = np.full((camera.height_px, camera.width_px, 3), 128, np.uint8)
    add_ground_grain(rgb, ego, camera)
    return rgb[..., 0].astype(float)


def test_grain_moves_with_the_world_not_the_camera():
    camera = CameraConfig()
    ego0 = EgoState(0, np.array([1234.5, -20.0, 0.0]), 0.3, np.zeros(3), 0.0)
    ego1 = EgoState(1, ego0.position_global_m + 1.1 * np.array([np.cos(0.3), np.sin(0.3), 0.0]), 0.3, np.zeros(3), 0.0)
    img0, img1 = _grain_image(ego0, camera), _grain_image(ego1, camera)
    # Ground points 8-20 m ahead of ego0, seen in both frames.
    ahead = np.linspace(8.0, 20.0, 40)
    lateral = np.linspace(-3.0, 3.0, 40)
    xe, ye = np.meshgrid(ahead, lateral)
    pts_ego = np.stack([xe.ravel(), ye.ravel(), np.zeros(xe.size)], axis=-1)
    pts_global = ego0.pose.apply(pts_ego)
    uv0, _ = project_global_points(pts_global, ego0, camera)
    uv1, _ = project_global_points(pts_global, ego1, camera)
    v0 = img0[np.rint(uv0[:, 1]).astype(int), np.rint(uv0[:, 0]).astype(int)]
    v1 = img1[np.rint(uv1[:, 1]).astype(int), np.rint(uv1[:, 0]).astype(int)]
    assert np.std(v0) > 2.0  # there is grain
    assert np.corrcoef(v0, v1)[0, 1] > 0.8  # and it stayed on the ground points
    shuffled = np.roll(v1, 7)
    assert abs(np.corrcoef(v0, shuffled)[0, 1]) < 0.4


def test_no_grain_above_the_horizon():
    camera = CameraConfig()
    grain = ground_grain(camera)
    assert grain.row0 > camera.cy_px
    img = _grain_image(EgoState(0, np.zeros(3), 0.0, np.zeros(3), 0.0), camera)
    assert np.all(img[: grain.row0] == 128)

"""The ground grain is anchored to the world: the grain at a ground point's pixel is the tile texel under that
point (global frame), whatever the ego pose."""
import numpy as np
import pytest

from simradar.camera import texture
from simradar.camera.config import CameraConfig
from simradar.camera.pinhole import project_global_points
from simradar.world import EgoState


def _grain_at_ground_points(ego: EgoState, camera: CameraConfig):
    """(grain in DN at the pixels of ground points 8-30 m ahead, tile texel value under each point)."""
    grain = texture.ground_grain(camera)
    offset = texture.grain_offset_dn(ego, camera)
    xs, ys = np.meshgrid(np.linspace(8.0, 30.0, 40), np.linspace(-4.0, 4.0, 40))
    points_global = ego.pose.apply(np.stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)], axis=-1))
    uv, _ = project_global_points(points_global, ego, camera)
    u, v = np.rint(uv[:, 0]).astype(int), np.rint(uv[:, 1]).astype(int)
    ok = (v >= grain.row0) & (v < camera.height_px) & (u >= 0) & (u < camera.width_px)
    texel = np.floor(points_global[ok, :2] / texture.TEXEL_M).astype(int) % texture.TILE_TEXELS
    return offset[v[ok] - grain.row0, u[ok]], grain.tile[texel[:, 1], texel[:, 0]], grain.tile[texel[:, 0], texel[:, 1]]


@pytest.mark.parametrize("x_m, yaw_rad", [(10.0, 0.0), (12.0, 0.2), (1234.5, -2.0)])
def test_grain_is_the_tile_texel_under_each_ground_point(x_m, yaw_rad):
    ego = EgoState(0, np.array([x_m, 5.0, 0.0]), yaw_rad, np.zeros(3), 0.0)
    observed, under_point, transposed = _grain_at_ground_points(ego, CameraConfig())
    assert np.std(observed) > 2.0
    assert np.corrcoef(observed, under_point)[0, 1] > 0.6  # pixel rounding and bilinear sampling blur it a little
    assert abs(np.corrcoef(observed, transposed)[0, 1]) < 0.2  # a wrongly anchored texture would not match


def test_no_grain_above_the_horizon():
    camera = CameraConfig()
    grain = texture.ground_grain(camera)
    assert grain.row0 > camera.cy_px
    rgb = np.full((camera.height_px, camera.width_px, 3), 128, np.uint8)
    texture.add_ground_grain(rgb, EgoState(0, np.zeros(3), 0.0, np.zeros(3), 0.0), camera)
    assert np.all(rgb[: grain.row0] == 128)

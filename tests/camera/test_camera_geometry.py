"""Pinhole helpers: round trips and closed-form frame changes."""
import numpy as np
import pytest

from camera_scenes import ego
from simradar.camera.config import CameraConfig
from simradar.camera.pinhole import (
    camera_from_global,
    clip_polygon_near,
    pixels_to_rays,
    plane_inverse_depth,
    project_global_points,
)
from simradar.geometry import project_to_pixels


def test_pixel_ray_pixel_round_trip():
    cam = CameraConfig()
    rng = np.random.default_rng(3)
    uv = rng.uniform([0, 0], [cam.width_px - 1, cam.height_px - 1], (200, 2))
    depth = rng.uniform(0.5, 300.0, 200)
    points = pixels_to_rays(uv, cam.intrinsic) * depth[:, None]
    uv_back, depth_back = project_to_pixels(points, cam.intrinsic)
    np.testing.assert_allclose(uv_back, uv, atol=1e-9)
    np.testing.assert_allclose(depth_back, depth, rtol=1e-12)


def test_pixel_ray_pixel_round_trip_through_global_frame():
    cam = CameraConfig(rotation_ego_ypr_deg=(4.0, -2.0, 1.0))
    e = ego(yaw_rad=2.1, position_m=(120.0, -40.0, 0.0))
    rng = np.random.default_rng(4)
    uv = rng.uniform([0, 0], [cam.width_px - 1, cam.height_px - 1], (100, 2))
    depth = rng.uniform(1.0, 100.0, 100)
    points_global = camera_from_global(e, cam).inverse().apply(pixels_to_rays(uv, cam.intrinsic) * depth[:, None])
    uv_back, depth_back = project_global_points(points_global, e, cam)
    np.testing.assert_allclose(uv_back, uv, atol=1e-8)
    np.testing.assert_allclose(depth_back, depth, rtol=1e-10)


def test_camera_from_global_closed_form_for_level_forward_camera():
    # Ego at (10, 5) heading north (yaw 90 deg): a point 20 m north of the camera is straight ahead at depth 20.
    cam = CameraConfig()
    e = ego(yaw_rad=np.pi / 2, position_m=(10.0, 5.0, 0.0))
    tx, ty, tz = cam.translation_ego_m
    camera_global = np.array([10.0 - ty, 5.0 + tx, tz])  # ego x -> global y, ego y -> global -x
    uv, depth = project_global_points(camera_global + [[0.0, 20.0, 0.0], [-2.0, 20.0, 1.0]], e, cam)
    np.testing.assert_allclose(depth, [20.0, 20.0])
    np.testing.assert_allclose(uv[0], [cam.cx_px, cam.cy_px], atol=1e-9)
    # 2 m west = 2 m to the right of a north-facing camera... west is left: u decreases; 1 m up: v decreases.
    np.testing.assert_allclose(uv[1], [cam.cx_px - cam.fx_px * 2 / 20, cam.cy_px - cam.fy_px * 1 / 20], atol=1e-9)


def test_points_behind_camera_give_nan_pixels():
    cam = CameraConfig()
    uv, depth = project_global_points(np.array([[-5.0, 0.0, 1.5]]), ego(), cam)
    assert depth[0] < 0 and np.all(np.isnan(uv))


def test_plane_inverse_depth_closed_form():
    cam = CameraConfig()
    # Plane z = 8 (perpendicular to the optical axis): 1 / z = 1 / 8 everywhere.
    a, b, c = plane_inverse_depth(np.array([[0.0, 0.0, -1.0]]), np.array([-8.0]), cam.intrinsic)[0]
    assert a == pytest.approx(0.0) and b == pytest.approx(0.0) and c == pytest.approx(1 / 8)


def test_clip_polygon_near_keeps_front_part():
    square = np.array([[-1.0, 0.0, -2.0], [1.0, 0.0, -2.0], [1.0, 0.0, 4.0], [-1.0, 0.0, 4.0]])
    clipped = clip_polygon_near(square, 0.1)
    assert clipped[:, 2].min() == pytest.approx(0.1)
    assert len(clipped) == 4
    # Area of the kept part: width 2 times depth 4 - 0.1.
    x, z = clipped[:, 0], clipped[:, 2]
    area = 0.5 * abs(np.sum(x * np.roll(z, -1) - np.roll(x, -1) * z))
    assert area == pytest.approx(2 * 3.9)
    assert len(clip_polygon_near(square - [0, 0, 10], 0.1)) == 0

"""Radar and annotation labels against closed-form answers."""
import numpy as np
import pytest

from star_vlm.data.pcd import COL
from star_vlm.labels import (
    MOVING,
    STATIC,
    UNKNOWN,
    anno_motion,
    ego_speed_mps,
    motion_from_dyn_prop,
    query_points_global_m,
    radar_labels,
    radial_velocity_camera_mps,
    radial_velocity_radar_mps,
)


def test_radial_velocity_of_target_on_bearing_theta_is_v_cos_theta():
    theta = np.deg2rad([0.0, 30.0, -60.0, 90.0])
    r = 20.0
    xy = np.stack([r * np.cos(theta), r * np.sin(theta)], axis=1)
    v = -5.0  # relative velocity along radar x (closing)
    vxy = np.stack([np.full(4, v), np.zeros(4)], axis=1)
    np.testing.assert_allclose(radial_velocity_radar_mps(xy, vxy), v * np.cos(theta), atol=1e-12)


def test_radial_velocity_formula_on_numbers():
    xy = np.array([[3.0, 4.0]])
    vxy = np.array([[1.0, 2.0]])
    assert radial_velocity_radar_mps(xy, vxy)[0] == pytest.approx((3 * 1 + 4 * 2) / 5)


def test_dyn_prop_mapping():
    codes = motion_from_dyn_prop(np.arange(8, dtype=float))
    assert codes.tolist() == [MOVING, STATIC, MOVING, STATIC, UNKNOWN, STATIC, MOVING, STATIC]


def test_radar_labels_columns():
    row = np.zeros((1, 18))
    row[0, [COL["x"], COL["y"], COL["vx"], COL["vy"], COL["dyn_prop"]]] = [6.0, 8.0, 3.0, 0.0, 2]
    lab = radar_labels(row)
    assert lab.distance_m[0] == pytest.approx(10.0)
    assert lab.radial_velocity_mps[0] == pytest.approx(1.8)
    assert lab.motion[0] == MOVING


def test_anno_motion_attribute_wins_then_speed():
    attrs = (("vehicle.moving",), ("vehicle.parked",), ("vehicle.stopped",), ("cycle.with_rider",), (), ())
    vel = np.array([[0, 0, 0], [5, 0, 0], [0, 0, 0], [0.3, 0.3, 0], [1.0, 0, 0], [np.nan] * 3], dtype=float)
    assert anno_motion(attrs, vel, 0.5).tolist() == [MOVING, STATIC, STATIC, STATIC, MOVING, UNKNOWN]


def test_query_point_is_box_centre_at_height_above_bottom():
    q = query_points_global_m(np.array([[1.0, 2.0, 0.9]]), np.array([[2.0, 4.0, 1.8]]), 0.3)
    np.testing.assert_allclose(q, [[1.0, 2.0, 0.3]])


def test_anno_radial_velocity_relative_to_moving_camera():
    cam = np.array([0.0, 0.0, 1.5])
    pts = np.array([[10.0, 0.0, 1.5], [0.0, 10.0, 1.5], [10.0, 10.0, 1.5]])
    v_box = np.array([[2.0, 0.0, 0.0], [2.0, 0.0, 0.0], [np.nan, 0.0, 0.0]])
    v_cam = np.array([5.0, 0.0, 0.0])
    out = radial_velocity_camera_mps(pts, v_box, cam, v_cam)
    assert out[0] == pytest.approx(-3.0)  # ahead: closing at 3 m/s
    assert out[1] == pytest.approx(0.0)  # abeam: no radial component
    assert np.isnan(out[2])


def test_ego_speed():
    assert ego_speed_mps(np.array([3.0, 4.0, 0.0])) == pytest.approx(5.0)

"""Visibility truth against closed-form geometry: rigid carrying of points, depth test, projected box areas."""
from __future__ import annotations

import numpy as np
import pytest

from simradar.camera.config import CameraConfig
from simradar.export.schema import visibility_token
from simradar.export.visibility import (
    box_visible_fractions,
    carry_with_bodies,
    projected_box_areas_px,
    radar_points_visible,
    visible_in_depth,
)
from simradar.radar.config import RadarConfig
from simradar.world import KIND_CLUTTER, KIND_GHOST, KIND_SCENERY, KIND_VEHICLE, Boxes, EgoState

CAM = CameraConfig(width_px=400, height_px=300, fx_px=300.0, fy_px=300.0, cx_px=200.0, cy_px=150.0,
                   translation_ego_m=(0.0, 0.0, 1.0))


def ego(x: float = 0.0, yaw: float = 0.0, t: int = 0) -> EgoState:
    return EgoState(t, np.array([x, 0.0, 0.0]), yaw, np.zeros(3), 0.0)


def boxes(ids, centers, sizes, yaws) -> Boxes:
    n = len(ids)
    return Boxes(tuple(ids), ("vehicle.car",) * n, np.asarray(centers, float), np.asarray(sizes, float),
                 np.asarray(yaws, float), np.zeros((n, 3)), np.zeros(n), np.zeros((n, 3), np.uint8), np.zeros(n))


def test_carry_with_bodies_rotates_and_translates_rigidly():
    before = boxes(["a"], [[10.0, 0.0, 0.75]], [[2.0, 4.0, 1.5]], [0.0])
    after = boxes(["a"], [[20.0, 5.0, 0.75]], [[2.0, 4.0, 1.5]], [np.pi / 2])
    # Front bumper centre (+2 m along the length) ends up 2 m along +y from the new centre; scenery stays put.
    pts = np.array([[12.0, 0.0, 0.5], [3.0, 4.0, 1.0], [0.0, 0.0, 0.0]])
    moved, known = carry_with_bodies(pts, np.array(["a", "scenery/post/0001", "gone"]), before, after)
    np.testing.assert_allclose(moved[0], [20.0, 7.0, 0.5], atol=1e-12)
    np.testing.assert_allclose(moved[1:], pts[1:])
    assert known.tolist() == [True, True, True]
    moved, known = carry_with_bodies(pts[:1], np.array(["a"]), before, Boxes.empty())
    assert known.tolist() == [False]


def test_depth_test_against_a_wall():
    # A wall 20 m ahead fills the depth map; the camera looks along the ego x axis from 1 m height.
    depth = np.full((CAM.height_px, CAM.width_px), 20.0, np.float32)
    points = np.array([[20.0, 0.0, 1.0], [20.3, 0.0, 1.0], [25.0, 0.0, 1.0], [10.0, 1.0, 1.5],
                       [-5.0, 0.0, 1.0], [20.0, 100.0, 1.0]])
    vis = visible_in_depth(points, ego(), CAM, depth, tol_m=0.25, tol_rel=0.01)  # tolerance 0.45 m at 20 m
    assert vis.tolist() == [True, True, False, True, False, False]  # on, within tol, hidden, in front, behind, outside
    depth[:] = 0.0  # no surface anywhere: nothing hides the far point
    assert visible_in_depth(points[2:3], ego(), CAM, depth, 0.25, 0.01).tolist() == [True]


def test_radar_points_visible_moves_points_to_camera_time_and_drops_artefacts():
    radar = RadarConfig(translation_ego_m=(0.0, 0.0, 1.0), yaw_deg=0.0)
    depth = np.zeros((CAM.height_px, CAM.width_px), np.float32)
    depth[:, :] = 30.0
    # A car ahead at 15 m at the radar time is at 40 m at the camera time, beyond the 30 m wall: hidden then.
    at_radar = boxes(["car"], [[15.0, 0.0, 0.75]], [[2.0, 4.0, 1.5]], [0.0])
    at_camera = boxes(["car"], [[40.0, 0.0, 0.75]], [[2.0, 4.0, 1.5]], [0.0])
    pos = np.array([[13.0, 0.0, 0.0]] * 4)  # rear face of the car in the radar frame (radar at 1 m height)
    kind = np.array([KIND_VEHICLE, KIND_SCENERY, KIND_CLUTTER, KIND_GHOST], np.uint8)
    body = np.array(["car", "scenery/x", "", ""])
    vis = radar_points_visible(pos, kind, body, ego(), at_radar, ego(), at_camera, radar, CAM, depth, 0.25, 0.0)
    assert vis.tolist() == [False, True, False, False]
    vis = radar_points_visible(pos, kind, body, ego(), at_radar, ego(), at_radar, radar, CAM, depth, 0.25, 0.0)
    assert vis.tolist() == [True, True, False, False]


def test_projected_box_area_closed_form_and_visible_fraction():
    # Camera at the box's mid-height looking at its rear face: the hull is the rear face, w f / d by h f / d.
    w, l, h, dist = 2.0, 4.0, 2.0, 12.0
    box = boxes(["car"], [[dist + l / 2, 0.0, 1.0]], [[w, l, h]], [0.0])
    area = projected_box_areas_px(box, ego(), CAM)[0]
    assert area == pytest.approx((w * 300 / dist) * (h * 300 / dist), rel=1e-9)
    behind = boxes(["b"], [[-10.0, 0.0, 1.0]], [[w, l, h]], [0.0])
    assert projected_box_areas_px(behind, ego(), CAM)[0] == 0.0
    # Paint the left half of the rear face into the instance map: about half visible -> token '2'.
    instance = np.zeros((CAM.height_px, CAM.width_px), np.uint16)
    half_w, half_h = w * 300 / dist / 2, h * 300 / dist / 2
    instance[int(150 - half_h):int(150 + half_h), int(200 - half_w):200] = 7
    fraction = box_visible_fractions(box, np.array([7]), instance, ego(), CAM)[0]
    assert fraction == pytest.approx(0.5, abs=0.02)
    assert visibility_token(fraction) == "2" and visibility_token(0.95) == "4" and visibility_token(0.1) == "1"


def test_box_straddling_the_image_plane_is_clipped_not_inverted():
    # The camera sits inside a long box: the visible part is clipped at the near plane, area finite and positive.
    box = boxes(["truck"], [[5.0, 0.0, 1.0]], [[3.0, 12.0, 3.0]], [0.0])
    area = projected_box_areas_px(box, ego(), CAM)[0]
    assert np.isfinite(area) and area > CAM.width_px * CAM.height_px


def test_pixel_counts_count_each_value_including_absent_and_zero():
    from simradar.export.visibility import _pixel_counts

    rng = np.random.default_rng(2)
    instance_map = rng.choice(np.array([0, 3, 7, 65535], np.uint16), size=(37, 53), p=[0.7, 0.2, 0.05, 0.05])
    values = np.array([7, 1, 3, 65535, 0, 70000, 7])
    expected = [int(np.sum(instance_map == v)) for v in values]
    assert _pixel_counts(instance_map, values).tolist() == expected
    assert _pixel_counts(instance_map, np.zeros(0, np.int64)).tolist() == []
    assert _pixel_counts(np.zeros((0, 4), np.uint16), values).tolist() == [0] * len(values)

"""The paper's occlusion filter and the annotation IoU filter on hand-built cases with known answers."""
import numpy as np
import pytest

from star_vlm.filters import box_iou, iou_keep_mask, occlusion_keep_mask


@pytest.mark.parametrize("mode", ["nearest", "any"])
def test_far_point_10px_away_and_5m_deeper_is_removed(mode):
    uv = np.array([[500.0, 300.0], [510.0, 300.0]])
    depth = np.array([10.0, 15.0])
    assert occlusion_keep_mask(uv, depth, 30.0, 0.3, mode).tolist() == [True, False]


@pytest.mark.parametrize("mode", ["nearest", "any"])
def test_points_40px_apart_are_both_kept(mode):
    uv = np.array([[500.0, 300.0], [540.0, 300.0]])
    depth = np.array([10.0, 15.0])
    assert occlusion_keep_mask(uv, depth, 30.0, 0.3, mode).tolist() == [True, True]


def test_depth_margin_tau():
    uv = np.array([[0.0, 0.0], [5.0, 0.0]])
    assert occlusion_keep_mask(uv, np.array([10.0, 10.25]), 30.0, 0.3).tolist() == [True, True]  # 0.25 < tau
    assert occlusion_keep_mask(uv, np.array([10.0, 10.35]), 30.0, 0.3).tolist() == [True, False]


def test_radius_is_inclusive():
    uv = np.array([[0.0, 0.0], [30.0, 0.0]])
    assert occlusion_keep_mask(uv, np.array([5.0, 9.0]), 30.0, 0.3).tolist() == [True, False]


def test_nearest_differs_from_any():
    # Point 2's nearest neighbour (point 1, 5 px) is farther; a closer point 0 sits 20 px away.
    uv = np.array([[0.0, 0.0], [25.0, 0.0], [20.0, 0.0]])
    depth = np.array([5.0, 30.0, 20.0])
    assert occlusion_keep_mask(uv, depth, 30.0, 0.3, "nearest").tolist() == [True, False, True]
    assert occlusion_keep_mask(uv, depth, 30.0, 0.3, "any").tolist() == [True, False, False]


def test_duplicate_pixels_use_the_other_point():
    uv = np.array([[7.0, 7.0], [7.0, 7.0]])
    assert occlusion_keep_mask(uv, np.array([20.0, 10.0]), 30.0, 0.3).tolist() == [False, True]


def test_off_and_tiny_inputs():
    uv = np.array([[0.0, 0.0], [1.0, 0.0]])
    assert occlusion_keep_mask(uv, np.array([1.0, 9.0]), mode="off").all()
    assert occlusion_keep_mask(uv[:1], np.array([1.0])).tolist() == [True]
    assert occlusion_keep_mask(np.zeros((0, 2)), np.zeros(0)).shape == (0,)


def test_box_iou_closed_form():
    a = np.array([[0.0, 0.0, 10.0, 10.0]])
    b = np.array([[5.0, 0.0, 15.0, 10.0], [20.0, 20.0, 30.0, 30.0], [0.0, 0.0, 10.0, 10.0]])
    np.testing.assert_allclose(box_iou(a, b), [[50 / 150, 0.0, 1.0]])


def test_iou_filter_near_to_far_against_kept_boxes_only():
    boxes = np.array([
        [0, 0, 10, 10],    # nearest: kept
        [3, 0, 13, 10],    # IoU 7/13 with box 0: dropped
        [8, 0, 18, 10],    # IoU 2/18 with box 0, 5/15 = 0.333 with dropped box 1: kept (1 is not kept)
        [100, 0, 110, 10],  # alone: kept
    ], dtype=float)
    distance = np.array([10.0, 20.0, 30.0, 5.0])
    assert iou_keep_mask(boxes, distance, 0.3).tolist() == [True, False, True, True]


def test_iou_filter_order_is_by_distance_not_index():
    boxes = np.array([[0, 0, 10, 10], [1, 0, 11, 10]], dtype=float)
    assert iou_keep_mask(boxes, np.array([50.0, 10.0]), 0.3).tolist() == [False, True]

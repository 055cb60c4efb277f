"""Every registered radar filter on hand-built scenes whose answer is worked out by hand (tests/filters/hand_scene)."""
import numpy as np
import pytest

from hand_scene import batch, inputs, lidar_batch, pixel
from star_vlm.config import BenchConfig, BoxesParams, DopplerParams, LidarDepthParams, LidarNeighboursParams
from star_vlm.filters import FILTERS, apply_filter
from star_vlm.filters.boxes import boxes_keep
from star_vlm.filters.doppler import doppler_keep
from star_vlm.filters.lidar_rules import lidar_depth_keep, lidar_neighbours_keep

# One box, 4 m long along x, 2 m wide, 1.5 m high, standing on the ground 18..22 m ahead.
CAR = {"keyframe": 0, "centre": (20.0, 0.0, 0.75), "lwh": (4.0, 2.0, 1.5), "velocity": (10.0, 0.0, 0.0)}


def test_boxes_occludes_behind_a_box_the_point_is_not_on():
    pts = [{"keyframe": 0, "xyz": (40.0, 0.0, 0.5)},   # ray meets x = 18 at t = 0.45: 22 m behind the entry
           {"keyframe": 0, "xyz": (18.3, 0.0, 0.5)},   # on its own box (0.3 m into it)
           {"keyframe": 0, "xyz": (20.5, 0.0, 0.3)},   # 2.5 m into its own box: on it, never occluded by it
           {"keyframe": 0, "xyz": (40.0, 10.0, 0.5)},  # at x = 18..22 the ray is at y = 4.5..5.5: misses
           {"keyframe": 0, "xyz": (10.0, 0.0, 0.5)},   # in front of the box
           {"keyframe": 0, "xyz": (24.5, 0.0, 0.0)},   # past the box (+0.5 m footprint margin): 6.5 m behind entry
           {"keyframe": 0, "xyz": (23.5, 0.0, 0.0)},   # 1.0 m past the footprint margin, 5.5 m behind the entry
           {"keyframe": 1, "xyz": (40.0, 0.0, 0.5)}]   # same place, other keyframe: this box is not there
    keep = boxes_keep(inputs(batch(2, [CAR]), pts), BoxesParams(depth_margin_m=2.0, on_box_margin_m=0.5))
    assert keep.tolist() == [False, True, True, True, True, False, False, True]
    # the margins decide the last two: 6.0 m along the ray is enough to keep 5.5 m, and a 1.6 m footprint margin
    # puts (23.5, 0) on the box
    assert boxes_keep(inputs(batch(2, [CAR]), pts), BoxesParams(depth_margin_m=6.0)).tolist()[5:7] == [False, True]
    assert boxes_keep(inputs(batch(2, [CAR]), pts), BoxesParams(on_box_margin_m=1.6)).tolist()[5:7] == [False, True]


def test_boxes_ray_over_a_low_box_is_not_occluded():
    # camera at z = 0 looking at a point at 40 m, 8 m high: at x = 18..22 the ray is 3.6..4.4 m up, over the box
    keep = boxes_keep(inputs(batch(1, [CAR]), [{"keyframe": 0, "xyz": (40.0, 0.0, 8.0)}]), BoxesParams())
    assert keep.tolist() == [True]


def test_doppler_keeps_static_and_box_matching_points_only():
    parked = {"keyframe": 0, "centre": (30.0, 8.0, 0.75), "lwh": (4.0, 2.0, 1.5), "velocity": (np.nan,) * 3}
    pts = [{"keyframe": 0, "xyz": (30.0, -5.0, 0.0), "v_comp": (0.0, 0.0)},   # static scenery
           {"keyframe": 0, "xyz": (30.0, -5.0, 0.0), "v_comp": (5.0, 0.0)},   # v_r = 5 x 30 / 30.41 = 4.93: clutter
           {"keyframe": 0, "xyz": (18.5, 0.0, 0.0), "v_comp": (10.0, 0.0)},   # on the car, v_r = 10 = box radial
           {"keyframe": 0, "xyz": (18.5, 0.0, 0.0), "v_comp": (-5.0, 0.0)},   # on the car, -5 vs 10: ghost
           {"keyframe": 0, "xyz": (16.6, 0.5, 0.0), "v_comp": (10.0, 0.0)},   # 1.4 m behind the car: off its box
           {"keyframe": 0, "xyz": (30.0, 8.0, 0.0), "v_comp": (3.0, 0.0)}]    # on the parked box, velocity unknown
    keep = doppler_keep(inputs(batch(1, [CAR, parked]), pts), DopplerParams(velocity_tolerance_mps=1.0,
                                                                             box_margin_m=1.0))
    # v_r of the clutter point is 4.93 m/s: a 5 m/s tolerance takes it for static scenery
    assert doppler_keep(inputs(batch(1, [CAR, parked]), pts), DopplerParams(velocity_tolerance_mps=5.0))[1]
    assert keep.tolist() == [True, False, True, False, False, True]


def test_doppler_box_radial_velocity_uses_the_direction_to_the_point():
    # a box crossing at 10 m/s along y at (20, 0): for the point (20, 1) the radial unit is (20, 1) / 20.02,
    # so the expected v_r = 10 x 1 / 20.025 = 0.4994 m/s; a reading of 0.45 agrees at 0.1 m/s, 0.3 does not
    crossing = {"keyframe": 0, "centre": (20.0, 0.0, 0.75), "lwh": (4.0, 4.0, 1.5), "velocity": (0.0, 10.0, 0.0)}
    u = np.array([20.0, 1.0]) / np.hypot(20.0, 1.0)
    pts = [{"keyframe": 0, "xyz": (20.0, 1.0, 0.0), "v_comp": tuple(0.45 * u)},
           {"keyframe": 0, "xyz": (20.0, 1.0, 0.0), "v_comp": tuple(0.30 * u)}]
    keep = doppler_keep(inputs(batch(1, [crossing]), pts), DopplerParams(velocity_tolerance_mps=0.1))
    assert keep.tolist() == [True, False]


def test_lidar_neighbours_rule_of_lin_et_al():
    # radar point at 20 m range: radius 14 - 10 x 0.2 = 12 px, tolerance 5 + 11 x 0.2 = 7.2 m
    u0, v0 = pixel(20.0, 0.0, 0.5)
    lidar = lidar_batch([(0, u0 + 3, v0, 21.0, 1.0), (0, u0 + 5, v0, 40.0, 1.0), (0, u0 + 8, v0, 45.0, 1.0),
                         (0, u0 - 11, v0, 20.0, 1.0),  # 4th nearest: not among the 3
                         (1, u0, v0, 20.0, 1.0),  # another keyframe's lidar
                         (2, u0 + 3, v0, 21.0, 1.0), (2, u0 + 5, v0, 26.0, 1.0), (2, u0 + 8, v0, 45.0, 1.0),
                         (3, u0 + 13, v0, 80.0, 1.0)], 4)  # 13 px: outside the 12 px radius
    pts = [{"keyframe": k, "xyz": (20.0, 0.0, 0.5)} for k in range(4)]
    keep = lidar_neighbours_keep(inputs(batch(4), pts, lidar), LidarNeighboursParams())
    # kf0: 1 of 3 agree (21 m) -> dropped; kf1: 1 of 1 agrees -> kept; kf2: 2 of 3 (21, 26 m) -> kept;
    # kf3: no lidar point within the radius -> no verdict, kept
    assert keep.tolist() == [False, True, True, True]


def test_lidar_neighbours_radius_shrinks_with_range():
    # at 80 m range the radius is 14 - 10 x 0.8 = 6 px: a disagreeing lidar point 7 px away is not a neighbour
    u0, v0 = pixel(80.0, 0.0, 0.5)
    lidar = lidar_batch([(0, u0 + 7, v0, 10.0, 1.0), (1, u0 + 5, v0, 10.0, 1.0)], 2)
    pts = [{"keyframe": k, "xyz": (80.0, 0.0, 0.5)} for k in range(2)]
    assert lidar_neighbours_keep(inputs(batch(2), pts, lidar), LidarNeighboursParams()).tolist() == [True, False]


def test_lidar_depth_z_test_counts_nearer_lidar_in_the_window():
    u0, v0 = pixel(30.0, 0.0, 0.5)
    lidar = lidar_batch([(0, u0 + 2, v0 - 3, 10.0, 1.0), (0, u0 - 4, v0 + 4, 12.0, 1.2),  # 2 nearer: occluded
                         (1, u0 + 1, v0, 10.0, 1.0), (1, u0 + 1, v0 + 1, 29.0, 1.0),  # 1 nearer, 1 within 2 m
                         (2, u0 + 1, v0, 10.0, 0.1), (2, u0 + 2, v0, 11.0, 0.2),  # nearer but ground
                         (3, u0 + 5, v0, 10.0, 1.0), (3, u0, v0 + 5, 10.0, 1.0)], 4)  # outside the 4 px window
    pts = [{"keyframe": k, "xyz": (30.0, 0.0, 0.5)} for k in range(4)]
    params = LidarDepthParams(window_px=4.0, depth_margin_m=2.0, min_lidar_points=2)
    src = inputs(batch(4), pts, lidar)
    assert lidar_depth_keep(src, params).tolist() == [False, True, True, True]
    assert src.lidar_source.calls == [(params.sweeps, params.move_with_boxes)]


def test_combined_is_the_and_of_its_parts_and_every_filter_runs_through_the_registry():
    u0, v0 = pixel(40.0, 0.0, 0.5)
    lidar = lidar_batch([(0, u0 + 400, v0, 5.0, 1.0)], 1)  # far from every point: no lidar verdict
    pts = [{"keyframe": 0, "xyz": (40.0, 0.0, 0.5)},  # 22 m behind the car's entry: boxes drops it
           {"keyframe": 0, "xyz": (30.0, -5.0, 0.0), "v_comp": (5.0, 0.0)},  # clutter: doppler drops it
           {"keyframe": 0, "xyz": (30.0, -5.0, 0.0)}]  # static, in the clear: kept
    src = inputs(batch(1, [CAR]), pts, lidar)
    cfg = BenchConfig()
    assert apply_filter(cfg.filter, src, "combined").tolist() == [False, False, True]
    for name in FILTERS:
        keep = apply_filter(cfg.filter, src, name)
        assert keep.shape == (3,) and keep.dtype == bool, name
    assert apply_filter(cfg.filter, src, "off").all() and apply_filter(cfg.filter, src, "none").all()


def test_combined_lets_strong_returns_past_the_boxes_test():
    from star_vlm.config import CombinedParams
    from star_vlm.data.pcd import COL
    from star_vlm.filters.combined import combined_keep

    pts = [{"keyframe": 0, "xyz": (40.0, 0.0, 0.5)}, {"keyframe": 0, "xyz": (40.0, 0.0, 0.5)}]  # both behind the car
    src = inputs(batch(1, [CAR]), pts)
    src.points[:, COL["rcs"]] = [9.5, 10.0]  # 10 dBsm: a wall seen over the car
    assert combined_keep(src, CombinedParams(use_lidar="never")).tolist() == [False, True]
    assert combined_keep(src, CombinedParams(use_lidar="never", strong_return_rcs_dbsm=None)).tolist() == [False, False]


def test_lidar_filter_without_a_lidar_source_says_so():
    from star_vlm.errors import StarVLMError

    src = inputs(batch(1), [{"keyframe": 0, "xyz": (20.0, 0.0, 0.5)}])
    with pytest.raises(StarVLMError, match="needs the LIDAR_TOP sweeps"):
        apply_filter(BenchConfig().filter, src, "lidar_depth")

"""Filter `lidar_surface` on a hand-built scene whose answer is worked out by hand (tests/filters/hand_scene: camera
on the ground at the global origin looking along +x, radar frame = global frame, f = 1000 px)."""
import numpy as np
import pytest

from hand_scene import batch, history, inputs, world_lidar
from star_vlm.config import LidarSurfaceParams
from star_vlm.filters.lidar_surface import camera_height_m, lidar_camera_xyz_m, lidar_surface_keep

# A car driving along +x at 10 m/s, 18..22 m ahead, 2 m wide, 1.5 m high (keyframe 0 only).
CAR = {"keyframe": 0, "centre": (20.0, 0.0, 0.75), "lwh": (4.0, 2.0, 1.5), "velocity": (10.0, 0.0, 0.0)}
LIDAR = world_lidar([
    (0, 20.0, -5.0, 0.5), (0, 20.0, -5.0, 1.0),    # a pole at (20, -5)
    (0, 40.0, 10.0, 0.5), (0, 40.0, 10.0, 1.0),    # a post at (40, 10), 0.5..1.0 m high ...
    (0, 30.0, 7.5, 0.5), (0, 30.0, 7.5, 1.0),      # ... behind a wall on the camera's ray to it (y = 10 x / 40)
    (0, 18.0, 0.0, 0.8),                           # the car's rear
    (1, 40.0, 10.0, 2.0), (1, 40.0, 10.0, 3.0),    # keyframe 1: a sign 2..3 m high at (40, 10) ...
    (1, 30.0, 7.5, 0.5),                           # ... over a low wall on the ray
    (1, 20.0, -5.0, 0.5), (1, 20.0, -5.0, 1.0),    # the pole
], 2)
POINTS = [
    {"keyframe": 0, "xyz": (20.0, -5.0, 0.0)},                       # A: on the pole, seen before: kept
    {"keyframe": 0, "xyz": (30.0, 12.0, 0.0)},                       # B: free space (nearest lidar 4.5 m): dropped
    {"keyframe": 0, "xyz": (40.0, 10.0, 0.0)},                       # C: post hidden by the wall: dropped
    {"keyframe": 0, "xyz": (18.3, 0.0, 0.0), "v_comp": (10.0, 0.0)},  # F: on the car, its velocity: kept
    {"keyframe": 0, "xyz": (18.3, 0.5, 0.0)},                        # G: static-looking on the moving car: dropped
    {"keyframe": 1, "xyz": (40.0, 10.0, 0.0)},                       # D: sign over the low wall: kept
    {"keyframe": 1, "xyz": (20.0, -5.0, 0.0)},                       # E: on the pole, seen in 2 sweeps only: dropped
]
HISTORY = history(
    [(0, s, 20.1, -5.0, 0.0) for s in (0, 1, 2)] + [(0, s, 30.0, 12.0, 0.0) for s in (0, 1, 2)]
    + [(0, s, 40.0, 10.2, 0.0) for s in (0, 1, 2)] + [(0, s, 18.3, 0.5, 0.0) for s in (0, 1, 2)]
    + [(1, s, 40.0, 10.0, 0.0) for s in (3, 4, 5)]
    + [(1, 3, 20.0, -5.2, 0.0), (1, 4, 19.8, -5.0, 0.1), (1, 4, 20.0, -4.9, 0.0),  # sweep 4 twice: one vote
       (1, 5, 20.0, -5.0, 3.0)])                                                     # moving-looking: no vote


def keep(**overrides) -> list[bool]:
    """The filter on the scene, persistence on (3 earlier sweeps) unless overridden."""
    src = inputs(batch(2, [CAR]), POINTS, LIDAR, HISTORY)
    return lidar_surface_keep(src, LidarSurfaceParams(**({"min_persistent_sweeps": 3} | overrides))).tolist()


def test_hand_scene_answer():
    assert keep() == [True, False, False, True, False, True, False]


def test_each_rule_decides_its_point():
    # the wall hides the post: the ray to its lowest lidar point (0.5 m at 40 m) is 0.375 m up at the wall's 30 m,
    # to its highest 0.75 m; +- 0.2 m takes in the wall's lidar at 0.5 m. Over the low wall in keyframe 1 the ray to
    # the sign (2.0 m) is 1.5 m up at 30 m: the 0.5 m wall is below the band
    assert keep(line_of_sight=False, visible_fraction=0.0) == [True, False, True, True, False, True, False]
    # the camera z-buffer alone also hides the post: its lidar pixels (u 550, v 437.5 and 425) are within 3 x 9 cells
    # of 4 px of the wall's (u 550, v 433.3 and 416.7), 10 m nearer; the sign's (v 400, 375) are 8+ cells above it
    assert keep(line_of_sight=False) == [True, False, False, True, False, True, False]
    # E has static detections in 2 earlier sweeps (sweep 4 counted once, the moving one not at all)
    assert keep(min_persistent_sweeps=2) == [True, False, False, True, False, True, True]
    assert keep(min_persistent_sweeps=0) == [True, False, False, True, False, True, True]
    # without a surface requirement B (free space, seen before) is kept
    assert keep(min_surface_points=0)[1] is True
    # B's radius at 30 m: 0.4 + 0.2 x 30 capped at 5 m reaches the wall 4.5 m away
    assert keep(bev_radius_per_m=0.2, bev_radius_max_m=5.0)[1] is True
    assert keep(bev_radius_per_m=0.2, bev_radius_max_m=4.0)[1] is False
    # C's persistence radius at 40 m is 0.3 + 0.01 x 40 = 0.7 m: its detections 0.2 m away count; with 0.1 m they do not
    assert keep(line_of_sight=False, visible_fraction=0.0, persistence_radius_m=0.1,
                persistence_radius_per_m=0.0)[2] is False


def test_no_lidar_keeps_nothing():
    src = inputs(batch(1), [{"keyframe": 0, "xyz": (20.0, -5.0, 0.0)}], world_lidar([], 1), HISTORY)
    assert lidar_surface_keep(src, LidarSurfaceParams()).tolist() == [False]


def test_lidar_unprojection_and_camera_height_are_exact():
    lidar = world_lidar([(0, 20.0, -5.0, 1.0), (0, 35.0, 2.0, 0.4), (1, 12.0, 3.0, 2.5)], 2)
    xyz = lidar_camera_xyz_m(lidar, batch(2).intrinsic)
    np.testing.assert_allclose(xyz, [[5.0, -1.0, 20.0], [-2.0, -0.4, 35.0], [-3.0, -2.5, 12.0]], atol=1e-9)
    raised = lidar.__class__(lidar.uv_px, lidar.depth_m, lidar.height_ego_m + 1.5, lidar.keyframe, lidar.has_lidar)
    up = batch(3).camera_from_global[:, :3, 2]
    assert camera_height_m(raised, xyz, up, 3) == pytest.approx([1.5, 1.5, 0.0])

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
    """The filter on the scene, persistence on (3 earlier sweeps) and occluder tops at their lidar points unless
    overridden."""
    src = inputs(batch(2, [CAR]), POINTS, LIDAR, HISTORY)
    defaults = {"min_persistent_sweeps": 3, "lidar_ring_spacing_deg": 0.0}
    return lidar_surface_keep(src, LidarSurfaceParams(**(defaults | overrides))).tolist()


def test_hand_scene_answer():
    assert keep() == [True, False, False, True, False, True, False]


def test_each_rule_decides_its_point():
    # the wall hides the post: with the camera on the ground (height 0) the wall's top lidar point (1.0 m at 30 m,
    # 3/4 of the way) hides every height below 1.0 / 0.75 = 1.33 m at 40 m, the whole post (0..1.0 m). In
    # keyframe 1 the 0.5 m wall hides up to 0.67 m of the sign's 0..3 m: 0.78 in view
    assert keep(seen_fraction=0.0) == [True, False, True, True, False, True, False]
    # the camera z-buffer alone also hides the post: its lidar pixels (u 550, v 437.5 and 425) are within 3 x 9 cells
    # of 4 px of the wall's (u 550, v 433.3 and 416.7), 10 m nearer; the sign's (v 400, 375) are 8+ cells above it
    assert keep(seen_fraction=0.0, visible_fraction=0.5) == [True, False, False, True, False, True, False]
    # E has static detections in 2 earlier sweeps (sweep 4 counted once, the moving one not at all)
    assert keep(min_persistent_sweeps=2) == [True, False, False, True, False, True, True]
    assert keep(min_persistent_sweeps=0) == [True, False, False, True, False, True, True]
    # without a surface requirement B (free space, seen before) is kept
    assert keep(min_surface_points=0)[1] is True
    # B's radius at 30 m: 0.4 + 0.2 x 30 capped at 5 m reaches the wall 4.5 m away
    assert keep(bev_radius_per_m=0.2, bev_radius_max_m=5.0)[1] is True
    assert keep(bev_radius_per_m=0.2, bev_radius_max_m=4.0)[1] is False
    # C's persistence radius at 40 m is 0.3 + 0.01 x 40 = 0.7 m: its detections 0.2 m away count; with 0.1 m they do not
    assert keep(seen_fraction=0.0, persistence_radius_m=0.1,
                persistence_radius_per_m=0.0)[2] is False


def _seen(points, lidar_rows, boxes=(), **params) -> list[bool]:
    """lidar_surface on one keyframe (its defaults: no z-buffer, no persistence), occluder tops at their lidar
    points unless overridden."""
    src = inputs(batch(1, list(boxes)), points, world_lidar(lidar_rows, 1))
    defaults = {"lidar_ring_spacing_deg": 0.0}
    return lidar_surface_keep(src, LidarSurfaceParams(**(defaults | params))).tolist()


WALL_40 = [(0, 40.0, 0.0, 0.5), (0, 40.0, 0.0, 1.5), (0, 40.0, 0.0, 2.5)]  # a wall at 40 m seen 0.5..2.5 m


def test_a_nearer_lidar_surface_hides_the_lower_part_of_the_wall():
    # the wall stands on the ground up to its highest lidar point (0..2.5 m); a 1.0 m high lidar point halfway
    # (20 m) hides up to 1.0 / 0.5 = 2.0 m at 40 m: 0.5 of 2.5 m of wall in view
    rows = WALL_40 + [(0, 20.0, 0.0, 1.0)]
    point = [{"keyframe": 0, "xyz": (40.0, 0.0, 0.0)}]
    assert _seen(point, rows, seen_fraction=0.19) == [True]
    assert _seen(point, rows, seen_fraction=0.21) == [False]
    assert _seen(point, WALL_40, seen_fraction=1.0) == [True]  # nothing on the ray: all of it in view
    # 1.1 deg off the ray's bearing (more than its bin of 0.2 deg and the two beside it): no occluder
    assert _seen(point, WALL_40 + [(0, 20.0, 0.4, 1.0)], seen_fraction=1.0) == [True]


def test_an_occluder_may_reach_one_lidar_ring_over_its_highest_point():
    # with rings 1.33 deg apart the 1.0 m lidar point at 20 m stands for a top up to 1.0 + 20 tan(1.33 deg) = 1.46 m,
    # which hides up to 2.93 m at 40 m: the whole 0..2.5 m wall (without the ring: 0.2 of it in view)
    rows = WALL_40 + [(0, 20.0, 0.0, 1.0)]
    point = [{"keyframe": 0, "xyz": (40.0, 0.0, 0.0)}]
    assert _seen(point, rows, seen_fraction=0.1) == [True]
    assert _seen(point, rows, seen_fraction=0.1, lidar_ring_spacing_deg=1.33) == [False]
    # rings 0.5 deg apart: top 1.17 m, hidden up to 2.35 m, (2.5 - 2.35) / 2.5 = 0.06 in view
    assert _seen(point, rows, seen_fraction=0.05, lidar_ring_spacing_deg=0.5) == [True]
    assert _seen(point, rows, seen_fraction=0.07, lidar_ring_spacing_deg=0.5) == [False]


def test_a_parked_car_hides_the_wall_up_to_the_ray_over_its_roof():
    # a 1.5 m car from 18 to 22 m on the ray: over its roof at its near end (t = 0.45) the camera sees down to
    # 1.5 / 0.45 = 3.33 m at 40 m, over the far end 2.73 m: of the wall's 0..5.5 m, (5.5 - 3.33) / 5.5 = 0.39 in view
    car = {"keyframe": 0, "centre": (20.0, 0.0, 0.75), "lwh": (4.0, 2.0, 1.5)}
    rows = [(0, 40.0, 0.0, z) for z in (0.5, 3.0, 5.5)]
    point = [{"keyframe": 0, "xyz": (40.0, 0.0, 0.0)}]
    assert _seen(point, rows, [car], seen_fraction=0.38) == [True]
    assert _seen(point, rows, [car], seen_fraction=0.40) == [False]
    assert _seen(point, WALL_40, [car], seen_fraction=0.01) == [False]  # a wall no higher than 2.5 m: all hidden


def test_a_body_never_hides_a_point_on_itself():
    # radar point 0.5 m inside a moving car (range noise); the car's rear lidar point at 18 m is 2.5 m nearer
    # (more than the 2 m margin) and 0.8 m high: as an occluder it would hide up to 0.8 / (18 / 20.5) = 0.91 m of
    # the box's 0..1.5 m; it is the car's own, so the whole box is in view
    car = {"keyframe": 0, "centre": (20.0, 0.0, 0.75), "lwh": (4.0, 2.0, 1.5), "velocity": (10.0, 0.0, 0.0)}
    point = [{"keyframe": 0, "xyz": (20.5, 0.0, 0.0), "v_comp": (10.0, 0.0)}]
    assert _seen(point, [(0, 18.0, 0.0, 0.8)], [car], seen_fraction=0.99) == [True]
    # a 0.8 m pole at 17 m, outside the car (its footprint + 0.5 m starts at 17.5 m): hides 0.8 / (17 / 20.5) =
    # 0.96 m of the car's 1.5 m, 0.36 in view
    assert _seen(point, [(0, 17.0, 0.0, 0.8), (0, 18.0, 0.0, 0.8)], [car], seen_fraction=0.5) == [False]


def test_the_image_top_edge_bounds_the_seen_heights():
    # a wall at 5 m, lidar up to 5.0 m (0..5 m): the image's top edge (v = 0, cy 450 px, f 1000 px) at depth 5 m is
    # 5 x 0.45 = 2.25 m up: 2.25 / 5 = 0.45 of it in view
    rows = [(0, 5.0, 0.0, z) for z in (0.5, 2.0, 5.0)]
    point = [{"keyframe": 0, "xyz": (5.0, 0.0, 0.0)}]
    assert _seen(point, rows, seen_fraction=0.44) == [True]
    assert _seen(point, rows, seen_fraction=0.46) == [False]


def test_no_lidar_keeps_nothing():
    src = inputs(batch(1), [{"keyframe": 0, "xyz": (20.0, -5.0, 0.0)}], world_lidar([], 1), HISTORY)
    assert lidar_surface_keep(src, LidarSurfaceParams()).tolist() == [False]


def test_lidar_unprojection_and_camera_height_are_exact():
    lidar = world_lidar([(0, 20.0, -5.0, 1.0), (0, 35.0, 2.0, 0.4), (1, 12.0, 3.0, 2.5)], 2)
    xyz = lidar_camera_xyz_m(lidar, batch(2).intrinsic)
    np.testing.assert_allclose(xyz, [[5.0, -1.0, 20.0], [-2.0, -0.4, 35.0], [-3.0, -2.5, 12.0]], atol=1e-9)
    raised = lidar.__class__(lidar.uv_px, lidar.depth_m, lidar.height_ego_m + 1.5, lidar.keyframe, lidar.has_lidar)
    up = batch(3).camera_from_global[:, :3, 2]
    assert camera_height_m(raised, batch(3).intrinsic, up, 3) == pytest.approx([1.5, 1.5, 0.0])
    np.testing.assert_array_equal(lidar_camera_xyz_m(lidar, batch(2).intrinsic, np.array([2, 0])), xyz[[2, 0]])


def test_a_point_that_its_body_carries_out_of_the_image_is_dropped():
    # two cars driving left (+y) at 10 m/s; in 0.04 s they move 0.4 m. A at (10, 3.2): u = 800 - 1000 x 3.2 / 10 =
    # 480 px, moved 440..520 px: in the image. B at (5, 3.9): u = 20 px, moved to y = 4.3: u = -60 px, outside
    left = (0.0, 10.0, 0.0)
    cars = [{"keyframe": 0, "centre": (10.0, 4.0, 0.75), "lwh": (4.0, 2.0, 1.5), "velocity": left},
            {"keyframe": 0, "centre": (5.0, 4.0, 0.75), "lwh": (4.0, 2.0, 1.5), "velocity": left}]
    points = [{"keyframe": 0, "xyz": (10.0, 3.2, 0.0), "v_comp": (0.0, 10.0)},
              {"keyframe": 0, "xyz": (5.0, 3.9, 0.0), "v_comp": (0.0, 10.0)}]
    far_lidar = [(0, 60.0, -20.0, 1.0)]  # some lidar in the sample, nowhere near
    assert _seen(points, far_lidar, cars, max_time_offset_s=0.04) == [True, False]
    assert _seen(points, far_lidar, cars, max_time_offset_s=0.0) == [True, True]


def test_beyond_the_lidar_reach_the_option_keeps_what_nothing_denies():
    # lidar on the camera's axis out to 30 m (a low kerb line, 0.4 m); A at 60 m on that bearing: beyond the reach
    # (30 m + 2 m margin), no surface to confirm. B at 20 m, 2 m left (5.7 deg, another bearing bin) with no lidar
    # in its own bins: also beyond. C at 25 m on the axis, 5 m from the lidar points at 20 and 30 m: free space the
    # lidar sees past (reach 30 m), dropped either way
    rows = [(0, x, 0.0, 0.4) for x in (10.0, 20.0, 30.0)]
    points = [{"keyframe": 0, "xyz": (60.0, 0.0, 0.0)}, {"keyframe": 0, "xyz": (20.0, 2.0, 0.0)},
              {"keyframe": 0, "xyz": (25.0, 0.0, 0.0)}]
    assert _seen(points, rows, seen_fraction=0.0) == [False, False, False]
    assert _seen(points, rows, seen_fraction=0.0, keep_beyond_lidar=True) == [True, True, False]


def _row(start_xy, direction_deg, height_m, half_length_m, step_m=0.1):
    """Lidar points every step_m along a straight line (a barrier row's face) through start_xy, one ring high."""
    d = np.radians(direction_deg)
    return [(0, start_xy[0] + s * np.cos(d), start_xy[1] + s * np.sin(d), height_m)
            for s in np.arange(-half_length_m, half_length_m + 1e-9, step_m)]


def test_a_point_behind_the_face_of_a_grazed_barrier_row_is_hidden_by_it():
    # a 0.8 m barrier row (lidar points every 0.1 m, one on the ray) whose face crosses the ray (along +x) before
    # the radar point at 20 m. Line-like surface: the self-shadow margin is 0.4 + 20 (tan 0.3 + tan 0.4 deg) /
    # tan alpha = 0.4 + 0.244 / tan alpha. Crossing 1 m before it at 30 deg: margin 0.82 m, so the face at 19 m
    # hides up to 0.8 x 20 / 19 = 0.84 m, the whole 0..0.8 m band
    behind = [{"keyframe": 0, "xyz": (20.0, 0.0, 0.0)}]
    assert _seen(behind, _row((19.0, 0.0), 30.0, 0.8, 3.0)) == [False]
    # crossing 0.6 m before it: at 60 deg (margin 0.54 m) the face at 19.4 m hides it; at 20 deg (0.6 sin 20 =
    # 0.21 m behind the face, within the radar's errors across it) the margin is 1.07 m and the face points nearer
    # than 18.93 m are 0.17 m or more beside the ray, 0.5 deg, outside its bearing window: in view
    assert _seen(behind, _row((19.4, 0.0), 60.0, 0.8, 3.0)) == [False]
    assert _seen(behind, _row((19.4, 0.0), 20.0, 0.8, 3.0)) == [True]
    assert _seen(behind, _row((19.4, 0.0), 20.0, 0.8, 3.0), shadow_margin_m=0.5) == [False]  # the cap
    # the same heights as a compact cluster at 19.4..19.5 m (not line-like): the fixed 2 m margin, in view
    cluster = [(0, x, y, 0.8) for x in (19.4, 19.5) for y in (-0.05, 0.05)]
    assert _seen(behind, cluster) == [True]
    # a point on the face itself: its own face points in the bearing window (within 20 tan 0.4 deg = 0.14 m of
    # the ray) lie at most 0.14 / tan 20 = 0.38 m in front, inside the margin: in view
    assert _seen(behind, _row((20.0, 0.0), 20.0, 0.8, 3.0)) == [True]


def test_the_band_top_is_the_surface_at_the_point_not_a_neighbour():
    # a 0.8 m barrier at (10, 0) and a 3 m post 0.55 m beside it: both within the 0.6 m search radius at 10 m, only
    # the barrier within the radar's position scatter (0.3 + 0.01 x 10 = 0.4 m). A 0.4 m kerb at 6 m hides up to
    # 0.4 x 10 / 6 = 0.67 m at 10 m: of the barrier's 0..0.8 m, 0.17 in view (dropped); the band up to the post's
    # top would have been 0.78 in view
    lidar = ([(0, 10.0, 0.0, 0.5), (0, 10.0, 0.0, 0.8), (0, 6.0, 0.0, 0.4)]
             + [(0, 10.0, 0.55, z) for z in (1.0, 2.0, 3.0)])
    barrier = [{"keyframe": 0, "xyz": (10.0, 0.0, 0.0)}]
    assert _seen(barrier, lidar) == [False]
    assert _seen(barrier, lidar, persistence_radius_m=0.6) == [True]
    # the post itself (bearing 3.1 deg, off the kerb's): its band 0..3 m is all in view
    assert _seen([{"keyframe": 0, "xyz": (10.0, 0.55, 0.0)}], lidar) == [True]
    # no lidar point within the scatter: the band is taken up to the highest point in the search radius (the post)
    assert _seen([{"keyframe": 0, "xyz": (10.0, 0.1, 0.0)}], lidar[2:], persistence_radius_m=0.1,
                 persistence_radius_per_m=0.0) == [True]

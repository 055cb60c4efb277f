"""The bearing pre-tests of the box filters (`boxes._bearing_may_meet`, `sight.bearing_may_cross`) never drop a
(point, box) pair that the exact test keeps, on random pairs around the camera."""
import numpy as np

import hand_scene
from star_vlm.filters import boxes
from star_vlm.filters.sight import bearing_may_cross, ray_box_fractions


def test_the_bearing_test_keeps_every_pair_whose_ray_meets_the_bounding_sphere():
    rng = np.random.default_rng(7)
    target = np.column_stack([rng.uniform(-30, 30, 400), rng.uniform(-3, 3, 400), rng.uniform(1.5, 60, 400)])
    centre = np.column_stack([rng.uniform(-30, 30, 300), rng.uniform(-3, 3, 300), rng.uniform(-20, 60, 300)])
    reach = rng.uniform(0.3, 6.0, 300)
    point, box = np.repeat(np.arange(400), 300), np.tile(np.arange(300), 400)
    meets = boxes._sphere_meets_ray(target, centre, reach, point, box)
    may = boxes._bearing_may_meet(target, centre, reach, point, box)
    assert meets.sum() > 1000 and not (meets & ~may).any()
    assert may.mean() < 0.5  # and it drops most of the others


def test_the_bearing_test_keeps_every_pair_whose_ground_ray_crosses_the_footprint():
    rng = np.random.default_rng(8)
    cars = [{"keyframe": 0, "centre": (x, y, 0.75), "lwh": (rng.uniform(1, 12), rng.uniform(0.5, 3), 1.5)}
            for x, y in zip(rng.uniform(-40, 40, 60), rng.uniform(-40, 40, 60))]
    points = [{"keyframe": 0, "xyz": (x, y, 0.0)} for x, y in zip(rng.uniform(2, 60, 300), rng.uniform(-40, 40, 300))]
    src = hand_scene.inputs(hand_scene.batch(1, cars), points)
    point, box = src.box_pairs
    t_in, t_out = ray_box_fractions(src, point, box)
    crosses = (np.maximum(t_in, 1e-3) <= np.minimum(t_out, 1.0)) & (t_out >= 0)
    may = bearing_may_cross(src, point, box)
    assert crosses.sum() > 100 and not (crosses & ~may).any() and may.mean() < 0.5


def test_point_on_box_pairs_equal_the_box_frame_test_of_every_pair_upright_and_tilted():
    from scipy.spatial.transform import Rotation

    from star_vlm.filters.doppler import on_box_pairs

    rng = np.random.default_rng(9)
    cars = [{"keyframe": 0, "centre": (x, y, 0.75), "lwh": (rng.uniform(1, 8), rng.uniform(0.5, 3), 1.5)}
            for x, y in zip(rng.uniform(2, 40, 40), rng.uniform(-20, 20, 40))]
    points = [{"keyframe": 0, "xyz": (x, y, 0.3)} for x, y in zip(rng.uniform(2, 40, 2000), rng.uniform(-20, 20, 2000))]
    kb = hand_scene.batch(1, cars)
    yaw = Rotation.from_euler("z", rng.uniform(-np.pi, np.pi, (40, 1))).as_matrix()
    tilted = Rotation.from_euler("zy", np.column_stack([rng.uniform(-np.pi, np.pi, 40), np.full(40, 0.3)])).as_matrix()
    kb.ann_rotation_global[:] = np.where(np.arange(40)[:, None, None] % 4 == 0, tilted, yaw)
    src = hand_scene.inputs(kb, points)
    point, box = src.box_pairs
    local = np.einsum("qji,qj->qi", kb.ann_rotation_global[box], src.global_xyz_m[point] - kb.ann_center_global_m[box])
    for margin in (0.0, 1.0):
        on = np.all(np.abs(local[:, :2]) <= kb.ann_size_wlh_m[box][:, [1, 0]] / 2 + margin, axis=1)
        got = on_box_pairs(src, margin)
        assert on.sum() > 50 and on[kb.ann_rotation_global[box][:, 2, 0] != 0].any()  # tilted boxes hold points too
        np.testing.assert_array_equal(got[0], point[on])
        np.testing.assert_array_equal(got[1], box[on])

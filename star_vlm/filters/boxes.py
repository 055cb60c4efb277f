"""Filter `boxes`: a radar point is occluded when the camera ray to it enters an annotated box (vehicles and
pedestrians of the sample) that the point is not on, more than a margin before the point. A point on a box (inside
its footprint, grown by a margin) is never occluded by that box: its depth inside its own body is not known well
enough (radar range noise, no height) to tell its surface from its inside.

Slab test per (point, box) pair of the same keyframe in the box frame; the ray is p(t) = t P, t in [0, 1], from the
camera origin to the point P (camera frame). Vectorised over all pairs of the batch.
"""
from __future__ import annotations

import numpy as np

from star_vlm.config import BoxesParams
from star_vlm.filters.doppler import on_box_pairs
from star_vlm.filters.inputs import FilterInputs

BEARING_SPARE_RAD = 1e-6  # margin of the bearing pre-test over the sphere test (rounding is ~1e-15 rad)


def slab_interval(origin: np.ndarray, direction: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(t_in, t_out) of rays origin + t direction through axis-aligned boxes |x| <= half (box frame, (Q, D) each,
    D = 2 or 3): the slab test, one axis at a time; t_in > t_out where the ray misses."""
    t_in, t_out = np.full(len(origin), -np.inf), np.full(len(origin), np.inf)
    for o, d, h in zip(origin.T, direction.T, half.T):
        with np.errstate(divide="ignore", invalid="ignore"):
            t1, t2 = (-h - o) / d, (h - o) / d
        parallel, inside = d == 0, np.abs(o) <= h
        t_in = np.maximum(t_in, np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2)))
        t_out = np.minimum(t_out, np.where(parallel, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2)))
    return t_in, t_out


def bearing_cone_hits(point_bearing_rad: np.ndarray, centre_bearing_rad: np.ndarray, centre_distance_m: np.ndarray,
                      radius_m: np.ndarray, point: np.ndarray, box: np.ndarray) -> np.ndarray:
    """(Q,) bool per (point, box) pair, True wherever a ray from the origin at the point's bearing (N,) can come
    within radius_m (A,) of the box centre (bearing, distance (A,)): the bearings differ by at most
    asin(radius / distance) (any bearing when the origin is inside the circle), plus BEARING_SPARE_RAD."""
    spread = np.where(centre_distance_m > radius_m,
                      np.arcsin(np.minimum(radius_m / np.maximum(centre_distance_m, 1e-300), 1.0)), np.pi)
    gap = np.abs(point_bearing_rad[point] - centre_bearing_rad[box])
    return np.minimum(gap, 2 * np.pi - gap) <= spread[box] + BEARING_SPARE_RAD


def _bearing_may_meet(target: np.ndarray, centre: np.ndarray, reach: np.ndarray, point: np.ndarray,
                      box: np.ndarray) -> np.ndarray:
    """(Q,) bool per (point, box) pair, True wherever `_sphere_meets_ray` can be: seen from above (camera x-z
    plane), a ray within the sphere's radius of its centre lies in the centre's bearing cone."""
    return bearing_cone_hits(np.arctan2(target[:, 0], target[:, 2]), np.arctan2(centre[:, 0], centre[:, 2]),
                             np.hypot(centre[:, 0], centre[:, 2]), reach, point, box)


def _sphere_meets_ray(target: np.ndarray, centre: np.ndarray, reach: np.ndarray, point: np.ndarray,
                     box: np.ndarray) -> np.ndarray:
    """(Q,) bool per (point, box) pair: box's bounding sphere (centre (A, 3), radius reach (A,), camera frame)
    comes within its radius of the segment camera -> target[point] ((N, 3)). Component by component (no (Q, 3)
    gathers), the sums over x, y, z in order."""
    t = [target[:, j] for j in range(3)]
    length_sq = (t[0] * t[0] + t[1] * t[1]) + t[2] * t[2]  # per point
    c = [centre[box, j] for j in range(3)]
    tp = [t[j][point] for j in range(3)]
    along = np.clip(((c[0] * tp[0] + c[1] * tp[1]) + c[2] * tp[2]) / length_sq[point], 0.0, 1.0)
    d = [c[j] - along * tp[j] for j in range(3)]
    return np.sqrt((d[0] * d[0] + d[1] * d[1]) + d[2] * d[2]) <= reach[box]


def ray_entry_fraction(inputs: FilterInputs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(point, box, t_enter) for every pair whose ray segment camera -> point meets the box in front of the camera;
    t_enter in (0, 1] is where the ray enters the box, as a fraction of the way to the point."""
    batch = inputs.batch
    point, box = inputs.box_pairs
    cam_from_global = batch.camera_from_global[batch.ann_keyframe]  # (A, 4, 4) per box
    rot_all = np.einsum("aij,ajk->aik", cam_from_global[:, :3, :3], batch.ann_rotation_global)  # box -> camera
    centre_all = np.einsum("aij,aj->ai", cam_from_global[:, :3, :3], batch.ann_center_global_m) + cam_from_global[:, :3, 3]
    reach = np.linalg.norm(batch.ann_size_wlh_m, axis=1) / 2  # bounding sphere radius
    ahead = _bearing_may_meet(inputs.camera_xyz_m, centre_all, reach, point, box)  # the exact test on these only
    point, box = point[ahead], box[ahead]
    near = _sphere_meets_ray(inputs.camera_xyz_m, centre_all, reach, point, box)
    point, box = point[near], box[near]
    target = inputs.camera_xyz_m[point]
    rot = rot_all[box]
    origin = np.einsum("qji,qj->qi", rot, -centre_all[box])  # camera origin in the box frame
    direction = np.einsum("qji,qj->qi", rot, target)  # camera -> point, box frame
    half = batch.ann_size_wlh_m[box][:, [1, 0, 2]] / 2  # x along length, y width, z up
    t_enter, t_exit = slab_interval(origin, direction, half)
    meets = (t_enter <= t_exit) & (t_enter > 0.0) & (t_enter <= 1.0)
    return point[meets], box[meets], t_enter[meets]


def boxes_keep(inputs: FilterInputs, params: BoxesParams) -> np.ndarray:
    """(N,) bool: kept unless a box it is not on is entered more than depth_margin_m before it along its ray."""
    return inputs.memo(("boxes", repr(params)), lambda: _boxes_keep(inputs, params)).copy()


def _boxes_keep(inputs: FilterInputs, params: BoxesParams) -> np.ndarray:
    point, box, t_enter = ray_entry_fraction(inputs)
    on_point, on_box = on_box_pairs(inputs, params.on_box_margin_m)
    n_box = max(len(inputs.batch.ann_tokens), 1)
    own = np.isin(point * n_box + box, on_point * n_box + on_box)
    distance = np.linalg.norm(inputs.camera_xyz_m[point], axis=1)
    occluded = np.zeros(len(inputs), dtype=bool)
    occluded[point[~own & ((1.0 - t_enter) * distance > params.depth_margin_m)]] = True
    return ~occluded

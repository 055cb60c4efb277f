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


def slab_interval(origin: np.ndarray, direction: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(t_in, t_out) of rays origin + t direction through axis-aligned boxes |x| <= half (box frame, (Q, D) each,
    D = 2 or 3): the slab test; t_in > t_out where the ray misses."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (-half - origin) / direction, (half - origin) / direction
    parallel, inside = direction == 0, np.abs(origin) <= half
    t_in = np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2)).max(axis=1)
    t_out = np.where(parallel, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2)).min(axis=1)
    return t_in, t_out


def ray_entry_fraction(inputs: FilterInputs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(point, box, t_enter) for every pair whose ray segment camera -> point meets the box in front of the camera;
    t_enter in (0, 1] is where the ray enters the box, as a fraction of the way to the point."""
    batch = inputs.batch
    point, box = inputs.box_pairs
    cam_from_global = batch.camera_from_global[batch.ann_keyframe]  # (A, 4, 4) per box
    rot_all = np.einsum("aij,ajk->aik", cam_from_global[:, :3, :3], batch.ann_rotation_global)  # box -> camera
    centre_all = np.einsum("aij,aj->ai", cam_from_global[:, :3, :3], batch.ann_center_global_m) + cam_from_global[:, :3, 3]
    reach = np.linalg.norm(batch.ann_size_wlh_m, axis=1) / 2  # bounding sphere radius
    target = inputs.camera_xyz_m[point]
    along = np.clip(np.sum(centre_all[box] * target, axis=1) / np.sum(target * target, axis=1), 0.0, 1.0)
    near = np.linalg.norm(centre_all[box] - along[:, None] * target, axis=1) <= reach[box]  # sphere meets the ray
    point, box, target = point[near], box[near], target[near]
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

"""Filter `doppler`: a radar point whose ego-motion compensated radial velocity agrees neither with static scenery
(0 m/s) nor with an annotated box whose footprint it lies on is dropped (ghosts, clutter).

The box's expected radial velocity is its devkit velocity (global frame) turned into the radar frame and projected
on the radar -> point direction. A point on a box of unknown velocity (NaN: no neighbouring annotation) is kept.
"""
from __future__ import annotations

import numpy as np

from star_vlm.config import DopplerParams
from star_vlm.filters.inputs import FilterInputs


def on_box_pairs(inputs: FilterInputs, margin_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(point, box) pairs where the point's global x-y position is inside the box footprint grown by margin_m."""
    return inputs.memo(("on_box_pairs", margin_m), lambda: _on_box_pairs(inputs, margin_m))


def _on_box_pairs(inputs: FilterInputs, margin_m: float) -> tuple[np.ndarray, np.ndarray]:
    batch = inputs.batch
    point, box = inputs.box_pairs
    rel = inputs.memo(("box_rel",), lambda: box_offsets_m(inputs))
    half = batch.ann_size_wlh_m / 2 + margin_m  # (A, 3) per box: width, length, height
    rot = batch.ann_rotation_global
    upright = (rot[:, 2, 0] == 0) & (rot[:, 2, 1] == 0)  # local x, y take nothing of global z: a turn in x-y
    reach_sq = (np.hypot(half[:, 0], half[:, 1]) * (1 + 1e-9) + 1e-9) ** 2  # the grown footprint's circumcircle
    near = np.flatnonzero(~upright[box] | (rel[0] * rel[0] + rel[1] * rel[1] <= reach_sq[box]))  # tested exactly
    point, box, rel = point[near], box[near], [r[near] for r in rel]
    # box frame R^T (p - c), x along the length, y along the width; summed over the rows of R in order
    local_x, local_y = ((rot[box, 0, i] * rel[0] + rot[box, 1, i] * rel[1]) + rot[box, 2, i] * rel[2] for i in (0, 1))
    on = (np.abs(local_x) <= half[box, 1]) & (np.abs(local_y) <= half[box, 0])
    return point[on], box[on]


def box_offsets_m(inputs: FilterInputs) -> list[np.ndarray]:
    """x, y, z of p - c (global frame) for each `box_pairs` (point, box), one component array at a time."""
    point, box = inputs.box_pairs
    return [inputs.global_xyz_m[point, j] - inputs.batch.ann_center_global_m[box, j] for j in range(3)]


def doppler_keep(inputs: FilterInputs, params: DopplerParams) -> np.ndarray:
    """(N,) bool: |v_r,comp| within the tolerance, or within it of the radial velocity of a box the point is on."""
    return inputs.memo(("doppler", repr(params)), lambda: _doppler_keep(inputs, params)).copy()


def _doppler_keep(inputs: FilterInputs, params: DopplerParams) -> np.ndarray:
    v_r = inputs.radial_velocity_comp_mps
    keep = np.abs(v_r) <= params.velocity_tolerance_mps
    point, box = on_box_pairs(inputs, params.box_margin_m)
    v_box_global = inputs.batch.ann_velocity_global_mps[box]
    unknown = ~np.isfinite(v_box_global).all(axis=1)
    rot_radar_from_global = inputs.global_from_radar[point][:, :3, :3].transpose(0, 2, 1)
    v_box_radar = np.einsum("qij,qj->qi", rot_radar_from_global, np.nan_to_num(v_box_global))
    expected = np.sum(v_box_radar[:, :2] * inputs.radial_unit_radar[point], axis=1)
    agrees = unknown | (np.abs(v_r[point] - expected) <= params.velocity_tolerance_mps)
    keep[point[agrees]] = True
    return keep

"""Filter `doppler`: a radar point whose ego-motion compensated radial velocity agrees neither with static scenery
(0 m/s) nor with an annotated box whose footprint it lies on is dropped (ghosts, clutter).

The box's expected radial velocity is its devkit velocity (global frame) turned into the radar frame and projected
on the radar -> point direction. A point on a box of unknown velocity (NaN: no neighbouring annotation) is kept.
"""
from __future__ import annotations

import numba
import numpy as np

from star_vlm.config import DopplerParams
from star_vlm.filters.inputs import FilterInputs


def on_box_pairs(inputs: FilterInputs, margin_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(point, box) pairs where the point's global x-y position is inside the box footprint grown by margin_m."""
    return inputs.memo(("on_box_pairs", margin_m), lambda: _on_box_pairs(inputs, margin_m))


def _on_box_pairs(inputs: FilterInputs, margin_m: float) -> tuple[np.ndarray, np.ndarray]:
    batch = inputs.batch
    point, box = inputs.box_pairs
    half = batch.ann_size_wlh_m / 2 + margin_m  # (A, 3) per box: width, length, height
    rot = batch.ann_rotation_global
    upright = (rot[:, 2, 0] == 0) & (rot[:, 2, 1] == 0)  # local x, y take nothing of global z: a turn in x-y
    reach_sq = (np.hypot(half[:, 0], half[:, 1]) * (1 + 1e-9) + 1e-9) ** 2  # the grown footprint's circumcircle
    on = _on_footprint(point, box, inputs.global_xyz_m, batch.ann_center_global_m, np.ascontiguousarray(rot), half,
                       upright, reach_sq)
    return point[on], box[on]


@numba.njit(cache=True)
def _on_footprint(point: np.ndarray, box: np.ndarray, xyz: np.ndarray, centre: np.ndarray, rot: np.ndarray,
                  half: np.ndarray, upright: np.ndarray, reach_sq: np.ndarray) -> np.ndarray:
    """(Q,) bool per (point, box) pair: the point (global xyz) inside the box's grown footprint half (width,
    length) in the box frame R^T (p - c), x along the length, y along the width (the sums over the rows of R in
    order, no fast-math); an upright box only where p - c lies within the footprint's circumcircle (reach_sq)."""
    on = np.zeros(len(point), np.bool_)
    for q in range(len(point)):
        i, b = point[q], box[q]
        rx, ry = xyz[i, 0] - centre[b, 0], xyz[i, 1] - centre[b, 1]
        if upright[b] and not rx * rx + ry * ry <= reach_sq[b]:
            continue
        rz = xyz[i, 2] - centre[b, 2]
        local_x = (rot[b, 0, 0] * rx + rot[b, 1, 0] * ry) + rot[b, 2, 0] * rz
        local_y = (rot[b, 0, 1] * rx + rot[b, 1, 1] * ry) + rot[b, 2, 1] * rz
        on[q] = abs(local_x) <= half[b, 1] and abs(local_y) <= half[b, 0]
    return on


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

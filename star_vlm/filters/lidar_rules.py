"""Lidar-based radar filters: `lidar_neighbours` (Lin et al., IROS 2020) and `lidar_depth` (z-test against the
accumulated lidar depth). Both compare each radar point with the projected LIDAR_TOP points of its own keyframe;
a keyframe without lidar, or a point with too few lidar points around it, gets no verdict and is kept.

One k-d tree serves the whole batch: keyframes are laid side by side along u, each shifted by more than the search
reach, so no neighbour is ever taken from another keyframe; it holds only the lidar points in the grid cells around
the radar points (`nearby.rows_near`), the only ones a search within the reach can return.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from star_vlm.config import LidarDepthParams, LidarNeighboursParams
from star_vlm.data.lidar import LidarBatch
from star_vlm.filters.inputs import FilterInputs
from star_vlm.filters.nearby import ball_pairs, rows_near

GROUND_HEIGHT_M = 0.3  # lidar points lower than this in their ego frame are ground, ignored by the z-test


def _side_by_side(uv_px: np.ndarray, keyframe: np.ndarray, shift_px: float) -> np.ndarray:
    return np.column_stack([uv_px[:, 0] + keyframe * shift_px, uv_px[:, 1]])


def _shift_px(inputs: FilterInputs, reach_px: float) -> float:
    return float(inputs.batch.image_size_px[:, 0].max(initial=0.0)) + 4.0 * reach_px + 1.0


def lidar_neighbours_keep(inputs: FilterInputs, params: LidarNeighboursParams) -> np.ndarray:
    """(N,) bool: kept if at least agree_fraction of its (up to k) nearest lidar points within the range-dependent
    radius have |lidar depth - radar depth| <= the range-dependent tolerance; kept when it has none."""
    n = len(inputs)
    keep = np.ones(n, dtype=bool)
    lidar = inputs.lidar(params.sweeps, False)
    if not n or not len(lidar):
        return keep
    w = np.clip(inputs.range_m / params.range_far_m, 0.0, 1.0)
    radius = params.radius_near_px + (params.radius_far_px - params.radius_near_px) * w
    tolerance = params.tolerance_near_m + (params.tolerance_far_m - params.tolerance_near_m) * w
    reach = max(params.radius_near_px, params.radius_far_px)
    shift = _shift_px(inputs, reach)
    lidar_xy = _side_by_side(lidar.uv_px, lidar.keyframe, shift)
    radar_xy = _side_by_side(inputs.uv_px, inputs.keyframe, shift)
    rows = rows_near(lidar_xy, radar_xy, reach * (1 + 1e-9))  # the tree holds only lidar points some search can reach
    if not len(rows):
        return keep
    tree = cKDTree(lidar_xy[rows], balanced_tree=False, compact_nodes=False)
    dist, idx = tree.query(radar_xy, k=params.neighbours, distance_upper_bound=reach * (1 + 1e-9))
    dist, idx = dist.reshape(n, -1), np.append(rows, len(lidar))[idx.reshape(n, -1)]  # lidar rows; none: len(lidar)
    found = (idx < len(lidar)) & (dist <= radius[:, None])
    lidar_depth = lidar.depth_m[np.minimum(idx, len(lidar) - 1)]
    agree = found & (np.abs(lidar_depth - inputs.depth_m[:, None]) <= tolerance[:, None])
    count = found.sum(axis=1)
    return (count == 0) | (agree.sum(axis=1) >= params.agree_fraction * count)


def closer_lidar_counts(inputs: FilterInputs, lidar: LidarBatch, window_px: float,
                        margin_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(in_window, closer) per radar point: lidar points of its keyframe with |du|, |dv| <= window_px (ground
    removed), and how many of them are nearer than the radar depth by more than margin_m."""
    n = len(inputs)
    use = lidar.height_ego_m >= GROUND_HEIGHT_M
    uv, depth, owner = lidar.uv_px.compress(use, axis=0), lidar.depth_m[use], lidar.keyframe[use]
    if not n or not len(depth):
        return np.zeros(n, np.int64), np.zeros(n, np.int64)
    shift = _shift_px(inputs, window_px)
    radar, flat = ball_pairs(_side_by_side(uv, owner, shift), _side_by_side(inputs.uv_px, inputs.keyframe, shift),
                             window_px, p=np.inf)
    closer = np.bincount(radar, weights=depth[flat] < inputs.depth_m[radar] - margin_m, minlength=n)
    return np.bincount(radar, minlength=n), closer.astype(np.int64)


def lidar_depth_keep(inputs: FilterInputs, params: LidarDepthParams) -> np.ndarray:
    """(N,) bool: occluded when at least min_lidar_points lidar points in its window are closer by the margin."""
    return inputs.memo(("lidar_depth", repr(params)), lambda: _lidar_depth_keep(inputs, params)).copy()


def _lidar_depth_keep(inputs: FilterInputs, params: LidarDepthParams) -> np.ndarray:
    lidar = inputs.lidar(params.sweeps, params.move_with_boxes)
    _, closer = closer_lidar_counts(inputs, lidar, params.window_px, params.depth_margin_m)
    return closer < params.min_lidar_points

"""Filter `lidar_surface`: keep a radar point only where the lidar shows a surface there that the camera sees, and
the radar saw it before.

A 2-D radar reports no height, so each radar point is lifted to the surfaces LIDAR_TOP sees at its ground-plane
position (non-ground lidar points within a radius growing with range, at any height). A point is kept only if
- (surface) at least `min_surface_points` such lidar points exist: a point in free space is clutter or a ghost,
  and a point beyond the lidar's reach is not confirmed (dropped);
- (camera, optional: `visible_fraction` > 0) that share of them is camera-visible in a sparse z-buffer of the
  keyframe's projected non-ground lidar points (min depth per `cell_px` cell, spread over `window_cells` cells);
- (line of sight, `line_of_sight`) no lidar point within `shadow_tube_m` of the camera's ray to it (ground plane),
  nearer by more than `shadow_margin_m`, lies in the height band through which the camera sees the point's lidar
  surface (rays from the camera to the surface's lowest and highest lidar point, +- `shadow_band_m`): the truth
  scatterer may be anywhere on that surface, so a surface the camera sees only in part is dropped;
- (persistence) a static-looking point has a static-looking detection within a radius (global x-y, growing with
  range) in at least `min_persistent_sweeps` of the `history_sweeps` earlier radar sweeps: false alarms are
  uniform and independent sweep to sweep, surfaces are not (moving-looking points must match a box, next test);
- (doppler) on an annotated box of known velocity (footprint + `doppler.box_margin_m`) its compensated radial
  velocity matches that box, elsewhere it is static (within `doppler.velocity_tolerance_mps`);
- (boxes) the `boxes` rule keeps it (not behind an annotated box it is not on).
Batched over keyframes: k-d trees in the ground plane with keyframes side by side, scatter-min z-buffer and
min/max reductions with `np.minimum.at`; per keyframe only the table walk of the sweep readers is Python.
"""
from __future__ import annotations

import numpy as np
from scipy.ndimage import minimum_filter
from scipy.spatial import cKDTree

from star_vlm.config import LidarSurfaceParams
from star_vlm.data.lidar import LidarBatch
from star_vlm.filters.boxes import boxes_keep
from star_vlm.filters.doppler import on_box_pairs
from star_vlm.filters.inputs import FilterInputs
from star_vlm.filters.lidar_rules import GROUND_HEIGHT_M

KEYFRAME_SHIFT_M = 1.0e5  # keyframes side by side in the ground plane, farther apart than any search reach


def lidar_camera_xyz_m(lidar: LidarBatch, intrinsic: np.ndarray) -> np.ndarray:
    """(L, 3) camera-frame position of each projected lidar point, from its pixel and depth (the exact inverse)."""
    k_inv = np.linalg.inv(intrinsic)[lidar.keyframe]
    uv1 = np.column_stack([lidar.uv_px, np.ones(len(lidar))])
    return np.einsum("lij,lj->li", k_inv, uv1) * lidar.depth_m[:, None]


def ground_plane_xy(xyz_camera_m: np.ndarray, keyframe: np.ndarray, camera_from_global: np.ndarray) -> np.ndarray:
    """(N, 2) coordinates in the ground plane (orthogonal to global up, seen in each keyframe camera), keyframes
    shifted side by side."""
    up = camera_from_global[:, :3, 2]  # global z in each camera frame
    forward = np.array([0.0, 0.0, 1.0]) - up[:, 2:3] * up
    forward /= np.linalg.norm(forward, axis=1, keepdims=True)
    side = np.cross(up, forward)
    p = xyz_camera_m
    return np.column_stack([np.sum(p * forward[keyframe], axis=1) + keyframe * KEYFRAME_SHIFT_M,
                            np.sum(p * side[keyframe], axis=1)])


def camera_visible(lidar: LidarBatch, occluder: np.ndarray, image_size_px: np.ndarray, p: LidarSurfaceParams,
                   keyframes: int) -> np.ndarray:
    """(L,) bool: lidar point not deeper than the z-buffer of the `occluder` points around its pixel by
    depth_margin_m + depth_margin_rel * depth."""
    width, height = image_size_px.max(axis=0, initial=1.0)
    nu, nv = int(np.ceil(width / p.cell_px)), int(np.ceil(height / p.cell_px))
    cu = np.clip((lidar.uv_px[:, 0] // p.cell_px).astype(np.int64), 0, nu - 1)
    cv = np.clip((lidar.uv_px[:, 1] // p.cell_px).astype(np.int64), 0, nv - 1)
    cell = (lidar.keyframe * nv + cv) * nu + cu
    nearest = np.full(keyframes * nv * nu, np.inf)
    np.minimum.at(nearest, cell[occluder], lidar.depth_m[occluder])
    nearest = minimum_filter(nearest.reshape(keyframes, nv, nu), size=(1, p.window_cells[1], p.window_cells[0]),
                             mode="constant", cval=np.inf).ravel()
    return lidar.depth_m <= nearest[cell] + p.depth_margin_m + p.depth_margin_rel * lidar.depth_m


def _ball_pairs(tree: cKDTree, query: np.ndarray, radius: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    hits = tree.query_ball_point(query, r=radius)
    lengths = np.fromiter(map(len, hits), dtype=np.int64, count=len(query))
    flat = np.fromiter((i for h in hits for i in h), dtype=np.int64, count=int(lengths.sum()))
    return np.repeat(np.arange(len(query)), lengths), flat


def camera_height_m(lidar: LidarBatch, xyz_camera_m: np.ndarray, up_camera: np.ndarray, keyframes: int) -> np.ndarray:
    """(B,) camera height above the ego ground of each keyframe: the (lower) median over its lidar points of
    ego z - up . p (the same for every point of a rigid sweep); 0 where a keyframe has no lidar."""
    offset = lidar.height_ego_m - np.sum(xyz_camera_m * up_camera[lidar.keyframe], axis=1)
    order = np.lexsort((offset, lidar.keyframe))
    count = np.bincount(lidar.keyframe, minlength=keyframes)
    start = np.cumsum(count) - count
    out = np.zeros(keyframes)
    has = count > 0
    out[has] = offset[order[start[has] + (count[has] - 1) // 2]]
    return out


def occluded_from_camera(inputs: FilterInputs, rows: np.ndarray, lidar_xy: np.ndarray, lidar_height_m: np.ndarray,
                         camera_height: np.ndarray, low_m: np.ndarray, high_m: np.ndarray,
                         p: LidarSurfaceParams) -> np.ndarray:
    """(len(rows),) bool for the radar points `rows`: a lidar point within shadow_tube_m (ground plane) of the
    camera's ray to the radar point, nearer than its distance - shadow_margin_m, lies in the height band the camera
    looks through to see the point's lidar surface (its heights low_m .. high_m, +- shadow_band_m): it hides at
    least part of that surface."""
    n, tube, keyframe = len(rows), p.shadow_tube_m, inputs.keyframe[rows]
    cam_xy = np.column_stack([keyframe * KEYFRAME_SHIFT_M, np.zeros(n)])
    point_xy = ground_plane_xy(inputs.camera_xyz_m[rows], keyframe, inputs.batch.camera_from_global)
    length = np.linalg.norm(point_xy - cam_xy, axis=1)
    steps = np.floor(np.clip(length - p.shadow_margin_m, 0.0, p.shadow_reach_m) / tube).astype(np.int64)
    owner = np.repeat(np.arange(n), steps)
    along = (np.arange(int(steps.sum())) - np.repeat(np.cumsum(steps) - steps, steps) + 1) * tube
    direction = np.divide(point_xy - cam_xy, length[:, None], out=np.zeros((n, 2)), where=length[:, None] > 0)
    samples = cam_xy[owner] + along[:, None] * direction[owner]
    out = np.zeros(n, dtype=bool)
    if not len(samples) or not len(lidar_xy):
        return out
    sample, hit = _ball_pairs(cKDTree(lidar_xy, balanced_tree=False, compact_nodes=False), samples, tube)
    q = owner[sample]
    fraction = along[sample] / length[q]
    h_cam = camera_height[keyframe[q]]
    lo = h_cam + (low_m[rows][q] - h_cam) * fraction - p.shadow_band_m
    hi = h_cam + (high_m[rows][q] - h_cam) * fraction + p.shadow_band_m
    blocks = (lidar_height_m[hit] >= lo) & (lidar_height_m[hit] <= hi)
    out[q[blocks]] = True
    return out


def strict_doppler_keep(inputs: FilterInputs, p: LidarSurfaceParams) -> np.ndarray:
    """(N,) bool: on a box of known velocity it matches that box's radial velocity; on none it is static."""
    v_r = inputs.radial_velocity_comp_mps
    tol = p.doppler.velocity_tolerance_mps
    point, box = on_box_pairs(inputs, p.doppler.box_margin_m)
    v_box_global = inputs.batch.ann_velocity_global_mps[box]
    known = np.isfinite(v_box_global).all(axis=1)
    rot_radar_from_global = inputs.global_from_radar[point][:, :3, :3].transpose(0, 2, 1)
    v_box_radar = np.einsum("qij,qj->qi", rot_radar_from_global, np.nan_to_num(v_box_global))
    expected = np.sum(v_box_radar[:, :2] * inputs.radial_unit_radar[point], axis=1)
    on_known = np.zeros(len(inputs), dtype=bool)
    on_known[point[known]] = True
    keep = ~on_known & (np.abs(v_r) <= tol)
    keep[point[known & (np.abs(v_r[point] - expected) <= tol)]] = True
    keep[point[~known]] = True  # a box of unknown velocity agrees with anything
    return keep


def persistent(inputs: FilterInputs, rows: np.ndarray, p: LidarSurfaceParams) -> np.ndarray:
    """(len(rows),) bool for the radar points `rows`: moving-looking, or a static-looking detection within the
    persistence radius (global x-y) in at least min_persistent_sweeps of the history_sweeps earlier radar sweeps of
    its keyframe."""
    tol = p.doppler.velocity_tolerance_mps
    static = np.abs(inputs.radial_velocity_comp_mps[rows]) <= tol
    if p.min_persistent_sweeps == 0:
        return np.ones(len(rows), dtype=bool)
    history = inputs.earlier_radar(p.history_sweeps)
    still = np.abs(history.radial_velocity_comp_mps) <= tol
    side_by_side = lambda xy, k: np.column_stack([xy[:, 0] + k * KEYFRAME_SHIFT_M, xy[:, 1]])  # noqa: E731
    tree = cKDTree(side_by_side(history.xy_global_m[still], history.keyframe[still]), balanced_tree=False,
                   compact_nodes=False)
    radius = p.persistence_radius_m + p.persistence_radius_per_m * inputs.range_m[rows]
    point, hit = _ball_pairs(tree, side_by_side(inputs.global_xyz_m[rows, :2], inputs.keyframe[rows]), radius)
    base = int(history.sweep.max(initial=0)) + 1
    pairs = np.unique(point * base + history.sweep[still][hit])  # one vote per earlier sweep
    votes = np.bincount(pairs // base, minlength=len(rows))
    return ~static | (votes >= p.min_persistent_sweeps)


def lidar_surface_keep(inputs: FilterInputs, p: LidarSurfaceParams) -> np.ndarray:
    """(N,) bool: every test of the module docstring keeps it; a keyframe without lidar keeps nothing."""
    n = len(inputs)
    lidar = inputs.lidar(1, False)
    if not n or not len(lidar):
        return np.zeros(n, dtype=bool)
    batch = inputs.batch
    solid = lidar.height_ego_m >= GROUND_HEIGHT_M
    xyz = lidar_camera_xyz_m(lidar, batch.intrinsic)
    xy = ground_plane_xy(xyz, lidar.keyframe, batch.camera_from_global)
    idx = np.flatnonzero(solid)
    tree = cKDTree(xy[idx], balanced_tree=False, compact_nodes=False)
    radius = np.minimum(p.bev_radius_m + p.bev_radius_per_m * inputs.range_m, p.bev_radius_max_m)
    owner, hit = _ball_pairs(tree, ground_plane_xy(inputs.camera_xyz_m, inputs.keyframe, batch.camera_from_global),
                             radius)
    count = np.bincount(owner, minlength=n)
    keep = count >= p.min_surface_points
    if p.visible_fraction > 0:
        visible = camera_visible(lidar, solid, batch.image_size_px, p, len(batch))
        keep &= np.bincount(owner, weights=visible[idx[hit]], minlength=n) >= p.visible_fraction * count
    keep &= strict_doppler_keep(inputs, p) & boxes_keep(inputs, p.boxes)
    rows = np.flatnonzero(keep)  # the costlier tests on the survivors only
    keep[rows[~persistent(inputs, rows, p)]] = False
    if p.line_of_sight:
        height = lidar.height_ego_m[idx[hit]]
        low, high = np.full(n, np.inf), np.full(n, -np.inf)
        np.minimum.at(low, owner, height)
        np.maximum.at(high, owner, height)
        h_cam = camera_height_m(lidar, xyz, batch.camera_from_global[:, :3, 2], len(batch))
        rows = np.flatnonzero(keep)
        keep[rows[occluded_from_camera(inputs, rows, xy[idx], lidar.height_ego_m[idx], h_cam, low, high, p)]] = False
    return keep

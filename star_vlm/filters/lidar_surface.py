"""Filter `lidar_surface`: keep a radar point only where a surface stands at its place (LIDAR_TOP or an annotated
box shows it) and the camera sees enough of that surface over whatever stands in front of it.

A 2-D radar reports no height, so each radar point is lifted to the surfaces at its ground-plane position: the
annotated box whose footprint (+ `boxes.on_box_margin_m`) holds it, else the non-ground lidar points within a radius
growing with range (at any height). A point is kept only if
- (surface) it lies on a box or at least `min_surface_points` such lidar points exist: a point in free space is
  clutter or a ghost; a point beyond the lidar's reach is not confirmed (dropped) unless `keep_beyond_lidar`;
- (camera z-buffer, optional: `visible_fraction` > 0) that share of its lidar points passes a sparse z-buffer of
  the keyframe's projected non-ground lidar points (min depth per `cell_px` cell, spread over `window_cells` cells);
- (doppler) on a box of known velocity (footprint + `doppler.box_margin_m`) its compensated radial velocity matches
  that box, elsewhere it is static (within `doppler.velocity_tolerance_mps`);
- (boxes) on a box: the `boxes` rule keeps it (the camera ray at the radar's height enters no other box first);
- (in the image) on a box of known velocity: moved with it by +- `max_time_offset_s` (radar sweep vs camera) it
  still projects inside the image;
- (persistence, optional: `min_persistent_sweeps` > 0) a static-looking point has a static-looking detection
  within a radius (global x-y, growing with range) in that many of the `history_sweeps` earlier radar sweeps;
- (seen) at least `seen_fraction` of its surface's height band is in the camera's view (`star_vlm.filters.sight`):
  the band is its box's bottom..top, else the ground up to its highest lidar point within the radar's position
  scatter (the persistence radius; none there: within the search radius), as surfaces stand on the ground, where
  their base is the radar's strongest reflector; occluders are the lidar points on the camera's ray (their top up
  to one `lidar_ring_spacing_deg` ring over them) and the annotated boxes it crosses, never the point's own box,
  standing on the ground, nearer than the point by a self-shadow margin (`shadow_margin_m`; on a line-like lidar
  surface off boxes, the radar's errors carried along the ray at the surface's incidence,
  `sight.self_shadow_margin_m`); the image's top and bottom edges bound the view.
Batched over keyframes: grid-cell pair searches (`nearby.ball_pairs`) and bearing bins in the ground plane with
keyframes side by side, reductions with `np.minimum.at` / `np.maximum.at`, the per-point loops compiled (numba, no
fast-math: the same bits as their numpy references, tests/filters/test_compiled_paths.py); per keyframe only the table
walk of the sweep readers is Python.
"""
from __future__ import annotations

import numba
import numpy as np

from star_vlm.config import LidarSurfaceParams
from star_vlm.data.lidar import LidarBatch
from star_vlm.filters.boxes import boxes_keep
from star_vlm.filters.doppler import on_box_pairs
from star_vlm.filters.inputs import FilterInputs
from star_vlm.filters.lidar_rules import GROUND_HEIGHT_M
from star_vlm.filters.nearby import ball_pairs
from star_vlm.filters.sight import (
    KEYFRAME_SHIFT_M, beyond_lidar_reach, ground_plane_axes, ground_plane_xy, lowest_seen_height_boxes,
    lowest_seen_height_lidar, own_box, own_box_entry_m, seen_share, self_shadow_margin_m, stays_in_image,
    surface_incidence,
)

def lidar_camera_xyz_m(lidar: LidarBatch, intrinsic: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
    """(R, 3) camera-frame position of the projected lidar points `rows` (default: all), from pixel and depth (the
    exact inverse): (K^-1 (u, v, 1)) depth, one component at a time, the sum over u, v, 1 in order."""
    rows = np.arange(len(lidar)) if rows is None else rows
    k_inv = np.linalg.inv(intrinsic).reshape(-1, 9).T.copy()  # (9, B): entry (i, j) of every keyframe's K^-1
    b, u, v, depth = lidar.keyframe[rows], lidar.uv_px[rows, 0], lidar.uv_px[rows, 1], lidar.depth_m[rows]
    return np.column_stack([((k_inv[3 * i][b] * u + k_inv[3 * i + 1][b] * v) + k_inv[3 * i + 2][b] * 1.0) * depth
                            for i in range(3)])


def lidar_ground_xy(lidar: LidarBatch, intrinsic: np.ndarray, camera_from_global: np.ndarray,
                    rows: np.ndarray) -> np.ndarray:
    """(R, 2) `sight.ground_plane_xy` of `lidar_camera_xyz_m(lidar, intrinsic, rows)`, keyframes side by side: the
    same arithmetic in one compiled pass over the rows (no fast-math: the same bits; tests/filters check it)."""
    k_inv = np.ascontiguousarray(np.linalg.inv(intrinsic).reshape(-1, 9))  # (B, 9): entry (i, j) of each K^-1
    forward, side = ground_plane_axes(camera_from_global)
    return _ground_xy(np.asarray(rows, dtype=np.int64), lidar.keyframe, lidar.uv_px, lidar.depth_m, k_inv, forward,
                      side, KEYFRAME_SHIFT_M)


@numba.njit(cache=True)
def _ground_xy(rows: np.ndarray, keyframe: np.ndarray, uv_px: np.ndarray, depth_m: np.ndarray, k_inv: np.ndarray,
               forward: np.ndarray, side: np.ndarray, shift_m: float) -> np.ndarray:
    out = np.empty((len(rows), 2))
    for i in range(len(rows)):
        r = rows[i]
        b, u, v, depth = keyframe[r], uv_px[r, 0], uv_px[r, 1], depth_m[r]
        p0 = ((k_inv[b, 0] * u + k_inv[b, 1] * v) + k_inv[b, 2] * 1.0) * depth
        p1 = ((k_inv[b, 3] * u + k_inv[b, 4] * v) + k_inv[b, 5] * 1.0) * depth
        p2 = ((k_inv[b, 6] * u + k_inv[b, 7] * v) + k_inv[b, 8] * 1.0) * depth
        out[i, 0] = ((p0 * forward[b, 0] + p1 * forward[b, 1]) + p2 * forward[b, 2]) + b * shift_m
        out[i, 1] = (p0 * side[b, 0] + p1 * side[b, 1]) + p2 * side[b, 2]
    return out


def camera_visible(lidar: LidarBatch, occluder: np.ndarray, which: np.ndarray, image_size_px: np.ndarray,
                   p: LidarSurfaceParams) -> np.ndarray:
    """(len(which),) bool: lidar point `which` not deeper than the sparse z-buffer of the `occluder` points (min
    depth per cell_px cell, spread over window_cells cells around its own) by depth_margin_m + depth_margin_rel *
    depth. The z-buffer is kept as sorted occupied cells and read at the window's cells of the points asked."""
    width, height = image_size_px.max(axis=0, initial=1.0)
    nu, nv = int(np.ceil(width / p.cell_px)), int(np.ceil(height / p.cell_px))
    cu = np.clip((lidar.uv_px[:, 0] // p.cell_px).astype(np.int64), 0, nu - 1)
    cv = np.clip((lidar.uv_px[:, 1] // p.cell_px).astype(np.int64), 0, nv - 1)
    cell = (lidar.keyframe * nv + cv) * nu + cu
    order = np.argsort(cell[occluder], kind="stable")
    keys, first = np.unique(cell[occluder][order], return_index=True)
    if not len(keys):
        return np.ones(len(which), dtype=bool)
    nearest = np.minimum.reduceat(lidar.depth_m[occluder][order], first)
    best = np.full(len(which), np.inf)
    u0, v0, k0 = cu[which], cv[which], lidar.keyframe[which]
    half_u, half_v = p.window_cells[0] // 2, p.window_cells[1] // 2
    for dv in range(-half_v, p.window_cells[1] - half_v):  # the window's cells, each for every point at once
        for du in range(-half_u, p.window_cells[0] - half_u):
            u, v = u0 + du, v0 + dv
            key = (k0 * nv + v) * nu + u
            pos = np.minimum(np.searchsorted(keys, key), len(keys) - 1)
            found = (u >= 0) & (u < nu) & (v >= 0) & (v < nv) & (keys[pos] == key)
            best[found] = np.minimum(best[found], nearest[pos[found]])
    depth = lidar.depth_m[which]
    return depth <= best + p.depth_margin_m + p.depth_margin_rel * depth


def camera_height_m(lidar: LidarBatch, intrinsic: np.ndarray, up_camera: np.ndarray, keyframes: int) -> np.ndarray:
    """(B,) camera height above the ego ground of each keyframe: ego z - up . p of its first lidar point (p: its
    camera-frame position; the same for every point of a rigid sweep); 0 where a keyframe has no lidar."""
    first = np.searchsorted(lidar.keyframe, np.arange(keyframes))
    has = np.bincount(lidar.keyframe, minlength=keyframes) > 0
    out = np.zeros(keyframes)
    i = first[has]
    out[has] = lidar.height_ego_m[i] - np.sum(lidar_camera_xyz_m(lidar, intrinsic, i) * up_camera[has], axis=1)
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
    radius = p.persistence_radius_m + p.persistence_radius_per_m * inputs.range_m[rows]
    point, hit = ball_pairs(side_by_side(history.xy_global_m[still], history.keyframe[still]),
                            side_by_side(inputs.global_xyz_m[rows, :2], inputs.keyframe[rows]), radius)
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
    solid = np.flatnonzero(lidar.height_ego_m >= GROUND_HEIGHT_M)
    lidar_xy = lidar_ground_xy(lidar, batch.intrinsic, batch.camera_from_global, solid)
    point_xy = ground_plane_xy(inputs.camera_xyz_m, inputs.keyframe, batch.camera_from_global)
    radius = np.minimum(p.bev_radius_m + p.bev_radius_per_m * inputs.range_m, p.bev_radius_max_m)
    owner, hit = ball_pairs(lidar_xy, point_xy, radius)
    count = np.bincount(owner, minlength=n)
    own = own_box(inputs, p.boxes.on_box_margin_m)
    on_box = own >= 0
    keep = on_box | (count >= p.min_surface_points)
    if p.keep_beyond_lidar:  # no lidar there to deny a surface: the radar, boxes and the camera's horizon decide
        keep |= beyond_lidar_reach(inputs.keyframe, point_xy, lidar.keyframe[solid], lidar_xy,
                                   p.beyond_bearing_deg, p.beyond_margin_m)
    if p.visible_fraction > 0:
        visible = camera_visible(lidar, solid, solid[hit], batch.image_size_px, p)
        keep &= on_box | (np.bincount(owner, weights=visible, minlength=n) >= p.visible_fraction * count)
    keep &= strict_doppler_keep(inputs, p) & (~on_box | boxes_keep(inputs, p.boxes))
    keep &= stays_in_image(inputs, own, p.max_time_offset_s)
    rows = np.flatnonzero(keep)  # the costlier tests on the survivors only
    keep[rows[~persistent(inputs, rows, p)]] = False
    if p.seen_fraction > 0:
        rows = np.flatnonzero(keep)
        keep[rows[seen_share_of(inputs, p, rows, lidar, solid, lidar_xy, point_xy, owner, hit, own)
                  < p.seen_fraction]] = False
    return keep


def seen_share_of(inputs: FilterInputs, p: LidarSurfaceParams, rows: np.ndarray, lidar: LidarBatch,
                  solid: np.ndarray, lidar_xy: np.ndarray, point_xy: np.ndarray, owner: np.ndarray,
                  hit: np.ndarray, own: np.ndarray) -> np.ndarray:
    """(len(rows),) share of each radar point's surface band (its box's heights on a box, else the ground up to the
    highest of its lidar surface points within the radar's position scatter, `persistence_radius_m` +
    `persistence_radius_per_m` x range, of it, else the ground up to the highest in the search radius, else its
    own height) that the camera sees over the lidar and box occluders on its ray (`sight`; a point's own box and
    the lidar points on it never hide it; occluders within the self-shadow margin before it, `shadow_margin_m`, or
    on a line-like lidar surface off boxes the incidence-dependent `sight.self_shadow_margin_m`, are its own
    surface), within the image's top and bottom edges at its depth (level camera). solid: the non-ground lidar
    points (lidar_xy: theirs); owner, hit: the (radar point, solid lidar point) pairs of its surface; own: each
    radar point's box or -1."""
    batch, n = inputs.batch, len(inputs)
    h_cam = camera_height_m(lidar, batch.intrinsic, batch.camera_from_global[:, :3, 2], len(batch))
    ground_z = batch.camera_position_global_m[:, 2] - h_cam  # global z of each keyframe's ego ground
    low, high, high_near = np.zeros(n), np.full(n, -np.inf), np.full(n, -np.inf)  # from the ground up to the top
    np.maximum.at(high, owner, lidar.height_ego_m[solid[hit]])
    scatter_m = p.persistence_radius_m + p.persistence_radius_per_m * inputs.range_m  # the radar's position scatter
    close = np.linalg.norm(lidar_xy[hit] - point_xy[owner], axis=1) <= scatter_m[owner]
    np.maximum.at(high_near, owner[close], lidar.height_ego_m[solid[hit[close]]])
    high = np.where(np.isfinite(high_near), high_near, high)  # a neighbour's top is not the top at the point
    bare = ~np.isfinite(high)  # no surface (min_surface_points 0): the radar point's own height
    low[bare] = high[bare] = inputs.global_xyz_m[bare, 2] - ground_z[inputs.keyframe[bare]]
    on = own >= 0
    box_height = batch.ann_size_wlh_m[own[on], 2]
    low[on] = batch.ann_center_global_m[own[on], 2] - box_height / 2 - ground_z[inputs.keyframe[on]]
    high[on] = low[on] + box_height
    b = inputs.keyframe[rows]
    distance = np.linalg.norm(point_xy[rows] - np.column_stack([b * KEYFRAME_SHIFT_M, np.zeros(len(rows))]), axis=1)
    sin_incidence, line = surface_incidence(inputs.keyframe[rows], point_xy[rows], lidar_xy,
                                            *_pairs_of(rows, n, owner, hit))
    margin = self_shadow_margin_m(distance, sin_incidence, line & (own[rows] < 0), p.shadow_bearing_deg,
                                  p.shadow_margin_m)  # a box's own extent decides on a box (own_box_entry_m)
    nearer_than = np.minimum(distance - margin, own_box_entry_m(inputs, rows, own, p.boxes.on_box_margin_m))
    lowest = np.maximum(
        lowest_seen_height_lidar(b, point_xy[rows], nearer_than, lidar.keyframe[solid], lidar_xy,
                                 lidar.height_ego_m[solid], h_cam, p.shadow_bearing_deg, p.shadow_reach_m,
                                 p.lidar_ring_spacing_deg),
        lowest_seen_height_boxes(inputs, rows, own, h_cam, ground_z, margin))
    k = batch.intrinsic[b]
    depth_per_px = inputs.depth_m[rows] / k[:, 1, 1]  # heights at the point's depth within the image's rows
    highest = h_cam[b] + depth_per_px * k[:, 1, 2]
    lowest = np.maximum(lowest, h_cam[b] - depth_per_px * (batch.image_size_px[b, 1] - k[:, 1, 2]))
    return seen_share(low[rows], high[rows], lowest, highest)


def _pairs_of(rows: np.ndarray, n: int, owner: np.ndarray, hit: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The (radar point, lidar point) pairs of the radar points `rows` (of n), owners renumbered 0..len(rows)-1."""
    select = np.full(n, -1, dtype=np.int64)
    select[rows] = np.arange(len(rows))
    mine = select[owner] >= 0
    return select[owner[mine]], hit[mine]

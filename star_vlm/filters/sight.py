"""What part of a radar point's surface the camera sees, for the `lidar_surface` filter.

A 2-D radar reports no height: its scatterer is somewhere on the surface standing at its ground-plane position (the
heights LIDAR_TOP sees there, or the annotated box it lies on). Occluders are taken as standing on the ground up to
their top (cars, walls, kerbs, poles: what a driving scene holds), so an occluder of height h at ground-plane
distance d from the camera (height h_cam) hides every height below h_cam + L (h - h_cam) / d of a surface at
distance L on the same ray: the camera's horizon over its occluders. The lowest height the camera sees at the point
is the maximum of that over
- the non-ground lidar points in the ray's bearing bin and the two beside it (`lowest_seen_height_lidar`), nearer
  than the point by more than a margin and than the place where the ray enters the point's own box (a body never
  hides a point on itself: range noise puts radar points anywhere in their footprint); on a line-like lidar
  surface (`surface_incidence`) the margin follows the incidence (`self_shadow_margin_m`), so that a point behind
  the face of a wall or barrier row met at a grazing angle is hidden by the face;
- the annotated boxes the ground-plane ray crosses (2-D slab test), except the point's own; a box hides heights up
  to the bound at its entry or exit, whichever is higher (`lowest_seen_height_boxes`).
The seen share of the surface is the part of its height band between that lowest seen height and the highest
(`seen_share`). Vectorised over every point of a batch; keyframes lie side by side in the ground plane
(`KEYFRAME_SHIFT_M`).
"""
from __future__ import annotations

import numba
import numpy as np

from star_vlm.filters.boxes import bearing_cone_hits, slab_interval
from star_vlm.filters.doppler import on_box_pairs
from star_vlm.filters.inputs import FilterInputs

KEYFRAME_SHIFT_M = 1.0e5  # keyframes side by side in the ground plane, farther apart than any search reach
RADAR_RANGE_ACCURACY_M = 0.4  # ARS 408-21 data sheet, the coarser of its two scans: range +-0.40 m (far) ...
RADAR_AZIMUTH_ACCURACY_DEG = 0.3  # ... azimuth +-0.3 deg (near scan at boresight; far scan +-0.1 deg)
LINE_VARIANCE_RATIO = 4.0  # a surface is line-like (wall, barrier row, kerb) where its lidar points' ground-plane
#                            variance along their main axis is at least this many times that across it (std ratio 2)


def ground_plane_axes(camera_from_global: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(B, 3) forward and (B, 3) side unit axes of the ground plane (orthogonal to global up) in each keyframe
    camera frame."""
    up = camera_from_global[:, :3, 2]  # global z in each camera frame
    forward = np.array([0.0, 0.0, 1.0]) - up[:, 2:3] * up
    forward /= np.linalg.norm(forward, axis=1, keepdims=True)
    return forward, np.cross(up, forward)


def ground_plane_xy(xyz_camera_m: np.ndarray, keyframe: np.ndarray, camera_from_global: np.ndarray) -> np.ndarray:
    """(N, 2) coordinates in the ground plane (orthogonal to global up, seen in each keyframe camera: forward,
    side), keyframes shifted side by side."""
    forward, side = ground_plane_axes(camera_from_global)
    p = [xyz_camera_m[:, j] for j in range(3)]
    dot = lambda axis: (p[0] * axis[keyframe, 0] + p[1] * axis[keyframe, 1]) + p[2] * axis[keyframe, 2]  # noqa: E731
    return np.column_stack([dot(forward) + keyframe * KEYFRAME_SHIFT_M, dot(side)])


def own_box(inputs: FilterInputs, margin_m: float) -> np.ndarray:
    """(N,) the annotated box whose footprint (grown by margin_m) holds each radar point (the first of its
    keyframe's boxes where two overlap); -1 for none."""
    point, box = on_box_pairs(inputs, margin_m)
    out = np.full(len(inputs), -1, dtype=np.int64)
    first = np.unique(point, return_index=True)[1]  # pairs come by point, boxes in batch order
    out[point[first]] = box[first]
    return out


def ray_box_fractions(inputs: FilterInputs, point: np.ndarray, box: np.ndarray,
                      grow_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(t_in, t_out) per (point, box) pair: where the ground-plane ray from the camera to the radar point enters
    and leaves the box footprint (grown by grow_m), as fractions of the way (2-D slab test, upright boxes);
    t_in > t_out: missed."""
    batch = inputs.batch
    rot = batch.ann_rotation_global  # upright boxes: yaw only, the x-y block
    camera_x, camera_y = (batch.camera_position_global_m[inputs.keyframe[point], j] for j in (0, 1))
    to_box = (camera_x - batch.ann_center_global_m[box, 0], camera_y - batch.ann_center_global_m[box, 1])
    ray = (inputs.global_xyz_m[point, 0] - camera_x, inputs.global_xyz_m[point, 1] - camera_y)
    local = lambda v, i: rot[box, 0, i] * v[0] + rot[box, 1, i] * v[1]  # noqa: E731  (R^T v)_i
    origin = np.column_stack([local(to_box, 0), local(to_box, 1)])
    direction = np.column_stack([local(ray, 0), local(ray, 1)])
    return slab_interval(origin, direction, (batch.ann_size_wlh_m[:, [1, 0]] / 2 + grow_m)[box])


def bearing_may_cross(inputs: FilterInputs, point: np.ndarray, box: np.ndarray, grow_m: float = 0.0) -> np.ndarray:
    """(Q,) bool per (point, box) pair of one keyframe, True wherever the ground-plane ray from the camera to the
    point can cross the box footprint (grown by grow_m): its bearing from the camera is within asin(r / d) of the
    box centre's (r: the footprint's circumradius, d: the centre's distance; any bearing when d <= r)."""
    batch = inputs.batch
    camera_xy = batch.camera_position_global_m[:, :2]
    ray = inputs.global_xyz_m[:, :2] - camera_xy[inputs.keyframe]
    to_box = batch.ann_center_global_m[:, :2] - camera_xy[batch.ann_keyframe]
    radius = np.hypot(batch.ann_size_wlh_m[:, 0] / 2 + grow_m, batch.ann_size_wlh_m[:, 1] / 2 + grow_m)
    return bearing_cone_hits(np.arctan2(ray[:, 1], ray[:, 0]), np.arctan2(to_box[:, 1], to_box[:, 0]),
                             np.hypot(to_box[:, 0], to_box[:, 1]), radius, point, box)


def _bins_per_keyframe(bearing_bin_deg: float) -> int:
    """Bearing bins per keyframe, with room for the neighbours of the first and the last."""
    return int(np.ceil(2 * np.pi / np.radians(bearing_bin_deg))) + 3


def _bearing_bins(xy: np.ndarray, keyframe: np.ndarray, bearing_bin_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """(N,) ground-plane distance from the keyframe's camera and (N,) bearing bin, numbered across keyframes
    (keyframe x bins per keyframe + bin + 1), of ground-plane points side by side (`ground_plane_xy`)."""
    x, y = xy[:, 0] - keyframe * KEYFRAME_SHIFT_M, xy[:, 1]
    bearing = np.floor((np.arctan2(y, x) + np.pi) / np.radians(bearing_bin_deg)).astype(np.int64)
    return np.hypot(x, y), keyframe * _bins_per_keyframe(bearing_bin_deg) + bearing + 1


def lowest_seen_height_lidar(keyframe: np.ndarray, point_xy: np.ndarray, nearer_than_m: np.ndarray,
                             lidar_keyframe: np.ndarray, lidar_xy: np.ndarray, lidar_height_m: np.ndarray,
                             camera_height: np.ndarray, bearing_bin_deg: float, reach_m: float,
                             ring_spacing_deg: float) -> np.ndarray:
    """(P,) lowest height at each radar point (keyframe, ground-plane position point_xy) that the lidar occluders
    on its camera ray, nearer than nearer_than_m (ground plane, from the camera), leave in view; -inf where none is
    on the ray.

    A lidar point at ground-plane distance d and height h stands for an occluder whose top may be up to one ring
    higher (the next ring up passed over it): h + d tan(ring_spacing_deg). That top hides, at the point's distance
    L, every height below h_cam + L (top - h_cam) / d: the camera's horizon over the occluders. The occluders of
    a ray are the lidar points in its bearing bin (`bearing_bin_deg`) and the two beside it, within reach_m of the
    camera. One compiled pass (`_lowest_seen_in_bins`) buckets those lidar points by bin and takes, per ray and bin,
    the maximum of (top - h_cam) / d over the points whose key bin x 1e6 + d is at most bin x 1e6 + the ray's
    nearer_than_m (capped at 9e5 m): the same keys, and so the same values, as the sorted reference
    (`lowest_seen_height_lidar_sorted`)."""
    out = np.full(len(keyframe), -np.inf)
    if not len(keyframe) or not len(lidar_xy):
        return out
    length, point_group = _bearing_bins(point_xy, keyframe, bearing_bin_deg)
    distance, group = _bearing_bins(lidar_xy, lidar_keyframe, bearing_bin_deg)
    groups = max(int(group.max(initial=0)), int(point_group.max(initial=0))) + 2
    return _lowest_seen_in_bins(point_group, length, np.asarray(nearer_than_m, dtype=np.float64),
                                camera_height[keyframe], group, distance, np.asarray(lidar_height_m, dtype=np.float64),
                                camera_height[lidar_keyframe], float(np.tan(np.radians(ring_spacing_deg))),
                                float(reach_m), groups)


@numba.njit(cache=True)
def _lowest_seen_in_bins(point_group: np.ndarray, length: np.ndarray, nearer_than_m: np.ndarray, h_cam: np.ndarray,
                         group: np.ndarray, distance: np.ndarray, height: np.ndarray, lidar_h_cam: np.ndarray,
                         tan_ring: float, reach_m: float, groups: int) -> np.ndarray:
    """`lowest_seen_height_lidar` after the bearing bins: rays (point_group, length, nearer_than_m, h_cam) and lidar
    points (group, distance, height, lidar_h_cam: their keyframe camera's height) in bins 0..groups-1."""
    start = np.zeros(groups + 1, np.int64)
    for i in range(len(group)):
        if distance[i] > 0 and distance[i] <= reach_m:
            start[group[i] + 1] += 1
    start = np.cumsum(start)
    member, fill = np.empty(start[-1], np.int64), start[:-1].copy()
    for i in range(len(group)):
        if distance[i] > 0 and distance[i] <= reach_m:
            member[fill[group[i]]] = i
            fill[group[i]] += 1
    out = np.full(len(point_group), -np.inf)
    for q in range(len(point_group)):
        limit = nearer_than_m[q] if nearer_than_m[q] < 9.0e5 else 9.0e5
        for g in range(point_group[q] - 1, point_group[q] + 2):
            if g < 0 or g >= groups:
                continue
            key = g * 1.0e6 + limit
            best, found = -np.inf, False
            for j in range(start[g], start[g + 1]):
                i = member[j]
                if g * 1.0e6 + distance[i] <= key:
                    slope = ((height[i] + distance[i] * tan_ring) - lidar_h_cam[i]) / distance[i]
                    if slope > best or slope != slope:  # NaN propagates, as np.maximum
                        if best == best:
                            best = slope
                    found = True
            if found:
                bound = h_cam[q] + length[q] * best
                if (bound > out[q] or bound != bound) and out[q] == out[q]:
                    out[q] = bound
    return out


def beyond_lidar_reach(keyframe: np.ndarray, point_xy: np.ndarray, lidar_keyframe: np.ndarray,
                       lidar_xy: np.ndarray, bearing_bin_deg: float, margin_m: float) -> np.ndarray:
    """(P,) bool: the radar point lies farther from the camera (ground plane) than every lidar point of its
    keyframe in its bearing bin and the two beside it, by more than margin_m: the lidar cannot confirm or deny a
    surface there."""
    bins = _bins_per_keyframe(bearing_bin_deg)
    reach = np.zeros(max(int(keyframe.max(initial=0)), int(lidar_keyframe.max(initial=0))) * bins + 2 * bins)
    distance, group = _bearing_bins(lidar_xy, lidar_keyframe, bearing_bin_deg)
    np.maximum.at(reach, group, distance)
    length, group = _bearing_bins(point_xy, keyframe, bearing_bin_deg)
    return length > np.maximum.reduce([reach[group - 1], reach[group], reach[group + 1]]) + margin_m


def _segment_cummax(values: np.ndarray, start: np.ndarray) -> np.ndarray:
    """Running maximum of `values` restarted at each segment start (start[i]: first index of i's segment)."""
    out = values.copy()
    span = 1
    count = np.arange(len(values)) - start
    while span <= count.max(initial=0):  # doubling: after step k, out[i] = max over the 2^k values up to i
        reach = count >= span
        out[reach] = np.maximum(out[reach], out[np.flatnonzero(reach) - span])
        span *= 2
    return out


def surface_incidence(keyframe: np.ndarray, point_xy: np.ndarray, lidar_xy: np.ndarray, owner: np.ndarray,
                      hit: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(P,) |sin| of the angle between each radar point's camera ray and the main axis of its lidar surface points
    (the (owner, hit) pairs: ground-plane PCA of lidar_xy[hit] around point_xy[owner]), and (P,) bool: that surface
    is line-like (at least 3 points, variance ratio >= LINE_VARIANCE_RATIO); sin 1 where it is not."""
    n = len(point_xy)
    count = np.bincount(owner, minlength=n).astype(float)
    offset = lidar_xy[hit] - point_xy[owner]
    mean = [np.bincount(owner, offset[:, j], n) / np.maximum(count, 1.0) for j in (0, 1)]
    dx, dy = offset[:, 0] - mean[0][owner], offset[:, 1] - mean[1][owner]
    cxx, cyy, cxy = (np.bincount(owner, w, n) for w in (dx * dx, dy * dy, dx * dy))
    half, root = 0.5 * (cxx + cyy), np.sqrt(0.25 * (cxx - cyy) ** 2 + cxy ** 2)
    line = (count >= 3) & (half + root > LINE_VARIANCE_RATIO * np.maximum(half - root, 1e-12))
    axis = 0.5 * np.arctan2(2.0 * cxy, cxx - cyy)
    ray = np.arctan2(point_xy[:, 1], point_xy[:, 0] - keyframe * KEYFRAME_SHIFT_M)
    return np.where(line, np.abs(np.sin(axis - ray)), 1.0), line


def self_shadow_margin_m(distance_m: np.ndarray, sin_incidence: np.ndarray, line: np.ndarray,
                         bearing_bin_deg: float, max_margin_m: float) -> np.ndarray:
    """Along-ray margin before a radar point (ground-plane distance L = distance_m from the camera) inside which
    the occluders on its ray are taken as its own surface. On a line-like lidar surface met at incidence alpha (its
    face a line through the true scatterer) the face's own lidar points lie in front of the radar point by up to
    the radar's range error along the ray (RADAR_RANGE_ACCURACY_M) plus, per metre across the ray, 1 / tan alpha
    metres along it: across the ray the radar's azimuth error (L tan RADAR_AZIMUTH_ACCURACY_DEG) and the bearing
    window's reach (the ray's bin and the two beside it: up to L tan(2 bins) to a side). Capped at max_margin_m; a
    point farther behind the face is behind the surface (the far side or the joint of a barrier row seen at a
    grazing angle). Elsewhere max_margin_m."""
    s = np.clip(sin_incidence, 1e-6, 1.0)
    across_per_m = np.tan(np.radians(RADAR_AZIMUTH_ACCURACY_DEG)) + np.tan(np.radians(2.0 * bearing_bin_deg))
    across = distance_m * across_per_m
    along = RADAR_RANGE_ACCURACY_M + across * np.sqrt(1.0 - s ** 2) / s
    return np.where(line, np.minimum(along, max_margin_m), max_margin_m)


def lowest_seen_height_boxes(inputs: FilterInputs, rows: np.ndarray, own: np.ndarray, camera_height: np.ndarray,
                             ground_z_global_m: np.ndarray, margin_m: float | np.ndarray) -> np.ndarray:
    """(len(rows),) lowest height at each radar point (rows) that the annotated boxes its ground-plane camera ray
    crosses (not its own box `own`, up to margin_m before it: one value, or one per row) leave in view; -inf where
    none is crossed."""
    batch, out = inputs.batch, np.full(len(rows), -np.inf)
    point, box = inputs.box_pairs
    select = np.full(len(inputs), -1, dtype=np.int64)
    select[rows] = np.arange(len(rows))
    pair = np.flatnonzero((select[point] >= 0) & (box != own[point]))
    pair = pair[bearing_may_cross(inputs, point[pair], box[pair])]  # the others' rays miss the footprint
    point, box = point[pair], box[pair]
    t_in, t_out = ray_box_fractions(inputs, point, box)
    length = np.linalg.norm(inputs.global_xyz_m[point, :2] - batch.camera_position_global_m[inputs.keyframe[point], :2],
                            axis=1)
    t_in = np.maximum(t_in, 1e-3)  # a box around the camera hides from just in front of it
    margin = np.broadcast_to(np.asarray(margin_m, dtype=float), (len(rows),))[select[point]]
    t_out = np.minimum(t_out, 1.0 - margin / np.maximum(length, 1e-9))
    crosses = t_in <= t_out
    k = inputs.keyframe[point]
    h_cam = camera_height[k]
    top = batch.ann_center_global_m[box, 2] + batch.ann_size_wlh_m[box, 2] / 2 - ground_z_global_m[k]
    bound = np.maximum(h_cam + (top - h_cam) / t_in, h_cam + (top - h_cam) / np.maximum(t_out, 1e-3))
    np.maximum.at(out, select[point[crosses]], bound[crosses])
    return out


def own_box_entry_m(inputs: FilterInputs, rows: np.ndarray, own: np.ndarray, grow_m: float) -> np.ndarray:
    """(len(rows),) ground-plane distance from the camera at which the ray to each radar point enters the box the
    point lies on, its footprint grown by grow_m (inf for a point on no box, or whose ray misses it)."""
    out = np.full(len(rows), np.inf)
    on = np.flatnonzero(own[rows] >= 0)
    point = rows[on]
    t_in, t_out = ray_box_fractions(inputs, point, own[point], grow_m)
    length = np.linalg.norm(inputs.global_xyz_m[point, :2]
                            - inputs.batch.camera_position_global_m[inputs.keyframe[point], :2], axis=1)
    meets = (t_in <= t_out) & (t_in > 0)
    out[on[meets]] = t_in[meets] * length[meets]
    return out


def seen_share(low_m: np.ndarray, high_m: np.ndarray, lowest_seen_m: np.ndarray,
               highest_seen_m: np.ndarray) -> np.ndarray:
    """Share of each surface band low_m .. high_m inside the seen heights lowest_seen_m .. highest_seen_m; a band of
    one height: 1 where that height is seen, else 0."""
    span = high_m - low_m
    seen = np.minimum(high_m, highest_seen_m) - np.maximum(low_m, lowest_seen_m)
    flat = (low_m >= lowest_seen_m) & (low_m <= highest_seen_m)
    return np.where(span > 1e-6, np.clip(seen / np.where(span > 1e-6, span, 1.0), 0.0, 1.0), flat.astype(float))


def stays_in_image(inputs: FilterInputs, own: np.ndarray, offset_s: float) -> np.ndarray:
    """(N,) bool: a point on a box of known velocity, moved with it by +- offset_s (the radar sweep may be taken
    up to that long before or after the camera; ego motion is already in the poses, the body's is not), still
    projects inside the image in both cases; points on no box, or on a box of unknown velocity: True."""
    batch, out = inputs.batch, np.ones(len(inputs), dtype=bool)
    rows = np.flatnonzero(own >= 0)
    velocity = batch.ann_velocity_global_mps[own[rows]]
    rows, velocity = rows[np.isfinite(velocity).all(axis=1)], velocity[np.isfinite(velocity).all(axis=1)]
    b = inputs.keyframe[rows]
    m, k, size = batch.camera_from_global[b], batch.intrinsic[b], batch.image_size_px[b]
    for sign in (-1.0, 1.0):
        moved = inputs.global_xyz_m[rows] + sign * offset_s * velocity
        cam = np.einsum("nij,nj->ni", m[:, :3, :3], moved) + m[:, :3, 3]
        uvw = np.einsum("nij,nj->ni", k, cam)
        with np.errstate(divide="ignore", invalid="ignore"):
            u, v = uvw[:, 0] / uvw[:, 2], uvw[:, 1] / uvw[:, 2]
        out[rows] &= (cam[:, 2] > 0) & (u >= 0) & (u < size[:, 0]) & (v >= 0) & (v < size[:, 1])
    return out


def lowest_seen_height_lidar_sorted(keyframe: np.ndarray, point_xy: np.ndarray, nearer_than_m: np.ndarray,
                                    lidar_keyframe: np.ndarray, lidar_xy: np.ndarray, lidar_height_m: np.ndarray,
                                    camera_height: np.ndarray, bearing_bin_deg: float, reach_m: float,
                                    ring_spacing_deg: float) -> np.ndarray:
    """The sorted reference of `lowest_seen_height_lidar` (tests): the lidar points of the bins some ray looks
    through sorted by bin and distance, a running maximum of the slope per bin, looked up by binary search on one
    key per point (bin x 1e6 + distance)."""
    out = np.full(len(keyframe), -np.inf)
    if not len(keyframe) or not len(lidar_xy):
        return out
    length, point_group = _bearing_bins(point_xy, keyframe, bearing_bin_deg)
    asked = np.unique(np.concatenate([point_group - 1, point_group, point_group + 1]))
    distance, group = _bearing_bins(lidar_xy, lidar_keyframe, bearing_bin_deg)
    near = (distance > 0) & (distance <= reach_m) & np.isin(group, asked)  # only the bins some ray looks through
    group, distance = group[near], distance[near]
    if not len(group):
        return out
    top = lidar_height_m[near] + distance * np.tan(np.radians(ring_spacing_deg))
    slope = (top - camera_height[lidar_keyframe[near]]) / distance
    order = np.lexsort((distance, group))
    group, distance, slope = group[order], distance[order], slope[order]
    running = _segment_cummax(slope, np.searchsorted(group, group, side="left"))  # per bin, nearest first
    h_cam = camera_height[keyframe]
    key_all = group.astype(np.float64) * 1.0e6 + distance  # distances < 1e6 m: one sorted key for group + distance
    for offset in (-1, 0, 1):
        g = point_group + offset
        pos = np.searchsorted(key_all, g * 1.0e6 + np.minimum(nearer_than_m, 9.0e5), side="right") - 1
        valid = (pos >= 0) & (group[np.maximum(pos, 0)] == g)
        value = np.where(valid, running[np.maximum(pos, 0)], -np.inf)
        out = np.maximum(out, np.where(valid, h_cam + length * value, -np.inf))
    return out

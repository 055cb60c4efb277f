"""Road surface and lane markings on the ground plane (global z = 0), as pixel masks of one camera frame."""
from __future__ import annotations


import cv2
import numpy as np

from simradar.camera.pinhole import clip_polygon_near
from simradar.camera.raster import SHIFT_BITS, project_polygon
from simradar.geometry import RigidTransform
from simradar.object_cache import once_per_object
from simradar.world import LaneMarking, RoadGeometry

MAX_PIECE_M = 5.0  # markings are cut into pieces at most this long, so that far ones can be dropped


def marking_quads_global(marking: LaneMarking) -> np.ndarray:
    """(Q, 4, 3) painted quads of one marking on z = 0; dashes follow the arc length from the polyline's start."""
    pts = np.asarray(marking.points_global_m, dtype=float)[:, :2]
    if len(pts) < 2:
        return np.zeros((0, 4, 3))
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    total = arc[-1]
    breaks = [arc, np.arange(0.0, total, MAX_PIECE_M)]
    period = marking.dash_length_m + marking.gap_length_m
    dashed = marking.style == "dashed"
    if dashed:
        starts = np.arange(0.0, total, period)
        breaks += [starts, np.minimum(starts + marking.dash_length_m, total)]
    s = np.unique(np.concatenate(breaks))
    s = s[np.concatenate([np.diff(s) > 1e-6, [True]])]  # drop breakpoints closer than 1 um to the next (keeps the end)
    if len(s) < 2:
        return np.zeros((0, 4, 3))
    xy = np.stack([np.interp(s, arc, pts[:, 0]), np.interp(s, arc, pts[:, 1])], axis=-1)  # (B, 2) breakpoints
    tangent = np.diff(xy, axis=0) / np.diff(s)[:, None]  # (B - 1, 2) unit tangent of each piece
    # One normal per breakpoint (mean of the pieces meeting there), so consecutive quads share their edge exactly.
    vertex_t = np.concatenate([tangent[:1], tangent[:-1] + tangent[1:], tangent[-1:]])
    vertex_t /= np.linalg.norm(vertex_t, axis=1, keepdims=True)
    n = np.stack([-vertex_t[:, 1], vertex_t[:, 0]], axis=-1) * (0.5 * marking.width_m)
    painted = np.ones(len(s) - 1, bool)
    if dashed:
        painted = np.mod(0.5 * (s[:-1] + s[1:]), period) < marking.dash_length_m
    i = np.flatnonzero(painted)
    quad = np.stack([xy[i] + n[i], xy[i + 1] + n[i + 1], xy[i + 1] - n[i + 1], xy[i] - n[i]], axis=1)  # (Q, 4, 2)
    return np.concatenate([quad, np.zeros((*quad.shape[:2], 1))], axis=-1)


@once_per_object
def cached_marking_quads(marking: LaneMarking) -> np.ndarray:
    """`marking_quads_global(marking)`, once per LaneMarking object (read-only; a scene's snapshots share its road)."""
    quads = marking_quads_global(marking)
    quads.flags.writeable = False
    return quads


def _fixed_point(uv: np.ndarray) -> np.ndarray:
    return np.round(uv * (1 << SHIFT_BITS)).astype(np.int32)


def _project_clipped_each(polygons_camera_m: list[np.ndarray], intrinsic: np.ndarray,
                          near_m: float) -> list[np.ndarray | None]:
    """Each polygon clipped to z >= near_m and projected to fixed-point pixels; None where nothing is left."""
    out = []
    for poly in polygons_camera_m:
        clipped = clip_polygon_near(poly, near_m)
        out.append(_fixed_point(project_polygon(clipped, intrinsic)) if len(clipped) >= 3 else None)
    return out


def _project_clipped(polygons_camera_m: list[np.ndarray], intrinsic: np.ndarray, near_m: float) -> list[np.ndarray]:
    return [p for p in _project_clipped_each(polygons_camera_m, intrinsic, near_m) if p is not None]


def road_mask(
    road: RoadGeometry,
    camera_from_global: RigidTransform,
    intrinsic: np.ndarray,
    size_px: tuple[int, int],
    near_m: float,
) -> np.ndarray:
    """(H, W) uint8, 255 where the road surface polygons cover the image."""
    width_px, height_px = size_px
    mask = np.zeros((height_px, width_px), np.uint8)
    polys = [camera_from_global.apply(np.asarray(p, dtype=float)) for p in road.surface_polygons_global_m]
    for poly in _project_clipped(polys, intrinsic, near_m):  # one at a time: OpenCV fills overlaps even-odd
        cv2.fillPoly(mask, [poly], 255, cv2.LINE_8, SHIFT_BITS)
    return mask


@once_per_object
def _road_marking_quads(road: RoadGeometry) -> tuple[np.ndarray, np.ndarray]:
    """(Q, 4, 3) painted quads of all of `road`'s markings and (Q,) the index of the marking of each (ascending),
    once per RoadGeometry object."""
    parts = [cached_marking_quads(m) for m in road.markings]
    quads = np.concatenate(parts) if parts else np.zeros((0, 4, 3))
    owner = np.repeat(np.arange(len(parts)), [len(p) for p in parts])
    for a in (quads, owner):
        a.flags.writeable = False
    return quads, owner


def marking_mask(
    road: RoadGeometry,
    camera_from_global: RigidTransform,
    intrinsic: np.ndarray,
    size_px: tuple[int, int],
    near_m: float,
    range_m: float,
) -> np.ndarray:
    """(H, W) uint8, 255 on the painted lane markings nearer than `range_m` to the camera."""
    width_px, height_px = size_px
    mask = np.zeros((height_px, width_px), np.uint8)
    quads, owner = _road_marking_quads(road)  # all markings at once; filled one marking at a time below
    if not len(quads):
        return mask
    cam = camera_from_global.apply(quads.reshape(-1, 3)).reshape(-1, 4, 3)
    z = cam[..., 2]
    near_enough = np.einsum("qk,qk->q", cam[:, 0], cam[:, 0]) < range_m * range_m
    in_front = z.min(axis=1) >= near_m
    crossing = np.flatnonzero(near_enough & ~in_front & (z.max(axis=1) >= near_m))
    whole = np.flatnonzero(near_enough & in_front)
    projected = _fixed_point(project_polygon(cam[whole], intrinsic))
    bounds = np.searchsorted(owner[whole], np.arange(len(road.markings) + 1))
    clipped: dict[int, list[np.ndarray]] = {}
    for i, poly in zip(crossing.tolist(), _project_clipped_each(list(cam[crossing]), intrinsic, near_m)):
        if poly is not None:
            clipped.setdefault(int(owner[i]), []).append(poly)
    for j in range(len(road.markings)):  # one fill per marking: its quads only share edges, so even-odd is exact
        polys = list(projected[bounds[j] : bounds[j + 1]]) + clipped.get(j, [])
        if polys:
            cv2.fillPoly(mask, polys, 255, cv2.LINE_8, SHIFT_BITS)
    return mask

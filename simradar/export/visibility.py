"""Camera visibility truth: of true radar points (moved with their bodies to a camera frame's time) and of boxes.

Frames: radar (x forward, y left, z up) -> ego -> global at the radar time; each point is carried to the camera
time rigidly with its body; global -> ego -> camera (x right, y down, z forward) at the camera time.
"""
from __future__ import annotations

import cv2
import numpy as np

from simradar.camera.config import CameraConfig
from simradar.geometry import RigidTransform, project_to_pixels
from simradar.radar.config import RadarConfig
from simradar.world import KIND_CLUTTER, KIND_GHOST, Boxes, EgoState

NEAR_PLANE_M = 0.05  # points closer to the camera than this along the optical axis are not "in front"
_BOX_EDGES = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4], [0, 4], [1, 5], [2, 6], [3, 7]])


def global_from_camera(ego: EgoState, camera: CameraConfig) -> RigidTransform:
    """camera -> global at the ego pose `ego`."""
    return ego.pose.compose(camera.extrinsic)


def carry_with_bodies(
    points_global_m: np.ndarray, body_ids: np.ndarray, boxes_from: Boxes, boxes_to: Boxes
) -> tuple[np.ndarray, np.ndarray]:
    """Move (N, 3) global points rigidly with their bodies from the pose in `boxes_from` to the pose in `boxes_to`.

    Points whose body is not a box of `boxes_from` (static scenery, none) stay where they are. Returns the moved
    points and (N,) bool `known`: False where the body is in `boxes_from` but missing from `boxes_to`.
    """
    points = np.array(points_global_m, dtype=float, copy=True)
    known = np.ones(len(points), dtype=bool)
    index_from = {b: i for i, b in enumerate(boxes_from.ids)}
    index_to = {b: i for i, b in enumerate(boxes_to.ids)}
    src = np.array([index_from.get(b, -1) for b in body_ids], dtype=int)
    dst = np.array([index_to.get(b, -1) for b in body_ids], dtype=int)
    moving = src >= 0
    known[moving & (dst < 0)] = False
    sel = np.flatnonzero(moving & (dst >= 0))
    if len(sel):
        s, d = src[sel], dst[sel]
        yaw_from, yaw_to = boxes_from.yaw_global_rad[s], boxes_to.yaw_global_rad[d]
        rel = points[sel] - boxes_from.center_global_m[s]
        # p_body = Rz(yaw_from)^T (p - c_from); p_to = Rz(yaw_to) p_body + c_to: a planar rotation by the yaw change.
        dyaw = yaw_to - yaw_from
        c, sn = np.cos(dyaw), np.sin(dyaw)
        moved = np.stack([c * rel[:, 0] - sn * rel[:, 1], sn * rel[:, 0] + c * rel[:, 1], rel[:, 2]], axis=-1)
        points[sel] = moved + boxes_to.center_global_m[d]
    return points, known


def visible_in_depth(
    points_global_m: np.ndarray, ego: EgoState, camera: CameraConfig, depth_m: np.ndarray, tol_m: float, tol_rel: float
) -> np.ndarray:
    """(N,) bool: in front of the camera, inside the image, and depth <= depth map + tol_m + tol_rel * depth.

    A depth-map pixel of 0 (no surface) hides nothing. Pixel (0, 0) is the centre of the top-left pixel.
    """
    points_camera = global_from_camera(ego, camera).inverse().apply(np.asarray(points_global_m, float).reshape(-1, 3))
    uv, depth = project_to_pixels(points_camera, camera.intrinsic)
    in_front = depth > NEAR_PLANE_M
    height, width = depth_m.shape
    with np.errstate(invalid="ignore"):
        col = np.floor(np.where(in_front, uv[:, 0], -1.0) + 0.5)
        row = np.floor(np.where(in_front, uv[:, 1], -1.0) + 0.5)
    inside = in_front & (col >= 0) & (col < width) & (row >= 0) & (row < height)
    ci, ri = col[inside].astype(int), row[inside].astype(int)
    surface = depth_m[ri, ci]
    unhidden = (surface <= 0) | (depth[inside] <= surface + tol_m + tol_rel * depth[inside])
    visible = np.zeros(len(points_camera), dtype=bool)
    visible[np.flatnonzero(inside)[unhidden]] = True
    return visible


def radar_points_visible(
    position_radar_m: np.ndarray,
    kind: np.ndarray,
    body_id: np.ndarray,
    radar_ego: EgoState,
    radar_vehicles: Boxes,
    camera_ego: EgoState,
    camera_vehicles: Boxes,
    radar: RadarConfig,
    camera: CameraConfig,
    depth_m: np.ndarray,
    tol_m: float,
    tol_rel: float,
) -> np.ndarray:
    """(N,) `visible` truth of true radar points at the radar time in the camera frame with depth map `depth_m`."""
    points_global = radar_ego.pose.compose(radar.extrinsic).apply(np.asarray(position_radar_m, float).reshape(-1, 3))
    moved, known = carry_with_bodies(points_global, np.asarray(body_id), radar_vehicles, camera_vehicles)
    visible = visible_in_depth(moved, camera_ego, camera, depth_m, tol_m, tol_rel)
    kind = np.asarray(kind)
    return visible & known & (kind != KIND_CLUTTER) & (kind != KIND_GHOST)


def projected_box_areas_px(boxes: Boxes, ego: EgoState, camera: CameraConfig) -> np.ndarray:
    """(N,) image-plane area in px^2 of each box's projection (convex hull, box clipped to the near plane).

    Not clipped to the image: the part of a box outside the image counts as not visible.
    """
    if len(boxes) == 0:
        return np.zeros(0)
    to_camera = global_from_camera(ego, camera).inverse()
    corners = to_camera.apply(boxes.corners_global_m.reshape(-1, 3)).reshape(-1, 8, 3)
    a, b = corners[:, _BOX_EDGES[:, 0]], corners[:, _BOX_EDGES[:, 1]]  # (N, 12, 3)
    za, zb = a[..., 2], b[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (NEAR_PLANE_M - za) / (zb - za)
    crossing = (za - NEAR_PLANE_M) * (zb - NEAR_PLANE_M) < 0
    cut = a + np.where(crossing, t, 0.0)[..., None] * (b - a)
    areas = np.zeros(len(boxes))
    for i in range(len(boxes)):
        pts = np.concatenate([corners[i][corners[i][:, 2] >= NEAR_PLANE_M], cut[i][crossing[i]]])
        if len(pts) < 3:
            continue
        uv, _ = project_to_pixels(pts, camera.intrinsic)
        hull = cv2.convexHull(uv.astype(np.float32))
        areas[i] = float(cv2.contourArea(hull))
    return areas


def _pixel_counts(instance_map: np.ndarray, values: np.ndarray) -> np.ndarray:
    """(N,) how many pixels of `instance_map` hold each of `values` (np.unique sorts the uint16 map by radix:
    several times faster than np.bincount, which first widens the map to int64)."""
    present, counts = np.unique(instance_map, return_counts=True)
    if not len(values) or not len(present):
        return np.zeros(len(values), np.int64)
    at = np.minimum(np.searchsorted(present, values), len(present) - 1)
    return np.where(present[at] == values, counts[at], 0)


def box_visible_fractions(
    boxes: Boxes, instance_indices: np.ndarray, instance_map: np.ndarray, ego: EgoState, camera: CameraConfig
) -> np.ndarray:
    """(N,) fraction in [0, 1] of each box's projected area covered by its own pixels in `instance_map`."""
    areas = projected_box_areas_px(boxes, ego, camera)
    pixels = _pixel_counts(instance_map, np.asarray(instance_indices, dtype=np.int64))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(areas > 0, np.clip(pixels / areas, 0.0, 1.0), 0.0)


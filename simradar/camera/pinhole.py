"""Pinhole geometry of a camera on the ego: frame changes, pixel rays, face planes and near-plane clipping.

Camera frame: x right, y down, z forward (optical axis). Pixel (0, 0) is the centre of the top-left pixel.
Pure functions, no drawing.
"""
from __future__ import annotations

import numpy as np

from simradar.camera.config import CameraConfig
from simradar.geometry import RigidTransform, project_to_pixels
from simradar.world import EgoState


def camera_from_global(ego: EgoState, camera: CameraConfig) -> RigidTransform:
    """global -> camera: inverse of (ego -> global) o (camera -> ego)."""
    # 1. camera -> ego (extrinsic), 2. ego -> global (ego pose); the inverse takes global points into the camera.
    return ego.pose.compose(camera.extrinsic).inverse()


def project_global_points(
    points_global_m: np.ndarray, ego: EgoState, camera: CameraConfig
) -> tuple[np.ndarray, np.ndarray]:
    """(N, 3) global points -> ((N, 2) pixels (u, v), (N,) depth along the optical axis, m).

    Pixels are NaN where depth <= 0."""
    points_camera_m = camera_from_global(ego, camera).apply(np.asarray(points_global_m, dtype=float).reshape(-1, 3))
    return project_to_pixels(points_camera_m, camera.intrinsic)


def pixels_to_rays(uv_px: np.ndarray, intrinsic: np.ndarray) -> np.ndarray:
    """(N, 2) pixels -> (N, 3) camera-frame rays scaled to z = 1: the point at depth z on the ray is z * ray."""
    uv_px = np.asarray(uv_px, dtype=float).reshape(-1, 2)
    fx, fy, cx, cy = intrinsic[0, 0], intrinsic[1, 1], intrinsic[0, 2], intrinsic[1, 2]
    return np.stack([(uv_px[:, 0] - cx) / fx, (uv_px[:, 1] - cy) / fy, np.ones(len(uv_px))], axis=-1)


def ray_grid(intrinsic: np.ndarray, rotation: np.ndarray, size_px: tuple[int, int]) -> tuple[np.ndarray, ...]:
    """x, y, z (each (H, W) float64) of `rotation` @ the camera-frame ray (z = 1) of every pixel centre (u, v):
    rotation @ K^-1 (u, v, 1) is affine in (u, v), so each component is one broadcast sum (no (H, W, 3) stack)."""
    width_px, height_px = size_px
    m = np.asarray(rotation, dtype=float) @ np.linalg.inv(intrinsic)
    u, v = np.arange(width_px, dtype=float)[None, :], np.arange(height_px, dtype=float)[:, None]
    return tuple((v * m[i, 1] + m[i, 2]) + u * m[i, 0] for i in range(3))


def plane_inverse_depth(normal_camera: np.ndarray, offset_m: np.ndarray, intrinsic: np.ndarray) -> np.ndarray:
    """(F, 3) coefficients (a, b, c) with 1 / z = a u + b v + c on the planes n . p = d (camera frame).

    `normal_camera` (F, 3), `offset_m` (F,) = d. For a point z * ray(u, v) on the plane, z (n . ray) = d, and
    n . ray is affine in (u, v). Pixels whose ray misses the plane in front of the camera get 1 / z <= 0.
    """
    n = np.asarray(normal_camera, dtype=float).reshape(-1, 3)
    d = np.asarray(offset_m, dtype=float).reshape(-1)
    fx, fy, cx, cy = intrinsic[0, 0], intrinsic[1, 1], intrinsic[0, 2], intrinsic[1, 2]
    a = n[:, 0] / fx
    b = n[:, 1] / fy
    c = n[:, 2] - a * cx - b * cy
    return np.stack([a, b, c], axis=-1) / d[:, None]


def clip_polygon_near(polygon_camera_m: np.ndarray, near_m: float) -> np.ndarray:
    """Sutherland-Hodgman clip of one (K, 3) camera-frame polygon to z >= near_m; (K', 3), K' may be 0."""
    p = np.asarray(polygon_camera_m, dtype=float)
    q = np.roll(p, -1, axis=0)  # edge i runs p[i] -> q[i]
    inside_p, inside_q = p[:, 2] >= near_m, q[:, 2] >= near_m
    dz = q[:, 2] - p[:, 2]
    t = (near_m - p[:, 2]) / np.where(inside_p != inside_q, dz, 1.0)  # used only on edges that cross the plane
    crossing = p + t[:, None] * (q - p)
    crossing[:, 2] = near_m
    # Per edge: emit its start if inside, then the crossing point if the edge crosses the plane.
    emitted = np.stack([p, crossing], axis=1)  # (K, 2, 3)
    keep = np.stack([inside_p, inside_p != inside_q], axis=1)  # (K, 2)
    return emitted[keep]

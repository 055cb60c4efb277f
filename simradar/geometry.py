"""Pure geometry: rigid transforms, quaternions (w, x, y, z as nuScenes) and the pinhole model.

Frames (all right-handed, metres):
  global  x east, y north, z up (highway-env's y points the other way and is flipped on the way in)
  ego     x forward, y left, z up; origin at the rear-axle centre on the ground (as nuScenes)
  sensor  radar: x forward, y left, z up; camera: x right, y down, z forward (optical axis)
Arrays of points are (N, 3); nothing here does I/O.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Rotation taking camera-frame vectors (x right, y down, z forward) to a forward-looking body frame (x fwd, y left, z up).
BODY_FROM_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def rotation_z(yaw_rad: float) -> np.ndarray:
    """(3, 3) rotation about +z by `yaw_rad` (counter-clockwise seen from above)."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_ypr(yaw_rad: float, pitch_rad: float, roll_rad: float) -> np.ndarray:
    """(3, 3) rotation Rz(yaw) @ Ry(pitch) @ Rx(roll) (intrinsic z-y'-x'')."""
    cp, sp = np.cos(pitch_rad), np.sin(pitch_rad)
    cr, sr = np.cos(roll_rad), np.sin(roll_rad)
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return rotation_z(yaw_rad) @ ry @ rx


def quaternion_from_rotation(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) with w >= 0 for a (3, 3) rotation matrix."""
    m = np.asarray(rotation, dtype=float)
    tr = np.trace(m)
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    q = np.asarray(q)
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def rotation_from_quaternion(q_wxyz: np.ndarray) -> np.ndarray:
    """(3, 3) rotation matrix of a quaternion (w, x, y, z); normalised first."""
    w, x, y, z = np.asarray(q_wxyz, dtype=float) / np.linalg.norm(q_wxyz)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


@dataclass(frozen=True)
class RigidTransform:
    """p_parent = rotation @ p_child + translation_m: maps child-frame points into the parent frame."""

    rotation: np.ndarray  # (3, 3)
    translation_m: np.ndarray  # (3,)

    @staticmethod
    def from_yaw(yaw_rad: float, translation_m) -> "RigidTransform":
        return RigidTransform(rotation_z(yaw_rad), np.asarray(translation_m, dtype=float))

    def apply(self, points_m: np.ndarray) -> np.ndarray:
        """(N, 3) child-frame points -> (N, 3) parent-frame points."""
        return np.asarray(points_m) @ self.rotation.T + self.translation_m

    def rotate(self, vectors: np.ndarray) -> np.ndarray:
        """(N, 3) child-frame free vectors (velocities, directions) -> parent frame."""
        return np.asarray(vectors) @ self.rotation.T

    def inverse(self) -> "RigidTransform":
        rt = self.rotation.T
        return RigidTransform(rt, -rt @ self.translation_m)

    def compose(self, inner: "RigidTransform") -> "RigidTransform":
        """self o inner: first `inner` (grandchild -> child), then self (child -> parent)."""
        return RigidTransform(self.rotation @ inner.rotation, self.rotation @ inner.translation_m + self.translation_m)

    @property
    def quaternion_wxyz(self) -> np.ndarray:
        return quaternion_from_rotation(self.rotation)


def intrinsic_matrix(fx_px: float, fy_px: float, cx_px: float, cy_px: float) -> np.ndarray:
    """(3, 3) pinhole camera matrix."""
    return np.array([[fx_px, 0.0, cx_px], [0.0, fy_px, cy_px], [0.0, 0.0, 1.0]])


def project_to_pixels(points_camera_m: np.ndarray, intrinsic: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N, 3) camera-frame points -> ((N, 2) pixel (u, v), (N,) depth along the optical axis in m).

    Pixel (0, 0) is the centre of the top-left pixel, as in the nuScenes devkit. Depth <= 0 gives non-finite pixels.
    """
    p = np.asarray(points_camera_m, dtype=float)
    depth_m = p[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = (p @ intrinsic.T)[:, :2] / depth_m[:, None]
    uv[depth_m <= 0] = np.nan
    return uv, depth_m


_FOOTPRINT_SX = np.array([1, 1, -1, -1]) * 0.5  # front-left, front-right, rear-right, rear-left
_FOOTPRINT_SY = np.array([1, -1, -1, 1]) * 0.5
_FACE_SZ = np.array([1, 1, 1, 1, -1, -1, -1, -1]) * 0.5  # top face, then bottom face


def box_footprint(center_m: np.ndarray, size_wlh_m: np.ndarray, yaw_rad: np.ndarray) -> np.ndarray:
    """(N, 4, 2) ground-plane corners (x, y) of boxes given (N, 3) centres, (N, 3) sizes [width, length, height]
    and (N,) yaws: front-left, front-right, rear-right, rear-left (clockwise seen from above)."""
    center_m = np.atleast_2d(center_m)
    w, l = np.atleast_2d(size_wlh_m).T[:2]
    lx, ly = l[:, None] * _FOOTPRINT_SX, w[:, None] * _FOOTPRINT_SY
    c, s = np.cos(yaw_rad)[:, None], np.sin(yaw_rad)[:, None]
    return np.stack([c * lx - s * ly + center_m[:, 0, None], s * lx + c * ly + center_m[:, 1, None]], axis=-1)


def box_corners(center_m: np.ndarray, size_wlh_m: np.ndarray, yaw_rad: np.ndarray) -> np.ndarray:
    """(N, 8, 3) corners of boxes given (N, 3) centres, (N, 3) sizes [width, length, height] and (N,) yaws.

    Corner order (box frame x forward along length, y left, z up): 0-3 top face, 4-7 bottom face, each
    front-left, front-right, rear-right, rear-left; both faces have the `box_footprint` x, y.
    """
    center_m = np.atleast_2d(center_m)
    xy = box_footprint(center_m, size_wlh_m, yaw_rad)
    z = np.atleast_2d(size_wlh_m)[:, 2, None] * _FACE_SZ + center_m[:, 2, None]
    return np.concatenate([np.concatenate([xy, xy], axis=1), z[..., None]], axis=-1)


def rigid_point_velocity(
    points_m: np.ndarray, center_m: np.ndarray, velocity_center_mps: np.ndarray, yaw_rate_radps: np.ndarray
) -> np.ndarray:
    """(N, 3) velocity of points on planar rigid bodies: v_center + omega_z x (p - c), all in one frame."""
    r = np.asarray(points_m) - np.asarray(center_m)
    w = np.asarray(yaw_rate_radps, dtype=float).reshape(-1)
    cross = np.stack([-w * r[:, 1], w * r[:, 0], np.zeros(len(r))], axis=-1)
    return np.asarray(velocity_center_mps) + cross

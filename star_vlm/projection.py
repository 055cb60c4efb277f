"""Radar points -> camera pixels with the time-aware chain of the devkit's `map_pointcloud_to_image`.

Frame changes, one matrix each (numbered as in the devkit):
  1. radar -> ego at the radar time       (radar calibrated_sensor)
  2. ego at the radar time -> global      (ego_pose of the radar sample_data)
  3. global -> ego at the camera time     (inverse ego_pose of the camera sample_data)
  4. ego at the camera time -> camera     (inverse camera calibrated_sensor)
  5. camera -> pixels                     (intrinsic, divide by depth)
Kept: depth > min_depth_m and border < u < W - border, border < v < H - border (the devkit's rule, border 1 px).
Pure numpy, no I/O; arrays are (N, 3) points and (N, 2) pixels.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from star_vlm.data.records import CameraFrame, RadarSweep


def invert_rigid(matrix: np.ndarray) -> np.ndarray:
    """Inverse of a (4, 4) rigid transform."""
    out = np.eye(4)
    rot = matrix[:3, :3]
    out[:3, :3] = rot.T
    out[:3, 3] = -rot.T @ matrix[:3, 3]
    return out


def camera_from_sensor(sensor_ego_from_sensor: np.ndarray, sensor_global_from_ego: np.ndarray,
                       camera: CameraFrame) -> np.ndarray:
    """(4, 4) transform of steps 1-4: sensor frame at its own time -> camera frame at the camera time."""
    return (invert_rigid(camera.ego_from_camera) @ invert_rigid(camera.global_from_ego)
            @ sensor_global_from_ego @ sensor_ego_from_sensor)


def apply_transform(matrix: np.ndarray, points_m: np.ndarray) -> np.ndarray:
    """(4, 4) transform applied to (N, 3) points."""
    return points_m @ matrix[:3, :3].T + matrix[:3, 3]


def pinhole(points_camera_m: np.ndarray, intrinsic: np.ndarray) -> np.ndarray:
    """Step 5: (N, 3) camera-frame points -> (N, 2) pixels (u right, v down); depth must be non-zero."""
    uvw = points_camera_m @ intrinsic.T
    return uvw[:, :2] / uvw[:, 2:3]


def in_image(uv_px: np.ndarray, depth_m: np.ndarray, width_px: int, height_px: int, min_depth_m: float,
             border_px: float) -> np.ndarray:
    """(N,) bool: in front by more than min_depth_m and strictly inside the image less a border."""
    return ((depth_m > min_depth_m) & (uv_px[:, 0] > border_px) & (uv_px[:, 0] < width_px - border_px)
            & (uv_px[:, 1] > border_px) & (uv_px[:, 1] < height_px - border_px))


@dataclass(frozen=True)
class ProjectedRadar:
    """Radar points of a keyframe (all sweeps) that land in the camera image, one row per point."""

    uv_px: np.ndarray  # (N, 2) pixels in the original image
    depth_m: np.ndarray  # (N,) camera-frame z
    points: np.ndarray  # (N, 18) radar-frame rows of the pcd (RADAR_COLUMNS)
    pcd_row: np.ndarray  # (N,) row in the sweep's pcd
    sweep_index: np.ndarray  # (N,) index into KeyframeRecord.sweeps (0 = keyframe sweep)


def project_sweep(sweep: RadarSweep, camera: CameraFrame, min_depth_m: float = 1.0,
                  border_px: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(uv_px (N, 2), depth_m (N,), kept (N,) bool) for every point of one sweep."""
    xyz = sweep.points[:, :3]
    cam = apply_transform(camera_from_sensor(sweep.ego_from_radar, sweep.global_from_ego, camera), xyz)
    depth = cam[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = pinhole(cam, camera.intrinsic)
    kept = in_image(uv, depth, camera.width_px, camera.height_px, min_depth_m, border_px)
    return uv, depth, kept


def camera_from_global(camera: CameraFrame) -> np.ndarray:
    """(4, 4) global -> camera frame at the camera time (steps 3-4)."""
    return invert_rigid(camera.ego_from_camera) @ invert_rigid(camera.global_from_ego)


_CORNER_SIGNS = np.array([[1, 1, 1], [1, -1, 1], [1, -1, -1], [1, 1, -1],
                          [-1, 1, 1], [-1, -1, 1], [-1, -1, -1], [-1, 1, -1]], dtype=float)  # (8, 3)


def box_corners_m(center_m: np.ndarray, size_wlh_m: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """(M, 8, 3) corners of boxes (devkit `Box.corners` order: x along length, y along width, z up)."""
    half_lwh = 0.5 * size_wlh_m[:, [1, 0, 2]]  # (M, 3)
    local = _CORNER_SIGNS[None, :, :] * half_lwh[:, None, :]  # (M, 8, 3)
    r = rotation[:, None, :, :]  # (M, 1, 3, 3): the sum over j in einsum's order, without einsum's set-up
    return (r[..., 0] * local[..., 0:1] + r[..., 1] * local[..., 1:2] + r[..., 2] * local[..., 2:3]
            + center_m[:, None, :])


def perturb_extrinsic(ego_from_sensor: np.ndarray, yaw_error_rad: float, translation_error_m) -> np.ndarray:
    """(4, 4) sensor -> ego with an extra yaw about the sensor's own z axis and a translation added in the ego frame."""
    c, s = np.cos(yaw_error_rad), np.sin(yaw_error_rad)
    yaw = np.eye(4)
    yaw[:2, :2] = [[c, -s], [s, c]]
    out = ego_from_sensor @ yaw
    out[:3, 3] = out[:3, 3] + np.asarray(translation_error_m, dtype=float)
    return out


def interpolate_rigid(t_us: float, t0_us: float, m0: np.ndarray, t1_us: float, m1: np.ndarray) -> np.ndarray:
    """(4, 4) pose at t_us, linear in translation and in yaw, between (t0, m0) and (t1, m1); extrapolates outside.

    Pitch and roll are taken from the nearer pose (ground vehicles: they barely change over a sweep period).
    """
    a = 0.0 if t1_us == t0_us else (t_us - t0_us) / (t1_us - t0_us)
    near = m0 if a < 0.5 else m1
    yaw0, yaw1 = np.arctan2(m0[1, 0], m0[0, 0]), np.arctan2(m1[1, 0], m1[0, 0])
    dyaw = (yaw1 - yaw0 + np.pi) % (2 * np.pi) - np.pi
    yaw_near = np.arctan2(near[1, 0], near[0, 0])
    delta = yaw0 + a * dyaw - yaw_near
    c, s = np.cos(delta), np.sin(delta)
    out = near.copy()
    out[:3, :3] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ near[:3, :3]
    out[:3, 3] = m0[:3, 3] + a * (m1[:3, 3] - m0[:3, 3])
    return out


def _rotate(matrices: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """(N, 3) rows each multiplied by its own (N, 3, 3) matrix."""
    return matrices[:, :, 0] * rows[:, 0:1] + matrices[:, :, 1] * rows[:, 1:2] + matrices[:, :, 2] * rows[:, 2:3]


def project_batch(points_m: np.ndarray, camera_from_sensor_m: np.ndarray, intrinsic: np.ndarray,
                  image_size_px: np.ndarray, min_depth_m: float = 1.0,
                  border_px: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Steps 1-5 for many keyframes at once, one transform and camera per row: (uv_px (N, 2), depth_m (N,), kept (N,)).

    points_m (N, 3) sensor frame; camera_from_sensor_m (N, 4, 4); intrinsic (N, 3, 3); image_size_px (N, 2) W, H.
    """
    cam = _rotate(camera_from_sensor_m[:, :3, :3], points_m) + camera_from_sensor_m[:, :3, 3]
    uvw = _rotate(intrinsic, cam)
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = uvw[:, :2] / uvw[:, 2:3]
    kept = in_image(uv, cam[:, 2], image_size_px[:, 0], image_size_px[:, 1], min_depth_m, border_px)
    return uv, cam[:, 2], kept


BOX_NEAR_M = 0.1  # a box corner counts as in front of the camera beyond this depth (project_boxes_batch)


def boxes_behind_camera(center_global_m: np.ndarray, size_wlh_m: np.ndarray, camera_from_global_m: np.ndarray,
                        near_m: float = BOX_NEAR_M) -> np.ndarray:
    """(M,) bool: boxes whose every corner is certainly at depth <= near_m (centre depth + half diagonal, with a
    1 um margin far above rounding), for which project_boxes_batch gives (0, 0, 0, 0) and not valid; M boxes with one
    camera each (M, 4, 4). NaN inputs are never behind (they take the full projection)."""
    row = camera_from_global_m[:, 2]  # (M, 4): the depth row
    depth = row[:, 0] * center_global_m[:, 0] + row[:, 1] * center_global_m[:, 1] + row[:, 2] * center_global_m[:, 2]
    radius = 0.5 * np.sqrt((size_wlh_m * size_wlh_m).sum(axis=1))
    return depth + row[:, 3] + radius < near_m - 1e-6


def project_boxes_batch(corners_global_m: np.ndarray, camera_from_global_m: np.ndarray, intrinsic: np.ndarray,
                        image_size_px: np.ndarray, near_m: float = BOX_NEAR_M) -> tuple[np.ndarray, np.ndarray]:
    """Box projection with one camera per box: corners (M, 8, 3), camera_from_global_m (M, 4, 4), intrinsic
    (M, 3, 3), image_size_px (M, 2) -> (xyxy (M, 4), valid (M,)). Corners run along the last axis (M, 3, 8) so the
    min / max over them are contiguous reductions."""
    cam = camera_from_global_m[:, :3, :3] @ corners_global_m.transpose(0, 2, 1) + camera_from_global_m[:, :3, 3:4]
    front = cam[:, 2] > near_m  # (M, 8)
    uvw = intrinsic @ cam  # (M, 3, 8)
    with np.errstate(divide="ignore", invalid="ignore"):
        u, v = uvw[:, 0] / uvw[:, 2], uvw[:, 1] / uvw[:, 2]
    xyxy = np.stack([np.where(front, u, np.inf).min(axis=1), np.where(front, v, np.inf).min(axis=1),
                     np.where(front, u, -np.inf).max(axis=1), np.where(front, v, -np.inf).max(axis=1)], axis=1)
    xyxy = np.clip(xyxy, 0, np.tile(image_size_px, 2)).reshape(-1, 4)
    valid = front.any(axis=1) & (xyxy[:, 2] > xyxy[:, 0]) & (xyxy[:, 3] > xyxy[:, 1])
    xyxy[~valid] = 0.0
    return xyxy, valid

"""Radar points -> camera pixels with the time-aware chain of the devkit's `map_pointcloud_to_image`.

Frame changes, one matrix each (numbered as in the devkit):
  1. radar -> ego at the radar time       (radar calibrated_sensor)
  2. ego at the radar time -> global      (ego_pose of the radar sample_data)
  3. global -> ego at the camera time     (inverse ego_pose of the camera sample_data)
  4. ego at the camera time -> camera     (inverse camera calibrated_sensor)
  5. camera -> pixels                     (intrinsic, divide by depth)
Kept: depth > min_depth_m and border < u < W - border, border < v < H - border (the devkit's rule, border 1 px).
Pure geometry, no I/O; arrays are (N, 3) points and (N, 2) pixels. The batched steps exist twice: in numpy with one
matrix per row (`project_batch`, `boxes_behind_camera` + `box_corners_m` + `project_boxes_batch`: the reference)
and compiled with numba, each row reading its matrix through an index (`project_indexed`, `project_boxes_indexed`:
the pipeline's path); tests/pipeline/test_projection_compiled.py checks both give the same bits.
"""
from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from numba import types
from numba.extending import intrinsic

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


# --- compiled twins of the batched steps (same bits as the numpy reference above) ------------------------------
# Elementwise numpy arithmetic is reproduced operation by operation (numba without fast-math contracts nothing;
# error_model "numpy": x / 0.0 gives +-inf or NaN as in numpy). The two (3, 3) @ (3, 8) products of
# project_boxes_batch go through numpy's matmul, i.e. BLAS: the OpenBLAS of numpy's x86-64 wheels (0.3.31 here,
# its dgemm kernel for an FMA3 CPU) computes each entry as the fused chain fma(a2, b2, fma(a1, b1, a0 * b0)), which
# `_dot3_blas` writes out. tests/pipeline/test_projection_compiled.py checks the bits where numpy does so; a BLAS
# that rounds otherwise gives boxes that differ from the numpy reference by rounding only.


@intrinsic
def _fma(typingctx, a, b, c):
    """a * b + c rounded once (IEEE fused multiply-add)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        return builder.fma(*args)
    return sig, codegen


@numba.njit(cache=True)
def _dot3_blas(a0, a1, a2, b0, b1, b2):
    """One entry of a k = 3 matrix product as OpenBLAS's dgemm computes it."""
    return _fma(a2, b2, _fma(a1, b1, a0 * b0))


@numba.njit(cache=True, error_model="numpy")
def _project_indexed(points_m, transforms, transform_row, intrinsic, image_size_px, camera_row, min_depth_m,
                     border_px):
    n = points_m.shape[0]
    uv = np.empty((n, 2))
    depth = np.empty(n)
    kept = np.empty(n, dtype=np.bool_)
    for i in range(n):
        m, k, b = transforms[transform_row[i]], intrinsic[camera_row[i]], camera_row[i]
        x, y, z = points_m[i, 0], points_m[i, 1], points_m[i, 2]
        cx = m[0, 0] * x + m[0, 1] * y + m[0, 2] * z + m[0, 3]  # _rotate's order, then the translation
        cy = m[1, 0] * x + m[1, 1] * y + m[1, 2] * z + m[1, 3]
        cz = m[2, 0] * x + m[2, 1] * y + m[2, 2] * z + m[2, 3]
        w = k[2, 0] * cx + k[2, 1] * cy + k[2, 2] * cz
        u = (k[0, 0] * cx + k[0, 1] * cy + k[0, 2] * cz) / w
        v = (k[1, 0] * cx + k[1, 1] * cy + k[1, 2] * cz) / w
        uv[i, 0], uv[i, 1], depth[i] = u, v, cz
        kept[i] = ((cz > min_depth_m) and (u > border_px) and (u < image_size_px[b, 0] - border_px)
                   and (v > border_px) and (v < image_size_px[b, 1] - border_px))
    return uv, depth, kept


def project_indexed(points_m: np.ndarray, transforms: np.ndarray, transform_row: np.ndarray, intrinsic: np.ndarray,
                    image_size_px: np.ndarray, camera_row: np.ndarray, min_depth_m: float = 1.0,
                    border_px: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`project_batch(points_m, transforms[transform_row], intrinsic[camera_row], image_size_px[camera_row], ...)`
    compiled, without the (N, 4, 4) gathers: points_m (N, 3) sensor frame, transforms (T, 4, 4) sensor -> camera,
    intrinsic (B, 3, 3), image_size_px (B, 2) W, H; transform_row, camera_row (N,) int64."""
    return _project_indexed(np.ascontiguousarray(points_m, dtype=np.float64),
                            np.ascontiguousarray(transforms, dtype=np.float64), np.asarray(transform_row, np.int64),
                            np.ascontiguousarray(intrinsic, dtype=np.float64),
                            np.ascontiguousarray(image_size_px, dtype=np.float64), np.asarray(camera_row, np.int64),
                            float(min_depth_m), float(border_px))


@numba.njit(cache=True)
def _clip(x, high):
    """np.clip(x, 0, high) of a non-NaN x (a -0.0 stays -0.0, as in numpy)."""
    x = 0.0 if x < 0.0 else x
    return high if x > high else x


_CORNER_SIGNS_C = np.ascontiguousarray(_CORNER_SIGNS)


@numba.njit(cache=True, error_model="numpy")
def _project_boxes_indexed(center_m, size_wlh_m, rotation, camera_row, camera_from_global_m, intrinsic,
                           image_size_px, near_m, signs):
    n = center_m.shape[0]
    xyxy = np.zeros((n, 4))
    valid = np.zeros(n, dtype=np.bool_)
    corner = np.empty(3)
    for i in range(n):
        b = camera_row[i]
        c, k, r = camera_from_global_m[b], intrinsic[b], rotation[i]
        sw, sl, sh = size_wlh_m[i, 0], size_wlh_m[i, 1], size_wlh_m[i, 2]
        # boxes_behind_camera: the centre's depth plus the half diagonal
        depth = c[2, 0] * center_m[i, 0] + c[2, 1] * center_m[i, 1] + c[2, 2] * center_m[i, 2]
        if depth + c[2, 3] + 0.5 * np.sqrt(sw * sw + sl * sl + sh * sh) < near_m - 1e-6:
            continue
        h0, h1, h2 = 0.5 * sl, 0.5 * sw, 0.5 * sh  # box_corners_m: length, width, height halves
        u_min, v_min, u_max, v_max = np.inf, np.inf, -np.inf, -np.inf
        front_any, nan_seen = False, False
        for j in range(8):
            l0, l1, l2 = signs[j, 0] * h0, signs[j, 1] * h1, signs[j, 2] * h2
            for a in range(3):
                corner[a] = r[a, 0] * l0 + r[a, 1] * l1 + r[a, 2] * l2 + center_m[i, a]
            cx = _dot3_blas(c[0, 0], c[0, 1], c[0, 2], corner[0], corner[1], corner[2]) + c[0, 3]
            cy = _dot3_blas(c[1, 0], c[1, 1], c[1, 2], corner[0], corner[1], corner[2]) + c[1, 3]
            cz = _dot3_blas(c[2, 0], c[2, 1], c[2, 2], corner[0], corner[1], corner[2]) + c[2, 3]
            if not cz > near_m:
                continue
            front_any = True
            w = _dot3_blas(k[2, 0], k[2, 1], k[2, 2], cx, cy, cz)
            u = _dot3_blas(k[0, 0], k[0, 1], k[0, 2], cx, cy, cz) / w
            v = _dot3_blas(k[1, 0], k[1, 1], k[1, 2], cx, cy, cz) / w
            if u != u or v != v:
                nan_seen = True  # numpy's min / max propagate it and the box ends not valid
            u_min, u_max = (u if u < u_min else u_min), (u if u > u_max else u_max)  # ties keep the first, as numpy
            v_min, v_max = (v if v < v_min else v_min), (v if v > v_max else v_max)
        if not front_any or nan_seen:
            continue
        x0, y0 = _clip(u_min, image_size_px[b, 0]), _clip(v_min, image_size_px[b, 1])
        x1, y1 = _clip(u_max, image_size_px[b, 0]), _clip(v_max, image_size_px[b, 1])
        if x1 > x0 and y1 > y0:
            xyxy[i, 0], xyxy[i, 1], xyxy[i, 2], xyxy[i, 3] = x0, y0, x1, y1
            valid[i] = True
    return xyxy, valid


def project_boxes_indexed(center_m: np.ndarray, size_wlh_m: np.ndarray, rotation: np.ndarray,
                          camera_row: np.ndarray, camera_from_global_m: np.ndarray, intrinsic: np.ndarray,
                          image_size_px: np.ndarray, near_m: float = BOX_NEAR_M) -> tuple[np.ndarray, np.ndarray]:
    """(xyxy (M, 4), valid (M,)) of M boxes, compiled: `project_boxes_batch(box_corners_m(...),
    camera_from_global_m[camera_row], ...)` where `boxes_behind_camera` keeps the box, (0, 0, 0, 0) and not valid
    where it culls it (what the projection gives there). Boxes: centre, size, (M, 3, 3) rotation, global frame;
    camera_row (M,) int64 into B cameras: camera_from_global_m (B, 4, 4), intrinsic (B, 3, 3), image_size_px (B, 2)."""
    return _project_boxes_indexed(np.ascontiguousarray(center_m, dtype=np.float64),
                                  np.ascontiguousarray(size_wlh_m, dtype=np.float64),
                                  np.ascontiguousarray(rotation, dtype=np.float64), np.asarray(camera_row, np.int64),
                                  np.ascontiguousarray(camera_from_global_m, dtype=np.float64),
                                  np.ascontiguousarray(intrinsic, dtype=np.float64),
                                  np.ascontiguousarray(image_size_px, dtype=np.float64), float(near_m),
                                  _CORNER_SIGNS_C)

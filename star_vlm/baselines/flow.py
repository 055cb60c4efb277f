"""A classical, language-free baseline: dense optical flow plus flat-ground geometry.

For a queried pixel in the last frame of a record, with the camera at height H over a flat ground and the
intrinsics at the working resolution (camera frame x right, y down, z forward):
  1. ego forward travel D (m) between the frames: a ground pixel at row v (depth Z = fy H / (v - cy)) moves by
     d = (v - cy) D / (Z + D) pixels under pure forward translation, so D = d Z / ((v - cy) - d);
  2. depth Z (m) of the query: from its ground-contact row r (the first row below it that moves like the ground),
     Z = fy H / (r - cy);
  3. range rate: looming (the divergence of an affine flow fit around the pixel) gives the previous depth of a
     fronto-parallel patch, Z_prev = Z / (1 - div / 2); with the pixel's previous position from the flow, the
     ranges R = Z sqrt(1 + x^2 + y^2) of both frames give the radial velocity (R - R_prev) / dt;
  4. motion state: the point's velocity after removing the ego's (flow residual against a static point at depth
     Z, and the depth change against D) compared with a speed threshold.
Yaw rate and pitch are ignored: that is part of what the baseline shows.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class FlowGeometry:
    """Camera geometry at the working resolution."""

    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float
    camera_height_m: float = 1.51


@dataclass(frozen=True)
class FlowEstimate:
    """What the baseline infers at one pixel."""

    ego_speed_mps: float  # forward speed of the camera
    depth_m: float  # along the optical axis
    radial_velocity_mps: float  # d|P|/dt of the point relative to the camera (> 0 receding)
    object_speed_mps: float  # speed of the point after removing ego motion
    moving: bool


def dense_flow_px(previous_gray: np.ndarray, current_gray: np.ndarray) -> np.ndarray:
    """(H, W, 2) displacement (px) of each CURRENT-frame pixel since the previous frame.

    OpenCV's DIS optical flow (medium preset): unlike Farneback it keeps tracking low-contrast road texture under
    the tens-of-pixels displacements of a car at highway speed.
    """
    backward = cv2.DISOpticalFlow_create(cv2.DISOPTICAL_FLOW_PRESET_MEDIUM).calc(current_gray, previous_gray, None)
    return -backward


def ground_displacement_px(u_px: np.ndarray, v_px: np.ndarray, forward_m: float, geometry: FlowGeometry) -> np.ndarray:
    """(N, 2) displacement (px, previous -> current frame) of static ground points seen at current pixels (u, v)
    after the camera moved `forward_m` straight ahead: offset * D / (Z + D), Z = fy H / (v - cy)."""
    g = geometry
    du, dv = np.asarray(u_px, float) - g.cx_px, np.asarray(v_px, float) - g.cy_px
    depth_m = g.fy_px * g.camera_height_m / dv
    ratio = forward_m / (depth_m + forward_m)
    return np.stack([du * ratio, dv * ratio], axis=-1)


def estimate_ego_forward_m(flow_px: np.ndarray, geometry: FlowGeometry, min_rows_below_horizon: int = 45,
                           band_fraction: float = 0.45) -> float:
    """Forward travel (m) between the two frames from the vertical flow of the central road band just below the
    horizon (rows cy + min_rows .. cy + band_fraction (H - cy): far enough for small displacements, near enough for
    texture): D = d Z / (dv - d) per sample, median over samples."""
    h, w = flow_px.shape[:2]
    v0 = int(geometry.cy_px + min_rows_below_horizon)
    v1 = int(geometry.cy_px + max(band_fraction * (h - geometry.cy_px), min_rows_below_horizon + 8))
    rows = np.arange(v0, min(v1, h), 2)
    cols = np.arange(int(0.4 * w), int(0.6 * w), 8)
    if len(rows) == 0 or len(cols) == 0:
        return 0.0
    vv, uu = np.meshgrid(rows, cols, indexing="ij")
    dv = vv - geometry.cy_px
    d = flow_px[vv, uu, 1]
    depth_m = geometry.fy_px * geometry.camera_height_m / dv
    with np.errstate(divide="ignore", invalid="ignore"):
        forward = d * depth_m / (dv - d)
    forward = forward[np.isfinite(forward)]
    return float(np.median(forward)) if len(forward) else 0.0


def _affine_flow(flow_px: np.ndarray, u: int, v: int, half: int) -> tuple[np.ndarray, float]:
    """Least-squares affine fit of the flow in a (2 half + 1)^2 patch: (displacement at the centre (2,) px,
    divergence of the displacement field, dimensionless)."""
    h, w = flow_px.shape[:2]
    v0, v1, u0, u1 = max(v - half, 0), min(v + half + 1, h), max(u - half, 0), min(u + half + 1, w)
    vv, uu = np.mgrid[v0:v1, u0:u1]
    a = np.stack([np.ones(vv.size), (uu - u).ravel(), (vv - v).ravel()], axis=1)
    patch = flow_px[v0:v1, u0:u1].reshape(-1, 2)
    coef, *_ = np.linalg.lstsq(a, patch, rcond=None)  # rows: offset, d/du, d/dv
    return coef[0], float(coef[1, 0] + coef[2, 1])


def contact_row_px(
    flow_px: np.ndarray, u: int, v: int, forward_m: float, geometry: FlowGeometry, tolerance: float = 0.15
) -> int | None:
    """First row below (u, v) whose flow matches the static-ground model (relative error < tolerance) for 3 rows."""
    h = flow_px.shape[0]
    start = max(v + 1, int(np.ceil(geometry.cy_px)) + 2)
    rows = np.arange(start, h)
    if len(rows) < 3 or forward_m <= 0.02:
        return None
    expected = ground_displacement_px(np.full(len(rows), u), rows, forward_m, geometry)
    measured = flow_px[rows, u]
    err = np.linalg.norm(measured - expected, axis=1) / np.maximum(np.linalg.norm(expected, axis=1), 0.5)
    good = err < tolerance
    run = good[:-2] & good[1:-1] & good[2:]
    hits = np.flatnonzero(run)
    return int(rows[hits[0]]) if len(hits) else None


def estimate_at_pixel(
    flow_px: np.ndarray,
    u_px: float,
    v_px: float,
    geometry: FlowGeometry,
    forward_m: float,
    dt_s: float,
    moving_threshold_mps: float = 2.0,
    fallback_depth_m: float = 40.0,
    patch_half_px: int = 7,
) -> FlowEstimate:
    """Depth, radial velocity and motion state at current-frame pixel (u, v) from the displacement field
    (px, previous -> current) of two frames `dt_s` apart, the camera having moved `forward_m` in between."""
    g = geometry
    h, w = flow_px.shape[:2]
    u, v = min(max(int(round(u_px)), 0), w - 1), min(max(int(round(v_px)), 0), h - 1)
    row = contact_row_px(flow_px, u, v, forward_m, g)
    if row is None and v > g.cy_px + 2:
        row = v  # the point itself is on (or near) the ground
    depth_m = g.fy_px * g.camera_height_m / (row - g.cy_px) if row is not None else fallback_depth_m
    shift_px, divergence = _affine_flow(flow_px, u, v, patch_half_px)
    # Fronto-parallel looming: displacement = offset (1 - Z_cur / Z_prev), so div = 2 (1 - Z_cur / Z_prev).
    # Clamped to a scale change of at most 2x between the frames: beyond that the affine fit is noise.
    depth_prev_m = depth_m / float(np.clip(1.0 - divergence / 2.0, 0.5, 2.0))
    x, y = (u_px - g.cx_px) / g.fx_px, (v_px - g.cy_px) / g.fy_px
    xp, yp = (u_px - shift_px[0] - g.cx_px) / g.fx_px, (v_px - shift_px[1] - g.cy_px) / g.fy_px
    range_m = depth_m * np.sqrt(1 + x * x + y * y)
    range_prev_m = depth_prev_m * np.sqrt(1 + xp * xp + yp * yp)
    radial_mps = (range_m - range_prev_m) / dt_s
    # A static point at this depth would have moved like the ground model says (offset * D / (Z + D)).
    static_shift = np.array([u_px - g.cx_px, v_px - g.cy_px]) * forward_m / (depth_m + forward_m)
    lateral_mps = np.linalg.norm(shift_px - static_shift) * depth_m / g.fx_px / dt_s
    longitudinal_mps = (depth_m - depth_prev_m + forward_m) / dt_s
    object_speed = float(np.hypot(lateral_mps, longitudinal_mps))
    return FlowEstimate(forward_m / dt_s, float(depth_m), float(radial_mps), object_speed, object_speed > moving_threshold_mps)

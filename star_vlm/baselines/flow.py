"""A classical, language-free baseline: dense optical flow plus flat-ground geometry.

For a queried pixel in the last frame of a record, with the camera at height H over a flat ground and the
intrinsics at the working resolution (camera frame x right, y down, z forward):
  1. ego forward travel D (m) between the frames: a ground pixel at row v (depth Z = fy H / (v - cy)) moves by
     d = (v - cy) D / (Z + D) pixels under pure forward translation, so D = d Z / ((v - cy) - d), taken over a
     band of road 15-35 m ahead (a high percentile: co-moving traffic hides parts of it);
  2. depth Z (m) of the query: from its ground-contact row r (the first row below it that moves like the ground),
     Z = fy H / (r - cy), or from its own row if the point lies at a known height h, Z = fy (H - h) / (v - cy);
  3. range rate: the same row's previous position (from the flow) gives the previous depth; near the horizon,
     looming (the divergence of an affine flow fit around the pixel) does, Z_prev = Z / (1 - div / 2); with the
     pixel's previous position, the ranges R = Z sqrt(1 + x^2 + y^2) of both frames give (R - R_prev) / dt;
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


def estimate_ego_forward_m(flow_px: np.ndarray, geometry: FlowGeometry, near_m: float = 15.0, far_m: float = 35.0,
                           percentile: float = 90.0) -> float:
    """Forward travel (m) between the two frames from the vertical flow of the ground band `near_m`..`far_m` ahead
    (rows cy + fy H / far .. cy + fy H / near, 5-95 % of the width): D = d Z / ((v - cy) - d) per sample.

    The `percentile` (not the median) of the samples: traffic moving with the ego and parts of the band hidden by
    it show less flow than the static road, which is what moves fastest towards a camera driving forward.
    """
    h, w = flow_px.shape[:2]
    g = geometry
    v0, v1 = int(g.cy_px + g.fy_px * g.camera_height_m / far_m), int(g.cy_px + g.fy_px * g.camera_height_m / near_m)
    rows = np.arange(max(v0, int(g.cy_px) + 1), min(v1, h))
    cols = np.arange(int(0.05 * w), int(0.95 * w), 4)
    if len(rows) == 0 or len(cols) == 0:
        return 0.0
    vv, uu = np.meshgrid(rows, cols, indexing="ij")
    dv = vv - g.cy_px
    d = flow_px[vv, uu, 1]
    depth_m = g.fy_px * g.camera_height_m / dv
    with np.errstate(divide="ignore", invalid="ignore"):
        forward = d * depth_m / (dv - d)
    forward = forward[np.isfinite(forward)]
    return float(np.percentile(forward, percentile)) if len(forward) else 0.0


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
    point_height_m: float = 0.0,
    fallback_depth_m: float = 40.0,
    patch_half_px: int = 7,
) -> FlowEstimate:
    """Depth, radial velocity and motion state at current-frame pixel (u, v) from the displacement field
    (px, previous -> current) of two frames `dt_s` apart, the camera having moved `forward_m` in between.

    If a ground-contact row is found (the object stands on the road), depth comes from it and its change from
    looming (the flow's divergence around the pixel). Otherwise the query is taken `point_height_m` above the road
    (STAR-Bench radar queries lie at the radar's mounting height, anno queries 0.3 m above the box bottom) and both
    depths come from its row now and its previous row (from the flow).
    """
    g = geometry
    h, w = flow_px.shape[:2]
    u, v = min(max(int(round(u_px)), 0), w - 1), min(max(int(round(v_px)), 0), h - 1)
    shift_px, divergence = _affine_flow(flow_px, u, v, patch_half_px)
    contact = contact_row_px(flow_px, u, v, forward_m, g)
    if contact is not None:  # an object standing on the road: depth from its contact row, change from looming
        depth_m = g.fy_px * g.camera_height_m / (contact - g.cy_px)
        # Fronto-parallel looming: displacement = offset (1 - Z_cur / Z_prev), so div = 2 (1 - Z_cur / Z_prev);
        # clamped to a scale change of at most 2x between the frames: beyond that the affine fit is noise.
        depth_prev_m = depth_m / float(np.clip(1.0 - divergence / 2.0, 0.5, 2.0))
    else:  # the point at a known height: depth from its own row now and from its previous row (the flow)
        drop_m = g.camera_height_m - min(point_height_m, 0.9 * g.camera_height_m)
        rows_below, rows_below_prev = v_px - g.cy_px, v_px - shift_px[1] - g.cy_px
        depth_m = g.fy_px * drop_m / rows_below if rows_below > 2 else fallback_depth_m
        depth_prev_m = g.fy_px * drop_m / rows_below_prev if rows_below > 2 and rows_below_prev > 2 else depth_m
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

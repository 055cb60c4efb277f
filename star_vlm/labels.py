"""Labels of STAR-Bench: radar points (radial velocity, dyn_prop motion, range), boxes (attribute / speed motion,
radial velocity relative to the camera, distance) and ego speed. Pure numpy; arrays are (N, d).

Motion codes: 1 moving, 0 static, -1 unknown (no motion question is asked for -1).
Radial velocity sign: positive = range grows (moving away), as the radar's own convention.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from star_vlm.data.pcd import COL

MOVING, STATIC, UNKNOWN = 1, 0, -1
NO_ATTRIBUTE_MOTION = -2  # attribute_motion: no attribute names a motion state, the speed decides
DYN_PROP_MOVING = (0, 2, 6)  # moving, oncoming, crossing moving
DYN_PROP_STATIC = (1, 3, 5, 7)  # stationary, stationary candidate, crossing stationary, stopped
# dyn_prop 4 ("unknown") maps to UNKNOWN.

MOVING_ATTRIBUTES = ("vehicle.moving", "pedestrian.moving")
STATIC_ATTRIBUTES = ("vehicle.stopped", "vehicle.parked", "pedestrian.standing", "pedestrian.sitting_lying_down")


def radial_velocity_radar_mps(xy_radar_m: np.ndarray, vxy_radar_mps: np.ndarray) -> np.ndarray:
    """(N,) (x vx + y vy) / sqrt(x^2 + y^2): the relative velocity (vx, vy) projected on the radar line of sight."""
    rng = np.hypot(xy_radar_m[:, 0], xy_radar_m[:, 1])
    dot = xy_radar_m[:, 0] * vxy_radar_mps[:, 0] + xy_radar_m[:, 1] * vxy_radar_mps[:, 1]
    return np.divide(dot, rng, out=np.zeros_like(dot), where=rng > 0)


def motion_from_dyn_prop(dyn_prop: np.ndarray) -> np.ndarray:
    """(N,) int8 motion codes from the ARS 408 dyn_prop field."""
    out = np.full(len(dyn_prop), UNKNOWN, dtype=np.int8)
    out[np.isin(dyn_prop, DYN_PROP_MOVING)] = MOVING
    out[np.isin(dyn_prop, DYN_PROP_STATIC)] = STATIC
    return out


@dataclass(frozen=True)
class RadarLabels:
    radial_velocity_mps: np.ndarray  # (N,) relative to the radar (~ the camera), from raw (vx, vy)
    motion: np.ndarray  # (N,) int8
    distance_m: np.ndarray  # (N,) range in the radar's x-y plane


def radar_labels(points: np.ndarray) -> RadarLabels:
    """Labels of (N, 18) radar rows (radar frame)."""
    xy = points[:, [COL["x"], COL["y"]]]
    return RadarLabels(
        radial_velocity_radar_mps(xy, points[:, [COL["vx"], COL["vy"]]]),
        motion_from_dyn_prop(points[:, COL["dyn_prop"]]),
        np.hypot(xy[:, 0], xy[:, 1]),
    )


def attribute_motion(attributes: tuple[tuple[str, ...], ...]) -> np.ndarray:
    """(M,) int8: MOVING or STATIC where a box's attribute names a motion state, NO_ATTRIBUTE_MOTION elsewhere."""
    out = np.full(len(attributes), NO_ATTRIBUTE_MOTION, dtype=np.int8)
    for i, names in enumerate(attributes):  # a few attribute names per box, once per table row
        if any(n in MOVING_ATTRIBUTES for n in names):
            out[i] = MOVING
        elif any(n in STATIC_ATTRIBUTES for n in names):
            out[i] = STATIC
    return out


def anno_motion_from_codes(attribute_code: np.ndarray, velocity_global_mps: np.ndarray,
                           speed_threshold_mps: float) -> np.ndarray:
    """(M,) int8: `anno_motion` from precomputed `attribute_motion` codes (the batched pipeline's form)."""
    speed = np.linalg.norm(velocity_global_mps[:, :2], axis=1)
    by_speed = np.where(np.isnan(speed), UNKNOWN, np.where(speed > speed_threshold_mps, MOVING, STATIC))
    return np.where(attribute_code == NO_ATTRIBUTE_MOTION, by_speed, attribute_code).astype(np.int8)


def anno_motion(attributes: tuple[tuple[str, ...], ...], velocity_global_mps: np.ndarray,
                speed_threshold_mps: float) -> np.ndarray:
    """(M,) int8: the attribute decides where it names a motion state, else speed > threshold (UNKNOWN if NaN)."""
    speed = np.linalg.norm(velocity_global_mps[:, :2], axis=1) if len(attributes) else np.zeros(0)
    out = np.where(np.isnan(speed), UNKNOWN, np.where(speed > speed_threshold_mps, MOVING, STATIC)).astype(np.int8)
    for i, names in enumerate(attributes):  # a few attribute names per box: no array work to gain
        if any(n in MOVING_ATTRIBUTES for n in names):
            out[i] = MOVING
        elif any(n in STATIC_ATTRIBUTES for n in names):
            out[i] = STATIC
    return out


def query_points_global_m(center_global_m: np.ndarray, size_wlh_m: np.ndarray, height_m: float) -> np.ndarray:
    """(M, 3) box centre moved down to `height_m` above the box bottom (global z up)."""
    out = center_global_m.copy()
    out[:, 2] = center_global_m[:, 2] - 0.5 * size_wlh_m[:, 2] + height_m
    return out


def radial_velocity_camera_mps(points_global_m: np.ndarray, velocity_global_mps: np.ndarray,
                               camera_position_global_m: np.ndarray, camera_velocity_global_mps: np.ndarray) -> np.ndarray:
    """(M,) (v_point - v_camera) . u, u the unit ray camera -> point (global frame). NaN where v_point is NaN."""
    ray = points_global_m - camera_position_global_m
    unit = ray / np.linalg.norm(ray, axis=1, keepdims=True)
    return np.sum((velocity_global_mps - camera_velocity_global_mps) * unit, axis=1)


def ego_speed_mps(velocity_ego_mps: np.ndarray) -> float:
    """Speed of the ego-frame origin, m/s."""
    return float(np.linalg.norm(velocity_ego_mps))

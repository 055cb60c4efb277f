"""Radar line of sight in the BEV: a point is hidden when the ray from the sensor crosses another vehicle's footprint.

Vehicles are the only blockers (guardrails, posts and signs are too low or thin to shadow a 77 GHz beam here).
A point's own body never blocks it: its points sit on the faces that face the sensor.
"""
from __future__ import annotations

import numpy as np

from simradar.world import Boxes

_END_MARGIN_M = 0.05  # the ray stops this short of the point, so a blocker touching the point does not hide it


def _cross2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def hidden_by_vehicles(
    points_global_m: np.ndarray,
    own_vehicle_index: np.ndarray,
    sensor_position_global_m: np.ndarray,
    vehicles: Boxes,
) -> np.ndarray:
    """(M,) bool: the BEV segment sensor -> point crosses the footprint of a vehicle other than its own.

    `own_vehicle_index` (M,) is the point's vehicle index into `vehicles`, or -1 for points not on a vehicle.
    """
    m = len(points_global_m)
    if m == 0 or len(vehicles) == 0:
        return np.zeros(m, dtype=bool)
    s = np.asarray(sensor_position_global_m, dtype=float)[:2]
    d = np.asarray(points_global_m, dtype=float)[:, :2] - s  # (M, 2) ray
    length = np.linalg.norm(d, axis=1, keepdims=True)
    d = d * np.maximum(length - _END_MARGIN_M, 0.0) / np.maximum(length, 1e-9)
    corners = vehicles.corners_global_m[:, 4:8, :2]  # (V, 4, 2)
    c = corners[None, :, :, :] - s  # (1, V, 4, 2) edge starts relative to the sensor
    e = np.roll(corners, -1, axis=1)[None] - corners[None]  # (1, V, 4, 2) edge vectors
    dd = d[:, None, None, :]  # (M, 1, 1, 2)
    denom = _cross2(dd, e)  # (M, V, 4)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = _cross2(c, e) / denom  # along the ray
        w = _cross2(c, dd) / denom  # along the edge
    crosses = (np.abs(denom) > 1e-12) & (t >= 0) & (t <= 1) & (w >= 0) & (w <= 1)
    blocked = crosses.any(axis=2)  # (M, V)
    own = np.asarray(own_vehicle_index)
    rows = np.flatnonzero(own >= 0)
    blocked[rows, own[rows]] = False
    return blocked.any(axis=1)

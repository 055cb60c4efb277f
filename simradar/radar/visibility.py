"""Radar line of sight: a point is hidden when the ray from the sensor crosses another vehicle's footprint below the
vehicle's roof.

The ray is straight in 3D: where it crosses a blocker's footprint (entry and exit along the BEV segment) its height
is interpolated between the sensor and the point; the point is hidden if the ray inside the footprint meets the
blocker's body, between its ground clearance and its top. So a building facade point 4 m up is seen over a parked
car, a car behind a car is not, and a kerb edge a few cm above the road is seen through the gap under a parked car.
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
    ground_clearance_m: float = 0.0,
) -> np.ndarray:
    """(M,) bool: the ray sensor -> point passes through the body of a vehicle other than its own (its BEV segment
    crosses the footprint, at heights that meet [ground_clearance_m, roof]).

    `own_vehicle_index` (M,) is the point's vehicle index into `vehicles`, or -1 for points not on a vehicle.
    """
    m = len(points_global_m)
    if m == 0 or len(vehicles) == 0:
        return np.zeros(m, dtype=bool)
    s = np.asarray(sensor_position_global_m, dtype=float)[:2]
    d = np.asarray(points_global_m, dtype=float)[:, :2] - s  # (M, 2) ray
    length = np.linalg.norm(d, axis=1, keepdims=True)
    d = d * np.maximum(length - _END_MARGIN_M, 0.0) / np.maximum(length, 1e-9)
    # 1. Candidate pairs: the ray passes within a vehicle's circumscribed circle (a ray that crosses a footprint
    #    edge always does), its own vehicle excluded.
    centre = np.asarray(vehicles.center_global_m, dtype=float)[:, :2] - s  # (V, 2)
    radius2 = 0.25 * (vehicles.size_wlh_m[:, 0] ** 2 + vehicles.size_wlh_m[:, 1] ** 2)  # (V,)
    along = np.clip((d @ centre.T) / np.maximum(np.einsum("md,md->m", d, d), 1e-18)[:, None], 0.0, 1.0)  # (M, V)
    gap2 = (centre[None, :, 0] - along * d[:, None, 0]) ** 2 + (centre[None, :, 1] - along * d[:, None, 1]) ** 2
    near = gap2 <= radius2[None, :] * (1.0 + 1e-9) + 1e-12
    own = np.asarray(own_vehicle_index)
    rows = np.flatnonzero(own >= 0)
    near[rows, own[rows]] = False
    pm, pv = np.nonzero(near)
    # 2. Exact test on those pairs: the segment crosses one of the footprint's four edges.
    corners = vehicles.corners_global_m[pv, 4:8, :2]  # (P, 4, 2)
    c = corners - s  # edge starts relative to the sensor
    e = np.roll(corners, -1, axis=1) - corners  # edge vectors
    dd = d[pm, None, :]  # (P, 1, 2)
    denom = _cross2(dd, e)  # (P, 4)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = _cross2(c, e) / denom  # along the ray
        w = _cross2(c, dd) / denom  # along the edge
    crosses = (np.abs(denom) > 1e-12) & (t >= 0) & (t <= 1) & (w >= 0) & (w <= 1)
    t_in = np.where(crosses, t, np.inf).min(axis=1)
    t_out = np.where(crosses, t, -np.inf).max(axis=1)
    z_s = float(np.asarray(sensor_position_global_m, dtype=float)[2])
    z_p = np.asarray(points_global_m, dtype=float)[pm, 2]
    top = vehicles.center_global_m[pv, 2] + 0.5 * vehicles.size_wlh_m[pv, 2]
    any_cross = crosses.any(axis=1)
    z_in = z_s + np.where(any_cross, t_in, 0.0) * (z_p - z_s)
    z_out = z_s + np.where(any_cross, t_out, 0.0) * (z_p - z_s)
    bottom = vehicles.center_global_m[pv, 2] - 0.5 * vehicles.size_wlh_m[pv, 2] + ground_clearance_m
    hidden = np.zeros(m, dtype=bool)
    hidden[pm[any_cross & (np.minimum(z_in, z_out) < top) & (np.maximum(z_in, z_out) > bottom)]] = True
    return hidden

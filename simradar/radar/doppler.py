"""Exact Doppler of a point on a moving rigid body seen from a moving, rotating sensor (global frame, SI units).

v_r = (v_point - v_sensor) . u, u the unit line of sight from the sensor to the point; positive = receding.
The ego-compensated radial velocity is v_point . u: what the sensor would measure if it stood still.
"""
from __future__ import annotations

import numpy as np

from simradar.geometry import rigid_point_velocity
from simradar.world import EgoState


def line_of_sight(points_global_m: np.ndarray, sensor_position_global_m: np.ndarray) -> np.ndarray:
    """(N, 3) unit vectors from the sensor to each (N, 3) point; zero where a point sits on the sensor."""
    d = np.asarray(points_global_m, dtype=float) - np.asarray(sensor_position_global_m, dtype=float)
    norm = np.linalg.norm(d, axis=1, keepdims=True)
    return np.divide(d, norm, out=np.zeros_like(d), where=norm > 0)


def radial_velocity_mps(
    points_global: np.ndarray,
    point_velocity_global: np.ndarray,
    sensor_position_global: np.ndarray,
    sensor_velocity_global: np.ndarray,
) -> np.ndarray:
    """(N,) radial velocity in m/s of (N, 3) points with (N, 3) velocities relative to a sensor at (3,) moving at (3,).

    All inputs in one frame (global, metres and m/s). Positive when the distance grows.
    """
    u = line_of_sight(points_global, sensor_position_global)
    rel = np.asarray(point_velocity_global, dtype=float) - np.asarray(sensor_velocity_global, dtype=float)
    return np.einsum("ij,ij->i", rel, u)


def sensor_velocity_global_mps(ego: EgoState, sensor_position_global_m: np.ndarray) -> np.ndarray:
    """(3,) global velocity of a sensor rigidly mounted on the ego: v_ego_origin + omega_ego x (p_sensor - p_ego)."""
    return rigid_point_velocity(
        np.asarray(sensor_position_global_m, dtype=float)[None],
        np.asarray(ego.position_global_m, dtype=float)[None],
        np.asarray(ego.velocity_global_mps, dtype=float)[None],
        np.array([ego.yaw_rate_radps]),
    )[0]

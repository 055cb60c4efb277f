"""Beam geometry and firing timing of a spinning lidar, in the sensor frame. Pure functions, no I/O.

A sweep of F firings ends at its timestamp; firing k (0-based) happens (F - 1 - k) / F sweep periods before it, at
sensor azimuth start - 2 pi k / F (the head turns clockwise seen from above). Every firing fires all beams.
"""
from __future__ import annotations

import numpy as np

from simradar.lidar.config import LidarConfig


def elevations_rad(lidar: LidarConfig) -> np.ndarray:
    """(B,) beam elevations above the sensor's xy plane, ring 0 the lowest."""
    if lidar.beams == 1:
        return np.radians([lidar.elevation_min_deg])
    return np.radians(np.linspace(lidar.elevation_min_deg, lidar.elevation_max_deg, lidar.beams))


def firing_azimuths_rad(lidar: LidarConfig, firings: int) -> np.ndarray:
    """(F,) sensor-frame azimuth of each firing (counter-clockwise from +x), in (-pi, pi]."""
    az = np.radians(lidar.start_azimuth_deg) - 2 * np.pi * np.arange(firings) / firings
    return np.pi - np.mod(np.pi - az, 2 * np.pi)


def firing_time_before_end_s(lidar: LidarConfig, firings: int) -> np.ndarray:
    """(F,) seconds from each firing to the sweep timestamp (the last firing: 0)."""
    return (firings - 1 - np.arange(firings)) / firings / lidar.rate_hz


def beam_directions(lidar: LidarConfig, firings: int) -> np.ndarray:
    """(F, B, 3) unit ray directions in the sensor frame, firing-major (the row order of a nuScenes .pcd.bin)."""
    az = firing_azimuths_rad(lidar, firings)[:, None]
    el = elevations_rad(lidar)[None, :]
    return np.stack(np.broadcast_arrays(np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)), axis=-1)


def crossing_time_before_end_s(lidar: LidarConfig, direction_ego: np.ndarray) -> float:
    """Seconds before the sweep timestamp at which the head points along the ego-frame `direction_ego` (3,).

    nuScenes triggers each camera when the lidar sweeps across the centre of its field of view.
    """
    d = lidar.extrinsic.rotation.T @ np.asarray(direction_ego, float)
    turned = np.mod(np.radians(lidar.start_azimuth_deg) - np.arctan2(d[1], d[0]), 2 * np.pi)  # clockwise from start
    return float((1.0 - turned / (2 * np.pi)) / lidar.rate_hz)

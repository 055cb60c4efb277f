"""Sensor and keyframe timestamps (integer microseconds), independent of the traffic step."""
from __future__ import annotations

import numpy as np

from simradar.errors import SimulationInputError


def sensor_timestamps_us(start_us: int, duration_s: float, rate_hz: float, phase_s: float) -> np.ndarray:
    """(K,) int64 timestamps start + phase + i / rate for every i with phase + i / rate < duration."""
    if rate_hz <= 0 or duration_s < 0 or phase_s < 0:
        raise SimulationInputError(
            f"need rate_hz > 0, duration_s >= 0, phase_s >= 0 (got {rate_hz}, {duration_s}, {phase_s})")
    count = max(int(np.ceil((duration_s - phase_s) * rate_hz - 1e-9)), 0)
    offsets_s = phase_s + np.arange(count) / rate_hz
    return int(start_us) + np.round(offsets_s * 1e6).astype(np.int64)


def nearest_indices(timestamps_us: np.ndarray, targets_us: np.ndarray) -> np.ndarray:
    """(M,) index into sorted `timestamps_us` of the entry closest to each target (ties: the earlier one)."""
    ts = np.asarray(timestamps_us, dtype=np.int64)
    if len(ts) == 0:
        raise ValueError("no timestamps to choose from")
    right = np.clip(np.searchsorted(ts, targets_us), 1, len(ts) - 1) if len(ts) > 1 else np.zeros(len(targets_us), int)
    if len(ts) == 1:
        return right
    left = right - 1
    return np.where(np.abs(ts[right] - targets_us) < np.abs(ts[left] - targets_us), right, left)


def keyframe_indices(camera_timestamps_us: np.ndarray, keyframe_rate_hz: float = 2.0) -> np.ndarray:
    """Indices of the camera frames closest to a `keyframe_rate_hz` grid starting at the first frame (unique, sorted).

    With a 12 Hz camera and 2 Hz keyframes this is every 6th frame, as in nuScenes.
    """
    ts = np.asarray(camera_timestamps_us, dtype=np.int64)
    if len(ts) == 0:
        return np.zeros(0, dtype=int)
    period_us = 1e6 / keyframe_rate_hz
    grid = ts[0] + np.round(np.arange(0.0, ts[-1] - ts[0] + 1.0, period_us)).astype(np.int64)
    return np.unique(nearest_indices(ts, grid))

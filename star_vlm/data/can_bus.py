"""The nuScenes CAN bus expansion (`DATAROOT/can_bus/<scene>_pose.json`): ego velocity at a timestamp."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from star_vlm.errors import StarVLMError

MAX_GAP_US = 100_000  # a pose message farther than this from the query time is not used (the stream is 50 Hz)


def can_pose_path(dataroot: str | Path, scene_name: str) -> Path:
    return Path(dataroot) / "can_bus" / f"{scene_name}_pose.json"


def load_can_velocity(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(utime_us (T,), velocity_ego_mps (T, 3)) of a CAN bus pose file, sorted by time."""
    try:
        messages = json.loads(path.read_text())
        utime = np.array([m["utime"] for m in messages], dtype=np.int64)
        vel = np.array([m["vel"] for m in messages], dtype=float).reshape(-1, 3)
    except (OSError, json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
        raise StarVLMError(f"{path}: CAN bus pose file unreadable (fields 'utime', 'vel'): {exc}") from None
    order = np.argsort(utime, kind="stable")
    return utime[order], vel[order]


def can_velocity_at(utime_us: np.ndarray, velocity_ego_mps: np.ndarray, t_us: int) -> np.ndarray | None:
    """Ego-frame velocity linearly interpolated at t_us; None if no message lies within MAX_GAP_US of t_us."""
    if len(utime_us) == 0 or np.min(np.abs(utime_us - t_us)) > MAX_GAP_US:
        return None
    t = utime_us.astype(float)
    return np.array([np.interp(float(t_us), t, velocity_ego_mps[:, k]) for k in range(3)])

"""Hand-built worlds for the lidar tests: an ego in a closed room of walls, cars, and frame maths done with
pyquaternion (independent of simradar.geometry)."""
from __future__ import annotations

import numpy as np
from pyquaternion import Quaternion

from simradar.lidar.config import LidarConfig
from simradar.world import Boxes, EgoState, RoadGeometry, WorldSnapshot

WALL_M = 20.0  # the room's walls stand this far from the ego origin (x = +-20, y = +-20)


def boxes(rows: list[dict]) -> Boxes:
    """Boxes from dicts with keys id, category, center, size (w, l, h), yaw, velocity."""
    if not rows:
        return Boxes.empty()
    n = len(rows)
    get = lambda k, d: np.array([r.get(k, d) for r in rows], dtype=float)  # noqa: E731
    return Boxes(tuple(r["id"] for r in rows), tuple(r.get("category", "vehicle.car") for r in rows),
                 get("center", (0.0, 0.0, 0.75)), get("size", (1.8, 4.5, 1.5)), get("yaw", 0.0),
                 get("velocity", (0.0, 0.0, 0.0)), np.zeros(n), np.full((n, 3), 128, np.uint8), np.zeros(n))


def room() -> Boxes:
    """Four 30 m high walls around the origin: every beam of a sensor near the origin hits one."""
    thick, span, height = 1.0, 2 * WALL_M + 2, 30.0
    rows = []
    for i, (x, y, yaw) in enumerate([(WALL_M + thick / 2, 0, np.pi / 2), (-WALL_M - thick / 2, 0, np.pi / 2),
                                     (0, WALL_M + thick / 2, 0.0), (0, -WALL_M - thick / 2, 0.0)]):
        rows.append(dict(id=f"scenery/wall{i}", category="static.building", center=(x, y, height / 2),
                         size=(thick, span, height), yaw=yaw))
    return boxes(rows)


def snapshot(vehicles: Boxes | None = None, scenery: Boxes | None = None, speed_mps: float = 0.0,
             timestamp_us: int = 1_000_000) -> WorldSnapshot:
    """The ego at the origin heading +x (global = ego frame at the snapshot), driving at `speed_mps`."""
    ego = EgoState(timestamp_us, np.zeros(3), 0.0, np.array([speed_mps, 0.0, 0.0]), 0.0)
    return WorldSnapshot(timestamp_us, ego, vehicles or Boxes.empty(), scenery or Boxes.empty(), RoadGeometry((), ()))


def lidar_to_ego(lidar: LidarConfig) -> tuple[np.ndarray, np.ndarray]:
    """(rotation (3, 3), translation (3,)) of the mount, from the quaternion with pyquaternion."""
    return Quaternion(lidar.rotation_ego_wxyz).rotation_matrix, np.asarray(lidar.translation_ego_m, float)


def quiet(lidar: LidarConfig, **changes) -> LidarConfig:
    """The same lidar without range noise or motor jitter, plus `changes`."""
    return lidar.model_copy(update=dict(range_noise_m=0.0, rotation_jitter_rel=0.0, **changes))

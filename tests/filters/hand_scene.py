"""Hand-built keyframes for the filter tests: a camera at the global origin looking along global +x, the radar at the
same place with its axes equal to the global ones, boxes and lidar placed by hand. Radar point (x, y, z) lands in
the camera at (-y, -z, x), pixel (800 - 1000 y / x, 450 - 1000 z / x), depth x (f = 1000 px, 1600 x 900 image)."""
from __future__ import annotations

import numpy as np

from star_vlm.data.batch import KeyframeBatch
from star_vlm.data.lidar import LidarBatch
from star_vlm.data.pcd import COL
from star_vlm.data.radar_history import RadarHistory
from star_vlm.filters import FilterInputs

F_PX, CX_PX, CY_PX = 1000.0, 800.0, 450.0
CAMERA_FROM_GLOBAL = np.array([[0.0, -1.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0, 0, 0, 1.0]])


def pixel(x: float, y: float, z: float) -> tuple[float, float]:
    return CX_PX - F_PX * y / x, CY_PX - F_PX * z / x


def batch(keyframes: int, boxes: list[dict] | None = None) -> KeyframeBatch:
    """`keyframes` identical cameras, one radar sweep each; boxes: dicts keyframe, centre, lwh, velocity."""
    boxes = boxes or []
    b = keyframes
    eye = np.tile(CAMERA_FROM_GLOBAL, (b, 1, 1))
    return KeyframeBatch(
        sample_tokens=tuple(f"s{i}" for i in range(b)), camera_tokens=tuple(f"c{i}" for i in range(b)),
        intrinsic=np.tile([[F_PX, 0, CX_PX], [0, F_PX, CY_PX], [0, 0, 1.0]], (b, 1, 1)),
        image_size_px=np.tile([1600.0, 900.0], (b, 1)), camera_from_global=eye,
        camera_position_global_m=np.zeros((b, 3)), camera_velocity_global_mps=np.zeros((b, 3)),
        ego_velocity_ego_mps=np.zeros((b, 3)), ego_velocity_source=("poses",) * b, sweep_tokens=tuple(f"r{i}" for i in range(b)),
        sweep_keyframe=np.arange(b), sweep_index=np.zeros(b, np.int64), camera_from_radar=eye.copy(),
        points=np.zeros((0, 18)), pcd_row=np.zeros(0, np.int64), point_sweep=np.zeros(0, np.int64),
        ann_tokens=tuple(f"a{i}" for i in range(len(boxes))),
        ann_keyframe=np.array([x["keyframe"] for x in boxes], dtype=np.int64),
        ann_center_global_m=np.array([x["centre"] for x in boxes], dtype=float).reshape(-1, 3),
        ann_size_wlh_m=np.array([[x["lwh"][1], x["lwh"][0], x["lwh"][2]] for x in boxes], dtype=float).reshape(-1, 3),
        ann_rotation_global=np.tile(np.eye(3), (len(boxes), 1, 1)),
        ann_velocity_global_mps=np.array([x.get("velocity", (0.0, 0.0, 0.0)) for x in boxes],
                                         dtype=float).reshape(-1, 3),
        ann_attribute_motion=np.zeros(len(boxes), np.int8),
    )


class HandLidar:
    """A sweep source that returns the hand-placed LidarBatch and earlier radar sweeps (and records how it was
    asked)."""

    def __init__(self, lidar: LidarBatch, history: RadarHistory | None = None):
        self.lidar, self.calls = lidar, []
        self.history = history or RadarHistory(np.zeros((0, 2)), np.zeros(0), np.zeros(0, np.int64),
                                               np.zeros(0, np.int64))

    def earlier_radar(self, batch, sweeps):
        self.calls.append(("radar", sweeps))
        return self.history

    def project(self, batch, sweeps, move_with_boxes):
        self.calls.append((sweeps, move_with_boxes))
        return self.lidar


def lidar_batch(rows: list[tuple[int, float, float, float, float]], keyframes: int) -> LidarBatch:
    """rows: (keyframe, u, v, depth, height above ground)."""
    a = np.array(rows, dtype=float).reshape(-1, 5)
    return LidarBatch(a[:, 1:3], a[:, 3], a[:, 4], a[:, 0].astype(np.int64),
                      np.isin(np.arange(keyframes), a[:, 0].astype(int)))


def world_lidar(rows: list[tuple[int, float, float, float]], keyframes: int) -> LidarBatch:
    """rows: (keyframe, x, y, z) global = radar frame; the camera sits on the ground (height 0), so ego z = z."""
    return lidar_batch([(k, *pixel(x, y, z), x, z) for k, x, y, z in rows], keyframes)


def history(rows: list[tuple[int, int, float, float, float]]) -> RadarHistory:
    """Earlier radar sweeps: rows (keyframe, sweep, x, y, compensated radial velocity), global frame."""
    a = np.array(rows, dtype=float).reshape(-1, 5)
    return RadarHistory(a[:, 2:4], a[:, 4], a[:, 0].astype(np.int64), a[:, 1].astype(np.int64))


def inputs(kb: KeyframeBatch, points: list[dict], lidar: LidarBatch | None = None,
           radar_history: RadarHistory | None = None) -> FilterInputs:
    """points: dicts keyframe, xyz (radar = global frame), optional v_comp (vx, vy)."""
    n = len(points)
    rows = np.zeros((n, 18))
    for i, p in enumerate(points):
        rows[i, :3] = p["xyz"]
        rows[i, [COL["vx_comp"], COL["vy_comp"]]] = p.get("v_comp", (0.0, 0.0))
    kf = np.array([p["keyframe"] for p in points], dtype=np.int64)
    uv = np.array([pixel(*p["xyz"]) for p in points], dtype=float).reshape(-1, 2)
    return FilterInputs(kb, uv, rows[:, 0].copy(), kf, rows, kf.copy(),
                       None if lidar is None else HandLidar(lidar, radar_history))

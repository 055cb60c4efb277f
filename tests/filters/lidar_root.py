"""The tiny hand-built dataroot of tests/pipeline/tinyroot.py with a LIDAR_TOP added in the real nuScenes layout:
20 Hz `.pcd.bin` sweeps (5 float32: x, y, z, intensity, ring; lidar frame), the keyframe sweep at the sample time
(= the keyframe camera time there) and one sweep 50 ms before it, all chained by prev/next.

Each keyframe sweep holds: a static point S (1 m left of the camera axis, 0.5 m below it, 20 m ahead of the camera),
a point behind the camera, and the moving car's box centre; the earlier sweep holds S again (same global position)
and the moving car's box centre at that earlier time. The lidar is mounted at (0.94, 0, 1.84) m, yawed 90 deg.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "pipeline"))
import tinyroot  # noqa: E402

LIDAR_T = np.array([0.94, 0.0, 1.84])
LIDAR_YAW_RAD = np.pi / 2
EARLIER_US = 50_000
STATIC_EGO_M = np.array([tinyroot.CAMERA_T[0] + 20.0, tinyroot.CAMERA_T[1] + 1.0, tinyroot.CAMERA_T[2] - 0.5])


def rot_z(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def ego_to_global(t_s: float, p: np.ndarray) -> np.ndarray:
    return rot_z(tinyroot.EGO_HEADING_RAD) @ p + np.array(tinyroot.ego_translation(t_s))


def global_to_lidar(t_s: float, p: np.ndarray) -> np.ndarray:
    ego = rot_z(tinyroot.EGO_HEADING_RAD).T @ (p - np.array(tinyroot.ego_translation(t_s)))
    return rot_z(LIDAR_YAW_RAD).T @ (ego - LIDAR_T)


def build(root: Path, n_keyframes: int = 3) -> Path:
    tinyroot.build(root, n_keyframes)
    table_dir = root / tinyroot.VERSION
    tables = {name: json.loads((table_dir / f"{name}.json").read_text())
              for name in ("sensor", "calibrated_sensor", "sample_data", "ego_pose")}
    tables["sensor"].append({"token": "sensor_lidar", "channel": "LIDAR_TOP", "modality": "lidar"})
    tables["calibrated_sensor"].append({"token": "cs_lidar", "sensor_token": "sensor_lidar",
                                        "translation": LIDAR_T.tolist(), "rotation": tinyroot.quat_yaw(LIDAR_YAW_RAD),
                                        "camera_intrinsic": []})
    t0_us = 1_000_000_000
    sweeps = [(k, key, t0_us + k * 500_000 - (0 if key else EARLIER_US)) for k in range(n_keyframes)
              for key in (False, True)]
    tokens = [f"lidar_{i}" for i in range(len(sweeps))]
    for i, (k, key, t_us) in enumerate(sweeps):
        t_s, t_key_s = (t_us - t0_us) * 1e-6, k * 0.5
        static_global = ego_to_global(t_key_s, STATIC_EGO_M)
        car_global = np.array(tinyroot.box_center("moving", t_s))
        points = [global_to_lidar(t_s, static_global), global_to_lidar(t_s, car_global)]
        if key:
            points.append(global_to_lidar(t_s, ego_to_global(t_s, np.array([-5.0, 0.0, 1.0]))))  # behind
        rows = np.array([[*p, 10.0, 7.0] for p in points], dtype="<f4")
        folder = "samples" if key else "sweeps"
        filename = f"{folder}/LIDAR_TOP/tiny__LIDAR_TOP__{t_us}.pcd.bin"
        (root / folder / "LIDAR_TOP").mkdir(parents=True, exist_ok=True)
        rows.tofile(root / filename)
        tables["ego_pose"].append({"token": f"pose_{tokens[i]}", "timestamp": t_us,
                                   "translation": tinyroot.ego_translation(t_s),
                                   "rotation": tinyroot.quat_yaw(tinyroot.EGO_HEADING_RAD)})
        tables["sample_data"].append({
            "token": tokens[i], "sample_token": f"sample{k}", "ego_pose_token": f"pose_{tokens[i]}",
            "calibrated_sensor_token": "cs_lidar", "timestamp": t_us, "fileformat": "pcd", "is_key_frame": key,
            "height": 0, "width": 0, "filename": filename, "prev": tokens[i - 1] if i else "",
            "next": tokens[i + 1] if i + 1 < len(sweeps) else ""})
    for name, rows in tables.items():
        (table_dir / f"{name}.json").write_text(json.dumps(rows, indent=1))
    return root


def camera_pixel(ego_m: np.ndarray) -> tuple[float, float, float]:
    """(u, v, depth) of an ego-frame point in the tiny CAM_FRONT at the same time (optical = (-y, -z, x) - offset)."""
    rel = ego_m - np.array(tinyroot.CAMERA_T)
    x, y, z = -rel[1], -rel[2], rel[0]
    k = tinyroot.INTRINSIC
    return k[0][0] * x / z + k[0][2], k[1][1] * y / z + k[1][2], z

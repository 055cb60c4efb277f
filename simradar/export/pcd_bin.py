"""The nuScenes lidar `.pcd.bin` format: N x 5 little-endian float32 (x, y, z, intensity, ring index), no header,
as read by `nuscenes.utils.data_classes.LidarPointCloud.from_file`. Points are (N, 5) here too."""
from __future__ import annotations

import numpy as np

LIDAR_COLUMNS = ("x", "y", "z", "intensity", "ring")


def encode_pcd_bin(points: np.ndarray) -> bytes:
    """(N, 5) points (sensor frame, m; intensity; ring) -> the bytes of a .pcd.bin."""
    points = np.asarray(points)
    if points.ndim != 2 or points.shape[1] != len(LIDAR_COLUMNS):
        raise ValueError(f"lidar points must be (N, {len(LIDAR_COLUMNS)}) {LIDAR_COLUMNS}, got shape {points.shape}")
    return np.ascontiguousarray(points, dtype="<f4").tobytes()


def decode_pcd_bin(data: bytes) -> np.ndarray:
    """The (N, 5) float32 points of a .pcd.bin's bytes."""
    if len(data) % (4 * len(LIDAR_COLUMNS)):
        raise ValueError(f"a .pcd.bin holds a multiple of {4 * len(LIDAR_COLUMNS)} bytes, got {len(data)}")
    return np.frombuffer(data, dtype="<f4").reshape(-1, len(LIDAR_COLUMNS))

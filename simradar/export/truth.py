"""Truth file contents: radar and lidar truth arrays (truth/RADAR_FRONT/*.npz, truth/LIDAR_TOP/*.npz), depth maps as
PNG, annotation attributes."""
from __future__ import annotations

from typing import Any

import numpy as np

from simradar.export import png_rows
from simradar.export.files import encode_png, png_from_rows

DEPTH_PNG_SCALE = 256.0  # KITTI depth convention: uint16 value = depth_m * 256, 0 = no surface
RADAR_TRUTH_KEYS = (
    "position_radar_m", "radial_velocity_mps", "radial_velocity_comp_mps", "kind", "instance_token", "moving",
    "visible", "camera_token",
)


def depth_png(depth_m: np.ndarray, use_numba: bool = True) -> bytes:
    """(H, W) depth along the optical axis in m (0 = no surface) -> uint16 PNG of round(depth * 256).

    Surfaces map to at least 1 and saturate at 65535 (255.996 m); 0 stays "no surface". Compiled in one pass
    where numba is installed and `use_numba` (`png_rows.depth_rows`: the same bytes as the numpy path here).
    """
    depth = np.asarray(depth_m, dtype=np.float32)
    if use_numba and png_rows.AVAILABLE and depth.ndim == 2:
        return png_from_rows(png_rows.depth_rows(depth, DEPTH_PNG_SCALE), depth.shape[1], 16, 1)
    scaled = depth * np.float32(DEPTH_PNG_SCALE) + np.float32(0.5)  # float32 is exact to 1/256 m up to 65535
    np.clip(scaled, 1, np.iinfo(np.uint16).max, out=scaled)
    scaled[~(depth > 0)] = 0
    return encode_png(scaled.astype(np.uint16), use_numba=False)


def annotation_attribute(speed_mps: float, parked: bool, moving_threshold_mps: float) -> str:
    """vehicle.moving above the threshold, else vehicle.parked for parked vehicles, else vehicle.stopped."""
    if speed_mps > moving_threshold_mps:
        return "vehicle.moving"
    return "vehicle.parked" if parked else "vehicle.stopped"


def radar_truth_arrays(sweep: Any, visible: np.ndarray, camera_token: str) -> dict[str, np.ndarray]:
    """The arrays of a radar truth .npz, aligned with the sweep's points in pcd order; camera_token is 0-d."""
    n = len(sweep.fields)
    arrays = {
        "position_radar_m": np.asarray(sweep.position_radar_m, dtype=np.float64).reshape(n, 3),
        "radial_velocity_mps": np.asarray(sweep.radial_velocity_mps, dtype=np.float64).reshape(n),
        "radial_velocity_comp_mps": np.asarray(sweep.radial_velocity_comp_mps, dtype=np.float64).reshape(n),
        "kind": np.asarray(sweep.kind, dtype=np.uint8).reshape(n),
        "instance_token": np.asarray(list(sweep.instance_token), dtype="<U64").reshape(n),
        "moving": np.asarray(sweep.moving, dtype=bool).reshape(n),
        "visible": np.asarray(visible, dtype=bool).reshape(n),
        "camera_token": np.asarray(camera_token, dtype="<U32"),
    }
    return {key: arrays[key] for key in RADAR_TRUTH_KEYS}


LIDAR_TRUTH_KEYS = ("range_m", "kind", "instance", "instance_ids")


def lidar_truth_arrays(sweep: Any, instance: np.ndarray, instance_ids: np.ndarray) -> dict[str, np.ndarray]:
    """The arrays of a lidar truth .npz: range_m, kind, instance aligned with the rows of the .pcd.bin.

    `instance` (N,) is 0 for no body (ground, no return), else i: the body `instance_ids[i - 1]` (M,) (vehicle
    instance tokens and 'scenery/...' ids of the bodies hit in this sweep)."""
    n = len(sweep.points)
    arrays = {
        "range_m": np.asarray(sweep.range_m, dtype=np.float32).reshape(n),
        "kind": np.asarray(sweep.kind, dtype=np.uint8).reshape(n),
        "instance": np.asarray(instance, dtype=np.uint16).reshape(n),
        "instance_ids": np.asarray(instance_ids, dtype="<U64").reshape(-1),
    }
    return {key: arrays[key] for key in LIDAR_TRUTH_KEYS}

"""Where every file of a generated dataset lives, relative to the dataroot (see docs/DATA_LAYOUT.md)."""
from __future__ import annotations

from pathlib import PurePosixPath

STATE_DIR = ".simradar"  # manifest and per-scene fragments (resume state)


def data_filename(logfile: str, channel: str, timestamp_us: int, is_key_frame: bool, extension: str) -> str:
    """nuScenes-style relative path: samples|sweeps/<channel>/<log>__<channel>__<timestamp_us>.<ext>."""
    folder = "samples" if is_key_frame else "sweeps"
    return f"{folder}/{channel}/{logfile}__{channel}__{int(timestamp_us)}.{extension}"


def stem(filename: str) -> str:
    """The file stem of a relative data path (no folder, no extension)."""
    return PurePosixPath(filename).stem


def radar_truth_path(channel: str, pcd_filename: str) -> str:
    return f"truth/{channel}/{stem(pcd_filename)}.npz"


def lidar_truth_path(channel: str, bin_filename: str) -> str:
    """truth/<channel>/<name without .pcd.bin>.npz."""
    name = PurePosixPath(bin_filename).name
    return f"truth/{channel}/{name.removesuffix('.pcd.bin')}.npz"


def depth_truth_path(channel: str, jpg_filename: str) -> str:
    return f"truth/{channel}/{stem(jpg_filename)}_depth.png"


def instance_truth_path(channel: str, jpg_filename: str) -> str:
    return f"truth/{channel}/{stem(jpg_filename)}_instance.png"


def instances_path() -> str:
    return "truth/instances.json"


def ego_motion_path(version: str) -> str:
    return f"truth/{version}/ego_motion.json"


def annotation_motion_path(version: str) -> str:
    return f"truth/{version}/annotation_motion.json"


def table_path(version: str, table: str) -> str:
    return f"{version}/{table}.json"


def map_path(map_token: str) -> str:
    return f"maps/{map_token}.png"


def manifest_path() -> str:
    return f"{STATE_DIR}/manifest.json"


def fragment_path(scene_index: int) -> str:
    return f"{STATE_DIR}/scenes/scene-{scene_index:04d}.json"

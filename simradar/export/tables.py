"""Rows of the nuScenes tables for one scene, with prev/next chains, and the rows shared by all scenes.

Tokens come from `schema.make_token` over (seed, scene index, table, key), so a token can be known before its row
is written (a radar sweep's truth names the camera frame it refers to, which may come later in time).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from simradar.camera.config import CameraConfig
from simradar.export.schema import (
    attribute_token,
    category_token,
    check_rows,
    make_token,
)
from simradar.geometry import quaternion_from_rotation, rotation_z
from simradar.lidar.config import LidarConfig
from simradar.radar.config import RadarConfig
from simradar.world import EgoState


def sensor_token(channel: str) -> str:
    return make_token("sensor", channel)


def calibrated_sensor_token(seed: int, channel: str) -> str:
    return make_token(seed, "calibrated_sensor", channel)


def sensor_rows(camera: CameraConfig, radar: RadarConfig, lidar: LidarConfig | None = None) -> list[dict]:
    """The sensor table; the lidar's row only when it is enabled."""
    rows = [
        {"token": sensor_token(camera.channel), "channel": camera.channel, "modality": "camera"},
        {"token": sensor_token(radar.channel), "channel": radar.channel, "modality": "radar"},
    ]
    if lidar is not None and lidar.enabled:
        rows.append({"token": sensor_token(lidar.channel), "channel": lidar.channel, "modality": "lidar"})
    return rows


def calibrated_sensor_rows(seed: int, camera: CameraConfig, radar: RadarConfig,
                           lidar: LidarConfig | None = None) -> list[dict]:
    """Sensor -> ego extrinsics (translation m, rotation wxyz) and the camera matrix; [] for the radar and lidar."""
    rows = []
    sensors = [(camera.channel, camera.extrinsic, camera.intrinsic.tolist()), (radar.channel, radar.extrinsic, [])]
    if lidar is not None and lidar.enabled:
        sensors.append((lidar.channel, lidar.extrinsic, []))
    for channel, extrinsic, intrinsic in sensors:
        rows.append(
            {
                "token": calibrated_sensor_token(seed, channel),
                "sensor_token": sensor_token(channel),
                "translation": extrinsic.translation_m.tolist(),
                "rotation": extrinsic.quaternion_wxyz.tolist(),
                "camera_intrinsic": intrinsic,
            }
        )
    return rows


def sample_token(seed: int, scene_index: int, sample_index: int) -> str:
    return make_token(seed, scene_index, "sample", sample_index)


def sample_data_token(seed: int, scene_index: int, channel: str, timestamp_us: int) -> str:
    return make_token(seed, scene_index, "sample_data", channel, int(timestamp_us))


def yaw_quaternion(yaw_rad: float) -> list[float]:
    """(w, x, y, z) of a rotation by `yaw_rad` about +z."""
    return quaternion_from_rotation(rotation_z(float(yaw_rad))).tolist()


def _link(rows: list[dict]) -> None:
    """Set prev/next along `rows` (already in time order)."""
    for i, row in enumerate(rows):
        row["prev"] = rows[i - 1]["token"] if i > 0 else ""
        row["next"] = rows[i + 1]["token"] if i + 1 < len(rows) else ""


@dataclass
class SceneTables:
    """Collects one scene's rows; `rows()` links the chains and returns the scene's part of each table."""

    seed: int
    scene_index: int
    scene_name: str
    logfile: str
    log: dict
    sample_timestamps_us: np.ndarray
    description: str = ""
    sample_data: list[dict] = field(default_factory=list)
    ego_pose: list[dict] = field(default_factory=list)
    annotations: list[dict] = field(default_factory=list)
    instance_category: dict[str, str] = field(default_factory=dict)

    @property
    def scene_token(self) -> str:
        return make_token(self.seed, "scene", self.scene_index)

    def add_sample_data(
        self, channel: str, timestamp_us: int, filename: str, fileformat: str, width: int, height: int,
        is_key_frame: bool, sample_index: int, ego: EgoState,
    ) -> str:
        """One sample_data row and its own ego_pose row (ego pose at `timestamp_us`); returns the token."""
        token = sample_data_token(self.seed, self.scene_index, channel, timestamp_us)
        pose_token = make_token(self.seed, self.scene_index, "ego_pose", channel, int(timestamp_us))
        self.ego_pose.append(
            {
                "token": pose_token,
                "translation": np.asarray(ego.position_global_m, float).tolist(),
                "rotation": yaw_quaternion(ego.yaw_global_rad),
                "timestamp": int(timestamp_us),
            }
        )
        self.sample_data.append(
            {
                "token": token,
                "sample_token": sample_token(self.seed, self.scene_index, sample_index),
                "ego_pose_token": pose_token,
                "calibrated_sensor_token": calibrated_sensor_token(self.seed, channel),
                "filename": filename,
                "fileformat": fileformat,
                "width": int(width),
                "height": int(height),
                "timestamp": int(timestamp_us),
                "is_key_frame": bool(is_key_frame),
                "_channel": channel,
            }
        )
        return token

    def add_annotation(
        self, sample_index: int, instance_token: str, category: str, center_global_m: np.ndarray,
        size_wlh_m: np.ndarray, yaw_global_rad: float, attribute: str, visibility: str, num_radar_pts: int,
        num_lidar_pts: int = 0,
    ) -> str:
        """One sample_annotation row (box in the global frame); returns its token."""
        token = make_token(self.seed, self.scene_index, "sample_annotation", sample_index, instance_token)
        self.instance_category.setdefault(instance_token, category)
        self.annotations.append(
            {
                "token": token,
                "sample_token": sample_token(self.seed, self.scene_index, sample_index),
                "instance_token": instance_token,
                "attribute_tokens": [attribute_token(attribute)],
                "visibility_token": visibility,
                "translation": np.asarray(center_global_m, float).tolist(),
                "size": np.asarray(size_wlh_m, float).tolist(),
                "rotation": yaw_quaternion(yaw_global_rad),
                "num_lidar_pts": int(num_lidar_pts),
                "num_radar_pts": int(num_radar_pts),
                "_sample_index": sample_index,
            }
        )
        return token

    def rows(self) -> dict[str, list[dict]]:
        """This scene's rows of scene, log, sample, sample_data, ego_pose, sample_annotation and instance."""
        samples = [
            {"token": sample_token(self.seed, self.scene_index, k), "timestamp": int(t), "scene_token": self.scene_token}
            for k, t in enumerate(self.sample_timestamps_us)
        ]
        _link(samples)
        sample_data = sorted(self.sample_data, key=lambda r: (r["_channel"], r["timestamp"]))
        for channel in sorted({r["_channel"] for r in sample_data}):
            _link([r for r in sample_data if r["_channel"] == channel])
        annotations = sorted(self.annotations, key=lambda r: (r["instance_token"], r["_sample_index"]))
        instances = []
        for instance, category in sorted(self.instance_category.items()):
            chain = [r for r in annotations if r["instance_token"] == instance]
            _link(chain)
            instances.append(
                {
                    "token": instance,
                    "category_token": category_token(category),
                    "nbr_annotations": len(chain),
                    "first_annotation_token": chain[0]["token"],
                    "last_annotation_token": chain[-1]["token"],
                }
            )
        scene = {
            "token": self.scene_token,
            "name": self.scene_name,
            "description": self.description,
            "log_token": self.log["token"],
            "nbr_samples": len(samples),
            "first_sample_token": samples[0]["token"],
            "last_sample_token": samples[-1]["token"],
        }
        tables = {
            "scene": [scene],
            "log": [self.log],
            "sample": samples,
            "sample_data": [{k: v for k, v in r.items() if not k.startswith("_")} for r in sample_data],
            "ego_pose": sorted(self.ego_pose, key=lambda r: (r["timestamp"], r["token"])),
            "sample_annotation": [{k: v for k, v in r.items() if not k.startswith("_")} for r in annotations],
            "instance": instances,
        }
        for name, rows in tables.items():
            check_rows(name, rows)
        return tables


def log_row(seed: int, scene_index: int, logfile: str, vehicle: str, date_captured: str, location: str) -> dict:
    return {
        "token": make_token(seed, "log", scene_index),
        "logfile": logfile,
        "vehicle": vehicle,
        "date_captured": date_captured,
        "location": location,
    }

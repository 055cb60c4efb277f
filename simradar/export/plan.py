"""The frame plan of one scene: which camera frames are written, which are keyframes, which radar sweep joins each
keyframe sample, which camera frame each sweep's `visible` truth refers to, and the sample every sample_data points to.

Without a lidar the keyframes follow the camera (a 2 Hz grid on the camera frames; the sample time is the keyframe
image's). With a lidar they follow it as in nuScenes: every lidar sweep nearest a 2 Hz grid is a keyframe sweep and
its timestamp is the sample's; the keyframe image is the camera frame nearest the moment the spinning lidar points
along the camera's optical axis (nuScenes triggers each camera then), `camera_lead_us` before the sweep timestamp.

Pure bookkeeping on integer microsecond timestamps; no I/O.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from simradar.errors import SimulationInputError
from simradar.export.config import ExportConfig
from simradar.traffic.timeline import nearest_indices


class PlanError(SimulationInputError):
    """The sensor rates and the export settings cannot form nuScenes samples."""


@dataclass(frozen=True)
class ScenePlan:
    """Indices refer to `camera_timestamps_us` (written camera frames only) and `radar_timestamps_us`."""

    camera_timestamps_us: np.ndarray  # (C,) int64, increasing
    camera_is_key: np.ndarray  # (C,) bool
    radar_timestamps_us: np.ndarray  # (R,) int64, increasing
    radar_is_key: np.ndarray  # (R,) bool
    sample_camera: np.ndarray  # (S,) index of each sample's keyframe camera frame
    sample_radar: np.ndarray  # (S,) index of each sample's keyframe radar sweep
    camera_sample: np.ndarray  # (C,) sample each camera frame points to
    radar_sample: np.ndarray  # (R,) sample each radar sweep points to
    radar_camera: np.ndarray  # (R,) camera frame that each sweep's `visible` truth refers to
    # Lidar sweeps (empty without a lidar): timestamps (each sweep's end), keyframe flags, the sample of each.
    lidar_timestamps_us: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))  # (L,)
    lidar_is_key: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))  # (L,)
    sample_lidar: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))  # (S,) or (0,) without lidar
    lidar_sample: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))  # (L,)

    @property
    def sample_timestamps_us(self) -> np.ndarray:
        if len(self.sample_lidar):
            return self.lidar_timestamps_us[self.sample_lidar]
        return self.camera_timestamps_us[self.sample_camera]

    def events(self) -> list[tuple[int, str, int]]:
        """(timestamp_us, 'camera' | 'radar' | 'lidar', index) in time order; at equal times camera, radar, lidar."""
        items = [(int(t), "camera", i) for i, t in enumerate(self.camera_timestamps_us)]
        items += [(int(t), "radar", i) for i, t in enumerate(self.radar_timestamps_us)]
        items += [(int(t), "lidar", i) for i, t in enumerate(self.lidar_timestamps_us)]
        rank = {"camera": 0, "radar": 1, "lidar": 2}
        return sorted(items, key=lambda e: (e[0], rank[e[1]], e[2]))


def _following_sample(sample_times: np.ndarray, times: np.ndarray) -> np.ndarray:
    """The sample that follows closest in time (nuScenes rule for non-keyframes); the last one after the end."""
    return np.minimum(np.searchsorted(sample_times, times, side="left"), len(sample_times) - 1)


def _grid_keys(times_us: np.ndarray, export: ExportConfig, sensor: str) -> np.ndarray:
    """Indices of the `times_us` nearest a `keyframe_rate_hz` grid from the first one (unique, sorted)."""
    key_period_us = 1e6 / export.keyframe_rate_hz
    period_us = float(np.median(np.diff(times_us))) if len(times_us) > 1 else key_period_us
    if key_period_us < period_us:
        raise PlanError(f"export.keyframe_rate_hz={export.keyframe_rate_hz} is faster than the {sensor} rate")
    n_keys = int((times_us[-1] - times_us[0]) // key_period_us) + 1
    targets = times_us[0] + np.round(np.arange(n_keys) * key_period_us).astype(np.int64)
    return np.unique(nearest_indices(times_us, targets))


def plan_scene(camera_all_us: np.ndarray, radar_us: np.ndarray, export: ExportConfig,
               lidar_us: np.ndarray | None = None, camera_lead_us: int = 0) -> ScenePlan:
    """Plan a scene from every camera frame time (at the camera rate), every radar sweep time and, with a lidar,
    every lidar sweep time (`camera_lead_us`: how long before a sweep's timestamp it looks along the camera axis)."""
    camera_all_us = np.asarray(camera_all_us, dtype=np.int64)
    radar_us = np.asarray(radar_us, dtype=np.int64)
    if len(camera_all_us) == 0 or len(radar_us) == 0:
        raise PlanError("a scene needs at least one camera frame and one radar sweep; make scene_seconds longer")
    if lidar_us is None:
        key_all = _grid_keys(camera_all_us, export, "camera")
    else:
        lidar_us = np.asarray(lidar_us, dtype=np.int64)
        if len(lidar_us) == 0:
            raise PlanError("a scene needs at least one lidar sweep; make scene_seconds longer")
        key_lidar = _grid_keys(lidar_us, export, "lidar")
        if export.lidar_sweeps == "keyframes_and_previous":
            k = export.lidar_sweeps_before_keyframe
            kept = np.unique(np.clip((key_lidar[:, None] - np.arange(k + 1)[None, :]).ravel(), 0, None))
            lidar_us, key_lidar = lidar_us[kept], np.searchsorted(kept, key_lidar)
        key_all = nearest_indices(camera_all_us, lidar_us[key_lidar] - int(camera_lead_us))
        if len(np.unique(key_all)) != len(key_all):
            raise PlanError("two lidar keyframes share their nearest camera frame; lower export.keyframe_rate_hz")

    if export.camera_frames == "all":
        written = np.arange(len(camera_all_us))
    else:
        k = export.frames_before_keyframe
        written = np.unique(np.clip((key_all[:, None] - np.arange(k + 1)[None, :]).ravel(), 0, None))
    camera_us = camera_all_us[written]
    camera_is_key = np.isin(written, key_all)
    sample_camera = np.flatnonzero(camera_is_key)
    sample_times = camera_us[sample_camera] if lidar_us is None else lidar_us[key_lidar]

    sample_radar = nearest_indices(radar_us, sample_times)
    if len(np.unique(sample_radar)) != len(sample_radar):
        raise PlanError("two keyframes share their nearest radar sweep; lower export.keyframe_rate_hz")
    radar_is_key = np.zeros(len(radar_us), dtype=bool)
    radar_is_key[sample_radar] = True

    camera_sample = _following_sample(sample_times, camera_us)
    camera_sample[sample_camera] = np.arange(len(sample_camera))
    radar_sample = _following_sample(sample_times, radar_us)
    radar_sample[sample_radar] = np.arange(len(sample_radar))
    radar_camera = nearest_indices(camera_us, radar_us)
    radar_camera[sample_radar] = sample_camera
    plan = ScenePlan(
        camera_us, camera_is_key, radar_us, radar_is_key, sample_camera, sample_radar, camera_sample, radar_sample,
        radar_camera,
    )
    if lidar_us is None:
        return plan
    lidar_is_key = np.zeros(len(lidar_us), dtype=bool)
    lidar_is_key[key_lidar] = True
    lidar_sample = _following_sample(sample_times, lidar_us)
    lidar_sample[key_lidar] = np.arange(len(key_lidar))
    return dataclasses.replace(plan, lidar_timestamps_us=lidar_us, lidar_is_key=lidar_is_key,
                               sample_lidar=key_lidar.astype(np.int64), lidar_sample=lidar_sample)

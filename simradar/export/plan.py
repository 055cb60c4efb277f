"""The frame plan of one scene: which camera frames are written, which are keyframes, which radar sweep joins each
keyframe sample, which camera frame each sweep's `visible` truth refers to, and the sample every sample_data points to.

Pure bookkeeping on integer microsecond timestamps; no I/O.
"""
from __future__ import annotations

from dataclasses import dataclass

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

    @property
    def sample_timestamps_us(self) -> np.ndarray:
        return self.camera_timestamps_us[self.sample_camera]

    def events(self) -> list[tuple[int, str, int]]:
        """(timestamp_us, 'camera' | 'radar', index) in time order; a camera frame before a sweep at the same time."""
        items = [(int(t), "camera", i) for i, t in enumerate(self.camera_timestamps_us)]
        items += [(int(t), "radar", i) for i, t in enumerate(self.radar_timestamps_us)]
        return sorted(items, key=lambda e: (e[0], e[1] != "camera", e[2]))


def _following_sample(sample_times: np.ndarray, times: np.ndarray) -> np.ndarray:
    """The sample that follows closest in time (nuScenes rule for non-keyframes); the last one after the end."""
    return np.minimum(np.searchsorted(sample_times, times, side="left"), len(sample_times) - 1)


def plan_scene(camera_all_us: np.ndarray, radar_us: np.ndarray, export: ExportConfig) -> ScenePlan:
    """Plan a scene from every camera frame time (at the camera rate) and every radar sweep time."""
    camera_all_us = np.asarray(camera_all_us, dtype=np.int64)
    radar_us = np.asarray(radar_us, dtype=np.int64)
    if len(camera_all_us) == 0 or len(radar_us) == 0:
        raise PlanError("a scene needs at least one camera frame and one radar sweep; make scene_seconds longer")
    key_period_us = 1e6 / export.keyframe_rate_hz
    camera_period_us = float(np.median(np.diff(camera_all_us))) if len(camera_all_us) > 1 else key_period_us
    if key_period_us < camera_period_us:
        raise PlanError(f"export.keyframe_rate_hz={export.keyframe_rate_hz} is faster than the camera rate")
    n_keys = int((camera_all_us[-1] - camera_all_us[0]) // key_period_us) + 1
    targets = camera_all_us[0] + np.round(np.arange(n_keys) * key_period_us).astype(np.int64)
    key_all = np.unique(nearest_indices(camera_all_us, targets))

    if export.camera_frames == "all":
        written = np.arange(len(camera_all_us))
    else:
        k = export.frames_before_keyframe
        written = np.unique(np.clip((key_all[:, None] - np.arange(k + 1)[None, :]).ravel(), 0, None))
    camera_us = camera_all_us[written]
    camera_is_key = np.isin(written, key_all)
    sample_camera = np.flatnonzero(camera_is_key)
    sample_times = camera_us[sample_camera]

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
    return ScenePlan(
        camera_us, camera_is_key, radar_us, radar_is_key, sample_camera, sample_radar, camera_sample, radar_sample,
        radar_camera,
    )

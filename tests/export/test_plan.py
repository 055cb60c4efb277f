"""The frame plan: 2 Hz keyframes from a 12 Hz camera, nearest radar sweeps, nuScenes sample pointers."""
from __future__ import annotations

import numpy as np
import pytest

from simradar.export.config import ExportConfig
from simradar.export.plan import PlanError, plan_scene

T0 = 1_000_000_000


def _times(rate_hz: float, phase_s: float, seconds: float) -> np.ndarray:
    n = int(np.floor((seconds - phase_s) * rate_hz - 1e-9)) + 1
    return T0 + np.round((phase_s + np.arange(n) / rate_hz) * 1e6).astype(np.int64)


def test_keyframes_every_sixth_camera_frame_and_nearest_radar():
    cam, radar = _times(12, 0.0, 3.0), _times(13, 0.031, 3.0)
    plan = plan_scene(cam, radar, ExportConfig())
    np.testing.assert_array_equal(np.flatnonzero(plan.camera_is_key), np.arange(0, len(cam), 6))
    assert np.all(np.diff(plan.sample_timestamps_us) == 500_000)
    for s, r in enumerate(plan.sample_radar):
        t = plan.sample_timestamps_us[s]
        assert np.abs(radar[r] - t) == np.min(np.abs(radar - t))  # closest sweep in time
        assert plan.radar_sample[r] == s and plan.radar_camera[r] == plan.sample_camera[s]
    # Non-keyframes point to the sample that follows closest in time (the last one after the end).
    for i in np.flatnonzero(~plan.camera_is_key):
        later = np.flatnonzero(plan.sample_timestamps_us >= cam[i])
        assert plan.camera_sample[i] == (later[0] if len(later) else len(plan.sample_camera) - 1)
    # A non-key sweep's truth refers to the nearest camera frame.
    for r in np.flatnonzero(~plan.radar_is_key):
        assert np.abs(cam[plan.radar_camera[r]] - radar[r]) == np.min(np.abs(cam - radar[r]))


def test_keyframes_and_previous_writes_k_frames_before_each_key():
    cam, radar = _times(12, 0.0, 3.0), _times(13, 0.031, 3.0)
    plan = plan_scene(cam, radar, ExportConfig(camera_frames="keyframes_and_previous", frames_before_keyframe=2))
    keys = np.arange(0, len(cam), 6)
    expected = np.unique(np.clip(np.concatenate([keys, keys - 1, keys - 2]), 0, None))
    np.testing.assert_array_equal(plan.camera_timestamps_us, cam[expected])
    assert plan.camera_is_key.sum() == len(keys)


def test_events_are_in_time_order():
    plan = plan_scene(_times(12, 0.0, 2.0), _times(13, 0.031, 2.0), ExportConfig())
    times = [e[0] for e in plan.events()]
    assert times == sorted(times) and len(times) == len(plan.camera_timestamps_us) + len(plan.radar_timestamps_us)


def test_impossible_keyframe_rate_is_an_error():
    with pytest.raises(PlanError, match="keyframe_rate_hz"):
        plan_scene(_times(12, 0.0, 2.0), _times(13, 0.031, 2.0), ExportConfig(keyframe_rate_hz=20.0))
    with pytest.raises(PlanError, match="radar sweep"):
        plan_scene(_times(12, 0.0, 2.0), _times(1, 0.031, 2.0), ExportConfig(keyframe_rate_hz=4.0))


def test_lidar_keyframes_and_previous_keeps_the_same_samples_and_k_sweeps_before_each():
    cam, radar, lidar = _times(12, 0.0, 3.0), _times(13, 0.031, 3.0), _times(20, 0.05, 3.0)
    full = plan_scene(cam, radar, ExportConfig(), lidar, 37_500)
    lean = plan_scene(cam, radar, ExportConfig(lidar_sweeps="keyframes_and_previous", lidar_sweeps_before_keyframe=1),
                      lidar, 37_500)
    np.testing.assert_array_equal(lean.sample_timestamps_us, full.sample_timestamps_us)  # 2 Hz on the 20 Hz sweeps
    np.testing.assert_array_equal(lean.sample_camera, full.sample_camera)
    keys = np.flatnonzero(full.lidar_is_key)
    expected = np.unique(np.clip(np.concatenate([keys, keys - 1]), 0, None))
    np.testing.assert_array_equal(lean.lidar_timestamps_us, lidar[expected])
    np.testing.assert_array_equal(lean.lidar_timestamps_us[lean.sample_lidar], lidar[keys])
    assert lean.lidar_is_key.sum() == len(keys) and np.all(lean.lidar_sample[lean.sample_lidar] == np.arange(len(keys)))

"""Sensor timestamps and 2 Hz keyframe selection."""
import numpy as np
import pytest

from simradar.traffic.timeline import keyframe_indices, nearest_indices, sensor_timestamps_us


def test_camera_timeline_of_a_nuscenes_scene():
    ts = sensor_timestamps_us(10**15, 20.0, 12.0, 0.0)
    assert ts.dtype == np.int64 and len(ts) == 240
    assert ts[0] == 10**15 and ts[12] - ts[0] == 1_000_000
    radar = sensor_timestamps_us(0, 20.0, 13.0, 0.031)
    assert radar[0] == 31_000 and len(radar) == 260 and radar[-1] < 20_000_000


def test_keyframes_every_sixth_camera_frame():
    ts = sensor_timestamps_us(0, 20.0, 12.0, 0.0)
    np.testing.assert_array_equal(keyframe_indices(ts, 2.0), np.arange(0, 240, 6))


def test_nearest_indices():
    np.testing.assert_array_equal(nearest_indices(np.array([0, 10, 20]), np.array([-5, 4, 6, 19, 99])), [0, 0, 1, 2, 2])


def test_bad_rate_rejected():
    with pytest.raises(ValueError):
        sensor_timestamps_us(0, 1.0, 0.0, 0.0)

"""Whole sweeps: truth alignment, ids, determinism, realism on a highway scene, config validation."""
import numpy as np
import pytest
from radar_scenes import highway_scene

from simradar.radar.config import RadarConfig
from simradar.radar.model import RadarSweep, simulate_sweep
from typedyaml import ConfigError, validate


def _run(seed):
    rng = np.random.default_rng(seed)
    return simulate_sweep(highway_scene(np.random.default_rng(99)), RadarConfig(), rng)


def test_truth_is_aligned_and_sorted():
    sw = _run(1)
    n = len(sw)
    assert isinstance(sw, RadarSweep) and 20 <= n <= 125
    for name in ("position_radar_m", "position_global_m", "point_velocity_global_mps", "body_velocity_global_mps"):
        assert getattr(sw, name).shape == (n, 3)
    for name in ("radial_velocity_mps", "radial_velocity_comp_mps", "kind", "instance_token", "body_id", "moving",
                 "snr_db", "body_yaw_rate_radps"):
        assert getattr(sw, name).shape == (n,)
    assert sw.kind.dtype == np.uint8 and sw.moving.dtype == bool
    np.testing.assert_array_equal(sw.fields["id"], np.arange(n))
    # The near list, then the far list, each sorted by measured range (the real pcd layout).
    assert np.all(np.diff(sw.scan_index) >= 0) and set(sw.scan_index) == {0, 1}
    for k in (0, 1):
        assert np.all(np.diff(np.hypot(sw.fields["x"], sw.fields["y"])[sw.scan_index == k]) >= 0)
    # Measured positions stay close to the truth (range noise 0.1 m, azimuth 0.3 deg, 0.2 m quantisation).
    r = np.linalg.norm(sw.position_radar_m[:, :2], axis=1)
    err = np.hypot(sw.fields["x"] - sw.position_radar_m[:, 0], sw.fields["y"] - sw.position_radar_m[:, 1])
    assert np.all(err <= 0.6 + 5 * np.radians(0.3) * r)
    assert sw.timestamp_us == 1_000_000


def test_same_seed_same_sweep():
    a, b, c = _run(3), _run(3), _run(4)
    assert a.fields.tobytes() == b.fields.tobytes()
    np.testing.assert_array_equal(a.position_radar_m, b.position_radar_m)
    np.testing.assert_array_equal(a.body_id, b.body_id)
    assert a.fields.tobytes() != c.fields.tobytes()


def test_highway_realism():
    sweeps = [_run(s) for s in range(10)]
    counts = np.array([len(s) for s in sweeps])
    kinds = np.concatenate([s.kind for s in sweeps])
    assert 35 <= counts.mean() and counts.max() <= 125
    assert np.mean(kinds == 1) > 0.5  # most returns are static scenery (guardrails, posts)
    assert np.mean(kinds == 0) > 0.05
    # every kind but clutter: false alarms are Pfa x cells = 0.006 per sweep (test_radar_street.py)
    assert all(np.mean(kinds == k) > 0 for k in (0, 1, 3, 4)) and np.mean(kinds == 2) < 0.01
    ranges = np.concatenate([np.hypot(s.fields["x"], s.fields["y"]) for s in sweeps])
    assert 25 <= ranges.mean() <= 60


@pytest.mark.parametrize(
    "bad",
    [{"rate_hz": -13.0}, {"clutter_rate_per_sweep": -1.0}, {"range_noise_m": -0.1},
     {"fov_zones": [{"half_angle_deg": 100.0, "max_range_m": 70}]}, {"fov_zones": []},
     {"underbody_probability": 1.5}, {"max_detections": 0}, {"min_range_m": 300.0},
     {"scatterer_height_fraction": [0.8, 0.2]}, {"nonsense_key": 1}],
)
def test_impossible_values_are_rejected(bad):
    with pytest.raises(ConfigError) as err:
        validate(RadarConfig, bad, "rig.yaml")
    assert "rig.yaml" in str(err.value)


def test_zones_load_from_yaml_mappings():
    cfg = validate(RadarConfig, {"fov_zones": [{"half_angle_deg": 9, "max_range_m": 250}]}, "rig.yaml")
    assert cfg.max_range_m == 250.0 and cfg.fov_zones[0].gain_db == 0.0

"""Scene-level behaviour: motion classes, ego speed variation, determinism, scenarios, scenery and ids."""
import re
from pathlib import Path

import numpy as np
import pytest

from simradar.traffic.config import TrafficConfig
from simradar.traffic.simulation import TrafficSimulation
from simradar.traffic.vehicles import instance_token
from typedyaml import load_yaml, validate

CONFIGS = Path(__file__).resolve().parents[2] / "configs" / "sim"


def _traffic(name: str) -> TrafficConfig:
    path = CONFIGS / name
    return validate(TrafficConfig, load_yaml(path)["traffic"], str(path))


@pytest.fixture(scope="module")
def default_scene():
    sim = TrafficSimulation(_traffic("highway.yaml"), seed=0, start_timestamp_us=5_000_000)
    return [sim.snapshot(5_000_000 + int(t * 1e6)) for t in np.arange(0.0, 20.0, 0.5)]


def test_default_run_has_moving_and_stationary_vehicles(default_scene):
    for snap in default_scene:
        speed = np.linalg.norm(snap.vehicles.velocity_global_mps, axis=1)
        assert (speed >= 0.2).any() and (speed < 0.2).any()
        parked = np.array([i in snap.parked_ids for i in snap.vehicles.ids])
        assert parked.any() and np.all(speed[parked] == 0.0)
    stopped_in_lane = [np.any((np.linalg.norm(s.vehicles.velocity_global_mps, axis=1) < 0.2)
                              & ~np.isin(s.vehicles.ids, list(s.parked_ids))) for s in default_scene]
    assert any(stopped_in_lane)


def test_ego_speed_varies_over_a_default_scene(default_scene):
    speeds = [s.ego.speed_mps for s in default_scene]
    assert max(speeds) - min(speeds) > 4.0


def test_boxes_stand_on_the_ground_and_ids_are_tokens(default_scene):
    snap = default_scene[3]
    np.testing.assert_allclose(snap.vehicles.center_global_m[:, 2], snap.vehicles.size_wlh_m[:, 2] / 2)
    assert all(re.fullmatch(r"[0-9a-f]{32}", i) for i in snap.vehicles.ids)
    assert set(snap.vehicles.category) <= {"vehicle.car", "vehicle.truck", "vehicle.bus.rigid"}
    assert len(set(snap.vehicles.ids)) == len(snap.vehicles)


def test_scenery_and_road_geometry(default_scene):
    snap = default_scene[0]
    cats = set(snap.scenery.category)
    assert cats == {"static.guardrail", "static.post", "static.sign"}
    assert all(i.startswith("scenery/") for i in snap.scenery.ids)
    assert np.all(snap.scenery.velocity_global_mps == 0)
    styles = {m.style for m in snap.road.markings}
    assert styles == {"solid", "dashed"}
    rails = np.concatenate(snap.road.guardrail_lines_global_m)
    guard = np.array([c == "static.guardrail" for c in snap.scenery.category])
    # every guardrail segment centre lies on a guardrail line (within 1 cm laterally)
    d = np.min(np.abs(snap.scenery.center_global_m[guard, None, 1] - rails[None, :, 1]), axis=1)
    assert np.all(d < 0.01)
    xs = snap.scenery.center_global_m[:, 0]
    assert xs.min() > snap.ego.position_global_m[0] - 60 and xs.max() < snap.ego.position_global_m[0] + 1300


def test_same_seed_same_snapshots_other_seed_differs():
    cfg = _traffic("dense.yaml")
    a = TrafficSimulation(cfg, seed=7, start_timestamp_us=0)
    b = TrafficSimulation(cfg, seed=7, start_timestamp_us=0)
    c = TrafficSimulation(cfg, seed=8, start_timestamp_us=0)
    for t in (0, 1_234_567, 3_000_001):
        sa, sb, sc = a.snapshot(t), b.snapshot(t), c.snapshot(t)
        assert sa.vehicles.ids == sb.vehicles.ids
        np.testing.assert_array_equal(sa.vehicles.center_global_m, sb.vehicles.center_global_m)
        np.testing.assert_array_equal(sa.ego.position_global_m, sb.ego.position_global_m)
        assert sa.vehicles.ids != sc.vehicles.ids
    assert instance_token(7, 0, 1) == instance_token(7, 0, 1) != instance_token(7, 1, 1)


@pytest.mark.parametrize("name", ["highway.yaml", "merge.yaml", "roundabout.yaml", "congested.yaml"])
def test_scenarios_run_five_seconds(name):
    sim = TrafficSimulation(_traffic(name), seed=1, start_timestamp_us=0)
    first = sim.snapshot(0)
    for t in np.arange(0.0, 5.0, 1 / 12):
        snap = sim.snapshot(int(t * 1e6))
        assert np.isfinite(snap.vehicles.center_global_m).all() and len(snap.vehicles) > 0
    assert np.linalg.norm(snap.ego.position_global_m - first.ego.position_global_m) > 10.0


def test_congested_ego_stops():
    sim = TrafficSimulation(_traffic("congested.yaml"), seed=0, start_timestamp_us=0)
    speeds = [sim.snapshot(int(t * 1e6)).ego.speed_mps for t in np.arange(0.0, 20.0, 0.5)]
    assert min(speeds) < 0.2 and max(speeds) > 5.0


def test_timestamps_must_not_decrease():
    sim = TrafficSimulation(TrafficConfig(vehicles_count=2), seed=0, start_timestamp_us=0)
    sim.snapshot(100_000)
    with pytest.raises(ValueError, match="must not decrease"):
        sim.snapshot(99_999)


def test_vehicle_count_stays_flat_over_a_long_episode():
    sim = TrafficSimulation(TrafficConfig(vehicles_count=10, stopped_count=0), seed=2, start_timestamp_us=0)
    sim.snapshot(0)
    start = len(sim._road.vehicles)
    counts = [len(sim._road.vehicles) for t in range(0, 60, 2) if sim.snapshot(t * 1_000_000)]
    assert max(counts) <= start
    assert len(sim.snapshot(60_000_000).vehicles) > 0

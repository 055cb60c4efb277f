"""NeighbourRoad answers highway-env's neighbour search from per-lane tables: the same answers, the same traffic."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from highway_env.road.road import Road

from simradar.traffic import simulation
from simradar.traffic.config import TrafficConfig
from simradar.traffic.neighbours import NeighbourRoad
from typedyaml import load_yaml, validate

CONFIGS = Path(__file__).resolve().parents[2] / "configs" / "sim"


def _traffic(name: str) -> TrafficConfig:
    path = CONFIGS / name
    return validate(TrafficConfig, load_yaml(path)["traffic"], str(path))


@pytest.mark.parametrize("name", ["highway.yaml", "merge.yaml", "roundabout.yaml"])
def test_tables_give_highway_envs_neighbours_for_every_vehicle_and_lane(name):
    sim = simulation.TrafficSimulation(_traffic(name), seed=3, start_timestamp_us=0, duration_s=6.0)
    road = sim._road
    assert isinstance(road, NeighbourRoad)
    checked = 0
    for t_s in (0.0, 2.0, 4.0):
        sim.snapshot(int(t_s * 1e6))
        lanes = {v.lane_index for v in road.vehicles} | {v.target_lane_index for v in road.vehicles}
        road._tables = {}  # as inside act(): positions fixed
        try:
            for v in road.vehicles:
                for lane in lanes:
                    assert road.neighbour_vehicles(v, lane) == Road.neighbour_vehicles(road, v, lane)
                    checked += 1
        finally:
            road._tables = None
    assert checked > 100


@pytest.mark.parametrize("name", ["highway.yaml", "merge.yaml"])
def test_traffic_is_the_same_as_with_highway_envs_road(name, monkeypatch):
    def run():
        sim = simulation.TrafficSimulation(_traffic(name), seed=1, start_timestamp_us=0, duration_s=8.0)
        return [sim.snapshot(int(t * 1e6)) for t in np.arange(0.0, 8.0, 0.5)]

    fast = run()
    monkeypatch.setattr(simulation, "NeighbourRoad", Road)
    reference = run()
    assert type(fast[0]) is type(reference[0])
    for a, b in zip(fast, reference):
        assert a.vehicles.ids == b.vehicles.ids
        np.testing.assert_array_equal(a.vehicles.center_global_m, b.vehicles.center_global_m)
        np.testing.assert_array_equal(a.vehicles.velocity_global_mps, b.vehicles.velocity_global_mps)
        np.testing.assert_array_equal(a.ego.position_global_m, b.ego.position_global_m)


def test_traffic_import_leaves_out_gym_pygame_and_matplotlib():
    code = ("import sys, simradar.traffic.simulation; "
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'gymnasium', 'pygame', 'matplotlib', 'pandas'}))")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    assert out.strip() == "[]"

"""Urban scenario: stops at red lights and restarts, the dilemma zone, kerb parking and city scenery, bad config."""
from pathlib import Path

import numpy as np
import pytest

from simradar.config import load_sim_config
from simradar.traffic.config import TrafficConfig
from simradar.traffic.simulation import TrafficSimulation
from typedyaml import ConfigError, load_yaml, validate

CONFIGS = Path(__file__).resolve().parents[2] / "configs" / "sim"
CITY = {"static.building", "static.barrier", "static.pole", "static.sign", "static.post", "static.kerb", "static.tree",
        "static.bin", "static.hydrant", "static.bollard", "static.railing"}


def _urban(name: str = "urban.yaml", **updates) -> TrafficConfig:
    raw = load_yaml(CONFIGS / name)["traffic"]
    for path, value in updates.items():
        node = raw
        *parents, leaf = path.split("__")
        for key in parents:
            node = node.setdefault(key, {})
        node[leaf] = value
    return validate(TrafficConfig, raw, name)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(int), [0]])))
    return list(zip(edges[::2], edges[1::2]))


@pytest.fixture(scope="module")
def urban_scene():
    sim = TrafficSimulation(_urban(), seed=0, start_timestamp_us=0, duration_s=20.0)
    times = np.arange(0.0, 20.0, 0.1)
    return sim, times, [sim.snapshot(int(round(t * 1e6))) for t in times]


def test_ego_stops_two_seconds_then_restarts(urban_scene):
    _, times, snaps = urban_scene
    speed = np.array([s.ego.speed_mps for s in snaps])
    position = np.array([s.ego.position_global_m[:2] for s in snaps])
    stops = [(a, b) for a, b in _runs(speed < 0.2) if times[b - 1] - times[a] >= 2.0 and b < len(times)]
    assert stops, f"no ego stop >= 2 s (min speed {speed.min():.2f} m/s)"
    a, b = stops[0]
    # (nearly) standing: the distance covered during the stop is the integral of its speed, < 0.2 m/s x duration
    covered = np.linalg.norm(position[b - 1] - position[a])
    assert covered < 0.2 * (times[b - 1] - times[a])
    assert covered == pytest.approx(np.trapezoid(speed[a:b], times[a:b]), abs=0.03)
    assert speed[b:].max() > 1.5 and np.linalg.norm(position[-1] - position[b - 1]) > 2.0
    assert 0.0 <= speed.min() and speed.max() <= 15.0


def _lone_ego(first_red_at_s: float, speed_mps: float) -> TrafficSimulation:
    cfg = _urban(vehicles_count=0, urban__cross_vehicles_count=0, urban__parking_occupancy=0.0,
                 urban__arrival_rate_vps=0.0, ego__initial_speed_mps=speed_mps,
                 ego__speed_schedule=[[0.0, speed_mps]],
                 urban__signals={"cycle_s": 40.0, "main_green_s": 18.0, "clearance_s": 2.0,
                                 "first_red_at_s": [first_red_at_s, first_red_at_s]})
    return TrafficSimulation(cfg, seed=3, start_timestamp_us=0, duration_s=30.0)


def _stop_line_x(cfg: TrafficConfig) -> float:
    u = cfg.urban
    return u.first_intersection_ahead_m - u.cross_lane_width_m - u.crosswalk_width_m - u.signals.stop_line_setback_m


def test_lone_ego_stops_at_the_line_for_the_whole_red_and_goes_on_green():
    sim = _lone_ego(first_red_at_s=0.0, speed_mps=10.0)
    line_x, half = _stop_line_x(sim.config), sim.config.ego.length_m / 2
    red_s = sim.config.urban.signals.cycle_s - sim.config.urban.signals.main_green_s
    times = np.arange(0.0, 30.0, 0.1)
    front, speed = [], []
    for t in times:
        sim.snapshot(int(round(t * 1e6)))
        front.append(float(sim.ego.position[0]) + half)
        speed.append(float(sim.ego.speed))
    front, speed = np.array(front), np.array(speed)
    during_red = times < red_s
    assert front[during_red].max() <= line_x  # never past the line on red
    stopped = during_red & (speed < 0.05)
    assert stopped.any() and line_x - front[stopped].max() < 3.0  # stops close to the line
    assert speed[(times > red_s + 3.0)].max() > 3.0 and front[-1] > line_x + 20.0  # and goes on green


def test_ego_in_the_dilemma_zone_drives_on():
    # Red starts when the front bumper is 8 m before the line at 10 m/s: stopping needs 6.25 m/s^2 > 3.5 (commit).
    probe = _lone_ego(first_red_at_s=1000.0, speed_mps=10.0)
    t_red = (_stop_line_x(probe.config) - 8.0 - probe.config.ego.length_m / 2) / 10.0
    sim = _lone_ego(first_red_at_s=t_red, speed_mps=10.0)
    speeds = [sim.snapshot(int(round(t * 1e6))).ego.speed_mps for t in np.arange(0.0, t_red + 3.0, 0.1)]
    assert min(speeds) > 9.0


def test_kerb_parking_and_city_scenery(urban_scene):
    sim, _, snaps = urban_scene
    cfg, snap = sim.config, snaps[0]
    u, w = cfg.urban, cfg.lane_width_m
    right_kerb_g = -(cfg.lanes_count * w + u.parking_width_m)  # global y (highway-env y flipped)
    left_kerb_g = u.opposing_lanes_count * w + u.parking_width_m
    parked = np.isin(snap.vehicles.ids, list(snap.parked_ids))
    y, half_w = snap.vehicles.center_global_m[parked, 1], snap.vehicles.size_wlh_m[parked, 0] / 2
    on_right = y < 0
    # inside the parking strips, clear of the travel lanes
    assert np.all(y[on_right] - half_w[on_right] >= right_kerb_g - 1e-6)
    assert np.all(y[on_right] + half_w[on_right] <= right_kerb_g + u.parking_width_m + 1e-6)
    assert np.all(y[~on_right] + half_w[~on_right] <= left_kerb_g + 1e-6)
    assert np.all(y[~on_right] - half_w[~on_right] >= left_kerb_g - u.parking_width_m - 1e-6)
    assert {"vehicle.car", "vehicle.truck"} <= set(np.array(snap.vehicles.category)[parked])
    cats = np.array(snap.scenery.category)
    assert set(cats) == CITY and len(cats) < 600
    buildings = snap.scenery.take(cats == "static.building")
    near_face = np.abs(buildings.center_global_m[:, 1]) - buildings.size_wlh_m[:, 0] / 2
    kerb = np.where(buildings.center_global_m[:, 1] < 0, -right_kerb_g, left_kerb_g)
    np.testing.assert_allclose(near_face, kerb + u.scenery.sidewalk_width_m, atol=1e-6)
    walls = np.concatenate(snap.road.wall_lines_global_m)
    assert len(snap.road.wall_lines_global_m) == len(buildings)
    assert np.all(np.isin(np.round(np.abs(walls[:, 1]), 6), np.round(near_face, 6))) and np.all(walls[:, 2] == 0)
    assert np.all(snap.scenery.velocity_global_mps == 0)


def test_two_way_traffic_and_cross_traffic(urban_scene):
    _, _, snaps = urban_scene
    headings = np.concatenate([s.vehicles.yaw_global_rad[np.linalg.norm(s.vehicles.velocity_global_mps, axis=1) > 1]
                               for s in snaps[::20]])
    c = np.cos(headings)
    assert (c > 0.9).any() and (c < -0.9).any() and (np.abs(c) < 0.1).any()  # with, against and across the ego
    cats = set().union(*(s.vehicles.category for s in snaps[::20]))
    assert {"vehicle.car", "vehicle.truck", "vehicle.bus.rigid"} <= cats


def test_same_seed_same_urban_scene():
    a = TrafficSimulation(_urban(), seed=5, start_timestamp_us=0, duration_s=5.0)
    b = TrafficSimulation(_urban(), seed=5, start_timestamp_us=0, duration_s=5.0)
    for t in (0, 2_500_000, 4_900_000):
        sa, sb = a.snapshot(t), b.snapshot(t)
        assert sa.vehicles.ids == sb.vehicles.ids
        np.testing.assert_array_equal(sa.vehicles.center_global_m, sb.vehicles.center_global_m)
    np.testing.assert_array_equal(sa.scenery.center_global_m, sb.scenery.center_global_m)


def _write(tmp_path, body: str) -> Path:
    path = tmp_path / "bad_urban.yaml"
    parked = "" if "parked_count" in body else "  parked_count: 0\n"
    path.write_text("traffic:\n  scenario: urban\n  scenery: {guardrails: false}\n" + parked + body)
    return path


@pytest.mark.parametrize("body,field", [
    ("  urban:\n    parked_clases: {car: 1.0}\n", "urban.parked_clases"),
    ("  urban:\n    parking_occupancy: 1.5\n", "urban.parking_occupancy"),
    ("  urban:\n    signals: {cycle_s: 30, main_green_s: 28}\n", "cross-street green"),
    ("  urban:\n    parked_classes: {tram: 1.0}\n", "parked_classes"),
    ("  urban:\n    block_length_m: 20\n", "block_length_m"),
    ("  urban:\n    opposing_lanes_count: 5\n", "urban.opposing_lanes_count"),
    ("  parked_count: 3\n", "parked_count"),
    ("  urban:\n    cross_street_length_m: 12\n", "cross_street_length_m"),
    ("  urban:\n    signals: {first_red_at_s: [3, -3]}\n", "first_red_at_s"),
])
def test_bad_urban_config_names_file_and_field(tmp_path, body, field):
    with pytest.raises(ConfigError, match=rf"bad_urban\.yaml.*{field}") as err:
        load_sim_config(_write(tmp_path, body))
    assert "\n" not in str(err.value).strip()


def test_vectorised_lookups_equal_highway_env(urban_scene):
    from highway_env.road.road import Road, RoadNetwork

    sim, _, _ = urban_scene
    road, network = sim._road, sim._road.network
    rng = np.random.default_rng(0)
    for _ in range(300):
        p, heading = rng.uniform([-50, -60], [300, 60]), float(rng.uniform(-np.pi, np.pi))
        assert network.get_closest_lane_index(p, heading) == RoadNetwork.get_closest_lane_index(network, p, heading)
    for v in road.vehicles:
        assert road._neighbours_on(v, network.get_lane(v.lane_index)) == Road.neighbour_vehicles(road, v)


def test_dense_urban_config_runs_one_lane_each_way():
    cfg = _urban("urban_dense.yaml")
    sim = TrafficSimulation(cfg, seed=1, start_timestamp_us=0, duration_s=5.0)
    lanes = {i[:2] for i in sim._road.network.lanes_dict()}
    assert {("w0", "e0"), ("e1", "w1")} <= lanes and len(sim._road.network.graph["w0"]["e0"]) == 1
    for t in np.arange(0.0, 5.0, 0.25):
        snap = sim.snapshot(int(t * 1e6))
        assert np.isfinite(snap.vehicles.center_global_m).all() and len(snap.vehicles) > 0


def test_signal_phases_follow_the_cycle():
    from simradar.traffic.config import SignalConfig
    from simradar.traffic.signals import SignalPlan

    plan = SignalPlan(SignalConfig(cycle_s=40.0, main_green_s=18.0, clearance_s=2.0), np.array([0.0, 10.0]))
    t = np.arange(0.0, 80.0, 0.25)
    main = np.array([plan.is_red(0, "main", x) for x in t])
    cross = np.array([plan.is_red(0, "cross", x) for x in t])
    np.testing.assert_array_equal(main, (t % 40.0) >= 18.0)
    np.testing.assert_array_equal(~cross, ((t % 40.0) >= 20.0) & ((t % 40.0) < 38.0))
    assert not np.any(~main & ~cross)  # never green both ways
    # time since red, and one red-period number per contiguous red
    assert plan.red_for_s(0, "main", 25.0) == pytest.approx(7.0)
    assert plan.red_for_s(0, "cross", 5.0) == pytest.approx(7.0) and plan.red_for_s(1, "main", 5.0) == 0.0
    for group, red in (("main", main), ("cross", cross)):
        for a, b in _runs(red):
            assert len({plan.red_index(0, group, x) for x in t[a:b]}) == 1

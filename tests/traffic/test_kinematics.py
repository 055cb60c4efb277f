"""Closed-form kinematics of the traffic read-out: Euler steps, interpolation, velocities, the y flip."""
import numpy as np
from highway_env.road.road import Road
from highway_env.vehicle.kinematics import Vehicle

from simradar.traffic.config import TrafficConfig
from simradar.traffic.kinematics import StepRecord, interpolate_global, rear_axle
from simradar.traffic.scenarios import build_layout
from simradar.traffic.simulation import TrafficSimulation
from simradar.traffic.vehicles import SimVehicle, VehicleSpec

SPEC = VehicleSpec("x" * 32, "vehicle.car", (1.8, 4.5, 1.5), (1, 2, 3), 10.0)


def _record(v: Vehicle, t_s: float = 0.0) -> StepRecord:
    return StepRecord(t_s, v.position[None].copy(), np.array([v.heading]), np.array([v.speed]),
                      np.array([float(v.action["steering"])]), np.array([v.LENGTH]),
                      np.array([float(v.action["acceleration"])]))


def _lone_sim(speed_mps: float, **kw) -> TrafficSimulation:
    cfg = TrafficConfig(lanes_count=1, vehicles_count=0, parked_count=0, stopped_count=0,
                        ego={"lane": 0, "initial_speed_mps": speed_mps, "speed_schedule": [[0.0, speed_mps]],
                             "lane_changes": False}, **kw)
    return TrafficSimulation(cfg, seed=0, start_timestamp_us=1_000_000)


def test_constant_speed_straight_moves_speed_times_time():
    sim = _lone_sim(20.0)
    a, b = sim.snapshot(1_000_000), sim.snapshot(3_000_000)
    np.testing.assert_allclose(b.ego.position_global_m - a.ego.position_global_m, [40.0, 0.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(b.ego.velocity_global_mps, [20.0, 0.0, 0.0], atol=1e-9)
    assert abs(b.ego.yaw_rate_radps) < 1e-12


def test_interpolation_matches_highway_env_euler_step():
    road = Road(build_layout(TrafficConfig()).network)
    for steering, tau in ((0.08, 1 / 15), (-0.2, 0.031), (0.3, 0.0)):
        v = Vehicle(road, [10.0, 3.0], heading=0.2, speed=17.0)
        v.act({"steering": steering, "acceleration": 1.5})
        record = _record(v)
        v.step(tau)  # highway-env's own Euler update over tau
        state = interpolate_global(record, tau)
        np.testing.assert_allclose(state.position_m[0], [v.position[0], -v.position[1]], atol=1e-12)
        np.testing.assert_allclose(state.yaw_rad[0], -v.heading, atol=1e-12)
        beta = np.arctan(np.tan(steering) / 2)
        np.testing.assert_allclose(state.velocity_mps[0], 17.0 * np.array([np.cos(0.2 + beta), -np.sin(0.2 + beta)]))
        np.testing.assert_allclose(state.yaw_rate_radps[0], -17.0 * np.sin(beta) / (Vehicle.LENGTH / 2))


def test_rear_axle_velocity_is_speed_cos_beta_along_heading():
    road = Road(build_layout(TrafficConfig()).network)
    v = Vehicle(road, [0.0, 0.0], heading=0.4, speed=12.0)
    v.act({"steering": 0.25, "acceleration": 0.0})
    state = interpolate_global(_record(v), 0.0)  # at the step start the heading is the model's own
    _, vel = rear_axle(state, np.array([v.LENGTH]))
    beta = np.arctan(np.tan(0.25) / 2)
    yaw = state.yaw_rad[0]
    np.testing.assert_allclose(vel[0], 12.0 * np.cos(beta) * np.array([np.cos(yaw), np.sin(yaw)]), atol=1e-12)


def test_velocities_are_finite_differences_of_snapshot_poses():
    cfg = TrafficConfig(vehicles_count=12, parked_count=0)
    sim = TrafficSimulation(cfg, seed=3, start_timestamp_us=0)
    dt_us = 1e6 / cfg.simulation_frequency_hz
    delta_us = 1000
    checked = 0
    for k in (5, 40, 90):
        t = int(k * dt_us + 0.3 * dt_us)
        a, b = sim.snapshot(t), sim.snapshot(t + delta_us)
        fd = (b.ego.position_global_m - a.ego.position_global_m) / (delta_us * 1e-6)
        np.testing.assert_allclose(fd, a.ego.velocity_global_mps, atol=1e-6)
        np.testing.assert_allclose((b.ego.yaw_global_rad - a.ego.yaw_global_rad) / 1e-3, a.ego.yaw_rate_radps, atol=1e-8)
        ids_b = {i: n for n, i in enumerate(b.vehicles.ids)}
        for n, i in enumerate(a.vehicles.ids):
            m = ids_b[i]
            fd = (b.vehicles.center_global_m[m] - a.vehicles.center_global_m[n]) / 1e-3
            np.testing.assert_allclose(fd, a.vehicles.velocity_global_mps[n], atol=1e-6)
            yaw_fd = (b.vehicles.yaw_global_rad[m] - a.vehicles.yaw_global_rad[n]) / 1e-3
            np.testing.assert_allclose(yaw_fd, a.vehicles.yaw_rate_radps[n], atol=1e-8)
            checked += 1
    assert checked > 10


def test_lane_change_to_highway_env_left_moves_to_the_global_left():
    """Lane 0 is left of lane 1 for a driver in highway-env (y to the right); in the global frame the move must
    have a positive component along the left normal (-sin yaw, cos yaw) of the right-handed, z-up frame."""
    layout = build_layout(TrafficConfig(lanes_count=2))
    road = Road(layout.network)
    lane = layout.network.get_lane(("a", "b", 1))
    v = SimVehicle(road, lane.position(400.0, 0.0), 0.0, 20.0, SPEC, 20.0, enable_lane_change=False)
    v.target_lane_index = ("a", "b", 0)
    road.vehicles.append(v)
    start = interpolate_global(_record(v), 0.0)
    for _ in range(60):
        road.act()
        road.step(1 / 15)
    end = interpolate_global(_record(v), 0.0)
    move = end.position_m[0] - start.position_m[0]
    yaw = start.yaw_rad[0]
    left = np.array([-np.sin(yaw), np.cos(yaw)])
    np.testing.assert_allclose(move @ left, layout.network.get_lane(("a", "b", 1)).start[1], atol=0.05)
    assert move[1] > 3.0

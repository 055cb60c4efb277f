"""3D line of sight: points hidden by a vehicle, on vehicles or on scenery, come back only as under-body returns."""
import numpy as np
from radar_scenes import TRUCK_WLH_M, boxes, ego, snapshot

from simradar.radar.config import RadarConfig
from simradar.radar.model import simulate_sweep
from simradar.radar.visibility import hidden_by_vehicles
from simradar.world import KIND_UNDERBODY, KIND_VEHICLE
from test_radar_doppler import QUIET


def test_ray_through_a_square_is_blocked():
    block = boxes([dict(id="b", center=(10.0, 0.0, 0.75), size=(2.0, 2.0, 1.5))])
    pts = np.array([[20.0, 0.0, 0.5], [20.0, 5.0, 0.5], [9.0, 0.0, 0.5], [5.0, 0.0, 0.5], [10.0, 0.5, 0.5]])
    # behind; beside (ray passes at y = 2.5 at x = 10); on the block's near face but owned by it; in front; inside
    own = np.array([-1, -1, 0, -1, -1])
    np.testing.assert_array_equal(hidden_by_vehicles(pts, own, np.zeros(3), block), [True, False, False, False, True])


def _truck_and_car(underbody_probability):
    truck = dict(id="truck", category="vehicle.truck", center=(20.0, 0.0, 1.8), size=TRUCK_WLH_M, rcs=20.0,
                 velocity=(20.0, 0.0, 0.0))
    car = dict(id="car", center=(45.0, 0.0, 0.75), velocity=(22.0, 0.0, 0.0))
    post = dict(id="scenery/post/0", category="static.post", center=(60.0, 0.3, 0.5), size=(0.1, 0.1, 1.0), rcs=20.0)
    cfg = RadarConfig(**{**QUIET, "underbody_probability": underbody_probability, "underbody_loss_db": 0.0})
    return snapshot(ego(20.0), boxes([truck, car]), boxes([post])), cfg


def test_car_behind_truck_gives_only_underbody_returns():
    snap, cfg = _truck_and_car(1.0)
    rng = np.random.default_rng(0)
    sweeps = [simulate_sweep(snap, cfg, rng) for _ in range(5)]
    car_kinds = np.concatenate([s.kind[s.body_id == "car"] for s in sweeps])
    assert len(car_kinds) > 0 and set(car_kinds) == {KIND_UNDERBODY}
    assert all(set(s.kind[s.body_id == "truck"]) == {KIND_VEHICLE} for s in sweeps)
    post = np.concatenate([s.kind[s.body_id == "scenery/post/0"] for s in sweeps])  # the path under the truck
    assert len(post) > 0 and set(post) == {KIND_UNDERBODY}                          # serves scenery too
    assert all(set(s.instance_token[s.body_id == "scenery/post/0"]) <= {""} for s in sweeps)
    # Under-body returns carry the car's true position and velocity.
    s = sweeps[0]
    car = s.body_id == "car"
    assert np.all(np.abs(s.position_global_m[car, 0] - 45.0) <= 2.25 + 1e-9)
    np.testing.assert_allclose(s.point_velocity_global_mps[car], [[22.0, 0.0, 0.0]] * int(car.sum()))
    assert set(s.instance_token[car]) == {"car"}


def test_car_behind_truck_is_silent_without_underbody():
    snap, cfg = _truck_and_car(0.0)
    sw = simulate_sweep(snap, cfg, np.random.default_rng(0))
    assert "car" not in set(sw.body_id) and "scenery/post/0" not in set(sw.body_id) and "truck" in set(sw.body_id)


def test_car_beside_truck_is_seen_directly():
    truck = dict(id="truck", category="vehicle.truck", center=(20.0, 0.0, 1.8), size=TRUCK_WLH_M)
    car = dict(id="car", center=(45.0, 7.5, 0.75))
    sw = simulate_sweep(snapshot(ego(20.0), boxes([truck, car])), RadarConfig(**QUIET), np.random.default_rng(0))
    assert set(sw.kind[sw.body_id == "car"]) == {KIND_VEHICLE}


def test_tall_points_are_seen_over_a_low_blocker():
    """3D ray from a sensor 0.5 m up: over a car 1.5 m tall at 10 m, a facade point at 20 m is hidden below
    z = 0.5 + (1.5 - 0.5) * 20 / 9 = 2.72 m (the ray meets the roof at the car's near face, x = 9 m) and seen above."""
    car = boxes([dict(id="b", center=(10.0, 0.0, 0.75), size=(2.0, 2.0, 1.5))])
    z = np.array([0.5, 2.6, 2.85, 6.0])
    pts = np.column_stack([np.full(4, 20.0), np.zeros(4), z])
    hidden = hidden_by_vehicles(pts, np.full(4, -1), np.array([0.0, 0.0, 0.5]), car)
    np.testing.assert_array_equal(hidden, [True, True, False, False])


def test_low_points_are_seen_under_a_vehicle_body():
    """Sensor 0.5 m up, car body from its 0.2 m ground clearance to 1.5 m, footprint x 9..11 m, points at x = 12 m
    (the ray ends 0.05 m short): it is highest in the footprint where it enters, at 0.5 + (z_p - 0.5) 9 / 11.95, and
    passes under the body where that is below 0.2 m: z_p < 0.5 - 0.3 x 11.95 / 9 = 0.102 m. Without the clearance
    every low point is hidden."""
    car = boxes([dict(id="b", center=(10.0, 0.0, 0.75), size=(2.0, 2.0, 1.5))])
    z = np.array([0.03, 0.09, 0.12, 0.4])
    pts = np.column_stack([np.full(4, 12.0), np.zeros(4), z])
    sensor = np.array([0.0, 0.0, 0.5])
    np.testing.assert_array_equal(hidden_by_vehicles(pts, np.full(4, -1), sensor, car, 0.2), [False, False, True, True])
    assert hidden_by_vehicles(pts, np.full(4, -1), sensor, car).all()

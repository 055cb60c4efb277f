"""3D line of sight: points hidden by a vehicle, on vehicles or on scenery, come back only as under-body returns."""
import numpy as np
import pytest
from radar_scenes import TRUCK_WLH_M, boxes, ego, snapshot

from simradar.radar import detection
from simradar.radar.config import RadarConfig
from simradar.radar.model import simulate_sweep
from simradar.radar.visibility import hidden_by_vehicles, underbody_path_loss_db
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


# Ground-bounce path under a blocker (`underbody_path_loss_db`), checked against the image method worked by hand:
# sensor 0.5 m up at the origin, a car footprint x 9..11 m (body 0.2..1.5 m), points at x = 20 m. The ray stops
# 0.05 m short, so it is 19.95 m long and the footprint spans t = 9 / 19.95 .. 11 / 19.95 of it.
RHO_ROAD, RHO_FLOOR, CLEARANCE_M = 0.4, 0.5, 0.2


def _bounce_loss(z_point_m: float, clearance_m: float = CLEARANCE_M, cars=((10.0, 0.0),)):
    car = boxes([dict(id=f"b{i}", center=(x, y, 0.75), size=(2.0, 2.0, 1.5)) for i, (x, y) in enumerate(cars)])
    pts = np.array([[20.0, 0.0, z_point_m]])
    return underbody_path_loss_db(pts, np.array([-1]), np.array([0.0, 0.0, 0.5]), car, clearance_m, RHO_ROAD,
                                  RHO_FLOOR)[0]


def test_clear_bounce_path_costs_the_two_road_reflections():
    """z_p = 0.4: the direct ray is at 0.5 - 0.1 x 9 / 19.95 = 0.455 m at the footprint (inside the body), the mirrored
    line at -0.5 + 0.9 t = -0.094 .. -0.004 m there (inside the gap): one road bounce each way, 40 log10(1 / rho)."""
    hidden = hidden_by_vehicles(np.array([[20.0, 0.0, 0.4]]), np.array([-1]), np.array([0.0, 0.0, 0.5]),
                                boxes([dict(id="b", center=(10.0, 0.0, 0.75), size=(2.0, 2.0, 1.5))]), CLEARANCE_M)
    assert hidden[0]
    assert _bounce_loss(0.4) == pytest.approx(-40.0 * np.log10(RHO_ROAD))


def test_guided_path_adds_bounces_between_road_and_floor():
    """z_p = 2.0: the mirrored line is at -0.5 + 2.5 t = 0.628 .. 0.878 m in the footprint (the body): guided through
    the 0.2 m gap over 2 m at tan e = 2.5 / 19.95, n = 2 x 0.1253 / 0.2 = 1.253 bounces of rho_road x rho_floor."""
    n = 2.0 * (2.5 / 19.95) / CLEARANCE_M
    one_way = -20.0 * np.log10(RHO_ROAD) - n * 10.0 * np.log10(RHO_ROAD * RHO_FLOOR)
    assert _bounce_loss(2.0) == pytest.approx(2.0 * one_way)
    # A second car on the ray (x 14..16) adds its own passage of the same 2 m at the same angle: n more bounces.
    assert _bounce_loss(2.0, cars=((10.0, 0.0), (15.0, 0.0))) == pytest.approx(
        2.0 * (one_way - n * 10.0 * np.log10(RHO_ROAD * RHO_FLOOR)))
    # A shallower path bounces less, but at least once per blocker it meets: z_p = 0.9, the mirrored line at
    # 0.131 .. 0.272 m meets the body, n = 2 x (1.4 / 19.95) / 0.2 = 0.70 -> 1.
    assert _bounce_loss(0.9) == pytest.approx(2.0 * (-20.0 * np.log10(RHO_ROAD) - 10.0 * np.log10(RHO_ROAD * RHO_FLOOR)))


def test_no_clearance_closes_the_path():
    assert _bounce_loss(2.0, clearance_m=0.0) == np.inf


def test_ground_bounce_model_lowers_underbody_snr_by_the_path_loss():
    """The same snapshot and seed in both modes: the scatterers and the random draws are the same, so an under-body
    return seen in both is weaker in `ground_bounce` by its path loss, and by the two-ray factor it no longer gets."""
    snap, cfg = _truck_and_car(1.0)
    cfg = cfg.model_copy(update={"reference_snr_db": 90.0, "ground_reflection_coefficient": 0.4})
    fixed, bounce = cfg, cfg.model_copy(update={"underbody_path": "ground_bounce"})
    a, b = (simulate_sweep(snap, c, np.random.default_rng(4)) for c in (fixed, bounce))
    under_a = np.flatnonzero(a.kind == KIND_UNDERBODY)
    assert len(under_a) > 0
    for i in under_a:
        j = np.flatnonzero(np.all(b.position_global_m == a.position_global_m[i], axis=1)
                           & (b.scan_index == a.scan_index[i]))
        assert len(j) == 1 and b.kind[j[0]] == KIND_UNDERBODY
        p = a.position_global_m[i:i + 1]
        own = np.array([0 if a.body_id[i] == "truck" else (1 if a.body_id[i] == "car" else -1)])
        path = underbody_path_loss_db(p, own, a.sensor_position_global_m, snap.vehicles, cfg.vehicle_ground_clearance_m,
                                      cfg.ground_reflection_coefficient, cfg.underbody_floor_reflection)[0]
        assert path >= -40.0 * np.log10(cfg.ground_reflection_coefficient) - 1e-9
        r = np.linalg.norm(a.position_radar_m[i, :2])
        two_ray = detection.ground_multipath_db(np.array([r]), float(a.sensor_position_global_m[2]), p[:, 2], cfg)[0]
        assert a.snr_db[i] - b.snr_db[j[0]] == pytest.approx(path + two_ray, abs=1e-6)

"""Doppler against closed forms and finite differences of distances (independent of the code's rigid-body maths)."""
import numpy as np
import pytest
from radar_scenes import boxes, ego, snapshot

from simradar.radar.config import RadarConfig
from simradar.radar.doppler import radial_velocity_mps, sensor_velocity_global_mps
from simradar.radar.model import simulate_sweep

QUIET = dict(yaw_deg=0.0, clutter_rate_per_sweep=0.0, ghost_probability=0.0, underbody_probability=0.0,
             ground_reflection_coefficient=0.0, sidelobe_margin_deg=0.0,
             range_noise_m=0.0, azimuth_noise_deg=0.0, velocity_noise_mps=0.0, rcs_noise_db=0.0,
             scatterer_rcs_spread_db=0.0, reference_snr_db=60.0)
MOUNT_X_M = 3.412


@pytest.mark.parametrize("theta_deg", [0.0, 20.0, -35.0, 60.0])
def test_static_point_gives_minus_v_cos_theta(theta_deg):
    v, th = 12.0, np.radians(theta_deg)
    p = 30.0 * np.array([[np.cos(th), np.sin(th), 0.0]])
    vr = radial_velocity_mps(p, np.zeros((1, 3)), np.zeros(3), np.array([v, 0.0, 0.0]))
    assert vr[0] == pytest.approx(-v * np.cos(th), abs=1e-12)
    assert radial_velocity_mps(p, np.zeros((1, 3)), np.zeros(3), np.zeros(3))[0] == 0.0


def test_static_posts_in_sweep():
    v = 20.0
    bearings = np.radians([-30.0, -5.0, 0.0, 8.0, 30.0])
    rows = [dict(id=f"scenery/post/{i}", category="static.post", size=(0.1, 0.1, 1.0), rcs=10.0,
                 center=(MOUNT_X_M + 15 * np.cos(b), 15 * np.sin(b), 0.5)) for i, b in enumerate(bearings)]
    sw = simulate_sweep(snapshot(ego(v), scenery=boxes(rows)), RadarConfig(**QUIET), np.random.default_rng(0))
    # The near scan (+-45 deg) sees all five, the far scan (+-9 deg) the three inside its beam: two cluster lists.
    np.testing.assert_array_equal(sw.scan_index, [0] * 5 + [1] * 3)
    assert sorted(sw.body_id[sw.scan_index == 1]) == [f"scenery/post/{i}" for i in (1, 2, 3)]
    d = sw.position_global_m - np.array([MOUNT_X_M, 0.0, 0.5])
    cos_theta = d[:, 0] / np.linalg.norm(d, axis=1)
    np.testing.assert_allclose(sw.radial_velocity_mps, -v * cos_theta, atol=1e-9)
    np.testing.assert_allclose(sw.radial_velocity_comp_mps, 0.0, atol=1e-12)
    assert not sw.moving.any() and set(sw.kind) == {1}


def test_car_ahead_same_direction_gives_w_minus_v():
    v, w = 25.0, 18.0
    car = boxes([dict(id="car", center=(60.0, 0.0, 0.75), velocity=(w, 0.0, 0.0))])
    sw = simulate_sweep(snapshot(ego(v), car), RadarConfig(**QUIET), np.random.default_rng(1))
    assert len(sw) > 0 and set(sw.kind) == {0} and set(sw.instance_token) == {"car"}
    d = sw.position_global_m - np.array([MOUNT_X_M, 0.0, 0.5])
    cos_theta = d[:, 0] / np.linalg.norm(d, axis=1)
    np.testing.assert_allclose(sw.radial_velocity_mps, (w - v) * cos_theta, atol=1e-9)
    np.testing.assert_allclose(sw.radial_velocity_mps, w - v, atol=0.01)  # nearly straight ahead
    np.testing.assert_allclose(sw.radial_velocity_comp_mps, w * cos_theta, atol=1e-9)
    assert sw.moving.all()


def test_rotating_ego_hand_calculation():
    # Pure rotation at omega about the ego origin: the sensor at (3.412, 0) moves with v_s = (0, omega * 3.412).
    omega = 0.4
    e = ego(0.0, yaw_rate_radps=omega)
    np.testing.assert_allclose(sensor_velocity_global_mps(e, np.array([MOUNT_X_M, 0.0, 0.5])),
                               [0.0, omega * MOUNT_X_M, 0.0], atol=1e-12)
    # A static post 10 m ahead-left of the sensor at 45 deg approaches: v_r = -omega * 3.412 / sqrt(2).
    post = boxes([dict(id="scenery/post/0", category="static.post", center=(MOUNT_X_M + 10.0, 10.0, 0.5),
                       size=(0.01, 0.01, 1.0), rcs=10.0)])
    sw = simulate_sweep(snapshot(e, scenery=post), RadarConfig(**QUIET), np.random.default_rng(0))
    assert len(sw) == 1
    d = sw.position_global_m[0] - np.array([MOUNT_X_M, 0.0, 0.5])
    assert sw.radial_velocity_mps[0] == pytest.approx(-omega * MOUNT_X_M * d[1] / np.linalg.norm(d), abs=1e-9)
    assert sw.radial_velocity_mps[0] == pytest.approx(-omega * MOUNT_X_M / np.sqrt(2), abs=2e-3)
    assert sw.radial_velocity_comp_mps[0] == pytest.approx(0.0, abs=1e-12)


def _rotate_about(points, centre, angle):
    c, s = np.cos(angle), np.sin(angle)
    r = points - centre
    return centre + np.column_stack([c * r[:, 0] - s * r[:, 1], s * r[:, 0] + c * r[:, 1], r[:, 2]])


def test_doppler_matches_finite_difference_of_distance_with_both_bodies_turning():
    v_ego, w_ego = np.array([15.0, 2.0, 0.0]), 0.3
    e = ego(0.0, yaw_rate_radps=w_ego)
    e = type(e)(e.timestamp_us, e.position_global_m, 0.0, v_ego, w_ego)
    c_car, v_car, w_car = np.array([35.0, 6.0, 0.75]), np.array([9.0, -3.0, 0.0]), -0.5
    car = boxes([dict(id="car", center=tuple(c_car), velocity=tuple(v_car), yaw=0.3, yaw_rate=w_car)])
    sw = simulate_sweep(snapshot(e, car), RadarConfig(**QUIET), np.random.default_rng(3))
    assert len(sw) >= 2
    p = sw.position_global_m
    s0 = np.array([[MOUNT_X_M, 0.0, 0.5]])
    dt = 1e-5
    dist = []
    for sign in (-1.0, 1.0):
        t = sign * dt
        p_t = _rotate_about(p, c_car, w_car * t) + v_car * t
        s_t = _rotate_about(s0, np.zeros(3), w_ego * t) + v_ego * t
        dist.append(np.linalg.norm(p_t - s_t, axis=1))
    np.testing.assert_allclose(sw.radial_velocity_mps, (dist[1] - dist[0]) / (2 * dt), atol=1e-5)
    dist_still = [np.linalg.norm(_rotate_about(p, c_car, w_car * s * dt) + v_car * s * dt - s0, axis=1)
                  for s in (-1, 1)]
    np.testing.assert_allclose(sw.radial_velocity_comp_mps, (dist_still[1] - dist_still[0]) / (2 * dt), atol=1e-5)


def test_vx_vy_are_radial_along_line_of_sight():
    v = 22.0
    cars = boxes([dict(id=f"car{i}", center=(30.0 + 8 * i, -4.0 + 3 * i, 0.75), velocity=(10.0 * i, 1.0, 0.0))
                  for i in range(4)])
    sw = simulate_sweep(snapshot(ego(v), cars), RadarConfig(**QUIET), np.random.default_rng(4))
    f = sw.fields
    r = np.hypot(f["x"], f["y"])
    # Raw: true relative radial (no velocity noise here) decomposed along (x, y) / r, quantised to 0.25 m/s.
    np.testing.assert_allclose(f["vx"], sw.radial_velocity_mps * f["x"] / r, atol=0.125 + 0.02)
    np.testing.assert_allclose(f["vy"], sw.radial_velocity_mps * f["y"] / r, atol=0.125 + 0.02)
    # Compensated: exactly parallel to the line of sight, magnitude the compensated radial velocity.
    np.testing.assert_allclose(f["vx_comp"] * f["y"] - f["vy_comp"] * f["x"], 0.0, atol=1e-3)
    comp_radial = (f["vx_comp"] * f["x"] + f["vy_comp"] * f["y"]) / r
    np.testing.assert_allclose(comp_radial, sw.radial_velocity_comp_mps, atol=0.02)

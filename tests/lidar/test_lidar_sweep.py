"""The HDL-32E sweep against closed-form geometry: ring elevations, point counts, ranges to walls and the ground,
range noise, motion compensation, moving targets, and the compiled path against the numpy reference."""
from __future__ import annotations

import numpy as np
import pytest

import lidar_scenes as ls
from simradar.config import DEFAULT_CONFIG, load_sim_config
from simradar.lidar.model import simulate_sweep
from simradar.world import KIND_EGO, KIND_GROUND, KIND_NO_RETURN, KIND_SCENERY, KIND_VEHICLE

LIDAR = load_sim_config(DEFAULT_CONFIG).rig.lidar
HDL32E_ELEVATIONS_DEG = -30.67 + np.arange(32) * (41.34 / 31)  # datasheet: +10.67 to -30.67 deg, 1.33 deg apart


def _sweep(snap, lidar=LIDAR, seed=0, **kw):
    return simulate_sweep(snap, lidar, np.random.default_rng(seed), **kw)


def test_rings_have_the_hdl32e_elevations_and_one_point_per_firing():
    sweep = _sweep(ls.snapshot(scenery=ls.room()), ls.quiet(LIDAR))
    ring = sweep.points[:, 4].astype(int)
    assert np.array_equal(np.bincount(ring), np.full(32, sweep.firings))  # every firing fires all 32 beams
    assert np.array_equal(ring, np.tile(np.arange(32), sweep.firings))  # firing-major, as real .pcd.bin files
    # Static ego: each point is direction x range in the sensor frame, so its elevation is the beam's.
    xyz = sweep.points[:, :3].astype(float)
    lit = sweep.kind != KIND_NO_RETURN
    elevation = np.degrees(np.arctan2(xyz[:, 2], np.hypot(xyz[:, 0], xyz[:, 1])))
    assert lit.mean() > 0.99
    assert np.abs(elevation[lit] - HDL32E_ELEVATIONS_DEG[ring[lit]]).max() < 1e-3


def test_firings_per_sweep_follow_the_hdl32e_firing_cycle():
    # 46.08 us per firing cycle: 1,085 firings in 50 ms; v1.0-mini keyframes hold 1,075-1,088 (34,400-34,816 points).
    counts = np.array([_sweep(ls.snapshot(), seed=s).firings for s in range(40)])
    assert counts.min() >= 1078 and counts.max() <= 1092 and abs(counts.mean() - 1085) < 1.0
    assert counts.std() > 0.3  # the motor speed jitters


def test_ranges_to_the_walls_and_the_ground_are_exact():
    lidar = ls.quiet(LIDAR)
    sweep = _sweep(ls.snapshot(scenery=ls.room()), lidar)
    rot, origin = ls.lidar_to_ego(lidar)
    ring = sweep.points[:, 4].astype(int)
    firing = np.arange(len(sweep)) // 32
    az = np.radians(lidar.start_azimuth_deg) - 2 * np.pi * firing / sweep.firings
    el = np.radians(HDL32E_ELEVATIONS_DEG[ring])
    d = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], -1) @ rot.T  # ego frame
    with np.errstate(divide="ignore"):
        t_ground = np.where(d[:, 2] < 0, -origin[2] / d[:, 2], np.inf)
        t_walls = np.stack([(np.sign(d[:, i]) * ls.WALL_M - origin[i]) / d[:, i] for i in (0, 1)]).min(axis=0)
    ground = sweep.kind == KIND_GROUND
    walls = sweep.kind == KIND_SCENERY
    assert ground.sum() > 10_000 and walls.sum() > 10_000
    np.testing.assert_allclose(sweep.range_m[ground], t_ground[ground], rtol=0, atol=1e-6)
    np.testing.assert_allclose(sweep.range_m[walls], t_walls[walls], rtol=0, atol=1e-6)
    assert (t_ground[walls] >= t_walls[walls] - 1e-9).all() and (t_walls[ground] >= t_ground[ground] - 1e-9).all()


def test_range_noise_is_two_centimetres():
    sweep = _sweep(ls.snapshot(scenery=ls.room()))  # static ego: |xyz| is the measured range
    lit = (sweep.kind == KIND_SCENERY) | (sweep.kind == KIND_GROUND)
    error = np.linalg.norm(sweep.points[lit, :3].astype(float), axis=1) - sweep.range_m[lit]
    assert abs(error.mean()) < 1e-3 and error.std() == pytest.approx(0.02, rel=0.05)


def test_lowest_rings_hit_the_ego_roof_as_in_nuscenes():
    sweep = _sweep(ls.snapshot(scenery=ls.room()))
    ring = sweep.points[:, 4].astype(int)
    roof = sweep.kind == KIND_EGO
    # The real scene-0061 sweep: rings 0-3 on the roof at 0.5-0.9 m, ring 4 and up on the ground from 4 m; the
    # roof here is a box, so the rings above 3 still meet its corners at some azimuths.
    assert roof[ring <= 2].all() and roof[ring == 3].mean() > 0.9 and not roof[ring >= 10].any()
    assert (sweep.range_m[roof] < 1.0).all() and (sweep.body[roof] == -1).all()


def test_motion_compensation_puts_static_points_where_they_are_at_the_sweep_time():
    speed = 20.0
    lidar = ls.quiet(LIDAR)
    sweep = _sweep(ls.snapshot(scenery=ls.room(), speed_mps=speed), lidar)
    rot, origin = ls.lidar_to_ego(lidar)
    ego_xyz = sweep.points[:, :3].astype(float) @ rot.T + origin  # the ego frame at the sweep time = global here
    front = sweep.body == 0  # the wall at x = +20 m
    assert front.sum() > 1000
    np.testing.assert_allclose(ego_xyz[front, 0], ls.WALL_M, atol=1e-4)  # on the wall plane
    # A no-return is the sensor at its firing: speed x (time before the sweep timestamp) behind the sensor now.
    firing = np.arange(len(sweep)) // 32
    before_s = (sweep.firings - 1 - firing) / sweep.firings / lidar.rate_hz
    empty = _sweep(ls.snapshot(speed_mps=speed), lidar)
    sky = empty.kind == KIND_NO_RETURN
    assert sky.sum() > 5000
    np.testing.assert_allclose(np.linalg.norm(empty.points[sky, :3], axis=1), speed * before_s[sky], atol=1e-5)


def test_a_moving_car_is_seen_where_it_was_at_each_firing():
    v = 15.0  # receding along +x from x = 10 m (rear face at 10 - 2.25 = 7.75 m at the sweep time)
    car = ls.boxes([dict(id="car", center=(10.0, 0.0, 0.75), velocity=(v, 0.0, 0.0))])
    lidar = ls.quiet(LIDAR)
    sweep = _sweep(ls.snapshot(vehicles=car), lidar)
    rot, origin = ls.lidar_to_ego(lidar)
    ego_xyz = sweep.points[:, :3].astype(float) @ rot.T + origin
    firing = np.arange(len(sweep)) // 32
    before_s = (sweep.firings - 1 - firing) / sweep.firings / lidar.rate_hz
    rear = (sweep.kind == KIND_VEHICLE) & (np.abs(ego_xyz[:, 1]) < 0.8)  # the rear face: not the sides,
    rear &= (ego_xyz[:, 2] > 0.1) & (ego_xyz[:, 2] < 1.45)  # nor the roof
    assert rear.sum() > 30 and sweep.body[rear].tolist() == [0] * rear.sum()
    np.testing.assert_allclose(ego_xyz[rear, 0], 7.75 - v * before_s[rear], atol=1e-4)


def test_compiled_path_matches_the_numpy_reference():
    from simradar.lidar import fast

    if not fast.AVAILABLE:
        pytest.skip("numba not installed")
    cars = ls.boxes([dict(id=f"car{i}", center=(8.0 + 6 * i, -3.0 + 2 * i, 0.75), yaw=0.3 * i,
                          velocity=(5.0 * i, 1.0, 0.0)) for i in range(4)])
    snap = ls.snapshot(vehicles=cars, scenery=ls.room(), speed_mps=12.0)
    a, b = _sweep(snap, seed=3, use_numba=False), _sweep(snap, seed=3, use_numba=True)
    assert a.firings == b.firings and np.array_equal(a.kind, b.kind) and np.array_equal(a.body, b.body)
    np.testing.assert_allclose(a.points, b.points, atol=1e-4)
    np.testing.assert_allclose(a.range_m, b.range_m, atol=1e-9)


def test_the_ray_cull_keeps_every_hit_of_a_brute_force_cast():
    from simradar.lidar import raycast
    from simradar.lidar.model import sweep_rays

    rng = np.random.default_rng(4)
    rows = [dict(id=f"b{i}", center=(rng.uniform(-40, 40), rng.uniform(-40, 40), rng.uniform(0.3, 2.0)),
                 size=(rng.uniform(0.2, 3), rng.uniform(0.5, 14), rng.uniform(0.4, 4)), yaw=rng.uniform(-3, 3),
                 velocity=(rng.uniform(-30, 30), rng.uniform(-30, 30), 0.0)) for i in range(60)]
    rows.append(dict(id="close", center=(1.5, 0.8, 1.0), size=(1.0, 2.0, 2.0), velocity=(25.0, 0.0, 0.0)))
    snap = ls.snapshot(vehicles=ls.boxes(rows), speed_mps=25.0)
    rays = sweep_rays(snap, LIDAR, 1085)
    boxes = snap.vehicles
    culled = raycast.box_hits(rays, boxes, LIDAR.max_range_m)
    n_fire, n_beam = rays.shape
    pb = np.repeat(np.arange(len(boxes)), n_fire * n_beam)  # every box against every ray
    pf = np.tile(np.repeat(np.arange(n_fire), n_beam), len(boxes))
    pbeam = np.tile(np.arange(n_beam), n_fire * len(boxes))
    brute = raycast.pair_hits_numpy(*raycast._pair_inputs(rays, boxes, pb, pf, pbeam), n_fire * n_beam)
    brute_box = np.where(brute.box >= 0, pb[np.maximum(brute.box, 0)], -1)
    assert (brute_box >= 0).sum() > 1000
    np.testing.assert_array_equal(culled.box.reshape(-1), brute_box)
    np.testing.assert_array_equal(culled.range_m.reshape(-1), brute.range_m)
    # The compiled cast skips a box for rays with a hit nearer than its range bound: every hit lies beyond it.
    from simradar.lidar import fast

    if fast.AVAILABLE:
        near_m = fast.compiled_candidate_ranges(rays, boxes, LIDAR.max_range_m)[4]
        *pairs, _ = raycast._pair_inputs(rays, boxes, pb, pf, pbeam)
        every = raycast.pair_hits_numpy(*pairs, np.arange(len(pb)), len(pb))  # each pair on its own: every hit
        hit = every.box >= 0
        assert hit.sum() > 1000 and (every.range_m[hit] >= near_m[pb[hit]]).all()


def test_compiled_ray_cull_gives_the_numpy_blocks():
    import dataclasses

    from simradar.lidar import fast, raycast
    from simradar.lidar.model import sweep_rays

    if not fast.AVAILABLE:
        pytest.skip("numba not installed")
    rng = np.random.default_rng(9)
    rows = [dict(id=f"b{i}", center=(rng.uniform(-140, 140), rng.uniform(-140, 140), rng.uniform(0.3, 6.0)),
                 size=(rng.uniform(0.2, 3), rng.uniform(0.5, 30), rng.uniform(0.4, 12)), yaw=rng.uniform(-3, 3),
                 velocity=(rng.uniform(-30, 30), rng.uniform(-30, 30), 0.0)) for i in range(300)]
    rows.append(dict(id="close", center=(1.5, 0.8, 1.0), size=(1.0, 2.0, 2.0), velocity=(25.0, 0.0, 0.0)))
    boxes = ls.boxes(rows)
    boxes = dataclasses.replace(boxes, yaw_rate_radps=rng.uniform(-1.0, 1.0, len(boxes)))
    snap = ls.snapshot(vehicles=boxes, speed_mps=20.0)
    rays = sweep_rays(snap, LIDAR, 1083)
    reference = raycast.candidate_ranges(rays, boxes, LIDAR.max_range_m)
    compiled = fast.compiled_candidate_ranges(rays, boxes, LIDAR.max_range_m)
    assert (reference[1] == 0).sum() > 50 and (reference[1] > 0).sum() > 20  # far boxes culled, near ones kept
    for a, b in zip(reference, compiled[:4]):
        np.testing.assert_array_equal(a, b)
    assert np.isinf(compiled[4][reference[1] == 0]).all()  # culled boxes carry no range bound
